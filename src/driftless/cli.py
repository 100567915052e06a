"""Command-line interface: parses, calls the library, prints (docs/architecture.md §7).

Every DriftlessError (bad config, bad environment, failed stage, a fall in ``execute``) is printed
as one line on stderr with exit code 2; a plan not found within the iteration budget exits with
code 1; an interruption exits 130. Anything else is a bug: one line naming it, exit code 70 (set
DRIFTLESS_DEBUG=1 for the traceback).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from .errors import DriftlessError


def _common(p: argparse.ArgumentParser):
    p.add_argument("--robot", help="robot parameters (TOML); default: the built-in robot "
                   "(docs/architecture.md §2)")
    p.add_argument("--config", help="run configuration (TOML) with any of the tables [gaits], [reduced], "
                   "[certificate], [fit], [drift], [planner], [execute], [feedback], [supervisor], [mujoco], "
                   "[recovery], [robustness], [push], [report]")
    p.add_argument("--library", help="gait library JSON (default: the shipped one, or optimised "
                   "for a non-default robot)")
    p.add_argument("--cache", help="artifact cache folder (default: $DRIFTLESS_CACHE or ~/.cache/driftless)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def _engine_options(p: argparse.ArgumentParser):
    p.add_argument("--workers", type=int, default=None, help="run the sweep's tasks on a local Dask cluster "
                   "of N worker processes (default 1: in this process); results do not depend on N")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run the sweep's tasks on a running "
                   "Dask cluster, e.g. tcp://host:8786 (docs/distributed.md)")


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error on one line, cut short (an argument of 100 kB is not echoed
    whole), pointing at ``-h`` instead of printing the usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {_cut(message, 300)} (see {self.prog} -h)\n")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="driftless", description="Almost-driftless navigation of 3D "
                                 "limit-cycle walking bipeds (Veer, Motahar, Poulakakis): gaits, "
                                 "certificate, walking-arc actions, drift study, RRT planning.")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("urdf", help="write the biped's URDF")
    p.add_argument("--robot")
    p.add_argument("--side", choices=["left", "right"], default="left")
    p.add_argument("--out", required=True)

    p = sub.add_parser("mjcf", help="write the biped as MuJoCo MJCF: free-floating, foot plates, motors, ground "
                       "(--pinned: the 9-DoF chain rooted at the stance toe, as urdf roots it)")
    p.add_argument("--robot")
    p.add_argument("--pinned", action="store_true")
    p.add_argument("--out", required=True)

    p = sub.add_parser("gaits", help="optimise the gait library (--out) or show one (gaits show)")
    p.add_argument("action", nargs="?", choices=["show"])
    p.add_argument("file", nargs="?")
    p.add_argument("--out")
    p.add_argument("--seed", type=int, help="seed of the start-point perturbation ([gaits] init_jitter; "
                   "the optimiser itself is deterministic)")
    p.add_argument("--uncertified-ok", action="store_true", help="write the library even when Theorem 1 "
                   "does not hold for it (default: refuse, exit code 3)")
    p.add_argument("--json", action="store_true")
    _engine_options(p)
    _common(p)

    p = sub.add_parser("certify", help="switched-system certificate (Theorem 1)")
    p.add_argument("--out")
    p.add_argument("--json", action="store_true")
    _common(p)

    p = sub.add_parser("fit", help="AWAF polynomial fits on the mesh of B_R")
    p.add_argument("--out")
    p.add_argument("--json", action="store_true")
    _engine_options(p)
    _common(p)

    p = sub.add_parser("drift", help="Table I: drift of NWA and AWAF predictions")
    p.add_argument("--sequences", type=int)
    p.add_argument("--length", type=int)
    p.add_argument("--seed", type=int)
    p.add_argument("--json", action="store_true")
    p.add_argument("--figure", help="write Fig. 4 (drift vs stride, first sequence) to this PNG")
    _engine_options(p)
    _common(p)

    p = sub.add_parser("plan", help="RRT over walking-arc actions")
    p.add_argument("--env", required=True)
    p.add_argument("--actions", choices=["nwa", "waf", "awaf"], default="awaf")
    p.add_argument("--seed", type=int)
    p.add_argument("--max-iter", type=int)
    p.add_argument("--goal-bias", type=float)
    p.add_argument("--out", required=True)
    p.add_argument("--json", action="store_true")
    _common(p)

    p = sub.add_parser("navigate", help="walk an environment (moving obstacles too) with the receding-horizon "
                       "planner: H strides planned ahead at every stride ([horizon])")
    p.add_argument("--env", required=True)
    p.add_argument("--engine", default="model", help="model (default) or mujoco")
    p.add_argument("--seed", type=int, default=None, help="draws the movers' speeds, starts and wandering "
                   "(default: the file's own)")
    p.add_argument("--replay", help="write the 3D replay page of the walk (.html)")
    p.add_argument("--json", action="store_true")
    _common(p)

    p = sub.add_parser("execute", help="run a plan on the full-order (or reduced) dynamics")
    p.add_argument("plan")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--full", action="store_true", help="full-order dynamics (default)")
    g.add_argument("--reduced", action="store_true", help="reduced (zero-dynamics) map")
    p.add_argument("--engine", default="model", help="model: our full-order dynamics (default); mujoco: the "
                   "controller on MuJoCo's free-floating plant with soft contact (docs/mujoco.md)")
    p.add_argument("--replan", action="store_true", help="a stride-level supervisor replans from the measured "
                   "state when the CoM, heading or z leave the [supervisor] replan_* thresholds")
    p.add_argument("--figure", help="write Fig. 5 (plan vs executed CoM) to this PNG")
    p.add_argument("--replay", help="write the 3D replay page of the walk that was run (.html), replans and "
                   "pushes marked")
    p.add_argument("--out", help="write the execution record (JSON)")
    p.add_argument("--json", action="store_true")
    _common(p)

    p = sub.add_parser("push", help="push test: impulses on the pelvis at K phases of a step and in D "
                       "directions, then walks of --strides strides (on our model or in MuJoCo)")
    p.add_argument("--primitive", help="the primitive's name, e.g. R1 (default [push] primitive)")
    p.add_argument("--impulse-ns", type=float, help="the impulse (N s; default [push] impulse_ns)")
    p.add_argument("--phases", type=int, help="K phases of the first step (default [push] phases, 8)")
    p.add_argument("--directions", type=int, help="D directions (default [push] directions, 8)")
    p.add_argument("--strides", type=int, help="strides walked after the pushed one (default [push] strides, 10)")
    p.add_argument("--engine", default="model", help="model: our full-order dynamics (default); mujoco: MuJoCo's "
                   "plant (the push a force on the pelvis over [mujoco] push_steps steps)")
    p.add_argument("--json", action="store_true")
    _engine_options(p)
    _common(p)

    p = sub.add_parser("robustness", help="execute one plan on many perturbed, pushed plants (full-order model); "
                       "every option defaults to its [robustness] key")
    p.add_argument("--env", required=True)
    p.add_argument("--trials", type=int, help="how many trials (default 20)")
    p.add_argument("--seed", type=int, help="the study's seed (trial i draws from (seed, i); default 0)")
    p.add_argument("--actions", choices=["nwa", "waf", "awaf"], help="the plan's actions (default awaf)")
    p.add_argument("--mass-error", type=float, help="each body's mass times U[1-F, 1+F] (default 0)")
    p.add_argument("--length-error", type=float, help="each link length times U[1-F, 1+F] (default 0)")
    p.add_argument("--push-ns", type=float, help="impulse of each push on the pelvis (N s; default 0)")
    p.add_argument("--push-every", type=int, help="a push every K-th stride (default 8)")
    p.add_argument("--policy", choices=["open-loop", "replan", "horizon"],
                   help="open-loop (default): the plan's primitives whatever happens; replan: a stride-level "
                   "supervisor replans from the measured state ([supervisor] replan_* thresholds); horizon: the "
                   "receding-horizon navigator plans H strides at every stride ([horizon]); in a scene with "
                   "moving obstacles each trial draws the movers too")
    p.add_argument("--engine", default="model", help="the plant of the trials: model (default) or mujoco")
    p.add_argument("--json", action="store_true")
    _engine_options(p)
    _common(p)

    p = sub.add_parser("reproduce", help="run every stage and write the report")
    p.add_argument("--out", required=True)
    p.add_argument("--env", default=None, help="environment for the planning figure (default fig5)")
    p.add_argument("--moving-env", default=None, help="scene with moving obstacles for the report's moving-obstacles "
                   "study (default crossing; [report] moving_trials = 0 leaves the study out)")
    _engine_options(p)
    _common(p)

    p = sub.add_parser("animate", help="3D replay of an executed plan: a self-contained page to open in a browser "
                       "(.html), or a GIF (an MP4 beside it with ffmpeg) or MP4")
    p.add_argument("plan")
    p.add_argument("--out", required=True)
    p.add_argument("--fps", type=int, default=20, help="frames per second of a GIF or MP4")
    p.add_argument("--max-frames", type=int, default=400, help="the most frames of a GIF or MP4")
    p.add_argument("--max-strides", type=int, default=None, help="animate only the first strides")
    _common(p)
    return ap


def _cut(text: str, n: int = 200) -> str:
    """``text``, or its first ``n`` characters and how many more there were."""
    return text if len(text) <= n else f"{text[:n]}... ({len(text) - n} more characters)"


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is, so that it unwinds as after Ctrl-C: temporary files and
    build folders are removed on the way out."""


