"""The MuJoCo walker's control loop in C: one call runs simulation steps with the HZD law until
something needs Python (a touchdown, a push, a fall), with no Python between steps
(docs/mujoco.md). Every ``sample_every`` steps the loop writes a sample (t, q, qd, u, y and the
ground's force on the stance plate, world axes) into buffers that Python owns (``Samples``).

Each step is today's controller step, in the same order: the model's (q, qd) from MuJoCo's state
(q1..q3 the ZYX angles of the stance tibia, the other six joint angles with their signs, mirrored
for right stance; qd from the tibia's angular velocity and the joint rates: exact, where the loop in
Python took central differences of the map), the touchdown test on the swing plate's normal force,
the switch of h_c at theta_c, the law (the CasADi-generated C of the controller's closed loop,
compiled into the same library), the motor map with the motors' limit, the stance ankle-roll
saturation and the swing foot's hold, and the fall tests. Each step is MuJoCo's ``mj_step1``
(positions and velocities: the kinematics the measurement reads), the controller, then ``mj_step2`` (forces, integration):
MuJoCo's own split for control, so the state is measured once per step. The state of the loop (steps taken, the settle
measurement, the unloaded time, h_c's switch) lives in a ``Loop`` structure that Python owns.

The library is compiled once per controller and Bezier degree against the MuJoCo the ``mujoco``
package ships (its headers and ``libmujoco``), and cached like every compiled library.
"""

from __future__ import annotations

import ctypes
import enum
import os

import casadi as ca
import mujoco
import numpy as np

from ..control.closed_loop import closed_loop_function
from ..control.codegen import compile_c
from ..model.robot import BipedModel



class Event(enum.IntEnum):
    """What a call of ``walk`` returns with."""

    TOUCHDOWN = 1  # the swing plate landed (the step not taken)
    PUSH = 2  # the push's phase is reached (the step not taken: the push's force first)
    BUDGET = 4  # the steps asked for are taken
    UNSTABLE = 5
    FALL = 6
    SLIP = 7
    LIFTOFF = 8
    TIMEOUT = 9


MAX_P = 128  # room for the path parameters of Bezier degrees up to 12
_LOADED: dict = {}  # (controller's hash, degree) -> the loaded loop


_DOUBLES = ctypes.POINTER(ctypes.c_double)


class Loop(ctypes.Structure):
    """The loop's settings (per plant, per step) and its state and last outputs."""

    _fields_ = [
        ("q_adr", ctypes.c_int * 12), ("q_sign", ctypes.c_double * 12),  # [stance][k]: q4..q9 from qpos
        ("v_adr", ctypes.c_int * 12),  # ... and qd4..qd9 from qvel, same signs
        ("tibia", ctypes.c_int * 2), ("foot", ctypes.c_int * 2), ("plate", ctypes.c_int * 2), ("torso", ctypes.c_int),
        ("act", ctypes.c_int * 14), ("act_sign", ctypes.c_double * 14),  # [stance][k]: u3..u9 -> ctrl
        ("hold_act", ctypes.c_int * 6), ("hold_qadr", ctypes.c_int * 6),  # [swing][roll, pitch, yaw]
        ("plate_half", ctypes.c_double), ("leg_length", ctypes.c_double),
        ("stance", ctypes.c_int), ("P", ctypes.c_double * MAX_P), ("kp", ctypes.c_double), ("kd", ctypes.c_double),
        ("theta_c", ctypes.c_double), ("earliest", ctypes.c_double), ("touchdown_n", ctypes.c_double),
        ("cop_margin", ctypes.c_double), ("max_torque", ctypes.c_double),
        ("load_gate", ctypes.c_double), ("gate_on", ctypes.c_int),  # the reaction's torques scaled by the plate's load
        ("foot_hold_kp", ctypes.c_double),
        ("fall_height", ctypes.c_double),
        ("slip_m", ctypes.c_double), ("lift_s", ctypes.c_double), ("step_timeout_s", ctypes.c_double),
        ("settle", ctypes.c_int), ("sample_every", ctypes.c_int), ("push_at", ctypes.c_double),
        ("n", ctypes.c_int), ("hc", ctypes.c_int), ("unloaded", ctypes.c_double), ("settled", ctypes.c_int),
        ("toe0", ctypes.c_double * 2), ("force", ctypes.c_double * 2), ("forces_known", ctypes.c_int),
        ("q", ctypes.c_double * 9), ("qd", ctypes.c_double * 9), ("u", ctypes.c_double * 7),
        ("y", ctypes.c_double * 7), ("theta", ctypes.c_double), ("t_before", ctypes.c_double),
        ("qd_settled", ctypes.c_double * 9), ("ymax", ctypes.c_double), ("slide", ctypes.c_double),
        ("u_law", ctypes.c_double * 7),
        ("cap", ctypes.c_int), ("n_samples", ctypes.c_int),  # the sample buffers' rows, and those written
        ("s_t", _DOUBLES), ("s_q", _DOUBLES), ("s_qd", _DOUBLES), ("s_u", _DOUBLES), ("s_y", _DOUBLES),
        ("s_grf", _DOUBLES),
    ]


