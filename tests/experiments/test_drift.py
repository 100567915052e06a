"""The drift study of Section V-A (Table I)."""

import json
import time

import numpy as np
import pytest

from driftless.arc import ArcBatch
from driftless.experiments.drift import DRIFT_CHUNK, draw_sequences, drift_study
from driftless.errors import ConfigError, DriftlessError


def test_sequences_are_uniform_seeded_and_held_for_the_dwell_time():
    a, b = draw_sequences(50, 100, 3, seed=4), draw_sequences(50, 100, 3, seed=4)
    assert a.shape == (50, 100) and np.array_equal(a, b)
    assert not np.array_equal(a, draw_sequences(50, 100, 3, seed=5))
    counts = np.bincount(a.ravel(), minlength=3) / a.size
    assert np.allclose(counts, 1 / 3, atol=0.03)
    held = draw_sequences(10, 23, 3, seed=1, dwell=5)
    assert held.shape == (10, 23)  # length counts strides; the last draw is held for 3
    for start in range(0, 23, 5):
        block = held[:, start:start + 5]
        assert (block == block[:, :1]).all()
    assert (held[:, 5::5] != held[:, 4:-1:5]).any()  # draws differ between blocks


def test_bad_arguments():
    with pytest.raises(ConfigError, match="dwell"):
        draw_sequences(5, 10, 3, seed=0, dwell=0)
    with pytest.raises(ConfigError, match="length"):
        draw_sequences(5, 0, 3, seed=0)


def test_study_is_deterministic_and_awaf_beats_nwa(exact, nwa, awaf):
    z0 = exact.fixed_points[0]
    r = drift_study(exact, nwa, awaf, z0, n_sequences=20, length=60, seed=3)
    again = drift_study(exact, nwa, awaf, z0, n_sequences=20, length=60, seed=3)
    assert np.array_equal(r.nwa_errors, again.nwa_errors) and np.array_equal(r.awaf_errors, again.awaf_errors)
    other = drift_study(exact, nwa, awaf, z0, n_sequences=20, length=60, seed=4)
    assert not np.array_equal(r.sequences, other.sequences)
    assert r.nwa_errors.shape == (20, 61) and np.all(r.nwa_errors[:, 0] == 0)
    nwa_mean, awaf_mean = r.stats("nwa")["mean_m"], r.stats("awaf")["mean_m"]
    assert nwa_mean > 0.05 and awaf_mean < 1e-5 and awaf_mean < 1e-3 * nwa_mean
    assert np.all(r.final("awaf") < r.final("nwa"))


def test_single_primitive_from_its_fixed_point_has_no_nwa_drift(exact, nwa, awaf):
    r = drift_study(exact, nwa, awaf, exact.fixed_points[0], n_sequences=3, length=50, seed=0, n_primitives=1)
    assert (r.sequences == 0).all()
    assert np.max(r.nwa_errors) < 1e-12 and np.max(r.awaf_errors) < 1e-6
    assert np.allclose(r.true_xy[0, -1], [50 * 0.68, 0.0])


def test_nwa_drift_comes_from_switching(exact, nwa, awaf):
    """Holding each primitive longer (dwell) lets z settle at the fixed points: less NWA drift."""
    z0 = exact.fixed_points[0]
    quick = drift_study(exact, nwa, awaf, z0, n_sequences=20, length=60, seed=2, dwell=1)
    slow = drift_study(exact, nwa, awaf, z0, n_sequences=20, length=60, seed=2, dwell=10)
    assert slow.stats("nwa")["mean_m"] < quick.stats("nwa")["mean_m"]
    assert slow.dwell == 10 and (slow.sequences[:, :10] == slow.sequences[:, :1]).all()


def test_json_has_the_table_keys(exact, nwa, awaf):
    r = drift_study(exact, nwa, awaf, exact.fixed_points[0], n_sequences=4, length=10, seed=7)
    d = json.loads(r.to_json())
    assert {"nwa", "awaf", "sequences", "length", "seed"} <= set(d)
    for m in ("nwa", "awaf"):
        assert set(d[m]) == {"mean_m", "std_m", "min_m", "max_m"}
        e = r.final(m)
        assert d[m]["mean_m"] == pytest.approx(e.mean()) and d[m]["std_m"] == pytest.approx(e.std(ddof=1))
        assert d[m]["min_m"] == e.min() and d[m]["max_m"] == e.max()
    assert (d["sequences"], d["length"], d["seed"]) == (4, 10, 7)


class FallsAt:
    """The exact map, but sequence-agnostic 'fall' on the k-th call."""

    def __init__(self, exact, k):
        self.exact, self.k, self.calls = exact, k, 0

    def __call__(self, p, Z):
        self.calls += 1
        arc = self.exact(p, Z)
        if self.calls == self.k:
            ok = arc.ok.copy()
            ok[-1] = False
            arc = ArcBatch(arc.z_next, arc.dq1, arc.l, arc.s, ok)
        return arc


def test_a_fall_of_the_true_chain_names_sequence_and_stride(exact, nwa, awaf):
    with pytest.raises(DriftlessError, match=r"exact map \(true chain\) fails.*sequence \d+ at stride 1 "):
        drift_study(FallsAt(exact, 1), nwa, awaf, exact.fixed_points[0], n_sequences=5, length=10)


def test_awaf_leaving_its_box_is_reported(exact, nwa, awaf):
    with pytest.raises(DriftlessError, match=r"AWAF prediction fails.*sequence \d at stride 1 .*2\.3"):
        drift_study(exact, nwa, awaf, (2.3, 0.78), n_sequences=2, length=5)


def test_full_size_study_with_a_slow_exact_map_is_fast(exact, nwa, awaf):
    """50 x 100 with a 0.3 ms/state exact map (1.5 s of map time): one batch call per primitive,
    stride and chunk of DRIFT_CHUNK sequences, so the overhead on top stays small."""
    calls = []

    def slow(p, Z):
        calls.append(len(Z))
        time.sleep(3e-4 * len(Z))
        return exact(p, Z)
    t = time.perf_counter()
    r = drift_study(slow, nwa, awaf, exact.fixed_points[0])
    assert time.perf_counter() - t < 15.0 and r.sequences.shape == (50, 100)
    assert sum(calls) == 5000 and len(calls) <= 3 * 100 * -(-50 // DRIFT_CHUNK)
