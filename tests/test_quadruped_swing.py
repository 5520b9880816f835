"""The four-legged quadruped with passive swing legs (docs/models.md §6, S7).

Independent checks: a pair moving in unison is ``quadruped_pairs`` (another
model's engine), at J = inf the equations are the biped's (B1–B3, a third
engine), energy is conserved (S4's first integral), the maps agree with the
scipy oracle (``hybrid/reference.py``), the in-place families end at full
compression (½ k per compressed leg, analytic), and the gait classes follow
Hildebrand's rules on footfalls given by hand.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import assert_bad_result, footfall_beats

from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.metrics import Footfall
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.hybrid.simulate import simulate
from gaitatlas.models import get_model

MODEL = "quadruped_swing"
SECTION = "gaitatlas.models.quadruped_swing.section"
LEGS = ("LH", "RH", "LF", "RF")


def _mod():
    return get_model(MODEL).module


def _state(x=0.0, y=1.3, phi=0.0, a=(0, 0, 0, 0), xd=0.0, yd=0.0, phid=0.0, ad=(0, 0, 0, 0)):
    return np.array([x, y, phi, *a, xd, yd, phid, *ad], float)


def _disc(phases, feet=(0, 0, 0, 0)):
    z = np.zeros(_mod().N_DISC)
    z[0:4] = phases
    z[4:8] = feet
    return z


def _pairs_params(**kw):
    return {**kw, "k_leg": 2.0 * kw.get("k_leg", 10.0)}


# --- a pair in unison is quadruped_pairs (S7) ------------------------------------

def test_rhs_of_unison_pairs_is_the_pairs_models():
    """At random states with each pair's legs equal, the rhs is the pairs
    model's (k_leg 2 × 10) in every contact configuration, finite J and inf."""
    sw, pr = _mod(), get_model("quadruped_pairs").module
    rng = np.random.default_rng(3)
    for J in (math.inf, 2.0, 0.7):
        p = get_model(MODEL).spec.params({"J": J, "zeta_swing": 0.1})
        pp = get_model("quadruped_pairs").spec.params(_pairs_params(J=J, zeta_swing=0.1))
        for _ in range(20):
            x, yy, phi = rng.uniform(-0.3, 0.3), rng.uniform(0.8, 0.98), 0.0 if math.isinf(J) else rng.uniform(-0.2, 0.2)
            xd, yd, phid = rng.normal(), rng.normal(), 0.0 if math.isinf(J) else rng.normal()
            aH, aF, aHd, aFd = rng.uniform(-1, 1, 4)
            sH, sF = x - 0.5 + rng.uniform(-0.3, 0.3), x + 0.5 + rng.uniform(-0.3, 0.3)
            for ph in ((1, 1), (2, 1), (1, 2), (2, 2)):
                d = np.zeros(14)
                sw.rhs(0.0, _state(x, yy, phi, (aH, aH, aF, aF), xd, yd, phid, (aHd, aHd, aFd, aFd)),
                       _disc((ph[0], ph[0], ph[1], ph[1]), (sH, sH, sF, sF)), p, d)
                dp = np.zeros(10)
                zp = np.zeros(pr.N_DISC)
                zp[0], zp[1], zp[2], zp[3] = ph[0], ph[1], sH, sF
                pr.rhs(0.0, np.array([x, yy, phi, aH, aF, xd, yd, phid, aHd, aFd]), zp, pp, dp)
                # x, y, φ, α_LH, α_LF, ẋ, ẏ, φ̇, α̇_LH, α̇_LF; the twins equal
                np.testing.assert_allclose(d[[0, 1, 2, 3, 5, 7, 8, 9, 10, 12]], dp, rtol=1e-13, atol=1e-13)
                assert d[4] == d[3] and d[6] == d[5] and d[11] == d[10] and d[13] == d[12]


