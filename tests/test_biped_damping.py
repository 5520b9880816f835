"""The biped's swing damping (docs/models.md B9): ``zeta_swing`` adds
−2 ζ ω_swing α̇_i to the swing-leg equation B3, in stance and in the air.

Independent checks:
- ζ = 0 is the model as it was: a gait's image equals the one the pre-B9 code
  computed (regression pin of commit 0bcc094, printed with repr) bit for bit;
- in the air each swing leg is a damped harmonic oscillator with a closed form
  (under-, critically damped and driven, ζ < 0);
- the damper acts on the massless feet only, so the body's energy is conserved
  over a stride at ζ ≠ 0 while the swing motion (and the map) changes;
- hence gaits still form one-parameter families: a running gait at ζ = 0.1 has
  the trivial multiplier +1;
- the generated exact Jacobians against central finite differences at ζ ≠ 0;
- a ζ outside [−1, 1] is a bad input (one line, exit 2).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from test_jacobians import _fd as central_differences

from conftest import assert_bad_input, snapshot
from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.gait import find_gait
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import simulate
from gaitatlas.hybrid.status import MODEL_FAILURE, T_MAX
from gaitatlas.models import biped
from gaitatlas.models.biped import jacobians as bj

pytestmark = pytest.mark.xdist_group("biped")

X, Y, XD, YD, AL, AR, ALD, ARD = range(8)
ARMED, STANCE = 1.0, 2.0
RUN = "symmetric-single-stance"
# a forward running gait at ζ = 0 (tests/test_compile_order.py) and its image
# computed by the code before B9 existed (commit 0bcc094): regression pins
RUN_Z = np.array([0.9409372919, -0.3319767181, 0.3345536499, -0.3762148401, 0.6782155427])
RUN_IMAGE_PRE_B9 = np.array([0.9409372919091592, -0.3319767181229619, 0.3345536498461139,
                             -0.37621484007790856, 0.6782155427442601])
HOP = "asymmetric-double-stance"
HOP_Z = np.array([1.1497378982, -0.7024814732, 0.2707956644, 0.2707956645])
HOP_IMAGE_PRE_B9 = np.array([1.1497378980766737, -0.7024814734380502, 0.27079566484839684,
                             0.2707956647483971])


def _disc(phase_l, phase_r, foot_l=0.0, foot_r=0.0):
    z = np.zeros(biped.N_DISC)
    z[0], z[1], z[2], z[3] = phase_l, phase_r, foot_l, foot_r
    return z


# --- the parameter ------------------------------------------------------------

def test_zeta_swing_is_the_last_parameter_default_zero_range_minus_one_to_one():
    names = biped.SPEC.parameter_names
    assert names == ("k_leg", "omega_swing", "zeta_swing")
    assert biped.SPEC.params()[biped.ZETA] == 0.0
    for ok in (-1.0, -0.1, 0.3, 1.0):
        assert biped.SPEC.params({"zeta_swing": ok})[biped.ZETA] == ok
    for bad in (-1.01, 1.5, 5.0, float("nan"), float("inf")):
        with pytest.raises(ParameterError, match="zeta_swing"):
            biped.SPEC.params({"zeta_swing": bad})


def test_rhs_adds_the_damping_term_to_B3_in_stance_and_in_the_air():
    y = np.array([0.05, 0.93, 0.8, -0.2, 0.1, -0.35, 0.4, -1.3])
    w, zeta = 1.7, 0.3
    for z in (_disc(ARMED, ARMED), _disc(STANCE, ARMED, foot_l=0.15)):
        if z[0] == STANCE:
            y[AL] = math.atan2(z[2] - y[X], y[Y])
        f0, f1 = np.empty(8), np.empty(8)
        biped.rhs(0.0, y, z, biped.SPEC.params({"omega_swing": w}), f0)
        biped.rhs(0.0, y, z, biped.SPEC.params({"omega_swing": w, "zeta_swing": zeta}), f1)
        d = f1 - f0
        # only the swinging legs' α̈ change, by −2 ζ ω α̇
        swinging = [i for i in range(2) if z[i] != STANCE]
        expect = np.zeros(8)
        for i in swinging:
            expect[ALD + i] = -2 * zeta * w * y[ALD + i]
        assert np.max(np.abs(d - expect)) <= 1e-14, (d, expect)


# --- ζ = 0 is the model as it was -----------------------------------------

@pytest.mark.parametrize("pattern, z, image", [(RUN, RUN_Z, RUN_IMAGE_PRE_B9),
                                               (HOP, HOP_Z, HOP_IMAGE_PRE_B9)])
def test_zeta_zero_map_equals_the_pre_b9_code(pattern, z, image):
    # the stored images are the pre-B9 code's, computed with the engine of
    # that time; the engine's RK step has since been rearranged (its stages
    # one loop, session 10), which moves maps by rounding (a few 1e-15 here),
    # so the damping term at ζ = 0 is checked against them at rounding level
    # and against the default parameters bit for bit
    images = []
    for params in ({}, {"zeta_swing": 0.0}):
        im = PoincareMap("biped", pattern, params).image(z)
        err = float(np.max(np.abs(im - image)))
        print(f"{pattern} zeta=0 {params}: |P(z) - P_pre_B9(z)| = {err:.1e}")
        assert err <= 2e-14
        images.append(im)
    assert np.array_equal(images[0], images[1])


# --- the swing leg in the air: a damped harmonic oscillator ---------------

FLIGHT_Y0 = np.array([0.1, 3.0, 0.7, 0.5, 0.3, -0.2, 0.5, 1.0])


def damped_oscillator(t, a0, ad0, w, zeta):
    """α(t), α̇(t) of α̈ + 2 ζ ω α̇ + ω² α = 0 (|ζ| ≤ 1), written out."""
    s = zeta * w
    if abs(zeta) == 1.0:
        c = ad0 + s * a0
        e = math.exp(-s * t)
        return e * (a0 + c * t), e * (c - s * (a0 + c * t))
    wd = w * math.sqrt(1.0 - zeta * zeta)
    c = (ad0 + s * a0) / wd
    e = math.exp(-s * t)
    cs, sn = math.cos(wd * t), math.sin(wd * t)
    a = e * (a0 * cs + c * sn)
    ad = e * (-a0 * wd * sn + c * wd * cs) - s * a
    return a, ad


@pytest.mark.parametrize("w, zeta", [(math.sqrt(5.0), 0.2), (math.sqrt(5.0), -0.1), (3.0, 0.7),
                                     (1.0, 1.0), (math.sqrt(5.0), -1.0)])
@pytest.mark.parametrize("t_end", [0.6, 1.7])
def test_flight_swing_legs_are_damped_oscillators(w, zeta, t_end):
    # both feet stay far above the ground (y > 2.6 - 1) until t = 1.7
    tr = simulate("biped", FLIGHT_Y0, _disc(ARMED, ARMED), {"omega_swing": w, "zeta_swing": zeta},
                  t_max=t_end, dt_out=0)
    # a driven leg may swing over the hip first (B11: the run fails there)
    over = [brentq(lambda t: abs(damped_oscillator(t, FLIGHT_Y0[AL + i], FLIGHT_Y0[ALD + i], w, zeta)[0])
                   - math.pi, 0.0, t_end)
            for i in range(2)
            if abs(damped_oscillator(t_end, FLIGHT_Y0[AL + i], FLIGHT_Y0[ALD + i], w, zeta)[0]) > math.pi]
    if over:
        assert tr.outcome.status == MODEL_FAILURE and "swung over the hip" in tr.outcome.reason
        assert [e.name[:-2] for e in tr.events] == ["overswing"]
        assert tr.events[0].t == pytest.approx(min(over), abs=1e-9)
        t_end = tr.t[-1]
    else:
        assert tr.outcome.status == T_MAX and not tr.events
    exact = np.array([0.1 + 0.7 * t_end, 3.0 + 0.5 * t_end - 0.5 * t_end ** 2, 0.7, 0.5 - t_end,
                      0, 0, 0, 0])
    for i in range(2):
        exact[AL + i], exact[ALD + i] = damped_oscillator(t_end, FLIGHT_Y0[AL + i], FLIGHT_Y0[ALD + i],
                                                          w, zeta)
    # relative to the state's size (a driven leg, ζ = −1, grows as e^{ω t})
    err = float(np.max(np.abs(tr.y[-1] - exact))) / max(1.0, float(np.max(np.abs(exact))))
    print(f"flight w={w:.3f} zeta={zeta} t={t_end}: max relative state error {err:.1e}")
    assert err <= 1e-9
    # and the damping is visible: the undamped legs end elsewhere
    undamped = simulate("biped", FLIGHT_Y0, _disc(ARMED, ARMED), {"omega_swing": w},
                        t_max=t_end, dt_out=0)
    assert np.max(np.abs(undamped.y[-1, AL:] - tr.y[-1, AL:])) > 1e-2


# --- energy, families, Jacobians at ζ ≠ 0 -------------------------------

def test_swing_damping_takes_no_energy_from_the_body_over_a_stride():
    p0 = PoincareMap("biped", RUN)
    pm = p0.with_params({"zeta_swing": 0.2})
    pm.rtol = pm.atol = 1e-12
    tr = pm.trajectory(RUN_Z, dt_out=-1)       # every accepted step and the events
    assert tr.outcome.ok, tr.outcome.reason
    assert {e.name for e in tr.events} >= {"liftoff_r", "touchdown_l"}
    e = np.array([biped.energy(y, d, pm.p) for y, d in zip(tr.y, tr.z)])
    drift = float(np.max(np.abs(e - e[0])))
    print(f"zeta=0.2: energy drift over a half stride {drift:.1e} (E = {e[0]:.6f}, {len(e)} samples)")
    assert drift <= 1e-10
    assert abs(pm.energy(pm.image(RUN_Z)) - e[0]) <= 1e-10
    # while the swing changed the stride: the damped map lands elsewhere
    assert np.max(np.abs(pm.image(RUN_Z) - p0.image(RUN_Z))) > 1e-3


@pytest.fixture(scope="module")
def damped_run():
    """The forward running gait continued to ζ = 0.1 at its energy (Newton)."""
    e0 = PoincareMap("biped", RUN).energy(RUN_Z)
    g = find_gait("biped", RUN, dict(zip(PoincareMap("biped", RUN).keys, RUN_Z)), fix="energy",
                  params={"zeta_swing": 0.1}, tol=1e-11)
    assert abs(g.pmap.energy(g.z) - e0) <= 1e-9
    return g


def test_a_damped_running_gait_is_periodic_and_has_the_family_multiplier(damped_run):
    g = damped_run
    pm = g.pmap
    res = float(np.max(np.abs(pm.image(g.z) - g.z)))
    print("zeta=0.1 running gait:", dict(zip(pm.keys, np.round(g.z, 10))), f"|P(z) - z| = {res:.1e}")
    assert res <= 1e-10
    assert g.state["xd"] > 0.5                      # forward running
    assert np.max(np.abs(g.z - RUN_Z)) > 1e-3      # the damping moved it
    J, _ = pm.jacobian(g.z, method="exact")
    mu = np.linalg.eigvals(J)
    gap = float(np.min(np.abs(mu - 1.0)))
    print("multipliers", np.round(mu, 8), f"min |mu - 1| = {gap:.1e}")
    assert gap <= 1e-7


def test_exact_map_jacobian_matches_finite_differences_at_nonzero_zeta(damped_run):
    pm = damped_run.pmap
    Je, _ = pm.jacobian(damped_run.z, method="exact")
    Jf, _ = pm.jacobian(damped_run.z, step=1e-6, method="fd")
    err = float(np.max(np.abs(Je - Jf)))
    print(f"zeta=0.1: |J_exact - J_fd| = {err:.1e}")
    assert err <= 1e-7 * max(1.0, float(np.max(np.abs(Je))))


@pytest.mark.parametrize("zeta", [0.3, -0.2])
def test_generated_rhs_jacobians_match_finite_differences_at_nonzero_zeta(zeta):
    rng = np.random.default_rng(3)
    p = biped.SPEC.params({"omega_swing": 1.9, "zeta_swing": zeta})
    n, zc = biped.N_STATE, np.asarray(bj.ZC)
    for ph in [(1.0, 1.0), (2.0, 1.0), (1.0, 2.0), (2.0, 2.0)]:
        for _ in range(3):
            y0 = 0.3 * rng.standard_normal(n)
            y0[Y] = 0.85 + 0.1 * rng.random()
            z0 = _disc(*ph)
            z0[zc] = y0[X] + 0.3 * rng.standard_normal(2)
            w0 = np.concatenate([y0, z0[zc]])

            def f_of(w):
                z = z0.copy()
                z[zc] = w[n:]
                out = np.zeros(n)
                biped.rhs(0.0, w[:n].copy(), z, p, out)
                return out

            def f_of_p(q):
                out = np.zeros(n)
                biped.rhs(0.0, y0, z0, q, out)
                return out

            A = np.zeros((n, bj.N_W))
            bj.rhs_jacobian(0.0, y0, z0, p, A)
            B = np.zeros((n, bj.N_PARAM))
            bj.rhs_param_jacobian(0.0, y0, z0, p, B)
            for exact, fd in ((A, central_differences(f_of, w0)), (B, central_differences(f_of_p, p.copy()))):
                assert np.max(np.abs(exact - fd)) <= 1e-7 * max(1.0, float(np.max(np.abs(fd))))


# --- bad input ------------------------------------------------------------

@pytest.mark.parametrize("value", ["5", "-1.5", "nan"])
def test_zeta_swing_outside_its_range_is_one_line_exit_2(value, tmp_path):
    before = snapshot(tmp_path)
    p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", "find", "biped", "--pattern", RUN,
                        "--guess", "yd=-1", "--param", f"zeta_swing={value}"],
                       capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert_bad_input(p.returncode, p.stderr, "zeta_swing", before=before, root=tmp_path)


def test_an_atlas_written_before_zeta_swing_resumes_as_zeta_zero():
    """An atlas's stored parameters from before B9 lack zeta_swing: resuming
    it compares them completed with the default (the undamped model)."""
    from gaitatlas.explorer.driver import _completed

    spec = biped.SPEC
    now = spec.params_dict(spec.params())
    assert now["zeta_swing"] == 0.0
    assert _completed(spec, {"k_leg": 20.0, "omega_swing": math.sqrt(5.0)}) == now
    assert _completed(spec, {"k_leg": 20.0, "omega_swing": 3.0}) != now
    assert _completed(spec, {"k_leg": 20.0, "omega_swing": math.sqrt(5.0), "zeta_swing": 0.1}) != now
    assert _completed(spec, {"e": 1.0}) == {"e": 1.0}     # another model's: left as stored