class Samples:
    """The buffers the C loop writes a step's samples into (rows: samples), tied to a ``Loop``.

    Args:
        loop: the Loop whose pointers are set to these buffers.
        cap: the most samples a step can take (the walker's: its timeout's steps over
            ``sample_every``, plus one; with a step back, its catch and re-step too).
    """

    WIDTHS = {"t": 1, "q": 9, "qd": 9, "u": 7, "y": 7, "grf": 3}

    def __init__(self, loop: Loop, cap: int):
        self.arrays = {k: np.zeros((cap, n)) for k, n in self.WIDTHS.items()}
        for k, a in self.arrays.items():
            setattr(loop, f"s_{k}", a.ctypes.data_as(_DOUBLES))
        loop.cap, loop.n_samples = cap, 0
        self.loop = loop

    def taken(self) -> dict:
        """Copies of the samples written since the step began ({name: (n, width)})."""
        n = self.loop.n_samples
        return {k: a[:n].copy() for k, a in self.arrays.items()}


_LOOP_C = r"""
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

typedef struct {
  int q_adr[12]; double q_sign[12]; int v_adr[12];
  int tibia[2], foot[2], plate[2], torso;
  int act[14]; double act_sign[14]; int hold_act[6], hold_qadr[6];
  double plate_half, leg_length;
  int stance; double P[%(MAX_P)d]; double kp, kd, theta_c, earliest, touchdown_n, cop_margin, max_torque;
  double load_gate; int gate_on;
  double foot_hold_kp;
  double fall_height, slip_m, lift_s, step_timeout_s; int settle, sample_every; double push_at;
  int n, hc; double unloaded; int settled; double toe0[2]; double force[2]; int forces_known;
  double q[9], qd[9], u[7], y[7], theta, t_before, qd_settled[9], ymax, slide;
  double u_law[7];
  int cap, n_samples; double *s_t, *s_q, *s_qd, *s_u, *s_y, *s_grf;
} Loop;

static double wrap(double a) { double r = fmod(a + M_PI, 2 * M_PI); if (r < 0) r += 2 * M_PI; return r - M_PI; }

static void zyx(const double* R, double* out) {  /* R row-major: R = Rz(a) R_-y(b) Rx(c) */
  double s = R[6] < -1 ? -1 : (R[6] > 1 ? 1 : R[6]);
  out[0] = atan2(R[3], R[0]); out[1] = asin(s); out[2] = atan2(R[7], R[8]);
}

static void plate_forces(const mjModel* m, const mjData* d, const Loop* L, double* f) {
  double r[6];
  f[0] = f[1] = 0.0;
  for (int i = 0; i < d->ncon; i++) {
    const mjContact* c = d->contact + i;
    for (int leg = 0; leg < 2; leg++)
      if (c->geom[0] == L->plate[leg] || c->geom[1] == L->plate[leg]) { mj_contactForce(m, d, i, r); f[leg] += r[0]; }
  }
}

static void stance_force(const mjModel* m, const mjData* d, const Loop* L, double* g) {
  /* the ground's force on the stance plate, world axes: each contact's frame rows are its normal and
     tangents, and the force acts on geom[1] */
  double r[6]; int plate = L->plate[L->stance];
  g[0] = g[1] = g[2] = 0.0;
  for (int i = 0; i < d->ncon; i++) {
    const mjContact* c = d->contact + i;
    if (c->geom[0] != plate && c->geom[1] != plate) continue;
    mj_contactForce(m, d, i, r);
    double s = c->geom[1] == plate ? 1.0 : -1.0;
    for (int j = 0; j < 3; j++) g[j] += s * (c->frame[j] * r[0] + c->frame[3 + j] * r[1] + c->frame[6 + j] * r[2]);
  }
}

static void sample(const mjModel* m, const mjData* d, Loop* L) {
  int k = L->n_samples++;
  L->s_t[k] = L->t_before;
  for (int i = 0; i < 9; i++) { L->s_q[9 * k + i] = L->q[i]; L->s_qd[9 * k + i] = L->qd[i]; }
  for (int i = 0; i < 7; i++) { L->s_u[7 * k + i] = L->u[i]; L->s_y[7 * k + i] = L->y[i]; }
  stance_force(m, d, L, L->s_grf + 3 * k);
}

static void measure(const mjModel* m, const mjData* d, Loop* L) {  /* after mj_step1: d's kinematics are now's */
  int st = L->stance, mir = st == 1;
  double R[9]; const double* X = d->xmat + 9 * L->tibia[st];
  for (int i = 0; i < 9; i++) R[i] = X[i];
  if (mir) { R[1] = -R[1]; R[3] = -R[3]; R[5] = -R[5]; R[7] = -R[7]; }
  zyx(R, L->q);
  const double* cv = d->cvel + 6 * L->tibia[st];
  double w[3] = {cv[0], cv[1], cv[2]};
  if (mir) { w[0] = -w[0]; w[2] = -w[2]; }  /* an axial vector under y -> -y */
  double a = L->q[0], b = L->q[1], sa = sin(a), ca = cos(a), sb = sin(b), cb = cos(b);
  /* w = a' e_z + b' (sin a, -cos a, 0) + c' (cos a cos b, sin a cos b, sin b) */
  double cdot = (ca * w[0] + sa * w[1]) / cb;
  L->qd[2] = cdot; L->qd[1] = sa * w[0] - ca * w[1]; L->qd[0] = w[2] - sb * cdot;
  for (int k = 0; k < 6; k++) {
    L->q[3 + k] = L->q_sign[6 * st + k] * d->qpos[L->q_adr[6 * st + k]];
    L->qd[3 + k] = L->q_sign[6 * st + k] * d->qvel[L->v_adr[6 * st + k]];
  }
}

static void apply(const mjModel* m, mjData* d, Loop* L, const double* u, const double* Rt) {
  int st = L->stance, sw = 1 - st;
  mju_zero(d->ctrl, m->nu);
  double lim = L->cop_margin * L->plate_half * L->force[st], um = L->max_torque;
  if (lim > um) lim = um;
  double u3 = u[0] < -lim ? -lim : (u[0] > lim ? lim : u[0]);
  /* after a push's reaction, while the stance plate carries less than load_gate: the torques on a
     leg the ground does not hold spin that leg, so they are scaled by its load (u3 is already) */
  double gate = L->gate_on && L->force[st] < L->load_gate ? L->force[st] / L->load_gate : 1.0;
  for (int k = 0; k < 7; k++) {
    double v = k == 0 ? u3 : gate * (u[k] < -um ? -um : (u[k] > um ? um : u[k]));
    d->ctrl[L->act[7 * st + k]] = L->act_sign[7 * st + k] * v;
    L->u[k] = v;
  }
  double psi = atan2(Rt[3], Rt[0]), c = cos(psi), s = sin(psi), M[9], e[3];
  for (int j = 0; j < 3; j++) {  /* M = Rz(-psi) Rt */
    M[j] = c * Rt[j] + s * Rt[3 + j]; M[3 + j] = -s * Rt[j] + c * Rt[3 + j]; M[6 + j] = Rt[6 + j];
  }
  zyx(M, e);
  double tgt[3] = {-e[2], -e[1], -e[0]};
  for (int j = 0; j < 3; j++)
    d->ctrl[L->hold_act[3 * sw + j]] = L->foot_hold_kp * wrap(tgt[j] - d->qpos[L->hold_qadr[3 * sw + j]]);
}

int walk(const mjModel* m, mjData* d, Loop* L, int budget) {
  static const casadi_real* arg[8]; static casadi_real* res[8]; static casadi_int iw[%(IW)d]; static casadi_real w[%(W)d];
  double x[18], xd[18], grf[3], toe[3], hc, kp = L->kp, kd = L->kd, dt = m->opt.timestep;
  int st = L->stance, sw = 1 - st;
  if (!L->forces_known) { plate_forces(m, d, L, L->force); L->forces_known = 1; }
  double Rt[9];
  for (;;) {
    mju_copy(Rt, d->xmat + 9 * L->tibia[sw], 9);  /* the swing tibia as the last kinematics had it */
    mj_step1(m, d);  /* kinematics and velocities at the present state; the controls come next */
    measure(m, d, L);
    if (L->n == L->settle) {
      for (int i = 0; i < 9; i++) L->qd_settled[i] = L->qd[i];
      L->toe0[0] = d->xpos[3 * L->foot[st]]; L->toe0[1] = d->xpos[3 * L->foot[st] + 1]; L->settled = 1;
    }
    L->theta = -L->q[1] - L->q[3] / 2;
    if (L->theta >= L->earliest && L->force[sw] > L->touchdown_n) return %(TOUCHDOWN)d;
    if (L->hc && L->theta >= L->theta_c) L->hc = 0;
    hc = L->hc;
    for (int i = 0; i < 9; i++) { x[i] = L->q[i]; x[9 + i] = L->qd[i]; }
    arg[0] = x; arg[1] = L->P; arg[2] = &hc; arg[3] = &kp; arg[4] = &kd;
    res[0] = xd; res[1] = grf; res[2] = L->u; res[3] = L->y; res[4] = toe;
    closed_loop(arg, res, iw, w, 0);
    for (int k = 0; k < 7; k++) if (fabs(L->y[k]) > L->ymax) L->ymax = fabs(L->y[k]);
    for (int k = 0; k < 7; k++) L->u_law[k] = L->u[k];
    apply(m, d, L, L->u_law, Rt);
    if (L->push_at == L->push_at && L->theta >= L->push_at) { L->push_at = NAN; return %(PUSH)d; }
    L->t_before = d->time;
    mj_step2(m, d);
    if (d->warning[mjWARN_BADQACC].number) return %(UNSTABLE)d;
    L->n += 1;
    plate_forces(m, d, L, L->force);
    if (d->xpos[3 * L->torso + 2] < L->fall_height * L->leg_length) return %(FALL)d;
    L->slide = 0.0;
    if (L->settled) {
      double dx = d->xpos[3 * L->foot[st]] - L->toe0[0], dy = d->xpos[3 * L->foot[st] + 1] - L->toe0[1];
      L->slide = sqrt(dx * dx + dy * dy);
    }
    if (L->slide > L->slip_m) return %(SLIP)d;
    if (L->n * dt > L->step_timeout_s) return %(TIMEOUT)d;
    L->unloaded = L->force[st] < 1e-6 ? L->unloaded + dt : 0.0;
    if (L->unloaded > L->lift_s && L->n * dt > L->lift_s) return %(LIFTOFF)d;
    if (L->n %% L->sample_every == 0 && L->n_samples < L->cap) sample(m, d, L);
    if (--budget == 0) return %(BUDGET)d;
  }
}
"""


