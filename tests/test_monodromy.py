"""Exact derivatives (docs/engine.md, "Exact derivatives"): the compiled
fixed-mode variational flow against closed forms and finite differences of
itself, and the exact monodromy matrix of Poincaré maps (saltation matrices
through the map's events) against finite differences of the map."""

import math

import numpy as np
import pytest
from conftest import BIPED_FORWARD

from gaitatlas.gaits import PoincareMap, find_gait
from gaitatlas.gaits.poincare import MapFailure
from gaitatlas.gaits.monodromy import exact_jacobian
from gaitatlas.hybrid.compile import load_variational
from gaitatlas.models import get_model

BIPED = "gaitatlas.models.biped.dynamics"
PATTERNS = ("symmetric-single-stance", "asymmetric-double-stance", "symmetric-double-stance",
            "symmetric-single-double-stance")
FORWARD = BIPED_FORWARD
pytestmark = pytest.mark.xdist_group("monodromy")   # one worker compiles the variational kernels
TOL = 1e-12   # map tolerances for the comparisons (finite differences need them)


def fd4(pm, z, h=1e-4):
    """Fourth-order central differences of the map (truncation ~h⁴, rounding
    ~TOL/h ≈ 1e-8)."""
    cols = []
    for j in range(pm.dim):
        v = []
        for s in (2, 1, -1, -2):
            e = np.zeros(pm.dim)
            e[j] = s * h
            v.append(pm.image(z + e))
        cols.append((-v[0] + 8 * v[1] - 8 * v[2] + v[3]) / (12 * h))
    return np.array(cols).T


def one_sided(pm, z, j, side, h=1e-5):
    """Third-order one-sided difference of column j (side +1 or -1)."""
    e = np.zeros(pm.dim)
    e[j] = side * h
    f = [pm.image(z + i * e) for i in range(4)]
    return side * (-11 * f[0] + 18 * f[1] - 9 * f[2] + 2 * f[3]) / (6 * h)


# -- the fixed-mode flow ---------------------------------------------------------------
def test_flow_stm_in_flight_is_the_parabola_and_the_harmonic_swing():
    """Biped in flight (both legs swinging): x, y a ballistic parabola, each
    leg angle a harmonic oscillator α'' = −ω² α (docs/models.md B3): Φ and
    ∂y/∂ω in closed form."""
    var = load_variational(BIPED)
    p = np.array([20.0, math.sqrt(5.0), 0.0])     # k_leg, omega_swing, zeta_swing
    assert var.N_PARAM == p.size                   # the kernel reads and writes that many
    w = p[1]
    y0 = np.array([0.1, 1.3, 0.5, 0.4, 0.2, -0.1, 0.4, 0.3])
    z = np.zeros(9)
    z[0] = z[1] = 1.0
    T = 0.83
    y, Phi, Phi_p = np.zeros(8), np.zeros((8, 10)), np.zeros((8, 3))
    assert var.flow_stm(0.0, T, y0, z, p, 1e-12, 1e-12, y, Phi, Phi_p) == 0
    ref = np.zeros((8, 10))
    ref[0, 0] = ref[1, 1] = ref[2, 2] = ref[3, 3] = 1.0
    ref[0, 2] = ref[1, 3] = T
    c, s = math.cos(w * T), math.sin(w * T)
    for a, ad in ((4, 6), (5, 7)):
        ref[a, a], ref[a, ad], ref[ad, a], ref[ad, ad] = c, s / w, -w * s, c
    np.testing.assert_allclose(Phi, ref, atol=1e-11)
    assert y[1] == pytest.approx(1.3 + 0.4 * T - T * T / 2, abs=1e-12)
    for a, ad in ((4, 6), (5, 7)):
        al, ald = y0[a], y0[ad]
        d_alpha = -al * T * s + ald * (T * c / w - s / w ** 2)
        d_rate = -al * (s + w * T * c) - ald * T * s
        assert Phi_p[a, 1] == pytest.approx(d_alpha, abs=1e-11)
        assert Phi_p[ad, 1] == pytest.approx(d_rate, abs=1e-11)
    assert np.all(Phi_p[:, 0] == 0.0)      # k_leg does not act in flight


