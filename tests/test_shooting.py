"""Multiple shooting with event times as unknowns (gaits/shooting.py, docs/models.md S5),
checked against the event-driven Poincaré map (an independent formulation: event
search instead of guards), analytic flight, and Newton's convergence order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, ShootingProblem, shoot_gait, solve_shooting


BIPED_GAITS = {
    # (pattern, guess held at its ẋ): forward running, forward hopping (both legs
    # lift off and land together: coinciding events), double-humped walking
    "running": ("symmetric-single-stance", [0.0774, -1.0049, 0.0277, 0.0276, -0.0498]),
    "hopping": ("asymmetric-double-stance",
                {"xd": 0.05, "yd": -0.70, "alpha_l": 0.013, "alpha_r": 0.013}),
    "walking": ("symmetric-single-double-stance",
                {"xd": 0.3284, "yd": -0.0587, "alpha_l": -0.2183, "alpha_r": 0.3814}),
}


def event_driven_gait(name):
    pattern, guess = BIPED_GAITS[name]
    pm = PoincareMap("biped", pattern, rtol=1e-12, atol=1e-12)
    sol = find_periodic(pm, guess, fix="xd", tol=1e-11)
    assert sol.converged, sol.reason
    return pm, sol.z


@pytest.fixture(scope="module", params=sorted(BIPED_GAITS))
def biped_gait(request):
    return (request.param, *event_driven_gait(request.param))


def test_shooting_recovers_the_event_driven_gait(biped_gait):
    """From a state 1e-4 off, at the gait's energy: the same section state, the
    event-driven map's event times, and the residual at the rounding floor."""
    name, pm, z = biped_gait
    res = shoot_gait(pm, z + 1e-4, energy=pm.energy(z))
    assert res.converged, res.newton.reason
    assert res.residual <= 1e-12
    assert res.feasibility.ok, res.feasibility.reason
    np.testing.assert_allclose(res.z, z, atol=1e-8)
    sched = EventSchedule.from_map(pm, z)
    np.testing.assert_allclose(res.times, sched.times, atol=1e-8)
    assert abs(pm.energy(res.z) - pm.energy(z)) <= 1e-11


def test_shooting_multipliers_agree_with_the_event_driven_map(biped_gait):
    """Where no events coincide, against the event-driven map's central
    differences; on hopping, where both legs lift off and land at one instant,
    the event-driven map is only piecewise smooth (a perturbation splits the
    legs one way or the other) and the shooting multipliers are those of one of
    its pieces (one-sided differences towards each event order, GaitFamily)."""
    from gaitatlas.continuation.gaits import GaitFamily

    name, pm, z = biped_gait
    res = shoot_gait(pm, z, energy=pm.energy(z))
    mu_ms = np.sort_complex(res.multipliers)
    assert np.min(np.abs(mu_ms - 1.0)) <= 1e-7        # the family's trivial +1
    fam = GaitFamily(pm, fd_step=1e-6)
    orders = fam.kink_orders(z)
    if len(orders) == 1:
        J, _ = pm.jacobian(z, 1e-5)
        # the event-driven map's central differences are the less accurate of the two
        np.testing.assert_allclose(mu_ms, np.sort_complex(np.linalg.eigvals(J)), atol=2e-6)
        return
    assert name == "hopping"
    gaps = [np.max(np.abs(np.sort_complex(np.linalg.eigvals(fam.side_monodromy(z, o))) - mu_ms))
            for o in orders]
    assert min(gaps) <= 1e-6, gaps


def test_newton_is_quadratic_where_events_coincide():
    """Forward hopping: both legs lift off at one instant and land at one
    instant. The shooting equations of that event order stay smooth there, so
    Newton converges quadratically (each residual below ~ the square of the last,
    up to a constant) down to the rounding floor."""
    pm, z = event_driven_gait("hopping")
    sched = EventSchedule.from_map(pm, z)
    t = sched.times
    assert abs(t[0] - t[1]) < 1e-9 and abs(t[2] - t[3]) < 1e-9   # two pairs of coinciding events
    res = shoot_gait(pm, z + 1e-4, fix="xd")
    h = res.newton.history
    assert res.converged and h[-1] <= 1e-12
    big = [r for r in h if r > 1e-11]
    for r0, r1 in zip(big, big[1:]):
        assert r1 <= 50.0 * r0 ** 2, h
    # the event-driven map's own Newton (finite differences across the
    # coinciding events) needs more iterations for the same start
    sol = find_periodic(pm, z + 1e-4, fix="xd", tol=1e-11)
    assert len(h) <= sol.iterations + 1


