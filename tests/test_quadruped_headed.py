"""``quadruped_headed`` (docs/models.md §5, H1): the mass matrix and the equations
of motion against an independent sympy Euler–Lagrange derivation, energy
conservation, the headless limit, the reference integrator, the section."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import load_script
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.models.quadruped_aoa.named import NAMED_GAITS
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.reference import reference_integrate
from gaitatlas.models import quadruped_aoa as q
from gaitatlas.models import quadruped_headed as h

sp = pytest.importorskip("sympy")
pytestmark = pytest.mark.xdist_group("quadruped_headed")
SECTION = "gaitatlas.models.quadruped_headed.section"


@pytest.fixture(scope="module")
def lagrange():
    """M(q), h(q, q̇) by Euler–Lagrange from T and V written out directly
    (two rigid bodies; the neck spring is a generalised force on θ)."""
    x, y, phi, th = sp.symbols("x y phi theta")
    xd, yd, phid, thd = sp.symbols("xd yd phid thetad")
    m2, j1, j2, lf, l2 = sp.symbols("m2 j1 j2 l_F l2", positive=True)
    q_ = sp.Matrix([x, y, phi, th])
    qd = sp.Matrix([xd, yd, phid, thd])
    head = sp.Matrix([x + lf * sp.cos(phi) + l2 * sp.cos(phi + th),
                      y + lf * sp.sin(phi) + l2 * sp.sin(phi + th)])
    v2 = head.jacobian(q_) * qd
    T = (sp.Rational(1, 2) * (1 - m2) * (xd ** 2 + yd ** 2) + sp.Rational(1, 2) * j1 * phid ** 2
         + sp.Rational(1, 2) * m2 * (v2.T * v2)[0] + sp.Rational(1, 2) * j2 * (phid + thd) ** 2)
    V = (1 - m2) * y + m2 * head[1]
    M = sp.hessian(T, qd)
    dTdqd = sp.Matrix([sp.diff(T, v) for v in qd])
    hvec = dTdqd.jacobian(q_) * qd - sp.Matrix([sp.diff(T, c) for c in q_]) + \
        sp.Matrix([sp.diff(V, c) for c in q_])
    args = (x, y, phi, th, xd, yd, phid, thd, m2, j1, j2, lf, l2)
    return sp.lambdify(args, M, "numpy"), sp.lambdify(args, hvec, "numpy")


def random_cases(n, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = h.SPEC.params(m_head=rng.uniform(0.0, 0.4), j=rng.uniform(0.2, 1.0),
                          j_head=rng.uniform(0.001, 0.1), l_head=rng.uniform(0.1, 0.8),
                          l_a=rng.uniform(0.6, 1.4), d_COM=rng.uniform(0.2, 0.8),
                          k_head=rng.uniform(0.0, 10.0), theta_rest=rng.uniform(-1, 1))
        yv = np.zeros(h.N_STATE)
        yv[[q.X, q.Y, q.XD, q.YD, q.PHI, q.PHID, h.THETA, h.THETAD]] = (
            rng.uniform(-1, 1), rng.uniform(0.8, 1.0), rng.uniform(-1, 2), rng.uniform(-1, 1),
            rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-1.5, 1.5),
            rng.uniform(-3, 3))
        yield p, yv


def sym_args(p, yv):
    lf = p[q.L_A] * (1 - p[q.D_COM])
    return (yv[q.X], yv[q.Y], yv[q.PHI], yv[h.THETA], yv[q.XD], yv[q.YD], yv[q.PHID],
            yv[h.THETAD], p[h.M_HEAD], p[q.J], p[h.J_HEAD], lf, p[h.L_HEAD])


def test_mass_matrix_matches_sympy_derivation(lagrange):
    M_fn, _ = lagrange
    for p, yv in random_cases(20):
        M_ref = np.array(M_fn(*sym_args(p, yv)), float)
        assert h.mass_matrix(yv, p) == pytest.approx(M_ref, abs=1e-13)
        assert np.all(np.linalg.eigvalsh(M_ref) > 0)


def test_equations_of_motion_match_euler_lagrange(lagrange):
    """M q̈ + h = τ with τ = leg forces on the main body + neck torque on θ,
    for states with two legs in stance."""
    M_fn, h_fn = lagrange
    for p, yv in random_cases(20, seed=5):
        z = np.zeros(h.N_DISC)
        for leg in (q.LH, q.RF):
            z[q.PHASE + leg] = q.STANCE
            xj, yj = q.joint(leg, yv, p)
            z[q.POS + leg] = xj + 0.3 * np.sqrt(max(0.0, 1 - yj * yj)) * (1 if leg == q.RF else -1)
        f = np.zeros(h.N_STATE)
        h.rhs(0.0, yv, z, p, f)
        qdd = f[[q.XD, q.YD, q.PHID, h.THETAD]]
        fx, fy, tq = q.leg_loads(yv, z, p)
        tau = np.array([fx, fy, tq, p[h.K_HEAD] * (p[h.THETA_REST] - yv[h.THETA])])
        M = np.array(M_fn(*sym_args(p, yv)), float)
        hv = np.array(h_fn(*sym_args(p, yv)), float).ravel()
        assert M @ qdd + hv == pytest.approx(tau, abs=1e-11)


def test_gravity_term_of_the_pitch_row_is_cos_phi(lagrange):
    """The source prints cos θ in the φ row's gravity term; it is cos φ (H1)."""
    _, h_fn = lagrange
    p = h.SPEC.params(m_head=0.2, l_head=0.5)
    yv = np.zeros(h.N_STATE)
    yv[q.Y], yv[q.PHI], yv[h.THETA] = 1.0, 0.3, 0.9
    lf = p[q.L_A] * (1 - p[q.D_COM])
    hphi = h.bias_forces(yv, p)[2]
    assert hphi == pytest.approx(0.2 * (lf * np.cos(0.3) + 0.5 * np.cos(1.2)), abs=1e-14)
    assert hphi == pytest.approx(float(np.array(h_fn(*sym_args(p, yv)), float).ravel()[2]),
                                 abs=1e-14)


