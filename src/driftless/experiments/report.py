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


from .. import __version__
from ..artifacts import atomic_write_text

PAPER_TABLE_I = {"nwa": (0.6658, 0.4692, 0.0444, 2.1335), "awaf": (0.0047, 0.0026, 0.0005, 0.0104)}
PAPER_FIG5 = {"awaf_final_drift_m": 0.00340, "strides": 85, "ref2_drift_m": 2.59, "ref3_drift_m": 1.20}


@dataclass
class Report:
    """Blocks of (kind, content): ("h", text), ("p", text), ("table", (header, rows)), ("img", path)."""

    blocks: list = field(default_factory=list)

    def h(self, text):
        self.blocks.append(("h", text))

    def p(self, text):
        self.blocks.append(("p", text))

    def table(self, header, rows):
        self.blocks.append(("table", (header, rows)))

    def img(self, path, caption):
        self.blocks.append(("img", (path, caption)))

    def markdown(self) -> str:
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
        return "# driftless: reproduction of the paper\n\n" + "\n".join(out)

    def html(self) -> str:
        e = html.escape
        out = ["<!doctype html><html><head><meta charset='utf-8'><title>driftless report</title>",
               "<style>body{font-family:sans-serif;max-width:60em;margin:auto}table{border-collapse:collapse}"
               "td,th{border:1px solid #999;padding:2px 6px;text-align:right}img{max-width:100%}</style>",
               "</head><body><h1>driftless: reproduction of the paper</h1>"]
        for kind, c in self.blocks:
            if kind == "h":
                out.append(f"<h2>{e(c)}</h2>")
            elif kind == "p":
                out.append(f"<p>{e(c)}</p>")
            elif kind == "table":
                head, rows = c
                out.append("<table><tr>" + "".join(f"<th>{e(str(h))}</th>" for h in head) + "</tr>")
                out += ["<tr>" + "".join(f"<td>{e(str(x))}</td>" for x in r) + "</tr>" for r in rows]
                out.append("</table>")
            elif kind == "img":
                out.append(f"<figure><img src='{e(c[0])}'><figcaption>{e(c[1])}</figcaption></figure>")
        return "\n".join(out + ["</body></html>"])


def _f(x, n=4):
    return f"{x:.{n}f}"


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Everything the report shows, computed by ``Pipeline.reproduce``.

    robot: RobotParams; library: GaitLibrary; certificate: Certificate; awaf_build: AwafBuild;
    fit: the FitConfig of the default fits; drift, drift_paper: DriftResult of the default fits and
    of the paper's mode; env: the planning Environment; runs: {"awaf"/"nwa": (Plan, Execution or
    None)}; timings: stage name -> wall time (s).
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


def _length(m: float) -> str:
    """A distance in m as mm, or um below 0.01 mm, to 3 significant digits."""
    return f"{m * 1e3:.3g} mm" if abs(m) >= 1e-5 else f"{m * 1e6:.3g} um"


def write_report(r: Reproduction, out_dir: str | Path) -> Path:
    """Write out_dir/report.md, report.html and the figures (Figs. 3-5).

    Args:
        r: the results.
        out_dir: the folder (created).
    Returns:
        The path of report.md.
    """
    from ..viz.fig3 import plot_fig3
    from ..viz.fig4 import plot_drift
    from ..viz.fig5 import plot_plan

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
                     _length(ex.final_drift_m), _length(ex.max_drift_m),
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

    rep.h("Wall time of each stage")
    rep.table(["stage", "wall [s]"], [[k, _f(v, 3)] for k, v in r.timings.items()])
    atomic_write_text(out / "report.md", rep.markdown())
    atomic_write_text(out / "report.html", rep.html())
    return out / "report.md"
