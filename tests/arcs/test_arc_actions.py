"""NWA (16), WAF (17) and AWAF (18) action models."""

import json

import numpy as np
import pytest

from driftless.arcs.actions import AWAF, FUNCTIONS, NWA, WAF
from driftless.arc import ArcBatch
from driftless.errors import ConfigError, DomainError, DriftlessError


def states(n, seed=0, spread=0.05):
    return np.array([2.2, 0.78]) + spread * np.random.default_rng(seed).uniform(-1, 1, (n, 2))


def test_nwa_ignores_the_state_and_uses_the_fixed_point_values(exact):
    nwa = NWA.from_waf(exact, exact.fixed_points)
    assert nwa.name == "nwa" and nwa.primitives == ("R1", "R2", "R3")
    Z = states(7)
    for p in range(3):
        arc = nwa.batch(p, Z)
        ref = exact(p, np.array([exact.fixed_points[p]]))
        assert np.array_equal(arc.z_next, np.tile(exact.fixed_points[p], (7, 1)))
        assert np.all(arc.dq1 == ref.dq1[0]) and np.all(arc.l == ref.l[0]) and np.all(arc.s == ref.s[0])
        assert arc.ok.all()
    assert np.array_equal(nwa.batch(1, Z).l, nwa.batch(1, Z[::-1] + 10.0).l)


def test_nwa_rejects_a_non_fixed_point_and_round_trips(exact):
    with pytest.raises(DriftlessError, match="not a fixed point"):
        NWA.from_waf(exact, [(2.21, 0.78), *exact.fixed_points[1:]])
    nwa = NWA.from_waf(exact, exact.fixed_points)
    assert NWA.from_dict(json.loads(json.dumps(nwa.to_dict()))) == nwa
    with pytest.raises(ConfigError):
        NWA.from_dict({"primitives": ["R1"]})


def test_waf_is_the_exact_map(exact):
    waf = WAF(exact, ("R1", "R2", "R3"))
    Z = states(5)
    arc, ref = waf.batch(2, Z), exact(2, Z)
    assert waf.name == "waf"
    assert np.array_equal(arc.z_next, ref.z_next) and np.array_equal(arc.s, ref.s)
    with pytest.raises(ConfigError, match="primitive index"):
        waf.batch(3, Z)
    with pytest.raises(ConfigError, match=r"\(n, 2\)"):
        waf.batch(0, Z.ravel())


def arc_values(arc: ArcBatch, fn):
    return {"rho1": arc.z_next[:, 0], "rho2": arc.z_next[:, 1]}.get(fn, getattr(arc, fn, None))


def test_awaf_at_mesh_nodes_and_check_points_is_within_the_reported_error(awaf, exact, mesh_values):
    nodes, check = mesh_values.mesh.nodes, mesh_values.mesh.check
    for p in range(3):
        for pts, kind in ((nodes, "train"), (check, "heldout")):
            approx, ref = awaf.batch(p, pts), exact(p, pts)
            for k, fn in enumerate(FUNCTIONS):
                err = np.abs(arc_values(approx, fn) - arc_values(ref, fn))
                reported = getattr(awaf.fits[p][k], f"{kind}_max")
                assert err.max() <= reported * (1 + 1e-6) + 1e-15


def test_awaf_reproduces_the_quadratic_stride_map_and_approximates_the_rest(awaf, exact):
    Z = states(300, seed=3)
    for p in range(3):
        a, e = awaf.batch(p, Z), exact(p, Z)
        assert np.max(np.abs(a.z_next - e.z_next)) < 1e-10  # rho_p is quadratic, fitted at degree 3
        assert np.max(np.abs(a.dq1 - e.dq1)) < 1e-8
        assert np.max(np.abs(a.l - e.l)) < 1e-7 and np.max(np.abs(a.s - e.s)) < 1e-7
    errs = awaf.fit_errors()
    assert set(errs) == {"R1", "R2", "R3"} and set(errs["R2"]) == set(FUNCTIONS)
    assert set(errs["R2"]["dq1"]) == {"heldout_rms", "heldout_max", "train_rms", "train_max"}


def test_awaf_small_and_large_batches_and_scalar_action_agree(awaf):
    Z = states(40, seed=5)
    big = awaf.batch(1, Z)
    for n in (0, 1, 8):
        small = awaf.batch(1, Z[:n])
        assert small.z_next.shape == (n, 2) and small.ok.shape == (n,)
        assert np.allclose(small.z_next, big.z_next[:n], atol=1e-14)
        assert np.allclose(small.s, big.s[:n], atol=1e-14)
    one = awaf.action(1, Z[3])
    assert np.allclose(one, [*big.z_next[3], big.dq1[3], big.l[3], big.s[3]], atol=1e-14)


@pytest.mark.parametrize("n", [3, 30])  # scalar path and array path
def test_awaf_outside_box_flags_in_batch_and_raises_in_strict(awaf, n):
    Z = states(n, seed=7)
    Z[1] = [2.26, 0.78]
    arc = awaf.batch(0, Z)
    assert not arc.ok[1] and arc.ok[[0, 2]].all()
    assert np.isnan(arc.z_next[1]).all() and np.isnan(arc.l[1]) and np.isfinite(arc.l[0])
    with pytest.raises(DomainError, match=r"2\.26"):
        awaf.strict(0, Z)
    with pytest.raises(DomainError, match="outside the AWAF box"):
        awaf.action(0, Z[1])
    assert awaf.strict(0, np.delete(Z, 1, axis=0)).ok.all()


def test_awaf_round_trips_through_json(awaf):
    back = AWAF.from_dict(json.loads(json.dumps(awaf.to_dict())))
    assert back == awaf and back.name == "awaf"
    Z = states(20)
    assert np.array_equal(back.batch(2, Z).l, awaf.batch(2, Z).l)


def test_awaf_rejects_inconsistent_data(awaf):
    d = awaf.to_dict()
    with pytest.raises(ConfigError):
        AWAF.from_dict({"primitives": d["primitives"], "fits": d["fits"][:2]})
    moved = json.loads(json.dumps(d))
    moved["fits"][1]["l"]["center"] = [2.0, 0.78]
    with pytest.raises(ConfigError, match="share one box"):
        AWAF.from_dict(moved)
    missing = json.loads(json.dumps(d))
    del missing["fits"][0]["s"]
    with pytest.raises(ConfigError, match="AWAF"):
        AWAF.from_dict(missing)


def test_compiled_scalar_path_equals_the_numpy_path(awaf):
    """The C Horner loop of the scalar path and its numpy fallback give the same actions."""
    import dataclasses
    plain = dataclasses.replace(awaf)  # a fresh instance, its cached evaluators not yet built
    plain.__dict__["_compiled"] = None  # what a machine without a C compiler uses
    assert awaf._compiled is not None
    for z in states(20, seed=11):
        for p in range(3):
            assert np.allclose(awaf.action(p, z), plain.action(p, z), rtol=0, atol=1e-13)


def test_awaf_pickles_after_its_compiled_path_was_used(awaf):
    """The ctypes evaluator is dropped on pickling and rebuilt on first use (for Dask workers)."""
    import pickle
    z = states(1, seed=2)[0]
    before = awaf.action(0, z)
    back = pickle.loads(pickle.dumps(awaf))
    assert "_compiled" not in back.__dict__ and back.action(0, z) == before