@pytest.fixture(scope="module")
def start():
    p = h.SPEC.params({**NAMED_GAITS["trot"].params, "m_head": 0.12, "k_head": 4.0})
    yv = np.zeros(h.N_STATE)
    yv[[q.XD, q.Y, q.YD, q.PHI, q.PHID, h.THETA, h.THETAD]] = (
        0.6742, 0.9805, 0.1011, 0.0013, 0.0052, 0.5, 0.3)
    z = np.array([3, 1, 1, 3, -0.7088, -1.2472, -0.2318, 0.3066], float)
    return p, yv, z


def test_energy_conserved_through_events(start):
    from gaitatlas.hybrid.simulate import simulate

    p, yv, z = start
    tr = simulate(h.SPEC, yv, z, p, t_max=2.5, dt_out=0.002, rtol=1e-12, atol=1e-12,
                  section=SECTION)
    assert len(tr.events) >= 8
    e = np.array([h.energy(tr.y[i], tr.z[i], p) for i in range(tr.t.size)])
    assert np.max(np.abs(e - e[0])) <= 1e-9


def test_headless_limit_is_quadruped_aoa(start):
    """With m_head = 0 and k_head = 0 the head is a free disc: x, y, φ move as
    in quadruped_aoa with j = j1."""
    from gaitatlas.hybrid.simulate import simulate

    p, yv, z = start
    p0 = p.copy()
    p0[h.M_HEAD] = 0.0
    p0[h.K_HEAD] = 0.0
    tr = simulate(h.SPEC, yv, z, p0, t_max=1.5, dt_out=0.01, section=SECTION)
    tq = simulate(q.SPEC, yv[:q.N_STATE], z, p0[:10], t_max=1.5, dt_out=0.01,
                  section="gaitatlas.models.quadruped_aoa.section")
    assert [e.name for e in tr.events] == [e.name for e in tq.events]
    assert tr.y[:, :q.N_STATE] == pytest.approx(tq.y, abs=1e-8)
    # the head keeps its absolute angular velocity
    w = tr.state("phid") + tr.state("thetad")
    assert w == pytest.approx(w[0], abs=1e-9)


