"""The branch with a pair of events started from its birth (docs/models.md M14 item 4, §2 Decision 16).

At a tangency (an event's guard touching zero between scheduled events) a
pair (the event and its partner) is born with zero length, and its length
grows like the square root of the distance along the branch: Newton at a
fixed energy from the guard's two roots falls onto the pair of length zero
(a lift-off and a touch-down at one root solve the equations at every
energy), so :func:`gaitatlas.gaits.timed_pairs.pair_branch_start` holds the
pair's length instead and frees the energy.

Known case: the default biped's timed triple-humped walking reaches
v 0.0434, E 1.0006 where its stance leg touches its rest length twice
(tests/test_timed_pairs.py: the oracle's right-leg length peaks at exactly 1
there). Independent checks: the started gaits solve the scipy
boundary-value problem of ``models/biped/bvp.py`` to 1e-8 and conserve its
energy to 1e-9; E − E* grows like the square of the held length (the
tangency's normal form); the schedule is the one ``follow_through`` reaches
from the other side. Walking at ω_swing 5 and 5.5 (docs/results/omega-swing/
README.md, "Walking above ω ≈ 4.80"): the first flight of the landing leg
at its birth (:func:`~gaitatlas.gaits.timed_pairs.flight_return`) lands
after the leg's length peak at ω 5 (a loaded landing; a branch with the
flight is born, solving the oracle), before it at ω 5.5 (the landing would
lengthen the leg at once: no branch with the flight is born).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gaitatlas.gaits import timed_pairs as tp
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
from gaitatlas.gaits.timed import TimedStride
from gaitatlas.models.biped import bvp
from gaitatlas.models.biped import dynamics as D

#: the located tangency of timed triple-humped walking (√5; xd yd alpha_l alpha_r t_liftoff_l
#: t_touchdown_l) and the double root's time (tests/test_timed_pairs.py locates it again)
AT = (0.04546825967002973, -0.06400847913795053, -0.03294868705838089, 0.07126915916831533,
      0.866991548108637, 2.3991324271948598)
AT_TIME = 0.9304836840911285
#: walking's mid-stance tangency (the section leg back at rest length in double stance),
#: located on walking's timed equations (docs/results/omega-swing/walking_pair.py)
WALK_AT = {5.0: ((0.16732652980793977, -0.13351778778213744, -0.05543237650258897, 0.30689224949888066,
                  1.5415383818288062, 2.1904060189815078), 0.7401790036722882),
           5.5: ((0.16356243583982066, -0.13404108938408155, -0.04941860417298653, 0.2930147881083084,
                  1.5638539670306364, 2.15440854945117), 0.7549465405545639)}


def _stride(pattern, omega, times):
    pm = PoincareMap("biped", pattern, {"omega_swing": float(omega), "k_leg": 20.0}, rtol=1e-12, atol=1e-12)
    names = ("liftoff_l", "touchdown_l")
    return TimedStride(pm, EventSchedule(tuple(pm.spec.event_names.index(n) for n in names), names,
                                         np.asarray(times, float)))


@pytest.fixture(scope="module")
def triple():
    st = _stride("symmetric-double-stance", np.sqrt(5.0), AT[4:])
    return st, np.array(AT)


def test_the_touching_pairs_at_the_tangency_are_the_two_mirror_time_flights(triple):
    st, u = triple
    assert np.max(np.abs(st.residual(u))) < 1e-10
    pairs = tp.touching_pairs(st, u)
    assert [(i, k) for i, k, _ in pairs] == [(1, D.LIFTOFF_R), (1, D.LIFTOFF_R)]
    assert abs(pairs[0][2] - AT_TIME) < 1e-6
    assert 2.33 < pairs[1][2] < 2.34                          # the mirror time (tests/test_timed_pairs.py: 2.3356)


def test_the_branch_started_from_its_birth_solves_the_oracle_and_grows_like_a_square_root(triple):
    st, u = triple
    pairs = tp.touching_pairs(st, u)
    e_star = st.energy(u)
    lengths, rise = (1e-3, 3e-3, 1e-2), []
    for L in lengths:
        ps = tp.pair_branch_start(st, u, pairs, L)
        assert ps is not None
        s, v = ps.stride, ps.u
        assert s.schedule.names == ("liftoff_l", "liftoff_r", "touchdown_r", "liftoff_r", "touchdown_r",
                                    "touchdown_l")      # as follow_through reaches it (tests/test_timed_pairs.py)
        t = v[s.dim:]
        assert t[2] - t[1] == pytest.approx(L, abs=1e-12)
        assert t[4] - t[3] == pytest.approx(L, rel=0.05)    # the mirror flight, as long
        assert ps.verdict.ok and ps.residual < 1e-10
        r, drift = bvp.double_stance_half_stride(*v[:4], list(zip(s.schedule.names, t)))
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
        assert ps.tangent[s.dim + 2] - ps.tangent[s.dim + 1] > 0     # away from the birth: the flight grows
        rise.append(s.energy(v) - e_star)
    c = np.array(rise) / np.array(lengths) ** 2
    assert np.all(c > 0)
    assert c[1] == pytest.approx(c[0], rel=0.01)          # E − E* ∝ L² (measured 0.07551, 0.07543)
    assert c[2] == pytest.approx(c[0], rel=0.05)


def test_newton_at_fixed_energy_from_the_roots_falls_onto_the_pair_of_length_zero():
    """Why the start holds the length: walking at ω 5.5 a little past its
    tangency, the pair inserted at the guard's two roots and Newton run at
    that energy converges to the old gait with a zero-length pair."""
    z, tg = WALK_AT[5.5]
    st = _stride("symmetric-single-double-stance", 5.5, z[4:])
    u = _past(st, np.array(z), tg)
    names = st.pmap.spec.event_names
    pr = tp.GuardProbe(st, 0, D.LIFTOFF_R)
    ts, gs = pr.samples(u, 256)
    t1, t2 = pr.root(u, ts[ts < tg][-1], tg), pr.root(u, tg, 0.9)
    new = TimedStride(st.pmap, tp._with_pair(st.schedule, 0, D.LIFTOFF_R, D.TOUCHDOWN_R, t1, t2, names))
    sol = solve_shooting(new.problem, np.concatenate([u[:4], [t1, t2], u[4:]]), energy=st.energy(u), tol=1e-10)
    assert sol.converged
    assert abs(sol.u[5] - sol.u[4]) < 1e-9                 # the pair of length zero
    assert not new.check(sol.u).ok


def _past(st, u0, tg, step=1e-4):
    """The gait of the old equations a little past the tangency (the guard's peak above zero)."""
    t = np.linalg.svd(st.jacobian(u0))[2][-1]
    pr = tp.GuardProbe(st, 0, D.LIFTOFF_R)
    if pr(u0 + step * t, tg) < pr(u0 - step * t, tg):
        t = -t
    return solve_shooting(st.problem, u0 + step * t, energy=st.energy(u0 + step * t), tol=1e-12).u


@pytest.mark.parametrize("omega", [5.0, 5.5])
def test_the_landing_legs_first_flight_lands_loaded_at_omega_5_and_refused_at_5_5(omega, monkeypatch):
    z, tg = WALK_AT[omega]
    st = _stride("symmetric-single-double-stance", omega, z[4:])
    u0 = np.array(z)
    assert np.max(np.abs(st.residual(u0))) < 1e-10
    fr = tp.flight_return(st, _past(st, u0, tg), 0, D.LIFTOFF_R)
    assert fr is not None and fr.t_first < fr.t_peak < fr.t_second
    assert abs(fr.t_peak - tg) < 1e-4
    if omega == 5.0:
        # the foot comes back to the ground just after the leg's length peak: the landing loads it
        assert fr.verdict is None
        assert fr.ratio == pytest.approx(0.0190, abs=2e-3)    # regression pin (this code)
        pairs = [p for p in tp.touching_pairs(st, u0, tol=1e-6) if p[1] == D.LIFTOFF_R]
        ps = tp.pair_branch_start(st, u0, pairs, 3e-3, splits=(0.98,))
        assert ps is not None and ps.verdict.ok
        s, v = ps.stride, ps.u
        assert s.schedule.names == ("liftoff_r", "touchdown_r", "liftoff_l", "touchdown_l")
        monkeypatch.setattr(bvp, "W2", omega ** 2)
        r, drift = bvp.half_stride(*v[:4], list(zip(s.schedule.names, v[s.dim:])))
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
        assert s.energy(v) - st.energy(u0) == pytest.approx(-8.13e-6, rel=0.02)   # regression pin
    else:
        # it comes back before the peak, while the old leg still lengthens: the landing is refused
        assert fr.ratio == pytest.approx(-0.0074, abs=2e-3)   # regression pin (this code)
        assert fr.ratio < 0 and "not loaded" in fr.verdict


# -- walking at ω = 5 past its mid-stance lift-off (docs/results/omega-swing/walking-pair.json) ------------
RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "omega-swing" / "walking-pair.json"


def _right_leg_peak(u, names, times, omega):
    """The oracle's (scipy, bvp.py) right-leg length peak in double stance near its mid-stance tangency."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize_scalar

    xd, yd, al, ar = u[:4]
    s = np.zeros(8)
    s[1], s[2], s[3], s[4], s[5] = np.cos(ar), xd, yd, al, ar
    feet = [s[1] * np.tan(al), np.sin(ar)]
    s[6], s[7] = bvp.stance_rate(s, feet[0]), bvp.stance_rate(s, feet[1])
    w2 = bvp.W2
    bvp.W2 = omega ** 2
    try:
        sol = solve_ivp(bvp.rhs, (0.0, times[0]), s, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True,
                        args=([True, True], feet))
    finally:
        bvp.W2 = w2

    def length(t):
        x = sol.sol(t)
        return float(np.hypot(feet[1] - x[0], x[1]))

    r = minimize_scalar(lambda t: -length(t), bounds=(0.6, 0.9), method="bounded", options={"xatol": 1e-10})
    return float(r.x), -float(r.fun)


def test_walking_at_omega_5_goes_on_through_the_landing_legs_flight_onto_a_second_walking_branch(monkeypatch):
    from gaitatlas.gaits.timed import _away, follow_timed

    ref = json.loads(RESULTS.read_text())["at_5"]
    names = tuple(ref["start"]["schedule"])
    u0 = np.array(ref["start"]["state"])
    pm = PoincareMap("biped", "symmetric-single-double-stance", {"omega_swing": 5.0, "k_leg": 20.0},
                     rtol=1e-12, atol=1e-12)
    st = TimedStride(pm, EventSchedule(tuple(pm.spec.event_names.index(n) for n in names), names, u0[4:]))
    assert np.max(np.abs(st.residual(u0))) < 1e-10 and st.check(u0).ok
    t = _away(st, u0, 1.0)
    if t[5] - t[4] < 0:
        t = -t
    arc = follow_timed(st, u0, t, energy_max=1.3, speed_max=2.0, max_points=400, ds=0.002, ds_max=0.01)
    P = np.asarray(arc.points)
    length = P[:, 5] - P[:, 4]
    assert length.max() == pytest.approx(ref["arc"]["max_length"], rel=0.01)     # regression pin: 0.0076
    assert length[-1] < 1e-5                                                        # the flight closes again
    monkeypatch.setattr(bvp, "W2", 25.0)
    for u in P[1:-1:4]:
        r, drift = bvp.half_stride(*u[:4], list(zip(names, u[4:])))
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    # where it closes: a tangency of walking's own equations, the oracle's right leg at rest length there
    old = TimedStride(pm, EventSchedule(tuple(pm.spec.event_names.index(n) for n in ("liftoff_l", "touchdown_l")),
                                        ("liftoff_l", "touchdown_l"), P[-1][6:]))
    at = tp.locate_tangency(old, np.concatenate([P[-1][:4], P[-1][6:]]), 0, D.LIFTOFF_R, float(P[-1][4]))
    assert at is not None
    ua, ta = at
    assert old.energy(ua) == pytest.approx(ref["vanishes"]["energy"], abs=1e-8)     # 0.99677989
    monkeypatch.undo()
    tpk, lpk = _right_leg_peak(ua, ("liftoff_l", "touchdown_l"), ua[4:], 5.0)
    assert abs(lpk - 1.0) < 1e-9 and abs(tpk - ta) < 1e-4
    # walking's schedule goes on past it, on the side of lower energy, accepted by the rule
    d = _away(old, ua, -1.0)
    sol = solve_shooting(old.problem, ua + 1e-3 * d, energy=old.energy(ua + 1e-3 * d), tol=1e-11)
    assert sol.converged and old.check(sol.u).ok
    assert old.energy(sol.u) < old.energy(ua)
    # ... and ends at the landing leg's bounce below grounded running's graze speed (regression pin)
    br = follow_timed(old, sol.u, d, energy_max=1.3, speed_max=2.0, max_points=300, ds=0.002, ds_max=0.01)
    v_end = old.speed(br.points[-1])
    past = ref["walking_past"]["pieces"][0]
    assert v_end == pytest.approx(past["last"]["speed"], abs=2e-3)                  # 0.36415
    assert v_end < 0.364908                                                          # the graze (README)
    assert "liftoff_r" in br.stop_reason


def test_the_stored_first_flights_are_refused_from_omega_5_5_to_sqrt_50():
    ref = json.loads(RESULTS.read_text())["omega"]
    for w, row in ref.items():
        w = float(w)
        st = _stride("symmetric-single-double-stance", w, row["state"][4:])
        u0 = np.array(row["state"])
        assert np.max(np.abs(st.residual(u0))) < 1e-10
        if w < 5.4:
            continue
        fr = tp.flight_return(st, _past(st, u0, row["time"]), 0, D.LIFTOFF_R)
        assert fr.ratio == pytest.approx(row["flight"]["ratio"], abs=1e-5)
        assert fr.ratio < 0 and "not loaded" in fr.verdict


def test_at_omega_4_5_walkings_low_speed_end_is_a_corner_onto_the_branch_ending_at_the_grounded_running_graze(
        monkeypatch):
    """walking-pair.json's ``junction_4.5``: walking's loading-limit graze, located from walking's
    end and from the second branch's, is one point; the second branch's gaits solve the oracle."""
    ref = json.loads(RESULTS.read_text())["junction_4.5"]
    st = _stride("symmetric-single-double-stance", 4.5, ref["walking_down"]["graze"]["state"][4:])
    a = np.array(ref["walking_down"]["graze"]["state"])
    b = np.array(ref["between_down"]["graze"]["state"])
    c = np.array(ref["between_up"]["graze"]["state"])
    for u in (a, b, c):
        assert np.max(np.abs(st.residual(u))) < 1e-10
    assert np.max(np.abs(a - b)) < 1e-6                        # one graze (measured 1.6e-7)
    assert st.check(a).ok and st.check(b).ok
    assert np.max(np.abs(a - c)) > 0.1                         # the branch's other end, far away
    assert st.speed(c) == pytest.approx(0.364241, abs=1e-5)    # the table's grounded-running end at 4.5
    from gaitatlas.gaits.timed_critical import event_margin
    assert abs(event_margin(st, c, 1)) < 1e-5                  # a graze of the landing (the loading limit)
    monkeypatch.setattr(bvp, "W2", 4.5 ** 2)
    u = np.array(ref["between_up"]["sample"])
    r, drift = bvp.half_stride(*u[:4], list(zip(("liftoff_l", "touchdown_l"), u[4:])))
    assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    classes = [x["class"] for x in ref["between_down"]["classes"] + ref["between_up"]["classes"]]
    assert "level walking" in classes and "grounded running" in classes