def test_flow_stm_of_the_bouncing_ball():
    var = load_variational("gaitatlas.models.bouncing_ball.dynamics")
    y, Phi, Phi_p = np.zeros(2), np.zeros((2, 2)), np.zeros((2, 1))
    assert var.flow_stm(0.0, 0.7, np.array([2.0, 0.5]), np.zeros(1), np.array([1.0]), 1e-12,
                        1e-12, y, Phi, Phi_p) == 0
    np.testing.assert_allclose(Phi, [[1.0, 0.7], [0.0, 1.0]], atol=1e-14)
    np.testing.assert_allclose(y, [2.0 + 0.35 - 0.245, 0.5 - 0.7], atol=1e-14)


@pytest.mark.parametrize("phases", [(2.0, 2.0), (1.0, 2.0), (2.0, 1.0)])
def test_flow_stm_in_stance_against_differences_of_the_flow(phases):
    """Φ = ∂y(t1)/∂(y, feet)(t0) and ∂y/∂p in the biped's stance modes against
    central differences of the same compiled flow."""
    var = load_variational(BIPED)
    p = np.array([20.0, math.sqrt(5.0), 0.0])     # k_leg, omega_swing, zeta_swing
    assert var.N_PARAM == p.size
    y0 = np.array([0.0, 0.95, 0.4, -0.3, 0.15, -0.1, 0.3, -0.2])
    z0 = np.zeros(9)
    z0[0], z0[1] = phases
    z0[2], z0[3] = 0.12, -0.05
    t1 = 0.25

    def flow(y, z, q):
        out = np.zeros(8)
        var.flow_stm(0.0, t1, y, z, q, 1e-13, 1e-13, out, np.zeros((8, 10)),
                     np.zeros((8, 3)))
        return out

    y, Phi, Phi_p = np.zeros(8), np.zeros((8, 10)), np.zeros((8, 3))
    var.flow_stm(0.0, t1, y0, z0, p, 1e-13, 1e-13, y, Phi, Phi_p)
    h = 1e-5
    for j in range(10):
        yp, ym, zp, zm = y0.copy(), y0.copy(), z0.copy(), z0.copy()
        if j < 8:
            yp[j] += h
            ym[j] -= h
        else:
            zp[j - 6] += h
            zm[j - 6] -= h
        col = (flow(yp, zp, p) - flow(ym, zm, p)) / (2 * h)
        np.testing.assert_allclose(Phi[:, j], col, atol=1e-8)
    for q in range(3):     # ζ acts on a swinging leg (phases 1.0): a real column too
        pp, pm_ = p.copy(), p.copy()
        pp[q] += h
        pm_[q] -= h
        np.testing.assert_allclose(Phi_p[:, q], (flow(y0, z0, pp) - flow(y0, z0, pm_)) / (2 * h),
                                   atol=1e-8)


# -- the monodromy matrix ------------------------------------------------------------
@pytest.fixture(scope="module")
def forward_states():
    out = {}
    for name, (pattern, guess) in FORWARD.items():
        g = find_gait("biped", pattern, guess, fix="xd")
        assert g.solution.converged, (name, g.solution.reason)
        out[name] = (pattern, g.state)
    return out


def _check_against_differences(pm, z, tol=1e-7):
    """Exact vs 4th-order differences column by column. Where the map is only
    piecewise smooth (two legs landing at one instant, docs/engine.md: the
    central differences straddle a kink) each entry of the exact column must
    be one of the column's one-sided derivatives; where the map is defined
    on one side only (the other leg's placement leaves its tolerance, B7),
    the side that is defined. Returns the number of kinked or one-sided
    entries."""
    ex = exact_jacobian(pm, z)
    scale = max(1.0, float(np.max(np.abs(ex.jac))))
    kinks = 0
    for j in range(pm.dim):
        try:
            F = fd4(pm, z)
            if np.max(np.abs(ex.jac[:, j] - F[:, j])) <= tol * scale:
                continue
        except MapFailure:
            pass
        sides = []
        for side in (1, -1):
            try:
                sides.append(one_sided(pm, z, j, side))
            except MapFailure:
                pass
        assert sides, j
        near = np.min([np.abs(ex.jac[:, j] - d) for d in sides], axis=0)
        assert np.all(near < 1e-6 * scale), (j, ex.jac[:, j], sides)
        kinks += (int(np.sum(np.abs(sides[0] - sides[1]) > 1e-5 * scale)) if len(sides) == 2
                  else pm.dim)
        assert kinks > 0, (j, ex.jac[:, j], sides)
    np.testing.assert_allclose(ex.image, pm.image(z), atol=1e-9)
    return kinks