_PAIRS_STATES = [
    ("pronking", {"J": math.inf}, {"xd": 0.4, "y": 1.5, "alpha_H": 0.12, "alpha_F": 0.05,
                                   "alphad_H": -0.3, "alphad_F": 0.2}),
    ("bounding", {"J": math.inf}, {"xd": 0.1, "y": 1.35, "alpha_H": 0.03, "alphad_H": -0.05,
                                   "alpha_F": -0.02, "alphad_F": 0.04}),
    # near the pitching bounding in place of J = 2 (a plain apex state falls at once)
    ("bounding", {"J": 2.0}, "bounding in place"),
    ("pronking", {"J": 1.2}, {"xd": 0.2, "y": 1.6, "phi": -0.01, "phid": 0.03, "alpha_H": 0.05,
                              "alpha_F": 0.0, "alphad_H": 0.1, "alphad_F": -0.1}),
]


@pytest.mark.parametrize("pattern,params,state", _PAIRS_STATES)
def test_a_pair_in_unison_maps_as_the_pairs_model(pattern, params, state):
    """A pairs apex state, each pair's legs in unison, mapped through both
    models' stride maps (same pattern name, same holds): the same image, time
    and stride length to 1e-9, and the image's pairs in unison again."""
    from gaitatlas.models.quadruped_swing.families import from_pairs

    pp = PoincareMap("quadruped_pairs", pattern, _pairs_params(**params), rtol=1e-12, atol=1e-12)
    ps = PoincareMap(MODEL, pattern, params, rtol=1e-12, atol=1e-12)
    if state == "bounding in place":
        from gaitatlas.models.quadruped_pairs.families import bounding_in_place

        state = {**bounding_in_place(1.05, _pairs_params(**params)), "xd": 0.01}
    zp = pp.vector(state)
    zs = ps.vector(from_pairs(pp.as_dict(zp)))
    for stride in range(2):
        rp, rs = pp(zp), ps(zs)
        if stride > 0 and not rp.outcome.ok:
            # an unstable orbit's neighbour falls: the four legs fall the same way, at the same time
            assert rs.outcome.reason == rp.outcome.reason and abs(rs.time - rp.time) <= 1e-9
            break
        assert rp.outcome.ok and rs.outcome.ok, (rp.outcome.reason, rs.outcome.reason)
        np.testing.assert_allclose(rs.z, ps.vector(from_pairs(pp.as_dict(rp.z))), rtol=0, atol=1e-9)
        assert abs(rs.time - rp.time) <= 1e-9 and abs(rs.length - rp.length) <= 1e-9
        zp, zs = rp.z, rs.z


# --- S3 at J = inf is the biped's B3 -------------------------------------------------

def test_at_J_inf_the_swing_equation_is_the_bipeds():
    """At J = inf (φ ≡ 0) with one leg per girdle loaded or none, the rhs of
    the COM and of every swinging leg is the biped's B1–B3 (k_leg 10 per leg;
    LF ↔ l with its foot shifted by +l_b, and each swinging leg ↔ the biped's
    swinging r with the same angle and rate)."""
    sw, biped = _mod(), get_model("biped").module
    rng = np.random.default_rng(11)
    lb = 0.5
    p = get_model(MODEL).spec.params({"J": math.inf, "l_b": lb, "zeta_swing": 0.05})
    pb = get_model("biped").spec.params({"k_leg": 10.0, "zeta_swing": 0.05})
    for _ in range(30):
        x, yy, xd, yd = rng.uniform(-0.3, 0.3), rng.uniform(0.75, 0.98), rng.normal(), rng.normal()
        a, ad = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
        sF = x + rng.uniform(-0.3, 0.3)
        for loaded in (False, True):
            d = np.zeros(14)
            sw.rhs(0.0, _state(x, yy, 0.0, a, xd, yd, 0.0, ad),
                   _disc((1, 1, 2 if loaded else 1, 1), (0, 0, sF + lb, 0)), p, d)
            assert d[2] == 0.0 and d[9] == 0.0
            for i in (0, 1, 3):          # the swinging legs LH, RH, RF
                db = np.zeros(8)
                zb = np.zeros(biped.N_DISC)
                zb[0], zb[1], zb[2] = (2 if loaded else 1), 1, sF
                biped.rhs(0.0, np.array([x, yy, xd, yd, a[2], a[i], ad[2], ad[i]]), zb, pb, db)
                np.testing.assert_allclose(d[[0, 1, 7, 8]], db[[0, 1, 2, 3]], rtol=1e-13, atol=1e-13)
                assert d[3 + i] == pytest.approx(db[5], abs=1e-13)
                assert d[10 + i] == pytest.approx(db[7], abs=1e-13)


