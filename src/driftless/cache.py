"""The artifact cache: expensive stages computed once per content hash of their inputs
(docs/architecture.md §1).

A cached stage's file is ``<stage>-<hash>.json`` in the cache folder, ``hash`` the content hash of
``stage_key``: the package and stage versions, the gait library's config (or, for the library
itself, the optimiser's start point) and the config sections the stage reads. Files are written
atomically and checked against their recorded hash on load; an unreadable one is recomputed with
a one-line notice.

The report's studies (robustness curves, survivable pushes, the MuJoCo section, the moving
obstacles) are cached too, as ``<study>-<hash>.pkl``: their records hold whole walks, so they are
pickled, and their key (``study_key``) holds everything they read, the package's own source among
it, so that any change of the code recomputes them. Such a file is this user's own cache, like the
compiled library beside it: it is loaded only when the SHA-256 of its bytes matches its header,
which guards against damage, not against another user: do not point ``--cache`` at a folder that
others can write.
"""

from __future__ import annotations

import functools
import hashlib
import json
import pickle
import platform
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pinocchio
import scipy

from . import __version__
from .artifacts import atomic_write, content_hash, load_artifact, save_artifact
from .control.codegen import build_identity, cache_dir
from .errors import ConfigError
from .gaits.optimize import initial_guess

STUDY_FILES_KEPT = 4  # files kept per report study: a few configurations side by side
STAGE_VERSION = 4  # bump when a stage's computation changes, so cached artifacts are recomputed

# The sections each cached stage depends on (beyond the gait library it is computed from).
STAGE_SECTIONS = {"gait_library": ("robot", "gaits"), "certificate": ("reduced", "certificate"),
                  "awaf": ("reduced", "certificate", "fit")}


def stage_key(stage: str, cfg, library_config: dict | None = None) -> dict:
    """The inputs a cached stage depends on; its cache file is named by their ``content_hash``.

    Args:
        stage: "gait_library", "certificate" or "awaf".
        cfg: the run configuration (``config.RunConfig``).
        library_config: the gait library's ``config()`` (for the stages after it).
    Returns:
        dict of the package and stage versions, the library's config and the stage's sections.
    """
    if stage not in STAGE_SECTIONS:
        raise ValueError(f"unknown stage {stage!r} (known: {sorted(STAGE_SECTIONS)})")
    key = {"driftless": __version__, "stage_version": STAGE_VERSION}
    if stage == "gait_library":
        tpl, z0, beta0 = initial_guess()
        key["start"] = [tpl.to_dict(), z0.tolist(), beta0]
    else:
        key["library"] = library_config
    for name in STAGE_SECTIONS[stage]:
        key[name] = getattr(cfg, name).to_dict()
    return key


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """SHA-256 (16 hex digits) of the package's Python source and data files: a study cached under
    one version of the code is never read by another.

    Returns:
        str.
    """
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".json") and p.is_file()):
        h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _distribution_version(name: str) -> str:
    """An installed package's version from its metadata, without importing it ("" when none)."""
    try:
        return version(name)
    except PackageNotFoundError:
        return ""


def study_key(study: str, cfg, library, *inputs) -> dict:
    """The inputs of a cached report study.

    Args:
        study: its name; cfg: the whole ``RunConfig`` (a study may read any section).
        library: the ``GaitLibrary`` (its config and its primitives' reports).
        inputs: anything else it reads (an environment, a plan's ``to_dict()``, which leaves out
            its wall time): hashed through their pickles.
    Returns:
        dict of the package's version and source, the Python and library versions and the C
        build (compiler, flags, CPU) that decide the bits, the config, the library and the
        inputs' hashes.
    """
    return {"study": study, "driftless": __version__, "source": source_hash(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "pinocchio": pinocchio.__version__,
            "mujoco": _distribution_version("mujoco"), "build": build_identity(),
            "config": cfg.to_dict(), "library": library.config(),
            "reports": content_hash([r.to_dict() for r in library.reports]),
            "inputs": [hashlib.sha256(pickle.dumps(x, protocol=4)).hexdigest() for x in inputs]}


def artifact_dir() -> Path:
    """The default artifact cache: ``$DRIFTLESS_CACHE/artifacts`` (``~/.cache/driftless/artifacts``).

    Returns:
        Path.
    """
    return cache_dir() / "artifacts"


class ArtifactCache:
    """Load-or-compute of cached stages in one folder.

    Args:
        folder: the cache folder.
        notice: where one-line notices go.
    """

    def __init__(self, folder: Path, notice):
        self.folder, self.notice = Path(folder), notice

    def path(self, stage: str, key: dict) -> Path:
        """The file of ``stage`` for inputs ``key`` (it may not exist yet)."""
        return self.folder / f"{stage}-{content_hash(key)}.json"

    def get(self, stage: str, key: dict, compute, dump, load):
        """The stage's artifact: loaded when a readable file of these inputs exists, else
        computed and saved.

        Args:
            stage: its name; key: its inputs (``stage_key``); compute: () -> artifact;
            dump: artifact -> payload; load: payload -> artifact.
        Returns:
            (artifact, seconds spent).
        """
        path = self.path(stage, key)
        t0 = time.perf_counter()
        if path.exists():
            try:
                return load(load_artifact(path, stage, verify=True)["payload"]), time.perf_counter() - t0
            except (ConfigError, KeyError, TypeError, ValueError) as exc:
                why = str(exc).splitlines()[0].removeprefix(f"{path}: ")
                self.notice(f"driftless: cached {stage} {path.name} is unreadable ({why}); recomputing it")
        out = compute()
        save_artifact(path, stage, dump(out), key, make_parents=True)
        return out, time.perf_counter() - t0

    def study(self, name: str, key: dict, compute):
        """A report study's result: unpickled when a file of these inputs exists with the bytes its
        header records, else computed and saved (atomically).

        Args:
            name: the study; key: its inputs (``study_key``); compute: () -> result.
        Returns:
            (result, seconds spent).
        """
        path = self.folder / f"{name}-{content_hash(key)}.pkl"
        t0 = time.perf_counter()
        if path.exists():
            try:
                with open(path, "rb") as f:
                    header, body = json.loads(f.readline()), f.read()
                if header.get("sha256") != hashlib.sha256(body).hexdigest():
                    raise ValueError("its bytes do not match the hash it records")
                return pickle.loads(body), time.perf_counter() - t0
            except Exception as exc:  # noqa: BLE001 -- any unreadable file is recomputed, never trusted
                self.notice(f"driftless: cached {name} {path.name} is unreadable "
                            f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}); recomputing it")
        out = compute()
        body = pickle.dumps(out, protocol=4)

        def write(tmp: Path):
            tmp.write_bytes(json.dumps({"study": name, "sha256": hashlib.sha256(body).hexdigest()}).encode()
                            + b"\n" + body)
        atomic_write(path, write, make_parents=True)
        self._evict(name, path)
        return out, time.perf_counter() - t0

    def _evict(self, name: str, kept: Path):
        """Keep the ``STUDY_FILES_KEPT`` newest files of a study (a code change leaves its old
        walks behind, several MB each); ``kept``, just written, always stays."""
        files = sorted(self.folder.glob(f"{name}-*.pkl"), key=lambda p: p.stat().st_mtime_ns, reverse=True)
        for old in [p for p in files if p != kept][STUDY_FILES_KEPT - 1:]:
            try:
                old.unlink()
            except FileNotFoundError:  # another process evicted it first
                pass
