"""Timed branches' codimension-one points followed in (E, omega_swing) (gaits/timed_critical.py,
docs/models.md M14 + M11, docs/results/omega-swing/README.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitatlas.gaits.timed import follow_timed, locate_crossing
from gaitatlas.gaits.timed_critical import (TimedCondition, TimedParameterStride, event_margin, event_rate,
                                            follow_timed_condition, locate_condition)

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "omega-swing"
sys.path.insert(0, str(RESULTS))
import timed_ends as T  # noqa: E402

SQRT5 = float(np.sqrt(5.0))


def test_a_condition_names_its_kind_and_events():
    with pytest.raises(ValueError, match="unknown condition kind"):
        TimedCondition("fold", (0,))
    with pytest.raises(ValueError, match="names 2 event"):
        TimedCondition("crossing", (0,))
    with pytest.raises(ValueError, match="names 1 event"):
        TimedCondition("margin", (0, 1))


def test_the_flight_vanishing_curve_is_the_one_parameter_footfall_change():
    """The crossing t_liftoff_r = t_touchdown_l followed in (E, ω) from √5:
    at √5 it is the footfall change examples/grounded_running.py locates on
    the one-parameter branch (v 0.348, E 1.0445, docs/models.md §2 Decision 9's
    scheduled stage: 1.04450); at ω = 2.5 the curve's point is the crossing
    that a one-parameter timed continuation at fixed ω and locate_crossing find
    (another algorithm) to 1e-8; every curve point solves the timed equations
    to 1e-8 with the two times equal."""
    cond = TimedCondition("crossing", (0, 1))
    st = T.running(SQRT5, T.CROSS)
    cur = follow_timed_condition(st, "omega_swing", cond, np.array(T.CROSS), param_range=(SQRT5, 2.6),
                                 energy_range=(0.9, 3.0), ds=0.02, ds_max=0.05, max_points=30)
    start = next(r for r in cur.records if abs(r["params"]["omega_swing"] - SQRT5) < 1e-9)
    assert start["energy"] == pytest.approx(1.04450, abs=5e-5)
    assert start["speed"] == pytest.approx(0.348, abs=5e-4)
    assert cur.param.max() == pytest.approx(2.6, abs=1e-9)
    for U in cur.points[::5]:
        s = T.running(U[-1], U[:-1])
        assert np.max(np.abs(s.residual(U[:-1]))) < 1e-8
        assert abs(U[5] - U[6]) < 1e-8
    # the independent location at ω = 2.5
    fam = TimedParameterStride(st, "omega_swing")
    i = int(np.argmin(np.abs(cur.param - 2.5)))
    u_c = locate_condition(fam, cond, cur.points[i][:-1], 2.5)
    s = fam.at(2.5)
    from gaitatlas.gaits.shooting import solve_shooting
    guess = u_c.copy()
    guess[6] += 0.02
    sol = solve_shooting(s.problem, guess, energy=s.energy(u_c) + 0.01, tol=1e-11)
    assert sol.converged
    t = np.linalg.svd(s.jacobian(sol.u))[2][-1]
    if s.energy(sol.u + 1e-4 * t) > s.energy(sol.u):
        t = -t
    br = follow_timed(s, sol.u, t, ds_max=0.005, max_points=80)
    assert br.ended_by is not None and br.ended_by.swapped
    at = locate_crossing(s, br.points[-1], br.rejected, 0, 1)
    assert at is not None
    assert s.energy(at) == pytest.approx(s.energy(u_c), abs=1e-8)
    assert np.max(np.abs(at - u_c)) < 1e-7


def test_the_loading_limit_is_a_liftoff_graze():
    """Grounded running's low-speed end (√5): the landing leg's loading margin
    (the model's margin, ẋ sin α − y ẏ) and the rate of the lift-off's
    function agree (the half stride is time-reversible: the leg leaves the
    ground as it met it), to 1e-6 along the branch near the end; and the
    end's curve (the lift-off rate held at 1e-7) holds points whose margin is
    zero to 1e-5 and that solve the timed equations to 1e-8."""
    st = T.walking(SQRT5, T.GR_END)
    u = np.array(T.GR_END)
    assert event_margin(st, u, 1) == pytest.approx(event_rate(st, u, 0), abs=1e-6)
    cond = TimedCondition("rate", (0,), 1e-7)
    cur = follow_timed_condition(st, "omega_swing", cond, u, param_range=(SQRT5, 2.5), energy_range=(0.9, 1.3),
                                 ds=0.02, ds_max=0.05, max_points=15, both_directions=False)
    assert len(cur.points) >= 5
    for U in cur.points:
        s = T.walking(U[-1], U[:-1])
        assert np.max(np.abs(s.residual(U[:-1]))) < 1e-8
        assert abs(event_margin(s, U[:-1], 1)) < 1e-5
    # energy of the end rises with ω (regression pin of this session: 1.01878 at √5, 1.0569 at √50)
    assert cur.energy[0] == pytest.approx(1.018780, abs=1e-5)
    assert np.all(np.diff(cur.energy) > 0)


@pytest.mark.slow
def test_the_committed_timed_ends_are_regenerated(tmp_path):
    """docs/results/omega-swing/timed_ends.py run again: its codimension-two
    points and curve ends are the committed timed-critical.json to 1e-6."""
    T.main(tmp_path)
    new = json.loads((tmp_path / "timed-critical.json").read_text())
    old = json.loads((RESULTS / "timed-critical.json").read_text())
    assert [(r["on"], r["kind"]) for r in new] == [(r["on"], r["kind"]) for r in old]
    for a, b in zip(new, old):
        assert a["residual"] < 1e-8
        if a["on"] == "walking-end" and a["kind"] != "grazes_merge":
            # the margin end is the root of the landing's second derivative, interpolated from
            # curve points on both sides of the singular point (README: 4.804 +- 0.002; the
            # one-sided fits agree to 1.5e-3); where the curve's pieces stop past it is not a result
            if a["kind"] == "margin_end":
                # (a fresh clone's run gave 4.80300 against the committed 4.80360: the curve points
                # the fit takes move with the last bits of the continuation; the README's 2e-3)
                assert a["params"]["omega_swing"] == pytest.approx(b["params"]["omega_swing"], abs=2e-3)
                assert a["energy"] == pytest.approx(b["energy"], abs=1e-6)
                assert a["refined"] and a["points"] >= 8
                # (fresh clones: the end 4.80300, its one-sided roots 4.80187 and 4.80094)
                assert all(abs(x - a["params"]["omega_swing"]) < 3e-3 for x in a["one_sided_roots"].values())
            continue
        assert a["params"]["omega_swing"] == pytest.approx(b["params"]["omega_swing"], abs=1e-6)
        assert a["energy"] == pytest.approx(b["energy"], abs=1e-6)