# --- energy (S4) ------------------------------------------------------------------

@pytest.mark.parametrize("J", [math.inf, 2.0])
def test_energy_is_conserved_over_a_stride(J):
    """S4's energy (with ½ J φ̇² at finite J) is constant to 1e-10 over a
    motion in which all four legs land and lift off at different times (a
    gallop-like stride from an apex with four different leg states)."""
    mod = _mod()
    p = get_model(MODEL).spec.params({"J": J})
    phi, phid = (0.0, 0.0) if math.isinf(J) else (0.03, 0.2)
    tr = simulate(MODEL, _state(0.0, 1.3, phi, (0.25, 0.1, -0.05, 0.15), 0.8, 0.0, phid, (-0.5, -0.2, 0.4, 0.1)),
                  _disc((1, 1, 1, 1)), p, t_max=3.0, dt_out=0.002, rtol=1e-12, atol=1e-12, section=SECTION)
    names = [e.name for e in tr.events]
    for leg in LEGS:
        assert f"touchdown_{leg}" in names and f"liftoff_{leg}" in names, names
    e = [mod.energy(tr.y[i], tr.z[i], p) for i in range(tr.t.size)]
    assert np.ptp(e) < 1e-10
    if not math.isinf(J):
        assert np.ptp(tr.state("phi")) > 0.01     # the trunk pitches


# --- the engine against the solve_ivp oracle --------------------------------------

_GALLOP = {"xd": 0.1, "y": 1.35, "alpha_LH": 0.03, "alphad_LH": -0.05, "alpha_RH": 0.01, "alphad_RH": -0.02,
           "alpha_LF": -0.02, "alphad_LF": 0.04, "alpha_RF": -0.035, "alphad_RF": 0.06}


@pytest.mark.parametrize("pattern,params,state", [
    ("bounding", {}, _GALLOP),
    ("trotting", {}, {"xd": 0.4, "y": 1.3, "alpha_LH": 0.05, "alphad_LH": -0.3, "alpha_RF": 0.07,
                      "alphad_RF": -0.2, "alpha_RH": -0.1, "alpha_LF": -0.12, "alphad_LF": 0.1}),
    ("trotting", {"J": 2.0}, {"xd": 0.3, "y": 1.3, "phi": 0.0, "phid": 0.02, "alpha_LH": 0.05, "alphad_LH": -0.3,
                              "alpha_RF": 0.07, "alphad_RF": -0.2, "alpha_RH": -0.1, "alpha_LF": -0.12,
                              "alphad_LF": 0.1}),
    ("pacing", {"J": 1.5}, {"xd": 0.3, "y": 1.4, "phi": 0.0, "phid": 0.05, "alpha_LH": 0.05,
                            "alpha_LF": 0.06, "alpha_RH": -0.05, "alpha_RF": -0.04}),
])
def test_stride_map_agrees_with_the_scipy_oracle(pattern, params, state):
    pm = PoincareMap(MODEL, pattern, params)
    z = pm.vector(state)
    for stride in range(3):
        r = pm(z)
        z_ref, t_ref, status, scode, log = reference_poincare_map(pm, z)
        if not r.outcome.ok:
            # an unstable orbit's neighbour falls: the oracle falls too, at the same time
            assert z_ref is None and status == r.outcome.status and t_ref == pytest.approx(r.time, abs=1e-8)
            assert stride > 0, r.outcome.reason
            break
        assert z_ref is not None, (status, scode)
        np.testing.assert_allclose(r.z, z_ref, atol=1e-8)
        assert r.time == pytest.approx(t_ref, abs=1e-8)
        assert pm.energy(r.z) == pytest.approx(pm.energy(z), abs=1e-8)
        names = [pm.spec.event_names[k] for _, k in log]
        free = [leg for leg, g in zip(LEGS, pm.cfg[3:7]) if g >= 0]
        for leg in free:
            assert f"touchdown_{leg}" in names
        for leg in set(LEGS) - set(free):        # a half stride's held legs never land
            assert f"touchdown_{leg}" not in names
        z = r.z


