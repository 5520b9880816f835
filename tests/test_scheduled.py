"""Scheduled-touch-down gaits of the biped: the formulation, the grounded-running
branch whose flight vanishes at low speed, and its place in the atlas."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gaitatlas.atlas import Atlas
from gaitatlas.continuation import EvaluationFailure
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.models.biped.scheduled_stage import (continue_beyond, flight_vanishing_gaits, scheduled_record,
                                                    trace_scheduled)
from gaitatlas.gaits import find_periodic
from gaitatlas.gaits.metrics import gait_metrics
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.models.biped.scheduled import SCHEDULED_PATTERN, ScheduledStride, monodromy, simulate
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models import biped
from gaitatlas.viz.data import GaitData, vertical_grf

SS = "symmetric-single-stance"


@pytest.fixture(scope="module")
def stride():
    return ScheduledStride()


@pytest.fixture(scope="module")
def branch(stride):
    found = flight_vanishing_gaits(stride, energy_max=1.6)
    forward = [u for u in found if u[0] > 0]
    assert len(forward) == 1 and len(found) == 2, found
    return trace_scheduled(stride, forward[0], energy_max=1.6)


def test_an_event_driven_running_gait_solves_the_scheduled_equations(stride):
    # independent: the gait comes from the event-driven half-stride map
    pmap = PoincareMap("biped", SS)
    z0 = pmap.vector({"xd": 0.48, "yd": -0.27, "alpha_r": 0.21, "alpha_l": -0.25, "alphad_l": 0.28})
    sol = find_periodic(pmap, z0, fix="xd")
    assert sol.converged
    m = gait_metrics(pmap, sol.z)
    point = {"state": pmap.as_dict(sol.z), "stride_time": m.stride_time,
             "footfalls": [{"leg": f.leg, "touchdown": f.touchdown, "liftoff": f.liftoff} for f in m.footfalls]}
    u = stride.from_section(SS, point)
    assert np.max(np.abs(stride.residual(u))) < 1e-9
    assert u[6] < 0  # a flight phase: σ is minus its length
    assert abs(stride.energy(u) - pmap.energy(sol.z)) < 1e-12
    # the same gait, so the same Floquet multipliers (half-stride maps)
    mu_event = np.sort(np.abs(np.linalg.eigvals(pmap.jacobian(sol.z)[0])))
    mu_sched = np.sort(np.abs(np.linalg.eigvals(monodromy(stride, u))))
    assert np.max(np.abs(mu_event - mu_sched)) < 1e-5


def test_grounded_running_branch_loses_its_flight_at_low_speed(stride, branch):
    pts = branch.points
    assert len(pts) > 20
    res = max(np.max(np.abs(stride.residual(u))) for u in pts)
    assert res <= 1e-9
    speeds = np.array([stride.metrics(u).speed for u in pts])
    assert np.all(np.diff(speeds) > -1e-9)  # ordered by speed
    sig = pts[:, 6]
    # double support (σ > 0) at low speed, a flight (σ < 0) above, one crossing
    assert sig[0] > 0.05 and sig[-1] < -0.1
    assert np.count_nonzero(np.diff(np.sign(sig[np.abs(sig) > 1e-12])) != 0) == 1
    ms = [stride.metrics(u) for u in pts]
    grounded = [m for m in ms if m.double > 0]
    assert grounded and all(m.gait_class == "grounded running" for m in grounded)
    # single-humped, bouncing: the force peaks well above body weight mid-stance
    assert all(m.humps == 1 and m.force_mid_single > 1.5 for m in grounded)
    assert all(m.gait_class == "running" for m in ms if m.flight > 0)
    assert 0.2 < speeds[0] < 0.3 and speeds[np.argmax(sig < 0)] < 0.4


def test_scheduled_gaits_conserve_energy_and_carry_body_weight(stride, branch):
    for u in branch.points[::10]:
        T = 2 * u[5]
        tr = simulate(stride, u, 1, T / 800)
        assert tr.outcome.ok and abs(tr.t[-1] - T) < 1e-12
        # full-stride periodicity of the velocities and angles (x advances)
        assert np.max(np.abs(tr.y[-1, 2:] - tr.y[0, 2:])) < 1e-8
        gd = GaitData(tr, None, biped.SPEC, stride.p, T)
        f = vertical_grf(gd).sum(axis=1)
        assert abs(np.trapezoid(f, tr.t) / T - 1.0) < 1e-4  # docs/models.md §1: mean vertical GRF = M g
        e = [biped.energy(tr.y[i], tr.z[i], stride.p) for i in range(0, len(tr.t), 50)]
        assert max(e) - min(e) < 1e-8


def test_the_landing_foot_rises_through_the_ground_so_the_event_map_misses_the_branch(stride, branch):
    ms = [stride.metrics(u) for u in branch.points]
    assert all(m.landing_foot_rate > 0 and m.ground_passes >= 1 for m in ms)
    # the event-driven map (touch-down = downward crossing, B4) from a running
    # point of the branch does not come back to it
    u = branch.points[-1]
    pmap = PoincareMap("biped", SS)
    z = pmap.vector({"xd": u[0], "yd": u[1], "alpha_r": u[2], "alpha_l": u[3], "alphad_l": u[4]})
    r = pmap(z)
    assert not r.outcome.ok or np.max(np.abs(r.z - z)) > 1e-3


def test_the_low_speed_end_is_the_loading_limit_and_a_period_doubling_precedes_it(stride, branch):
    assert "stops being loaded" in branch.reasons[0]
    assert 0 < stride.loading_margin(branch.points[0]) < 1e-2
    assert all(stride.check(u) is None for u in branch.points)
    assert len(branch.period_doublings) == 1
    pd = branch.period_doublings[0]
    assert np.min(np.abs(pd.multipliers + 1)) < 1e-6
    # below the period doubling the grounded running is stable
    slow = [u for u in branch.points if u[0] < pd.u[0] - 1e-3]
    assert slow
    for u in slow:
        mu = np.linalg.eigvals(monodromy(stride, u))
        assert np.sort(np.abs(mu))[-1] == pytest.approx(1.0, abs=1e-6)  # the family's +1
        assert np.sort(np.abs(mu))[-2] < 1.0
    rec = scheduled_record(stride, slow[0])
    assert rec.stable and rec.gait_class == "grounded running"


def test_bad_inputs_are_named(stride):
    u = np.array([0.37, 0.0, 0.22, -0.22, -0.36, -1.0, 0.0])
    with pytest.raises(EvaluationFailure, match="t_touchdown"):
        stride.residual(u)
    with pytest.raises(ParameterError, match="pattern"):
        stride.from_section("asymmetric-double-stance", {"state": {}, "stride_time": 1.0,
                                                         "footfalls": [{"leg": "r", "liftoff": 0.5}]})
    with pytest.raises(ParameterError, match="strides"):
        simulate(stride, u, 0)
    with pytest.raises(ParameterError, match="scheduled"):
        ExploreOptions(scheduled="yes")
    with pytest.raises(ParameterError, match="rtol"):
        ScheduledStride(rtol=0.5)


def test_a_running_branch_that_ends_at_a_landing_graze_goes_on_with_event_times_as_unknowns(tmp_path, stride):
    """The explorer's timed stage (docs/models.md M14; it replaced the
    scheduled stage, §2 Decision 10) past a landing graze; checked against
    the scheduled formulation of this module."""
    a = explore(tmp_path / "graze.sqlite", "biped",
                options=ExploreOptions(patterns=(SS,), energy_max=2.6, max_branches=30))
    branches = {b["id"]: b for b in a.branches()}
    grazes = [f for f in a.bifurcations() if f["kind"] == "landing_graze"]
    assert len(grazes) == 2  # the forward 2-oscillation branch and its mirror image
    for f in grazes:
        event_branch, timed_branch = (branches[i] for i in f["branches"])
        assert event_branch["pattern"] == SS and timed_branch["pattern"] == SS + "+times"
        assert f["detail"]["events"] == ["touchdown_l"]
        # the event-driven branch stopped short of the energy limit; the timed one reaches it
        assert event_branch["energy_range"][1] < 2.4 and timed_branch["energy_range"][1] == pytest.approx(2.6)
        last = a.points(event_branch["id"])[-1]
        pts = a.points(timed_branch["id"])

        def sched(p):
            s = p["state"]
            return np.array([s["xd"], s["yd"], s["alpha_r"], s["alpha_l"], s["alphad_l"], s["t_touchdown_l"],
                             s["t_liftoff_r"] - s["t_touchdown_l"]])

        u_first = sched(pts[0])
        assert np.max(np.abs(stride.from_section(SS, last)[:5] - u_first[:5])) < 1e-5  # they join
        assert abs(stride.metrics(u_first).landing_foot_rate) < 0.05  # a tangential landing
        u_last = sched(pts[-1])
        assert stride.metrics(u_last).landing_foot_rate > 0.05  # beyond it the foot lands from below
        assert np.max(np.abs(stride.residual(u_last))) < 1e-8
        assert all(p["residual"] <= 1e-9 for p in pts)
    a.close()


def test_the_landing_foot_rate_alone_equals_the_metrics_one_and_bad_seeds_are_named(stride, branch):
    for u in branch.points[::20]:
        assert stride.landing_foot_rate(u) == pytest.approx(stride.metrics(u).landing_foot_rate, abs=1e-9)
    u = branch.points[-1]
    with pytest.raises(ValueError, match="u_end and u_before must differ"):
        continue_beyond(stride, u, u.copy())


def test_the_cli_can_skip_the_timed_stage(tmp_path):
    out = tmp_path / "no-sched.sqlite"
    p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", "explore", "biped", "--out", str(out),
                        "-p", SS, "--energy-max", "1.1", "--no-scheduled", "-q"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    with Atlas.open(out) as a:
        patterns = {b["pattern"] for b in a.branches()}
        assert patterns == {SS} and a.meta().get("timed_done") is None
