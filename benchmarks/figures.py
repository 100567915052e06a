"""The README's and benchmarks/README.md's speed figures, generated from benchmarks/results.json.

``python benchmarks/figures.py`` rewrites the blocks between ``<!-- figures:NAME begin -->`` and
``<!-- figures:NAME end -->`` of both files from the figures ``run_all.py`` last measured (with
the machine and date of each group). ``tests/test_hostile_input.py`` (class 27.13) fails when a block differs from
what this script makes of results.json, or when a row names a figure results.json does not hold.
"""

from __future__ import annotations

import json
import re
import string
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
FILES = {"bench": HERE / "README.md", "readme": HERE.parent / "README.md"}

# (what, figure, goal): the figure is a format string over "group.key" fields of results.json
TABLE = [
    ("M(q) + h(q, qd), Pinocchio from Python", "{model.mass_matrix_plus_nle_us:.0f} us", ""),
    ("impact map (extended coordinates, relabel)", "{model.impact_map_us:.0f} us", ""),
    ("reduced stride rho_p, RK8, 12 steps per step (default)",
     "{strides.reduced_stride_rk8_N12_us:.0f} us, error {strides.reduced_stride_rk8_N12_error:.1e}, "
     "{strides.reduced_stride_rk8_N12_evaluations} evaluations, {strides.reduced_stride_rk8_N12_ns_per_evaluation:.0f}"
     " ns each", "<= 250 us at <= 1e-8"),
    ("reduced stride rho_p, RK4, 40 / 80 steps per step",
     "{strides.reduced_stride_rk4_N40_us:.0f} / {strides.reduced_stride_rk4_N80_us:.0f} us, error "
     "{strides.reduced_stride_rk4_N40_error:.1e} / {strides.reduced_stride_rk4_N80_error:.1e}", ""),
    ("walking-arc action (17) with all feasibility checks (default)",
     "{strides.reduced_stride_checked_default_us:.0f} us", ""),
    ("full-order stride (DOP853, compiled steps, rtol 5e-10; error against rtol 1e-12)",
     "{strides.full_order_stride_rtol5e-10_ms:.1f} ms, error {strides.full_order_stride_rtol5e-10_error:.1e}",
     "<= 12 ms at 6e-11"),
    ("full-order stride at rtol 1e-9 / 1e-10",
     "{strides.full_order_stride_rtol1e-09_ms:.1f} ms ({strides.full_order_stride_rtol1e-09_error:.1e}) / "
     "{strides.full_order_stride_rtol1e-10_ms:.1f} ms ({strides.full_order_stride_rtol1e-10_error:.1e})", ""),
    ("foot placement's prediction of a whole step on the controller's model (`[recovery] predict_rtol` 1e-8; a "
     "placement decision takes two or three)", "{strides.placement_predict_step_ms:.1f} ms", ""),
    ("the reaction's pick where no path stands (R1, 3 N s backward at the step's start: every h_c length and "
     "landing shift, and the step's own law, each predicted for `[recovery] forecast_steps` steps; all fall in this one)", "{strides.reaction_pick_all_paths_ms:.0f} ms for "
     "{strides.reaction_pick_all_paths_predictions} paths", ""),
    ("the step back's plan from there (`[recovery] step_back`: IPOPT on 12 + 6 + 25 Hermite-Simpson intervals)",
     "{strides.step_back_plan_s:.0f} s, for a {strides.step_back_transition_s:.1f} s transition", ""),
    ("a second step back in the same process (4 N s; the problem built once, its states parameters)",
     "{strides.step_back_plan_again_s:.0f} s", ""),
    ("a stride of a perturbed plant (+-5 % mass, +-2 % length): its compiled closed loop, against "
     "Pinocchio + SciPy under the compiled controller",
     "{peers.perturbed_stride_ms:.1f} ms against {peers.perturbed_pinocchio_stride_ms:.0f} ms, equal to "
     "{peers.perturbed_vs_pinocchio_error:.1e}", "<= 10 ms"),
    ("AWAF, one action (5 polynomials, degree up to 12, compiled Horner)", "{arcs.awaf_single_action_us:.1f} us",
     "<= 5 us"),
    ("AWAF, batched", "{arcs.awaf_batched_actions_per_s:.2g} actions/s", ">= 1e6 /s"),
    ("WAF on 400 mesh nodes, one primitive", "{arcs.waf_mesh_400_nodes_one_primitive_s:.2f} s", ""),
    ("Table I study, 50 x 100 (true WAF chain + NWA + AWAF)", "{arcs.drift_study_50x100_s:.1f} s", "<= 60 s"),
    ("RRT on fig5, median (max) over 10 seeds, AWAF",
     "{plan.plan_awaf_median_s:.3f} s ({plan.plan_awaf_max_s:.2f} s), {plan.plan_awaf_found_of_10}/10 found, "
     "{plan.plan_awaf_median_strides:.0f} strides", "<= 1 s median"),
    ("RRT on fig5, WAF (exact reduced map)",
     "{plan.plan_waf_median_s:.2f} s ({plan.plan_waf_max_s:.2f} s), {plan.plan_waf_found_of_10}/10 found", ""),
    ("RRT on fig5, NWA",
     "{plan.plan_nwa_median_s:.3f} s ({plan.plan_nwa_max_s:.2f} s), {plan.plan_nwa_found_of_10}/10 found", ""),
    ("receding-horizon re-plan among movers (H = 5), median (max) over every re-plan of seeds 0-9: "
     "crossing / hall",
     "{navigate.crossing_plan_ms_median:.0f} ms ({navigate.crossing_plan_ms_max:.0f} ms) / "
     "{navigate.hall_plan_ms_median:.0f} ms ({navigate.hall_plan_ms_max:.0f} ms); reached "
     "{navigate.crossing_reached_of_10} / {navigate.hall_reached_of_10} of 10, collisions "
     "{navigate.crossing_collisions} / {navigate.hall_collisions}", "<= 50 ms median, <= 200 ms max"),
    ("fig5's 3D replay page (65 strides): size, write (simulation included)",
     "{page.page_mb:.2f} MB, {page.page_write_s:.2f} s", "<= 10 MB"),
    ("the page in headless Chromium (SwiftShader), 1280 x 720, playing: first frame, frame rate",
     "{page.page_first_frame_s:.2f} s, {page.page_fps_median:.0f} fps", ">= 30 fps"),
    ("MuJoCo, R1 from z*_1: strides without a fall, wall time per stride (0.5 ms steps, our controller in "
     "MuJoCo's C loop)", "{mujoco.mujoco_r1_strides_without_fall} of 100, {mujoco.mujoco_stride_wall_s:.3f} s",
     "<= 0.06 s"),
    ("MuJoCo R1: z after 20 strides vs z*_1; stride time vs the model's",
     "({mujoco.mujoco_r1_z20_q1dot:.4f}, {mujoco.mujoco_r1_z20_thetadot:.4f}) vs ({mujoco.model_r1_zstar_q1dot:.4f}, "
     "{mujoco.model_r1_zstar_thetadot:.4f}); {mujoco.mujoco_r1_stride_time_s:.3f} s vs "
     "{mujoco.model_r1_stride_time_s:.3f} s", ""),
    ("MuJoCo: max abs(qd measured 5 ms after touchdown - rigid map's qd+), median over strides",
     "{mujoco.mujoco_post_impact_qd_error_median:.2f} rad/s", ""),
    ("MuJoCo: fig5 AWAF plan open loop",
     "{mujoco.mujoco_fig5_open_loop_strides} of 65 strides, fell {mujoco.mujoco_fig5_open_loop_fell}, final drift "
     "{mujoco.mujoco_fig5_open_loop_final_drift_m:.2f} m", ""),
    ("one replan on fig5 (repair, else RRT over AWAF), median (max) over the replans of 4 trials; repairs",
     "{robustness.replan_median_s:.3f} s ({robustness.replan_max_s:.3f} s); {robustness.replans_repaired} of "
     "{robustness.replans}", "<= 0.2 s"),
    ("one robustness trial on fig5 (65-stride plan, perturbed plant, replanning), median of 4",
     "{robustness.trial_wall_median_s:.2f} s", "<= 1.5 s"),
    ("`driftless reproduce` (`make demo`'s job): a new cache (cold) / warm",
     "{demo.reproduce_cold_s:.0f} s / {demo.reproduce_warm_s:.0f} s", "<= 180 s / <= 60 s"),
]

