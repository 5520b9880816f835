"""Bipedal galloping back into forward hopping (issue 13, docs/models.md M14: swing grazes, rejoining).

The two-flight galloping branch of the default biped (pattern
``asymmetric-single-stance``) ends, for the event-driven map, at v 6.088,
E 19.666, where the swing foot of the left leg grazes the ground in
mid-flight. With the event times as unknowns (§2 Decision 12: a swing foot
passes the ground) the gait goes on to v 10.92, E 60.67 (a speed fold),
where the left lift-off crosses the right touch-down (the double stance
comes back: ``asymmetric-double-stance``), and down to v 9.70, E 48.37,
where both legs lift off and land together: a forward-hopping gait.

Independent checks: the literature's boundary-value problem
(``models/biped/bvp.py``, scipy DOP853, nothing of the compiled engine) at
gaits of both stretches; the model's energy after every event; the place
where the legs meet is a fixed point of the *event-driven* forward-hopping
map (both legs touching down together) found by its own Newton iteration.
The start is the last point of that branch (8+ digits).
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
from gaitatlas.gaits.timed import TimedStride, follow_through
from gaitatlas.models.biped import bvp
from gaitatlas.models.biped import dynamics as D

#: the last point of the event-driven two-flight galloping branch (v 6.088, E 19.666)
START = {"xd": 6.178969752171124, "yd": -0.09814652957769855, "alpha_r": 0.9621550881522952,
         "alpha_l": -1.5270681864690483, "alphad_l": -2.2107841448780112}


@pytest.fixture(scope="module")
def loop():
    pm = PoincareMap("biped", "asymmetric-single-stance", rtol=1e-12, atol=1e-12)
    z = np.array([START[k] for k in pm.keys])
    sched = EventSchedule.from_map(pm, z)
    st = TimedStride(pm, sched)
    sol = solve_shooting(st.problem, np.concatenate([z, sched.times]), tol=1e-11)
    assert sol.converged
    t = np.linalg.svd(st.jacobian(sol.u))[2][-1]
    h = 1e-6
    if st.energy(sol.u + h * t) < st.energy(sol.u):
        t = -t                                       # towards higher energy (faster)
    pieces = follow_through(st, sol.u, t, max_crossings=1, energy_max=100.0, speed_max=20.0,
                            max_points=2000, ds_max=0.02)
    return pieces


def _bvp_u(stride, u):
    """The boundary-value problem's unknowns (ẋ, ẏ, α_r, α_l, α̇_l, ρ, λ, μ, T) of a timed full-stride gait."""
    k = dict(zip(stride.keys, u))
    ald = k.get("alphad_l")
    if ald is None:                                  # the left leg in stance at the section: its kinematic rate
        y0 = np.cos(k["alpha_r"])
        fl = y0 * np.tan(k["alpha_l"])
        ald = (-k["xd"] * y0 - fl * k["yd"]) / (fl * fl + y0 * y0)
    return np.array([k["xd"], k["yd"], k["alpha_r"], k["alpha_l"], ald, k["t_touchdown_l"], k["t_liftoff_l"],
                     k["t_liftoff_r"], k["t_touchdown_r"]])


def test_the_two_flight_gallop_goes_on_past_the_swing_graze_and_turns_back_into_double_stance(loop):
    (b1, c1), (b2, _c2) = loop
    s1 = b1.stride
    assert s1.pmap.pattern.name == "asymmetric-single-stance"
    v = np.array([s1.speed(u) for u in b1.points])
    e = np.array([s1.energy(u) for u in b1.points])
    # regression pins (this code): the speed fold and the footfall change
    assert v.max() == pytest.approx(10.922, abs=2e-3)
    assert e[np.argmax(v)] == pytest.approx(60.67, abs=0.05)
    assert c1 is not None and sorted(c1.events) == ["liftoff_l", "touchdown_r"]
    assert b2.stride.pmap.pattern.name == "asymmetric-double-stance"
    assert b2.stride.schedule.names == ("liftoff_l", "liftoff_r", "touchdown_l", "touchdown_r")
    # past the graze the event-driven map no longer fires the schedule (the
    # swing foot lands early), and the timed gait's swing foot passes below the ground
    u = b1.points[20]
    assert EventSchedule.from_map(s1.pmap, u[:s1.dim]).names != s1.schedule.names
    ps = s1.problem.evaluate(u)
    assert ps.ok


@pytest.mark.parametrize("piece", [0, 1])
def test_gaits_on_the_new_stretch_solve_the_boundary_value_problem(loop, piece):
    br = loop[piece][0]
    s = br.stride
    for u in br.points[5::40]:
        assert s.check(u).ok
        assert np.max(np.abs(s.residual(u))) < 1e-9
        assert np.max(np.abs(bvp.residual(_bvp_u(s, u)))) < 1e-8          # scipy, independent
        ps = s.problem.evaluate(u)
        e0 = s.energy(u)
        for i in range(s.m):                                              # after every event
            assert D.energy(ps.ev_y[i], ps.ev_z[i], s.pmap.p) == pytest.approx(e0, abs=1e-9)


