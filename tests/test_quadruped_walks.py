"""LH's touch-down section of ``quadruped_swing`` (docs/models.md S7
Decisions 12, 16): its maps conserve energy, a gait of the flight-apex
section is re-read there as a fixed point with the same multipliers (M10),
the model's symmetries commute with its maps (M16), and the running walk
whose flight vanishes (the end of its apex branch, S7 Decision 15) goes on
on it (the explorer's crossing into another section's patterns)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.gaits import Gait, PoincareMap
from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.models import get_model
from gaitatlas.models._spring_trunk.declare import flights
from gaitatlas.models.quadruped_swing.patterns import TOUCHDOWN_LEGS
from test_quadruped_classes import STORED

MODEL_NAME = "quadruped_swing"
MODEL = get_model(MODEL_NAME)
TOL = {"rtol": 1e-12, "atol": 1e-12}
#: the stored running walks (session-13 default atlas, flight-apex trotting / pacing
#: pattern) and the touch-down pattern that holds them: the fore leg that landed
#: just before LH stands at LH's touch-down
WALKS = {"lateral": ("running walk, lateral sequence", "touchdown-RF"),
         "diagonal": ("running walk, diagonal sequence", "touchdown-LF")}


def _stored(cls):
    return next((pattern, state) for c, pattern, state, _ in STORED if c == cls)


def _at_lh_touchdown(pm, z, target):
    """The apex map's gait at z read on ``target`` at LH's touch-down inside the map."""
    tr = pm.trajectory(z, dt_out=1e3)
    ev = next(e for e in tr.events if e.name == "touchdown_LH")
    zr = np.zeros(target.dim)
    code, _ = target.kernel.section_end(ev.y, ev.z, target.p, target.cfg, zr)
    assert code == 0
    return zr


@pytest.fixture(scope="module", params=sorted(WALKS))
def reread(request):
    """(sequence, apex map, apex gait, touch-down map, touch-down gait): the
    stored running walk refined by Newton on its apex map and re-read."""
    cls, td = WALKS[request.param]
    pattern, state = _stored(cls)
    pm = PoincareMap(MODEL_NAME, pattern, {}, **TOL)
    sol = find_periodic(pm, pm.vector(state), tol=1e-12)
    assert sol.converged
    q = PoincareMap(MODEL_NAME, td, {}, **TOL)
    return request.param, pm, sol.z, q, _at_lh_touchdown(pm, sol.z, q)


def test_the_section_state_is_lh_landing(reread):
    """An independent reading of the full state a touch-down coordinate
    vector stands for: LH's foot on the ground at rest length, the standing
    legs' feet on the ground no longer than rest length, a swing foot below
    it unarmed (B6) or held (RH, S7 Decision 16), the COM at x = 0."""
    _, _, _, q, zr = reread
    y, d = q.full_state(zr)
    spec = q.spec
    s = {n: y[i] for i, n in enumerate(spec.state_names)}
    disc = {n: d[i] for i, n in enumerate(spec.discrete_names)}
    lb = q.params["l_b"]
    assert s["x"] == 0.0 and disc["phase_LH"] == 2.0
    hip = (-lb, s["y"])
    psi = s["alpha_LH"]
    assert hip[1] - np.cos(psi) == pytest.approx(0.0, abs=1e-15)
    assert disc["foot_LH"] == pytest.approx(hip[0] + np.sin(psi), abs=1e-15)
    for leg in ("RH", "LF", "RF"):
        joint = (-lb if leg.endswith("H") else lb, s["y"])
        if leg in TOUCHDOWN_LEGS[q.pattern.name]:
            assert disc[f"phase_{leg}"] == 2.0
            length = np.hypot(disc[f"foot_{leg}"] - joint[0], joint[1])
            assert length <= 1.0 + 1e-12
            assert np.arctan2(disc[f"foot_{leg}"] - joint[0], joint[1]) == pytest.approx(s[f"alpha_{leg}"], abs=1e-14)
        else:
            assert disc[f"phase_{leg}"] != 2.0
            if joint[1] - np.cos(s[f"alpha_{leg}"]) <= 0.0:
                # a swing foot through the ground (no knee; held on the apex map) passes it:
                # unarmed, or RH held until the sequence's fore leg lands (S7 Decision 16)
                assert disc[f"phase_{leg}"] == (3.0 if leg == "RH" else 0.0)


def test_a_running_walk_is_re_read_as_a_fixed_point_with_the_same_multipliers(reread):
    """M10's re-reading: the apex gait's state at LH's touch-down is a fixed
    point of the touch-down map (1e-8; measured ≈ 1e-12), the same gait
    (stride time and length, duty factors, class), and the half-stride maps'
    multipliers other than the structural zeros agree (conjugate maps): to
    1e-7 with central differences of step 1e-5 at tolerances 1e-12 (their
    rounding error)."""
    seq, pm, z, q, zr = reread
    r = q(zr)
    assert r.outcome.ok and np.max(np.abs(r.z - zr)) < 1e-8
    ga, gt = Gait(MODEL_NAME, {}, pm.pattern.name, z), Gait(MODEL_NAME, {}, q.pattern.name, zr)
    ma, mt = ga.metrics(), gt.metrics()
    assert mt.stride_time == pytest.approx(ma.stride_time, abs=1e-9)
    assert mt.stride_length == pytest.approx(ma.stride_length, abs=1e-9)
    for leg, dfac in ma.duty_factors.items():
        assert mt.duty_factors[leg] == pytest.approx(dfac, abs=1e-9)
    assert MODEL.classify(q.pattern.name, mt, q.as_dict(zr)) == f"running walk, {seq} sequence"
    Ja, _ = pm.jacobian(z, 1e-5)
    Jt, _ = q.jacobian(zr, 1e-5)
    mua = np.linalg.eigvals(Ja)
    mut = np.linalg.eigvals(Jt)
    big_a = sorted(mua[np.abs(mua) > 1e-3], key=lambda c: (c.real, c.imag))
    big_t = sorted(mut[np.abs(mut) > 1e-3], key=lambda c: (c.real, c.imag))
    assert len(big_a) == len(big_t) == q.dim - 2
    np.testing.assert_allclose(big_t, big_a, atol=1e-7)
    # the touch-down map's structural zeros: the two legs swinging at LH's touch-down
    # that land in the half stride (RH and the other fore leg)
    assert len(MODEL.gait_layer().zeros(q, zr, Jt)) == 2
    assert np.sort(np.abs(mut))[:2].max() < 1e-7


def test_energy_is_conserved_over_a_stride(reread):
    """|E(P(z)) − E(z)| ≤ 1e-10 at states near the re-read gait (the map's
    state is a function of its coordinates: no placement), and the energy is
    constant along the trajectory."""
    _, _, _, q, zr = reread
    rng = np.random.default_rng(5)
    n = 0
    for _ in range(12):
        z = zr + 2e-3 * rng.standard_normal(zr.size)
        try:
            r = q(z)
        except Exception:  # noqa: BLE001 - a perturbed state off the section
            continue
        if not r.outcome.ok:
            continue
        n += 1
        assert abs(q.energy(r.z) - q.energy(z)) <= 1e-10
        tr = q.trajectory(z, dt_out=0.05)
        e = np.array([q.model_module.energy(yy, dd, q.p) for yy, dd in zip(tr.y, tr.z)])
        assert len(e) > 20 and np.ptp(e) <= 1e-10
    assert n >= 6


def _symmetry_states(q, zr, rng, n, finite_j):
    for _ in range(n):
        z = zr + 1e-2 * rng.standard_normal(zr.size)
        if finite_j:
            z = np.insert(z, 3, [rng.uniform(-0.05, 0.05), rng.uniform(-0.2, 0.2)])
        yield z


@pytest.mark.parametrize("params, n_syms", [({}, 3), ({"J": 2.0}, 1)])
def test_the_symmetries_commute_with_the_touchdown_maps(reread, params, n_syms):
    """P'(S z) = S P(z) to 1e-10 with the events relabelled at states near
    the re-read gait: at J = inf the mirror x → −x (same pattern) and LF ↔ RF
    (onto the pattern with the other fore leg standing: lateral onto
    diagonal), and their composition; at J = 2 LF ↔ RF only (S7 Decision 16)."""
    seq, _, _, q0, zr = reread
    q = PoincareMap(MODEL_NAME, q0.pattern.name, params, **TOL)
    fam = GaitFamily(q, 1e-6, "fd")
    full = q.spec.params_dict(q.spec.params(params))
    syms = MODEL.section_symmetries(q.pattern.name, q.keys, full)
    assert len(syms) == n_syms
    other = {"touchdown-RF": "touchdown-LF", "touchdown-LF": "touchdown-RF"}[q.pattern.name]
    assert {s.pattern or q.pattern.name for s in syms} == ({q.pattern.name, other} if not params else {other})
    rng = np.random.default_rng(11)
    for sym in syms:
        p2 = PoincareMap(MODEL_NAME, sym.pattern or q.pattern.name, params, **TOL)
        fam2 = GaitFamily(p2, 1e-6, "fd")
        S = sym.matrix
        assert np.allclose(np.abs(S).sum(axis=0), 1.0) and np.allclose(np.abs(S).sum(axis=1), 1.0)
        n_ok = 0
        for z in _symmetry_states(q, zr, rng, 16, bool(params)):
            a, b = q(z), p2(sym(z))
            assert a.outcome.ok == b.outcome.ok
            if not a.outcome.ok:
                continue
            n_ok += 1
            assert np.max(np.abs(sym(a.z) - b.z)) < 1e-10
            sign = S[q.keys.index("xd"), q.keys.index("xd")]
            assert b.length == pytest.approx(sign * a.length, abs=1e-10)
            assert b.time == pytest.approx(a.time, abs=1e-10)
            assert [sym.event(e) for e in fam.signature(z)] == list(fam2.signature(sym(z)))
        assert n_ok >= 4


#: two points of the lateral running walk's flight-apex branch (trotting pattern, J = inf)
#: at its end, where the flight vanishes (S7 Decision 15; the last is 1e-8 from the
#: corrector's failure), 4.3e-3 apart: regression pins from this code's continuation,
#: checked periodic below
APEX_END = (
    [1.0809336510625387, 0.9156892980916768, 0.5106547178010492, 0.8346726599607088, -0.4146335808792016,
     -0.9871579517826712, -0.510654717802715, 0.8346726599341243, 0.41463358089064783, -0.9871579517459722],
    [1.0811423447305795, 0.9153802452537506, 0.5102786284750626, 0.8363808537287641, -0.4143498866171968,
     -0.9896439304777768, -0.5102786284759491, 0.8363808537020663, 0.41434988662782846,
     -0.9896439304386812],
)


def _flight_fraction(g):
    m = g.metrics()
    T = m.stride_time
    ts = np.linspace(0.0, T, 20001)[:-1]
    down = np.zeros(ts.size, bool)
    for f in m.footfalls:
        a, b = f.touchdown, f.liftoff
        down |= ((ts >= a) & (ts < b)) if b >= a else ((ts >= a) | (ts < b))
    return float(np.mean(~down))


def test_the_running_walk_goes_on_past_its_flight_on_the_touchdown_section():
    """The apex branch's end (its flight 5e-4 of the stride) is re-read on
    LH's touch-down section (``Pattern.rereads``) and continued past it by
    the explorer's leap: a gait of ``touchdown-RF`` (periodic to 1e-9) with
    no flight at all — the lift-off of RF and the touch-down of LF, a flight
    apart on the apex branch, now overlap — which the flight-apex map cannot
    hold (its section event is gone)."""
    from gaitatlas.explorer.crossing import cross_footfall_change
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions

    pm = PoincareMap(MODEL_NAME, "trotting", {})
    pts = np.array(APEX_END)
    for z in pts:
        assert np.max(np.abs(pm(z).z - z)) < 1e-9
    assert 0 < _flight_fraction(Gait(MODEL_NAME, {}, "trotting", pts[-1])) < 1e-3
    ex = BranchComputer(MODEL_NAME, {}, ExploreOptions())
    log = []
    cr = cross_footfall_change(ex, "trotting", pts, log)
    assert cr is not None, log
    assert cr.pattern == "touchdown-RF"
    q = ex.context(cr.pattern).pmap
    assert np.max(np.abs(q(cr.seed).z - cr.seed)) < 1e-9
    g = Gait(MODEL_NAME, {}, cr.pattern, cr.seed)
    assert _flight_fraction(g) == 0.0
    m = g.metrics()
    assert not flights(m.footfalls, m.stride_time)
    assert q.energy(cr.seed) == pytest.approx(pm.energy(pts[-1]), abs=5e-3)
    assert MODEL.classify(cr.pattern, m, q.as_dict(cr.seed)) == "running walk, lateral sequence"


#: a point of the no-flight 4-beat branch of touchdown-RF (J = inf) that leaves the
#: running walk's continuation past its flight at a branch point (E 1.4726) and runs down
#: in speed with the duty factors growing to ½ (S7 Decision 16): E 1.0709, speed 0.482,
#: duty factors 0.487; a regression pin from this code's continuation, checked below
NO_FLIGHT = [0.4847394998654116, -0.005435942055600251, 0.38610665822307216, -0.40259162164069173,
             -0.35423050922412974, 0.021628642114829077, 1.0510475766619372, -0.010756874895848294]


def test_a_four_beat_gait_without_flight_near_duty_one_half_and_its_image():
    """The pinned gait is periodic (1e-9) with no flight, a 4-beat lateral
    sequence (LH, LF, RH, RF) at duty factors 0.487 (the hind stances nearly
    tile the stride: its branch ends at ½, where LH's lift-off reaches RH's
    touch-down, S7 Decision 16); LF ↔ RF maps it onto a periodic gait of
    touchdown-LF with the diagonal sequence (LH, RF, RH, LF): the symmetry at
    a gait, and the two sequences at J = inf one branch and its image."""
    from gaitatlas.models.quadruped_swing.classes import fore_lag

    q = PoincareMap(MODEL_NAME, "touchdown-RF", {}, **TOL)
    z = np.array(NO_FLIGHT)
    assert np.max(np.abs(q(z).z - z)) < 1e-9
    g = Gait(MODEL_NAME, {}, "touchdown-RF", z)
    m = g.metrics()
    T = m.stride_time
    assert _flight_fraction(g) == 0.0
    assert m.duty_factors["LH"] == pytest.approx(0.4872, abs=1e-3)
    assert m.speed == pytest.approx(0.4824, abs=1e-3)
    order = sorted(("LH", "LF", "RH", "RF"), key=lambda leg: next(f.touchdown for f in m.footfalls if f.leg == leg))
    assert order == ["LH", "LF", "RH", "RF"] and fore_lag(m.footfalls, T) < 0.5
    assert MODEL.classify("touchdown-RF", m, q.as_dict(z)) == "running walk, lateral sequence"
    full = q.spec.params_dict(q.spec.params({}))
    swap = next(s for s in MODEL.section_symmetries("touchdown-RF", q.keys, full)
                if s.pattern == "touchdown-LF" and s.matrix[0, 0] == 1.0)
    d = PoincareMap(MODEL_NAME, "touchdown-LF", {}, **TOL)
    zd = swap(z)
    assert np.max(np.abs(d(zd).z - zd)) < 1e-9
    md = Gait(MODEL_NAME, {}, "touchdown-LF", zd).metrics()
    order = sorted(("LH", "LF", "RH", "RF"), key=lambda leg: next(f.touchdown for f in md.footfalls if f.leg == leg))
    assert order == ["LH", "RF", "RH", "LF"] and fore_lag(md.footfalls, T) > 0.5
    assert MODEL.classify("touchdown-LF", md, d.as_dict(zd)) == "running walk, diagonal sequence"


#: a lateral-sequence walk of touchdown-RH-RF (J = inf; E 1.05659, speed 0.448, duty
#: factors 0.5037), past the no-flight branch's end at duty ½ (S7 Decision 16): Newton
#: from the explorer's crossing there; a regression pin from this code, checked below
WALK = [0.45249459239869355, 0.0016632476263435715, 0.37917161627638346, -0.37399658855527534,
        -0.006274768867933792, 1.021422575609673, 0.002992166844801346]


def test_a_lateral_sequence_walk_and_its_diagonal_image():
    """The pinned walk is periodic (1e-10) with hind duty factor above ½ and
    Hildebrand's lateral sequence (LH, LF, RH, RF a quarter stride apart), no
    flight; the scipy oracle (hybrid/reference.py) maps it to the same state
    (1e-8) and the energy of its stride is conserved (1e-10); LF ↔ RF maps it
    onto a periodic walk of touchdown-RH-LF with the diagonal sequence (LH,
    RF, RH, LF): at J = inf the two sequences are one branch and its image."""
    from conftest import footfall_beats
    from gaitatlas.hybrid.reference import reference_poincare_map

    q = PoincareMap(MODEL_NAME, "touchdown-RH-RF", {}, **TOL)
    z = np.array(WALK)
    r = q(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-10
    assert abs(q.energy(r.z) - q.energy(z)) < 1e-10
    g = Gait(MODEL_NAME, {}, q.pattern.name, z)
    m = g.metrics()
    assert _flight_fraction(g) == 0.0
    assert m.duty_factors["LH"] == pytest.approx(0.5037, abs=1e-3) and m.duty_factors["LH"] > 0.5
    assert footfall_beats(m) == [("LH",), ("LF",), ("RH",), ("RF",)]
    assert MODEL.classify(q.pattern.name, m, q.as_dict(z)) == "walk, lateral sequence"
    loose = PoincareMap(MODEL_NAME, "touchdown-RH-RF", {}, rtol=1e-10, atol=1e-10)
    out, _, status, code, _ = reference_poincare_map(loose, z)
    assert code == 0 and out is not None
    assert np.max(np.abs(out - loose(z).z)) < 1e-8
    full = q.spec.params_dict(q.spec.params({}))
    swap = next(s for s in MODEL.section_symmetries(q.pattern.name, q.keys, full)
                if s.pattern == "touchdown-RH-LF" and s.matrix[0, 0] == 1.0)
    d = PoincareMap(MODEL_NAME, "touchdown-RH-LF", {}, **TOL)
    zd = swap(z)
    assert np.max(np.abs(d(zd).z - zd)) < 1e-10
    md = Gait(MODEL_NAME, {}, d.pattern.name, zd).metrics()
    assert footfall_beats(md) == [("LH",), ("RF",), ("RH",), ("LF",)]
    assert MODEL.classify(d.pattern.name, md, d.as_dict(zd)) == "walk, diagonal sequence"


def _touchdown_image(pattern, z):
    """LF ↔ RF's image of a touch-down gait (S7 Decision 16): (pattern, state)."""
    q = PoincareMap(MODEL_NAME, pattern, {}, **TOL)
    full = q.spec.params_dict(q.spec.params({}))
    swap = next(s for s in MODEL.section_symmetries(pattern, q.keys, full)
                if s.pattern != pattern and s.matrix[0, 0] == 1.0)
    return swap.pattern, swap(np.asarray(z, float))


