"""Certificate, AWAF fits and the drift study on the robot's own stride maps (issue 5)."""

import json
import math

import numpy as np

from driftless.config import DriftConfig
import pytest

from driftless.errors import DomainError
from driftless.stability.dwell import dwell_bound


def test_lyapunov_equation(pipe):
    cert = pipe.certificate
    for p, pc in enumerate(cert.primitives):
        J, S = np.asarray(pc.jacobian), np.asarray(pc.S)
        assert np.allclose(J.T @ S @ J - S, -np.eye(2), atol=1e-10)
        assert np.all(np.linalg.eigvalsh(S) > 0)


def test_decrease_holds_at_sampled_points_of_true_map(pipe, rng):
    """(12) on {V_p <= c_p}, re-checked here on fresh samples of the exact stride map."""
    cert = pipe.certificate
    for p, pc in enumerate(cert.primitives):
        z, S, c = np.asarray(pc.z_star), np.asarray(pc.S), pc.c
        L = np.linalg.cholesky(np.linalg.inv(S))
        u = rng.normal(size=(300, 2))
        u *= (rng.random((300, 1)) ** 0.5) / np.linalg.norm(u, axis=1, keepdims=True)
        Z = z + math.sqrt(c) * u @ L.T
        V = np.einsum("ij,jk,ik->i", Z - z, S, Z - z)
        Zn = pipe.waf.batch(p, Z).z_next
        Vn = np.einsum("ij,jk,ik->i", Zn - z, S, Zn - z)
        assert np.all(np.isfinite(Vn))
        assert np.all(Vn <= cert.epsilon * V + 1e-15)


def test_dwell_time_matches_13(pipe):
    cert = pipe.certificate
    bound = math.log(cert.mu * cert.omega_max / cert.omega_min) / math.log(1 / cert.epsilon)
    assert cert.dwell_bound == pytest.approx(bound, rel=1e-12)
    assert cert.N_d == max(1, math.ceil(bound - 1e-12))
    assert dwell_bound(cert.mu, cert.omega, cert.epsilon) == pytest.approx(bound)
    assert cert.R >= cert.R_required


def test_awaf_reproduces_waf_at_nodes_within_fit_error(pipe):
    """At the mesh nodes in M-bar (where Theorem 1 keeps z and the fit is made) AWAF equals the
    exact map to within the fit's own residual."""
    from driftless.arcs import Mesh
    awaf, cert = pipe.awaf, pipe.certificate
    nodes = Mesh(awaf.box, pipe.cfg.fit.mesh_n).nodes
    Z = nodes[cert.in_Mbar(nodes)]
    assert len(Z) > 50
    errs = awaf.fit_errors()
    for p, name in enumerate(awaf.primitives):
        ex, ap = pipe.waf.batch(p, Z), awaf.batch(p, Z)
        assert ex.ok.all() and ap.ok.all()
        tol = {f: e["train_max"] * (1 + 1e-6) + 1e-12 for f, e in errs[name].items()}
        assert np.max(np.abs(ap.z_next[:, 0] - ex.z_next[:, 0])) <= tol["rho1"]
        assert np.max(np.abs(ap.z_next[:, 1] - ex.z_next[:, 1])) <= tol["rho2"]
        assert np.max(np.abs(ap.dq1 - ex.dq1)) <= tol["dq1"]
        assert np.max(np.abs(ap.l - ex.l)) <= tol["l"]
        assert np.max(np.abs(ap.s - ex.s)) <= tol["s"]


BOUNDS = {"rho1": 1e-5, "rho2": 1e-5, "dq1": 1e-4, "l": 1e-4, "s": 1e-4}  # rad/s, rad, m, rad


def test_fit_residuals_below_bounds(pipe):
    """Held-out (cell-centre) errors of the default fits: rho below 1e-5 rad/s, dq1 and s below
    1e-4 rad, l below 0.1 mm."""
    for name, fns in pipe.awaf.fit_errors().items():
        for fn, e in fns.items():
            assert e["heldout_max"] < BOUNDS[fn], (name, fn, e)


def test_outside_domain_is_an_error(pipe):
    awaf = pipe.awaf
    far = np.array(awaf.box.center) + 2 * awaf.box.radius
    with pytest.raises(DomainError, match="outside"):
        awaf.strict(0, far[None, :])
    b = awaf.batch(0, far[None, :])
    assert not b.ok[0]


def test_drift_study_deterministic_and_awaf_beats_nwa(pipe):
    a = pipe.drift(DriftConfig(5, 20, 7)).to_dict()
    b = pipe.drift(DriftConfig(5, 20, 7)).to_dict()
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert set(a) >= {"nwa", "awaf", "sequences", "length", "seed"}
    assert a["awaf"]["mean_m"] * 50 < a["nwa"]["mean_m"]


