"""The biped's boundary-value oracles against the engine (two independent
implementations: scipy's DOP853 on the model's equations, and the package's
compiled event-driven maps).

:mod:`gaitatlas.models.biped.bvp`, the literature's formulation with all event
times unknowns, holds the engine's gallops and its branches are the engine's;
:mod:`gaitatlas.models.biped.hopping_galloping` locates the galloping branch
point on forward hopping where the event-driven map has its split multiplier
at +1."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.gaits import find_gait
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.models import get_model
from gaitatlas.models.biped import bvp
from gaitatlas.models.biped import hopping_galloping as hgp

GALLOP = "asymmetric-double-stance"


@pytest.fixture(scope="module")
def gallop():
    """A forward gallop (bipedal galloping, E 1.540) of the engine, as an atlas
    point (state, footfalls, stride time)."""
    g = find_gait("biped", GALLOP, {"xd": 0.0676, "yd": -1.1688, "alpha_l": 0.8271, "alpha_r": -0.9753},
                  fix="xd")
    m = g.metrics()
    point = {"state": g.state, "stride_time": m.stride_time,
             "footfalls": [{"leg": f.leg, "touchdown": f.touchdown, "liftoff": f.liftoff} for f in m.footfalls]}
    return g, point


def test_the_oracle_has_the_model_defaults():
    p = get_model("biped").spec.params_dict(get_model("biped").spec.params(None))
    assert bvp.K == p["k_leg"]
    assert bvp.W2 == pytest.approx(p["omega_swing"] ** 2, rel=1e-15)
    assert hgp.OMEGA == pytest.approx(p["omega_swing"], rel=1e-15)


def test_a_gallop_of_the_engine_solves_the_literature_equations(gallop):
    g, point = gallop
    assert g.metrics().speed > 0.01
    u = bvp.from_point(point)
    # ρ, λ, μ: the left leg lands last in the stride (it is in stance at the
    # section) and lifts off after the right one
    rho, lam, mu, T = u[5:]
    assert 0 < mu < lam < rho < T
    assert np.max(np.abs(bvp.residual(u))) <= 1e-9
    assert bvp.energy(u) == pytest.approx(g.pmap.energy(g.pmap.vector(g.state)), abs=1e-12)
    assert bvp.energy(u) == pytest.approx(1.540096, abs=1e-5)
    assert bvp.loading(u) == pytest.approx(0.59964, abs=1e-4)   # the landing leg is loaded
    # not a residual that vanishes anyway: a left touch-down 1e-3 late misses
    late = u.copy()
    late[5] += 1e-3
    assert np.max(np.abs(bvp.residual(late))) > 1e-4


def test_the_literature_branch_through_a_gallop_is_the_engine_s_galloping_branch(gallop):
    g, point = gallop
    pmap = g.pmap
    br = bvp.follow(bvp.from_point(point), 0.01, 1.8, 6)
    assert len(br.points) == 6
    energies = [bvp.energy(u) for u in br.points]
    assert np.all(np.diff(energies) < 0) and energies[-1] < energies[0] - 0.005
    for u in br.points:
        assert np.max(np.abs(bvp.residual(u))) <= 1e-9
        z = pmap.vector({"xd": u[0], "yd": u[1], "alpha_l": u[3], "alpha_r": u[2]})
        r = pmap(z)
        assert r.outcome.ok
        assert np.max(np.abs(r.z - z)) <= 1e-8          # a fixed point of the event map
        assert r.time == pytest.approx(u[8], abs=1e-9)  # with the same stride time
        assert pmap.energy(z) == pytest.approx(bvp.energy(u), abs=1e-12)


@pytest.fixture(scope="module")
def second_hopping_branch():
    """The second forward-hopping branch (in-place branch point at ẏ0 = −1.1085)
    between E 2.3 and 2.9, from a rough guess corrected by the continuation."""
    pts = hgp.hopping_branch(np.array([1.43, -1.126, 0.32, 2.725]), 2.9, ds=0.03, points=60)
    return [u for u in pts if hgp.hop_energy(u) > 2.3]


def _split_multiplier(pmap, u):
    """The multiplier of the event map whose eigenvector moves the legs apart."""
    J, _ = pmap.jacobian(pmap.vector({"xd": u[0], "yd": u[1], "alpha_l": u[2], "alpha_r": u[2]}), 1e-6)
    w, V = np.linalg.eig(J)
    i = pmap.keys.index("alpha_l"), pmap.keys.index("alpha_r")
    return w[np.argmax(np.abs(V[i[0]] - V[i[1]]))].real


def test_hops_of_the_independent_integrator_are_fixed_points_of_the_event_map(second_hopping_branch):
    pmap = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    assert len(second_hopping_branch) >= 5
    for u in second_hopping_branch:
        assert np.max(np.abs(hgp.hop_residual(u))) <= 1e-9
        z = pmap.vector({"xd": u[0], "yd": u[1], "alpha_l": u[2], "alpha_r": u[2]})
        r = pmap(z)
        assert r.outcome.ok
        assert np.max(np.abs(r.z - z)) <= 1e-8
        assert pmap.energy(z) == pytest.approx(hgp.hop_energy(u), abs=1e-12)
        assert hgp.landing_rate(u) < 0  # the feet land from above here (B4)
        # the hop is a solution of the literature's equations on both sides
        for side in (hgp.BEFORE, hgp.AFTER):
            assert np.max(np.abs(bvp.residual(hgp.bvp_point(u, side)))) <= 1e-8


def test_sigma2_vanishes_on_both_sides_where_the_split_multiplier_crosses_one(second_hopping_branch):
    pmap = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    mu = np.array([_split_multiplier(pmap, u) for u in second_hopping_branch])
    cross = int(np.flatnonzero(np.diff(np.sign(mu - 1.0)))[0])   # mu passes +1 between cross, cross + 1
    assert mu[0] < 1.0 < mu[-1]
    for side in (hgp.BEFORE, hgp.AFTER):
        s = np.array([hgp.sigma2(u, side) for u in second_hopping_branch])
        k = int(np.argmin(s))
        assert k in (cross, cross + 1), (side, k, cross, s)
        # a sharp dip: ten times below the ends of the stretch (E 2.3 … 2.9)
        assert s[k] < 0.1 * min(s[0], s[-1]), (side, s)
