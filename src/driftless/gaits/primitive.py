"""One gait primitive R_p = {rho_p, z*_p} (paper (15)): its fixed point, stability and metrics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.gait import GaitParams
from ..control.stride_map import StrideMap
from ..model.robot import BipedModel


@dataclass(frozen=True)
class PrimitiveReport:
    """The keys of ``driftless gaits show --json`` (a contract), plus a few more."""

    name: str
    z_star: list
    eigenvalues: list  # of d rho_p / dz at z*_p, as [re, im] pairs
    spectral_radius: float
    residual: float  # |rho_p(z*) - z*|_inf
    dq1_deg: float
    l_m: float
    s_rad: float
    step_length_m: float  # half the CoM travel of a stride
    speed_mps: float
    stride_time_s: float
    peak_torque_nm: list  # q3..q9
    min_normal_force_n: float
    max_friction_ratio: float  # stance forces and impact impulse
    max_cop_offset_m: float  # |u3| / F_z: lateral CoP offset a real foot would need
    max_impact_friction_ratio: float
    stance_yaw_excursion_deg: list  # per step (left, right)
    min_toe_distance_m: float
    min_stance_knee_rad: float
    max_swing_knee_rad: float

    def to_dict(self) -> dict:
        """The report as JSON-friendly data (the keys of ``gaits show --json``)."""
        return dict(self.__dict__)


def evaluate_primitive(model: BipedModel, gait: GaitParams, z0, steps_per_step: int = 40,
                       smap: StrideMap | None = None) -> tuple[PrimitiveReport, StrideMap]:
    """Find z*_p from z0 by Newton, check feasibility along the orbit, and collect the metrics."""
    sm = smap or StrideMap(model, gait, steps_per_step)
    z = sm.fixed_point(z0)
    r = sm.evaluate(z)  # raises GaitFailure if the orbit is infeasible
    ev = np.linalg.eigvals(sm.jacobian(z))
    L, R = r.metrics["left"], r.metrics["right"]
    both = (L, R)
    rep = PrimitiveReport(
        name=gait.name, z_star=z.tolist(), eigenvalues=[[float(e.real), float(e.imag)] for e in ev],
        spectral_radius=float(np.max(np.abs(ev))), residual=float(np.max(np.abs(sm.rho(z) - z))),
        dq1_deg=float(np.degrees(r.dq1)), l_m=r.l, s_rad=r.s, step_length_m=r.l / 2,
        speed_mps=r.l / r.duration, stride_time_s=r.duration,
        peak_torque_nm=[max(L[f"u{i}"], R[f"u{i}"]) for i in range(3, 10)],
        min_normal_force_n=min(d["min_normal_force"] for d in both),
        max_friction_ratio=max(max(d["max_friction_ratio"], d["impact_friction_ratio"]) for d in both),
        max_cop_offset_m=max(d["max_cop_offset"] for d in both),
        max_impact_friction_ratio=max(d["impact_friction_ratio"] for d in both),
        stance_yaw_excursion_deg=[float(np.degrees(d["max_q1"] - d["min_q1"])) for d in both],
        min_toe_distance_m=min(d["min_toe_distance"] for d in both),
        min_stance_knee_rad=min(d["min_stance_knee"] for d in both),
        max_swing_knee_rad=max(d["max_swing_knee"] for d in both),
    )
    return rep, sm
