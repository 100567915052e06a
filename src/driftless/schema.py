"""Typed, range-checked settings: the one validation style of every configuration dataclass.

A settings class is a frozen dataclass deriving from ``Section``. Each number declares its range
once, with ``bounded(default, lo, hi)``; ``Section.validate`` checks types, finiteness and ranges of
every field (element-wise for tuples) and then the class's own cross-field rules (``check``).
``load_dataclass`` builds one from a TOML/JSON table, rejecting unknown keys and wrong types with a
``ConfigError`` that names the field and the value. Floats must always be finite; ``float | None``
fields accept None (JSON null; TOML has none, so leaving the key out gives the default).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import tomllib
import types
import typing
from dataclasses import field
from pathlib import Path

from .errors import ConfigError, shown

SEED_MAX = 2 ** 32 - 1  # numpy seeds: any integer in [0, 2^32)


def bounded(default, lo=None, hi=None, *, lo_open: bool = False, hi_open: bool = False):
    """A dataclass field with a declared range.

    Args:
        default: the default value (a number or a tuple of numbers).
        lo, hi: inclusive bounds (None: unbounded on that side; floats are still required finite).
        lo_open, hi_open: make the bound exclusive.
    Returns:
        A ``dataclasses.field`` carrying the range in its metadata.
    """
    kw = {"default_factory": (lambda: default)} if isinstance(default, (list, dict)) else {"default": default}
    return field(metadata={"range": (lo, hi, lo_open, hi_open)}, **kw)


def check_choice(name: str, value, choices):
    """Refuse a value that is not one of a setting's choices.

    Args:
        name: the setting, as messages name it (with its section's prefix).
        value: the value given; choices: the values it may take.
    Raises:
        ConfigError: naming the setting, the choices and the value.
    """
    if value not in choices:
        raise ConfigError(f"{name}: expected one of {tuple(choices)}, got {value!r}", name, value)


def required(lo=None, hi=None, *, lo_open: bool = False, hi_open: bool = False):
    """A dataclass field with no default (a table must give it) and a declared range.

    Args:
        lo, hi, lo_open, hi_open: as ``bounded``.
    Returns:
        A ``dataclasses.field`` carrying the range in its metadata.
    """
    return field(metadata={"range": (lo, hi, lo_open, hi_open)})


def _range_text(lo, hi, lo_open, hi_open) -> str:
    if lo is not None and hi is not None:
        return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    return f"{'<' if hi_open else '<='} {hi:g}"


def _check_value(name: str, value, rng):
    if value is None or isinstance(value, (bool, str)):
        return
    if isinstance(value, (tuple, list)):
        for i, v in enumerate(value):
            _check_value(f"{name}[{i}]", v, rng)
        return
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{name}: must be a finite number, got {shown(value)}", name, value)
    if rng is None:
        return
    lo, hi, lo_open, hi_open = rng
    bad = (lo is not None and (value <= lo if lo_open else value < lo)) or \
          (hi is not None and (value >= hi if hi_open else value > hi))
    if bad:
        raise ConfigError(f"{name}: must lie in {_range_text(*rng)}, got {shown(value)}", name, value)


@contextlib.contextmanager
def _field(name: str):
    """Errors inside a field (an element of a tuple) name the field itself; in a nested table,
    the key within it (``start.y``)."""
    try:
        yield
    except ConfigError as exc:
        inner = isinstance(exc.field, str) and exc.field.startswith(name + ".")
        if exc.field != name and not inner:
            raise ConfigError(str(exc), name, exc.value) from None
        raise


class Section:
    """Base of every settings dataclass: declared ranges, cross-field rules, dict round trip."""

    def validate(self, prefix: str = ""):
        """Check every field's type, finiteness and declared range, then ``check``.

        Args:
            prefix: prepended to field names in messages (e.g. "fit." or "[fit] ").
        Raises:
            ConfigError: naming the first bad field and its value.
        """
        hints = typing.get_type_hints(type(self))
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            with _field(prefix + f.name):
                _check_type(prefix + f.name, value, hints[f.name])
                _check_value(prefix + f.name, value, f.metadata.get("range"))
        self.check(prefix)

    def check(self, prefix: str = ""):
        """Cross-field rules of the section (none by default).

        Args:
            prefix: as in ``validate``.
        """

    def to_dict(self) -> dict:
        """The settings as a JSON/TOML-friendly dict (tuples become lists, None values left out).

        Returns:
            dict of field name to value.
        """
        return {k: v for k, v in dataclass_dict(self).items() if v is not None}

    @classmethod
    def from_dict(cls, data: dict, prefix: str = ""):
        """Checked construction from a table (unknown keys, types, ranges, cross-field rules).

        Args:
            data: field name to value.
            prefix: as in ``validate``.
        Returns:
            An instance of the class.
        """
        return load_dataclass(cls, data, prefix)


def _optional_inner(typ):
    """T for ``T | None`` / ``Optional[T]``, else None."""
    if typing.get_origin(typ) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(typ) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(typ)) == 2:
            return args[0]
    return None


def _check_type(name: str, value, typ):
    inner = _optional_inner(typ)
    if inner is not None:
        return None if value is None else _check_type(name, value, inner)
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name}: expected a number, got {shown(value)}", name, value)
        return float(value)
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name}: expected an integer, got {shown(value)}", name, value)
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name}: expected true or false, got {shown(value)}", name, value)
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name}: expected a string, got {shown(value)}", name, value)
        return value
    if typing.get_origin(typ) is tuple:
        args = typing.get_args(typ)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name}: expected a list, got {shown(value)}", name, value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_check_type(f"{name}[{i}]", v, args[0]) for i, v in enumerate(value))
        if len(value) != len(args):
            what = "numbers" if all(a is float for a in args) else "values"
            raise ConfigError(f"{name}: expected a list of {len(args)} {what}, got {shown(value)}", name, value)
        return tuple(_check_type(f"{name}[{i}]", v, a) for i, (v, a) in enumerate(zip(value, args)))
    if typ is dict:  # a table checked by its reader (e.g. an obstacle's motion, by its kind)
        if not isinstance(value, dict):
            raise ConfigError(f"{name}: expected a table, got {shown(value)}", name, value)
        return value
    if dataclasses.is_dataclass(typ):
        if isinstance(value, typ):  # already built (and checked) from its table
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{name}: expected a table, got {shown(value)}", name, value)
        return load_dataclass(typ, value, prefix=f"{name}.")
    raise TypeError(f"unsupported config type {typ} for {name}")


def load_dataclass(cls, data: dict, prefix: str = ""):
    """Build dataclass ``cls`` from a dict, rejecting unknown keys, wrong types and bad ranges.

    Args:
        cls: a dataclass (a ``Section`` is validated after construction).
        data: field name to value, e.g. a TOML table.
        prefix: prepended to field names in messages.
    Returns:
        The instance.
    Raises:
        ConfigError: naming the field and the value.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix or 'config'}: expected a table, got {shown(data)}", prefix, data)
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if f.init]
    names = {f.name for f in fields}
    for key in data:
        if key not in names:
            raise ConfigError(
                f"{prefix}{key} = {shown(data[key])}: unknown key (known: {', '.join(sorted(names))})",
                prefix + key, data[key]
            )
    for f in fields:
        if f.name not in data and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{prefix}{f.name}: missing key", prefix + f.name)
    kwargs = {}
    for k, v in data.items():
        with _field(prefix + k):
            kwargs[k] = _check_type(prefix + k, v, hints[k])
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(prefix)
    return obj