@pytest.mark.heavy
@pytest.mark.parametrize("case", ["walk", "walk image", "no flight", "no flight image"])
def test_the_exact_monodromy_on_the_touchdown_section(case):
    """The exact monodromy (variational equations and saltation matrices
    through the generated jacobians.py, M7/M9, and the touch-down section's
    start and end maps) against central differences (step 1e-5, maps at
    1e-12) at the pinned walk of touchdown-RH-RF, the no-flight gait of
    touchdown-RF and their LF ↔ RF images: the matrices to 1e-6 of their
    scale (measured 3e-8: the differences' error), the multipliers to 1e-6
    and the structural zeros (one per leg swinging at LH's touch-down that
    lands in the half stride: LF for the walk, RH and LF without flight)
    exact. Compiles the model's exact-derivative kernel (minutes: heavy, as
    tests/test_jacobians.py's check of the generated file)."""
    pattern, z, zeros = {"walk": ("touchdown-RH-RF", WALK, 1),
                         "no flight": ("touchdown-RF", NO_FLIGHT, 2)}[case.removesuffix(" image")]
    if case.endswith("image"):
        pattern, z = _touchdown_image(pattern, z)
    q = PoincareMap(MODEL_NAME, pattern, {}, **TOL)
    z = np.asarray(z, float)
    assert np.max(np.abs(q(z).z - z)) < 1e-9
    Je, _ = q.jacobian(z, method="exact")
    Jf, _ = q.jacobian(z, 1e-5)
    scale = max(1.0, float(np.max(np.abs(Jf))))
    assert float(np.max(np.abs(Je - Jf))) < 1e-6 * scale, case
    mue = sorted(np.linalg.eigvals(Je), key=lambda c: (abs(c), c.real, c.imag))
    muf = sorted(np.linalg.eigvals(Jf), key=lambda c: (abs(c), c.real, c.imag))
    np.testing.assert_allclose(np.abs(mue), np.abs(muf), atol=1e-6)
    assert len(MODEL.gait_layer().zeros(q, z, Jf)) == zeros
    assert max(abs(m) for m in mue[:zeros]) < 1e-12 < abs(mue[zeros])
    # the trivial multiplier (energy conservation)
    assert min(abs(m - 1.0) for m in mue) < 1e-8
