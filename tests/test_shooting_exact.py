"""The exact Jacobian of the multiple-shooting equations (docs/models.md M8, M14;
docs/engine.md "Exact derivatives of the shooting equations"): against
fourth-order differences of the shooting kernel's own passes (each pass with
its own adaptive steps: an independent check), against the replayed
differences it replaces (``jacobian="fd"``), and its implicit-function
monodromy against the event-driven map's exact one (variational equations
with saltation matrices, M9: another formulation) on every biped pattern, in
place and forward, next to coinciding events, and on quadruped patterns; and
Newton's quadratic convergence on the shooting equations where events
coincide."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import BIPED_FORWARD
from scipy.optimize import linear_sum_assignment

from gaitatlas.gaits import PoincareMap, find_gait
from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.shooting import EventSchedule, ShootingProblem, shoot_gait

pytestmark = pytest.mark.xdist_group("monodromy")   # one worker compiles the variational kernels

TOL = 1e-12
#: forward biped gaits (conftest.BIPED_FORWARD and test_biped_apex.py's),
#: Newton-corrected below
FORWARD = {
    **BIPED_FORWARD,
    # bipedal galloping with two flight phases (tests/test_shooting.py)
    "two-flight gallop": ("asymmetric-single-stance",
                          [3.2870, -1.47e-4, 0.78963, -0.79031, -2.31311]),
}
#: bouncing in place (vertical legs: both legs land and lift off at one
#: instant), on every pattern but asymmetric-single-stance, which has no
#: in-place gait of its own (docs/models.md B8: its in-place orbit, running in
#: place over a full stride, lands the left leg with the right one at the
#: section, which the pattern refuses); its case is the two-flight gallop
IN_PLACE = {
    "symmetric-single-stance": {"yd": -1.3}, "asymmetric-double-stance": {"yd": -1.0},
    "symmetric-double-stance": {"yd": -2.0}, "symmetric-single-double-stance": {"yd": -1.3},
    "apex": {"y": 1.2}, "apex-alternating": {"y": 1.05},
}
BIPED_CASES = ([f"in place: {p}" for p in IN_PLACE] + [f"forward: {n}" for n in FORWARD]
               + ["forward: hopping at its apex", "forward: running at its apex"])


def _apex_state(pm, z):
    """The flight apex after the last lift-off of the map from z (as
    tests/test_biped_apex.py), the apex patterns' section state."""
    from gaitatlas.hybrid.simulate import simulate
    from gaitatlas.models import biped as B

    tr = pm.trajectory(z, dt_out=0)
    lo = [e for e in tr.events if e.name.startswith("liftoff")][-1]
    d = np.zeros(B.N_DISC)
    d[B.PHASE] = d[B.PHASE + 1] = B.ARMED
    fl = simulate("biped", lo.y, d, pm.params, t_max=float(lo.y[B.YD]), dt_out=0,
                  rtol=pm.rtol, atol=pm.atol)
    y = fl.y[-1]
    return np.array([y[B.XD], y[B.Y], y[B.AL], y[B.ALD], y[B.AR], y[B.ARD]])


def _forward(name):
    pattern, guess = FORWARD[name]
    pm = PoincareMap("biped", pattern, rtol=TOL, atol=TOL)
    if isinstance(guess, list):
        sol = find_periodic(pm, guess, fix="xd", tol=1e-11)
        assert sol.converged, sol.reason
        return pm, sol.z
    g = find_gait("biped", pattern, guess, fix="xd")
    assert g.solution.converged, g.solution.reason
    return pm, pm.vector(g.state)


def biped_case(case):
    """(map, section state) of a case of BIPED_CASES."""
    kind, name = case.split(": ")
    if kind == "in place":
        pm = PoincareMap("biped", name, rtol=TOL, atol=TOL)
        return pm, pm.vector(IN_PLACE[name])
    if name.endswith("at its apex"):
        base, pattern = (("hopping", "apex") if name.startswith("hopping")
                         else ("running", "apex-alternating"))
        pm, z = _forward(base)
        return PoincareMap("biped", pattern, pm.params, rtol=TOL, atol=TOL), _apex_state(pm, z)
    return _forward(name)


def _problem(pm, z, **kw):
    sched = EventSchedule.from_map(pm, z)
    prob = ShootingProblem(pm, sched, **kw)
    return prob, prob.unknowns(z)