# one stride of R1 from its fixed point by each engine (issue 30's peers)
PEERS = [
    ("our full-order model, compiled DOP853 steps (rtol 5e-10)", "{peers.compiled_stride_ms:.1f} ms",
     "{peers.compiled_error:.1e}", "1"),
    ("SciPy's DOP853 on Pinocchio's dynamics, same controller", "{peers.pinocchio_scipy_stride_ms:.0f} ms",
     "{peers.pinocchio_scipy_error:.1e}", "{peers.pinocchio_scipy_over_compiled:.0f}"),
    ("MuJoCo's mj_step (soft contact, 0.5 ms) with our controller in its C loop", "{peers.mujoco_stride_ms:.0f} ms",
     "{peers.mujoco_error:.1e} (another plant)", "{peers.mujoco_over_compiled:.1f}"),
    ("the reduced map rho_p (RK8, 12 steps per step)", "{peers.reduced_stride_ms:.2f} ms",
     "{peers.reduced_error:.1e}", "{peers.reduced_over_compiled:.3f}"),
]


class _Results(string.Formatter):
    """Fields are "group.key" paths into results.json (keys may hold dots and dashes)."""

    def __init__(self, results: dict):
        self.results = results

    def get_field(self, field_name, args, kwargs):
        group, key = field_name.split(".", 1)
        return self.results[group][key], field_name


