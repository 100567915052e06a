"""certify(): the whole certificate of Theorem 1 on synthetic primitives, serialisation, errors."""

import dataclasses
import json
import math

import numpy as np
import pytest

from driftless.errors import ConfigError, DriftlessError
from driftless.stability import Certificate, CertificateConfig, certify
from driftless.stability.lyapunov import sample_sublevel
from driftless.stability.region import decrease_ratio

J = np.array([[0.15, 0.05], [-0.03, 0.02]])
FAST = CertificateConfig(n_fit_samples=800, n_check_samples=2000, n_set_samples=5000)


def quadratic_map(z_star):
    def rho(Z):
        D = Z - z_star
        return z_star + D @ J.T + np.stack([2 * D[:, 0] ** 2 - 3 * D[:, 0] * D[:, 1],
                                            1.5 * D[:, 1] ** 2 + 4 * D[:, 0] ** 3], -1)
    return rho


def primitives(spread):
    z0 = np.array([2.2, 0.78])
    zs = [z0, z0 + spread * np.array([1.0, 0.3]), z0 + spread * np.array([-1.0, 0.3])]
    return [quadratic_map(z) for z in zs], zs, [J] * 3


@pytest.fixture(scope="module")
def cert():
    return certify(*primitives(0.01), FAST)


def test_certificate_numbers_consistent_with_theorem_1(cert):
    lin = max(p.linear_ratio for p in cert.primitives)
    assert lin < cert.epsilon < 1
    assert cert.epsilon == pytest.approx(lin + cert.config.epsilon_margin * (1 - lin))
    for p, rho in zip(cert.primitives, primitives(0.01)[0]):
        assert np.max(np.abs(J.T @ p.S @ J - p.S + np.eye(2))) < 1e-10
        assert 0 < p.c <= p.c_sos <= p.c_cap
        assert p.sampled_max_ratio <= cert.epsilon
        Z = sample_sublevel(p.z_star, p.S, p.c, 20000, np.random.default_rng(11))
        assert np.max(decrease_ratio(rho, Z, p.z_star, p.S)) <= cert.epsilon
    assert np.all(cert.omega >= cert.kappa)
    hand = math.log(cert.mu * cert.omega.max() / cert.omega.min()) / math.log(1 / cert.epsilon)
    assert cert.dwell_bound == pytest.approx(hand, rel=1e-12)
    assert cert.N_d == max(1, math.ceil(hand)) and cert.N_d >= hand
    assert cert.mu > 1
    assert cert.z_bar == pytest.approx(np.mean(cert.z_stars, axis=0))
    assert cert.R == max(0.05, cert.R_required)
    assert cert.mbar_in_domain and cert.munder_nonempty
    assert cert.munder_fixed_points == (0, 1, 2)


def test_certificate_sets(cert):
    rng = np.random.default_rng(2)
    N = np.vstack([sample_sublevel(z, S, cert.kappa, 2000, rng) for z, S in zip(cert.z_stars, cert.Ss)])
    assert np.all(cert.in_N(N)) and np.all(cert.in_Mbar(N))
    M = np.vstack([cert.boundary(p, "M", 2000) for p in range(3)])
    assert np.all(cert.in_Mbar(M)) and np.all(cert.in_domain(M))
    assert np.all(cert.in_ball(M, cert.R_required)) and np.all(cert.in_ball(M))
    assert np.all(cert.in_M(0, cert.boundary(0, "M")))
    assert np.all(cert.in_Munder(np.array(cert.z_stars)))
    far = np.array([[2.2 + 0.2, 0.78]])
    assert not cert.in_Mbar(far)[0] and not cert.in_domain(far)[0]


def test_smaller_kappa_needs_longer_dwell_and_gives_tighter_box(cert):
    small, large = cert.with_kappa(2e-5), cert.with_kappa(2e-3)
    assert small.mu > cert.mu > large.mu
    assert small.dwell_bound > cert.dwell_bound > large.dwell_bound
    assert small.R_required < cert.R_required < large.R_required
    assert small.primitives is cert.primitives


def test_far_apart_primitives_reported_outside_domain():
    """Fixed points pulled apart: M-bar leaves D, the theorem does not hold, and the one-line reason
    names the sets; every reported violation is real (a boundary point of M_q has V_p > c_p)."""
    from driftless.stability.lyapunov import ellipse_boundary, lyapunov_value
    cert = certify(*primitives(0.08), FAST)
    assert not cert.mbar_in_domain and not cert.theorem1_holds
    v = cert.mbar_violations()
    assert v and all(r > 1 for _, _, r in v)
    for p, q, r in v:
        pc, qc = cert.primitives[p], cert.primitives[q]
        worst = lyapunov_value(ellipse_boundary(qc.z_star, qc.S, cert.omega[q], 2000), pc.z_star, pc.S).max()
        assert worst / pc.c == pytest.approx(r, rel=1e-3)
    line = cert.premise_failure()
    assert "\n" not in line and "M-bar is not inside" in line and f"M_{v[0][1] + 1}" in line
    assert cert.summary()["theorem1_holds"] is False


