"""The compiled hybrid engine on the bouncing ball, against closed forms.

Model ``bouncing_ball`` (units of g): y'' = -1, impact when y crosses 0
downward (ẏ⁺ = -e ẏ⁻), apex when ẏ crosses 0 downward. From y0 = 1, ẏ0 = 0
with e = 1 the impacts are at t_k = √2 (2k + 1) and the apexes at 2√2 k.
With restitution e the k-th bounce leaves the ground at speed √2 eᵏ, so the
apex heights are e^(2k) and the impacts at t_1 = √2, t_(k+1) = t_k + 2√2 eᵏ.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import simulate
from gaitatlas.hybrid.status import MAX_EVENTS, STOPPED, T_MAX

SQRT2 = math.sqrt(2.0)


def ball(y0=1.0, yd0=0.0, e=1.0, **kw):
    kw.setdefault("dt_out", 0)
    return simulate("bouncing_ball", [y0, yd0], [0.0], {"e": e}, **kw)


# --- event times against the closed form ---------------------------------

def test_impact_times_equal_closed_form_sqrt2_times_odd_integers():
    tr = ball(t_max=20.0)
    imp = tr.event_times("impact")
    k = np.arange(imp.size)
    expected = SQRT2 * (2 * k + 1)
    assert imp.size == 7  # t_6 = 13 √2 = 18.38 < 20 < 15 √2
    err = np.max(np.abs(imp - expected))
    print(f"max impact-time error over 7 bounces: {err:.2e}")
    assert err <= 1e-12


def test_apex_events_lie_halfway_between_impacts():
    tr = ball(t_max=20.0)
    names = [e.name for e in tr.events]
    # strictly alternating, starting with an impact: no apex fires at t = 0
    assert names == ["impact", "apex"] * 7
    ap = tr.event_times("apex")
    expected = 2 * SQRT2 * np.arange(1, ap.size + 1)
    assert np.max(np.abs(ap - expected)) <= 1e-12
    # at an apex the ball is back at its starting height with zero speed
    for ev in tr.events:
        if ev.name == "apex":
            assert abs(ev.y[0] - 1.0) <= 1e-12
            assert abs(ev.y[1]) <= 1e-12


def test_event_state_is_recorded_after_the_handler():
    tr = ball(t_max=2.0)
    (ev,) = tr.events
    assert ev.name == "impact"
    assert abs(ev.y[0]) <= 1e-12
    assert abs(ev.y[1] - SQRT2) <= 1e-12  # reset already applied: moving up
    assert ev.z[0] == 1.0  # bounce counter incremented


def test_restitution_gives_geometric_apex_heights():
    e = 0.8
    tr = ball(e=e, t_max=8.0)
    heights = np.array([ev.y[0] for ev in tr.events if ev.name == "apex"])
    n = np.arange(1, heights.size + 1)
    assert heights.size >= 4
    err = np.max(np.abs(heights - e ** (2 * n)))
    print(f"max apex-height error (e=0.8): {err:.2e}")
    assert err <= 1e-12


def test_restitution_impact_times_follow_the_geometric_series():
    e = 0.5
    tr = ball(e=e, t_max=4.0)
    imp = tr.event_times("impact")
    expected = [SQRT2]
    while expected[-1] + 2 * SQRT2 * e ** len(expected) < 4.0:
        expected.append(expected[-1] + 2 * SQRT2 * e ** len(expected))
    # 1.414, 2.828, 3.536, 3.889 (the 5th is at 4.066): the ever shorter
    # bounces after a long first arc are all found
    assert imp.size == len(expected) == 4
    assert np.max(np.abs(imp - expected)) <= 1e-12
    assert len(tr.event_times("apex")) == 4


def test_energy_is_conserved_at_e_equal_1():
    tr = ball(t_max=30.0, dt_out=0.01)
    energy = 0.5 * tr.y[:, 1] ** 2 + tr.y[:, 0]
    drift = np.max(np.abs(energy - 1.0))
    print(f"energy drift over 30 time units (dense samples): {drift:.2e}")
    assert drift <= 1e-12


def test_long_run_keeps_every_bounce_and_its_time():
    tr = ball(t_max=1000.0, max_events=1000)
    imp = tr.event_times("impact")
    k = np.arange(imp.size)
    # 354 impacts have t = √2 (2k+1) < 1000
    assert imp.size == int(np.floor((1000.0 / SQRT2 - 1) / 2)) + 1 == 354
    assert len(tr.event_times("apex")) == 353
    rel = np.max(np.abs(imp - SQRT2 * (2 * k + 1)) / (SQRT2 * (2 * k + 1)))
    print(f"max relative impact-time error over 1000 time units: {rel:.2e}")
    assert rel <= 1e-12


# --- no double firing, no firing at a start on the surface ----------------

def test_event_count_equals_analytic_count_no_double_firing():
    for t_max in (3.0, 7.5, 12.0):
        tr = ball(t_max=t_max)
        n_imp = int(np.floor((t_max / SQRT2 - 1) / 2)) + 1
        n_apex = int(np.floor(t_max / (2 * SQRT2)))
        assert len(tr.event_times("impact")) == n_imp
        assert len(tr.event_times("apex")) == n_apex
        assert np.all(np.diff([e.t for e in tr.events]) > 0.1)


def test_start_on_the_impact_surface_does_not_fire_at_t0():
    # leaving the ground upward: apex at t = 1, the next impact at t = 2
    tr = ball(y0=0.0, yd0=1.0, t_max=2.5)
    assert [e.name for e in tr.events] == ["apex", "impact"]
    assert abs(tr.events[0].t - 1.0) <= 1e-12
    assert abs(tr.events[1].t - 2.0) <= 1e-12


def test_start_on_the_apex_surface_does_not_fire_at_t0():
    # y0 = 1, ẏ0 = 0 is exactly an apex; the first event is the impact
    tr = ball(t_max=2.0)
    assert tr.events[0].name == "impact"
    assert tr.events[0].t > 1.4


def test_start_on_the_impact_surface_moving_down_bounces_at_t0():
    """docs/models.md M15: an event on its surface at the start that moves in
    its firing direction and whose handler changes the state fires at t = 0
    (the apex, a marker whose handler changes nothing, does not: above).
    From y0 = 0, ẏ0 = -1: the impact at t = 0 reverses ẏ, the apex follows
    at t = 1 (height 1/2), the next impact at t = 2; the oracle (solve_ivp)
    fires the same events at the same times."""
    from gaitatlas.hybrid.reference import reference_integrate
    from gaitatlas.models import get_model

    for y0 in (0.0, -1e-13, 1e-13):        # on the surface within its tolerance, either side
        tr = ball(y0=y0, yd0=-1.0, t_max=2.5)
        assert [e.name for e in tr.events] == ["impact", "apex", "impact"]
        assert tr.events[0].t == 0.0
        assert abs(tr.events[1].t - 1.0) <= 1e-12 and abs(tr.events[2].t - 2.0) <= 1e-12
        spec = get_model("bouncing_ball").spec
        status, code, t, y, z, log = reference_integrate(spec, [y0, -1.0], [0.0], [1.0], t_max=2.5,
                                                         rtol=1e-12, atol=1e-12)
        assert [spec.event_names[k] for _, k in log] == ["impact", "apex", "impact"]
        assert log[0][0] == 0.0 and abs(log[2][0] - 2.0) <= 1e-10



def test_start_on_the_impact_surface_moving_down_slowly_bounces_at_t0():
    """docs/models.md M19 (and M15): any rate in the firing direction fires
    at once, however small. A ball on the ground moving down at 1e-4 (under
    the 1e-3 that the rule asked for before session 14: the impact then
    counted as crossed and the ball fell through the ground, y -> -t²/2)
    bounces at t = 0: apex at t = 1e-4 (height 5e-9), the next impact at
    2e-4 (closed form ẏ0 = +1e-4, g = 1, from y0 within the surface
    tolerance); the oracle the same. Moving up
    at 1e-4 it does not fire at t = 0."""
    from gaitatlas.hybrid.reference import reference_integrate
    from gaitatlas.models import get_model

    spec = get_model("bouncing_ball").spec
    for y0 in (0.0, -1e-13, 1e-13):
        tr = ball(y0=y0, yd0=-1e-4, t_max=2.5e-4)
        assert [e.name for e in tr.events] == ["impact", "apex", "impact"], y0
        assert tr.events[0].t == 0.0
        t2 = 1e-4 + np.sqrt(1e-8 + 2 * y0)     # back on the ground from y0 at +1e-4
        assert abs(tr.events[1].t - 1e-4) <= 1e-12 and abs(tr.events[2].t - t2) <= 1e-11
        status, code, t, y, z, log = reference_integrate(spec, [y0, -1e-4], [0.0], [1.0], t_max=2.5e-4,
                                                         rtol=1e-12, atol=1e-12)
        assert [spec.event_names[k] for _, k in log] == ["impact", "apex", "impact"], y0
        assert log[0][0] == 0.0 and abs(log[2][0] - t2) <= 1e-11
    tr = ball(y0=0.0, yd0=1e-4, t_max=1.5e-4)
    assert [e.name for e in tr.events] == ["apex"] and abs(tr.events[0].t - 1e-4) <= 1e-12
    # the rule before M19, planted in the oracle: no bounce, the ball falls through the ground
    from gaitatlas.hybrid import reference

    old_rule = reference.surface_rule
    reference.surface_rule = lambda d, rate: "fire" if d * rate > 1e-3 else "crossed"
    try:
        status, code, t, y, z, log = reference_integrate(spec, [0.0, -1e-4], [0.0], [1.0], t_max=3e-4,
                                                         rtol=1e-12, atol=1e-12)
    finally:
        reference.surface_rule = old_rule
    assert log == [] and y[0] < -4e-8


# --- run limits are results with reasons ---------------------------------

def test_time_limit_is_an_outcome_with_reason_not_an_exception():
    tr = ball(t_max=3.0)
    assert tr.outcome.status == T_MAX
    assert not tr.outcome.ok
    assert "time limit" in tr.outcome.reason
    assert tr.t_end == 3.0
    # the end state is the free-fall state at t = 3 (apex at 2√2)
    t = 3.0 - 2 * SQRT2
    assert abs(tr.y[-1, 0] - (1.0 - 0.5 * t * t)) <= 1e-12
    assert abs(tr.y[-1, 1] + t) <= 1e-12


def test_event_limit_is_an_outcome_with_reason():
    tr = ball(t_max=100.0, max_events=5)
    assert tr.outcome.status == MAX_EVENTS
    assert "event limit" in tr.outcome.reason
    assert len(tr.events) == 5
    assert abs(tr.t_end - 5 * SQRT2) <= 1e-12  # the 3rd impact


def test_stop_event_by_name_and_count():
    tr = ball(t_max=100.0, stop_event="impact", stop_count=3)
    assert tr.outcome.status == STOPPED and tr.outcome.ok
    assert abs(tr.t_end - 5 * SQRT2) <= 1e-12
    assert [e.name for e in tr.events] == ["impact", "apex"] * 2 + ["impact"]


def test_dense_samples_on_the_grid_and_both_sides_of_a_reset():
    tr = ball(t_max=5.0, dt_out=0.5)
    grid = tr.t[np.isclose(tr.t / 0.5, np.round(tr.t / 0.5), rtol=0, atol=1e-12)]
    assert np.allclose(grid, np.arange(0.0, 5.0001, 0.5), rtol=0, atol=1e-12)
    # the impact at √2 appears twice: just before (ẏ = -√2) and after (+√2)
    at = np.flatnonzero(np.abs(tr.t - SQRT2) <= 1e-12)
    assert at.size == 2
    assert abs(tr.y[at[0], 1] + SQRT2) <= 1e-12
    assert abs(tr.y[at[1], 1] - SQRT2) <= 1e-12
    # free fall on the dense samples before the impact: y = 1 - t²/2
    pre = tr.t < SQRT2 - 1e-9
    assert np.max(np.abs(tr.y[pre, 0] - (1 - 0.5 * tr.t[pre] ** 2))) <= 1e-12


# --- input validation ------------------------------------------------------

@pytest.mark.parametrize("bad", [{"e": 1.5}, {"e": -0.1}, {"e": float("nan")}])
def test_restitution_outside_0_1_raises_parameter_error_naming_e(bad):
    with pytest.raises(ParameterError, match=r"\be="):
        ball(**bad, t_max=1.0)


def test_unknown_parameter_and_model_raise_parameter_error():
    with pytest.raises(ParameterError, match="unknown parameter"):
        simulate("bouncing_ball", [1.0, 0.0], [0.0], {"k": 1.0})
    with pytest.raises(ParameterError, match="unknown model"):
        simulate("no_such_model", [1.0, 0.0], [0.0])


@pytest.mark.parametrize("kw", [{"t_max": 0.0}, {"t_max": float("inf")}, {"rtol": 0.1},
                                {"atol": 1e-20}, {"max_events": 0}])
def test_bad_run_options_raise_parameter_error(kw):
    with pytest.raises(ParameterError):
        ball(**kw)


def test_wrong_state_shape_raises_parameter_error():
    with pytest.raises(ParameterError, match="shapes"):
        simulate("bouncing_ball", [1.0, 0.0, 0.0], [0.0])


# --- regressions of defects found while writing these tests ---------------

def test_event_just_before_t_max_still_ends_at_the_time_limit():
    # apex at t = 1 = t_max, located a few ulp before it; the remaining step
    # is below the minimum step: that is the time limit, not a step failure
    # (reported STEP_TOO_SMALL before 1ae9b10)
    tr = ball(y0=0.0, yd0=1.0, t_max=1.0)
    assert tr.outcome.status == T_MAX, tr.outcome.reason
    assert [e.name for e in tr.events] == ["apex"]


@pytest.mark.parametrize("yd0", [1e200, -1e300])
def test_huge_finite_velocity_gives_an_outcome_not_an_exception(yd0):
    # (f/atol)**2 overflows in the initial step-size estimate; this must end
    # as a failed outcome, never as an exception from the compiled kernel
    tr = ball(y0=1.0, yd0=yd0, t_max=1.0)
    assert not tr.outcome.ok
    assert tr.outcome.reason
