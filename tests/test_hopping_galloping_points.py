"""docs/results/hopping_galloping_points.py: the literature's boundary-value
problem locates the galloping branch point on forward hopping where the
event-driven map has its split multiplier at +1 (two independent
implementations: scipy's DOP853 with a closed-form flight, and the package's
engine)."""

from __future__ import annotations

import importlib
import os
import sys

import numpy as np
import pytest

from gaitatlas.gaits.poincare import PoincareMap

RESULTS = os.path.join(os.path.dirname(__file__), os.pardir, "docs", "results")


@pytest.fixture(scope="module")
def hgp():
    sys.path.insert(0, os.path.abspath(RESULTS))
    try:
        yield importlib.import_module("hopping_galloping_points")
    finally:
        sys.path.remove(os.path.abspath(RESULTS))


@pytest.fixture(scope="module")
def second_hopping_branch(hgp):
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


def test_hops_of_the_independent_integrator_are_fixed_points_of_the_event_map(hgp, second_hopping_branch):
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
            assert np.max(np.abs(hgp.L.residual(hgp.bvp_point(u, side)))) <= 1e-8


def test_sigma2_vanishes_on_both_sides_where_the_split_multiplier_crosses_one(hgp, second_hopping_branch):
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
