"""``quadruped_aoa`` (docs/models.md §4): the named gaits of Q6 found with their
multipliers and footfalls, conservation laws, symmetry of the relabelled half
stride, agreement with the scipy reference integrator, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import assert_bad_result
from typer.testing import CliRunner

from gaitatlas.cli import app
from gaitatlas.gaits.nearest import NearestOptions, find_nearest
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.models.quadruped_aoa.named import NAMED_GAITS
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.models import quadruped_aoa as q

pytestmark = pytest.mark.xdist_group("quadruped_aoa")
MODEL = "quadruped_aoa"


def solve(name, **kw):
    g = NAMED_GAITS[name]
    pmap = PoincareMap(MODEL, g.pattern, g.params)
    opts = NearestOptions(free_params=g.free_params, unknown_states=g.unknown_states, **kw)
    gait, info = find_nearest(MODEL, g.pattern, g.guess(pmap.keys), g.params, opts, pmap=pmap)
    assert gait.solution.converged, (name, gait.solution.reason)
    return gait, info


@pytest.fixture(scope="module")
def gaits():
    return {name: solve(name) for name in NAMED_GAITS}


@pytest.fixture(scope="module")
def summaries(gaits):
    return {name: g.to_dict() for name, (g, _) in gaits.items()}


def sequence(out, window=0.05):
    """Footfall sequence: legs by touch-down time within the stride, legs that
    land within ``window`` of the stride time joined by '+', rotated to start
    with the first leg of ``q.LEG_NAMES`` order that opens a group."""
    T = out["stride_time"]
    feet = sorted(out["footfalls"], key=lambda f: f["touchdown"])
    groups: list[list[str]] = []
    last = None
    for f in feet:
        if last is not None and f["touchdown"] - last <= window * T:
            groups[-1].append(f["leg"])
        else:
            groups.append([f["leg"]])
        last = f["touchdown"]
    return ["+".join(sorted(g, key=q.LEG_NAMES.index)) for g in groups]


def cyclic_equal(a, b):
    return len(a) == len(b) and any(a[i:] + a[:i] == list(b) for i in range(len(a)))


# --- the trot as printed ------------------------------------------------------

def test_trot_as_printed_speed_and_full_stride_multipliers(gaits, summaries):
    gait, info = gaits["trot"]
    out = summaries["trot"]
    assert info.free_params == ()
    assert out["speed"] == pytest.approx(0.66, abs=0.005)      # published (Q6)
    assert out["map"] == "full-stride"
    mu = np.array([complex(*m) for m in out["multipliers"]])
    nontrivial = np.array([complex(*m["value"]) for m in out["trivial_multipliers"]])
    assert len(mu) == 6 and len(nontrivial) == 3
    big = mu[np.abs(mu) > 1e-6]
    assert big[0].real == pytest.approx(4.06, abs=0.01) and abs(big[0].imag) < 1e-9
    assert big[1] == pytest.approx(1.0, abs=1e-6)
    assert big[2].real == pytest.approx(0.56, abs=0.01)
    assert abs(big[2].imag) == pytest.approx(0.27, abs=0.01)
    # the printed state was periodic to its rounding (4 decimals)
    for k in ("xd", "y", "yd", "phi", "phid"):
        assert abs(info.state_change[k]) < 1e-4
    # the LH swing timer, an unknown: LH lifted off just before RF (pinned below)
    assert 0 < gait.state["timer_LH"] < 0.05
    whys = [m["why"] for m in out["trivial_multipliers"]]
    assert any("energy" in w for w in whys)
    assert any("timer_LH" in w for w in whys)
    assert any("flow" in w for w in whys)


def test_full_stride_multipliers_are_squares_of_half_stride_ones(gaits):
    gait, _ = gaits["trot"]
    J, _ = gait.pmap.jacobian(gait.z)
    half = np.linalg.eigvals(J)
    full = gait.floquet().values
    assert np.sort_complex(np.round(half ** 2, 6)) == pytest.approx(
        np.sort_complex(np.round(full, 6)), abs=1e-5)


# --- the other named gaits ------------------------------------------------------

@pytest.mark.parametrize("name, expected", [
    ("trot", ["LH+RF", "RH+LF"]),
    ("pace", ["LH+LF", "RH+RF"]),
    ("walk", ["RH", "RF", "LH", "LF"]),          # lateral four-beat walk
    ("bound", ["LH+RH", "LF+RF"]),
    ("gallop", ["RH", "LH", "RF", "LF"]),        # transverse: hind pair, fore pair, same lead
])
def test_named_gaits_footfall_sequences(summaries, name, expected):
    assert cyclic_equal(sequence(summaries[name]), expected), sequence(summaries[name])


def test_walk_is_a_four_beat_walk(summaries, gaits):
    out = summaries["walk"]
    assert 0.2 < out["speed"] < 0.3          # the row's ẋ 0.2551, within the stride's swing
    assert all(0.5 < d < 0.7 for d in out["duty_factors"].values())
    # every leg has a double-humped vertical force
    assert set(out["grf_humps"].values()) == {2}
    _, info = gaits["walk"]
    assert info.free_params == ("j", "k_H", "k_F", "alpha_H", "alpha_F", "d_COM")
    assert max(abs(v) for v in info.param_change.values()) <= 0.005 + 1e-12
    assert max(abs(v) for v in info.state_change.values()) < 1e-4


def test_gallop_timers_are_the_published_ones(gaits, summaries):
    """docs/models.md Q6: the gallop's swing timers at the section are about 0.23
    (LH) and 0.36 (RH); the parameters stay in their box."""
    g, info = gaits["gallop"]
    assert g.state["timer_LH"] == pytest.approx(0.23, abs=0.01)
    assert g.state["timer_RH"] == pytest.approx(0.36, abs=0.01)
    assert max(abs(v) for v in info.param_change.values()) <= 0.005 + 1e-12
    mu = np.array([complex(*m) for m in summaries["gallop"]["multipliers"]])
    # conservative model: one multiplier +1 (the energy family), independent of the code
    assert np.min(np.abs(mu - 1.0)) < 1e-5


# --- regression pins ------------------------------------------------------------
# Numbers MEASURED FROM THIS CODE (docs/quadruped.md tables), not published values or
# independent checks: they catch a change of the engine, the section or the search.
# Published facts and independent checks are asserted in the tests above.
REGRESSION_PINS = {
    # gait: (speed, abs tol), sorted |non-zero multipliers| (abs tol 0.005)
    "trot": ((0.66308, 1e-4), [4.062, 1.0, 0.6225, 0.6225]),
    "walk": ((0.2502, 2e-4), None),
    "bound": ((0.4133, 2e-4), [5.656, 1.538, 1.0, 0.186]),
    "gallop": ((1.4929, 1e-3), [3.418, 1.0, 0.5468, 0.5468]),
    "tolt": ((0.6675, 2e-3), None),
}


@pytest.mark.parametrize("name", sorted(REGRESSION_PINS))
def test_regression_pins_measured_from_this_code(summaries, gaits, name):
    (speed, tol), mults = REGRESSION_PINS[name]
    out = summaries[name]
    assert out["speed"] == pytest.approx(speed, abs=tol)
    if mults is not None:
        mu = np.sort(np.abs([complex(*m) for m in out["multipliers"]]))[::-1]
        assert mu[mu > 1e-5] == pytest.approx(mults, abs=0.005)
    if name == "trot":   # LH lifted off 0.0076 before RF
        assert gaits["trot"][0].state["timer_LH"] == pytest.approx(0.0076, abs=2e-4)
    if name == "tolt":
        mu = sorted((abs(complex(*m)) for m in out["multipliers"]), reverse=True)
        assert mu[0] == pytest.approx(199.7, rel=0.02)


def test_gallop_needs_its_timers_carried_over(gaits):
    """Starting the swing timers at 0 (instead of carrying them over) breaks
    the gallop (docs/models.md Q4)."""
    g, _ = gaits["gallop"]
    z = g.z.copy()
    for k in ("timer_LH", "timer_RH"):
        z[g.pmap.keys.index(k)] = 0.0
    r = g.pmap(z)
    assert not r.outcome.ok or np.max(np.abs(r.z - g.z)) > 1e-2


# --- conservation laws, symmetry, reference -------------------------------------

def test_energy_conserved_and_mean_vertical_grf_is_weight(gaits):
    g, _ = gaits["gallop"]
    tight = PoincareMap(MODEL, g.pattern, g.params, rtol=1e-12, atol=1e-12)
    tr = tight.trajectory(g.z, dt_out=0.002)
    assert tr.outcome.ok and len(tr.events) >= 10
    e = np.array([q.energy(tr.y[i], tr.z[i], tight.p) for i in range(tr.t.size)])
    assert np.max(np.abs(e - e[0])) <= 1e-9
    m = g.metrics()
    assert m.mean_vertical_grf == pytest.approx(1.0, abs=1e-5)
    assert m.energy_drift < 1e-8


def test_relabelled_half_stride_equals_the_full_stride(gaits):
    g, _ = gaits["trot"]
    full = PoincareMap(MODEL, "asymmetric-3113", g.params)
    r_full = full(g.z)
    r1 = g.pmap(g.z)
    r2 = g.pmap(r1.z)
    assert r_full.outcome.ok
    assert r_full.z == pytest.approx(r2.z, abs=1e-9)
    assert r_full.time == pytest.approx(r1.time + r2.time, abs=1e-9)
    assert r_full.length == pytest.approx(r1.length + r2.length, abs=1e-9)


@pytest.mark.parametrize("name", ["trot", "gallop"])
def test_reference_integrator_agrees(gaits, name):
    g, _ = gaits[name]
    out, t, status, scode, log = reference_poincare_map(g.pmap, g.z)
    r = g.pmap(g.z)
    assert status == 0 and scode == 0
    assert t == pytest.approx(r.time, abs=1e-8)
    assert out == pytest.approx(r.z, abs=1e-7)
    assert len(log) == r.n_events


def test_stance_force_and_pitch_torque_match_the_geometry():
    """Q2 against a direct evaluation: the leg force along the leg and its
    moment about the COM, r × F, for a pitched trunk."""
    p = q.SPEC.params(d_COM=0.4, l_a=1.2, j=0.5)
    y = np.zeros(q.N_STATE)
    y[q.Y], y[q.PHI] = 0.95, 0.1
    z = np.zeros(q.N_DISC)
    z[q.PHASE + q.LF] = q.STANCE
    z[q.POS + q.LF] = 0.9
    f = np.zeros(q.N_STATE)
    q.rhs(0.0, y, z, p, f)
    d = 1.2 * 0.6
    joint = np.array([d * np.cos(0.1), 0.95 + d * np.sin(0.1)])
    leg = joint - np.array([0.9, 0.0])
    l = np.linalg.norm(leg)
    force = p[q.K_F] * (1 - l) * leg / l
    torque = (joint - [0.0, 0.95]) @ [[0, 1], [-1, 0]] @ force  # r_x F_y - r_y F_x
    assert f[q.XD] == pytest.approx(force[0], abs=1e-13)
    assert f[q.YD] == pytest.approx(force[1] - 1.0, abs=1e-13)
    assert f[q.PHID] == pytest.approx(torque / 0.5, abs=1e-12)


def test_named_gait_guess_serves_any_pattern():
    """A named gait holds every leg's foot position and timer guess; a pattern
    takes the keys it uses (here the trot's state on the tölt's pattern, LH in
    stance: its foot from the table; the pace's LH is ready: no key)."""
    from gaitatlas.models import get_model

    trot = NAMED_GAITS["trot"]
    assert get_model(MODEL).named_gaits() is NAMED_GAITS
    keys = PoincareMap(MODEL, "symmetric-2113", trot.params).keys
    assert keys == ("xd", "y", "yd", "phi", "phid", "pos_LH")
    assert trot.guess(keys) == {**{k: trot.state[k] for k in keys[:5]}, "pos_LH": -0.7088}
    gallop = NAMED_GAITS["gallop"]
    assert gallop.unknown_states == ("timer_LH", "timer_RH")
    g = gallop.guess(PoincareMap(MODEL, gallop.pattern, gallop.params).keys)
    assert (g["timer_LH"], g["timer_RH"], g["pos_LF"]) == (0.23, 0.36, 0.3914)
    assert "pos_LH" not in PoincareMap(MODEL, "pace", trot.params).keys


# --- bad input -----------------------------------------------------------------

def test_bad_input_errors():
    g = NAMED_GAITS["trot"]
    with pytest.raises(ParameterError, match="unknown pattern"):
        PoincareMap(MODEL, "symmetric-3112", g.params)
    with pytest.raises(ParameterError, match="symmetric"):
        PoincareMap(MODEL, "trot", {**g.params, "alpha_LH": 0.25})
    with pytest.raises(ParameterError, match="d_COM"):
        PoincareMap(MODEL, "trot", {**g.params, "d_COM": 1.0})
    pmap = PoincareMap(MODEL, "trot", g.params)
    with pytest.raises(ParameterError, match="needs 6"):
        pmap(np.zeros(5))
    z = pmap.vector(g.guess(pmap.keys))
    z[pmap.keys.index("timer_LH")] = 0.6    # >= t_swing
    assert "t_swing" in pmap(z).outcome.reason
    walk = PoincareMap(MODEL, "walk", NAMED_GAITS["walk"].params)
    zw = walk.vector(NAMED_GAITS["walk"].guess(walk.keys))
    zw[walk.keys.index("pos_LH")] = -2.0   # foot beyond rest length
    assert "not compressed" in walk(zw).outcome.reason
    with pytest.raises(ParameterError, match="free parameter"):
        find_nearest(MODEL, "trot", g.guess(pmap.keys), g.params,
                     NearestOptions(free_params=("k_X",)))
    with pytest.raises(ParameterError, match="box"):
        NearestOptions(free_params=("j",), box=-1)


def test_cli_find_trot_json_and_errors():
    runner = CliRunner()
    res = runner.invoke(app, ["find", "quadruped_aoa", "--gait", "trot", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["params"]["k_F"] == 21.0 and out["converged"]
    assert out["speed"] == pytest.approx(0.663, abs=1e-3)
    assert out["section_map"] == "half-stride" and out["map"] == "full-stride"
    res = runner.invoke(app, ["find", "quadruped_aoa", "--gait", "walk", "--free-params",
                              "j,d_COM", "--box", "0.01", "--json"])
    assert res.exit_code in (0, 1), res.output
    out = json.loads(res.output)
    assert out["nearest"]["free_params"] == ["j", "d_COM"]
    assert all(abs(v) <= 0.01 for v in out["nearest"]["param_change"].values())
    for args, msg in ((["--gait", "canter"], "unknown gait"),
                      (["--gait", "trot", "--free-params", "k_X"], "free parameter"),
                      (["--gait", "trot", "--box", "-1"], "--box"),
                      (["--pattern", "symmetric-3113"], "--guess")):
        res = runner.invoke(app, ["find", "quadruped_aoa", *args])
        assert_bad_result(res, msg)


def test_tolt_is_a_four_beat_very_unstable_gait(summaries):
    """docs/models.md Q6: a four-beat tölt (LH→LF→RH→RF, single-hump forces, nearly
    level trunk, very unstable) near ẋ ≈ 0.68 (numbers pinned above)."""
    out = summaries["tolt"]
    assert cyclic_equal(sequence(out), ["LH", "LF", "RH", "RF"])
    assert out["speed"] == pytest.approx(0.68, abs=0.02)
    assert set(out["grf_humps"].values()) == {1}
    assert all(0.3 < d < 0.4 for d in out["duty_factors"].values())
    mu = sorted((abs(complex(*m)) for m in out["multipliers"]), reverse=True)
    assert mu[0] > 100          # very unstable
    # footfalls evenly spaced: a quarter stride apart
    T = out["stride_time"]
    tds = sorted(f["touchdown"] / T for f in out["footfalls"])
    assert np.diff(tds) == pytest.approx([0.25] * 3, abs=0.01)


def test_tolt_found_by_search(gaits):
    """The search that found the tölt, rerun: section states drawn at random
    around the stored start (seeded, ±0.02 in y, ẏ, φ, φ̇ and the LH foot; ẋ
    held), least squares on the periodicity residual, then Newton. It lands on
    the named tölt (same section state to 1e-6)."""
    from scipy.optimize import least_squares

    from gaitatlas.gaits.periodic import find_periodic

    g, _ = gaits["tolt"]
    pm = g.pmap
    rng = np.random.default_rng(11)
    free = [pm.keys.index(k) for k in ("y", "yd", "phi", "phid", "pos_LH")]

    def res(u):
        z = g.z.copy()
        z[free] = u
        try:
            return pm.image(z) - z
        except Exception:          # noqa: BLE001 - the map failed: far from periodic
            return np.full(z.size, 1.0)

    found = None
    for _ in range(4):
        u0 = g.z[free] + rng.uniform(-0.02, 0.02, len(free))
        ls = least_squares(res, u0, x_scale=0.01, max_nfev=200)
        z = g.z.copy()
        z[free] = ls.x
        sol = find_periodic(pm, z, fix="xd")
        if sol.converged:
            found = sol.z
            break
    assert found is not None
    assert np.max(np.abs(g.z - found)) < 1e-6
    assert np.max(np.abs(u0 - g.z[free])) > 1e-3      # it did start away from the tölt


def test_tolt_trunk_nearly_level(gaits):
    g, _ = gaits["tolt"]
    phi = g.simulate().state("phi")
    assert np.max(np.abs(phi)) < 0.05


# --- a gait on the edge of its pattern (the bound's paired lift-offs) -------------

def test_bound_search_with_each_angle_of_attack_free_converges():
    """LF and RF lift off together in the bound: raising α_LF alone lets LF lift
    off after RF (the footfall sequence breaks), lowering it is fine. The
    search takes that column one-sided and converges (it exited 2 before)."""
    runner = CliRunner()
    res = runner.invoke(app, ["find", MODEL, "--gait", "bound", "--free-params",
                              "alpha_LH,alpha_RH,alpha_LF,alpha_RF", "--box", "0.005", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["converged"] and out["residual"] <= 1e-10
    assert set(out["nearest"]["free_params"]) == {"alpha_LH", "alpha_RH", "alpha_LF", "alpha_RF"}
    assert all(abs(v) <= 0.005 + 1e-12 for v in out["nearest"]["param_change"].values())
    # independent check of periodicity: the map applied to the printed state returns it
    pmap = PoincareMap(MODEL, out["pattern"], out["params"])
    z = pmap.vector(out["state"])
    assert np.max(np.abs(pmap.image(z) - z)) <= 1e-10


def test_search_starting_on_the_periodic_bound_does_not_fail(gaits):
    """A nearest-gait search that starts on a periodic gait stays there."""
    g, _ = gaits["bound"]
    assert np.max(np.abs(g.pmap.image(g.z) - g.z)) <= 1e-9
    opts = NearestOptions(free_params=("alpha_LH", "alpha_RH", "alpha_LF", "alpha_RF"))
    g2, info = find_nearest(MODEL, g.pattern, g.state, g.params, opts)
    assert g2.solution.converged, g2.solution.reason
    assert max(abs(v) for v in info.param_change.values()) < 1e-6
    assert g2.z == pytest.approx(g.z, abs=1e-6)


def test_one_sided_columns_where_the_central_difference_fails(gaits):
    """The fallback Jacobian: central where both sides are defined (equal to the
    toolkit's), the one-sided difference on the defined side elsewhere (checked
    against a backward difference by hand)."""
    from gaitatlas.gaits.nearest import one_sided_residual_and_jacobian
    from gaitatlas.gaits.periodicity import residual_and_jacobian
    from gaitatlas.gaits.poincare import MapFailure

    g, _ = gaits["bound"]
    pm = g.pmap
    names = pm.spec.parameter_names
    groups = [np.array([names.index(n)]) for n in ("alpha_LH", "alpha_LF")]
    with pytest.raises(MapFailure, match="footfall sequence"):
        residual_and_jacobian(pm, g.z, None, [0, 1], groups[1:])
    r, A = one_sided_residual_and_jacobian(pm, g.z, pm.p, [0, 1], groups, 1e-6)
    r_c, A_c = residual_and_jacobian(pm, g.z, None, [0, 1], groups[:1])
    assert r == pytest.approx(r_c, abs=1e-14)
    assert A[:, :3] == pytest.approx(A_c, abs=1e-9)
    h = 1e-6
    pp = pm.p.copy()
    pp[names.index("alpha_LF")] -= h
    back = (pm.image(g.z) - pm.with_params(pp).image(g.z)) / h
    assert A[:, 3] == pytest.approx(back, abs=1e-9)


# --- the horse gaits of the fitting study (docs/models.md Q7) -----------------------

from gaitatlas.models.quadruped_aoa.named import HORSE_GAITS, Q7_ROWS  # noqa: E402


@pytest.fixture(scope="module")
def horse_cli():
    """``gaitatlas find quadruped_aoa --gait horse-* --json`` for the three gaits."""
    runner = CliRunner()
    out = {}
    for name in HORSE_GAITS:
        res = runner.invoke(app, ["find", MODEL, "--gait", name, "--json"])
        assert res.exit_code == 0, res.output
        out[name] = json.loads(res.output)
    return out


@pytest.mark.parametrize("name, expected", [
    ("horse-walk", ["RH", "RF", "LH", "LF"]),     # lateral four-beat walk
    ("horse-tolt", ["LH", "LF", "RH", "RF"]),     # four-beat tölt
    ("horse-trot", ["LH+RF", "RH+LF"]),           # diagonal pairs
])
def test_horse_gaits_converge_with_their_excursions(horse_cli, name, expected):
    out = horse_cli[name]
    assert out["converged"] and out["residual"] <= 1e-10
    for key in ("speed", "multipliers", "state_ranges", "velocity_variability", "footfalls"):
        assert key in out
    # independent checks: the printed state is periodic under a fresh map, the mean
    # vertical force is the weight, one multiplier is +1 (conservative model)
    pm = PoincareMap(MODEL, out["pattern"], out["params"])
    z = pm.vector(out["state"])
    assert np.max(np.abs(pm.image(z) - z)) <= 1e-10
    assert out["mean_vertical_grf"] == pytest.approx(1.0, abs=1e-5)
    mu = np.array([complex(*m) for m in out["multipliers"]])
    assert np.min(np.abs(mu - 1.0)) < 1e-5
    assert cyclic_equal(sequence(out), expected), sequence(out)
    # the parameters stay within the box around the printed row
    _, _, _, printed = Q7_ROWS[name]
    for k, v in printed.items():
        assert abs(out["params"][k] - v) <= 0.005 + 1e-12, k


def test_horse_walk_and_trot_are_nearest_to_the_printed_rows(horse_cli):
    """Walk and trot: the printed states are periodic to their rounding (the
    trot's d_COM at the box bound); the LH timer of the trot is an unknown."""
    for name, tol in (("horse-walk", 5e-5), ("horse-trot", 5e-4)):
        near = horse_cli[name]["nearest"]
        moved = {k: v for k, v in near["state_change"].items() if not k.startswith("timer_")}
        assert max(abs(v) for v in moved.values()) <= tol, (name, moved)
    assert horse_cli["horse-trot"]["nearest"]["params_at_box_bound"] == ["d_COM"]


def test_horse_tolt_printed_state_is_on_no_tolt():
    """Q7's tölt state (ẋ 0.6818): the map from it breaks the footfall sequence
    (LH still swings at LF's lift-off), and the tölt family at these parameters
    has ẋ > 0.81 at the section: the named tölt was found by search."""
    pattern, state, pos, params = Q7_ROWS["horse-tolt"]
    pm = PoincareMap(MODEL, pattern, params)
    guess = {**state, "pos_LH": pos[0]}
    assert "footfall sequence broken" in pm(pm.vector(guess)).outcome.reason
    assert HORSE_GAITS["horse-tolt"].state["xd"] > 0.81


def test_excursions_against_a_separate_simulation(horse_cli):
    """state_ranges and velocity_variability against a simulation of the printed
    state (fresh map, 4000 uniform samples over the stride)."""
    from gaitatlas.gaits.stride import stride_trajectory

    out = horse_cli["horse-walk"]
    pm = PoincareMap(MODEL, out["pattern"], out["params"])
    tr = stride_trajectory(pm, pm.vector(out["state"]), 1, dt_out=out["stride_time"] / 4000)
    keep = np.concatenate([np.diff(tr.t) > 0, [True]])
    tu = np.linspace(tr.t[0], tr.t[-1], 4001)[:-1]
    for key in ("phi", "y", "xd"):
        v = tr.state(key)
        assert out["state_ranges"][key] == pytest.approx([v.min(), v.max()], abs=1e-6)
    xd = np.interp(tu, tr.t[keep], tr.state("xd")[keep])
    assert out["velocity_variability"] == pytest.approx(np.std(xd), rel=2e-3)
    assert out["state_ranges"]["x"][0] == 0.0
    assert out["state_ranges"]["x"][1] == pytest.approx(out["stride_length"], abs=1e-9)


def test_q7_reading_hind_legs_first():
    """The column reading of Q7 (docs/quadruped.md): with the walk's stiffnesses or
    the trot's angles of attack swapped (fore first), no gait within the box."""
    from gaitatlas.models.quadruped_aoa.named import Q7_FREE

    for name, a, b in (("horse-walk", "k_H", "k_F"), ("horse-trot", "alpha_LH", "alpha_LF")):
        pattern, state, pos, params = Q7_ROWS[name]
        swapped = dict(params)
        if a == "k_H":
            swapped["k_H"], swapped["k_F"] = params["k_F"], params["k_H"]
        else:
            for h, f in (("alpha_LH", "alpha_LF"), ("alpha_RH", "alpha_RF")):
                swapped[h], swapped[f] = params[f], params[h]
        g = HORSE_GAITS[name]
        pm = PoincareMap(MODEL, pattern, swapped)
        opts = NearestOptions(free_params=Q7_FREE, unknown_states=g.unknown_states)
        try:
            gait, _ = find_nearest(MODEL, pattern, g.guess(pm.keys), swapped, opts, pmap=pm)
            ok = gait.solution.converged
        except Exception:           # noqa: BLE001 - the map is undefined there: no gait
            ok = False
        assert not ok, name
        # ... and with the hind-first reading it does converge (the named gait)
        pm = PoincareMap(MODEL, pattern, params)
        gait, _ = find_nearest(MODEL, pattern, g.guess(pm.keys), params, opts, pmap=pm)
        assert gait.solution.converged


#: regression pins of the horse gaits (measured from this code, docs/quadruped.md):
#: speed, largest |multiplier|
HORSE_PINS = {"horse-walk": (0.2551, 4.612), "horse-tolt": (0.8130, 73.45),
              "horse-trot": (0.5590, 6.050)}


@pytest.mark.parametrize("name", sorted(HORSE_PINS))
def test_horse_regression_pins(horse_cli, name):
    speed, mu_max = HORSE_PINS[name]
    out = horse_cli[name]
    assert out["speed"] == pytest.approx(speed, abs=2e-4)
    assert max(abs(complex(*m)) for m in out["multipliers"]) == pytest.approx(mu_max, rel=0.01)
