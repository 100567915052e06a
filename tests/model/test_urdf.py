"""URDF as robot input: the round trip params -> URDF -> params, and foreign structures refused."""

import subprocess
import sys

import pytest

from driftless.errors import ConfigError
from driftless.model.params import RobotParams
from driftless.model.urdf import load_robot
from driftless.model.urdf import params_from_urdf, urdf_string

ODD = RobotParams(femur_length=0.437, tibia_length=0.391, femur_mass=7.3, torso_mass=15.3, hip_width=0.23,
                  tibia_com_fraction=0.41, femur_com_fraction=0.55, torso_com_height=0.27,
                  torso_inertia=(1.5, 1.4, 0.35))


@pytest.mark.parametrize("params", [RobotParams(), ODD], ids=["default", "odd"])
@pytest.mark.parametrize("side", [1, -1])
def test_round_trip(tmp_path, params, side):
    f = tmp_path / "r.urdf"
    f.write_text(urdf_string(params, side))
    assert params_from_urdf(f) == params == load_robot(f)


@pytest.mark.parametrize("edit, why", [
    (("q5_stance_hip_pitch", "hip_a"), "missing joint"),
    (('type="revolute"', 'type="prismatic"'), "prismatic"),
    (('<axis xyz="0.0 -1.0 0.0"/>', '<axis xyz="1.0 0.0 0.0"/>'), "axis"),
    (('ixy="0"', 'ixy="0.1"'), "products of inertia"),
    (("<robot", "<rob"), "XML"),
])
def test_foreign_urdf_is_refused(tmp_path, edit, why):
    f = tmp_path / "foreign.urdf"
    f.write_text(urdf_string(RobotParams()).replace(*edit, 1))
    with pytest.raises(ConfigError, match=why):
        params_from_urdf(f)


def test_cli_refuses_a_foreign_urdf_in_one_line(tmp_path):
    f = tmp_path / "foreign.urdf"
    f.write_text(urdf_string(RobotParams()).replace("q9_swing_knee", "q9_wheel"))
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "urdf", "--robot", str(f), "--out",
                        str(tmp_path / "x.urdf")], capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "q9_swing_knee" in r.stderr
    assert not (tmp_path / "x.urdf").exists()
