import numpy as np
from matplotlib.figure import Figure

from driftless.planning.environment import load_environment
from driftless.viz.fig5 import plot_plan
from driftless.viz.figure import FigureResult as PlanFigure
from driftless.planning.rrt import PlannerConfig, plan

from tests.planning.conftest import ENV_DIR, Unicycle


def test_fig5_png(tmp_path):
    env = load_environment(ENV_DIR / "fig5.toml")
    p = plan(env, Unicycle(15.0), np.zeros(2), PlannerConfig(max_iter=2000))
    com = p.poses[:, :2] + 0.01
    out = plot_plan(env, p, com=com)
    assert isinstance(out, PlanFigure) and isinstance(out.fig, Figure)
    lines = {line.get_label(): line for line in out.ax.get_lines()}
    plan_line = lines[f"plan ({p.strides} strides)"]
    assert plan_line.get_markeredgecolor() == "r" and plan_line.get_linestyle() == "None"
    np.testing.assert_allclose(plan_line.get_xydata(), p.poses[:, :2])
    assert lines["executed CoM"].get_color() == "b"
    assert len(lines[f"RRT ({p.nodes} nodes)"].get_xdata()) == p.nodes
    assert len(out.ax.patches) >= 2 * len(env.obstacles) + 2  # obstacles, inflations, bounds, goal
    path = out.save(tmp_path / "fig5.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_environment_only(tmp_path):
    env = load_environment(ENV_DIR / "maze.toml")
    out = plot_plan(env)
    assert out.save(tmp_path / "maze.png").stat().st_size > 1000