def test_reference_integrator_agrees(start):
    from gaitatlas.hybrid.simulate import simulate

    p, yv, z = start
    tr = simulate(h.SPEC, yv, z, p, t_max=1.2, dt_out=0.0, section=SECTION)
    status, code, t, y_end, z_end, log = reference_integrate(h.SPEC, yv, z, p, t_max=1.2)
    assert [k for _, k in log] == [e.index for e in tr.events]
    assert [t_ for t_, _ in log] == pytest.approx([e.t for e in tr.events], abs=1e-8)
    assert y_end == pytest.approx(tr.y[-1], abs=1e-7)


def test_section_map_and_bad_input(start):
    p, yv, z = start
    params = h.SPEC.params_dict(p)
    pm = PoincareMap("quadruped_headed", "trot", params)
    assert pm.keys == ("xd", "y", "yd", "phi", "phid", "theta", "thetad", "timer_LH")
    state = {"xd": 0.6742, "y": 0.9805, "yd": 0.1011, "phi": 0.0013, "phid": 0.0052,
             "theta": 0.5, "thetad": 0.3, "timer_LH": 0.0}
    r = pm(pm.vector(state))
    assert r.time > 0.5 and r.n_events >= 6
    e0 = pm.energy(pm.vector(state))
    y0, d0 = pm.full_state(pm.vector(state))
    assert e0 == pytest.approx(h.energy(y0, d0, p))
    with pytest.raises(ParameterError, match="m_head"):
        h.SPEC.params(m_head=1.0)
    with pytest.raises(ParameterError, match="needs 8"):
        pm(np.zeros(6))
    below = dict(state, y=0.2, phi=-1.2)
    assert "below the ground" in pm(pm.vector(below)).outcome.reason


def test_the_gait_layer_is_the_headless_one_on_its_own_section():
    """The model package declares its layer: quadruped_aoa's patterns and named
    gaits, built for the head's trunk coordinates and this model's section."""
    from gaitatlas.models import get_model

    aoa, headed = get_model("quadruped_aoa"), get_model("quadruped_headed")
    layer = headed.gait_layer()
    assert layer is headed.gait_layer()            # one layer per model
    assert layer.model == "quadruped_headed" and layer.section_module == SECTION
    assert aoa.gait_layer().section_module == "gaitatlas.models.quadruped_aoa.section"
    pat = layer.get("gallop")
    assert pat.model == "quadruped_headed" and pat.name == "asymmetric-3323"
    assert pat.keys == aoa.gait_layer().get("gallop").keys[:5] + ("theta", "thetad") + (
        "timer_LH", "timer_RH", "pos_LF")
    # its named gaits: Q6's starting points (shared) and its own horse gaits (Q7)
    named = headed.named_gaits()
    assert all(named[n] is g for n, g in aoa.named_gaits().items() if not n.startswith("horse-"))
    assert named["horse-walk"] is not aoa.named_gaits()["horse-walk"]
    assert "theta" in named["horse-walk"].state
    # the head starts level and at rest from a Q6 starting point
    assert NAMED_GAITS["trot"].guess(pat.keys)["theta"] == 0.0


# --- the headed horse gaits of the fitting study (docs/models.md Q7) ------------------

import json  # noqa: E402

from typer.testing import CliRunner  # noqa: E402

from gaitatlas.cli import app  # noqa: E402
from gaitatlas.models.quadruped_headed.named import HORSE_GAITS, Q7_HEADED_ROWS  # noqa: E402

MODEL = "quadruped_headed"


