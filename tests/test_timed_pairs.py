"""Footfall changes where a pair of events appears or vanishes (issue 13, docs/models.md M14 item 4, §2 Decision 14).

Triple-humped walking of the default biped, continued with event times as
unknowns past its swing graze (v 0.1602), ends at v 0.0434 because its
stance leg (the right one) would reach its rest length in mid-stance: twice,
at mirror-image times of its time-symmetric half stride. There the leg's
length touches 1 tangentially, and past it the right leg lifts off and lands
again twice (two short flights: ``gaitatlas.gaits.timed_pairs``). That
branch runs through v = 0 to the mirror image of the place where the flights
appeared, where they vanish again, and the gait goes on as backward
triple-humped walking (the mirror image of the branch it left).

Independent checks: the gaits with the inserted pairs solve the
boundary-value problem of ``models/biped/bvp.py`` (scipy DOP853, nothing of
the compiled engine) to 1e-8 and conserve its energy across every event to
1e-9; at the located change the oracle's right-leg length peaks at exactly 1
(both peaks), at the located time; the place where the flights vanish is the
mirror image (ẋ, α → −ẋ, −α) of the one where they appeared, found from the
other side by the same Newton. The start is the last point of the default
atlas's timed triple-humped walking branch (17 digits).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule
from gaitatlas.gaits.timed import DOUBLE_ROOT_TOL, TimedStride, follow_through
from gaitatlas.models import get_model
from gaitatlas.models.base import Model
from gaitatlas.models.biped import bvp
from gaitatlas.models.biped import dynamics as D

#: the last two points of the timed triple-humped walking branch (v 0.0434, E 1.0006)
PREV = {"xd": 0.04548888042657195, "yd": -0.06400494170002198, "alpha_l": -0.03296342923629893,
        "alpha_r": 0.07130153507661588, "t_liftoff_l": 0.8669931691804078, "t_touchdown_l": 2.3991296542151215}
LAST = {"xd": 0.04547293990783953, "yd": -0.06400767637973159, "alpha_l": -0.0329520330743613,
        "alpha_r": 0.0712765074356148, "t_liftoff_l": 0.8669919160069107, "t_touchdown_l": 2.3991317979560196}
KEYS = ("xd", "yd", "alpha_l", "alpha_r", "t_liftoff_l", "t_touchdown_l")


def _mirror(u):
    """The mirror image (walking the other way) of a double-stance section state with its times."""
    u = np.array(u, float)
    u[[0, 2, 3]] *= -1.0
    return u


@pytest.fixture(scope="module")
def chain():
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    names = ("liftoff_l", "touchdown_l")
    sched = EventSchedule(tuple(pm.spec.event_names.index(n) for n in names), names,
                          np.array([LAST["t_liftoff_l"], LAST["t_touchdown_l"]]))
    st = TimedStride(pm, sched)
    u0, up = np.array([LAST[k] for k in KEYS]), np.array([PREV[k] for k in KEYS])
    return follow_through(st, u0, u0 - up, max_crossings=2, max_points=200, ds_max=0.02)


def _right_leg_peaks(u):
    """The oracle's right-leg length over the right leg's single stance of the
    walking half stride u (keys KEYS): (time, length) of its two peaks."""
    xd, yd, al, ar, tlo, ttd = u
    s = np.zeros(8)
    s[1], s[2], s[3], s[4], s[5] = np.cos(ar), xd, yd, al, ar
    feet = [s[1] * np.tan(al), np.sin(ar)]
    s[6], s[7] = bvp.stance_rate(s, feet[0]), bvp.stance_rate(s, feet[1])
    s = solve_ivp(bvp.rhs, (0.0, tlo), s, method="DOP853", rtol=1e-12, atol=1e-12,
                  args=([True, True], feet)).y[:, -1]
    sol = solve_ivp(bvp.rhs, (tlo, ttd), s, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True,
                    args=([False, True], feet))

    def length(t):
        x = sol.sol(t)
        return float(np.hypot(feet[1] - x[0], x[1]))

    ts = np.linspace(tlo, ttd, 2001)
    ls = np.array([length(t) for t in ts])
    peaks = []
    for j in range(1, len(ts) - 1):
        if ls[j] >= ls[j - 1] and ls[j] >= ls[j + 1] and ls[j] > 0.999:
            r = minimize_scalar(lambda t: -length(t), bracket=(ts[j - 1], ts[j], ts[j + 1]),
                                options={"xtol": 1e-12})
            peaks.append((float(r.x), -float(r.fun)))
    return peaks


def test_the_partner_hook():
    assert Model.timed_event_partner(None, 0) is None
    biped = get_model("biped")
    assert biped.timed_event_partner(D.LIFTOFF_R) == D.TOUCHDOWN_R
    assert biped.timed_event_partner(D.TOUCHDOWN_L) == D.LIFTOFF_L
    assert biped.timed_event_partner(D.APEX) is None


def test_two_flights_appear_where_the_stance_leg_touches_its_rest_length(chain):
    (b0, c0), (b1, _), _ = chain
    assert b0.ended_by is not None and b0.ended_by.missed is not None
    assert b0.ended_by.missed[1] == D.LIFTOFF_R
    assert c0 is not None and c0.change == "appeared"
    assert c0.events == ["liftoff_r", "touchdown_r", "liftoff_r", "touchdown_r"]
    assert b1.stride.schedule.names == ("liftoff_l", "liftoff_r", "touchdown_r", "liftoff_r", "touchdown_r",
                                        "touchdown_l")
    at, st = c0.at, b0.stride
    assert at is not None
    assert np.max(np.abs(st.residual(at))) < 1e-10
    # the oracle: the right leg's length peaks at exactly its rest length, at
    # the located time, and so does its mirror-time peak (both flights at once)
    peaks = _right_leg_peaks(at)
    assert len(peaks) == 2
    (t1, l1), (t2, l2) = peaks
    assert abs(l1 - 1.0) < 1e-10
    assert abs(t1 - c0.at_time) < 1e-7
    assert abs(l2 - 1.0) < 1e-10
    # regression pins (this code): where
    assert st.speed(at) == pytest.approx(0.0433848, abs=1e-6)
    assert st.energy(at) == pytest.approx(1.00058353, abs=1e-7)


def test_gaits_with_the_flights_solve_the_oracle(chain):
    (_, _), (b1, _), _ = chain
    st = b1.stride
    assert len(b1.points) > 20
    for u in b1.points[1::max(1, len(b1.points) // 5)]:
        t = u[st.dim:]
        assert np.all(np.diff(t) > 0)                                    # two flights of positive length
        assert st.check(u).ok
        r, drift = bvp.double_stance_half_stride(*u[:4], list(zip(st.schedule.names, t)))
        assert np.max(np.abs(r)) < 1e-8
        assert drift < 1e-9
    v = np.array([st.speed(u) for u in b1.points])
    assert v.max() > 0.04 and v.min() < -0.04                           # through standing still


def test_the_flights_vanish_at_the_mirror_image_of_where_they_appeared(chain):
    (_, c0), (b1, c1), (b2, _) = chain
    assert c1 is not None and c1.change == "vanished"
    assert c1.events == ["liftoff_r", "touchdown_r", "liftoff_r", "touchdown_r"]
    assert b2.stride.schedule.names == ("liftoff_l", "touchdown_l")
    # found from the other side (the last points of the branch with the
    # flights), the same place mirrored: the time-symmetry of the model
    assert np.max(np.abs(c1.at - _mirror(c0.at))) < 1e-9
    assert abs(c1.at_time - c0.at_time) < 1e-7
    # past it: backward triple-humped walking, the mirror image of the start
    st = b2.stride
    assert all(st.speed(u) < 0 for u in b2.points)
    lines = np.array(b2.points)
    d = np.min(np.linalg.norm(lines[:, :4] - _mirror([LAST[k] for k in KEYS])[:4], axis=1))
    assert d < 0.02
    r, drift = bvp.double_stance_half_stride(*b2.points[5][:4], list(zip(st.schedule.names, b2.points[5][4:])))
    assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9


def test_an_event_next_to_its_double_root_is_not_missed(chain):
    """Where a pair meets, the engine may fire the pair's first event a little
    before its scheduled time (the flow's rounding moves a double root): that
    is the scheduled event, within DOUBLE_ROOT_TOL, not a missed one."""
    (_, _), (b1, _), _ = chain
    st = b1.stride
    last = np.asarray(b1.points[-1], float)
    gap = last[st.dim + 2] - last[st.dim + 1]
    assert 0 < gap < 1e-4                                                # the flight closing up
    assert DOUBLE_ROOT_TOL == 1e-5
    assert st.check(last).ok


#: the last two points but one of the default atlas's timed skipping branch past
#: its swing graze (v 0.998, E 2.3858), where its left lift-off reaches the right touch-down
SKIP = ({"xd": 1.8990685032772177, "yd": 6.40838278618266e-05, "alpha_l": -0.9488085155712781,
         "alpha_r": 0.9489506609705447, "t_liftoff_l": 0.00012846447048477975, "t_liftoff_r": 0.6271483454185922,
         "t_touchdown_r": 3.461757192668358, "t_touchdown_l": 4.088777073616361},
        {"xd": 1.8990578299748428, "yd": 1.725126669445684e-05, "alpha_l": -0.9488777938411104,
         "alpha_r": 0.9489159905605282, "t_liftoff_l": 3.4523968797402904e-05, "t_liftoff_r": 0.6271462092152242,
         "t_touchdown_r": 3.461665204200596, "t_touchdown_l": 4.08877688944715})


@pytest.fixture(scope="module")
def skipping():
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    names = ("liftoff_l", "liftoff_r", "touchdown_r", "touchdown_l")
    keys = ("xd", "yd", "alpha_l", "alpha_r") + tuple(f"t_{n}" for n in names)
    sched = EventSchedule(tuple(pm.spec.event_names.index(n) for n in names), names,
                          np.array([SKIP[1][f"t_{n}"] for n in names]))
    st = TimedStride(pm, sched)
    u0, u1 = (np.array([s[k] for k in keys]) for s in SKIP)
    return follow_through(st, u1, u1 - u0, max_crossings=1, max_points=60, ds_max=0.02)


def test_a_lift_off_crossing_the_section_event_backwards_moves_into_the_previous_half_stride(skipping):
    (b0, c0), (b1, _) = skipping
    assert b0.ended_by is not None and b0.ended_by.before_start == [0]
    assert c0 is not None and c0.change == "crossed the section event backwards"
    st = b1.stride
    assert st.pmap.pattern.name == "symmetric-single-stance"
    # the left lift-off of this half stride is the right one of the previous
    # (relabelled, §2 Decision 14), now just before the left touch-down
    assert st.schedule.names == ("liftoff_r", "touchdown_r", "liftoff_r", "touchdown_l")
    # the located crossing: the left lift-off at the right touch-down, a gait
    # of the old schedule for the oracle too
    at = c0.at
    assert at is not None and abs(at[4]) < 1e-12
    r, drift = bvp.double_stance_half_stride(*at[:4], list(zip(b0.stride.schedule.names, at[4:])))
    assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    # past it: gaits of the single-stance half stride for the oracle, going on from the crossing
    for u in b1.points[::10]:
        xd, yd, ar, al, ald = u[:5]
        r, drift = bvp.half_stride(xd, yd, al, ar, list(zip(st.schedule.names, u[5:])), ald=ald)
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    first = dict(zip(st.keys, b1.points[0]))
    assert max(abs(first[k] - v) for k, v in zip(("xd", "yd", "alpha_l", "alpha_r"), at[:4])) < 1e-2
    # regression pins (this code): where
    assert b0.stride.speed(at) == pytest.approx(0.997786, abs=2e-5)
    assert b0.stride.energy(at) == pytest.approx(2.385774, abs=2e-5)
    assert st.speed(b1.points[-1]) > st.speed(b1.points[0])
