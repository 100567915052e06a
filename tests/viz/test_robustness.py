"""The robustness figures: the polar plot of the largest survivable push."""

import numpy as np

from driftless.experiments.push import SurvivablePush
from driftless.viz.robustness import plot_survivable_push


def test_polar_plot_draws_each_primitive_closed_and_to_scale(tmp_path):
    a = SurvivablePush("R1", (0.0, 90.0, 180.0, 270.0), (6.0, 5.0, 3.5, 5.0), 4, 3, 10.0, 0.5)
    b = SurvivablePush("R2", a.directions_deg, (7.0, 4.5, 3.0, 5.5), 4, 3, 10.0, 0.5)
    out = plot_survivable_push([a, b], tmp_path / "polar.png")
    assert (tmp_path / "polar.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = out.ax.get_lines()
    assert [ln.get_label() for ln in lines] == ["R1", "R2"]
    for ln, res in zip(lines, (a, b)):
        th, r = ln.get_xdata(), ln.get_ydata()
        assert np.allclose(th[:-1], np.radians(res.directions_deg)) and th[-1] == th[0]  # closed curve
        assert list(r[:-1]) == list(res.survivable_ns) and r[-1] == r[0]
    assert out.ax.get_ylim() == (0.0, 10.0) and out.ax.get_theta_offset() == np.pi / 2  # forward is up
