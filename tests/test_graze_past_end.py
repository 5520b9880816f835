"""A landing graze past the end of an event-driven branch (issue 13 item 4;
docs/models.md M38, §2 Decision 26).

Running with four swing oscillations (the default atlas's B15/B16,
``symmetric-single-stance``) ends where its corrector stalls (v ±2.4555,
E 6.2533), 0.026 short of a landing graze: along the timed continuation the
left foot's vertical rate at its touch-down goes −0.12 → −0.016 → +0.009,
and past its zero the foot dips below the ground and lands from below. The
reduced atlas ``-p symmetric-single-stance --energy-max 6.5 --speed-max
2.6`` holds the branch (B12/B13 there). The located graze is checked with
the scipy oracle (:mod:`gaitatlas.models.biped.bvp`, nothing of the engine):
the gait solves the half stride, the foot's height and vertical rate at
the touch-down are zero, the energy is conserved; the branch beyond lands
the foot from below, the stretch before it at its first crossing."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaitatlas.models.biped import bvp

pytestmark = pytest.mark.xdist_group("graze_past_end")

PATTERN = "symmetric-single-stance"
OPTIONS = {"patterns": (PATTERN,), "energy_max": 6.5, "speed_max": 2.6}
#: the time (√(l0/g)) before a touch-down over which the foot's approach is read
#: (the dip below the ground lasts 3.5e-3 at 0.007 past the graze, ~0.04 at E 6.5)
WINDOW = 0.1


@pytest.fixture(scope="module")
def atlas(tmp_path_factory):
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("graze-past-end") / "biped.sqlite"
    explore(path, "biped", options=ExploreOptions(**OPTIONS), workers=2).close()
    con = sqlite3.connect(path)
    yield con
    con.close()


def _four(con):
    """The event-driven branches with four swing oscillations that end in the corrector's words (B15/B16)."""
    rows = con.execute("SELECT id, name, stop_reason FROM branches WHERE pattern = ? AND name LIKE '%4 swing osc.%' "
                       "AND stop_reason LIKE 'stalled%' ORDER BY id", (PATTERN,)).fetchall()
    assert len(rows) == 2, rows
    return rows


def _graze(con, bid):
    """The landing graze bifurcation that event-driven branch ``bid`` is on: (id, state, energy, detail, roles)."""
    rows = con.execute("SELECT b.id, b.state, b.energy, b.detail FROM bifurcations b JOIN connections c ON "
                       "c.bifurcation_id = b.id WHERE c.branch_id = ? AND b.kind = 'landing_graze'", (bid,)).fetchall()
    assert len(rows) == 1, rows
    gid, state, energy, detail = rows[0]
    roles = dict(con.execute("SELECT branch_id, role FROM connections WHERE bifurcation_id = ?", (gid,)).fetchall())
    return gid, json.loads(state), energy, json.loads(detail), roles


def _points(con, bid):
    return [(json.loads(s), json.loads(f), e) for s, f, e in
            con.execute("SELECT state, footfalls, energy FROM points WHERE branch_id = ? ORDER BY idx", (bid,))]


def _swing_foot(st):
    """scipy on bvp.rhs: the half stride of timed gait ``st`` (right touch-down
    at x = 0, the right leg in stance to t_liftoff_r, flight to
    t_touchdown_l): (the left foot's height and vertical rate at
    t_touchdown_l, its least height over the WINDOW before the touch-down
    (up to 1e-6 before it), its height at the window's start, the energy at
    the start and at the touch-down). (The swing foot passes below the
    ground level earlier in the stride, a leg without a knee: only the
    approach to the touch-down tells a landing from above from one from
    below.)"""
    xd, yd, ar, al, ald = (st[k] for k in ("xd", "yd", "alpha_r", "alpha_l", "alphad_l"))
    t1, t2 = st["t_liftoff_r"], st["t_touchdown_l"]
    s = np.array([0.0, np.cos(ar), xd, yd, al, ar, ald, 0.0])
    feet = [0.0, np.sin(ar)]
    s[7] = bvp.stance_rate(s, feet[1])
    e0 = bvp.state_energy(s, [False, True], feet)
    a = solve_ivp(bvp.rhs, (0.0, t1), s, method="DOP853", rtol=1e-12, atol=1e-12, args=([False, True], feet))
    s = a.y[:, -1].copy()
    b = solve_ivp(bvp.rhs, (t1, t2), s, method="DOP853", rtol=1e-12, atol=1e-12, args=([False, False], feet),
                  dense_output=True)
    y = b.y[:, -1]
    height = y[1] - np.cos(y[4])
    rate = y[3] + np.sin(y[4]) * y[6]
    tt = np.linspace(t2 - WINDOW, t2 - 1e-6, 20001)
    Y = b.sol(tt)
    h = Y[1] - np.cos(Y[4])
    return height, rate, float(np.min(h)), float(h[0]), e0, bvp.state_energy(y, [False, False], feet)