@pytest.fixture(scope="module")
def horse_cli():
    """``gaitatlas find quadruped_headed --gait horse-* --json`` for the three gaits."""
    runner = CliRunner()
    out = {}
    for name in HORSE_GAITS:
        res = runner.invoke(app, ["find", MODEL, "--gait", name, "--json"])
        assert res.exit_code == 0, res.output
        out[name] = json.loads(res.output)
    return out


@pytest.fixture(scope="module")
def horse_gaits(horse_cli):
    from gaitatlas.gaits.gait import Gait

    gaits = {}
    for name, out in horse_cli.items():
        pm = PoincareMap(MODEL, out["pattern"], out["params"])
        g = Gait(MODEL, pm.params, pm.pattern.name, pm.vector(out["state"]), pm.spec.version)
        g.__dict__["pmap"] = pm
        gaits[name] = g
    return gaits


@pytest.mark.parametrize("name", ["horse-walk", "horse-tolt", "horse-trot"])
def test_headed_horse_gaits_converge(horse_cli, name):
    out = horse_cli[name]
    assert out["converged"] and out["residual"] <= 1e-10
    for key in ("speed", "multipliers", "state_ranges", "velocity_variability", "footfalls"):
        assert key in out
    assert "theta" in out["state_ranges"] and "thetad" in out["state_ranges"]
    # independent checks: periodic under a fresh map; the weight is carried; +1 is a
    # multiplier; the parameters are the printed ones within the box
    pm = PoincareMap(MODEL, out["pattern"], out["params"])
    z = pm.vector(out["state"])
    assert np.max(np.abs(pm.image(z) - z)) <= 1e-10
    assert out["mean_vertical_grf"] == pytest.approx(1.0, abs=1e-5)
    mu = np.array([complex(*m) for m in out["multipliers"]])
    assert np.min(np.abs(mu - 1.0)) < 1e-5
    printed = Q7_HEADED_ROWS[name][3]
    for k, v in printed.items():
        assert abs(out["params"][k] - v) <= 0.005 + 1e-12, k
    assert out["params"]["m_head"] == pytest.approx(printed["m_head"], abs=1e-12)


def test_headed_horse_gait_conserves_energy(horse_gaits):
    g = horse_gaits["horse-walk"]
    tight = PoincareMap(MODEL, g.pattern, g.params, rtol=1e-12, atol=1e-12)
    tr = tight.trajectory(g.z, dt_out=0.002)
    assert tr.outcome.ok and len(tr.events) >= 5
    e = np.array([h.energy(tr.y[i], tr.z[i], tight.p) for i in range(tr.t.size)])
    assert np.max(np.abs(e - e[0])) <= 1e-9


def test_printed_headed_rows_are_not_periodic():
    """Why the gaits were reached by a path (named module doc): from the printed
    rows the map returns far from the start, or breaks the footfall sequence."""
    for name, (pattern, state, pos, params) in Q7_HEADED_ROWS.items():
        pm = PoincareMap(MODEL, pattern, params)
        guess = {**state, **{f"pos_{leg}": x for leg, x in zip(q.LEG_NAMES, pos)},
                 "timer_LH": HORSE_GAITS[name].state.get("timer_LH", 0.0)}
        r = pm(pm.vector({k: guess[k] for k in pm.keys}))
        assert not r.outcome.ok or np.max(np.abs(r.z - pm.vector(
            {k: guess[k] for k in pm.keys}))) > 0.02, name


def test_neck_phase_of_a_known_signal():
    """The lag is the Fourier phase difference: −sin against sin is 180°, a
    quarter-period delay is −90°."""
    from gaitatlas.models.quadruped_headed.horse import _coefficient

    ph = np.arange(1000) / 1000
    a = np.sin(4 * np.pi * ph)
    lag = np.angle(_coefficient(-a, ph, 2) / _coefficient(a, ph, 2), deg=True)
    assert abs(lag) == pytest.approx(180.0, abs=1e-9)
    b = np.sin(4 * np.pi * (ph - 0.125))
    assert np.angle(_coefficient(b, ph, 2) / _coefficient(a, ph, 2), deg=True) == \
        pytest.approx(-90.0, abs=1e-9)