# --- parameters and bad input --------------------------------------------------------

def test_section_coordinates_follow_J():
    keys = tuple(k for leg in LEGS for k in (f"alpha_{leg}", f"alphad_{leg}"))
    assert PoincareMap(MODEL, "trotting").keys == ("xd", "y") + keys
    assert PoincareMap(MODEL, "trotting", {"J": 2}).keys == ("xd", "y", "phi", "phid") + keys


def test_parameter_ranges():
    spec = get_model(MODEL).spec
    assert spec.params({"J": "inf"})[2] == math.inf and spec.params()[0] == 10.0
    for bad, text in (({"J": 0}, r"J=0 is outside its allowed range \(0, inf\]"),
                      ({"J": -1}, r"\(0, inf\]"), ({"l_b": 0}, r"l_b=0 is outside .*\(0, 1\]"),
                      ({"l_b": 1.5}, r"\(0, 1\]"), ({"J": math.nan}, "outside"), ({"m": 1}, "unknown parameter")):
        with pytest.raises(ParameterError, match=text):
            spec.params(bad)


def test_bad_input_on_the_command_line_is_one_line():
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    ok = CliRunner().invoke(app, ["find", MODEL, "--pattern", "trotting", "--guess", "y=1.5", "--json"])
    assert ok.exit_code == 0, ok.output
    for param in ("J=0", "J=-2", "l_b=0", "l_b=1.5", "foo=1"):
        res = CliRunner().invoke(app, ["find", MODEL, "--pattern", "trotting", "--guess", "y=1.5",
                                       "--param", param])
        assert_bad_result(res)


# --- the in-place families ------------------------------------------------------------

@pytest.mark.parametrize("pattern,legs,cls", [("pronking", 4, "pronking in place"),
                                              ("bounding", 2, "bounding in place"),
                                              ("trotting", 2, "trotting in place"),
                                              ("pacing", 2, "pacing in place")])