def _terminate(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if (extra and args.command == "gaits" and args.action == "show" and args.file is None and len(extra) == 1
            and not extra[0].startswith("-")):
        args.file, extra = extra[0], []  # gaits show --json FILE: the file after an option
    if extra:
        parser.error(f"unrecognized arguments: {_cut(' '.join(extra))}")
    signal.signal(signal.SIGTERM, _terminate)
    try:
        from . import commands  # the whole library: loaded after parsing, so --help and usage errors are quick
        commands.check_outputs(args)
        return getattr(commands, f"cmd_{args.command}")(args)
    except DriftlessError as exc:
        print(f"driftless {args.command}: error: {_cut(str(exc).splitlines()[0] if str(exc) else '', 600)}",
              file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"driftless {args.command}: error: {_cut(f'{exc.strerror or exc}: {exc.filename or chr(32)}', 600)}",
              file=sys.stderr)
        return 2
    except Terminated:
        print(f"driftless {args.command}: terminated (SIGTERM); nothing partial was kept", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, not a traceback (DRIFTLESS_DEBUG=1 shows it)
        if os.environ.get("DRIFTLESS_DEBUG"):
            raise
        print(f"driftless {args.command}: internal error: {type(exc).__name__}: {str(exc)[:300]} (set "
              "DRIFTLESS_DEBUG=1 for the traceback)", file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
