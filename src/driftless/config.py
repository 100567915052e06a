"""Typed configuration: dataclasses loaded from TOML with strict validation.

Every number a user may change lives here (DESIGN §7). ``load_dataclass`` rejects unknown keys and
wrong types with a ConfigError that names the field and the value; each dataclass's ``validate``
checks physical sense (positive masses, inertia triangle inequality, ...).
"""

from __future__ import annotations

import dataclasses
import tomllib
import typing
from dataclasses import dataclass
from pathlib import Path

from .errors import ConfigError


def _check_type(name: str, value, typ):
    origin = typing.get_origin(typ)
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name}: expected a number, got {value!r}", name, value)
        return float(value)
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name}: expected an integer, got {value!r}", name, value)
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name}: expected true or false, got {value!r}", name, value)
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name}: expected a string, got {value!r}", name, value)
        return value
    if origin is tuple:
        args = typing.get_args(typ)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name}: expected a list, got {value!r}", name, value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_check_type(f"{name}[{i}]", v, args[0]) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{name}: expected {len(args)} values, got {value!r}", name, value)
        return tuple(_check_type(f"{name}[{i}]", v, a) for i, (v, a) in enumerate(zip(value, args)))
    if dataclasses.is_dataclass(typ):
        if not isinstance(value, dict):
            raise ConfigError(f"{name}: expected a table, got {value!r}", name, value)
        return load_dataclass(typ, value, prefix=f"{name}.")
    raise TypeError(f"unsupported config type {typ} for {name}")


def load_dataclass(cls, data: dict, prefix: str = ""):
    """Build dataclass ``cls`` from a dict, rejecting unknown keys and wrong types."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            raise ConfigError(
                f"{prefix}{key} = {data[key]!r}: unknown key (known: {', '.join(sorted(names))})",
                prefix + key, data[key]
            )
    kwargs = {k: _check_type(prefix + k, v, hints[k]) for k, v in data.items()}
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(prefix)
    return obj


def dataclass_dict(obj) -> dict:
    """A config dataclass as a JSON/TOML-friendly dict (tuples become lists)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(obj).items()}


def read_toml(path: str | Path) -> dict:
    """Read a TOML file; a missing file or a syntax error is a ConfigError naming the file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file", str(p))
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: invalid TOML: {exc}", str(p)) from None


def _positive(prefix: str, obj, *names: str):
    for n in names:
        v = getattr(obj, n)
        if not v > 0:
            raise ConfigError(f"{prefix}{n}: must be positive, got {v!r}", prefix + n, v)


def _inertia(prefix: str, name: str, values: tuple[float, float, float]):
    a, b, c = values
    if min(values) <= 0:
        raise ConfigError(f"{prefix}{name}: principal inertias must be positive, got {list(values)}",
                          prefix + name, values)
    if a + b < c or b + c < a or a + c < b:
        raise ConfigError(
            f"{prefix}{name}: principal inertias {list(values)} violate the triangle inequality "
            "(each must be at most the sum of the other two)", prefix + name, values)


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of the 9-DoF biped (DESIGN §2 defaults, RABBIT-like masses in 3D).

    Inertias are principal moments (roll, pitch, yaw) about each body's CoM in kg m^2. The pelvis
    mass is lumped into the torso; the pelvis centre lies ``hip_width/2`` to the right of the left
    hip. Femur and tibia CoMs lie at ``*_com_fraction`` of the link from the proximal joint of the
    stance chain (0.5 = mid-link).
    """

    femur_length: float = 0.4
    femur_mass: float = 6.8
    femur_inertia: tuple[float, float, float] = (0.47, 0.47, 0.02)
    femur_com_fraction: float = 0.5
    tibia_length: float = 0.4
    tibia_mass: float = 3.2
    tibia_inertia: tuple[float, float, float] = (0.20, 0.20, 0.01)
    tibia_com_fraction: float = 0.5
    torso_mass: float = 12.0
    torso_com_height: float = 0.24
    torso_inertia: tuple[float, float, float] = (1.33, 1.33, 0.30)
    hip_width: float = 0.20
    gravity: float = 9.81

    def validate(self, prefix: str = ""):
        _positive(prefix, self, "femur_length", "femur_mass", "tibia_length", "tibia_mass",
                  "torso_mass", "gravity")
        if self.hip_width < 0:
            raise ConfigError(f"{prefix}hip_width: must be >= 0, got {self.hip_width!r}",
                              prefix + "hip_width", self.hip_width)
        if self.torso_com_height < 0:
            raise ConfigError(f"{prefix}torso_com_height: must be >= 0, got {self.torso_com_height!r}",
                              prefix + "torso_com_height", self.torso_com_height)
        for n in ("femur_com_fraction", "tibia_com_fraction"):
            v = getattr(self, n)
            if not 0.0 <= v <= 1.0:
                raise ConfigError(f"{prefix}{n}: must lie in [0, 1], got {v!r}", prefix + n, v)
        for n in ("femur_inertia", "tibia_inertia", "torso_inertia"):
            _inertia(prefix, n, getattr(self, n))

    @property
    def total_mass(self) -> float:
        return self.torso_mass + 2 * (self.femur_mass + self.tibia_mass)

    def to_dict(self) -> dict:
        return dataclass_dict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "RobotParams":
        return load_dataclass(cls, data)

    @classmethod
    def from_toml(cls, path: str | Path) -> "RobotParams":
        data = read_toml(path)
        # allow either a bare table or a [robot] table
        if set(data) == {"robot"} and isinstance(data["robot"], dict):
            data = data["robot"]
        try:
            return load_dataclass(cls, data)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}", exc.field, exc.value) from None


def load_robot(path: str | Path | None) -> RobotParams:
    """RobotParams from a TOML file, or the defaults when ``path`` is None."""
    return RobotParams() if path is None else RobotParams.from_toml(path)
