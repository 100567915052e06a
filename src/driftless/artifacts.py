"""Small, versioned, serialisable artifacts (DESIGN §1).

Each artifact is a JSON object ``{"kind", "version", "created_with", "config", "config_hash",
"payload"}``. ``config_hash`` is the SHA-256 of the canonical JSON of the config (and of the hashes
of the artifacts it was computed from), so a cache hit means "same inputs". Writes are atomic:
temporary file in the same folder, fsync, rename.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .errors import ConfigError

SCHEMA_VERSION = 1


def _default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_default)


def content_hash(obj: Any) -> str:
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:16]


def atomic_write_text(path: str | Path, text: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def save_artifact(path: str | Path, kind: str, payload: dict, config: dict) -> Path:
    doc = {"kind": kind, "version": SCHEMA_VERSION, "created_with": f"driftless {__version__}",
           "config": config, "config_hash": content_hash(config), "payload": payload}
    return atomic_write_text(path, json.dumps(doc, indent=1, default=_default) + "\n")


def load_artifact(path: str | Path, kind: str) -> dict:
    """Load and check an artifact; a wrong kind, version or a corrupt file is a ConfigError."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file", str(p))
    try:
        doc = json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: not a valid JSON artifact ({exc})", str(p)) from None
    if not isinstance(doc, dict) or doc.get("kind") != kind:
        got = doc.get("kind") if isinstance(doc, dict) else type(doc).__name__
        raise ConfigError(f"{p}: expected a '{kind}' artifact, got {got!r}", str(p))
    if doc.get("version") != SCHEMA_VERSION:
        raise ConfigError(f"{p}: artifact version {doc.get('version')!r} is not {SCHEMA_VERSION}", str(p))
    return doc