def fd4_residual(prob, u, p=None, h=1e-4):
    """Fourth-order central differences of the shooting residual, each pass
    integrated with its own adaptive steps (no replay): truncation ~h⁴,
    rounding ~ the flows' error / h."""
    cols = []
    for j in range(u.size):
        hj = h * max(1.0, abs(u[j]))
        v = []
        for s in (2, 1, -1, -2):
            e = np.zeros(u.size)
            e[j] = s * hj
            v.append(prob.residual(u + e, p))
        cols.append((-v[0] + 8 * v[1] - 8 * v[2] + v[3]) / (12 * hj))
    return np.array(cols).T


def matched_gap(a, b) -> float:
    """Largest distance between two multiplier sets, matched one to one."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max())


@pytest.fixture(scope="module")
def cases():
    return {}


def _get(cases, case):
    if case not in cases:
        cases[case] = biped_case(case)
    return cases[case]


# -- the Jacobian ---------------------------------------------------------------------
@pytest.mark.parametrize("case", BIPED_CASES)
def test_exact_shooting_jacobian_against_differences(cases, case):
    """Exact ∂r/∂(z, t) against fourth-order differences of fresh passes at
    rtol = atol = 1e-13 (≤ 1e-7 relative to the Jacobian's largest entry);
    forward, where the flows are rich enough, also against the replayed
    central differences of ``jacobian="fd"``. In place the replayed
    differences are wrong (a perturbation of the leg angles is stepped with
    the steps of a vertical motion: 5e-4 … 1 off), the exact one is not."""
    pm, z = _get(cases, case)
    prob, u = _problem(pm, z)
    assert prob.jacobian_method == "exact"
    A = prob.jacobian(u)
    ref = ShootingProblem(pm, prob.schedule, rtol=1e-13, atol=1e-13, jacobian="fd")
    F = fd4_residual(ref, u)
    scale = max(1.0, float(np.max(np.abs(F))))
    err = float(np.max(np.abs(A - F)))
    assert err <= 1e-7 * scale, (case, err, scale)
    r, A2 = prob.residual_and_jacobian(u)
    np.testing.assert_array_equal(A2, A)
    np.testing.assert_array_equal(r, prob.residual(u))
    if case.startswith("forward"):
        B = ShootingProblem(pm, prob.schedule, jacobian="fd").jacobian(u)
        assert float(np.max(np.abs(A - B))) <= 1e-7 * scale, case


def test_exact_shooting_parameter_columns():
    """The parameter-group columns (each group's parameters moved together)
    against fourth-order differences in the parameters, on forward running."""
    pm, z = _forward("running")
    prob, u = _problem(pm, z)
    groups = [np.array([0]), np.array([1]), np.array([0, 1])]
    A = prob.jacobian(u, None, groups)
    assert A.shape == (u.size, u.size + 3)
    _, A2 = prob.residual_and_jacobian(u, None, groups)
    np.testing.assert_array_equal(A2, A)
    h = 1e-4
    for c, idx in enumerate(groups):
        v = []
        for s in (2, 1, -1, -2):
            p = pm.p.copy()
            p[idx] += s * h
            v.append(prob.residual(u, p))
        col = (-v[0] + 8 * v[1] - 8 * v[2] + v[3]) / (12 * h)
        np.testing.assert_allclose(A[:, u.size + c], col, atol=1e-7)
    # at other parameters the columns are those of the map there
    p = pm.p.copy()
    p[0] *= 1.1
    Ap = prob.jacobian(u, p, groups)
    Fp = fd4_residual(ShootingProblem(pm, prob.schedule, jacobian="fd"), u, p)
    assert np.max(np.abs(Ap[:, :u.size] - Fp)) <= 1e-7 * max(1.0, float(np.max(np.abs(Fp))))


# -- the monodromy -------------------------------------------------------------------
@pytest.mark.parametrize("case", BIPED_CASES)
def test_exact_shooting_monodromy_is_the_event_driven_exact_one(cases, case):
    """dP/dz = P_z − P_t G_t⁻¹ G_z from the exact shooting Jacobian and the
    event-driven map's exact monodromy (saltation matrices, M9), two
    formulations: the same matrix and multipliers to ≤ 1e-7, in place too
    (the replayed differences missed there by up to 0.19)."""
    pm, z = _get(cases, case)
    prob, u = _problem(pm, z)
    M = prob.monodromy(u)
    J, _ = pm.jacobian(z, method="exact")
    scale = max(1.0, float(np.max(np.abs(J))))
    assert float(np.max(np.abs(M - J))) <= 1e-7 * scale, case
    gap = matched_gap(np.linalg.eigvals(M), np.linalg.eigvals(J))
    assert gap <= 1e-7, (case, gap)


QUADRUPED_CASES = {
    # pronking of the leg pairs at J = inf (off the orbit: the map at any state)
    "quadruped_pairs pronking": ("quadruped_pairs", "pronking", {"J": math.inf},
                                 {"xd": 0.4, "y": 1.5, "alpha_H": 0.12, "alpha_F": 0.05,
                                  "alphad_H": -0.3, "alphad_F": 0.2}),
    # the swing-leg quadruped's trot at its branch point (tests/test_quadruped_swing.py):
    # the diagonal legs land together and lift off together
    "quadruped_swing trotting": ("quadruped_swing", "trotting", {},
                                 {"xd": 0.9875937941933, "y": 0.9979931786105,
                                  "alpha_LH": 0.5011484852249, "alphad_LH": -0.0652611033207,
                                  "alpha_RH": -0.5011484852224, "alphad_RH": -0.0652611033443,
                                  "alpha_LF": -0.5011484852248, "alphad_LF": -0.0652611033208,
                                  "alpha_RF": 0.5011484852224, "alphad_RF": -0.0652611033441}),
}


@pytest.mark.parametrize("case", [pytest.param(c, marks=[pytest.mark.heavy] if c.startswith("quadruped_swing")
                                                else []) for c in sorted(QUADRUPED_CASES)])
def test_exact_shooting_on_the_quadrupeds(case):
    """The same on a leg-pairs and a swing-leg quadruped pattern (their
    generated Jacobians, models/<name>/jacobians.py; the swing-leg
    quadruped's 16 modes compile for many minutes: heavy, `make
    test-heavy`, as its Jacobians' own test): the exact shooting
    Jacobian against the replayed differences, and its monodromy against the
    event-driven map's exact one, to ≤ 1e-7."""
    model, pattern, params, state = QUADRUPED_CASES[case]
    pm = PoincareMap(model, pattern, params, rtol=TOL, atol=TOL)
    z = pm.vector(state)
    prob, u = _problem(pm, z)
    assert prob.jacobian_method == "exact"
    A = prob.jacobian(u)
    B = ShootingProblem(pm, prob.schedule, jacobian="fd").jacobian(u)
    scale = max(1.0, float(np.max(np.abs(B))))
    assert float(np.max(np.abs(A - B))) <= 1e-7 * scale, case
    M = prob.monodromy(u)
    J, _ = pm.jacobian(z, method="exact")
    assert float(np.max(np.abs(M - J))) <= 1e-7 * max(1.0, float(np.max(np.abs(J))))
    assert matched_gap(np.linalg.eigvals(M), np.linalg.eigvals(J)) <= 1e-7


# -- Newton ---------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["in place: asymmetric-double-stance", "forward: hopping",
                                  "in place: apex"])
def test_newton_on_the_exact_shooting_equations_is_quadratic_where_events_coincide(cases, case):
    """Hopping in place and forward hopping (both legs land at one instant,
    with the section's terminal touch-down, and lift off at one instant) and
    hopping in place read at its apex: Newton with the exact Jacobian from a
    start 1e-4 off (every unknown) at the gait's energy reaches ≤ 1e-12, each
    residual above 1e-11 below 50 × the square of the one before."""
    pm, z = _get(cases, case)
    res = shoot_gait(pm, z + 1e-4, energy=pm.energy(z), tol=1e-12)
    h = res.newton.history
    msg = f"{case}: residual history " + ", ".join(f"{r:.2e}" for r in h)
    assert res.converged and h[-1] <= 1e-12, msg
    big = [r for r in h if r > 1e-11]
    assert len(big) >= 2, msg
    for r0, r1 in zip(big, big[1:]):
        assert r1 <= 50.0 * r0 ** 2, msg
    t = res.times
    assert np.min(np.abs(np.diff(np.sort(t)))) < 1e-9, msg        # the events do coincide
    fd = shoot_gait(pm, z + 1e-4, energy=pm.energy(z), tol=1e-12, jacobian="fd")
    np.testing.assert_allclose(res.z, fd.z, atol=1e-9)


def test_the_timed_strides_use_the_exact_jacobian():
    """TimedStride (follow_timed, cross_timed, the explorer's timed stage)
    takes the exact Jacobian by default."""
    from gaitatlas.gaits.timed import TimedStride

    pm, z = _forward("walking")
    st = TimedStride(pm, EventSchedule.from_map(pm, z))
    assert st.problem.jacobian_method == "exact"
    with pytest.raises(Exception, match="jacobian"):
        ShootingProblem(pm, st.schedule, jacobian="complex")
