"""Model ``quadruped_pairs`` (docs/models.md §6, S1–S6) against independent checks:
a symbolic derivation of the trunk and swing equations, the biped's engine at
J = inf (the same motion with the feet shifted by ±l_b), energy conservation,
the J-independence of pronking, the full-compression ends of the in-place
families, the biped's hopping-in-place branch points and the solve_ivp oracle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_bad_result

from gaitatlas.gaits import Gait, PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.hybrid.simulate import simulate
from gaitatlas.models import get_model

MODEL = "quadruped_pairs"
SECTION = "gaitatlas.models.quadruped_pairs.section"


def _mod():
    return get_model(MODEL).module


def _pair_state(x=0.0, y=1.3, phi=0.0, aH=0.0, aF=0.0, xd=0.0, yd=0.0, phid=0.0, aHd=0.0, aFd=0.0):
    return np.array([x, y, phi, aH, aF, xd, yd, phid, aHd, aFd], float)


def _pair_disc(phase_H, phase_F, foot_H=0.0, foot_F=0.0):
    z = np.zeros(_mod().N_DISC)
    z[0], z[1], z[2], z[3] = phase_H, phase_F, foot_H, foot_F
    return z


# --- S2, S3: the equations against a symbolic derivation -----------------------

@pytest.fixture(scope="module")
def symbolic():
    """Lagrange's equations of (a) the trunk with both leg springs in stance
    and (b) a foot of mass m at rest length from an accelerating joint, with
    the hip spring k = m ω² on the relative angle and a damper c = 2 ζ ω m;
    divided by m, so m drops out (the m → 0 limit of S3 is exact)."""
    sp = pytest.importorskip("sympy")
    t = sp.symbols("t")
    k, J, lb, w, zeta, m = sp.symbols("k J l_b omega zeta m", positive=True)
    X, Y, Phi, Psi = (sp.Function(n)(t) for n in ("X", "Y", "Phi", "Psi"))
    sH, sF = sp.symbols("s_H s_F")
    d2 = {f: sp.Symbol(f"{f.func.__name__}dd") for f in (X, Y, Phi, Psi)}
    d1 = {f: sp.Symbol(f"{f.func.__name__}d") for f in (X, Y, Phi, Psi)}
    d0 = {f: sp.Symbol(f"{f.func.__name__}0") for f in (X, Y, Phi, Psi)}

    def plain(e):
        for f in (X, Y, Phi, Psi):
            e = e.subs(sp.Derivative(f, (t, 2)), d2[f]).subs(sp.Derivative(f, t), d1[f])
        return e.subs({f: d0[f] for f in (X, Y, Phi, Psi)})

    def joint(sign):
        return X + sign * lb * sp.cos(Phi), Y + sign * lb * sp.sin(Phi)

    # (a) trunk, both legs in stance (feet at s_H, s_F on the ground)
    V = Y
    for sign, s in ((-1, sH), (1, sF)):
        xj, yj = joint(sign)
        l = sp.sqrt((s - xj) ** 2 + yj ** 2)
        V += k * (1 - l) ** 2 / 2
    L = (sp.diff(X, t) ** 2 + sp.diff(Y, t) ** 2) / 2 + J * sp.diff(Phi, t) ** 2 / 2 - V
    eqs = [plain(sp.diff(sp.diff(L, sp.diff(q, t)), t) - sp.diff(L, q)) for q in (X, Y, Phi)]
    sol = sp.solve(eqs, [d2[X], d2[Y], d2[Phi]], dict=True)[0]
    trunk = sp.lambdify([d0[X], d0[Y], d0[Phi], sH, sF, k, J, lb],
                        [sol[d2[X]], sol[d2[Y]], sol[d2[Phi]]], "numpy")
    # (b) swing foot of the fore (+1) or hind (−1) joint
    swing = {}
    for sign in (-1, 1):
        xj, yj = joint(sign)
        xf, yf = xj + sp.sin(Psi), yj - sp.cos(Psi)
        alpha = Psi - Phi
        Lf = m * (sp.diff(xf, t) ** 2 + sp.diff(yf, t) ** 2) / 2 - m * yf - m * w ** 2 * alpha ** 2 / 2
        damping = -2 * zeta * w * m * sp.diff(alpha, t)
        eq = plain(sp.diff(sp.diff(Lf, sp.diff(Psi, t)), t) - sp.diff(Lf, Psi) - damping)
        psidd = sp.simplify(sp.solve(eq, d2[Psi])[0])
        assert m not in psidd.free_symbols
        swing[sign] = sp.lambdify([d2[X], d2[Y], d2[Phi], d1[Phi], d0[Phi], d0[Psi], d1[Psi], lb, w, zeta],
                                  psidd, "numpy")
    return trunk, swing


def test_stance_equations_are_lagranges(symbolic):
    """S2: ẍ, ÿ and φ̈ = τ/J with both pairs in stance are the Euler–Lagrange
    equations of the trunk with the two leg springs attached at ∓l_b."""
    trunk, _ = symbolic
    mod = _mod()
    rng = np.random.default_rng(3)
    for _ in range(20):
        J, lb, k = rng.uniform(0.3, 3.0), rng.uniform(0.2, 1.0), rng.uniform(5, 40)
        y = _pair_state(x=rng.uniform(-0.2, 0.2), y=rng.uniform(0.7, 0.95), phi=rng.uniform(-0.3, 0.3),
                        xd=rng.normal(), yd=rng.normal(), phid=rng.normal())
        sH, sF = y[0] - lb + rng.uniform(-0.3, 0.3), y[0] + lb + rng.uniform(-0.3, 0.3)
        p = get_model(MODEL).spec.params({"J": J, "l_b": lb, "k_leg": k})
        d = np.zeros(10)
        mod.rhs(0.0, y, _pair_disc(2, 2, sH, sF), p, d)
        want = trunk(y[0], y[1], y[2], sH, sF, k, J, lb)
        np.testing.assert_allclose(d[5:8], want, rtol=1e-12, atol=1e-12)


def test_swing_equation_is_the_derived_pendulum(symbolic):
    """S3: α̈ of a swing leg is the m → 0 pendulum hanging from its
    accelerating joint (derived symbolically; the l_b terms included), with
    the other pair in stance so that the trunk accelerates and pitches."""
    _, swing = symbolic
    mod = _mod()
    rng = np.random.default_rng(5)
    for _ in range(30):
        J, lb = rng.uniform(0.3, 3.0), rng.uniform(0.2, 1.0)
        w, zeta = rng.uniform(0.5, 4.0), rng.uniform(-0.3, 0.3)
        p = get_model(MODEL).spec.params({"J": J, "l_b": lb, "omega_swing": w, "zeta_swing": zeta})
        y = _pair_state(y=rng.uniform(0.8, 0.95), phi=rng.uniform(-0.4, 0.4), aH=rng.uniform(-1, 1),
                        aF=rng.uniform(-1, 1), xd=rng.normal(), yd=rng.normal(), phid=rng.normal(),
                        aHd=rng.normal(), aFd=rng.normal())
        for swinging in (0, 1):
            stance = 1 - swinging
            feet = [0.0, 0.0]
            feet[stance] = y[0] + (2 * stance - 1) * lb + rng.uniform(-0.3, 0.3)
            phases = [2, 2]
            phases[swinging] = 1
            d = np.zeros(10)
            mod.rhs(0.0, y, _pair_disc(phases[0], phases[1], *feet), p, d)
            sign = 2 * swinging - 1
            psi = y[3 + swinging] + y[2]
            psid = y[8 + swinging] + y[7]
            psidd = swing[sign](d[5], d[6], d[7], y[7], y[2], psi, psid, lb, w, zeta)
            assert d[8 + swinging] == pytest.approx(psidd - d[7], abs=1e-11)
        # in flight (the trunk in free fall, turning at φ̇): both pairs
        d = np.zeros(10)
        mod.rhs(0.0, y, _pair_disc(1, 0), p, d)
        assert d[5] == 0.0 and d[6] == -1.0 and d[7] == 0.0
        for i, sign in ((0, -1), (1, 1)):
            psidd = swing[sign](0.0, -1.0, 0.0, y[7], y[2], y[3 + i] + y[2], y[8 + i] + y[7], lb, w, zeta)
            assert d[8 + i] == pytest.approx(psidd, abs=1e-11)


def test_at_J_inf_the_swing_and_stance_equations_are_the_bipeds():
    """At J = inf (φ ≡ 0) the rhs is the biped's (B1–B3) with the feet shifted
    by ∓l_b: fore pair ↔ left leg, hind pair ↔ right leg."""
    pairs, biped = _mod(), get_model("biped").module
    rng = np.random.default_rng(7)
    lb = 0.5
    p = get_model(MODEL).spec.params({"J": math.inf, "l_b": lb})
    pb = get_model("biped").spec.params()
    for _ in range(30):
        x, yy, xd, yd = rng.uniform(-0.3, 0.3), rng.uniform(0.75, 0.98), rng.normal(), rng.normal()
        aH, aF, aHd, aFd = rng.uniform(-1, 1, 4)
        sH, sF = x + rng.uniform(-0.3, 0.3), x + rng.uniform(-0.3, 0.3)
        for ph in ((1, 1), (2, 1), (1, 2), (2, 2)):
            d = np.zeros(10)
            pairs.rhs(0.0, _pair_state(x, yy, 0.0, aH, aF, xd, yd, 0.0, aHd, aFd),
                      _pair_disc(ph[0], ph[1], sH - lb, sF + lb), p, d)
            db = np.zeros(8)
            zb = np.zeros(biped.N_DISC)
            zb[0], zb[1], zb[2], zb[3] = ph[1], ph[0], sF, sH
            biped.rhs(0.0, np.array([x, yy, xd, yd, aF, aH, aFd, aHd]), zb, pb, db)
            # x, y, ẋ, ẏ, α_F, α_H, α̇_F, α̇_H ; φ̇ = φ̈ = 0 exactly
            np.testing.assert_allclose(d[[0, 1, 5, 6, 4, 3, 9, 8]], db, rtol=1e-13, atol=1e-13)
            assert d[2] == 0.0 and d[7] == 0.0


# --- the J = inf motion is the biped's ------------------------------------------

@pytest.mark.parametrize("lb", [0.5, 1.0])
def test_at_J_inf_the_motion_is_the_bipeds_with_shifted_feet(lb):
    """From corresponding states the pairs model at J = inf and the biped's
    engine run through the same events at the same times in the same states:
    COM, leg angles and rates equal (fore ↔ l, hind ↔ r), φ ≡ 0, and every
    foot shifted by the joint's offset (foot_F = foot_l + l_b, foot_H =
    foot_r − l_b)."""
    p = {"J": math.inf, "l_b": lb}
    start = [(1.4, 0.6, -0.3, 0.25, 1.5, -0.8), (1.2, 0.2, 0.1, -0.1, -0.4, 0.9), (1.6, -0.4, 0.3, 0.3, 0.0, 0.0)]
    for y0, xd, aH, aF, aHd, aFd in start:
        pr = simulate(MODEL, _pair_state(0.0, y0, 0.0, aH, aF, xd, 0.0, 0.0, aHd, aFd), _pair_disc(1, 1), p,
                      t_max=6.0, dt_out=0.0, rtol=1e-12, atol=1e-12, section=SECTION)
        zb = np.zeros(get_model("biped").module.N_DISC)
        zb[0] = zb[1] = 1
        bi = simulate("biped", np.array([0.0, y0, xd, 0.0, aF, aH, aFd, aHd]), zb, None,
                      t_max=6.0, dt_out=0.0, rtol=1e-12, atol=1e-12)
        def biped_name(e):
            return e.name.replace("_F", "_l").replace("_H", "_r")

        # simultaneous events (a group) fire in index order, which differs: sort groups by name
        pairs_events = sorted(pr.events, key=lambda e: (round(e.t, 7), biped_name(e)))
        biped_events = sorted(bi.events, key=lambda e: (round(e.t, 7), e.name))
        names = [biped_name(e) for e in pairs_events]
        assert names == [e.name for e in biped_events] and len(names) >= 4, names
        err = max(abs(a.t - b.t) for a, b in zip(pairs_events, biped_events))
        # the state after each group of simultaneous events
        after_pairs = {round(e.t, 7): e for e in pr.events}
        after_biped = {round(e.t, 7): e for e in bi.events}
        assert list(after_pairs) == list(after_biped)
        for t, a in after_pairs.items():
            b = after_biped[t]
            err = max(err, np.max(np.abs(a.y[[0, 1, 5, 6, 4, 3, 9, 8]] - b.y)))
            assert a.y[2] == 0.0 and a.y[7] == 0.0
            za, zb = a.z, b.z
            for i_pair, i_bip, shift in ((1, 0, lb), (0, 1, -lb)):   # F ↔ l, H ↔ r
                assert za[i_pair] == zb[i_bip]
                if za[i_pair] == 2:
                    err = max(err, abs(za[2 + i_pair] - (zb[2 + i_bip] + shift)))
        assert err < 1e-10, err
        np.testing.assert_allclose(pr.y[-1][[0, 1, 5, 6, 4, 3, 9, 8]], bi.y[-1], atol=1e-9)


# --- energy, pronking and J -------------------------------------------------------

@pytest.mark.parametrize("J", [0.3, 1.0, 2.0])
def test_energy_is_conserved_at_finite_J(J):
    """S4's energy (with ½ J φ̇²) is constant to 1e-10 over a pitching bound
    (hind and fore stances; uncontrolled, it pitches over and falls later)."""
    mod = _mod()
    p = get_model(MODEL).spec.params({"J": J})
    tr = simulate(MODEL, _pair_state(0.0, 1.3, 0.05, 0.2, -0.1, 0.8, 0.0, 0.3, -0.5, 0.4), _pair_disc(1, 1), p,
                  t_max=4.0, dt_out=0.002, rtol=1e-12, atol=1e-12, section=SECTION)
    names = [e.name for e in tr.events]
    assert {"touchdown_H", "touchdown_F", "liftoff_H", "liftoff_F"} <= set(names)
    e = [mod.energy(tr.y[i], tr.z[i], p) for i in range(tr.t.size)]
    assert np.ptp(e) < 1e-10
    assert np.ptp(tr.state("phi")) > 0.01     # the trunk pitches


def test_pronking_ignores_J():
    """With the pairs identical (φ = φ̇ = 0, α_H = α_F) the leg torques cancel:
    the map is the same at every J, and φ stays 0."""
    ref = PoincareMap(MODEL, "pronking", {"J": math.inf}, rtol=1e-12, atol=1e-12)
    z_inf = ref.vector({"xd": 0.4, "y": 1.5, "alpha_H": 0.12, "alpha_F": 0.12, "alphad_H": -0.3, "alphad_F": -0.3})
    out_inf = ref.image(z_inf)
    for J in (0.1, 0.7, 5.0):
        pm = PoincareMap(MODEL, "pronking", {"J": J}, rtol=1e-12, atol=1e-12)
        z = pm.vector({**ref.as_dict(z_inf), "phi": 0.0, "phid": 0.0})
        out = pm.as_dict(pm.image(z))
        assert abs(out["phi"]) < 1e-12 and abs(out["phid"]) < 1e-12
        np.testing.assert_allclose([out[k] for k in ref.keys], out_inf, atol=1e-10)


def test_section_coordinates_follow_J():
    assert PoincareMap(MODEL, "pronking").keys == ("xd", "y", "alpha_H", "alphad_H", "alpha_F", "alphad_F")
    finite = PoincareMap(MODEL, "bounding", {"J": 1.5})
    assert finite.keys == ("xd", "y", "phi", "phid", "alpha_H", "alphad_H", "alpha_F", "alphad_F")
    assert finite.energy(finite.vector({"y": 1.3, "phid": 0.2})) == pytest.approx(1.3 + 0.5 * 1.5 * 0.04)
    finite.with_params({"J": 0.5})
    with pytest.raises(ParameterError, match="change"):
        finite.with_params({"J": math.inf})


def test_parameter_ranges():
    spec = get_model(MODEL).spec
    assert spec.params({"J": "inf"})[2] == math.inf
    for bad, text in (({"J": 0}, r"J=0 is outside its allowed range \(0, inf\]"),
                      ({"J": -1}, r"\(0, inf\]"), ({"l_b": 0}, r"l_b=0 is outside .*\(0, 1\]"),
                      ({"l_b": 1.5}, r"\(0, 1\]"), ({"k_leg": math.inf}, r"k_leg=inf is outside"),
                      ({"J": math.nan}, "outside"), ({"m": 1}, "unknown parameter")):
        with pytest.raises(ParameterError, match=text):
            spec.params(bad)
    assert spec.params({"l_b": 1.0})[3] == 1.0


def test_bad_parameters_on_the_command_line_are_one_line():
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    ok = CliRunner().invoke(app, ["find", MODEL, "--pattern", "pronking", "--guess", "y=1.5",
                                  "--param", "J=inf", "--json"])
    assert ok.exit_code == 0, ok.output
    for param in ("J=0", "l_b=2", "J=nan", "foo=1"):
        res = CliRunner().invoke(app, ["find", MODEL, "--pattern", "pronking", "--guess", "y=1.5",
                                       "--param", param])
        assert_bad_result(res)



@pytest.mark.parametrize("param,text", [("J=0", "J=0 is outside"), ("J=-1", "J=-1 is outside"),
                                        ("l_b=0", "l_b=0 is outside"), ("l_b=1.5", "l_b=1.5 is outside"),
                                        ("foo=1", "unknown parameter")])
def test_bad_parameters_of_explore_and_study_are_one_line_and_write_nothing(tmp_path, param, text):
    """Issue 14's bad input (J <= 0, l_b outside (0, 1], an unknown key) to
    the atlas and study commands: one ``error:`` line naming it, exit 2, no
    atlas file or study directory left behind."""
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    out = tmp_path / "pairs.sqlite"
    for argv, target in ((["explore", MODEL, "--param", param, "--out", str(out), "-q"], out),
                         (["study", MODEL, "--param", "J", "--values", "inf,2", "--fixed", param,
                           "--out", str(tmp_path / "s")], tmp_path / "s")):
        if argv[0] == "study" and param.startswith("J="):
            argv = ["study", MODEL, "--param", "J", "--values", f"2,{param[2:]}", "--out", str(target)]
        res = CliRunner().invoke(app, argv)
        lines = res.output.strip().splitlines()
        assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error:"), (argv, res.output)
        assert "Traceback" not in res.output and not target.exists(), argv
        if argv[0] == "explore":
            assert text in lines[0], lines

# --- the in-place families (S6) ------------------------------------------------------

def test_in_place_families_end_at_full_compression():
    """Pronking in place ends where both pairs are fully compressed, apex
    height ½·2k = 20; bounding in place where one pair is, ½ k = 10 (at the
    apex E = y0). The engine's full compression is l = 1e-6, i.e. the spring
    energy ½ k (1 − 1e-6)² per pair."""
    from gaitatlas.gaits.scan import find_in_place_end

    for pattern, n in (("pronking", 2), ("bounding", 1)):
        end, reason = find_in_place_end(PoincareMap(MODEL, pattern), key="y", start=1.02, direction=1)
        assert "compressed" in reason
        assert end == pytest.approx(n * 0.5 * 20 * (1 - 1e-6) ** 2, abs=1e-6), (pattern, end)


def test_in_place_gaits_are_periodic_and_named():
    for pattern, cls, legs in (("pronking", "pronking in place", 2), ("bounding", "bounding in place", 1)):
        pm = PoincareMap(MODEL, pattern)
        z = pm.vector({"y": 1.5})
        np.testing.assert_allclose(pm.image(z), z, atol=1e-9)
        g = Gait(MODEL, pm.params, pattern, z)
        m = g.metrics()
        assert m.energy == pytest.approx(1.5, abs=1e-12)
        assert m.mean_vertical_grf == pytest.approx(1.0, abs=1e-6)
        # flights of 2 sqrt(2 (y0 − 1)) each: one per stride pronking, two bounding
        stance = [f.duration(m.stride_time) for f in m.footfalls]
        flights = 2 * math.sqrt(2 * 0.5) * (3 - legs)
        assert m.stride_time == pytest.approx(flights + sum(stance) / (2 if legs == 2 else 1), abs=1e-9)
        assert get_model(MODEL).classify(pattern, m, pm.as_dict(z)) == cls
        # rank 4 of 6: each pair's (α, α̇) at the apex acts through its touch-down only
        # (bounding's monodromy needs the tighter integration to show it: at
        # rtol 1e-10 and step 1e-6 its zeros come out near 3e-5)
        g.__dict__["pmap"] = PoincareMap(MODEL, pattern, rtol=1e-12, atol=1e-12)
        fl = g.floquet(1e-5)
        sv = np.linalg.svd(fl.monodromy, compute_uv=False)
        assert sv[3] > 0.1 and sv[4] < 1e-7
        assert sorted(mu.why.split(":")[0] for mu in fl.trivial) == [
            "family direction of a conservative system (energy is conserved)",
            "massless swing leg (fore pair)", "massless swing leg (hind pair)"]


def test_the_held_pair_makes_bounding_in_place_an_orbit_of_its_own():
    """With vertical legs both feet are at the same height: pronking lands both
    pairs together; bounding holds the second pair until the first has landed
    (it passes the ground unarmed, S4/B6 with the passing rule) and the first
    after its lift-off until the second has landed; ``bounding-fore-first``
    the other way round. The event sequences, and that both are periodic."""
    seqs = {
        "pronking": ["touchdown_H", "touchdown_F", "liftoff_H", "liftoff_F", "apex"],
        "bounding": ["touchdown_H", "liftoff_H", "arm_F", "apex", "touchdown_F", "liftoff_F", "arm_H", "apex"],
        "bounding-fore-first": ["touchdown_F", "liftoff_F", "arm_H", "apex", "touchdown_H", "liftoff_H",
                                "arm_F", "apex"],
    }
    for pattern, want in seqs.items():
        pm = PoincareMap(MODEL, pattern)
        z = pm.vector({"y": 1.4})
        tr = pm.trajectory(z, 0.0)
        assert [e.name for e in tr.events] == want, pattern
        np.testing.assert_allclose(pm.image(z), z, atol=1e-9)
        # flights of 2 sqrt(2 · 0.4) and stances of a vertical spring (k = 20 per pair,
        # 40 for both pairs pronking) landing at speed sqrt(0.8)
        n = 2 if pattern == "pronking" else 1
        w, u = math.sqrt(20.0 * n), 1 / (20.0 * n)
        v = math.sqrt(0.8)
        stance = (math.pi + 2 * math.asin(u / math.hypot(u, v / w))) / w
        flights = 1 if pattern == "pronking" else 2
        assert pm(z).time == pytest.approx(flights * (2 * v + stance), abs=1e-9)


@pytest.fixture(scope="module")
def pronking_scan():
    from gaitatlas.gaits import scan_in_place

    return scan_in_place(MODEL, "pronking", points=200)


def test_pronking_in_place_pitchforks_are_the_bipeds_hopping_branch_points(pronking_scan):
    """S6: the pitchforks at apex height y0 ≈ 1.71 (the pairs swing against
    each other) and y0 ≈ 1.61 (pronking forward) are the biped's hopping-in-
    place branch points at E = 1 + ẏ0²/2 (J = inf: the same motion; at the
    apex E = y0)."""
    from gaitatlas.gaits import scan_in_place

    scan = pronking_scan
    assert scan.key == "y" and scan.end_yd0 == pytest.approx(20.0, abs=1e-4)
    plus = {round(c.yd0, 3): c for c in scan.crossings if c.multiplier == 1}
    biped = scan_in_place("biped", "asymmetric-double-stance", points=200)
    energies = [1 + 0.5 * c.yd0 ** 2 for c in biped.crossings if c.multiplier == 1]
    split = min((c for c in plus.values()), key=lambda c: abs(c.yd0 - 1.71))
    forward = min((c for c in plus.values()), key=lambda c: abs(c.yd0 - 1.61))
    assert split.yd0 == pytest.approx(1.704, abs=1e-3) and forward.yd0 == pytest.approx(1.614, abs=1e-3)
    for c in (split, forward):
        assert min(abs(e - c.yd0) for e in energies) < 1e-5
    v = split.eigenvector
    assert abs(v["xd"]) < 1e-6 and v["alpha_H"] == pytest.approx(-v["alpha_F"], abs=1e-6)
    assert abs(v["alpha_H"]) > 0.5
    v = forward.eigenvector
    assert abs(v["xd"]) > 0.5 and v["alpha_H"] == pytest.approx(v["alpha_F"], abs=1e-6)
    # and the biped's first forward-hopping point, E = 1 + π²/40 (a flight of half a swing period)
    assert min(abs(c.yd0 - (1 + math.pi ** 2 / 40)) for c in plus.values()) < 1e-5


def test_bounding_in_place_branch_points_are_the_bipeds_running_in_place_ones():
    """J = inf: bounding in place (hind, flight, fore, flight) is the biped's
    running in place with the legs' roles alternating, one bound two half
    strides of running. So the bound's full-stride map has a multiplier +1
    wherever running's half-stride map has +1 or −1 (μ² = 1), at E = y0 =
    1 + ẏ0²/2: the same crossings below E = 3.5."""
    from gaitatlas.gaits import scan_in_place

    bound = scan_in_place(MODEL, "bounding", points=200)
    assert bound.end_yd0 == pytest.approx(10.0, abs=1e-4) and "compressed" in bound.end_reason
    run = scan_in_place("biped", "symmetric-single-stance", points=200)
    want = [1 + 0.5 * c.yd0 ** 2 for c in run.crossings if 1 + 0.5 * c.yd0 ** 2 < 3.5]
    got = [c.yd0 for c in bound.crossings if c.multiplier == 1 and c.yd0 < 3.5]
    assert len(want) >= 10 and len(got) == len(want), (got, want)
    np.testing.assert_allclose(got, want, atol=1e-5)


# --- the engine against the solve_ivp oracle --------------------------------------

@pytest.mark.parametrize("pattern,params,state", [
    ("pronking", {}, {"xd": 0.3, "y": 1.5, "alpha_H": 0.05, "alphad_H": -0.1, "alpha_F": 0.08,
                      "alphad_F": 0.1}),
    ("bounding", {}, {"xd": 0.1, "y": 1.35, "alpha_H": 0.03, "alphad_H": -0.05, "alpha_F": -0.02,
                      "alphad_F": 0.04}),
    ("bounding", {"J": 1.2}, {"xd": 0.1, "y": 1.4, "phi": 0.01, "phid": -0.02, "alpha_H": 0.03,
                              "alphad_H": -0.05, "alpha_F": -0.02, "alphad_F": 0.04}),
    ("pronking", {"J": 0.5, "zeta_swing": 0.2}, {"xd": 0.2, "y": 1.6, "phi": -0.01, "phid": 0.03,
                                                 "alpha_H": 0.05, "alpha_F": 0.0}),
])
def test_stride_map_agrees_with_the_scipy_oracle(pattern, params, state):
    pm = PoincareMap(MODEL, pattern, params)
    z = pm.vector(state)
    for stride in range(3):          # a few strides, each from the engine's image
        r = pm(z)
        z_ref, t_ref, status, scode, log = reference_poincare_map(pm, z)
        if not r.outcome.ok:
            # an unstable orbit's neighbour falls (the pitching bound at once):
            # the oracle falls too, at the same time
            assert z_ref is None and status == r.outcome.status and t_ref == pytest.approx(r.time, abs=1e-8)
            assert stride > 0 or "J" in params, r.outcome.reason
            break
        assert z_ref is not None, (status, scode)
        np.testing.assert_allclose(r.z, z_ref, atol=1e-8)
        assert r.time == pytest.approx(t_ref, abs=1e-8)
        assert pm.energy(r.z) == pytest.approx(pm.energy(z), abs=1e-8)
        names = [pm.spec.event_names[k] for _, k in log]
        assert names.count("touchdown_H") >= 1 and names.count("touchdown_F") >= 1
        z = r.z


# --- the atlas (S6 names) ----------------------------------------------------------

def test_a_small_atlas_has_the_models_names(pairs_atlas_path):
    """The explorer grows the J = inf atlas from pronking and bounding in place
    (the scan runs along the apex height y, the family's key) and names every
    gait class of the model's default atlas (docs/models.md §6 Decision 6):
    below E 1.72 and |speed| 0.3 (conftest.PAIRS_ATLAS_OPTIONS, a few CPU
    seconds; the default atlas, E <= 3, holds the same names) it holds
    pronking in place with its pitchforks at 1.247, 1.614 (pronking forward
    and backward) and 1.704 (pronking in place with extended and with
    gathered suspension, from which the bounds with gathered and with
    extended suspension leave, forward and backward), and bounding in place
    with its bounds with two suspensions."""
    from gaitatlas.atlas.store import Atlas

    with Atlas.open(pairs_atlas_path) as atlas:
        branches = atlas.branches()
        bifs = atlas.bifurcations()
        classes = set(atlas.summary()["gait_classes"])
    names = [b["name"] for b in branches]
    assert names[:2] == ["pronking in place (pronking)", "bounding in place (bounding)"]
    for name in ("pronking, forward, 1 swing osc.", "pronking, backward, 1 swing osc.",
                 "pronking in place, with extended suspension", "pronking in place, with gathered suspension",
                 "bounding in place, with extended suspension", "bounding in place, with gathered suspension"):
        assert name in names, names
    for cls in ("bounding with gathered suspension", "bounding with extended suspension",
                "bounding with two suspensions"):
        for way in ("forward", "backward"):
            assert any(n.startswith(f"{cls}, {way}") for n in names), (cls, way, names)
    # every gait class of the model (quadruped_pairs.classes.CLASSES) is among the points' classes
    from gaitatlas.models.quadruped_pairs.classes import CLASSES

    assert classes == set(CLASSES), classes
    first = branches[0]
    # the family itself ends at full compression: y0 = 20 (both pairs), 10 (one)
    assert first["stop_reason"] == "energy limit 1.72; the family ends at y = 19.99996 (leg fully compressed)"
    assert branches[1]["stop_reason"] == ("energy limit 1.72; the family ends at y = 9.999981 "
                                          "(leg fully compressed)")
    ys = [b["state"]["y"] for b in bifs if b["kind"] == "branch_point" and b["pattern"] == "pronking"
          and abs(b["state"]["xd"]) < 1e-9 and abs(b["state"]["alpha_H"]) < 1e-9]
    for y0 in (1 + math.pi ** 2 / 40, 1.614433, 1.704193):
        assert min(abs(y - y0) for y in ys) < 1e-5, ys


# --- gaits through the J = inf correspondence, both ways ---------------------------

def _biped_touchdown_to_pairs_apex(zb, right, lb=0.5):
    """The biped gait of section state ``zb`` (asymmetric-double-stance: the
    right touch-down, the left leg in stance) followed with the pairs model at
    J = inf (the pair ``right`` plays the right leg, the other the left one;
    feet shifted by the joints' offsets) to its next flight apex: the pairs'
    apex section state of the same motion."""
    bm = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    y, d = bm.full_state(zb)                  # x, y, ẋ, ẏ, α_l, α_r, α̇_l, α̇_r
    r, l = (0, 1) if right == "H" else (1, 0)  # pair index of the right / left leg
    yp = np.zeros(10)
    yp[[0, 1, 5, 6]] = y[[0, 1, 2, 3]]
    yp[3 + r], yp[3 + l], yp[8 + r], yp[8 + l] = y[5], y[4], y[7], y[6]
    zp = _pair_disc(0, 0)
    zp[r], zp[l] = d[1], d[0]
    zp[2 + r] = d[3] + (2 * r - 1) * lb
    zp[2 + l] = d[2] + (2 * l - 1) * lb
    zp[6] = zp[7] = 1.0                       # both have landed: the next flight apex ends the run
    zp[8], zp[10], zp[11] = 1.0, 1e-6, 1.0
    tr = simulate(MODEL, yp, zp, {"J": math.inf, "l_b": lb}, t_max=20.0, dt_out=0.0, rtol=1e-12,
                  atol=1e-12, section=SECTION)
    assert tr.outcome.ok and tr.events[-1].name == "apex", tr.outcome.reason
    e = tr.y[-1]
    return {"xd": e[5], "y": e[1], "alpha_H": e[3], "alphad_H": e[8], "alpha_F": e[4], "alphad_F": e[9]}


def _pairs_apex_to_biped_touchdown(pm, z, right, lb=0.5):
    """The pairs gait (J = inf) from its apex to the touch-down of the pair
    ``right``, as the biped's asymmetric-double-stance section state."""
    y, d = pm.full_state(z)
    tr = simulate(MODEL, y, d, pm.p, t_max=20.0, dt_out=0.0, rtol=1e-12, atol=1e-12, section=SECTION,
                  stop_event=f"touchdown_{right}")
    e = tr.events[-1]
    r, l = (0, 1) if right == "H" else (1, 0)
    x, h = e.y[0], e.y[1]
    angle = {}
    for i, leg in ((r, "alpha_r"), (l, "alpha_l")):
        joint_x = x + (2 * i - 1) * lb
        angle[leg] = math.atan2(e.z[2 + i] - joint_x, h) if e.z[i] == 2 else e.y[3 + i]
    return {"xd": e.y[5], "yd": e.y[6], **angle}


@pytest.mark.parametrize("name,guess,right", [
    # pronking forward ↔ forward hopping (the branch from y0 = 1.614)
    ("pronking", {"xd": 0.3, "y": 1.6128, "alphad_H": 0.2735, "alphad_F": 0.2735}, "H"),
    # bounding with gathered suspension ↔ bipedal galloping (a point of the J = inf atlas)
    ("gathered bound", {"xd": 0.6718, "y": 1.4318, "alpha_H": 0.8773, "alphad_H": 0.2058,
                        "alpha_F": -0.8773, "alphad_F": 0.2058}, "F"),
])
def test_gaits_map_through_the_J_inf_correspondence_both_ways(name, guess, right):
    """S6: a pairs gait at J = inf, followed to a touch-down and read as a biped
    section state, is a biped gait (Newton does not move it), and that biped
    gait followed to its flight apex is the pairs gait again: both to 1e-8."""
    from gaitatlas.gaits.periodic import find_periodic

    pm = PoincareMap(MODEL, "pronking", {"J": math.inf}, rtol=1e-12, atol=1e-12)
    gait = find_periodic(pm, guess, fix="xd", tol=1e-11)
    assert gait.converged, gait.reason
    bm = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    zb = bm.vector(_pairs_apex_to_biped_touchdown(pm, gait.z, right))
    assert np.max(np.abs(bm.image(zb) - zb)) < 1e-8
    biped = find_periodic(bm, zb, fix="xd", tol=1e-11)
    assert biped.converged and np.max(np.abs(biped.z - zb)) < 1e-8
    back = pm.vector(_biped_touchdown_to_pairs_apex(biped.z, right))
    np.testing.assert_allclose(back, gait.z, atol=1e-8)
    again = find_periodic(pm, back, fix="xd", tol=1e-11)
    assert np.max(np.abs(again.z - back)) < 1e-8
    m = Gait(MODEL, pm.params, "pronking", gait.z).metrics()
    expected = "pronking" if name == "pronking" else "bounding with gathered suspension"
    assert get_model(MODEL).classify("pronking", m, pm.as_dict(gait.z)) == expected
    assert get_model("biped").classify("asymmetric-double-stance", Gait(
        "biped", bm.params, "asymmetric-double-stance", biped.z).metrics(), bm.as_dict(biped.z)) == (
        "hopping" if name == "pronking" else "bipedal galloping (leaping)")
