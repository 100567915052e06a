"""The drift study of Section V-A (Table I, Fig. 4): NWA (16) and AWAF (18) predictions against the
true stride-to-stride dynamics (15), i.e. the WAF chain (17) of the exact map.

Random sequences draw primitives uniformly (numpy ``default_rng(seed)``); with dwell N_d > 1 each
draw is held for N_d strides. ``length`` always counts strides, so a sequence has
ceil(length / N_d) draws and its last draw may be held for fewer strides. Every chain starts at
pose (X, Y, Theta) = (0, 0, 0) and state z0 (the paper: z*_1); the true chain tracks z with the
exact map, each prediction chains its own actions (NWA's z is always z*_p; AWAF tracks its own
z~). The error after each stride is the distance between predicted and true CoM positions (X, Y).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..arc import ActionModel, ArcBatch, ArcMap, advance
from ..errors import ConfigError, DriftlessError
from ..schema import check_memory
from ..sweep import Engine

# float64 bytes held per sequence and stride: 3 CoM paths (x, y), 2 error arrays, the draws and
# the per-chain poses and states
DRIFT_BYTES_PER_STRIDE = 8 * (3 * 2 + 2 + 1 + 5)


def draw_sequences(n_sequences: int, length: int, n_primitives: int, seed: int, dwell: int = 1) -> np.ndarray:
    """(n_sequences, length) primitive index per stride: uniform draws, each held ``dwell`` strides."""
    for name, v, lo in (("n_sequences", n_sequences, 1), ("length", length, 1),
                        ("n_primitives", n_primitives, 1), ("dwell", dwell, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ConfigError(f"{name}: expected an integer >= {lo}, got {v!r}", name, v)
    draws = np.random.default_rng(seed).integers(0, n_primitives, size=(n_sequences, -(-length // dwell)))
    return np.repeat(draws, dwell, axis=1)[:, :length]


def _stride(step, sequences: np.ndarray, k: int, pose: np.ndarray, z: np.ndarray, what: str, first: int = 0):
    """Apply stride k of every sequence (one batch call per primitive; the rows are sequences
    ``first``, ``first + 1``, ... of the study); returns new pose and z."""
    pose, z = pose.copy(), z.copy()
    for p in np.unique(sequences[:, k]):
        idx = np.flatnonzero(sequences[:, k] == p)
        arc = ArcBatch.checked(step(int(p), z[idx]), len(idx), int(p))
        if not arc.ok.all():
            i = idx[np.flatnonzero(~arc.ok)[0]]
            raise DriftlessError(f"{what} fails (fall, or state outside its domain) in sequence {first + i} "
                                 f"at stride {k + 1} (primitive index {p}, z = {np.round(z[i], 6).tolist()})")
        pose[idx] = advance(pose[idx], arc)
        z[idx] = arc.z_next
    return pose, z


def _run_chain(step, sequences: np.ndarray, z0: np.ndarray, what: str, first: int = 0) -> np.ndarray:
    """CoM positions (n_sequences, length + 1, 2) of a chain of actions from pose 0 and z0."""
    n, length = sequences.shape
    pose, z = np.zeros((n, 3)), np.tile(z0, (n, 1))
    xy = np.zeros((n, length + 1, 2))
    for k in range(length):
        pose, z = _stride(step, sequences, k, pose, z, what, first)
        xy[:, k + 1] = pose[:, :2]
    return xy


@dataclass(frozen=True, eq=False)
class DriftResult:
    """Per-stride position errors (n_sequences, length + 1) of each prediction vs the true chain
    (column 0 is the start, error 0), the true CoM path, and the drawn sequences."""

    sequences: np.ndarray
    true_xy: np.ndarray
    nwa_errors: np.ndarray
    awaf_errors: np.ndarray
    seed: int
    dwell: int
    z0: tuple[float, float]

    @property
    def length(self) -> int:
        """Strides per sequence."""
        return self.sequences.shape[1]

    def final(self, method: str) -> np.ndarray:
        """Final CoM position error of each sequence for ``method`` ("nwa" or "awaf"), in m."""
        return {"nwa": self.nwa_errors, "awaf": self.awaf_errors}[method][:, -1]

    def stats(self, method: str) -> dict:
        """Table I row: mean, sample std (ddof=1; 0 for one sequence), min and max, in m."""
        e = self.final(method)
        std = float(np.std(e, ddof=1)) if len(e) > 1 else 0.0
        return {"mean_m": float(np.mean(e)), "std_m": std, "min_m": float(np.min(e)),
                "max_m": float(np.max(e))}

    def to_dict(self) -> dict:
        """The study as JSON-friendly data (the statistics of each method and the settings)."""
        return {"nwa": self.stats("nwa"), "awaf": self.stats("awaf"),
                "sequences": int(self.sequences.shape[0]), "length": self.length, "seed": self.seed,
                "dwell": self.dwell, "z0": list(self.z0),
                "final_errors_m": {m: self.final(m).tolist() for m in ("nwa", "awaf")}}

    def to_json(self) -> str:
        """The study as a JSON document."""
        return json.dumps(self.to_dict(), indent=1)


DRIFT_CHUNK = 10  # sequences per task: fixed by the study, never by the engine


def _drift_task(waf: ArcMap, nwa: ActionModel, awaf: ActionModel, z0: np.ndarray, sequences: np.ndarray,
                first: int):
    """One chunk of the study (a Dask task): the true CoM path and the NWA and AWAF errors of
    ``sequences`` (rows ``first``, ``first + 1``, ... of the whole study, for messages)."""
    true_xy = _run_chain(waf, sequences, z0, "the exact map (true chain)", first)

    def errors(model: ActionModel) -> np.ndarray:
        xy = _run_chain(model.batch, sequences, z0, f"the {model.name.upper()} prediction", first)
        return np.linalg.norm(xy - true_xy, axis=2)
    return true_xy, errors(nwa), errors(awaf)


def drift_study(waf: ArcMap, nwa: ActionModel, awaf: ActionModel, z0, n_sequences: int = 50,
                length: int = 100, seed: int = 0, dwell: int = 1, n_primitives: int = 3, engine=None,
                progress: bool = False) -> DriftResult:
    """Table I: ``n_sequences`` random sequences of ``length`` strides; final and per-stride CoM
    errors of the NWA and AWAF predictions against the exact (WAF) chain.

    The sequences are drawn here; chunks of DRIFT_CHUNK sequences are tasks for ``engine``, so the
    result does not depend on where they run.

    Args:
        waf: the exact map (17), ``(p, Z) -> ArcBatch`` (picklable for a distributed engine).
        nwa: NWA (16).
        awaf: AWAF (18).
        z0: the start state (rad/s).
        n_sequences: sequences.
        length: strides per sequence.
        seed: seed of the draws.
        dwell: strides each draw is held (N_d).
        n_primitives: primitives to draw from.
        engine: where the tasks run (``sweep.Engine``; default: this process).
        progress: show a progress bar.
    Returns:
        DriftResult.
    Raises:
        DriftlessError: a chain fails (the true one falls, or AWAF leaves its box B_R), naming the
            sequence and stride.
    """
    if all(isinstance(v, (int, np.integer)) for v in (n_sequences, length)):
        check_memory(f"the drift study of {n_sequences} sequences x {length} strides",
                     float(n_sequences) * (length + 1) * DRIFT_BYTES_PER_STRIDE,
                     "lower --sequences or --length")
    sequences = draw_sequences(n_sequences, length, n_primitives, seed, dwell)
    z0 = np.asarray(z0, dtype=float).reshape(2)
    tasks = [(sequences[i:i + DRIFT_CHUNK], i) for i in range(0, n_sequences, DRIFT_CHUNK)]
    parts = (engine or Engine()).map(_drift_task, tasks, shared=(waf, nwa, awaf, z0), desc="drift study",
                                     progress=progress, sizes=[len(t[0]) for t in tasks], unit="sequence")
    true_xy, nwa_err, awaf_err = (np.concatenate([part[k] for part in parts]) for k in range(3))
    return DriftResult(sequences=sequences, true_xy=true_xy, nwa_errors=nwa_err, awaf_errors=awaf_err,
                       seed=seed, dwell=dwell, z0=tuple(z0.tolist()))