def test_every_guard_vanishes_at_its_event_time(biped_gait):
    name, pm, z = biped_gait
    res = shoot_gait(pm, z, energy=pm.energy(z))
    ps = res.problem.evaluate(res.u)
    assert np.max(np.abs(ps.guards)) <= 1e-12
    # the schedule's events are the model's touch-downs and lift-offs, and the
    # last one is the section's terminal touch-down
    assert res.problem.schedule.names[-1].startswith("touchdown_")


def test_replayed_jacobian_is_smooth_in_the_step():
    """Central differences of replayed passes agree between steps 1e-5 and 1e-6
    to ~1e-8 (differences across re-chosen adaptive steps would not)."""
    pm, z = event_driven_gait("running")
    sched = EventSchedule.from_map(pm, z)
    u = np.concatenate([z, sched.times])
    a = ShootingProblem(pm, sched, fd_step=1e-5, jacobian="fd").residual_and_jacobian(u)[1]
    b = ShootingProblem(pm, sched, fd_step=1e-6, jacobian="fd").residual_and_jacobian(u)[1]
    assert np.max(np.abs(a - b)) <= 1e-7


def test_flight_flow_is_the_analytic_parabola_and_swing_oscillation():
    """The fixed-mode flow of the biped in flight: ballistic trunk, each swing
    leg a harmonic oscillator of frequency omega_swing (docs/models.md B3 in the air)."""
    pm = PoincareMap("biped", "symmetric-single-stance")
    kern = pm.kernel
    w = math.sqrt(5.0)
    y0 = np.array([0.0, 1.2, 0.7, 0.4, 0.1, -0.2, 0.3, -0.5])
    y = y0.copy()
    z = np.zeros(pm.model_module.N_DISC)           # both legs in swing
    work = np.empty(kern.WORK_SIZE)
    fr = np.zeros(4096)
    T = 1.3
    st, n = kern._flow(0.0, T, y, z, pm.p, 1e-12, 1e-12, fr, 0, False, work)
    assert st == 0 and n > 0
    expect = [0.7 * T, 1.2 + 0.4 * T - 0.5 * T * T, 0.7, 0.4 - T,
              0.1 * math.cos(w * T) + 0.3 / w * math.sin(w * T),
              -0.2 * math.cos(w * T) - 0.5 / w * math.sin(w * T)]
    np.testing.assert_allclose(y[:6], expect, atol=1e-11)
    # replaying the recorded steps gives the same end state (up to the rounding
    # of the step times, stored as fractions of the interval)
    y2 = y0.copy()
    kern._flow(0.0, T, y2, z, pm.p, 1e-12, 1e-12, fr, n, True, work)
    np.testing.assert_allclose(y2, y, rtol=0, atol=1e-14)
    # a negative interval integrates backwards: there and back is the identity
    kern._flow(T, 0.0, y2, z, pm.p, 1e-12, 1e-12, fr, 0, False, work)
    np.testing.assert_allclose(y2, y0, atol=1e-10)


_NAN_FLOW = """
import numpy as np
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, ShootingProblem
from gaitatlas.hybrid.status import NON_FINITE
pm = PoincareMap("biped", "symmetric-single-stance")
kern = pm.kernel
z = np.zeros(pm.model_module.N_DISC)
work, fr = np.empty(kern.WORK_SIZE), np.zeros(4096)
y = np.array([0.0, 1.2, 0.7, np.nan, 0.1, -0.2, 0.3, -0.5])
st, n = kern._flow(0.0, 1.3, y, z, pm.p, 1e-12, 1e-12, fr, 0, False, work)
assert st == NON_FINITE and n == 0, (st, n)
y = np.array([0.0, 1.2, 0.7, 0.4, 0.1, -0.2, 0.3, np.inf])
st, n = kern._flow(0.0, -1.3, y, z, pm.p, 1e-12, 1e-12, fr, 0, False, work)
assert st == NON_FINITE, (st, n)
# a pass whose first interval runs far backwards (a far-off Newton iterate,
# seen on quadruped_pairs) ends non-finite instead of stepping on
pm = PoincareMap("quadruped_pairs", "pronking", {"J": float("inf")}, rtol=1e-12, atol=1e-12)
u = np.array([-43.2440399, 4.9845454, 308.047303, -2041.45813, 2846109.43, 10993177.9, -22973.6762,
              0.150708713, 2.04871387, 1.01026435, 9.46977864, 3739030.68, 5.93217708])
names = ("touchdown_F", "touchdown_H", "liftoff_H", "touchdown_H", "arm_H", "liftoff_F", "apex")
sched = EventSchedule(tuple(pm.spec.event_names.index(n) for n in names), names, u[pm.dim:])
ps = ShootingProblem(pm, sched).evaluate(u)
assert ps.status == NON_FINITE, ps.reason
print("ok")
"""