def test_close_primitives_satisfy_theorem1_with_a_certified_mu(cert):
    """M-bar inside D and mu a certified bound (never below the sampled estimate): the theorem
    holds, and N_d satisfies (13) with the reported numbers."""
    import math
    assert cert.mbar_in_domain and cert.mbar_violations() == []
    assert cert.mu >= cert.mu_sampled >= 1.0 and cert.mu_is_bound
    assert cert.theorem1_holds and cert.premise_failure() == ""
    rhs = math.log(cert.mu * max(cert.omega) / min(cert.omega)) / math.log(1 / cert.epsilon)
    assert cert.N_d >= rhs and cert.N_d == max(1, math.ceil(rhs))


def test_json_round_trip(cert):
    d = cert.to_dict()
    text = json.dumps(d)
    back = Certificate.from_dict(json.loads(text))
    assert back.to_dict() == d
    assert isinstance(back.primitives[0].S, np.ndarray)
    with pytest.raises(ValueError):
        back.omega[0] = 1.0  # arrays are read-only
    with pytest.raises(ConfigError, match="missing"):
        Certificate.from_dict({k: v for k, v in d.items() if k != "mu"})


def test_given_epsilon_below_linear_rate_fails():
    with pytest.raises(DriftlessError, match="linear decrease rate"):
        certify(*primitives(0.01), dataclasses.replace(FAST, epsilon=0.01))


def test_wrong_fixed_point_and_unstable_jacobian_fail():
    maps, zs, Js = primitives(0.01)
    with pytest.raises(DriftlessError, match="not a fixed point"):
        certify(maps, [zs[0] + 0.01, zs[1], zs[2]], Js, FAST)
    with pytest.raises(DriftlessError, match="spectral radius"):
        certify(maps, zs, [2 * np.eye(2)] + Js[1:], FAST)


def test_certification_failure_is_a_driftless_error():
    z = np.array([2.2, 0.78])
    expanding = lambda Z: z + 1.5 * (Z - z)  # noqa: E731  (Jacobian claimed stable, map is not)
    with pytest.raises(DriftlessError, match="primitive 0: certification failed"):
        certify([expanding], [z], [J], FAST)


def test_bad_inputs_name_the_field():
    maps, zs, Js = primitives(0.01)
    with pytest.raises(ConfigError) as e:
        certify(maps, [zs[0], zs[1], np.array([1.0, np.nan])], Js, FAST)
    assert e.value.field == "fixed_points[2]"
    with pytest.raises(ConfigError) as e:
        certify(maps, zs, Js[:2], FAST)
    assert e.value.field == "maps"


@pytest.mark.parametrize("field,value", [
    ("kappa", 0.0), ("kappa", -1e-4), ("epsilon", 1.0), ("epsilon", 0.0), ("epsilon", "x"),
    ("epsilon_margin", 1.0), ("poly_degree", 0), ("poly_degree", 7), ("poly_degree", 2.5),
    ("fit_radius", 0.0), ("n_fit_samples", 10), ("n_check_samples", 5), ("check_rounds", 0),
    ("check_shrink", 1.0), ("bisection_iters", 0), ("n_set_samples", 1), ("R", -0.05), ("seed", -1),
])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ConfigError) as e:
        dataclasses.replace(CertificateConfig(), **{field: value}).validate()
    assert e.value.field == field and e.value.value == value
    with pytest.raises(ConfigError) as e:
        certify(*primitives(0.01), dataclasses.replace(CertificateConfig(), **{field: value}))
    assert e.value.field == field


def test_config_from_dict():
    assert CertificateConfig.from_dict({}) == CertificateConfig()
    cfg = CertificateConfig.from_dict({"kappa": 1e-3, "epsilon": 0.3, "poly_degree": 4})
    assert cfg.kappa == 1e-3 and cfg.epsilon == 0.3 and cfg.poly_degree == 4
    assert CertificateConfig.from_dict(cfg.to_dict()) == cfg
    assert "epsilon" not in CertificateConfig().to_dict()
    with pytest.raises(ConfigError) as e:
        CertificateConfig.from_dict({"kapa": 1e-3})
    assert e.value.field == "kapa"
    with pytest.raises(ConfigError) as e:
        CertificateConfig.from_dict({"epsilon": 1.5})
    assert e.value.field == "epsilon"
    with pytest.raises(ConfigError) as e:
        CertificateConfig.from_dict({"epsilon": "auto"})
    assert e.value.field == "epsilon"
