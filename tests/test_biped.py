"""The ``biped`` model (docs/models.md §2) against closed forms and its own formulas.

- In the air the trunk is a projectile and each swing leg a harmonic
  oscillator of frequency ω = omega_swing (B3 with no stance leg).
- Bouncing in place with n vertical legs of stiffness k is a linear
  oscillator with gravity offset while in stance: y'' = n k (1 - y) - 1.
  With ω² = n k, y_e = 1 - 1/ω², u = y - y_e starts at u0 = 1/ω² with
  u'(0) = ẏ0 < 0, so u = A cos(ω t - β) with tan β = ẏ0 ω and the stance ends
  when u is back at u0 with u' > 0: t_stance = (2/ω)(π - atan(-ẏ0 ω)); by
  energy the lift-off speed is -ẏ0, and the flight lasts 2|ẏ0|.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import simulate
from gaitatlas.hybrid.status import MODEL_FAILURE, T_MAX
from gaitatlas.models import biped

OMEGA = math.sqrt(5.0)
K = 20.0
X, Y, XD, YD, AL, AR, ALD, ARD = range(8)
SWING, ARMED, STANCE, LOCKED = 0.0, 1.0, 2.0, 3.0


def disc(phase_l, phase_r, foot_l=0.0, foot_r=0.0, lock_r=0.0):
    z = np.zeros(9)
    z[0], z[1], z[2], z[3], z[5] = phase_l, phase_r, foot_l, foot_r, lock_r
    return z


def p_vec(k=K, w=OMEGA):
    return biped.SPEC.params({"k_leg": k, "omega_swing": w})


# --- parameters -----------------------------------------------------------

def test_default_parameters_are_k20_and_omega_sqrt5():
    p = biped.SPEC.params()
    assert p[0] == 20.0
    assert p[1] == pytest.approx(math.sqrt(5.0), abs=1e-15)


@pytest.mark.parametrize("bad", [-1.0, 0.0, float("nan"), float("inf")])
def test_bad_k_leg_raises_parameter_error_naming_k_leg(bad):
    with pytest.raises(ParameterError, match="k_leg"):
        biped.SPEC.params({"k_leg": bad})


def test_negative_omega_swing_raises_and_zero_is_allowed():
    with pytest.raises(ParameterError, match="omega_swing"):
        biped.SPEC.params({"omega_swing": -0.1})
    assert biped.SPEC.params({"omega_swing": 0.0})[1] == 0.0


# --- the model's compiled functions against B1–B3 written out here --------

def my_forces(y, z, k):
    fx = fy = 0.0
    for i in range(2):
        if z[i] == STANCE:
            dx = z[2 + i] - y[X]
            l = math.hypot(dx, y[Y])
            a = math.atan2(dx, y[Y])
            f = k * (1 - l)
            fx -= f * math.sin(a)
            fy += f * math.cos(a)
    return fx, fy


def alpha_rate_kin(i, y, z):
    dx = z[2 + i] - y[X]
    return (-y[XD] * y[Y] - dx * y[YD]) / (dx * dx + y[Y] ** 2)


def test_rhs_in_the_air_is_projectile_plus_harmonic_oscillators():
    y = np.array([0.3, 2.0, 0.7, -0.4, 0.25, -0.6, 1.1, -0.3])
    out = np.empty(8)
    biped.rhs(0.0, y, disc(ARMED, SWING), p_vec(w=1.7), out)
    expected = [0.7, -0.4, 0.0, -1.0, 1.1, -0.3, -1.7 ** 2 * 0.25, -1.7 ** 2 * -0.6]
    assert np.max(np.abs(out - expected)) <= 1e-15


@pytest.mark.parametrize("seed", range(5))
def test_rhs_in_stance_matches_B1_B2_B3(seed):
    rng = np.random.default_rng(seed)
    y = np.array([rng.uniform(-0.2, 0.2), rng.uniform(0.8, 0.98), rng.uniform(-1, 1),
                  rng.uniform(-1, 1), 0.0, 0.0, 0.0, 0.0])
    z = disc(STANCE, SWING, foot_l=rng.uniform(-0.3, 0.3))
    y[AL] = math.atan2(z[2] - y[X], y[Y])
    y[ALD] = alpha_rate_kin(0, y, z)
    y[AR], y[ARD] = rng.uniform(-0.5, 0.5), rng.uniform(-2, 2)
    p = p_vec()
    out = np.empty(8)
    biped.rhs(0.0, y, z, p, out)
    fx, fy = my_forces(y, z, K)
    assert abs(out[XD] - fx) <= 1e-12
    assert abs(out[YD] - (fy - 1.0)) <= 1e-12
    # B3 swing leg hanging from the accelerating COM
    swing = -(math.cos(y[AR]) * fx + math.sin(y[AR]) * fy) - 5.0 * y[AR]
    assert abs(out[ARD] - swing) <= 1e-12
    # stance leg: α̇ is the kinematic rate and α̈ its time derivative along the
    # flow (central difference of α̇_kin along (ẋ, ẏ, ẍ, ÿ))
    assert abs(out[AL] - alpha_rate_kin(0, y, z)) <= 1e-14
    eps = 1e-6
    yp, ym = y.copy(), y.copy()
    yp[:4] += eps * out[:4]
    ym[:4] -= eps * out[:4]
    fd = (alpha_rate_kin(0, yp, z) - alpha_rate_kin(0, ym, z)) / (2 * eps)
    assert abs(out[ALD] - fd) <= 1e-7


def test_energy_and_vertical_grf_match_their_definitions():
    y = np.array([0.1, 0.9, 0.5, -0.3, 0.0, 0.0, 0.0, 0.0])
    z = disc(STANCE, STANCE, foot_l=0.25, foot_r=-0.05)
    p = p_vec()
    e = 0.5 * (0.5 ** 2 + 0.3 ** 2) + 0.9
    grf = []
    for s in (0.25, -0.05):
        l = math.hypot(s - 0.1, 0.9)
        e += 0.5 * K * (1 - l) ** 2
        grf.append(K * (1 - l) * 0.9 / l)
    assert abs(biped.energy(y, z, p) - e) <= 1e-14
    out = np.empty(2)
    biped.vertical_grf(y, z, p, out)
    assert np.max(np.abs(out - grf)) <= 1e-13
    biped.vertical_grf(y, disc(ARMED, LOCKED), p, out)
    assert np.all(out == 0.0)


# --- flight: projectile and harmonic oscillators --------------------------

FLIGHT_Y0 = np.array([0.1, 3.0, 0.7, 0.5, 0.3, -0.2, 0.5, 1.0])


def flight_closed_form(t, w):
    a0, ad0 = FLIGHT_Y0[[AL, AR]], FLIGHT_Y0[[ALD, ARD]]
    return np.array([
        0.1 + 0.7 * t, 3.0 + 0.5 * t - 0.5 * t * t, 0.7, 0.5 - t,
        *(a0 * np.cos(w * t) + ad0 / w * np.sin(w * t)),
        *(-a0 * w * np.sin(w * t) + ad0 * np.cos(w * t)),
    ])


@pytest.mark.parametrize("w", [OMEGA, 1.0, 3.0])
@pytest.mark.parametrize("t_end", [0.3, 1.0, 1.7])
def test_flight_swing_legs_are_harmonic_oscillators_and_com_a_parabola(w, t_end):
    # both feet stay far above the ground (y > 2.6 - 1) until t = 1.7
    tr = simulate("biped", FLIGHT_Y0, disc(ARMED, ARMED), {"omega_swing": w},
                  t_max=t_end, dt_out=0)
    assert tr.outcome.status == T_MAX and not tr.events
    err = np.max(np.abs(tr.y[-1] - flight_closed_form(t_end, w)))
    print(f"flight w={w:.3f} t={t_end}: max state error {err:.2e}")
    assert err <= 1e-9


def test_flight_dense_samples_follow_the_closed_form():
    tr = simulate("biped", FLIGHT_Y0, disc(ARMED, ARMED), t_max=1.7, dt_out=0.01)
    exact = np.array([flight_closed_form(t, OMEGA) for t in tr.t])
    err = np.max(np.abs(tr.y - exact))
    print(f"flight dense-output error: {err:.2e}")
    assert tr.t.size == 171
    assert err <= 1e-8  # 7th-order interpolant, not step accuracy


# --- bouncing in place: stance time and take-off speed --------------------

def t_stance(v0, stiffness):
    w = math.sqrt(stiffness)
    return 2.0 / w * (math.pi - math.atan(-v0 * w))


@pytest.mark.parametrize("k", [20.0, 30.0, 10.0])
@pytest.mark.parametrize("v0", [-0.3, -1.0, -2.0])
def test_hopping_in_place_stance_time_and_takeoff_speed_closed_form(k, v0):
    # both legs vertical in stance: stiffness 2k
    y0 = [0.0, 1.0, 0.0, v0, 0.0, 0.0, 0.0, 0.0]
    tr = simulate("biped", y0, disc(STANCE, STANCE), {"k_leg": k}, t_max=10.0, dt_out=0,
                  stop_event="touchdown_r")
    assert tr.outcome.ok, tr.outcome.reason
    names = [e.name for e in tr.events]
    assert names == ["liftoff_l", "liftoff_r", "touchdown_l", "touchdown_r"]
    ts = t_stance(v0, 2 * k)
    lo = tr.events[0]
    assert tr.events[1].t == lo.t  # simultaneous lift-off, one group
    print(f"hop k={k} v0={v0}: stance-time error {lo.t - ts:.2e}, "
          f"take-off speed error {lo.y[YD] + v0:.2e}")
    assert abs(lo.t - ts) <= 1e-9
    assert abs(lo.y[YD] + v0) <= 1e-9
    assert abs(lo.y[Y] - 1.0) <= 1e-10  # l = 1 to the step accuracy
    td = tr.events[-1]
    assert abs(td.t - (ts - 2 * v0)) <= 1e-9  # flight time 2|v0|
    assert abs(td.y[YD] - v0) <= 1e-9


@pytest.mark.parametrize("k", [20.0, 10.0])
@pytest.mark.parametrize("v0", [-0.3, -1.0, -2.0])
def test_running_in_place_single_leg_stance_time_closed_form(k, v0):
    # right leg in stance (stiffness k), left leg vertical in swing below the
    # ground (unarmed): it arms at lift-off and lands when y falls back to 1;
    # the right leg is locked after its lift-off
    y0 = [0.0, 1.0, 0.0, v0, 0.0, 0.0, 0.0, 0.0]
    tr = simulate("biped", y0, disc(SWING, STANCE, lock_r=1.0), {"k_leg": k}, t_max=10.0, dt_out=0,
                  stop_event="touchdown_l")
    assert tr.outcome.ok, tr.outcome.reason
    assert [e.name for e in tr.events] == ["liftoff_r", "arm_l", "touchdown_l"]
    ts = t_stance(v0, k)
    lo = tr.events[0]
    print(f"run k={k} v0={v0}: stance-time error {lo.t - ts:.2e}")
    assert abs(lo.t - ts) <= 1e-9
    assert abs(tr.events[1].t - lo.t) <= 1e-12
    assert abs(lo.y[YD] + v0) <= 1e-9
    assert abs(tr.events[2].t - (ts - 2 * v0)) <= 1e-9
    # the swing leg stayed vertical throughout (no torque on it in place)
    assert abs(tr.events[2].y[AL]) <= 1e-14


@pytest.mark.parametrize("pattern,n_legs", [("asymmetric-double-stance", 2),
                                            ("symmetric-single-stance", 1)])
def test_in_place_map_time_is_one_hop_and_state_is_a_fixed_point(pattern, n_legs):
    m = PoincareMap("biped", pattern)
    for v0 in (-0.5, -1.5, -3.0):
        z = m.vector({"yd": v0})
        r = m(z)
        assert r.outcome.ok
        assert abs(r.time - (t_stance(v0, n_legs * K) - 2 * v0)) <= 1e-9
        assert np.max(np.abs(r.z - z)) <= 1e-9
        assert abs(r.length) <= 1e-15


# --- touch-down and lift-off handlers ------------------------------------

def test_touchdown_places_foot_and_sets_kinematic_rate_energy_continuous():
    y0 = [0.0, 1.3, 0.8, 0.2, 0.35, -0.3, -0.4, 0.2]
    p = p_vec()
    tr = simulate("biped", y0, disc(ARMED, LOCKED), t_max=5.0, dt_out=0,
                  stop_event="touchdown_l")
    assert tr.outcome.ok
    (td,) = tr.events
    y = td.y
    assert abs(y[Y] - math.cos(y[AL])) <= 1e-10  # the foot is at the ground
    assert abs(td.z[2] - (y[X] + math.sin(y[AL]))) <= 1e-15
    assert td.z[0] == STANCE
    dx = td.z[2] - y[X]
    assert abs(y[ALD] - (-y[XD] * y[Y] - dx * y[YD]) / (dx * dx + y[Y] ** 2)) <= 1e-14
    # in the air E = ½v² + y; at touch-down the spring is at rest length
    e0 = 0.5 * (0.8 ** 2 + 0.2 ** 2) + 1.3
    assert abs(biped.energy(y, td.z, p) - e0) <= 1e-10


def test_liftoff_at_rest_length_with_continuous_angle_and_energy():
    y0 = [0.0, 1.0, 0.6, -0.8, 0.0, 0.0, 0.0, 0.0]
    z0 = disc(LOCKED, STANCE)
    p = p_vec()
    e0 = biped.energy(np.array(y0, float), z0, p)
    tr = simulate("biped", y0, z0, t_max=5.0, dt_out=0.001, stop_event="liftoff_r")
    assert tr.outcome.ok
    (lo,) = tr.events
    y = lo.y
    dx = 0.0 - y[X]
    assert abs(math.hypot(dx, y[Y]) - 1.0) <= 1e-10
    assert abs(y[AR] - math.atan2(dx, y[Y])) <= 1e-15
    assert lo.z[1] == ARMED
    assert abs(biped.energy(y, lo.z, p) - e0) <= 1e-10
    # α is continuous at lift-off (the integrated stance angle matches)
    before = tr.y[-2]
    assert abs(before[AR] - y[AR]) <= 1e-9


def test_energy_is_conserved_through_touchdowns_and_liftoffs():
    # a forward bound with several contacts; event states are step-accurate
    y0 = [0.0, 1.05, 0.6, -0.3, 0.25, 0.3, -0.4, -0.6]
    p = p_vec()
    z0 = disc(ARMED, ARMED)
    e0 = biped.energy(np.array(y0), z0, p)
    tr = simulate("biped", y0, z0, t_max=6.0, dt_out=0, max_events=50)
    assert len(tr.events) >= 6
    drift = max(abs(biped.energy(e.y, e.z, p) - e0) for e in tr.events) / e0
    print(f"energy drift at {len(tr.events)} event points: {drift:.2e}")
    assert drift <= 1e-9


# --- failures are outcomes -------------------------------------------------

def test_huge_downward_speed_ends_with_leg_fully_compressed():
    y0 = [0.0, 1.0, 0.0, -10.0, 0.0, 0.0, 0.0, 0.0]
    tr = simulate("biped", y0, disc(STANCE, STANCE), t_max=5.0, dt_out=0)
    assert tr.outcome.status == MODEL_FAILURE
    assert tr.outcome.reason == "leg fully compressed"
    assert tr.events[0].name in ("compressed_l", "compressed_r")
    assert abs(tr.events[0].y[Y] - biped.L_MIN) <= 1e-12


def test_falling_without_legs_ends_with_fell():
    y0 = [0.0, 0.5, 0.0, 0.0, 3.0, 3.0, 0.0, 0.0]  # both legs pointing up
    tr = simulate("biped", y0, disc(LOCKED, LOCKED), {"omega_swing": 0.0}, t_max=5.0, dt_out=0)
    assert tr.outcome.status == MODEL_FAILURE
    assert "fell" in tr.outcome.reason
    assert abs(tr.t_end - 1.0) <= 1e-12  # y = 0.5 - t²/2


# --- grazing touch-downs --------------------------------------------------
# Flight towards the COM apex at t0 with y(t0) = 1 - δ while the right leg
# swings through α = 0 at t0: the foot height y - cos α dips below 0 for a
# short time around t0 only. The touch-down is the first root of the closed
# form h(t) = y0 + t0 t - t²/2 - cos(A sin(ω (t - t0))).

def graze(delta, amp, t0):
    y0 = 1.0 - delta - 0.5 * t0 * t0
    state = [0.0, y0, 0.3, t0, 0.5, amp * math.sin(-OMEGA * t0), 0.0,
             amp * OMEGA * math.cos(-OMEGA * t0)]

    def h(t):
        return y0 + t0 * t - 0.5 * t * t - np.cos(amp * np.sin(OMEGA * (t - t0)))

    ts = np.linspace(0.0, t0, 20001)
    hv = h(ts)
    assert hv[0] > 0 and hv[-1] < 0
    i = int(np.flatnonzero(hv <= 0)[0])
    root = brentq(h, ts[i - 1], ts[i], xtol=1e-15)
    tr = simulate("biped", state, disc(LOCKED, ARMED), t_max=5.0, dt_out=0,
                  stop_event="touchdown_r")
    return tr, root


@pytest.mark.parametrize("delta", [1e-2, 1e-3, 1e-4, 1e-6])
@pytest.mark.parametrize("amp,t0", [(0.7, 0.35), (0.7, 0.55), (1.0, 0.35), (1.0, 0.55),
                                    (1.0, 0.75), (2.0, 0.35), (2.0, 0.75)])
def test_grazing_touchdown_is_located_at_the_first_root(delta, amp, t0):
    # (1e-4, 1.0, 0.35/0.55), (1e-6, 0.7, 0.55), (1e-6, 1.0, 0.35/0.55) and
    # (1e-6, 2.0, 0.35) put the whole dip inside the last sample interval of
    # a step, with the step end as the highest sample; they were stepped over
    # before 1ae9b10 (touch-down found ~0.9 later)
    tr, root = graze(delta, amp, t0)
    assert tr.outcome.ok
    assert abs(tr.events[0].t - root) <= 1e-9, (tr.events[0].t, root)


def test_compression_just_past_the_limit_is_detected_k30():
    # hopping in place just past full compression: the leg length dips below
    # L_MIN only inside the last sample interval of a step (missed before
    # 1ae9b10, and the map went on as if nothing happened)
    k, v0 = 30.0, -7.617
    # closed form: min y = y_e - sqrt(u0² + v0²/ω²) with ω² = 2k
    w2 = 2 * k
    y_min = (1 - 1 / w2) - math.sqrt(1 / w2 ** 2 + v0 ** 2 / w2)
    assert y_min < 0
    tr = simulate("biped", [0.0, 1.0, 0.0, v0, 0.0, 0.0, 0.0, 0.0], disc(STANCE, STANCE),
                  {"k_leg": k}, t_max=1.0, dt_out=0)
    assert tr.outcome.reason == "leg fully compressed", [e.name for e in tr.events]


def max_stance_stretch(y0, t_max=4.0):
    tr = simulate("biped", y0, disc(ARMED, ARMED), t_max=t_max, dt_out=0.002, max_events=40)
    stretch = 0.0
    for y, z in zip(tr.y, tr.z):
        for i in range(2):
            if z[i] == STANCE:
                stretch = max(stretch, math.hypot(z[2 + i] - y[X], y[Y]) - 1.0)
    return stretch


def test_no_stance_leg_is_ever_in_tension():
    # regression: a touch-down whose leg then lengthens (foot behind the hip,
    # dl/dt = +0.24 at t = 2.0113) entered stance with l - 1 = +1.2e-12 by
    # rounding, the lift-off crossing was already 'past', and the leg was
    # stretched to l = 1.06 (the ground pulling the body) up to 1b6d85c
    y0 = [0.0, 1.0930725626676867, 0.4858353588317891, 0.38948783434900025,
          0.4340435159562497, -0.14220480329092977, 0.14305966145952187,
          -0.3562612178481157]
    stretch = max_stance_stretch(y0)
    assert stretch <= 1e-9, f"a stance leg is stretched to l - 1 = {stretch:.3g}"


# regression: a touch-down whose leg would lengthen at once is a graze (no stance);
# it used to leave the leg in stance, stretched, and the feet chattered
def test_no_stance_leg_is_ever_in_tension_after_a_zero_length_flight():
    y0 = [0.0, 1.11890657571845, 0.37532582691540106, 0.014183347890577847,
          -0.26552390027535966, -0.32602608915954634, -0.2226379677692525,
          0.3540380548439337]
    stretch = max_stance_stretch(y0)
    assert stretch <= 1e-9, f"a stance leg is stretched to l - 1 = {stretch:.3g}"
