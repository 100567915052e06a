"""The artifact cache: expensive stages computed once per content hash of their inputs
(docs/architecture.md §1).

A cached stage's file is ``<stage>-<hash>.json`` in the cache folder, ``hash`` the content hash of
``stage_key``: the package and stage versions, the gait library's config (or, for the library
itself, the optimiser's start point) and the config sections the stage reads. Files are written
atomically and checked against their recorded hash on load; an unreadable one is recomputed with
a one-line notice.
"""

from __future__ import annotations

import time
from pathlib import Path

from . import __version__
from .artifacts import content_hash, load_artifact, save_artifact
from .control.codegen import cache_dir
from .errors import ConfigError
from .gaits.optimize import initial_guess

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