def fields(template: str) -> list[str]:
    """The "group.key" fields a row's template names."""
    return [f for _, f, _, _ in string.Formatter().parse(template) if f]


def templates() -> list[str]:
    """Every template of every row."""
    return [t for row in TABLE for t in row[1:2]] + [t for row in PEERS for t in row[1:]]


def _machine(results: dict, groups) -> str:
    seen = sorted({(results[g].get("cpu", results["machine"].get("cpu", "?")), results[g].get("date", "?"))
                   for g in groups if g in results})
    m = results["machine"]
    where = "; ".join(f"{cpu}, {date}" for cpu, date in seen)
    return f"{m['cpus']} cores, Python {m['python']}; measured on {where}"


def blocks(results: dict) -> dict[str, dict[str, str]]:
    """{file: {block name: text}} made from ``results``."""
    fmt = _Results(results)
    groups = sorted({f.split(".", 1)[0] for t in templates() for f in fields(t)})
    rows = ["| what | figure | goal |", "|---|---|---|"] + [
        f"| {what} | {fmt.format(t)} | {goal} |" for what, t, goal in TABLE]
    table = "\n".join([f"Machine: {_machine(results, groups)} (`benchmarks/results.json`).", ""] + rows)
    peers = "\n".join([f"Machine: {_machine(results, ['peers'])}.", "",
                       "| engine | one stride of R1 | error of z_next against rtol 1e-12 | time / compiled model |",
                       "|---|---|---|---|"] + [f"| {a} | {fmt.format(b)} | {fmt.format(c)} | {fmt.format(d)} |"
                                               for a, b, c, d in PEERS])
    speed = fmt.format(
        "Speed ({machine.cpus}-core " + results["peers"].get("cpu", "?") + ", `benchmarks/results.json`): one "
        "reduced stride {strides.reduced_stride_rk8_N12_us:.0f} us, one full-order stride "
        "{strides.full_order_stride_rtol5e-10_ms:.1f} ms (the paper: about 30 s), a perturbed plant's stride "
        "{peers.perturbed_stride_ms:.1f} ms, a MuJoCo stride {mujoco.mujoco_stride_wall_s:.3f} s, one AWAF action "
        "{arcs.awaf_single_action_us:.1f} us, the fig5 plan {plan.plan_awaf_median_s:.3f} s median, a receding-horizon "
        "re-plan {navigate.crossing_plan_ms_median:.0f} ms median; `driftless reproduce` {demo.reproduce_cold_s:.0f} s "
        "with a new cache, {demo.reproduce_warm_s:.0f} s warm.")
    return {"bench": {"table": table, "peers": peers}, "readme": {"speed": speed}}


def _replace(text: str, name: str, body: str, path: Path) -> str:
    pat = re.compile(rf"(<!-- figures:{name} begin -->\n)(.*?)(<!-- figures:{name} end -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"{path}: no block <!-- figures:{name} begin --> ... <!-- figures:{name} end -->")
    return pat.sub(lambda m: m.group(1) + body + "\n" + m.group(3), text)


def current(path: Path, name: str) -> str | None:
    """The text of block ``name`` in ``path`` (None when it has none)."""
    m = re.search(rf"<!-- figures:{name} begin -->\n(.*?)<!-- figures:{name} end -->", path.read_text(), re.S)
    return m.group(1).removesuffix("\n") if m else None


def main() -> int:
    results = json.loads(RESULTS.read_text())
    for key, made in blocks(results).items():
        path = FILES[key]
        text = path.read_text()
        for name, body in made.items():
            text = _replace(text, name, body, path)
        path.write_text(text)
        print(f"wrote {path} ({', '.join(made)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