@pytest.mark.parametrize("pattern", PATTERNS)
@pytest.mark.parametrize("yd", [-1.0, -2.0])
def test_exact_monodromy_in_place(pattern, yd):
    """In place the legs lift off (and land) together or a swing foot passes
    the ground at a lift-off: simultaneous events. The map is smooth there."""
    pm = PoincareMap("biped", pattern, rtol=TOL, atol=TOL)
    assert _check_against_differences(pm, pm.vector({"yd": yd})) == 0


@pytest.mark.parametrize("name", sorted(FORWARD))
def test_exact_monodromy_of_forward_gaits(forward_states, name):
    pattern, state = forward_states[name]
    pm = PoincareMap("biped", pattern, rtol=TOL, atol=TOL)
    kinks = _check_against_differences(pm, pm.vector(state))
    # hopping and skipping land both legs at one instant at the section:
    # which lands first decides the other leg's placement (B7), a kink in its
    # angle's row; running and walking have none
    assert (kinks > 0) == (name in ("hopping", "skipping"))


def test_exact_monodromy_off_the_orbits():
    pm = PoincareMap("biped", "symmetric-single-stance", rtol=TOL, atol=TOL)
    z = pm.vector({"xd": 0.1, "yd": -1.3, "alpha_r": 0.1, "alpha_l": 0.05, "alphad_l": -0.2})
    assert _check_against_differences(pm, z) == 0
    pm = PoincareMap("biped", "asymmetric-double-stance", rtol=TOL, atol=TOL)
    assert _check_against_differences(pm, pm.vector({"xd": 0.1, "yd": -1.3, "alpha_r": 0.1,
                                                     "alpha_l": 0.05})) == 0


def test_exact_monodromy_has_the_trivial_multiplier(forward_states):
    """Energy is conserved, so the monodromy of a periodic gait has the
    multiplier +1 (the family direction), to the map's accuracy."""
    for pattern, state in forward_states.values():
        pm = PoincareMap("biped", pattern, rtol=TOL, atol=TOL)
        mu = np.linalg.eigvals(exact_jacobian(pm, pm.vector(state)).jac)
        assert np.min(np.abs(mu - 1.0)) < 1e-6, mu
    for pattern in PATTERNS:
        pm = PoincareMap("biped", pattern, rtol=TOL, atol=TOL)
        mu = np.linalg.eigvals(exact_jacobian(pm, pm.vector({"yd": -1.3})).jac)
        assert np.min(np.abs(mu - 1.0)) < 1e-8, mu


def test_parameter_derivatives_and_stride_time(forward_states):
    pattern, state = forward_states["running"]
    pm = PoincareMap("biped", pattern, rtol=TOL, atol=TOL)
    z = pm.vector(state)
    ex = exact_jacobian(pm, z, params=True)
    h = 1e-4
    for q in range(pm.p.size):
        v = []
        for s in (2, 1, -1, -2):
            p = pm.p.copy()
            p[q] += s * h
            r = pm.with_params(p)(z)
            v.append(np.append(r.z, r.time))
        col = (-v[0] + 8 * v[1] - 8 * v[2] + v[3]) / (12 * h)
        np.testing.assert_allclose(ex.jac_p[:, q], col[:-1], atol=1e-7)
        assert ex.time_grad_p[q] == pytest.approx(col[-1], abs=1e-7)
    v = []
    for j in range(pm.dim):
        e = np.zeros(pm.dim)
        e[j] = h
        v.append((-pm(z + 2 * e).time + 8 * pm(z + e).time - 8 * pm(z - e).time
                  + pm(z - 2 * e).time) / (12 * h))
    np.testing.assert_allclose(ex.time_grad, v, atol=1e-7)


@pytest.mark.parametrize("model, gait", [("biped_slip", "run"), ("biped_slip", "walk"),
                                         ("hopper", "stable-hop"), ("quadruped_aoa", "trot"),
                                         ("quadruped_aoa", "bound"),
                                         ("quadruped_aoa", "gallop")])