def _mujoco_flags() -> tuple[str, ...]:
    """Compile and link against the MuJoCo of the ``mujoco`` package (its headers and library)."""
    root = os.path.dirname(mujoco.__file__)
    lib = next(f for f in sorted(os.listdir(root)) if f.startswith("libmujoco.so"))
    return ("-I" + os.path.join(root, "include"), os.path.join(root, lib), "-Wl,-rpath," + root)


def compiled_loop(controller: BipedModel, degree: int):
    """The C loop of a controller's law for Bezier degree ``degree``, compiled (cached).

    Args:
        controller: the controller's model; degree: M of its gaits.
    Returns:
        ctypes function walk(m, d, Loop*, budget) -> event.
    """
    key = (controller.params_hash, degree)
    if key not in _LOADED:
        _LOADED[key] = _build(controller, degree)
    return _LOADED[key]


def _build(controller: BipedModel, degree: int):
    f = closed_loop_function(controller, degree, foot=False)  # the loop clips u3 with the measured force
    gen = ca.CodeGenerator("closed_loop.c", {"with_header": False})
    gen.add(f)
    sz_arg, sz_res, sz_iw, sz_w = f.sz_arg(), f.sz_res(), f.sz_iw(), f.sz_w()
    if sz_arg > 8 or sz_res > 8:
        raise ValueError("the closed loop takes more arguments than the C loop passes")
    src = gen.dump() + _LOOP_C % (dict(MAX_P=MAX_P, IW=max(sz_iw, 1), W=max(sz_w, 1)) |
                                  {e.name: int(e) for e in Event})
    lib = compile_c(f"mujoco_loop_{controller.params_hash}_d{degree}", src, _mujoco_flags())
    fn = lib.walk
    fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(Loop), ctypes.c_int]
    fn.restype = ctypes.c_int
    return fn


def as_array(field) -> np.ndarray:
    """A ctypes array field as a numpy view."""
    return np.ctypeslib.as_array(field)