def test_theorem1_holds_for_the_shipped_library(pipe):
    """The issue's targets: M-bar inside D (checked on the ellipses' boundaries), mu a certified
    bound, N_d <= 2 at kappa = 0.0002, and the fixed points close together."""
    from driftless.stability.lyapunov import lyapunov_value
    cert = pipe.certificate
    assert cert.kappa == 0.0002 and cert.theorem1_holds and cert.mbar_in_domain and cert.N_d <= 2
    for q in range(len(cert.primitives)):
        M = cert.boundary(q, "M", 720)
        for p, pc in enumerate(cert.primitives):
            assert lyapunov_value(M, pc.z_star, pc.S).max() <= pc.c  # every M_q inside every {V_p <= c_p}
    zs = np.array(cert.z_stars)
    assert max(np.linalg.norm(a - b) for a in zs for b in zs) <= 0.015
    assert abs(pipe.library.reports[1].dq1_deg) >= 44.0


def test_certify_cli_is_loud_when_theorem1_fails(pipe, tmp_path):
    """A library made to fail (the shipped base with its second turning coefficient pushed the other
    way, hs_aux = +0.1, so the turning fixed points pull 0.055 apart): exit 3, one line naming the sets, and the JSON keeps every
    key of the contract plus theorem1_holds; the shipped library exits 0."""
    import dataclasses
    import subprocess
    import sys

    from driftless.gaits import build_library
    lib = pipe.library
    base = dataclasses.replace(lib.base, hs_aux=0.1)
    bad = build_library(pipe.model, base, lib.names, lib.betas, lib.fixed_points[0], lib.steps_per_step)
    bad.save(tmp_path / "apart.json")

    def certify(*extra):
        return subprocess.run([sys.executable, "-m", "driftless.cli", "certify", "--json", "--quiet", "--cache",
                               str(pipe.cache), *extra], capture_output=True, text=True)
    pipe.certificate  # computed once in the session cache
    ok = certify()
    assert ok.returncode == 0 and json.loads(ok.stdout)["theorem1_holds"] is True and not ok.stderr.strip()
    r = certify("--library", str(tmp_path / "apart.json"))
    d = json.loads(r.stdout)
    assert r.returncode == 3 and d["theorem1_holds"] is False and d["mbar_in_domain"] is False
    assert {"epsilon", "kappa", "mu", "omega", "dwell_bound", "N_d", "R", "R_required", "z_bar", "levels_c",
            "mbar_in_domain"} <= set(d)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Theorem 1 does not hold" in lines[0] and "M-bar is not inside" in lines[0]


def test_mu_is_a_certified_bound_on_the_robot(pipe):
    """mu(kappa) used in (13) is the S-procedure bound; dense sampling never exceeds it."""
    cert = pipe.certificate
    assert cert.mu_is_bound and cert.mu >= cert.mu_sampled and cert.mu <= 1.01 * cert.mu_sampled
    assert cert.N_d >= dwell_bound(cert.mu, cert.omega, cert.epsilon)


def test_switching_with_dwell_stays_in_the_trapping_set(pipe):
    """Theorem 1 on the true maps: seeded random switching with dwell N_d, started in M-underbar,
    stays in M-bar and never falls."""
    from driftless.experiments.drift import draw_sequences
    cert = pipe.certificate
    rng = np.random.default_rng(3)
    zs = np.array(cert.z_stars)
    cand = zs.mean(axis=0) + rng.uniform(-0.05, 0.05, size=(4000, 2))
    starts = cand[cert.in_Munder(cand)][:24]
    assert len(starts) == 24
    seqs = draw_sequences(len(starts), 60, len(zs), seed=5, dwell=cert.N_d)
    z = starts.copy()
    for k in range(seqs.shape[1]):
        for p in np.unique(seqs[:, k]):
            idx = np.flatnonzero(seqs[:, k] == p)
            arc = pipe.waf.batch(int(p), z[idx])
            assert arc.ok.all(), f"fall at stride {k + 1}"
            z[idx] = arc.z_next
        assert cert.in_Mbar(z).all(), f"left M-bar at stride {k + 1}"


def test_the_fit_disk_does_not_cap_the_certified_levels(pipe):
    """The certified levels end at the edge of the map's domain or where (12) fails, never at the
    sampling disk: every c_p lies below the largest sub-level set inside the fit disk."""
    cert = pipe.certificate
    r = cert.config.fit_radius
    for pc in cert.primitives:
        disk_cap = float(np.min(np.linalg.eigvalsh(pc.S))) * r ** 2
        assert pc.c <= pc.c_cap < disk_cap