def test_in_place_families(pattern, legs, cls):
    """Each starting family is periodic at y0 1.5 with its name, and ends
    where its legs in stance are fully compressed: apex height ½ k per leg
    (k = 10; E = y0), 20 for pronking, 10 for the others (+ the joints'
    height at full compression)."""
    from gaitatlas.gaits import Gait
    from gaitatlas.gaits.scan import find_in_place_end

    pm = PoincareMap(MODEL, pattern)
    z = pm.vector({"y": 1.5})
    r = pm(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-10
    g = Gait(MODEL, pm.params, pattern, z)
    m = g.metrics()
    assert m.energy == pytest.approx(1.5, abs=1e-12) and m.mean_vertical_grf == pytest.approx(1.0, abs=1e-6)
    assert get_model(MODEL).classify(pattern, m, pm.as_dict(z)) == cls
    end, reason = find_in_place_end(pm, key="y", start=1.02, direction=1)
    assert "compressed" in reason
    # at the end the COM is at the joints' height l = 1e-6 (the engine's full compression), at rest
    assert end == pytest.approx(legs * 0.5 * 10 * (1 - 1e-6) ** 2 + 1e-6, abs=1e-7), (pattern, end)


def test_bounding_in_place_at_finite_J_is_the_pairs_family():
    """At J = 2 the pitching bounding in place (the pairs model's family with
    unison pairs) is periodic in the four-leg bounding map."""
    from gaitatlas.models.quadruped_swing.families import bounding_in_place

    st = bounding_in_place(1.05, {"J": 2.0})
    pm = PoincareMap(MODEL, "bounding", {"J": 2.0}, rtol=1e-12, atol=1e-12)
    z = pm.vector(st)
    r = pm(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-9 and abs(r.length) < 1e-9
    assert abs(st["phid"]) > 1e-3


# --- gait classes (Hildebrand) on footfalls given by hand ----------------------------

def _metrics(td: dict, duty: float, T=1.0, speed=1.0):
    feet = tuple(Footfall(leg, t % T, (t + duty * T) % T) for leg, t in td.items())
    return SimpleNamespace(stride_time=T, footfalls=feet, speed=speed,
                           duty_factors={leg: duty for leg in td})


@pytest.mark.parametrize("td,duty,cls", [
    ({"LH": 0.0, "RF": 0.0, "RH": 0.5, "LF": 0.5}, 0.3, "trot"),
    ({"LH": 0.0, "LF": 0.0, "RH": 0.5, "RF": 0.5}, 0.3, "pace"),
    ({"LH": 0.0, "LF": 0.25, "RH": 0.5, "RF": 0.75}, 0.6, "walk, lateral sequence"),
    ({"LH": 0.0, "RF": 0.25, "RH": 0.5, "LF": 0.75}, 0.6, "walk, diagonal sequence"),
    ({"LH": 0.0, "LF": 0.1, "RH": 0.5, "RF": 0.6}, 0.3, "running walk, lateral sequence"),
    ({"LH": 0.0, "RF": 0.1, "RH": 0.5, "LF": 0.6}, 0.3, "running walk, diagonal sequence"),
    ({"LH": 0.0, "RH": 0.0, "LF": 0.0, "RF": 0.0}, 0.3, "pronking"),
    # gathered: the flight ends with the hind legs' touch-down
    ({"LH": 0.0, "RH": 0.0, "LF": 0.35, "RF": 0.35}, 0.3, "bounding with two suspensions"),
    ({"LH": 0.0, "RH": 0.0, "LF": 0.2, "RF": 0.2}, 0.3, "bounding with gathered suspension"),
    ({"LH": 0.0, "RH": 0.1, "LF": 0.3, "RF": 0.3}, 0.3, "half-bound with gathered suspension"),
    ({"LH": 0.0, "RH": 0.0, "LF": 0.2, "RF": 0.3}, 0.3, "half-bound with gathered suspension"),
    # transverse: LH, RH, LF, RF (leads RH, RF on the same side); rotary: LH, RH, RF, LF
    ({"LH": 0.0, "RH": 0.1, "LF": 0.3, "RF": 0.4}, 0.3, "transverse gallop"),
    ({"LH": 0.0, "RH": 0.1, "RF": 0.3, "LF": 0.4}, 0.3, "rotary gallop"),
])
def test_hildebrand_classes(td, duty, cls):
    from gaitatlas.models.quadruped_swing.classes import classify

    assert classify("bounding", _metrics(td, duty)) == cls
    assert cls in get_model(MODEL).gait_classes


def test_model_declares_girdles_and_mirror_legs():
    m = get_model(MODEL)
    assert m.legs == LEGS and m.contralateral == {"LH": "RH", "RH": "LH", "LF": "RF", "RF": "LF"}
    assert m.girdles == {"LH": "hind", "RH": "hind", "LF": "fore", "RF": "fore"}
    assert get_model("quadruped_pairs").girdles == {"H": "hind", "F": "fore"}
    for name in ("quadruped_aoa", "quadruped_headed"):
        assert get_model(name).girdles == m.girdles


@pytest.mark.parametrize("J", [math.inf, 1.5])
def test_pacing_is_trotting_with_the_fore_legs_swapped(J):
    """The model is planar (LF and RF share the shoulder): the pacing map is
    the trotting map with LF ↔ RF relabelled, to rounding (S7 Decision 6), and a
    half stride's image is relabelled left ↔ right (the held legs RH, LF of
    trotting become the free legs LH, RF of the next map)."""
    trot = PoincareMap(MODEL, "trotting", {"J": J})
    pace = PoincareMap(MODEL, "pacing", {"J": J})
    st = {"xd": 0.3, "y": 1.35, "alpha_LH": 0.05, "alphad_LH": -0.2, "alpha_RH": -0.08, "alphad_RH": 0.1,
          "alpha_LF": -0.1, "alphad_LF": 0.15, "alpha_RF": 0.07, "alphad_RF": -0.25}
    if not math.isinf(J):
        st.update(phi=0.01, phid=0.02)
    swap = {"LF": "RF", "RF": "LF"}

    def swapped(d):
        return {k.replace(k.rsplit("_", 1)[-1], swap.get(k.rsplit("_", 1)[-1], k.rsplit("_", 1)[-1])): v
                for k, v in d.items()}

    rt, rp = trot(trot.vector(st)), pace(pace.vector(swapped(st)))
    assert rt.outcome.ok and rp.outcome.ok
    # the same to rounding (the legs' forces are summed in another order)
    np.testing.assert_allclose(pace.vector(swapped(trot.as_dict(rt.z))), rp.z, rtol=0, atol=1e-13)
    assert abs(rt.time - rp.time) < 1e-13 and abs(rt.length - rp.length) < 1e-13
    # the swing of the held legs carries over, relabelled: RH's end state is the image's LH
    tr = trot.trajectory(trot.vector(st), 0.0)
    assert tr.events[-1].name == "apex"
    end = dict(zip(tr.state_names, tr.events[-1].y))
    assert trot.as_dict(rt.z)["alpha_LH"] == pytest.approx(end["alpha_RH"], abs=1e-15)
    assert trot.as_dict(rt.z)["alphad_RF"] == pytest.approx(end["alphad_LF"], abs=1e-15)


def test_a_leg_swinging_over_its_joint_ends_the_run():
    """S4 as B11: a held swing leg driven round (α̇ 30 rad per sqrt(l0/g) at the
    apex) reaches |α| = π before anything lands, and the map says so."""
    pm = PoincareMap(MODEL, "trotting")
    r = pm(pm.vector({"y": 1.3, "alphad_RH": 30.0}))
    assert not r.outcome.ok and "swung over its joint" in r.outcome.reason
    # the swing takes about π / 30 (the spring and gravity slow it little at first)
    assert 0.9 * math.pi / 30 < r.time < 1.5 * math.pi / 30


def test_diagonal_trots_do_not_pitch():
    """With the diagonal legs in unison the hip and shoulder legs in stance
    carry equal forces at equal angles: no torque, φ stays 0, and the
    trotting map is the same at J = 2 as at J = inf (S7 Decision 8)."""
    st = {"xd": 0.4, "y": 1.3, "alpha_LH": 0.1, "alphad_LH": -0.3, "alpha_RF": 0.1, "alphad_RF": -0.3,
          "alpha_RH": -0.15, "alphad_RH": 0.2, "alpha_LF": -0.15, "alphad_LF": 0.2}
    rigid = PoincareMap(MODEL, "trotting", {"J": math.inf}, rtol=1e-12, atol=1e-12)
    ref = rigid(rigid.vector(st))
    for J in (2.0, 0.5):
        pm = PoincareMap(MODEL, "trotting", {"J": J}, rtol=1e-12, atol=1e-12)
        r = pm(pm.vector({**st, "phi": 0.0, "phid": 0.0}))
        assert r.outcome.ok and ref.outcome.ok
        out = pm.as_dict(r.z)
        assert abs(out["phi"]) < 1e-13 and abs(out["phid"]) < 1e-13
        np.testing.assert_allclose([out[k] for k in rigid.keys], ref.z, rtol=0, atol=1e-12)
        assert out["alpha_LH"] == pytest.approx(out["alpha_RF"], abs=1e-13)


# --- the 4-beat gaits split from trotting -----------------------------------------------

#: a branch point on the J = inf forward trot (E 1.485664, speed 0.988), located by
#: the explorer (regression pin from this code), and its null vector splitting the
#: diagonal pair (α_LH − α_RF)
TROT_BRANCH_POINT = {"xd": 0.9875937941933, "y": 0.9979931786105, "alpha_LH": 0.5011484852249,
                     "alphad_LH": -0.0652611033207, "alpha_RH": -0.5011484852224, "alphad_RH": -0.0652611033443,
                     "alpha_LF": -0.5011484852248, "alphad_LF": -0.0652611033208, "alpha_RF": 0.5011484852224,
                     "alphad_RF": -0.0652611033441}
SPLIT = {"alpha_LH": 0.05037409, "alphad_LH": 0.49724327, "alpha_RH": 0.0508259, "alphad_RH": -0.49762266,
         "alpha_LF": -0.05082628, "alphad_LF": 0.49762273, "alpha_RF": -0.05037371, "alphad_RF": -0.49724319}


@pytest.mark.parametrize("eps,sequence", [(0.05, "lateral"), (-0.05, "diagonal")])
def test_four_beat_gaits_split_from_the_trot(eps, sequence):
    """Newton from the branch point along the diagonal split (its projection
    on the null vector held at ``eps``) finds a periodic gait off the trot:
    a 4-beat running walk (hind duty factor < ½), lateral sequence on one
    side, diagonal on the other (Hildebrand's fore-footfall lag below or above
    ½), both from one trotting branch (the issue's 4-beat split)."""
    from gaitatlas.gaits import Gait
    from gaitatlas.models.quadruped_swing.classes import fore_lag

    pm = PoincareMap(MODEL, "trotting", {}, rtol=1e-12, atol=1e-12)
    zb, v = pm.vector(TROT_BRANCH_POINT), pm.vector(SPLIT)
    z = zb + eps * v
    for _ in range(8):
        J, pz = pm.jacobian(z, 1e-6)
        if np.max(np.abs(pz - z)) < 1e-11:
            break
        A = np.vstack([J - np.eye(z.size), v[None, :]])
        z = z + np.linalg.lstsq(A, np.append(z - pz, eps - v @ (z - zb)), rcond=None)[0]
    r = pm(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-11
    m = Gait(MODEL, pm.params, "trotting", z).metrics()
    T = m.stride_time
    td = {f.leg: f.touchdown for f in m.footfalls}
    assert abs(td["LH"] - td["RF"]) > 1e-3 * T          # the diagonal pair has split
    assert m.duty_factors["LH"] < 0.5 and (fore_lag(m.footfalls, T) < 0.5) == (sequence == "lateral")
    assert get_model(MODEL).classify("trotting", m, pm.as_dict(z)) == f"running walk, {sequence} sequence"
    assert pm.energy(z) == pytest.approx(1.4857, abs=1e-3)


def _split_gait(pattern, point, vector, eps):
    """Newton from a branch point along ``vector`` (the projection on it held at
    ``eps``): the periodic gait there, its footfalls' metrics and its class."""
    from gaitatlas.gaits import Gait

    pm = PoincareMap(MODEL, pattern, {}, rtol=1e-12, atol=1e-12)
    zb, v = pm.vector(point), pm.vector(vector)
    z = zb + eps * v
    for _ in range(10):
        J, pz = pm.jacobian(z, 1e-6)
        if np.max(np.abs(pz - z)) < 1e-11:
            break
        A = np.vstack([J - np.eye(z.size), v[None, :]])
        z = z + np.linalg.lstsq(A, np.append(z - pz, eps - v @ (z - zb)), rcond=None)[0]
    r = pm(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-10
    m = Gait(MODEL, pm.params, pattern, z).metrics()
    return m, get_model(MODEL).classify(pattern, m, pm.as_dict(z))


#: forward pronking's (E 2.6035, J = inf) branch point where the girdles split
#: (located by the explorer with --pattern pronking; regression pin from this
#: code), and two vectors of its null space
PRONK_BRANCH_POINT = {"xd": 1.42881308573, "y": 1.58273043164, "alphad_LH": 1.2314192454,
                      "alphad_RH": 1.2314192454, "alphad_LF": 1.2314192454, "alphad_RF": 1.2314192454}
PRONK_NULL = (
    {"xd": -0.46904088729, "y": 0.01773765396, "alpha_LH": -0.32065203494, "alphad_LH": -0.36527052299,
     "alpha_RH": 0.34471566817, "alphad_RH": -0.36527086383, "alpha_LF": -0.12173528941,
     "alphad_LF": -0.36526243321, "alpha_RF": 0.09767165919, "alphad_RF": -0.36526451312},
    {"xd": 0.11935738331, "y": -0.00452099932, "alpha_LH": -0.57151977381, "alphad_LH": 0.09294301399,
     "alpha_RH": 0.34468290808, "alphad_RH": 0.09294296493, "alpha_LF": 0.6033222535,
     "alphad_LF": 0.09294198760, "alpha_RF": -0.37648538928, "alphad_RF": 0.09294199851},
)


@pytest.mark.parametrize("which,eps,cls,order", [
    # one girdle splits: RH lands after the other three, the flight ends with a fore leg's touch-down
    (0, -0.05, "half-bound with extended suspension", [("LF", "LH", "RF"), ("RH",)]),
    # both split, diagonal legs together: leads LH (hind) and RF (fore) on opposite sides
    (1, 0.05, "rotary gallop", [("LF", "RH"), ("LH", "RF")]),
    (1, -0.05, "rotary gallop", [("LH", "RF"), ("LF", "RH")]),
])
def test_half_bound_and_gallop_split_from_forward_pronking(which, eps, cls, order):
    """Off forward pronking's girdle-splitting branch point the model's rules
    name a half-bound and gallops, with these footfall orders (small splits:
    0.003 of the stride; where the branches go is the explorer's)."""
    m, name = _split_gait("pronking", PRONK_BRANCH_POINT, PRONK_NULL[which], eps)
    assert name == cls and footfall_beats(m) == order
    assert m.speed == pytest.approx(1.42, abs=0.03)


def test_skeleton_draws_four_legs_with_left_and_right_apart():
    """The pose of a trotting stride at J = 2: LH, RH at the hip and LF, RF at
    the shoulder, 2 l_b apart along the trunk; stance feet on the ground; left
    and right legs in different colours."""
    from gaitatlas.gaits.stride import stride_trajectory

    m = get_model(MODEL)
    pm = PoincareMap(MODEL, "trotting", {"J": 2.0})
    tr = stride_trajectory(pm, pm.vector({"y": 1.3, "phid": 0.05, "alpha_LH": 0.05, "alpha_RF": 0.05}),
                           dt_out=0.05)
    pose = m.skeleton(tr.y, tr.z, pm.p)
    assert pose.legs == LEGS
    np.testing.assert_array_equal(pose.joints["LH"], pose.joints["RH"])
    np.testing.assert_array_equal(pose.joints["LF"], pose.joints["RF"])
    np.testing.assert_allclose(np.linalg.norm(pose.joints["LF"] - pose.joints["LH"], axis=1), 1.0, atol=1e-12)
    for leg in LEGS:
        assert pose.stance[leg].any() and not pose.stance[leg].all()
        np.testing.assert_array_equal(pose.feet[leg][pose.stance[leg], 1], 0.0)
    assert len(set(m.leg_colors.values())) == 4