def test_exact_monodromy_of_other_models(model, gait):
    """The same machinery on the other models' named gaits: SLIP running and
    walking (a section at mid-stance, an event that changes nothing ends the
    map), the hopper, the quadruped's half-stride trot (relabelled, swing
    timers) and full-stride bound and gallop. These maps bend strongly
    (walking, trotting): the differences need steps ~1e-5 (at 3e-4 their
    truncation error is 1e-6 … 1e-4, shrinking as h⁴ towards the exact value)."""
    ng = get_model(model).named_gaits()[gait]
    pm = PoincareMap(model, ng.pattern, ng.params, rtol=TOL, atol=TOL)
    z = pm.vector(ng.guess(pm.keys))
    ex = exact_jacobian(pm, z)
    F = fd4(pm, z, 1e-5)
    assert np.max(np.abs(ex.jac - F)) <= 1e-7 * max(1.0, float(np.max(np.abs(F))))


def test_poincare_map_jacobian_method():
    pm = PoincareMap("biped", "asymmetric-double-stance")
    z = pm.vector({"xd": 0.1, "yd": -1.3, "alpha_r": 0.1, "alpha_l": 0.05})
    Je, pe = pm.jacobian(z, method="exact")
    Jf, pf = pm.jacobian(z)
    np.testing.assert_allclose(pe, pf, atol=1e-9)
    np.testing.assert_allclose(Je, Jf, atol=1e-5)   # fd at rtol = atol = 1e-10, step 1e-6
    with pytest.raises(ValueError, match="method"):
        pm.jacobian(z, method="complex")


def test_newton_with_the_exact_jacobian_converges_quadratically():
    """find_periodic with jacobian="exact" reaches the gait central differences
    find, with a residual that squares from step to step near the solution."""
    from gaitatlas.gaits.periodic import find_periodic

    pm = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    guess = {"xd": 0.05, "yd": -0.70, "alpha_l": 0.013, "alpha_r": 0.013}
    ex = find_periodic(pm, guess, fix="xd", jacobian="exact", tol=1e-12)
    fd = find_periodic(pm, guess, fix="xd", tol=1e-12)
    assert ex.converged and fd.converged
    np.testing.assert_allclose(ex.z, fd.z, atol=1e-9)
    h = [r for r in ex.history if r > 1e-11]
    assert len(h) >= 3
    for a, b in zip(h[-3:], h[-2:]):
        assert b < 50 * a * a, ex.history      # quadratic: r_{k+1} = O(r_k²)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_exact_monodromy_at_random_states_near_bouncing_in_place(pattern):
    """Random states around bouncing in place (off every orbit, so no event
    coincides): exact and central differences agree to the differences' own
    accuracy (~1e-8 relative at rtol = atol = 1e-11, step 1e-6)."""
    pm = PoincareMap("biped", pattern, rtol=1e-11, atol=1e-11)
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(8):
        z = pm.vector({"yd": rng.uniform(-2.5, -0.3)}) + rng.uniform(-0.05, 0.05, pm.dim)
        if pattern == "symmetric-single-stance":   # keep the swing foot below the ground
            z[3] = np.sign(z[3]) * min(abs(z[3]), 0.9 * abs(z[2]))
        try:
            J, _ = pm.jacobian(z, 1e-6)
        except MapFailure:
            continue          # the footfall sequence breaks there: no map
        ex = exact_jacobian(pm, z)
        assert np.max(np.abs(ex.jac - J)) <= 1e-6 * max(1.0, float(np.max(np.abs(J))))
        checked += 1
    assert checked >= 5


@pytest.mark.heavy   # minutes of compiling: `make test-heavy`
@pytest.mark.xdist_group("quadruped_headed")
def test_exact_monodromy_of_the_headed_quadruped():
    """The head-and-neck quadruped's trot (the state of
    tests/test_quadruped_headed.py): its generated Jacobians (through the
    mass matrix's Schur complement) are large and take minutes to compile."""
    pm = PoincareMap("quadruped_headed", "trot", rtol=TOL, atol=TOL)
    z = pm.vector({"xd": 0.6742, "y": 0.9805, "yd": 0.1011, "phi": 0.0013, "phid": 0.0052,
                   "theta": 0.5, "thetad": 0.3, "timer_LH": 0.0})
    ex = exact_jacobian(pm, z)
    F = fd4(pm, z, 1e-5)
    assert np.max(np.abs(ex.jac - F)) <= 1e-7 * max(1.0, float(np.max(np.abs(F))))
