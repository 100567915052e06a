import subprocess
import sys

import pytest

from driftless.model.params import RobotParams
from driftless.model.urdf import load_robot
from driftless.errors import ConfigError


def write(tmp_path, text):
    p = tmp_path / "robot.toml"
    p.write_text(text)
    return p


def test_defaults_are_design_values():
    p = RobotParams()
    assert p.total_mass == pytest.approx(32.0)
    assert (p.femur_length, p.tibia_length, p.hip_width) == (0.4, 0.4, 0.2)


def test_toml_roundtrip(tmp_path):
    p = load_robot(write(tmp_path, "femur_mass = 7.0\nhip_width = 0.25\n"))
    assert p.femur_mass == 7.0 and p.hip_width == 0.25 and p.tibia_mass == 3.2


@pytest.mark.parametrize("text, field, value", [
    ("femur_mass = -1.0", "femur_mass", -1.0),
    ("tibia_length = 0.0", "tibia_length", 0.0),
    ("hip_width = -0.1", "hip_width", -0.1),
    ("torso_inertia = [1.0, 1.0, 3.0]", "torso_inertia", (1.0, 1.0, 3.0)),
    ("femur_inertia = [0.1, -0.1, 0.1]", "femur_inertia", (0.1, -0.1, 0.1)),
    ("femur_masss = 6.0", "femur_masss", 6.0),
    ('torso_mass = "heavy"', "torso_mass", "heavy"),
    ("tibia_inertia = [0.1, 0.1]", "tibia_inertia", [0.1, 0.1]),
])
def test_bad_params_name_field_and_value(tmp_path, text, field, value):
    with pytest.raises(ConfigError) as e:
        load_robot(write(tmp_path, text))
    assert e.value.field == field
    assert field in str(e.value)
    assert str(value if not isinstance(value, tuple) else list(value)).split(",")[0].strip("[(") in str(e.value)


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_robot(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_robot(write(tmp_path, "femur_mass = = 3"))


def test_cli_bad_params_one_line_exit_2(tmp_path):
    p = write(tmp_path, "femur_mass = -2.0\n")
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "urdf", "--robot", str(p), "--out",
                        str(tmp_path / "x.urdf")], capture_output=True, text=True)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and "femur_mass" in lines[0] and "-2.0" in lines[0]
    assert "Traceback" not in r.stderr