def test_head_and_trunk_over_the_stride(horse_gaits, horse_cli):
    """The neck swings most at the walk, least at the trot; the neck works against
    the trunk's pitch (out of phase), so the head pitches less than the neck
    moves at walk and tölt. Numbers are regression pins (docs/quadruped.md)."""
    from gaitatlas.models.quadruped_headed.horse import head_trunk_motion

    m = {n: head_trunk_motion(g) for n, g in horse_gaits.items()}
    walk, tolt, trot = m["horse-walk"], m["horse-tolt"], m["horse-trot"]
    assert walk.neck_range > tolt.neck_range > trot.neck_range
    for mo in m.values():
        assert abs(mo.neck_lag_deg) > 150 and mo.correlation < -0.9
    assert walk.head_pitch_range < walk.neck_range and tolt.head_pitch_range < tolt.neck_range
    # regression pins (measured from this code)
    assert walk.neck_range == pytest.approx(0.1243, abs=2e-3)
    assert tolt.neck_range == pytest.approx(0.0899, abs=2e-3)
    assert trot.neck_range == pytest.approx(0.0395, abs=2e-3)
    # the ranges agree with the find command's state_ranges (an independent sampling)
    # and the mean neck angle is the rest angle minus the static sag
    for name, mo in m.items():
        lo, hi = horse_cli[name]["state_ranges"]["theta"]
        assert mo.neck_range == pytest.approx(hi - lo, abs=1e-4), name
        g = horse_gaits[name]
        p = g.params
        sag = p["m_head"] * p["l_head"] * np.cos(np.mean(mo.head_pitch)) / p["k_head"]
        assert np.mean(mo.theta) == pytest.approx(p["theta_rest"] - sag, abs=0.01), name


# --- the paths to the headed gaits (models.quadruped_headed.paths) --------------------

def _headless(name):
    from gaitatlas.gaits.nearest import NearestOptions, find_nearest
    from gaitatlas.models.quadruped_aoa.named import HORSE_GAITS as AOA

    g = AOA[name]
    pm = PoincareMap("quadruped_aoa", g.pattern, g.params)
    gait, _ = find_nearest("quadruped_aoa", g.pattern, g.guess(pm.keys), g.params,
                           NearestOptions(free_params=g.free_params,
                                          unknown_states=g.unknown_states))
    assert gait.solution.converged
    return gait


def test_headed_tolt_by_continuation_in_head_mass():
    """From the headless tölt, the head's mass (with its inertia and neck stiffness)
    scaled from 0 to its printed value and the trunk's parameters moved to the
    headed row's, φ̇ held: it reaches the printed parameters, on the named gait."""
    from gaitatlas.models.quadruped_headed.paths import head_mass_path

    g = _headless("horse-tolt")
    target = Q7_HEADED_ROWS["horse-tolt"][3]
    res = head_mass_path(g.pattern, g.state, g.params, target, hold="phid")
    assert res.reached and res.s == 1.0
    for k, v in target.items():
        assert res.params[k] == pytest.approx(v, abs=1e-12), k
    pm = PoincareMap(MODEL, g.pattern, res.params)
    assert np.max(np.abs(pm.image(res.z) - res.z)) <= 1e-9
    named = HORSE_GAITS["horse-tolt"].state
    assert all(abs(res.state[k] - named[k]) <= 6e-5 for k in named)
    # the head's mass grew along the path from (nearly) zero
    assert res.points[0][0] < 0.01 and len(res.points) > 5


