"""``driftless reproduce``: every stage, the paper's figures, and a report (Markdown and HTML).

Everything in the report comes from this run (or from fresh cached artifacts of the same inputs);
the paper's numbers are quoted beside ours for comparison only.
"""

from __future__ import annotations

import html
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path


import numpy as np

from .. import __version__
from ..artifacts import atomic_write_text
from ..viz.figure import format_length
from ..viz.robustness import plot_survivable_push
from ..viz.fig5 import plot_plan
from ..viz.fig3 import plot_fig3
from ..viz.fig4 import plot_drift
from ..viz.moving import plot_moving
from ..viz.robustness import plot_robustness

# Every file ``reproduce`` writes in its folder (the report, its figures, the 3D replay).
REPORT_FILES = ("report.md", "report.html", "walk.html", "fig3.png", "fig4.png", "fig5.png", "fig5_nwa.png",
                "fig5_mujoco.png", "fig5_pushed.png", "robustness.png", "push_polar.png", "moving.png")

PAPER_TABLE_I = {"nwa": (0.6658, 0.4692, 0.0444, 2.1335), "awaf": (0.0047, 0.0026, 0.0005, 0.0104)}
PAPER_FIG5 = {"awaf_final_drift_m": 0.00340, "strides": 85, "ref2_drift_m": 2.59, "ref3_drift_m": 1.20}


_CSS = """
body { font-family: system-ui, sans-serif; line-height: 1.45; margin: 0; color: #222; }
main { max-width: 72rem; margin: auto; padding: 1rem 1.5rem 3rem; }
nav { background: #f4f6f8; padding: .5rem 1rem; border-radius: 4px; }
nav ol { margin: .2rem 0; columns: 2; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.25rem; margin-top: 2rem; border-bottom: 1px solid #ddd; }
.table { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; font-size: .82rem; margin: .5rem 0; }
td, th { border: 1px solid #bbb; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; font-weight: 600; }
td:first-child, th:first-child { text-align: left; }
figure { margin: 1rem 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: .9rem; color: #444; }
iframe.replay { width: 100%; height: 32rem; border: 1px solid #ccc; }
"""


@dataclass
class Report:
    """Blocks of (kind, content): ("h", text), ("p", text), ("table", (header, rows)),
    ("img", (path, caption)), ("replay", (path, caption)): a 3D replay page, embedded in the HTML."""

    blocks: list = field(default_factory=list)

    def h(self, text):
        """A section heading."""
        self.blocks.append(("h", text))

    def p(self, text):
        """A paragraph."""
        self.blocks.append(("p", text))

    def table(self, header, rows):
        """A table: its header and rows."""
        self.blocks.append(("table", (header, rows)))

    def img(self, path, caption):
        """A figure: its file (beside the report) and caption."""
        self.blocks.append(("img", (path, caption)))

    def replay(self, path, caption):
        """An embedded 3D replay page and its caption."""
        self.blocks.append(("replay", (path, caption)))

    def markdown(self) -> str:
        """The report as Markdown."""
        out = []
        for kind, c in self.blocks:
            if kind == "h":
                out.append(f"## {c}\n")
            elif kind == "p":
                out.append(c + "\n")
            elif kind == "table":
                head, rows = c
                out.append("| " + " | ".join(head) + " |")
                out.append("|" + "---|" * len(head))
                out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
                out.append("")
            elif kind == "img":
                out.append(f"![{c[1]}]({c[0]})\n\n*{c[1]}*\n")
            elif kind == "replay":
                out.append(f"[3D replay: {c[0]}]({c[0]}): *{c[1]}*\n")
        return "# driftless: reproduction of the paper\n\n" + "\n".join(out)

    def html(self) -> str:
        """The report as one HTML page: contents, sections, tables, numbered figures with captions
        (the figure files beside it) and the embedded 3D replay."""
        e = html.escape
        heads = [c for kind, c in self.blocks if kind == "h"]
        out = ["<!doctype html><html lang='en'><head><meta charset='utf-8'>",
               "<meta name='viewport' content='width=device-width, initial-scale=1'>",
               f"<title>driftless report</title><style>{_CSS}</style></head><body><main>",
               "<h1>driftless: reproduction of the paper</h1>",
               "<nav><b>Contents</b><ol>" + "".join(f"<li><a href='#s{i}'>{e(h)}</a></li>" for i, h in enumerate(heads))
               + "</ol></nav>"]
        n_head = n_fig = 0
        for kind, c in self.blocks:
            if kind == "h":
                out.append(f"<h2 id='s{n_head}'>{e(c)}</h2>")
                n_head += 1
            elif kind == "p":
                out.append(f"<p>{e(c)}</p>")
            elif kind == "table":
                head, rows = c
                out.append("<div class='table'><table><tr>" + "".join(f"<th>{e(str(h))}</th>" for h in head) + "</tr>")
                out += ["<tr>" + "".join(f"<td>{e(str(x))}</td>" for x in r) + "</tr>" for r in rows]
                out.append("</table></div>")
            elif kind == "img":
                n_fig += 1
                out.append(f"<figure><a href='{e(c[0])}'><img src='{e(c[0])}' alt='{e(c[1])}'></a>"
                           f"<figcaption><b>Figure {n_fig}.</b> {e(c[1])} (<a href='{e(c[0])}'>{e(c[0])}</a>)"
                           "</figcaption></figure>")
            elif kind == "replay":
                n_fig += 1
                out.append(f"<figure><iframe class='replay' src='{e(c[0])}' title='3D replay'></iframe>"
                           f"<figcaption><b>Figure {n_fig}.</b> {e(c[1])} (<a href='{e(c[0])}'>open {e(c[0])} "
                           "on its own</a>)</figcaption></figure>")
        return "\n".join(out + ["</main></body></html>"])


