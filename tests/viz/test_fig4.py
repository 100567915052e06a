"""Fig. 4: error vs stride for one sequence."""

from matplotlib.colors import to_rgb

from driftless.experiments.drift import drift_study
from driftless.viz.fig4 import plot_drift


def test_fig4_png(tmp_path, exact, nwa, awaf):
    r = drift_study(exact, nwa, awaf, exact.fixed_points[0], n_sequences=3, length=30, seed=1)
    out = plot_drift(r, sequence=2, path=tmp_path / "fig4.png")
    data = (tmp_path / "fig4.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert out.ax.get_yscale() == "log"
    nwa_line, awaf_line = out.ax.get_lines()
    assert nwa_line.get_label() == "NWA" and awaf_line.get_label() == "AWAF"
    assert to_rgb(nwa_line.get_color())[2] > 0.5 and to_rgb(awaf_line.get_color())[0] > 0.5  # blue, red
    assert list(nwa_line.get_xdata()) == list(range(1, 31))
    assert (nwa_line.get_ydata() == r.nwa_errors[2, 1:]).all()