def dataclass_dict(obj) -> dict:
    """A config dataclass as a JSON/TOML-friendly dict (tuples become lists).

    Args:
        obj: a dataclass instance with plain fields.
    Returns:
        dict of field name to value.
    """
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(obj).items()}


def read_toml(path: str | Path) -> dict:
    """Read a TOML file.

    Args:
        path: the file.
    Returns:
        The parsed table.
    Raises:
        ConfigError: a missing file, a folder, a file that is not UTF-8, or a syntax error, naming
            the file.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file" if not p.exists() else f"{p}: not a file", str(p))
    try:
        return tomllib.loads(p.read_bytes().decode("utf-8-sig"))  # (a byte-order mark is dropped)
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text (byte {exc.start}); TOML files must be UTF-8", str(p)) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: invalid TOML: {exc}{_looks_like(p)}", str(p)) from None


def _looks_like(p: Path) -> str:
    """What a file that is not TOML seems to be, for the message ("" when it is not clear)."""
    head = p.read_bytes()[:200].decode("utf-8", "replace").lstrip("\ufeff \t\r\n")
    if head.startswith("<"):
        kind = "an MJCF (MuJoCo) model" if "<mujoco" in head else "a URDF" if "<robot" in head else "XML"
        return f" (the file looks like {kind}, not TOML)"
    if head.startswith(("{", "[{", "[\n")) and not head.startswith("[[") and "=" not in head.split("\n")[0]:
        return " (the file looks like JSON, not TOML)"
    return ""


def memory_limit_bytes() -> int:
    """The most memory one computation may plan to allocate: half of the physical memory, or
    ``$DRIFTLESS_MAX_MEMORY_GB`` when set.

    Returns:
        bytes.
    """
    env = os.environ.get("DRIFTLESS_MAX_MEMORY_GB")
    if env:
        try:
            return int(float(env) * 2 ** 30)
        except ValueError:
            raise ConfigError(f"DRIFTLESS_MAX_MEMORY_GB: expected a number, got {shown(env)}") from None
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError):
        return 8 * 2 ** 30


def check_memory(what: str, nbytes: float, hint: str = ""):
    """Refuse a computation whose estimated memory exceeds ``memory_limit_bytes``.

    Args:
        what: names the computation in the message.
        nbytes: the estimate (bytes).
        hint: what to change, appended to the message.
    Raises:
        ConfigError: with the estimate and the limit.
    """
    limit = memory_limit_bytes()
    if nbytes > limit:
        raise ConfigError(f"{what} would need about {nbytes / 2 ** 30:.3g} GiB of memory, more than the "
                          f"{limit / 2 ** 30:.3g} GiB allowed (half the machine's memory, or "
                          f"$DRIFTLESS_MAX_MEMORY_GB){'; ' + hint if hint else ''}", what, nbytes)