def test_headed_walk_head_mass_path_folds_back_at_once():
    """The same continuation from the headless walk turns back before s = 0.01,
    whichever coordinate is held (docs/quadruped.md: the neck near resonance with
    the step)."""
    from gaitatlas.models.quadruped_headed.paths import head_mass_path

    g = _headless("horse-walk")
    for hold in ("energy", "xd", "phid"):
        res = head_mass_path(g.pattern, g.state, g.params, Q7_HEADED_ROWS["horse-walk"][3],
                             hold=hold)
        assert not res.reached and max(s for s, _ in res.points) < 0.01, hold


#: the walk found by least squares from the printed row with the parameters within
#: ±0.01 (``least_squares_gait(..., box=0.01, trials=16, seed=7)``, 12th start; six
#: decimals), the start of the parameter continuation to the printed parameters
WALK_LS = ({"xd": 0.424612, "y": 0.954994, "yd": -0.042949, "phi": -0.030625,
            "phid": 0.198143, "theta": 0.341321, "thetad": -0.34203, "pos_LH": -0.610686,
            "pos_LF": 0.628487},
           {"l_a": 0.94974, "j": 0.250892, "k_F": 15.500435, "k_H": 14.259314,
            "alpha_LH": 0.325991, "alpha_RH": 0.325991, "alpha_LF": 0.330817,
            "alpha_RF": 0.330817, "d_COM": 0.519557, "t_swing": 0.55, "m_head": 0.128556,
            "j_head": 0.075083, "l_head": 0.68891, "k_head": 1.299747, "theta_rest": 0.381937})


def test_headed_walk_by_continuation_in_the_parameters():
    from gaitatlas.gaits.periodic import find_periodic
    from gaitatlas.models.quadruped_headed.paths import parameter_path

    state, params = WALK_LS
    pattern = Q7_HEADED_ROWS["horse-walk"][0]
    start = find_periodic(PoincareMap(MODEL, pattern, params), state, fix="xd", tol=1e-11)
    assert start.converged
    z0 = dict(zip(PoincareMap(MODEL, pattern, params).keys, start.z))
    res = parameter_path(pattern, z0, params, Q7_HEADED_ROWS["horse-walk"][3], hold="xd")
    assert res.reached
    named = HORSE_GAITS["horse-walk"].state
    assert all(abs(res.state[k] - named[k]) <= 6e-5 for k in named), res.state


def test_headed_trot_by_least_squares_from_the_printed_row():
    from gaitatlas.models.quadruped_headed.paths import least_squares_gait

    pattern, state, pos, params = Q7_HEADED_ROWS["horse-trot"]
    res = least_squares_gait(pattern, {**state, "timer_LH": 0.05}, params, box=0.005)
    assert res is not None
    assert all(abs(res.params[k] - v) <= 0.005 + 1e-12 for k, v in params.items())
    # independent: the result is a periodic gait of the model at parameters
    # inside the box
    assert res.reached
    pm = PoincareMap("quadruped_headed", pattern, res.params)
    assert float(np.max(np.abs(pm.image(res.z) - res.z))) <= 1e-9
    # regression pin: with the parameters free in the box the periodic gaits
    # form a manifold, and which of its points the trust region reaches
    # depends on rounding: 4e-5 from the named gait with the engine before
    # session 10, 2.6e-3 since its RK step's stages are one loop (maps moved
    # by ~1e-14); both well inside the box's reach
    named = HORSE_GAITS["horse-trot"].state
    assert all(abs(res.state[k] - named[k]) <= 5e-3 for k in named), res.state


def test_horse_gaits_example_prints_the_numbers_and_draws_the_figures(tmp_path, capsys):
    """examples/horse_gaits.py (the numbers and figures of docs/quadruped.md)."""
    mod = load_script("examples/horse_gaits.py", "horse_gaits")
    mod.main(["--out", str(tmp_path)])
    text = capsys.readouterr().out
    assert text.count("residual") == 6 and text.count("neck range") == 3
    for name in ("horse-head-trunk.png", "horse-headed-walk-footfall.png",
                 "horse-headed-tolt-footfall.png", "horse-headed-trot-footfall.png",
                 "horse-headed-walk-frames.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name
