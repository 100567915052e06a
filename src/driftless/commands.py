"""The CLI's commands: each parses nothing, calls the library (``pipeline``), prints a summary."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .errors import DriftlessError


def _pipe(args):
    from .pipeline import Pipeline
    return Pipeline.from_args(args)


def _emit(obj, as_json: bool, text: str):
    print(json.dumps(obj, indent=1) if as_json else text)


def cmd_urdf(args) -> int:
    from .config import load_robot
    from .model.urdf import urdf_string
    params = load_robot(args.robot)
    out = Path(args.out)
    from .artifacts import atomic_write_text
    atomic_write_text(out, urdf_string(params, 1 if args.side == "left" else -1))
    print(f"wrote {out}")
    return 0


def _gait_table(lib) -> str:
    cols = [("name", "{}"), ("dq1_deg", "{:+.2f}"), ("step_length_m", "{:.3f}"), ("speed_mps", "{:.3f}"),
            ("stride_time_s", "{:.3f}"), ("spectral_radius", "{:.4f}"), ("min_normal_force_n", "{:.1f}"),
            ("max_friction_ratio", "{:.3f}"), ("max_cop_offset_m", "{:.3f}")]
    head = " ".join(f"{c:>18}" for c, _ in cols) + f" {'z_star':>24} {'peak torque (N m)':>20}"
    lines = [head]
    for r in lib.reports:
        d = r.to_dict()
        row = " ".join(f"{f.format(d[c]):>18}" for c, f in cols)
        row += f" {'(%.6f, %.6f)' % tuple(d['z_star']):>24} {max(d['peak_torque_nm']):>20.1f}"
        lines.append(row)
    lines.append(f"beta = {[round(b, 6) for b in lib.betas]}, theta+ .. theta- shared by all primitives")
    return "\n".join(lines)


def cmd_gaits(args) -> int:
    from .gaits import load_library
    if args.action == "show":
        lib = load_library(args.file)
        _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib))
        return 0
    if args.file:
        raise DriftlessError(f"unexpected argument {args.file!r} (did you mean 'gaits show {args.file}'?)")
    if not args.out:
        raise DriftlessError("gaits: give --out FILE to optimise a library, or 'gaits show [FILE]'")
    pipe = _pipe(args)
    lib = pipe.optimise_library(seed=args.seed)
    lib.save(args.out)
    _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib) + f"\nwrote {args.out}")
    return 0