def _f(x, n=4):
    return f"{x:.{n}f}"


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Everything the report shows, computed by ``Pipeline.reproduce``.

    robot: RobotParams; library: GaitLibrary; certificate: Certificate; awaf_build: AwafBuild;
    fit: the FitConfig of the default fits; drift, drift_paper: DriftResult of the default fits and
    of the paper's mode; env: the planning Environment; runs: {"awaf"/"nwa": (Plan, Execution or
    None)}; timings: stage name -> wall time (s); replay: the ``viz.replay.ReplayPage`` of the AWAF
    plan (None without one); curves: the ``RobustnessCurves`` (None when ``[report] trials = 0``
    or no plan was found); curves_skipped: why the curves are missing when they were asked for;
    mujoco: the ``MujocoStudy`` (None when ``[report] mujoco = false`` or no plan was found);
    polar: the ``SurvivablePush`` of each primitive (None when ``[report] polar_directions = 0``);
    moving: the ``MovingCurves`` (None when ``[report] moving_trials = 0``).
    """

    robot: object
    library: object
    certificate: object
    awaf_build: object
    fit: object
    drift: object
    drift_paper: object
    env: object
    runs: dict
    timings: dict
    replay: object = None
    curves: object = None
    curves_skipped: str = ""
    mujoco: object = None
    polar: object = None
    moving: object = None


def _bound(x: float, top: float) -> str:
    return "-" if not np.isfinite(x) else f"> {top:g}" if x > top else f"{x:.2f}"


def _push_section(rep: Report, r: Reproduction, out: Path):
    """The push-recovery section: the largest push each primitive survives, by direction."""
    first = r.polar[0]
    rep.h("Push recovery: the largest push each primitive survives")
    search = (f"by bisection on [0, {first.max_ns:g}] N s to {first.tol:g} N s" if first.search == "bisect" else
              f"scanned in steps of {first.tol:g} N s up to {first.max_ns:g} N s (every push up to it survived)")
    rep.p(f"An impulse on the pelvis at {first.phases} phases of a step (k / {first.phases} of its theta range), "
          f"then {first.strides} strides of the same primitive on the full-order model; the largest impulse with no "
          f"fall at any phase, {search} (driftless push runs one impulse at K phases and D directions).")
    rep.table(["primitive"] + [f"{d:.0f} deg" for d in first.directions_deg] + ["least [N s]"],
              [[s.primitive] + [f"{x:.2f}" for x in s.survivable_ns] + [f"{min(s.survivable_ns):.2f}"] for s in r.polar]
              + [[f"{s.primitive} bound"] + [_bound(x, s.max_ns) for x in s.bound_ns] + [""] for s in r.polar
                 if s.bound_ns])
    ratios = [x / b for s in r.polar for x, b in zip(s.survivable_ns, s.bound_ns) if np.isfinite(b) and b > 0]
    measured = (f" Where the bound is finite, the measured push here is {min(ratios):.2f}-{max(ratios):.2f} times it: "
                "the reaction within the step ([recovery]) re-targets the gait's constraints, so their bound does "
                "not hold the walker; where it falls short the walk fails in the steps after the push (a slip, a "
                "stance foot unloaded), not for want of the energy the bound counts."
                if ratios else "")
    rep.p("The bound (walk.bound): the largest push in that direction with which the gait's own zero dynamics "
          "still carries the robot over its stance toe, through the touchdown into the next step (the least "
          "over the phases); '-' where the push has no backward component." + measured + " Beyond what the "
          "re-targeted steps carry at the step's start, only a step that moves the toe behind it helps: the step "
          "back ([recovery] step_back, off by default and so not in this table; on our model and in MuJoCo; "
          "docs/push_recovery.md).")
    plot_survivable_push(r.polar).save(out / "push_polar.png")
    rep.img("push_polar.png", "Largest survivable push by direction (0 deg: forward, 90 deg: the robot's left)")


def _mujoco_section(rep: Report, r: Reproduction, out: Path):
    """The MuJoCo section: R1 against z*_1 and the rigid impact map, the plan open loop and replanned."""
    m = r.mujoco
    rep.h("Execution in MuJoCo: the same controller on an independent engine")
    rep.p("MuJoCo's free-floating biped with foot plates and soft contact (docs/mujoco.md); only the controller "
          "uses our model.")
    n = len(m.z_mujoco)
    rows = [["R1 strides from z*_1 without a fall", n, "-"]]
    if n:
        rows += [[f"R1 z after {n} strides (q1', theta')", f"({m.z_mujoco[-1, 0]:.4f}, {m.z_mujoco[-1, 1]:.4f})",
                  f"({m.z_star[0]:.4f}, {m.z_star[1]:.4f}) = z*_1"],
                 ["R1 stride time [s]", _f(m.stride_time_s, 3), _f(r.library.reports[0].stride_time_s, 3)],
                 ["max abs(qd 5 ms after touchdown - rigid map's qd+), median [rad/s]",
                  _f(float(np.median(m.impact_error)), 3), "0 (rigid impact)"]]
    ol = m.open_loop
    ex_model = r.runs["awaf"][1]
    rows.append(["AWAF plan open loop: strides, fell, final drift",
                 f"{ol.strides}, {ol.fell}, {format_length(ol.final_drift_m)}",
                 f"{ex_model.strides}, {ex_model.fell}, {format_length(ex_model.final_drift_m)} (the paper's fig5: 3.40 mm)"])
    ex = m.replanned
    rows.append(["AWAF plan replanned: strides, replans, reached goal, collision, fell",
                 f"{ex.strides}, {ex.replan_count}, {ex.reached_goal}, {ex.collision}, {ex.fell}", "-"])
    rep.table(["quantity", "MuJoCo", "our model"], rows)
    plot_plan(r.env, r.runs["awaf"][0], ex.path_xy, replans=list(ex.replans)).save(out / "fig5_mujoco.png")
    rep.img("fig5_mujoco.png", f"Fig. 5 in MuJoCo: the AWAF plan (red circles), the supervisor's {len(ex.replans)} "
            "replans (orange) and MuJoCo's executed CoM (blue)")


def _moving_section(rep: Report, r: Reproduction, out: Path):
    """The moving-obstacles section: success against the movers' speed and number, navigator
    against baseline."""
    m = r.moving
    rep.h("Walking among moving obstacles")
    rep.p(f"The scene '{m.scene}' walked from its start on the full-order model, {m.trials} trials a point (seed "
          f"{m.seed}; each trial draws where the movers start). Receding horizon: H strides over AWAF planned "
          "at every stride against the movers' predicted motion (driftless navigate). Baseline: the static RRT "
          "plan, replanned by the supervisor with each mover seen standing where it is. Success: the goal "
          f"reached with no collision and no fall. The straight gait walks at {m.robot_speed:.2f} m/s.")
    labels = {"horizon": "receding horizon", "replan": "static plan, replanned"}
    rows = []
    for policy in m.success_speed:
        rows += [[labels.get(policy, policy), f"every mover at {v:g} m/s", f"{100 * s:.0f} %", c]
                 for v, s, c in zip(m.speeds, m.success_speed[policy], m.collisions_speed[policy])]
        rows += [[labels.get(policy, policy), f"{n} mover{'' if n == 1 else 's'}", f"{100 * s:.0f} %", c]
                 for n, s, c in zip(m.counts, m.success_count[policy], m.collisions_count[policy])]
    rep.table(["policy", "movers", "success", "collisions"], rows)
    plot_moving(m).save(out / "moving.png")
    rep.img("moving.png", "Success rate against the movers' speed (left) and their number (right)")


def write_report(r: Reproduction, out_dir: str | Path) -> Path:
    """Write out_dir/report.md, report.html and the figures (Figs. 3-5, the robustness curves and
    the pushed walk, the survivable pushes, Fig. 5 in MuJoCo), each as a PNG file; the 3D replay
    (walk.html) is already there.

    Args:
        r: the results.
        out_dir: the folder (created).
    Returns:
        The path of report.md.
    """

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lib, cert, fc, env = r.library, r.certificate, r.fit, r.env
    rep = Report()
    rep.p(f"driftless {__version__}; Python {platform.python_version()} on {platform.machine()}, "
          f"{platform.processor() or 'CPU'}; generated {time.strftime('%Y-%m-%d %H:%M:%S')}. "
          "Every number below comes from this run.")
    rep.h("Model")
    rep.p("9-DoF 3D biped (knees, 2-DoF hips, hip width, torso, point feet), 7 actuators; stance yaw q1 and "
          "pitch q2 unactuated. Parameters:")
    rep.table(["parameter", "value"], [[k, v] for k, v in r.robot.to_dict().items()] + [["total mass", r.robot.total_mass]])
    rep.h("Gait primitives")
    rep.table(["primitive", "beta", "z* (q1', theta')", "|eig|max", "dq1 [deg]", "step [m]", "speed [m/s]",
               "stride [s]", "peak torque [N m]", "min F_z [N]", "friction", "CoP offset [m]", "yaw excursion [deg]"],
              [[g.name, _f(b, 4), f"({g.z_star[0]:.6f}, {g.z_star[1]:.6f})", _f(g.spectral_radius),
                f"{g.dq1_deg:+.2f}", _f(g.step_length_m, 3), _f(g.speed_mps, 3), _f(g.stride_time_s, 3),
                _f(max(g.peak_torque_nm), 1), _f(g.min_normal_force_n, 1), _f(g.max_friction_ratio, 3),
                _f(g.max_cop_offset_m, 3), "/".join(f"{x:.1f}" for x in g.stance_yaw_excursion_deg)]
               for g, b in zip(lib.reports, lib.betas)])

    cs = cert.summary()
    rep.h("Certificate (Theorem 1)")
    rep.table(["quantity", "ours", "paper"],
              [["epsilon", _f(cs["epsilon"]), "-"], ["kappa", cs["kappa"], 0.0002], ["mu(kappa)", _f(cs["mu"]), "-"],
               ["omega_p(kappa)", ", ".join(f"{w:.3g}" for w in cs["omega"]), "-"],
               ["dwell bound (13)", _f(cs["dwell_bound"]), "-"], ["N_d", cs["N_d"], ">= 1"],
               ["R (B_R)", _f(cs["R"]), 0.05], ["R required", _f(cs["R_required"]), "-"],
               ["certified levels c_p", ", ".join(f"{c:.3g}" for c in cs["levels_c"]), "-"],
               ["M-bar inside the certified domain", cs["mbar_in_domain"], "-"],
               ["Theorem 1 holds", cs["theorem1_holds"], "-"]])
    rep.p(cert.premise_failure(list(lib.names)) or "Theorem 1 holds: M-bar(kappa) lies in D and every number "
          "of (13) is a bound, so switching with dwell N_d keeps the state in M-bar.")

    awaf = r.awaf_build.awaf
    rep.h("AWAF fits (18)")
    rep.p(f"{fc.mesh_n} x {fc.mesh_n} mesh of B_R, basis {fc.basis}, degrees (rho, dq1, l, s) = {fc.degrees}. "
          f"Nodes in the fit (within one spacing of M-bar, robot standing): {r.awaf_build.nodes_in_fit}; nodes "
          f"of B_R where the robot falls: {r.awaf_build.falls_at_nodes}. Errors on held-out cell centres:")
    rows = []
    for prim, fns in awaf.fit_errors().items():
        rows.append([prim] + [f"{fns[f]['heldout_max']:.2e}" for f in ("rho1", "rho2", "dq1", "l", "s")])
    rep.table(["primitive", "rho_1 max", "rho_2 max", "dq1 max [rad]", "l max [m]", "s max [rad]"], rows)
    plot_fig3(cert, list(lib.names), fc.mesh_n).save(out / "fig3.png")
    rep.img("fig3.png", "Fig. 3: mesh on B_R, fixed points, sub-level sets M_p(kappa) (solid; M-bar is their "
            "union, M-underbar their intersection) and the certified sets {V_p <= c_p} (dotted; D is their "
            f"intersection). Theorem 1 {'holds' if cert.theorem1_holds else 'does not hold'} for this library.")

    d, dp = r.drift.to_dict(), r.drift_paper.to_dict()
    rep.h("Table I: final drift error of NWA and AWAF predictions")
    rep.p(f"{d['sequences']} sequences of {d['length']} strides drawn uniformly from {list(lib.names)}, seed "
          f"{d['seed']}, dwell {d['dwell']}; truth = the exact reduced map (WAF chain).")
    stats = ("mean_m", "std_m", "min_m", "max_m")
    rep.table(["method", "mean [m]", "std [m]", "min [m]", "max [m]", "paper mean", "paper std", "paper min",
               "paper max"],
              [["NWA"] + [f"{d['nwa'][k]:.4g}" for k in stats] + list(PAPER_TABLE_I["nwa"]),
               [f"AWAF ({fc.basis}, degrees {tuple(fc.degrees)})"] + [f"{d['awaf'][k]:.4g}" for k in stats]
               + list(PAPER_TABLE_I["awaf"]),
               ["AWAF (paper's mode: monomial, degrees (3, 6, 3, 5))"] + [f"{dp['awaf'][k]:.4g}" for k in stats]
               + list(PAPER_TABLE_I["awaf"])])
    plot_drift(r.drift, 0, out / "fig4.png")
    rep.img("fig4.png", "Fig. 4: drift of NWA (blue) and AWAF (red) predictions along one sequence")

    rep.h(f"Planning and execution: environment '{env.name}'")
    rows = []
    for name, (pl, ex) in r.runs.items():
        if ex is None:
            rows.append([name.upper(), "no plan", pl.iterations, pl.nodes, _f(pl.wall_s, 3), "-", "-", "-", "-"])
            continue
        rows.append([name.upper(), pl.strides, pl.iterations, pl.nodes, _f(pl.wall_s, 3),
                     format_length(ex.final_drift_m), format_length(ex.max_drift_m),
                     ex.collision, ex.reached_goal and not ex.fell])
    rep.table(["actions", "strides", "iterations", "nodes", "plan wall [s]", "final drift (full order)",
               "max drift", "collision", "reached goal"], rows)
    rep.p(f"Paper: AWAF plan of {PAPER_FIG5['strides']} strides, final drift 3.40 mm; references [2] and [3] "
          f"with nominal arcs drifted {PAPER_FIG5['ref2_drift_m']} m and {PAPER_FIG5['ref3_drift_m']} m.")
    for name, fig, caption in (("awaf", "fig5.png", "Fig. 5: AWAF plan (red circles) and CoM of the full-order "
                                "simulation (blue)"),
                               ("nwa", "fig5_nwa.png", "NWA plan (red circles) and its full-order execution (blue)")):
        pl, ex = r.runs.get(name, (None, None))
        if ex is not None:
            plot_plan(env, pl, ex.path_xy).save(out / fig)
            rep.img(fig, caption)
    if r.replay is not None:
        rep.replay(r.replay.path.name, f"3D replay of the AWAF plan executed on the full-order model "
                   f"({r.replay.strides} strides, {r.replay.duration_s:.0f} s of walking): play, pause, time "
                   "slider and speed in the Animations panel; drag to orbit; the heads-up line gives the stride, "
                   "its primitive and its drift")

    if r.curves_skipped or r.curves is not None:
        rep.h("Robustness: plants that are not the model, and pushes")
    if r.curves_skipped:
        rep.p(r.curves_skipped[0].upper() + r.curves_skipped[1:] + ".")
    if r.curves is not None:
        c = r.curves
        s = c.settings
        rep.p(f"The plan above executed on perturbed plants (every body's mass and every link length scaled by "
              f"U[1-F, 1+F], inertias consistently; the controller keeps the model's u*), {s['trials']} trials a "
              f"point, seed {s['seed']}. Open loop runs the plan's primitives; replanning runs a stride-level "
              "supervisor that plans again from the measured state when the CoM, heading or z leave the "
              "[supervisor] replan_* thresholds.")
        rows = []
        for policy in c.reach_push:
            rows += [[policy, f"push {f:g} N s every {s['push_every']}", f"{100 * rate:.0f} %", n]
                     for f, rate, n in zip(c.push_ns, c.reach_push[policy], c.falls_push[policy])]
            rows += [[policy, f"mass error {100 * f:.0f} %", f"{100 * rate:.0f} %", n]
                     for f, rate, n in zip(c.mass_errors, c.reach_error[policy], c.falls_error[policy])]
        rep.table(["policy", "disturbance", "reached goal", "falls"], rows)
        plot_robustness(c).save(out / "robustness.png")
        rep.img("robustness.png", "Reach rate against the push impulse (left) and the model error (right), "
                "open loop against replanning")
        if c.drawn is not None:
            walk, pl = c.drawn
            outcome = ("reached the goal" if walk.reached_goal else
                       (f"fell ({walk.failure})" if walk.fell else f"stopped ({walk.failure})"))
            plot_plan(env, pl, walk.path_xy, replans=list(walk.replans)).save(out / "fig5_pushed.png")
            rep.img("fig5_pushed.png", f"One replanned walk on a perturbed plant (mass +-{100 * s['push_mass_error']:.0f} %, "
                    f"length +-{100 * s['push_length_error']:.0f} %) pushed with {s['drawn_push_ns']:g} N s every "
                    f"{s['push_every']} strides ({sum(k < walk.strides for k in walk.pushes)} pushes in the walk; trial 0 "
                    f"of seed {s['seed']}): {walk.strides} strides, {walk.replan_count} replans (orange), {outcome}")

    if r.polar is not None:
        _push_section(rep, r, out)
    if r.mujoco is not None:
        _mujoco_section(rep, r, out)
    if r.moving is not None:
        _moving_section(rep, r, out)

    rep.h("Wall time of each stage")
    rep.table(["stage", "wall [s]"], [[k, _f(v, 3)] for k, v in r.timings.items()])
    atomic_write_text(out / "report.md", rep.markdown())
    atomic_write_text(out / "report.html", rep.html())
    return out / "report.md"