def test_the_gallop_rejoins_forward_hopping_where_both_legs_meet(loop):
    b2, c2 = loop[1]
    s = b2.stride
    assert c2 is not None and c2.at is not None          # the legs' events cross: located exactly
    at = c2.at
    k = dict(zip(s.keys, at))
    # both lift-offs together, and (with them) both touch-downs and both leg angles
    assert k["t_liftoff_l"] == pytest.approx(k["t_liftoff_r"], abs=1e-10)
    assert k["t_touchdown_l"] == pytest.approx(k["t_touchdown_r"], abs=1e-6)
    assert k["alpha_l"] == pytest.approx(k["alpha_r"], abs=1e-6)
    v, e = s.speed(at), s.energy(at)
    assert v == pytest.approx(9.700, abs=2e-3) and e == pytest.approx(48.37, abs=0.02)   # pins
    # independent: the event-driven forward-hopping map's own fixed point at that energy
    hop = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    z = at[:s.dim]
    sol = find_periodic(hop, z, energy=e, tol=1e-10)
    assert sol.converged
    assert np.max(np.abs(hop(sol.z).z - sol.z)) < 1e-9
    assert np.linalg.norm(sol.z - z) < 1e-6


def test_the_explorer_names_the_swing_graze_and_measures_distances_to_polylines(loop):
    from gaitatlas.explorer.timed import _segment_distance, swing_graze_events

    b1 = loop[0][0]
    s = b1.stride
    assert swing_graze_events(s, b1.points[0]) == []              # the event-driven gait itself
    got = swing_graze_events(s, b1.points[20])
    assert len(got) == 1 and got[0].startswith("touchdown_l at t ")
    t = float(got[0].split()[-1])
    assert 0.5 < t < s.schedule.times[1] - 0.5                     # in mid-flight, long before its landing
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert _segment_distance(pts, np.array([0.5, 0.3])) == pytest.approx(0.3)
    assert _segment_distance(pts, np.array([1.2, 0.5])) == pytest.approx(0.2)
    assert _segment_distance(pts, np.array([-1.0, 0.0])) == pytest.approx(1.0)


#: the last point of the event-driven triple-humped walking branch (v 0.1602, E 0.98884;
#: ``symmetric-single-double-stance``), where the left swing foot touches the ground in mid-swing
WALK_END = {"xd": 0.17028421873071914, "yd": -0.03462824427269092, "alpha_l": -0.11555596226465323,
            "alpha_r": 0.26005685170666665}


def test_walking_goes_on_past_the_swing_foot_graze_until_a_flight_appears():
    from gaitatlas.gaits.timed import footfall_schedule

    pm = PoincareMap("biped", "symmetric-single-double-stance", rtol=1e-12, atol=1e-12)
    z = np.array([WALK_END[k] for k in pm.keys])
    full = EventSchedule.from_map(pm, z)
    # the map lands the swing foot unloaded (a refused landing), arms it, then lands it
    assert full.names == ("liftoff_l", "touchdown_l", "arm_l", "touchdown_l")
    sched = footfall_schedule(pm, z, full)
    assert sched.names == ("liftoff_l", "touchdown_l")
    assert sched.times[1] == pytest.approx(full.times[3], abs=1e-12)
    st = TimedStride(pm, sched)
    u0 = np.concatenate([z, sched.times])
    assert st.check(u0).ok and np.max(np.abs(st.residual(u0))) < 1e-9
    t = np.linalg.svd(st.jacobian(u0))[2][-1]
    if t[0] > 0:
        t = -t                                               # slower
    (br, cr), = follow_through(st, u0, t, max_crossings=0, energy_max=3.0, speed_max=3.0, max_points=400,
                               ds_max=0.02)
    # pins (this code): down to v 0.0434, where the right stance leg reaches
    # rest length before the left one lands (a flight phase would appear)
    assert st.speed(br.points[-1]) == pytest.approx(0.0434, abs=1e-3)
    assert "event missed: liftoff_r" in br.stop_reason
    for u in br.points[3::6]:
        assert st.check(u).ok
        k = dict(zip(st.keys, u))
        # independent: a full stride of the boundary-value problem (the half
        # stride twice, mirrored), scipy's DOP853
        tau, sig = k["t_touchdown_l"], k["t_liftoff_l"]
        y0, fl = np.cos(k["alpha_r"]), np.cos(k["alpha_r"]) * np.tan(k["alpha_l"])
        ald = (-k["xd"] * y0 - fl * k["yd"]) / (fl * fl + y0 * y0)
        ub = np.array([k["xd"], k["yd"], k["alpha_r"], k["alpha_l"], ald, tau, sig, tau + sig, 2 * tau])
        assert np.max(np.abs(bvp.residual(ub))) < 1e-8
        ps = st.problem.evaluate(u)
        for i in range(st.m):
            assert D.energy(ps.ev_y[i], ps.ev_z[i], pm.p) == pytest.approx(st.energy(u), abs=1e-9)
