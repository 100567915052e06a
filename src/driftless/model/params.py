"""RobotParams: the physical parameters of the 9-DoF biped, within a stated physical envelope.

Defaults are docs/architecture.md §2 (RABBIT-like masses in 3D, 32 kg). Every number must be finite
and inside the envelope below (inclusive bounds); outside it the dynamics, the gait optimiser or the
integrators stop meaning anything, so the value is refused with a message naming the field:

| field | envelope |
|---|---|
| femur_length, tibia_length | [0.05, 2] m |
| femur_mass, tibia_mass, torso_mass | [0.01, 500] kg |
| *_inertia (each principal moment) | [1e-6, 100] kg m^2, and the triangle inequality |
| *_com_fraction | [0, 1] |
| torso_com_height | [0, 2] m |
| hip_width | [0, 1] m |
| gravity | [0.1, 50] m/s^2 |
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from ..schema import Section, bounded, load_dataclass, read_toml

_LENGTH = (0.05, 2.0)
_MASS = (0.01, 500.0)
_INERTIA = (1e-6, 100.0)


def _inertia(prefix: str, name: str, values: tuple[float, float, float]):
    a, b, c = values
    if a + b < c or b + c < a or a + c < b:
        raise ConfigError(
            f"{prefix}{name}: principal inertias {list(values)} violate the triangle inequality "
            "(each must be at most the sum of the other two)", prefix + name, values)


@dataclass(frozen=True)
class RobotParams(Section):
    """Physical parameters of the 9-DoF biped (docs/architecture.md §2).

    Inertias are principal moments (roll, pitch, yaw) about each body's CoM in kg m^2. The pelvis
    mass is lumped into the torso; the pelvis centre lies ``hip_width/2`` to the right of the left
    hip. Femur and tibia CoMs lie at ``*_com_fraction`` of the link from the proximal joint of the
    stance chain (0.5 = mid-link). Lengths in m, masses in kg, gravity in m/s^2.
    """

    femur_length: float = bounded(0.4, *_LENGTH)
    femur_mass: float = bounded(6.8, *_MASS)
    femur_inertia: tuple[float, float, float] = bounded((0.47, 0.47, 0.02), *_INERTIA)
    femur_com_fraction: float = bounded(0.5, 0.0, 1.0)
    tibia_length: float = bounded(0.4, *_LENGTH)
    tibia_mass: float = bounded(3.2, *_MASS)
    tibia_inertia: tuple[float, float, float] = bounded((0.20, 0.20, 0.01), *_INERTIA)
    tibia_com_fraction: float = bounded(0.5, 0.0, 1.0)
    torso_mass: float = bounded(12.0, *_MASS)
    torso_com_height: float = bounded(0.24, 0.0, 2.0)
    torso_inertia: tuple[float, float, float] = bounded((1.33, 1.33, 0.30), *_INERTIA)
    hip_width: float = bounded(0.20, 0.0, 1.0)
    gravity: float = bounded(9.81, 0.1, 50.0)

    def check(self, prefix: str = ""):
        """The triangle inequality of each body's principal inertias.

        Args:
            prefix: prepended to field names in messages.
        """
        for n in ("femur_inertia", "tibia_inertia", "torso_inertia"):
            _inertia(prefix, n, getattr(self, n))

    @property
    def total_mass(self) -> float:
        """Mass of the whole robot (kg)."""
        return self.torso_mass + 2 * (self.femur_mass + self.tibia_mass)

    @property
    def leg_length(self) -> float:
        """Femur plus tibia (m)."""
        return self.femur_length + self.tibia_length

    @classmethod
    def from_toml(cls, path: str | Path) -> "RobotParams":
        """Parameters from a TOML file: a bare table or a [robot] table.

        Args:
            path: the TOML file.
        Returns:
            RobotParams.
        Raises:
            ConfigError: naming the file, the field and the value.
        """
        data = read_toml(path)
        if set(data) == {"robot"} and isinstance(data["robot"], dict):
            data = data["robot"]
        try:
            return load_dataclass(cls, data)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}", exc.field, exc.value) from None


def perturbed(params: RobotParams, mass_error: float, length_error: float, rng) -> RobotParams:
    """A plant near ``params``: each body's mass (femur, tibia, torso) times U[1 - mass_error,
    1 + mass_error], each length (femur, tibia, torso CoM height, hip width) times U[1 -
    length_error, 1 + length_error], inertias times (mass factor) (length factor)^2 and CoMs at the
    same fractions of their links. Both legs get the same factors (the model's legs are one set of
    parameters).

    Args:
        params: the nominal robot.
        mass_error, length_error: the relative half-widths (0 <= F < 1).
        rng: a numpy Generator (the draws, in the order above).
    Returns:
        RobotParams.
    Raises:
        ConfigError: an error outside [0, 1), or a plant outside the physical envelope.
    """
    for name, v in (("mass_error", mass_error), ("length_error", length_error)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < 1:
            raise ConfigError(f"{name}: expected a fraction in [0, 1), got {v!r}", name, v)
    m = [float(x) for x in rng.uniform(1 - mass_error, 1 + mass_error, 3)]
    ln = [float(x) for x in rng.uniform(1 - length_error, 1 + length_error, 4)]
    p = params

    def inertia(i, a, b):
        return tuple(float(x) * a * b * b for x in i)
    out = dataclasses.replace(
        p, femur_mass=p.femur_mass * m[0], tibia_mass=p.tibia_mass * m[1], torso_mass=p.torso_mass * m[2],
        femur_length=p.femur_length * ln[0], tibia_length=p.tibia_length * ln[1],
        torso_com_height=p.torso_com_height * ln[2], hip_width=p.hip_width * ln[3],
        femur_inertia=inertia(p.femur_inertia, m[0], ln[0]), tibia_inertia=inertia(p.tibia_inertia, m[1], ln[1]),
        torso_inertia=inertia(p.torso_inertia, m[2], ln[2]))
    out.validate("plant.")
    return out
