"""Where forward skipping ends past the default limits (issue 13; docs/models.md §2 Decision 17).

The stored states are those of ``docs/results/skipping-ends.json`` (regenerated
by ``docs/results/skipping_ends.py`` from an atlas of the skipping and hopping
patterns with E ≤ 100, v ≤ 20; no atlas is built here).

1. The slow skipping (one swing oscillation, from skipping in place at
   E 1.1398) ends for the event-driven map at v 0.541, E 1.1679, where the right
   leg's second landing and the left landing (the section's) coincide. With the
   event times as unknowns it crosses there: the right landing moves past the
   section event into the next half stride, where it is the *left* leg's
   (the legs swap at the section, §2 Decision 14), so the gait goes on in the
   single-stance section with the schedule touch-down l, lift-off l, lift-off r,
   touch-down l. Independent checks: the literature's boundary-value problem
   (``models/biped/bvp.py``, scipy) at the crossing and on the stretch beyond,
   energy across every event, and the crossing's mirror symmetry (both legs land
   together at equal and opposite angles).
2. The fast skipping branches end where the centre of mass grazes the ground
   (a fall reached tangentially): their last gaits solve the boundary-value
   problem, and scipy's integration of their first stance dips to within
   5e-3 l0 of the ground.
3. None of them comes near forward hopping (legs together) in the section
   coordinates: skipping meets hopping nowhere in E ≤ 100, v ≤ 20 (pins).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
from gaitatlas.gaits.timed import TimedGait, TimedStride, follow_through, footfall_schedule
from gaitatlas.models.biped import bvp

DATA = json.loads((Path(__file__).resolve().parents[1] / "docs/results/skipping-ends.json").read_text())


@pytest.fixture(scope="module")
def slow():
    start = DATA["slow_skipping"]["start"]
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    z = np.array([start[k] for k in pm.keys])
    sched = footfall_schedule(pm, z, EventSchedule.from_map(pm, z))
    assert sched.names == ("liftoff_l", "liftoff_r", "touchdown_r", "touchdown_l")
    st = TimedStride(pm, sched)
    sol = solve_shooting(st.problem, np.concatenate([z, sched.times]), tol=1e-11)
    assert sol.converged
    t = np.linalg.svd(st.jacobian(sol.u))[2][-1]
    if t[0] < 0:
        t = -t                                          # faster, as the event-driven branch went
    return follow_through(st, sol.u, t, max_crossings=1, energy_max=100.0, speed_max=20.0, max_points=200,
                          ds_max=0.02)


def test_slow_skipping_crosses_where_its_two_landings_coincide(slow):
    (b0, c0), (b1, _c1) = slow
    assert "touchdown_r after touchdown_l" in b0.stop_reason
    assert c0 is not None and c0.at is not None and sorted(c0.events) == ["touchdown_l", "touchdown_r"]
    st0 = b0.stride
    k = dict(zip(st0.keys, c0.at))
    assert k["t_touchdown_r"] == pytest.approx(k["t_touchdown_l"], abs=1e-10)
    # both legs land together at equal and opposite angles: the split-legs hop
    assert k["alpha_l"] == pytest.approx(-k["alpha_r"], abs=1e-9)
    r, drift = bvp.double_stance_half_stride(*c0.at[:4], list(zip(st0.schedule.names, c0.at[4:])))
    assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9                          # scipy, independent
    # regression pins (this code): where
    assert st0.speed(c0.at) == pytest.approx(0.54103, abs=2e-4)
    assert st0.energy(c0.at) == pytest.approx(1.16794, abs=2e-4)
    want = DATA["slow_skipping"]["pieces"][0]["crossing"]
    assert np.max(np.abs(np.array(want["at"]) - c0.at)) < 1e-6


def test_past_the_crossing_the_right_landing_is_the_next_half_strides_left_one(slow):
    (_b0, c0), (b1, _) = slow
    st = b1.stride
    assert st.pmap.pattern.name == "symmetric-single-stance"
    # the relabelled event (without it the crossing found nothing)
    assert st.schedule.names == ("touchdown_l", "liftoff_l", "liftoff_r", "touchdown_l")
    assert len(b1.points) > 10
    for u in b1.points[::7]:
        assert st.check(u).ok
        xd, yd, ar, al, ald = u[:5]
        r, drift = bvp.half_stride(xd, yd, al, ar, list(zip(st.schedule.names, u[5:])), ald=ald)
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9                      # scipy, independent
        assert 0 < u[5] < 0.2                                                  # the left leg lands just after
    v = np.array([st.speed(u) for u in b1.points])
    assert v[-1] > v[0] > 0.54                                                 # on, faster
    # its end (pins): the left leg's short stance closes (touch-down and lift-off meet)
    last = b1.points[-1]
    assert last[6] - last[5] < 1e-4
    assert st.speed(last) == pytest.approx(0.6634, abs=2e-3)
    assert st.energy(last) == pytest.approx(1.2147, abs=2e-3)


def _first_stance_min_height(state: dict) -> float:
    """scipy: the right stance from the single-stance section to the right lift-off, the lowest y."""
    ar = state["alpha_r"]
    s = np.zeros(8)
    s[1], s[2], s[3], s[4], s[5] = np.cos(ar), state["xd"], state["yd"], state["alpha_l"], ar
    feet = [0.0, np.sin(ar)]
    s[6], s[7] = state["alphad_l"], bvp.stance_rate(s, feet[1])
    sol = solve_ivp(bvp.rhs, (0.0, state["t_liftoff_r"]), s, method="DOP853", rtol=1e-12, atol=1e-12,
                    args=([False, True], feet), dense_output=True)
    tt = np.linspace(0.0, state["t_liftoff_r"], 4001)
    return float(np.min(sol.sol(tt)[1]))


@pytest.mark.parametrize("which", [104, 109])
def test_fast_skipping_ends_where_the_centre_of_mass_grazes_the_ground(which):
    row = next(r for r in DATA["branches"] if r["id"] == which)
    state = row["last"]["state"]
    g = TimedGait("biped", row["pattern"], state)
    st, u = g.stride, g.u
    assert st.schedule.names == ("liftoff_r", "touchdown_r", "liftoff_r", "touchdown_l")
    assert st.check(u).ok
    r, drift = bvp.half_stride(state["xd"], state["yd"], state["alpha_l"], state["alpha_r"],
                               list(zip(st.schedule.names, u[5:])), ald=state["alphad_l"])
    assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    h = _first_stance_min_height(state)
    assert 0 < h < 5e-3
    assert h == pytest.approx(row["min_height_last"], abs=2e-4)           # the engine's own trajectory agrees
    # the map's largest multiplier blows up there (a tangency of the fall)
    assert max(abs(complex(*m)) for m in row["last"]["multipliers"]) > 1e4


def test_no_skipping_branch_comes_near_forward_hopping():
    rows = [r for r in DATA["branches"] if "hopping_distance_min" in r]
    assert len(rows) >= 10
    # pins (this atlas): every skipping gait is at least 0.38 from every hopping gait
    # in (ẋ, ẏ, α_l, α_r); the legs stay split (α_l ≈ −α_r at the crossings)
    assert min(r["hopping_distance_min"] for r in rows) > 0.3


# -- the hopping side: where a skipping branch would leave forward hopping ------------------------

@pytest.fixture(scope="module")
def script():
    from conftest import load_script

    return load_script("docs/results/skipping_ends.py")


def test_the_split_mode_is_minus_one_exactly_at_the_stored_galloping_points(script):
    """Independent of how the explorer located them (det(J + I) of the whole
    monodromy): at every period doubling stored on forward hopping either the
    split mode's own multiplier is −1 (a galloping branch point: the lead
    stays) or the split mode is not the one that doubles. The galloping ones
    are those docs/atlas.md names (the boundary-value problem's σ₂: F34 at
    E 2.604, the two-oscillation loop at E 4.009 and 21.380; the loop's
    meeting point past the fold, E 48.37)."""
    galloping = []
    for g in DATA["galloping_points"]:
        pattern = "symmetric-double-stance+times" if any(k.startswith("t_") for k in g["state"]) \
            else "symmetric-double-stance"
        c = script.split_multiplier(pattern, g["state"])
        if abs(c + 1) < 1e-4:
            galloping.append(round(g["energy"], 3))
        else:
            assert abs(c + 1) > 0.05                      # clearly another mode
    assert sorted(galloping) == [2.603, 4.009, 21.38, 48.368]


def test_the_split_mode_from_differences_of_the_map_and_from_the_timed_exact_monodromy_agree(script):
    row = next(h for h in DATA["hopping_split"] if h["id"] == 5)
    state = row["state_first"]
    c_fd = script.split_multiplier("symmetric-double-stance", state)
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    z = np.array([state[k] for k in pm.keys])
    sched = EventSchedule.from_map(pm, z)
    st = TimedStride(pm, sched)
    sol = solve_shooting(st.problem, np.concatenate([z, sched.times]), tol=1e-11)
    M, Mi = script._split_matrix()
    c_exact = float((Mi @ st.monodromy(sol.u) @ M)[3, 3])
    assert c_exact == pytest.approx(c_fd, abs=1e-6)
    assert c_fd == pytest.approx(row["samples"][0][2], abs=1e-6)


def test_no_forward_hopping_branch_has_a_skipping_branch_point(script):
    """A skipping branch (the lead alternates) leaves hopping where the split
    mode's multiplier of the half-stride map is +1. Along the event-driven
    forward-hopping branches of the half-stride pattern (1, 2, 3 swing
    oscillations) and the timed one past its fold it stays below 1 (pins of
    this atlas: the 2-oscillation branch's samples past its landing graze at
    E 20.86, where the section places the landing leg, excepted)."""
    rows = {h["id"]: np.array(h["samples"]) for h in DATA["hopping_split"]}
    assert rows[5][:, 2].max() < -0.7 and rows[5][:, 2].min() > -2.2         # 1 osc., E 1.614 … 57.5
    assert rows[95][:, 2].max() < 0.61                                       # its timed stretch, to E 20.003
    two = rows[9][rows[9][:, 0] > 20.9]
    assert two[:, 2].max() < 0.6                                             # 2 osc., before its landing graze
    assert rows[13][:, 2].max() < 0.77                                       # 3 osc.


def test_the_half_period_flight_families_are_neutral_for_the_split_on_one_side():
    """Forward hopping from the first hopping-in-place branch point (E 1.247,
    ẏ0 = −π/(2√5), docs/models.md §2): the flight lasts exactly half a swing
    period π/ω (analytic), so the free swing legs' split is mirrored exactly
    and the split mode is neutral on one side of the map's kink (+1 of the
    half-stride map: skipping gaits of every small split to first order, not
    a branch point) and 1.0 … 13.5 on the other."""
    row = next(h for h in DATA["hopping_split"] if h["id"] == 17)
    s = np.array(row["samples"])
    assert np.abs(s[:, 2] - 1).max() < 5e-3
    assert s[:, 3].max() > 10
    state = row["state_last"]
    pm = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    tr = pm.trajectory(np.array([state[k] for k in pm.keys]), dt_out=0.0)
    lo = max(e.t for e in tr.events if e.name.startswith("liftoff"))
    td = min(e.t for e in tr.events if e.name.startswith("touchdown"))
    assert td - lo == pytest.approx(np.pi / np.sqrt(5), abs=1e-8)