def _oracle(st):
    """bvp.half_stride at timed gait ``st``: (max |residual|, energy drift)."""
    r, drift = bvp.half_stride(st["xd"], st["yd"], st["alpha_l"], st["alpha_r"],
                               [("liftoff_r", st["t_liftoff_r"]), ("touchdown_l", st["t_touchdown_l"])],
                               ald=st["alphad_l"])
    return float(np.max(np.abs(r))), drift


def test_the_branch_ends_at_a_landing_graze_past_its_end(atlas):
    for bid, name, reason in _four(atlas):
        assert "turns at zero (a landing graze" in reason and "(M38)" in reason, reason
        # the corrector's words kept, the graze named after them
        assert reason.startswith("stalled") and "continued with event times as unknowns as branch" in reason
        gid, state, energy, detail, roles = _graze(atlas, bid)
        assert detail["events"] == ["touchdown_l"]
        assert roles[bid] == "on" and roles[detail["held_by"]] == "on"
        beyond = next(b for b, r in roles.items() if r == "start")
        assert f"as branch {beyond}" in reason
        # 0.0253 past the last point (§2 Decision 26: "about 0.026")
        assert detail["past_end"] == pytest.approx(0.0253, abs=5e-4)


def test_the_located_graze_is_a_tangency_of_the_foot_with_the_ground(atlas):
    for bid, _, _ in _four(atlas):
        _, st, energy, _, _ = _graze(atlas, bid)
        res, drift = _oracle(st)
        assert res < 1e-8 and drift < 1e-9
        height, rate, least, _, e0, e1 = _swing_foot(st)
        assert abs(height) < 1e-8
        # the rate vanishes (the graze located to ≤ 1e-8 in the branch
        # parameter; along the branch the rate changes by ~1.3 per unit)
        assert abs(rate) < 1e-7, rate
        assert least > 0       # the foot does not pass below the ground before it
        assert abs(e0 - energy) < 1e-9 and abs(e1 - e0) < 1e-9


def test_before_the_graze_the_foot_comes_down_past_it_lands_from_below(atlas):
    for bid, _, _ in _four(atlas):
        _, gst, genergy, detail, roles = _graze(atlas, bid)
        held = _points(atlas, detail["held_by"])
        beyond_id = next(b for b, r in roles.items() if r == "start")
        beyond = _points(atlas, beyond_id)
        assert len(held) >= 2 and len(beyond) >= 3
        (pattern, note), = atlas.execute("SELECT pattern, stop_reason FROM branches WHERE id = ?", (beyond_id,))
        assert pattern == PATTERN + "+times" and note.startswith(f"past the landing graze of branch {bid}")
        # the stretch from the end to the graze: the foot lands coming down,
        # at its first crossing of the ground
        for st, _, _ in held:
            height, rate, least, _, _, _ = _swing_foot(st)
            assert abs(height) < 1e-8 and rate < 0 and least > 0
        # the branch beyond: the foot dips below the ground and lands from below
        for st, footfalls, energy in beyond:
            res, drift = _oracle(st)
            assert res < 1e-8 and drift < 1e-9
            height, rate, least, first, e0, _ = _swing_foot(st)
            # (it crossed the ground coming down within the window: the map's touch-down)
            assert abs(height) < 1e-8 and rate > 0 and least < 0 < first
            assert abs(e0 - energy) < 1e-9
            assert {f["leg"] for f in footfalls} == {"l", "r"}
            left = next(f for f in footfalls if f["leg"] == "l")
            right = next(f for f in footfalls if f["leg"] == "r")
            assert left["touchdown"] == pytest.approx(st["t_touchdown_l"], abs=1e-9)
            assert right["liftoff"] == pytest.approx(st["t_liftoff_r"], abs=1e-9)
        # energies go on across the graze (the branch is one family)
        assert held[-1][2] < genergy < beyond[0][2]


def test_the_mirror_image_comes_as_an_image(atlas):
    (b1, _, _), (b2, _, _) = _four(atlas)
    _, s1, e1, d1, r1 = _graze(atlas, b1)
    _, s2, e2, d2, r2 = _graze(atlas, b2)
    assert e1 == pytest.approx(e2, abs=1e-12)
    # the mirror: ẋ → −ẋ, the angles' signs flipped, the times the same
    for k in ("xd", "alpha_r", "alpha_l", "alphad_l"):
        assert s2[k] == pytest.approx(-s1[k], abs=1e-12)
    for k in ("yd", "t_liftoff_r", "t_touchdown_l"):
        assert s2[k] == pytest.approx(s1[k], abs=1e-12)
    (note,), = atlas.execute("SELECT stop_reason FROM branches WHERE id = ?", (d2["held_by"],))
    assert f"(the mirror image of the one past branch {b1})" in note
