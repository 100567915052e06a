"""Small, versioned, serialisable artifacts (docs/architecture.md §1).

Each artifact is a JSON object ``{"kind", "version", "created_with", "config", "config_hash",
"payload_hash", "payload"}``. ``config_hash`` is the SHA-256 of the canonical JSON of the config
(the inputs, including the configs of the artifacts it was computed from), so a cache hit means
"same inputs"; ``payload_hash`` lets a reader detect an edited or damaged payload. Writes are
atomic: temporary file in the same folder, fsync, rename.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable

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
    """First 16 hex digits of the SHA-256 of the canonical JSON of ``obj``.

    Args:
        obj: JSON-friendly data (numpy arrays and tuples allowed).
    Returns:
        str.
    """
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:16]


def check_output_path(path: str | Path, suffixes: tuple[str, ...] | None = None) -> Path:
    """An output file path that can be written: not a folder, in an existing folder, with one of
    the expected suffixes.

    Args:
        path: the output file.
        suffixes: allowed suffixes (lower case, with the dot), or None for any.
    Returns:
        Path.
    Raises:
        ConfigError: naming the path and what is wrong.
    """
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{path}: is a folder; give a file name", str(path))
    if not path.parent.is_dir():
        raise ConfigError(f"{path}: folder {path.parent} does not exist", str(path))
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise ConfigError(f"{path}: unknown file type {path.suffix or '(none)'!r}; expected one of "
                          f"{', '.join(suffixes)}", str(path))
    check_writable(path.parent, path)
    return path


def check_writable(folder: Path, named: Path | None = None):
    """A file can be made in ``folder`` (tried: permissions alone do not tell, for root or on a
    read-only file system), else a ConfigError naming ``named`` (default the folder).

    Args:
        folder: an existing folder; named: the user's path the message names.
    """
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        what = named or folder
        raise ConfigError(f"{what}: cannot write in {folder} ({exc.strerror or exc})", str(what)) from None


def atomic_write(path: str | Path, write: Callable[[Path], None], make_parents: bool = False) -> Path:
    """Write a file atomically: ``write`` fills a temporary file in the same folder (named
    ``.STEM.XXXX.partSUFFIX``, so writers that go by the suffix pick the right format), which is
    then renamed over ``path``; on any failure (or interruption) the temporary file is removed.

    Args:
        path: the output file.
        write: called with the temporary path; writes the whole file there.
        make_parents: create missing folders (the cache) instead of refusing.
    Returns:
        The path written.
    Raises:
        ConfigError: the path is a folder, or its folder is missing (without make_parents).
    """
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    check_output_path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".part{path.suffix}")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot write in {path.parent} ({exc.strerror or exc})", str(path)) from None
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb") as f:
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


def atomic_write_text(path: str | Path, text: str, make_parents: bool = False) -> Path:
    """Write a text file (UTF-8) atomically (see ``atomic_write``).

    Args:
        path: the output file.
        text: its contents.
        make_parents: create missing folders.
    Returns:
        The path written.
    """
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"), make_parents)


def save_artifact(path: str | Path, kind: str, payload: dict, config: dict, make_parents: bool = False) -> Path:
    """Write an artifact atomically, with the hashes of its config and of its payload.

    Args:
        path: the file.
        kind: the artifact kind (gait_library, certificate, awaf, plan, execution, ...).
        payload: the data.
        config: the inputs it was computed from (their hash is the cache key).
        make_parents: create missing folders (the cache).
    Returns:
        The path written.
    """
    payload = json.loads(json.dumps(payload, default=_default))  # the form a reader sees
    doc = {"kind": kind, "version": SCHEMA_VERSION, "created_with": f"driftless {__version__}",
           "config": config, "config_hash": content_hash(config), "payload_hash": content_hash(payload),
           "payload": payload}
    return atomic_write_text(path, json.dumps(doc, indent=1, default=_default) + "\n", make_parents)


def load_artifact(path: str | Path, kind: str, verify: bool = False) -> dict:
    """Load and check an artifact.

    Args:
        path: the file.
        kind: the expected kind.
        verify: also require the recorded payload and config hashes and check them (an edited or
            damaged file is detected, never trusted).
    Returns:
        The artifact document (kind, version, config, payload, ...).
    Raises:
        ConfigError: a missing or unreadable file, a wrong kind or version, or (verify) a payload
            that does not match its hash.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file" if not p.exists() else f"{p}: not a file", str(p))
    try:
        doc = json.loads(p.read_bytes().decode("utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: not a valid JSON artifact ({exc})", str(p)) from None
    if not isinstance(doc, dict) or doc.get("kind") != kind:
        got = doc.get("kind") if isinstance(doc, dict) else type(doc).__name__
        raise ConfigError(f"{p}: expected a '{kind}' artifact, got {got!r}", str(p))
    if doc.get("version") != SCHEMA_VERSION:
        raise ConfigError(f"{p}: artifact version {doc.get('version')!r} is not {SCHEMA_VERSION}", str(p))
    if "payload" not in doc or "config" not in doc:
        raise ConfigError(f"{p}: malformed artifact (no payload or config)", str(p))
    if verify and doc.get("payload_hash") != content_hash(doc["payload"]):
        raise ConfigError(f"{p}: the payload does not match its recorded hash (edited or damaged)", str(p))
    if verify and doc.get("config_hash") != content_hash(doc["config"]):
        raise ConfigError(f"{p}: the config does not match its recorded hash (edited or damaged)", str(p))
    return doc
