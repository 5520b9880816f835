"""The periodicity toolkit (gaits/periodicity.py): maps at explicit parameters,
the Jacobian's parameter columns, the energy gradient as the redundant
equation, the family condition and the damped Newton's two step rules."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.gaits.nearest import NearestOptions, find_nearest
from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.periodicity import (
    NearestStep,
    damped_newton,
    energy_gradient,
    family_condition,
    residual,
    residual_and_jacobian,
)
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.model import ParameterError

MODEL = "biped_slip"
WALK = {"xd": 0.3, "y": 0.96, "yd": 0.0}
PARAMS = {"k_leg": 20.0, "alpha0": 0.35}


@pytest.fixture(scope="module")
def walk():
    """The walk of biped_slip at k_leg 20, alpha0 0.35 (its map and section state)."""
    pm = PoincareMap(MODEL, "walking", PARAMS)
    sol = find_periodic(pm, WALK, fix="xd")
    assert sol.converged, sol.reason
    return pm, sol.z


def test_with_params_is_the_map_at_those_parameters_and_leaves_the_map(walk):
    pm, z = walk
    p0 = pm.p.copy()
    other = pm.with_params({"k_leg": 21.0})
    fresh = PoincareMap(MODEL, "walking", {"k_leg": 21.0, "alpha0": 0.35})
    assert np.array_equal(other.image(z), fresh.image(z))
    assert np.array_equal(other.p, fresh.p)
    assert np.array_equal(pm.p, p0)                       # the map itself is unchanged
    assert not np.array_equal(pm.image(z), other.image(z))
    assert np.array_equal(pm.with_params(fresh.p).image(z), fresh.image(z))
    with pytest.raises(ParameterError, match="parameters"):
        pm.with_params([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])


def test_parameter_columns_are_derivatives_at_explicit_parameters(walk):
    pm, z = walk
    p0 = pm.p.copy()
    names = pm.spec.parameter_names
    k = np.array([names.index("k_leg")])
    p = p0.copy()
    p[k] += 0.5
    r, A = residual_and_jacobian(pm, z, p, [0, 1, 2], [k])
    assert np.array_equal(pm.p, p0)
    assert np.array_equal(r, residual(pm, z, p))
    assert A.shape == (3, 4)
    # the k_leg column against a wider central difference of fresh maps
    h = 1e-4
    fp = PoincareMap(MODEL, "walking", pm.spec.params_dict(p + h * np.eye(p.size)[k[0]])).image(z)
    fm = PoincareMap(MODEL, "walking", pm.spec.params_dict(p - h * np.eye(p.size)[k[0]])).image(z)
    np.testing.assert_allclose(A[:, 3], (fp - fm) / (2 * h), rtol=1e-5, atol=1e-7)
    # the state columns are the monodromy minus identity
    J, _ = pm.with_params(p).jacobian(z)
    np.testing.assert_array_equal(A[:, :3], J - np.eye(3))


def test_energy_gradient_is_the_left_null_vector_of_the_periodicity_jacobian(walk):
    pm, z = walk
    g = energy_gradient(pm, z)
    _, A = residual_and_jacobian(pm, z)
    # energy conservation: ∇E ⟂ range(J − I) on a periodic orbit
    assert np.linalg.norm(g @ A) < 1e-5 * np.linalg.norm(g) * np.linalg.norm(A)
    # the mid-stance energy: E = (xd² + yd²)/2 + y + k (1 − y)²/2 with the leg vertical
    xd, y, yd = z
    np.testing.assert_allclose(g, [xd, 1.0 - 20.0 * (1.0 - y), yd], rtol=1e-7, atol=1e-8)
    assert np.allclose(energy_gradient(pm, z, relative=True), g, atol=1e-7)


def test_family_condition_holds_energy_or_a_key(walk):
    pm, z = walk
    c, C = family_condition(pm, z)(z)
    assert c[0] == 0.0 and C.shape == (1, 3)
    c, C = family_condition(pm, z, "y")(z + 0.01)
    assert c[0] == pytest.approx(0.01) and C.tolist() == [[0.0, 1.0, 0.0]]
    with pytest.raises(ParameterError, match="allowed: energy, xd, y, yd"):
        family_condition(pm, z, "phi")


def test_damped_newton_least_squares_with_a_condition():
    """u on the unit circle with u1 held at 0.6: (0.8, 0.6), quadratically."""
    def system(u):
        return np.array([u @ u - 1.0]), 2.0 * u[None, :]

    out = damped_newton(system, [1.0, 0.6], residual=lambda u: system(u)[0],
                        condition=lambda u: (np.array([u[1] - 0.6]), np.array([[0.0, 1.0]])))
    assert out.converged and out.reason == "converged"
    np.testing.assert_allclose(out.u, [0.8, 0.6], atol=1e-12)
    assert out.iterations <= 6 and out.history[0] == pytest.approx(0.36)


def test_damped_newton_nearest_step_stays_in_its_box():
    """The point of the line u0 + u1 = 1 nearest to the origin is (0.5, 0.5);
    with u0 ≤ 0.2 it is (0.2, 0.8)."""
    def system(u):
        return np.array([u[0] + u[1] - 1.0]), np.array([[1.0, 1.0]])

    kw = dict(residual=lambda u: system(u)[0], stop="step", accept_floor=1e-6, min_damping=0.0)
    free = damped_newton(system, [0.0, 0.0], step=NearestStep([0.0, 0.0], [1.0, 1.0]), **kw)
    assert free.converged and free.message == "minimum-norm step"
    np.testing.assert_allclose(free.u, [0.5, 0.5], atol=1e-14)
    hi = np.array([0.2, np.inf])
    boxed = damped_newton(system, [0.0, 0.0], upper=hi,
                          step=NearestStep([0.0, 0.0], [1.0, 1.0], upper=hi), **kw)
    assert boxed.converged and boxed.message == "bounded step (SLSQP)"
    np.testing.assert_allclose(boxed.u, [0.2, 0.8], atol=1e-9)


def test_damped_newton_reports_a_failed_map(walk):
    pm, z = walk
    out = damped_newton(lambda u: residual_and_jacobian(pm, u), pm.vector({"xd": 0.3, "y": -1.0}),
                        residual=lambda u: residual(pm, u))
    assert not out.converged and out.reason.startswith("map failed: ")


def test_find_nearest_with_free_parameters_leaves_the_given_map(walk):
    pm, z = walk
    p0 = pm.p.copy()
    start = pm.as_dict(z + np.array([0.0, 0.0005, 0.0]))
    opts = NearestOptions(free_params=("k_leg",), box=0.01, state_scale=1e-3)
    gait, info = find_nearest(MODEL, "walking", start, options=opts, pmap=pm)
    assert gait.solution.converged
    assert np.array_equal(pm.p, p0)
    assert gait.pmap.params["k_leg"] == pytest.approx(20.0 + info.param_change["k_leg"])
    r = gait.pmap.image(gait.z) - gait.z
    assert np.max(np.abs(r)) < 1e-9
