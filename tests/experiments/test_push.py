"""Pushes on the full-order model and the push test (push-recovery issue, part)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from driftless.config import ExecConfig
from driftless.control.full_order import Frame, FullOrderModel, Push
from driftless.errors import ConfigError
from driftless.experiments.push import push_study
from driftless.gaits import load_library


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def fo(model):
    return FullOrderModel(model)


def _walk(fo, lib, push, p=0):
    g = lib.gaits[p]
    return fo.stride(g, fo.initial_state(g, np.array(lib.reports[p].z_star)), push)


def test_a_zero_push_changes_nothing(fo, lib):
    """Splitting a phase at the push point and adding nothing leaves the stride as it was (to the
    integrator's tolerance)."""
    a, b = _walk(fo, lib, None), _walk(fo, lib, Push(0, 0.3, (0.0, 0.0)))
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-8 and np.max(np.abs(a.com_end - b.com_end)) < 1e-8


def test_the_jump_is_the_impulse_through_the_mass_matrix(model, fo, lib):
    """M(q) dqd = J_pelvis^T P, and the pelvis's velocity changes along P (positive work)."""
    g = lib.gaits[0]
    st = fo.initial_state(g, np.array(lib.reports[0].z_star))
    P = Push(0, 0.5, (2.0, -1.0))
    J = model.frame_jacobian(st.q, "pelvis")[:3, 3:]
    for frame, p_model in ((st.frame, [2.0, 1.0, 0.0]), (Frame(st.frame.p, False), [2.0, -1.0, 0.0])):
        assert frame.mirrored == (p_model[1] > 0)  # mirrored: world y is model -y
        dqd = P.velocity_jump(model, st.q, frame)
        assert np.allclose(model.mass_matrix(st.q) @ dqd, J.T @ np.array(p_model), atol=1e-12)
        assert float((J @ dqd) @ np.array(p_model)) > 0


@pytest.mark.parametrize("step", [0, 1])
def test_a_forward_push_speeds_the_stride_up_in_both_stances(fo, lib, step):
    """Mid-step, whichever stance (mirrored or not) it lands in, a forward push (along the
    heading) ends the stride with a larger theta' than no push, and a backward one with less."""
    base = _walk(fo, lib, None)
    fwd, back = _walk(fo, lib, Push(step, 0.5, (1.0, 0.0))), _walk(fo, lib, Push(step, 0.5, (-1.0, 0.0)))
    assert fwd.z_next[1] > base.z_next[1] + 5e-4 and back.z_next[1] < base.z_next[1] - 5e-4


def test_push_study_counts_and_recovers(model, lib):
    """A small push: no fall, and the walk returns to z* (the gait is stable)."""
    res = push_study(model.params, lib.gaits[0], ExecConfig(), lib.reports[0].z_star, "R1", 0.5, phases=2,
                     directions=2, strides=6, progress=False)
    s = res.summary()
    assert s["trials"] == 4 and s["falls"] == 0 and 0 < s["worst_dz"] < 0.05
    assert s["not_recovered"] == 0 and 1 <= s["recovered_strides"] <= 6
    bigger = push_study(model.params, lib.gaits[0], ExecConfig(), lib.reports[0].z_star, "R1", 1.0, phases=2,
                        directions=2, strides=6, progress=False).summary()
    assert bigger["worst_dz"] > s["worst_dz"]


@pytest.mark.parametrize("kw", [dict(phases=0), dict(directions=-1), dict(strides=True), dict(impulse_ns=-1.0),
                                dict(impulse_ns=float("nan"))])
def test_bad_push_settings_are_config_errors(model, lib, kw):
    args = dict(impulse_ns=1.0, phases=2, directions=2, strides=2) | kw
    with pytest.raises(ConfigError):
        push_study(model.params, lib.gaits[0], ExecConfig(), lib.reports[0].z_star, "R1", args.pop("impulse_ns"),
                   progress=False, **args)


def test_cli_push_json_keys():
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "push", "--primitive", "R2", "--impulse-ns", "0.5",
                        "--phases", "1", "--directions", "2", "--strides", "3", "--json", "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"trials", "falls", "worst_dz", "recovered_strides"} <= set(d) and d["trials"] == 2


@pytest.mark.parametrize("argv", [["--primitive", "R9", "--impulse-ns", "1"], ["--primitive", "R1", "--impulse-ns", "-2"],
                                  ["--primitive", "R1", "--impulse-ns", "1", "--phases", "0"]])
def test_cli_push_bad_input_exits_2(argv):
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "push", "--quiet", *argv], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