def test_a_non_finite_state_ends_the_fixed_mode_flow():
    """A NaN or inf in the state ends a fixed-mode interval with NON_FINITE.
    Before, the NaN step size passed every comparison and the rejected steps
    were not counted, so the flow looped for ever (the timed stage of the
    quadruped_pairs atlas hung in one shooting pass). Run in a subprocess
    with a time limit: compiled code cannot be interrupted."""
    import os
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _NAN_FLOW], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ))
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


def test_crossed_event_times_are_reported_as_a_footfall_change():
    pm, z = event_driven_gait("walking")
    sched = EventSchedule.from_map(pm, z)
    prob = ShootingProblem(pm, sched)
    t = sched.times.copy()
    assert prob.check(prob.unknowns(z, t)).ok
    t[0], t[1] = t[1], t[0]
    feas = prob.check(prob.unknowns(z, t))
    assert not feas.ok and feas.swapped == [(sched.names[0], sched.names[1])]
    assert "traded places" in feas.reason


def test_a_solution_of_the_wrong_schedule_is_not_a_gait():
    """Shooting with the running stride's events from a walking state: whatever
    Newton finds, the check compares it with the event-driven map."""
    pm_run, z_run = event_driven_gait("running")
    sched = EventSchedule.from_map(pm_run, z_run)
    # drop the swing leg's arming: the schedule then differs from the map's
    bad = EventSchedule(sched.kinds[:1] + sched.kinds[2:], sched.names[:1] + sched.names[2:],
                        np.delete(sched.times, 1))
    prob = ShootingProblem(pm_run, bad)
    res = solve_shooting(prob, prob.unknowns(z_run, bad.times), energy=pm_run.energy(z_run))
    assert not res.feasibility.ok
    assert "event-driven map fires" in res.feasibility.reason or not res.converged


@pytest.mark.parametrize("model,name", [("hopper", "stable-hop"), ("biped_slip", "run"),
                                        ("quadruped_aoa", "trot"), ("quadruped_aoa", "bound")])
def test_shooting_works_for_every_model_through_its_section(model, name):
    """The same code on other models' named gaits (trot: diagonal legs land
    together; bound: twelve events): converged, feasible, and multipliers as the
    event-driven map's."""
    from gaitatlas.api import find_named_gait

    g, _ = find_named_gait(model, name)
    pm = PoincareMap(model, g.pmap.pattern.name, g.params, rtol=1e-12, atol=1e-12)
    z = pm.vector(g.state)
    res = shoot_gait(pm, z, energy=pm.energy(z))
    assert res.converged and res.residual <= 1e-12, res.newton.reason
    assert res.feasibility.ok, res.feasibility.reason
    np.testing.assert_allclose(res.z, z, atol=1e-8)
    J, _ = pm.jacobian(z, 1e-5)
    np.testing.assert_allclose(np.sort_complex(res.multipliers),
                               np.sort_complex(np.linalg.eigvals(J)), atol=2e-6)


def _matched_gap(a, b) -> float:
    """Largest distance between two multiplier sets, matched one to one."""
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max())


#: a guess on bipedal galloping with two flight phases (ẋ ≈ 3.29), just past
#: the footfall change where its double stance vanished (test_footfall_crossing)
TWO_FLIGHT_GALLOP = [3.2870, -1.47e-4, 0.78963, -0.79031, -2.31311]


@pytest.mark.parametrize("case", sorted(BIPED_GAITS) + ["two-flight gallop"])
def test_shooting_multipliers_equal_the_exact_event_driven_ones(case):
    """Two formulations: the multiple-shooting equations' implicit-function
    monodromy and the event-driven map's variational equations with
    saltation matrices (docs/models.md M8, M9) give the same multipliers to
    1e-7 on forward gaits of four patterns, also where both legs lift off and
    land at one instant (hopping), with the shooting Jacobian's replayed
    differences (``jacobian="fd"``) as with its exact one (the default). In
    place only the exact one does (tests/test_shooting_exact.py): there the
    replayed differences step a perturbation of the leg angles with the steps
    of a vertical motion and miss by 5e-3 and more."""
    if case == "two-flight gallop":
        pm = PoincareMap("biped", "asymmetric-single-stance", rtol=1e-12, atol=1e-12)
        sol = find_periodic(pm, TWO_FLIGHT_GALLOP, fix="xd", tol=1e-11)
        assert sol.converged, sol.reason
        z = sol.z
    else:
        pm, z = event_driven_gait(case)
    J, _ = pm.jacobian(z, method="exact")
    for jacobian in ("exact", "fd"):
        res = shoot_gait(pm, z, energy=pm.energy(z), jacobian=jacobian)
        assert res.converged and res.feasibility.ok, res.feasibility.reason
        assert _matched_gap(res.multipliers, np.linalg.eigvals(J)) <= 1e-7, jacobian
