"""``benchmarks/fuzz.py`` with a small count (issue 18, item 1): random strides
through the engine, their invariants, a subset against the ``solve_ivp``
oracle; and the checks themselves can fail (a dropped event is reported as a
missed crossing, a wrong parameter as an oracle mismatch)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from conftest import load_script


@pytest.fixture(scope="module")
def fuzz():
    return load_script("benchmarks/fuzz.py", "gaitatlas_bench_fuzz")


@pytest.mark.parametrize("model, n, n_oracle", [("hopper", 40, 8), ("biped", 40, 8)])
def test_random_strides_keep_their_invariants_and_agree_with_the_oracle(fuzz, model, n, n_oracle):
    rep = fuzz.Fuzzer(model, seed=7).run(n, n_oracle)
    assert rep.strides == n and rep.oracle == n_oracle
    assert rep.crashes == 0, rep.violations
    assert rep.violations == [], rep.violations[:3]
    assert rep.mismatches == [], rep.mismatches[:3]
    # the strides reached their section mostly, and were checked
    assert rep.outcomes["ok"] >= n // 2, rep.outcomes
    assert 0 < rep.worst["guard"] <= fuzz.GUARD_TOL and rep.worst["energy"] <= fuzz.ENERGY_TOL
    assert rep.worst["oracle_dz"] <= fuzz.STATE_TOL


def test_a_dropped_event_is_a_missed_crossing_and_a_guard_off_its_surface(fuzz):
    f = fuzz.Fuzzer("hopper", seed=1)
    m = f.pmap("hop", 1e-10)
    z = m.vector({"yd": -1.0, "xd": 0.3, "alpha_leg": 0.1})
    tr = m.trajectory(z, dt_out=0.005)
    assert f.invariants(m, tr) == []
    # without its first event the guard's sign change is left between samples
    t_e, t_next = tr.events[0].t, tr.events[1].t
    keep = tr.t != t_e
    cut = dataclasses.replace(tr, t=tr.t[keep], y=tr.y[keep], z=tr.z[keep].copy(), events=tr.events[1:])
    # the discrete state as if the event never fired, up to the next event
    cut.z[cut.t < t_next] = tr.z[np.flatnonzero(tr.t < t_e)[-1]]
    kinds = {k for k, _ in f.invariants(m, cut)}
    assert "missed" in kinds
    # an event logged at a time where its guard is not zero
    shifted = dataclasses.replace(tr, events=[dataclasses.replace(tr.events[0], t=float(tr.t[3]))] + tr.events[1:])
    assert "guard" in {k for k, _ in f.invariants(m, shifted)}


def test_an_energy_drift_planted_in_one_sample_is_seen_and_one_below_the_tolerance_is_not(fuzz):
    """The compiled trajectory check (bound per model, fuzz._checker) sees
    an energy change put into one sample mid-stride, by its size: 10 times
    ENERGY_TOL (relative to the stride's energy) flagged, half of it not."""
    f = fuzz.Fuzzer("hopper", seed=1)
    m = f.pmap("hop", 1e-10)
    z = m.vector({"yd": -1.0, "xd": 0.3, "alpha_leg": 0.1})
    tr = m.trajectory(z, dt_out=0.005)
    assert f.invariants(m, tr) == []
    i = len(tr.t) // 2
    e0 = f.mod.energy(tr.y[0], tr.z[0], m.p)
    tol = fuzz.ENERGY_TOL * max(1.0, abs(e0))
    v = list(m.spec.state_names).index("xd")
    found = {}
    for factor in (10.0, 0.5):
        y = tr.y.copy()
        # kinetic energy xd^2 / 2 (M = 1): xd -> xd + dv changes E by xd dv + dv^2 / 2
        xd = y[i, v]
        dv = -xd + np.sign(xd) * np.sqrt(xd * xd + 2 * factor * tol)
        y[i, v] += dv
        de = f.mod.energy(y[i], tr.z[i], m.p) - f.mod.energy(tr.y[i], tr.z[i], m.p)
        assert de == pytest.approx(factor * tol, rel=1e-3)
        found[factor] = [k for k, _ in f.invariants(m, dataclasses.replace(tr, y=y))]
    assert found == {10.0: ["energy"], 0.5: []}, found
    assert f.report.worst["energy"] == pytest.approx(10.0 * tol, rel=1e-3)


def test_the_oracle_s_compiled_guard_table_gives_what_the_per_event_guards_gave(monkeypatch):
    """The oracle's scan for crossings hidden inside one step (scipy #9228)
    evaluates every guard at every sample of every step in one compiled
    pass (reference._guard_table); before, a Python call per sample and
    active event. The same strides with the table built the old way, one
    ``events`` call from Python per sample on the dense output's column:
    bitwise the same runs, the hidden crossing of the double-crossing case
    found in both (and its events those of the engine)."""
    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.hybrid import reference

    def per_sample(events, T, Y, z, p, ne):
        out = np.empty((T.size, ne))
        g = np.empty(ne)
        for i in range(T.size):
            events(T[i], Y[:, i], z, p, g)
            out[i] = g
        return out

    hidden = []
    scan = reference._hidden_crossings

    def counted(*a, **kw):
        r = scan(*a, **kw)
        hidden.append(bool(r))
        return r

    cases = [FOUND[k] for k in sorted(FOUND)]
    runs = {}
    for how in ("compiled", "per sample"):
        with monkeypatch.context() as mp:
            mp.setattr(reference, "_hidden_crossings", counted)
            if how == "per sample":
                mp.setattr(reference, "_guard_table", per_sample)
            hidden.clear()
            out = []
            for pattern, z, params in cases:
                m = PoincareMap("biped", pattern, params, rtol=1e-12, atol=1e-12)
                y, d = m.full_state(np.array(z))
                se, sc = m.kernel.section_stop(m.cfg)
                out.append(reference.reference_integrate(m.spec, y, d, m.p, t_max=m.t_max, rtol=1e-12,
                                                         atol=1e-12, stop_event=se, stop_count=sc,
                                                         max_events=m.max_events))
            runs[how] = (out, list(hidden))
    (a, ha), (b, hb) = runs["compiled"], runs["per sample"]
    assert ha == hb and sum(ha) >= 1
    for ra, rb in zip(a, b):
        assert ra[:3] == rb[:3] and ra[5] == rb[5]
        assert np.array_equal(ra[3], rb[3]) and np.array_equal(ra[4], rb[4])
    double = sorted(FOUND).index("double crossing within one oracle step")
    names = [PoincareMap("biped", FOUND["double crossing within one oracle step"][0]).spec.event_names[k]
             for _, k in a[double][5]]
    assert names == ["liftoff_r", "arm_l", "touchdown_l"], names


def test_the_oracle_comparison_sees_a_different_stride(fuzz):
    f = fuzz.Fuzzer("hopper", seed=1)
    m = f.pmap("hop", fuzz.ORACLE_RTOL)
    z = m.vector({"yd": -1.0, "xd": 0.3, "alpha_leg": 0.1})
    r = m(z)
    assert f.against_oracle(m, z, r) == ""
    other = m.with_params({"k_leg": 21.0})
    assert "end states differ" in f.against_oracle(other, z, r) or "event times" in f.against_oracle(other, z, r)


def test_the_script_ends_with_its_counts(fuzz, capsys):
    assert fuzz.main(["--strides", "5", "--oracle", "1", "--models", "hopper"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == "strides=5 crashes=0 mismatches=0"


def test_a_run_resumed_from_a_checkpoint_draws_and_counts_what_an_uninterrupted_one_does(fuzz):
    """A long run accumulated over sessions (--checkpoint): going on from the
    state saved at stride 17 of 40 (as after a kill) gives the report of the
    uninterrupted run, every count, outcome, finding and largest deviation."""
    full = fuzz.Fuzzer("hopper", seed=3).run(40, 8)
    f = fuzz.Fuzzer("hopper", seed=3)
    saved = {}
    f.run(40, 8, checkpoint=lambda i: saved.setdefault(i, json.loads(json.dumps(f.state()))), every=0.0)
    assert 17 in saved and 40 in saved
    g = fuzz.Fuzzer("hopper", seed=3)
    assert g.restore(saved[17]) == 17 and g.report.strides == 17
    rep = g.run(40, 8, start=17)
    assert dataclasses.asdict(rep) == dataclasses.asdict(full)
    assert rep.strides == 40 and rep.oracle == 8


def test_the_script_goes_on_from_its_checkpoint_file_and_refuses_another_run_s(fuzz, tmp_path, capsys):
    ck = tmp_path / "ck.json"
    args = ["--strides", "6", "--oracle", "1", "--models", "hopper", "--checkpoint", str(ck)]
    assert fuzz.main(args) == 0
    first = capsys.readouterr().out.strip().splitlines()
    assert first[-1] == "strides=6 crashes=0 mismatches=0"
    data = json.loads(ck.read_text())
    seg = data["models"]["hopper"]["segments"]
    assert [(s["from"], s["to"]) for s in seg] == [(0, 6)] and seg[0]["code"] == fuzz.code_fingerprint()
    # complete: reported from the file, nothing run again
    assert fuzz.main(args) == 0
    again = capsys.readouterr().out
    assert "going on from" in again and again.strip().splitlines()[-1] == first[-1]
    assert json.loads(ck.read_text())["models"]["hopper"]["segments"] == seg
    # other arguments, or (for a run not complete) other code: one error line, exit 2, the file kept
    before = ck.read_bytes()
    assert fuzz.main(args[:1] + ["7"] + args[2:]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and ck.read_bytes() == before
    data["models"]["hopper"]["args"]["strides"] = 7
    data["models"]["hopper"]["segments"][0]["code"] = "0" * 16
    ck.write_text(json.dumps(data))
    assert fuzz.main(args[:1] + ["7"] + args[2:]) == 2
    assert "--allow-code-change" in capsys.readouterr().err
    assert fuzz.main(args[:1] + ["7"] + args[2:] + ["--allow-code-change"]) == 0
    out = capsys.readouterr().out
    assert "going on from" in out and out.strip().splitlines()[-1].startswith("strides=7 ")
    seg = json.loads(ck.read_text())["models"]["hopper"]["segments"]
    assert [(s["from"], s["to"], s["code"]) for s in seg] == [(0, 6, "0" * 16), (6, 7, fuzz.code_fingerprint())]


# --- regressions: every mismatch the fuzzing found ---------------------------------

#: (pattern, z, params) of strides on which engine and oracle once disagreed
FOUND = {
    # the swing foot rises 1e-3 above the ground for 0.09 inside one long
    # ballistic step: scipy saw no sign change and missed arm_l and the
    # touch-down (scipy #9228), reporting a fall; the oracle now samples each
    # step's dense output (the engine was right)
    "double crossing within one oracle step": (
        "symmetric-single-stance",
        [-0.02098441048920171, -0.128764756022002, -0.08497938933104371, -0.03891508931371848,
         0.061339181744429844],
        {"k_leg": 29.367135865993866, "omega_swing": 1.5792167253350422}),
    # arm_l and liftoff_r 2e-10 apart: the oracle groups them (simultaneous
    # within 1e-9, listed by index), the engine lists them by time
    "near-simultaneous events listed in another order": (
        "symmetric-single-stance",
        [-2.060462082113321e-05, -0.7500123617623472, -1.5797067978136708e-05, 1.2784496189081391e-05,
         -1.5126503112296906e-05], {}),
    "near-simultaneous lift-offs 1e-9 apart": (
        "asymmetric-double-stance",
        [2.347294114146453e-05, -0.7500234266093363, 1.2733332892972245e-05, -1.9249826771393726e-05], {}),
    # the oracle logs touchdown_r simultaneous with the terminal touchdown_l
    "a simultaneous event after the terminal one": (
        "symmetric-single-double-stance",
        [-0.0003634458305166847, -0.04994386160680067, -0.000273089381229067, -0.0003087051682066772], {}),
}


@pytest.mark.parametrize("case", sorted(FOUND))
def test_strides_the_fuzzing_found_agree_with_the_oracle(fuzz, case):
    pattern, z, params = FOUND[case]
    f = fuzz.Fuzzer("biped")
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params(params)
    z = np.array(z)
    r = m(z)
    assert r.outcome.ok, r.outcome.reason
    assert f.against_oracle(m, z, r) == ""


def test_the_oracle_finds_a_crossing_that_comes_back_within_one_step():
    from gaitatlas.hybrid.reference import reference_poincare_map
    from gaitatlas.gaits.poincare import PoincareMap

    pattern, z, params = FOUND["double crossing within one oracle step"]
    m = PoincareMap("biped", pattern, params, rtol=1e-12, atol=1e-12)
    z_ref, t_ref, status, scode, log = reference_poincare_map(m, np.array(z))
    names = [m.spec.event_names[k] for _, k in log]
    assert names == ["liftoff_r", "arm_l", "touchdown_l"], names
    r = m(np.array(z))
    assert np.max(np.abs(r.z - z_ref)) <= 1e-9 and abs(r.time - t_ref) <= 1e-9


def test_an_event_8e_9_after_the_terminal_one_is_not_cut_off_by_the_oracle(fuzz):
    """arm_l crosses 8.2e-9 after liftoff_r (an independent integration: its
    guard is -4.1e-10 at the lift-off and 0 at the engine's arm_l time); the
    oracle used to fire it with the lift-off (|g| <= 1e-9 then), the engine
    fires it on its own. Now both do."""
    pattern = "symmetric-single-stance"
    z = np.array([4.005479168355816e-06, -0.05002204314270684, -9.756565427693791e-06,
                  1.5060167734796377e-05, -2.1910343984714775e-05])
    f = fuzz.Fuzzer("biped")
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params({"omega_swing": 3.316924235798748})
    r = m(z)
    assert f.against_oracle(m, z, r) == ""
    tr = m.trajectory(z, dt_out=0)
    assert [e.name for e in tr.events] == ["liftoff_r", "arm_l", "touchdown_l"]
    assert 5e-9 < tr.events[1].t - tr.events[0].t < 1.2e-8


#: strides on which a swing leg driven by negative damping (B9) spun at
#: thousands of radians per time unit before landing: the engine's samples
#: aliased its foot-height guard and it missed touch-downs (fuzzing, seed 0)
SPINNING = {
    "biped, running, zeta -0.93": (
        "biped", "symmetric-single-stance",
        [0.01677683290459856, -2.1539791731114026, -0.00478654373412623, 0.0005445331081402958,
         -0.010194106202423898],
        {"k_leg": 20.0, "omega_swing": 2.23606797749979, "zeta_swing": -0.9316415905546558}),
    "biped, hopping, zeta -0.84": (
        "biped", "asymmetric-double-stance",
        [0.06104964412422851, -2.4320864051750886, 0.04639760697357421, 0.059611145605468874],
        {"k_leg": 27.92309689614615, "omega_swing": 2.23606797749979, "zeta_swing": -0.8374994042557451}),
    "pairs, bounding, zeta -0.58": (
        "quadruped_pairs", "bounding",
        [0.0036524676615118244, 2.1482807091823104, -0.0023350417904017136, 0.0014510219790866545,
         0.0012973002141710096, 0.0008774970894989189],
        {"k_leg": 33.88530578936222, "omega_swing": 3.881510410177216, "J": float("inf"), "l_b": 0.5,
         "zeta_swing": -0.580025758771904}),
}


@pytest.mark.parametrize("case", sorted(SPINNING))
def test_a_swing_leg_that_swings_over_its_hip_ends_the_stride_as_a_failure(fuzz, case):
    """docs/models.md B11: the stride fails with its reason once |α| reaches π,
    before the leg spins fast enough to alias the guards; the oracle agrees
    (same failure, same events), and the trajectory up to it keeps every
    invariant."""
    model, pattern, z, params = SPINNING[case]
    f = fuzz.Fuzzer(model)
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params(params)
    z = np.array(z)
    r = m(z)
    assert not r.outcome.ok and "swung over" in r.outcome.reason, r.outcome.reason
    assert f.against_oracle(m, z, r) == ""
    tr = m.trajectory(z, dt_out=0.01)
    assert f.invariants(m, tr) == []
    a = [k for k in m.spec.state_names if k.startswith("alpha_")]
    last = tr.y[-1][[m.spec.state_names.index(k) for k in a]]
    assert np.max(np.abs(last)) == pytest.approx(np.pi, abs=1e-8)


def test_a_leg_made_ready_with_its_foot_below_the_ground_does_not_land_with_another_event(fuzz):
    """quadruped_aoa (fuzzing, 2·10⁵ strides): RF becomes ready (its swing
    timer ends) with its joint already 0.126 below its touch-down height; a
    touch-down fires only on a downward crossing (docs/models.md Q3), so it
    must not land. The engine used to fire it with the next group (RH's swing
    timer, 0.64 later) because its guard had a root later in that long step
    and sat on the firing side at the group: the foot landed 0.06 below the
    ground, and the energy jumped. Now it stays ready, the trunk falls, and
    engine and oracle agree."""
    case = {"pattern": "asymmetric-1133",
            "z": [0.401395599810015, 1.0123090325261483, 0.16204418140104052, -0.06615952107221845,
                  0.33680540222071365, -0.007503355409158541],
            "params": {"l_a": 5.357707206012697, "j": 0.6417845436954124, "k_F": 20.0, "k_H": 26.183446755720908,
                       "alpha_LH": 0.22880838739472575, "alpha_RH": 0.09, "alpha_LF": -0.8161946926111375,
                       "alpha_RF": 0.11, "d_COM": 0.156800491775146, "t_swing": 0.7560521965894786}}
    f = fuzz.Fuzzer("quadruped_aoa")
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    z = np.array(case["z"])
    r = m(z)
    assert not r.outcome.ok and "fell" in r.outcome.reason, r.outcome.reason
    assert f.against_oracle(m, z, r) == ""
    tr = m.trajectory(z, dt_out=0.004)
    assert f.invariants(m, tr) == []
    names = [e.name for e in tr.events]
    assert "swingover_RF" in names and "touchdown_RF" not in names, names


def test_a_flight_that_lands_both_legs_at_once_chatters_and_ends_the_stride(fuzz):
    """biped_slip (fuzzing, 2·10⁵ strides, the one mismatch of session 9): a
    walker thrown backward into a flight lands with both feet at once (both
    legs share the touch-down height cos α0). The touch-down leg lengthens at
    once (the COM moves away from the foot: dl/dt = −ẋ sin α0 + ẏ cos α0 > 0,
    checked here from the state), so by the model's rules it lifts off at
    once into a flight, which makes the other leg ready on its surface and
    moving down, which lands and lifts off, ... without end at one instant
    (docs/models.md §1, biped_slip §3 Decision 1). Engine and oracle used to
    cut that chain at different lengths (10 and 5 events) and go on with
    different legs in stance, then disagreed on when the walker fell. A run
    whose events re-fire after MAX_IMMEDIATE follow-up groups now ends with
    the status CHATTER, in both, at the same instant and after the same
    events."""
    from gaitatlas.hybrid.status import CHATTER, MAX_IMMEDIATE

    case = {"pattern": "walking", "z": [0.29966998393221245, 0.9598111650524732, 2.576887185796049e-05],
            "params": {"k_leg": 16.158135130742338, "alpha0": 0.6726997988831644, "dalpha_l": 0.0}}
    f = fuzz.Fuzzer("biped_slip")
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    z = np.array(case["z"])
    r = m(z)
    assert r.outcome.status == CHATTER and "chatter" in r.outcome.reason, r.outcome
    assert f.against_oracle(m, z, r) == ""
    run = f._oracle_run(m, z, m.rtol, m.atol)
    assert run[0] == CHATTER
    tr = m.trajectory(z, dt_out=0.01)
    names = [e.name for e in tr.events]
    # the stride up to the flight, then the chain: the group and MAX_IMMEDIATE follow-ups
    assert names[:4] == ["touchdown_l", "liftoff_r", "liftoff_l", "apex"], names
    assert names[4:] == ["touchdown_r", "liftoff_r", "touchdown_l", "liftoff_l", "touchdown_r"], names
    assert len(names) - 4 == MAX_IMMEDIATE + 1
    assert len({e.t for e in tr.events[4:]}) == 1
    assert [tt for tt, _ in run[5][4:]] == pytest.approx([tr.events[4].t] * 5, abs=1e-8)
    # why: both feet at the ground, the COM falling backward and away from the feet
    a0 = case["params"]["alpha0"]
    x, y, xd, yd = tr.y[-1]
    assert y == pytest.approx(np.cos(a0), abs=1e-10) and xd < 0 and yd < 0
    assert -xd * np.sin(a0) + yd * np.cos(a0) > 0.04
    assert f.invariants(m, tr) == []


def test_a_leg_armed_below_the_ground_lands_when_it_comes_back_within_one_long_step(fuzz):
    """quadruped_aoa (fuzzing, session 10, 9·10⁴ strides: an oracle mismatch):
    RF is made ready (swingover_RF, t = 0.805) with its joint below its
    touch-down height (0.1 below at t = 1.33), so by Q3 it waits; at t = 1.835 it comes back above
    the height (by 2e-3) and crosses down again at t = 1.9644, a real
    touch-down. The engine's step from 1.81 to 2.41 (cut at swingover_LF) had
    the guard beyond its surface at every sample and missed the return: it
    reported a fall at t = 3.68 where the oracle, consistent with itself at
    rtol 1e-11 … 1e-13, lands RF and ends the map (a broken footfall
    sequence). The engine now searches each sample interval of an event armed
    beyond its surface for the dip back; engine and oracle agree, and the
    trajectory's guard has its sign change at the engine's touch-down."""
    case = {"pattern": "asymmetric-3323",
            "z": [1.4919988030613336, 0.9640383823529951, 0.27280097073409354, -0.0510702772580702,
                  0.13121847223324545, 0.23003130188240065, 0.3601646760321496, 0.3910726563767499],
            "params": {"l_a": 1.0, "j": 0.6002140309034757, "k_F": 19.61846089354973, "k_H": 15.904176180674257,
                       "alpha_LH": 0.34, "alpha_RH": 0.22, "alpha_LF": 0.42, "alpha_RF": 0.2855328129521977,
                       "d_COM": 0.7362971230972315, "t_swing": 0.8053251804200078}}
    f = fuzz.Fuzzer("quadruped_aoa")
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    z = np.array(case["z"])
    r = m(z)
    assert "fell" not in r.outcome.reason and r.outcome.section_code > 0, r.outcome
    assert f.against_oracle(m, z, r) == ""
    tr = m.trajectory(z, dt_out=0.002)
    assert f.invariants(m, tr) == []
    ev = {e.name: e.t for e in tr.events}
    assert ev["touchdown_RF"] == pytest.approx(1.9644114125, abs=1e-8)
    # independently of the engine's event: RF's guard on the recorded samples,
    # below its surface from swingover_RF, above it for a while, then down
    mod = f.mod
    k = m.spec.event_names.index("touchdown_RF")
    g = np.empty(mod.N_EVENTS)
    vals = []
    for tt, yy, zz in zip(tr.t, tr.y, tr.z):
        if ev["swingover_RF"] < tt < ev["touchdown_RF"]:
            mod.events(tt, yy, zz, m.p, g)
            vals.append((tt, g[k]))
    above = [tt for tt, v in vals if v > 0]
    assert vals[0][1] < 0 and min(v for _, v in vals) < -0.1 and 1.8 < min(above) and max(above) < ev["touchdown_RF"]
    assert max(v for _, v in vals) == pytest.approx(2.07e-3, abs=1e-4)


def _one_step_crossing(f, m, z, after: str, event: str, h: float) -> float:
    """The time the kernel's crossing search finds for ``event`` in one RK
    step of size h taken from the state at event ``after`` of the stride
    from z (the samples and dense output exactly as the engine makes them)."""
    mod, K = f.mod, m.kernel
    tr = m.trajectory(z, dt_out=-1)
    t_after = {e.name: e.t for e in tr.events}[after]
    i0 = max(i for i, tt in enumerate(tr.t) if abs(tt - t_after) < 1e-9)
    t0, y0, z0 = tr.t[i0], tr.y[i0].copy(), tr.z[i0].copy()
    n, ne, k = y0.size, mod.N_EVENTS, m.spec.event_names.index(event)
    dirs = np.zeros(ne, np.int64)
    mod.directions(z0, m.p, dirs)
    f0 = np.empty(n)
    mod.rhs(t0, y0, z0, m.p, f0)
    Kb, F = np.zeros((K.N_STAGES + 4, n)), np.zeros((7, n))
    y1, f1, ytmp, kbuf, ybuf = (np.empty(n) for _ in range(5))
    K._rk_step(t0, y0, f0, h, z0, m.p, Kb, y1, f1, ytmp, kbuf)
    K._dense_coefficients(t0, y0, y1, f0, f1, h, z0, m.p, Kb, F, ytmp, kbuf)
    ns = K.N_SAMPLES
    G, gbuf = np.empty((ns + 2, ne)), np.empty(ne)
    mod.events(t0, y0, z0, m.p, G[0])
    mod.events(t0 + h, y1, z0, m.p, G[ns + 1])
    for j in range(1, ns + 1):
        K._dense_eval(F, y0, j / (ns + 1.0), ybuf)
        mod.events(t0 + h * j / (ns + 1.0), ybuf, z0, m.p, G[j])
    th = K._find_crossing(k, G, F, y0, t0, h, z0, m.p, ybuf, gbuf, float(dirs[k]), 2e-12,
                          np.zeros((2, ne)), np.zeros(2, np.int64), 0)
    return t0 + th * h


def test_a_touch_down_undone_early_in_a_long_step_is_not_hidden_by_a_later_crossing(fuzz):
    """quadruped_aoa (fuzzing, session 10, 3.9·10⁵ strides: an invariant
    violation of a failed stride): after swingover_LF (t = 1.8017) the
    trunk flies and the engine takes one long step (h ≈ 1.7 or more, the
    flight is nearly a polynomial). RF's foot, 8.5e-3 above the ground at the
    step's start, dips 0.012 below it near t = 1.93 and rises again; the
    samples of the step all lie above the ground up to a later sign change
    near its end. The engine used to take that later sign change as the
    step's first crossing (and then a different event cut the step), so RF
    never landed and the stride fell. Now each maximum of the signed guard
    below the surface is searched in time order before a later sign change:
    RF lands at t = 1.8331, as the oracle says, at rtol 1e-10 as at 1e-12."""
    case = {"pattern": "asymmetric-3323",
            "z": [1.5204761123805535, 0.9835324149066731, 0.2584987830992259, -0.014805786183012752,
                  0.12947831371365218, 0.2056638303225273, 0.3941112249120908, 0.4268904155384645],
            "params": {"l_a": 1.0, "j": 0.34206264251056323, "k_F": 12.54, "k_H": 12.02,
                       "alpha_LH": -1.1915454848250409, "alpha_RH": 0.8179293810971062,
                       "alpha_LF": -0.6803192191376509, "alpha_RF": -1.3323353274931158, "d_COM": 0.53,
                       "t_swing": 0.7572356086574833}}
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    for rtol in (1e-10, fuzz.ORACLE_RTOL):
        m = f.pmap(case["pattern"], rtol).with_params(case["params"])
        r = m(z)
        assert "fell" not in r.outcome.reason, (rtol, r.outcome)
        tr = m.trajectory(z, dt_out=max(r.time / fuzz.SAMPLES, m.t_max / 2e5))
        assert f.invariants(m, tr) == [], rtol
        ev = {e.name: e.t for e in tr.events}
        assert ev["touchdown_RF"] == pytest.approx(1.8331023801, abs=1e-8), rtol
    assert f.against_oracle(m, z, r) == ""
    # the kernel's crossing search on that long step, for a range of step sizes
    for h in (0.3, 1.0, 1.7, 3.0):
        t = _one_step_crossing(f, m, z, "swingover_LF", "touchdown_RF", h)
        assert t == pytest.approx(1.83310238, abs=1e-7), h


#: biped_slip's steep running landings that drift in energy (session 10's one, then session 11's five
#: of 4.6·10⁵ strides: 2.6e-7 … 3.7e-7, alpha0 = 1.125 … 1.134, then session 13's four new ones of
#: 10⁶: alpha0 up to 1.139, k_leg up to 13.2), all of one class
STEEP_LANDINGS = [
    ([1.7899438764138944, 1.0000110806602713], 12.671273283491228, 1.1314142791631472),
    ([1.79004408716767, 1.0000590657577524], 12.952427186976783, 1.1341927335445563),
    ([1.7864710538518906, 0.996357079829214], 12.818926071106642, 1.1292221792215418),
    ([1.7900078812982394, 0.9999824944021932], 12.552284053143964, 1.128743888874677),
    ([1.7897899714076344, 0.9992768016458936], 12.767849907151959, 1.1260383121954247),
    ([1.7893101641025944, 1.000761427974088], 12.742209613236055, 1.1253114708137613),
    # session 13's 10⁶ strides (seed 0): 5 drifts 2.8e-7 … 5.1e-7, one of them (1.78994…) above
    ([1.789991758463969, 1.0000298902357005], 12.681352125855312, 1.1255130385462588),
    ([1.795924849870246, 0.9603113772685442], 12.835968310849854, 1.1390502305297865),
    ([1.8383611092057577, 1.0260117651253922], 13.157609000658024, 1.1237457133775506),
    ([1.7898888092084275, 1.0000818238360956], 12.867376039921677, 1.1292778880556373),
]


@pytest.mark.parametrize("z, k_leg, alpha0", STEEP_LANDINGS)
def test_an_energy_drift_on_a_steep_landing_that_falls_is_step_size_error_not_an_event(fuzz, z, k_leg, alpha0):
    """biped_slip (fuzzing, session 10, 10⁶ strides with the invariants of
    failed strides checked too): 5 strides drifted 2.8e-7 … 5.1e-7 in energy
    (the fuzzer's bound is 1e-7), all running strides landing with the leg
    65° from the vertical (α0 ≈ 1.13) and falling at once. Classified, not
    fixed: the engine takes 8 steps for the whole stride at rtol 1e-10 and
    its error estimate passes a step through the stance that loses 3e-7; at
    rtol 1e-11 and 1e-12 the drift is below 1e-9, with the same events and
    the same fall time (to 1e-8) — step-size control, not event location.
    This pins that classification (it fails if the drift at 1e-10 goes away,
    or if a tighter tolerance changes the events)."""
    case = {"pattern": "running", "z": z, "params": {"k_leg": k_leg, "alpha0": alpha0, "dalpha_l": 0.0}}
    f = fuzz.Fuzzer("biped_slip")
    z = np.array(case["z"])
    runs = {}
    for rtol in (1e-10, 1e-11, 1e-12):
        m = f.pmap(case["pattern"], rtol).with_params(case["params"])
        r = m(z)
        tr = m.trajectory(z, dt_out=max(r.time / fuzz.SAMPLES, m.t_max / 2e5))
        e = np.array([f.mod.energy(tr.y[i], tr.z[i], m.p) for i in range(len(tr.t))])
        runs[rtol] = (r.outcome.reason, [ev.name for ev in tr.events], r.time, float(np.max(np.abs(e - e[0]))))
    assert {v[0] for v in runs.values()} == {"fell (COM hit the ground)"}
    assert all(v[1] == ["touchdown_r", "fall"] for v in runs.values())
    assert max(v[2] for v in runs.values()) - min(v[2] for v in runs.values()) < 1e-7
    assert runs[1e-10][3] > fuzz.ENERGY_TOL                      # the violation the fuzzing reported
    assert runs[1e-11][3] < 1e-9 and runs[1e-12][3] < 1e-9       # and it is the step size's


def _event_samples(f, m, tr, name):
    """|guard| of event ``name`` at every sample at its time, in order."""
    ev = [e for e in tr.events if e.name == name][0]
    g = np.empty(f.mod.N_EVENTS)
    out = []
    for q in np.flatnonzero(tr.t == ev.t):
        f.mod.events(ev.t, tr.y[q], tr.z[q], m.p, g)
        out.append(abs(float(g[ev.index])))
    return ev, out


def test_an_overswing_of_a_fast_driven_leg_is_fired_on_its_surface_the_interpolant_is_not(fuzz):
    """quadruped_swing (fuzzing, session 10, 2·10⁵ strides, its first run):
    a swing-over guard seemed 1.07e-8 off its surface (the bound is 1e-8) at
    rtol 1e-10: LH driven by negative damping (ζ = −0.86) at 11.7 rad per
    time unit, 5.6 time units into the run. Session 12: the state the engine
    fires the event at is on its surface to 1e-12 (2.9e-15); the 1.07e-8 was
    the *dense sample* the old resampling (T/400) put at the run's end, the
    event's own time, where the 7th-order interpolant's root lies 9e-10
    later; the invariants took that sample for the event's state. Now the
    engine records dense samples up to, not at, an event's polished time
    (docs/engine.md), and the fuzzer's resampling leaves T out
    (fuzz.sample_dt): every invariant holds either way; at rtol 1e-12 too,
    and the oracle agrees."""
    case = {"pattern": "bounding",
            "z": [4.638476331152062e-05, 1.7999714424485385, -5.8914101297971e-05, 1.5654129499598246e-05,
                  -2.7374345875342144e-06, -1.0396751772974608e-05, 3.595285993545284e-05,
                  3.808944760084362e-05, 1.653316929783784e-05, 5.180841933529424e-05],
            "params": {"k_leg": 10.0, "omega_swing": 2.23606797749979, "J": float("inf"),
                       "l_b": 0.8519857077216632, "zeta_swing": -0.8602757674540538}}
    f = fuzz.Fuzzer("quadruped_swing")
    z = np.array(case["z"])
    m = f.pmap(case["pattern"], 1e-10).with_params(case["params"])
    r = m(z)
    assert "swung over" in r.outcome.reason
    old = m.trajectory(z, dt_out=max(r.time / fuzz.SAMPLES, m.t_max / 2e5))
    ev, gs = _event_samples(f, m, old, "overswing_LH")
    # a grid sample falls on T (the old resampling): the trajectory holds the
    # event's state there, before and after the handler, not the interpolant's
    # (the engine records dense samples up to, not at, the polished time), in
    # time order
    assert abs(ev.t - r.time) == 0.0 and len(gs) == 2 and gs[0] <= 1e-12
    assert np.all(np.diff(old.t) >= 0.0)
    assert f.invariants(m, old) == []
    new = m.trajectory(z, dt_out=fuzz.sample_dt(m, r))
    assert _event_samples(f, m, new, "overswing_LH")[1][0] <= 1e-12
    assert f.invariants(m, new) == []
    m12 = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    r12 = m12(z)
    assert abs(r12.time - ev.t) < 5e-8     # the integration's own error (1.5e-8) over 5.6 time units
    assert f.invariants(m12, m12.trajectory(z, dt_out=fuzz.sample_dt(m12, r12))) == []
    assert f.against_oracle(m12, z, r12) == ""


def test_a_leg_armed_below_the_ground_that_comes_back_in_a_flight_lands_at_rtol_1e_10(fuzz):
    """quadruped_aoa (fuzzing, session 10, the one violation in 10⁶ strides
    with every fix above; fixed in session 11): RH, armed with its foot
    below its touch-down height, comes back above it and crosses down at
    t = 3.6001 (the oracle, and the engine at rtol 1e-12). At rtol 1e-10 the
    engine's step from t = 2.8039 (swingover_LF) is one long flight step
    (the flight is a polynomial, so DOP853's error control lets it grow) and
    RH's signed guard s, 0.0166 beyond the surface at its start, first rises
    (ds/dt = 6e-4 there: a maximum right after the step's start), then dips
    to -0.004 and crosses again before the first sample, which is 0.0194
    beyond it. The search for an armed-beyond event's dip back looked in the
    first sample interval only where s falls into the step, so from h ≈ 3.8
    on (the first sample above the start) it was missed and the stride broke
    its footfall sequence. Now an edge interval whose samples come within
    the screening margin of _near_surface is searched whatever its edge
    slope says. Checked on the whole stride and on the kernel's crossing
    search for step sizes 0.96 … 30 (every one finds t = 3.6000747494)."""
    case = {'model': 'quadruped_aoa', 'pattern': 'asymmetric-3323', 'z': [1.500294218521592, 0.9684192447910192, 0.25708101542512246, -0.023841470886982383, 0.14548853509847814, 0.2574301882961916, 0.38076406625248016, 0.37306666472504246], 'params': {'l_a': 0.7484401193819711, 'j': 0.2534321272657357, 'k_F': 12.54, 'k_H': 12.02, 'alpha_LH': 0.34, 'alpha_RH': 0.22, 'alpha_LF': 0.7335530684008837, 'alpha_RF': -0.18504561952238352, 'd_COM': 0.53, 't_swing': 0.81}}
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    m = f.pmap(case["pattern"], 1e-10).with_params(case["params"])
    r = m(z)
    tr = m.trajectory(z, dt_out=max(r.time / fuzz.SAMPLES, m.t_max / 2e5))
    assert f.invariants(m, tr) == []
    assert "touchdown_RH" in [e.name for e in tr.events]
    assert {e.name: e.t for e in tr.events}["touchdown_RH"] == pytest.approx(3.6000747494, abs=1e-8)
    # the kernel's crossing search on that long flight step, for a range of step sizes
    for h in (0.96, 2.0, 3.0, 3.7, 3.8, 4.0, 5.0, 8.0, 15.0, 30.0):
        t = _one_step_crossing(f, m, z, "swingover_LF", "touchdown_RH", h)
        assert t == pytest.approx(3.6000747494, abs=1e-8), h


def test_an_overswing_of_a_driven_leg_pair_is_fired_on_its_surface_the_interpolant_is_not(fuzz):
    """quadruped_pairs (fuzzing, session 11, 3.4·10⁵ strides, 3390 against the
    oracle: 0 oracle mismatches, 4 invariant violations, all of this kind):
    the front pair, driven by negative damping (ζ = −0.91), swings over its
    shoulder at 65 rad per time unit, 1.23 time units into a pronking
    stride; its guard seemed 3.65e-8 off its surface at rtol 1e-10. As
    quadruped_swing's above: that was the dense sample at the event's time
    (the interpolant's root 5.6e-10 later: |g| / |ġ|, ġ by central
    differences along the vector field, independent of the engine); the
    state the engine fires the event at is on its surface to 1e-12, and now
    it is the trajectory's only state at that time. Every invariant holds at
    rtol 1e-10, 1e-11 and 1e-12 (either resampling), the event time moves by
    less than 1e-10, and the oracle agrees."""
    case = {"pattern": "pronking",
            "z": [0.033013490488521605, 1.3345415779619154, -0.22020465117293372, -0.14870329347466008,
                  -0.20137217824335057, -0.06468536630009442],
            "params": {"k_leg": 14.534107215450586, "omega_swing": 2.23606797749979, "J": float("inf"),
                       "l_b": 0.12064257212034658, "zeta_swing": -0.9126853417662264}}
    f = fuzz.Fuzzer("quadruped_pairs")
    z = np.array(case["z"])
    times = {}
    for rtol in (1e-10, 1e-11, fuzz.ORACLE_RTOL):
        m = f.pmap(case["pattern"], rtol).with_params(case["params"])
        r = m(z)
        assert "swung over" in r.outcome.reason
        times[rtol] = r.time
        assert f.invariants(m, m.trajectory(z, dt_out=fuzz.sample_dt(m, r))) == [], rtol
        if rtol != 1e-10:
            continue
        tr = m.trajectory(z, dt_out=max(r.time / fuzz.SAMPLES, m.t_max / 2e5))
        assert f.invariants(m, tr) == []
        ev, gs = _event_samples(f, m, tr, "overswing_F")
        assert len(gs) == 2 and gs[0] <= 1e-12 and np.all(np.diff(tr.t) >= 0.0)
        i = [j for j, t in enumerate(tr.t) if t == ev.t][0]
        y, zz = tr.y[i].copy(), tr.z[i].copy()
        g, fy = np.empty(f.mod.N_EVENTS), np.empty(y.size)
        f.mod.rhs(ev.t, y, zz, m.p, fy)
        d = 1e-7
        f.mod.events(ev.t, y + d * fy, zz, m.p, g)
        gp = g[ev.index]
        f.mod.events(ev.t, y - d * fy, zz, m.p, g)
        rate = (gp - g[ev.index]) / (2 * d)
        f.mod.events(ev.t, y, zz, m.p, g)
        # a guard that fast: the bound 1e-8 on |g| is 1.5e-10 in time
        assert abs(g[ev.index]) <= 1e-12 and 50 < abs(rate) < 80
    assert max(times.values()) - min(times.values()) < 1e-10
    assert f.against_oracle(m, z, r) == ""


#: biped (fuzzing, session 11: 10⁶ strides, 10⁴ of them against the oracle): the 7 oracle mismatches,
#: all strides whose section state has the stance leg exactly at rest length (its lift-off guard
#: -1.1e-16, rounding) with the leg lengthening (ẏ0 = -0.02 … 0.09): the engine saw the sign change
#: and lifted the leg off 2e-15 after the start; the oracle counted a guard on its surface at a
#: (re)start as crossed already and kept the leg in stance, stretched, so the two strides parted.
#: docs/models.md M15 (session 12) says what such a start means: the lift-off crosses at t = 0 and,
#: its handler changing the state, fires there, in both integrators
START_ON_LIFTOFF = [
    ('symmetric-single-stance', [0.17671378934288443, 0.014477412687441696, -0.2019138392912447, -0.09014312038276563, -0.21199027194152456], {'k_leg': 20.0, 'omega_swing': 3.3826424875218915, 'zeta_swing': -0.6138797005149428}),
    ('symmetric-single-double-stance', [0.1420610528654447, 0.08435097575311463, -0.1708531229420227, 0.16773244149111077], {'k_leg': 38.93051225130812, 'omega_swing': 2.23606797749979, 'zeta_swing': -0.24891865527183288}),
    ('symmetric-single-stance', [0.20100025667112362, -0.020299709481448686, -0.1533523178144156, -0.008637349048770808, 0.09838837856624148], {'k_leg': 20.0, 'omega_swing': 2.23606797749979, 'zeta_swing': -0.5379143269962621}),
    ('asymmetric-double-stance', [-0.005144244463559803, 0.06690689266616279, 0.02876357906195758, 0.03637021844705247], {'k_leg': 37.69271232292843, 'omega_swing': 2.23606797749979, 'zeta_swing': 0.1541269309604485}),
    ('asymmetric-double-stance', [-0.050267246713904756, 0.013905992042019005, -0.05261372790958009, 0.0683799059348315], {'k_leg': 15.595362639287638, 'omega_swing': 2.23606797749979, 'zeta_swing': -0.11355280624763564}),
    ('asymmetric-double-stance', [0.013153823542175654, 0.042468427403617975, 0.009439677799186101, -0.17208533083341668], {'k_leg': 20.87271704918352, 'omega_swing': 2.23606797749979, 'zeta_swing': -0.17085967650615896}),
    ('symmetric-single-double-stance', [0.00841750791039724, 0.09070282361023847, -0.12535581665520817, -0.022217789870752274], {'k_leg': 20.0, 'omega_swing': 3.996569650237089, 'zeta_swing': -0.3542000780645468}),
]


@pytest.mark.parametrize("pattern, z, params", START_ON_LIFTOFF)
def test_a_stride_starting_with_its_stance_leg_on_the_lift_off_surface_lifts_off_at_t0_as_the_oracle(
        fuzz, pattern, z, params):
    """M15: the stance leg at rest length (|l - 1| <= the surface tolerance)
    and lengthening lifts off at t = 0 exactly, whatever the sign of the
    guard's rounding error (the same events from the state moved so that
    the guard is +2e-16 or -2e-16: the leg's foot moved along the leg), and
    the oracle agrees (events, times, end state)."""
    f = fuzz.Fuzzer("biped")
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params(params)
    zz = np.array(z)
    y0, d0 = m.full_state(zz)
    g = np.zeros(f.mod.N_EVENTS)
    f.mod.events(0.0, y0, d0, m.p, g)
    dirs = np.zeros(f.mod.N_EVENTS, np.int64)
    f.mod.directions(d0, m.p, dirs)
    lift = [k for k in range(f.mod.N_EVENTS)
            if f.spec.event_names[k].startswith("liftoff_") and dirs[k] == 1 and abs(g[k]) < 1e-15]
    assert len(lift) == 1                     # the case as the fuzzing found it
    r = m(zz)
    tr = m.trajectory(zz, dt_out=0)
    assert tr.events[0].name == f.spec.event_names[lift[0]] and tr.events[0].t == 0.0
    assert f.against_oracle(m, zz, r) == ""
    # the same start with the rounding error of the other sign, by the engine alone
    from gaitatlas.hybrid.simulate import simulate

    names = None
    signs = set()
    for shift in (-3e-16, 0.0, 3e-16):
        y = y0.copy()
        y[1] += shift               # the trunk's height: l - 1 moves by about shift * cos(alpha)
        f.mod.events(0.0, y, d0, m.p, g)
        assert abs(g[lift[0]]) <= 1e-15
        signs.add(np.sign(g[lift[0]]))
        run = simulate("biped", y, d0, f.spec.params_dict(m.p), t_max=3.0, dt_out=0, rtol=1e-12, atol=1e-12)
        got = [e.name for e in run.events[:2]]
        assert run.events[0].t == 0.0
        names = names or got
        assert got == names
    assert {-1.0, 1.0} <= signs


#: quadruped_swing (fuzzing: session 11, 4.5·10⁵ strides, 452 against the oracle: the first; session
#: 12, the first 9·10⁴ of a 10⁶ run, 923 against the oracle: the other four): near-ties of four or six
#: events (touch-downs and lift-offs of a pronk, a bound's lift-offs and armings) that the engine fires
#: one by one at their own roots, 3e-11 … 2e-9 apart, and the oracle in groups at the first one's time
#: (its simultaneity tolerance 1e-9), the rest at their own: every event's time the same to 1e-9. The
#: old comparison clustered each list on its own (a chain of events each within 2e-9 of the one
#: before): the engine's chain held one event more than the oracle's group, whose next event came
#: 2.1e-9 … 2.4e-9 after it, so the groups differed. Not an engine or oracle error: the comparison
#: now pairs the events (fuzz.compare_events)
NEAR_TIES = [
    ("bounding",
     [4.129376205071293e-06, 2.1499935810410564, -1.3108837542545452e-05, 4.036661189491655e-06,
      7.804531134039187e-06, 4.435718573573383e-06, 1.4213644485087345e-05, 3.5171613250403333e-06,
      2.202216633429511e-08, 1.3004875773722447e-05],
     {"k_leg": 5.137984582717775, "omega_swing": 2.23606797749979, "J": float("inf"),
      "l_b": 0.31977196210225184, "zeta_swing": 0.0}),
    ("pronking",
     [2.118290908668743e-05, 1.4499947528854162, -4.870669851282737e-05, -1.9883445593999662e-05,
      -4.594613368878806e-05, -4.844040045822274e-05, 5.3041818390726887e-05, -3.356167963848538e-05,
      -4.798946061772648e-05, -3.769155351046614e-05],
     {"k_leg": 13.919024427710623, "omega_swing": 2.23606797749979, "J": float("inf"),
      "l_b": 0.1380404652724426, "zeta_swing": -0.1502154654567769}),
    ("pronking",
     [4.2621633608416606e-05, 1.450051299789432, -4.661819453739361e-05, -3.020779218413631e-05,
      -3.853067732062008e-05, 3.8587494288066506e-05, 4.256823910191035e-05, -3.065143812290636e-05,
      -5.6683342402652244e-05, -2.8869473277489797e-06],
     {"k_leg": 11.691389380291724, "omega_swing": 2.23606797749979, "J": float("inf"), "l_b": 0.5,
      "zeta_swing": -0.2759068149098072}),
    ("bounding",
     [-8.310140210775735e-05, 2.5001121667562747, -8.832134883751803e-05, 3.566158758498106e-05,
      7.323158502716836e-05, 9.144574263978965e-05, 7.054723752190262e-05, -2.6374562306463655e-05,
      8.580673189724893e-05, -8.233381590248957e-05],
     {"k_leg": 6.992482688795974, "omega_swing": 2.1802223424134173, "J": float("inf"), "l_b": 0.5,
      "zeta_swing": 0.0}),
    ("pronking",
     [-1.155251001920122e-05, 1.799917549818938, 2.0676334062091377e-06, -2.6102440635301143e-05,
      3.415471226550086e-05, 1.5889291738224917e-05, -7.818801490550723e-05, 6.549460344827741e-05,
      -8.102004386761898e-05, -5.99382480634509e-05],
     {"k_leg": 11.165192456786537, "omega_swing": 1.917395088905504, "J": float("inf"), "l_b": 0.5,
      "zeta_swing": 0.0}),
]


@pytest.mark.parametrize("pattern, z, params", NEAR_TIES)
def test_near_ties_that_the_oracle_groups_and_the_engine_does_not_agree_event_by_event(
        fuzz, pattern, z, params):
    """The case as the fuzzing found it (the per-list clusters differ), every
    event's time the same in both integrators to 1e-9 (the oracle's grouping
    tolerance), and the comparison agrees; a real difference in one of these
    strides is still seen (an event dropped, two events more than 2e-9
    apart swapped, a time moved by 2e-8)."""
    f = fuzz.Fuzzer("quadruped_swing")
    zz = np.array(z)
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params(params)
    r = m(zz)
    eng = [(e.t, e.name) for e in m.trajectory(zz, dt_out=0).events]
    run = f._oracle_run(m, zz, m.rtol, m.atol)
    ref = f._log_events(run[5])
    assert [c[1] for c in fuzz.clusters(eng)] != [c[1] for c in fuzz.clusters(ref)]
    assert sorted(n for _, n in eng) == sorted(n for _, n in ref)
    times = {}
    for t, n in ref:
        times.setdefault(n, []).append(t)
    for t, n in eng:
        assert min(abs(t - u) for u in times[n]) <= 1e-9
    assert f.against_oracle(m, zz, r) == ""
    stopped = run[0] == fuzz.STOPPED
    assert fuzz.compare_events(eng, ref, stopped)[0] == ""
    assert "differ" in fuzz.compare_events(eng[:3] + eng[4:], ref, stopped)[0]
    moved = eng[:2] + [(eng[2][0] + 2e-8, eng[2][1])] + eng[3:]
    assert "event times differ" in fuzz.compare_events(moved, ref, stopped)[0]
    far = next(q for q in range(len(eng) - 1) if eng[q + 1][0] - eng[q][0] > 1e-3)
    swapped = list(eng)
    swapped[far], swapped[far + 1] = (eng[far + 1][0], eng[far][1]), (eng[far][0], eng[far + 1][1])
    assert "differ" in fuzz.compare_events(swapped, ref, stopped)[0]


#: quadruped_headed (fuzzing, session 13: the one oracle mismatch in its first 1.8·10⁵ strides, 1820
#: against the oracle): RH lands with its leg nearly tangent to its touch-down, compresses by 5.6e-5
#: and lifts off again 8.5e-3 later, 2.6e-4 before LF's swing-over ends the oracle's step
SHALLOW_TOUCH_DOWN = {
    "pattern": "asymmetric-1133",
    "z": [0.41395346146135986, 1.0237385504687024, 0.16842045107899875, -0.05610714308303754,
          0.3325000411180216, -6.216265634547472e-05, 0.00012731358478140228, 2.5740943082790447e-05],
    "params": {"l_a": 4.772383914140742, "j": 0.6430098153691248, "k_F": 13.561226987597884,
               "k_H": 17.184232686563817, "alpha_LH": 0.09, "alpha_RH": -0.3669699292461972,
               "alpha_LF": 0.11, "alpha_RF": 0.11, "d_COM": 0.5, "t_swing": 0.61, "m_head": 0.1,
               "j_head": 0.0050516383457512104, "l_head": 4.316128186335913, "k_head": 5.0,
               "theta_rest": 0.12327962909745915}}


def test_a_shallow_touch_down_that_lifts_off_just_before_another_event_lifts_off_in_the_oracle(fuzz):
    """The oracle's miss, not the engine's: after RH's touch-down its
    lift-off guard sits on its surface (the leg at rest length), which the
    restart counts as crossed; the guard dips to -5.6e-5 and comes back up
    through zero at t = 0.60972, inside scipy's one step that LF's
    swing-over ends at 0.60997 — no sign change between the step's ends, and
    the oracle's scan for hidden crossings left out the step's last sample
    interval, which held it. The oracle then kept RH in stance and fell at
    2.53 instead of the engine's lift-off. Now the last interval is searched
    for the events scipy found no root of. Both integrators lift RH off at
    0.6097170643 (to 1e-9) at rtol 1e-11 … 1e-13, and the strides agree."""
    case = SHALLOW_TOUCH_DOWN
    f = fuzz.Fuzzer("quadruped_headed")
    z = np.array(case["z"])
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    r = m(z)
    eng = [(e.name, e.t) for e in m.trajectory(z, dt_out=0).events]
    assert [n for n, _ in eng[:4]] == ["touchdown_LH", "touchdown_RH", "liftoff_RH", "swingover_LF"]
    assert eng[2][1] == pytest.approx(0.6097170643, abs=1e-9)
    # the dip: RH's lift-off guard (leg length minus rest length) in stance between the two events
    tr = m.trajectory(z, dt_out=1e-4)
    k = f.spec.event_names.index("liftoff_RH")
    g = np.empty(f.mod.N_EVENTS)
    inside = [i for i in range(len(tr.t)) if eng[1][1] < tr.t[i] < eng[2][1]]
    dip = []
    for i in inside:
        f.mod.events(tr.t[i], tr.y[i], tr.z[i], m.p, g)
        dip.append(g[k])
    assert -6e-5 < min(dip) < -5e-5 and max(dip) < 0
    for rtol in (1e-11, 1e-12, 1e-13):
        run = f._oracle_run(m, z, rtol, rtol)
        ref = f._log_events(run[5])
        assert [n for _, n in ref[:4]] == [n for n, _ in eng[:4]], rtol
        assert ref[2][0] == pytest.approx(eng[2][1], abs=1e-9), rtol
    assert r.outcome.reason == "fell (a hip or shoulder hit the ground)"
    assert f.against_oracle(m, z, r) == ""


#: quadruped_aoa (fuzzing, session 13: an oracle mismatch in its first 1.2·10⁵ strides, 1228 against
#: the oracle): RF lands with its leg moving into compression at only 4.66e-4 (l0 per time unit), dips
#: 8.3e-8 and lifts off 7.3e-4 later
GRAZING_STANCE = {
    "pattern": "asymmetric-3323",
    "z": [1.4742165139931338, 0.9408679302228288, 0.3033733067043225, -0.07244155146087385,
          0.128703183068792, 0.24142909327615275, 0.34151693143549083, 0.37033233446584773],
    "params": {"l_a": 1.0, "j": 0.5988861245273828, "k_F": 25.014088843898847, "k_H": 21.620718010015413,
               "alpha_LH": 0.34, "alpha_RH": 0.22, "alpha_LF": 0.42, "alpha_RF": -0.1672430638874154,
               "d_COM": 0.53, "t_swing": 0.577122748409932}}
GRAZING_LIFTOFF = 1.2554743663      # the lift-off after the 8.3e-8 dip (oracle at rtol 1e-13, engine at 3e-13)


def _rf_events(f, m, z):
    return [(e.name, e.t) for e in m.trajectory(z, dt_out=0).events if e.name.endswith("_RF") and e.t > 1.2]


def test_a_grazing_stance_lifts_off_after_its_dip_in_both_integrators_at_their_tightest(fuzz):
    """The stride's answer, from independent checks: at RF's touch-down its
    lift-off guard (leg length minus rest length) is 0 to 2e-16 and moves
    into compression at 4.66e-4 (a forward difference along the vector
    field), dips to -8.3e-8 and comes back through zero 7.3e-4 later; the
    oracle at rtol 1e-13 and the engine at 3e-13 and 3e-12 both lift RF off
    there, at 1.2554743663 (to 1e-9)."""
    case = GRAZING_STANCE
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    k = f.spec.event_names.index("liftoff_RF")
    g = np.empty(f.mod.N_EVENTS)
    m = f.pmap(case["pattern"], 3e-13).with_params(case["params"])
    tr = m.trajectory(z, dt_out=2e-5)
    td = next(e for e in tr.events if e.name == "touchdown_RF")
    f.mod.events(td.t, td.y, td.z, m.p, g)
    g0 = g[k]
    dy = np.empty_like(td.y)
    f.mod.rhs(td.t, td.y, td.z, m.p, dy)
    f.mod.events(td.t + 1e-7, td.y + 1e-7 * dy, td.z, m.p, g)
    assert abs(g0) <= 3e-16 and (g[k] - g0) / 1e-7 == pytest.approx(-4.66e-4, rel=1e-2)
    dip = []
    for i in np.flatnonzero((tr.t > td.t) & (tr.t < GRAZING_LIFTOFF - 1e-6)):
        f.mod.events(tr.t[i], tr.y[i], tr.z[i], m.p, g)
        dip.append(g[k])
    assert -8.5e-8 < min(dip) < -8.2e-8 and max(dip) < 0
    for rtol in (3e-13, 3e-12):
        ev = _rf_events(f, f.pmap(case["pattern"], rtol).with_params(case["params"]), z)
        assert [n for n, _ in ev] == ["touchdown_RF", "liftoff_RF"], rtol
        assert ev[1][1] == pytest.approx(GRAZING_LIFTOFF, abs=1e-9), rtol
    m13 = f.pmap(case["pattern"], 1e-12).with_params(case["params"])
    run = f._oracle_run(m13, z, 1e-13, 1e-13)
    ref = [(n, t) for t, n in f._log_events(run[5]) if n.endswith("_RF") and t > 1.2]
    assert [n for n, _ in ref] == ["touchdown_RF", "liftoff_RF"]
    assert ref[1][1] == pytest.approx(GRAZING_LIFTOFF, abs=1e-9)


def test_a_grazing_stance_lifts_off_after_its_dip_at_the_fuzzing_tolerance(fuzz):
    """docs/models.md M19 (a strict xfail in session 13): at rtol 1e-11 and
    1e-12 the engine lifted RF off 1e-14 after its touch-down (its lift-off
    guard's rounding, -1.1e-16, made a root at the start of the dip) and
    the oracle never did (its first step after the touch-down, 0.0193 long,
    sampled 8.0e-4 apart, held the 7.3e-4 dip between the restart's sample,
    where the guard counted as crossed, and the next). Now the guard of a
    landing leg that does not lengthen starts at 0, not crossed, and its
    first crossing is searched however shallow the dip: both lift RF off
    after the dip, at the tightest tolerances' time."""
    case = GRAZING_STANCE
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    for rtol in (1e-11, 1e-12):
        m = f.pmap(case["pattern"], rtol).with_params(case["params"])
        ev = _rf_events(f, m, z)
        run = f._oracle_run(m, z, rtol, rtol)
        ref = [(n, t) for t, n in f._log_events(run[5]) if n.endswith("_RF") and t > 1.2]
        assert [n for n, _ in ev][:2] == ["touchdown_RF", "liftoff_RF"], rtol
        assert ev[1][1] == pytest.approx(GRAZING_LIFTOFF, abs=1e-8), rtol
        assert [n for n, _ in ref][:2] == ["touchdown_RF", "liftoff_RF"], rtol
        assert ref[1][1] == pytest.approx(GRAZING_LIFTOFF, abs=1e-8), rtol
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    assert f.against_oracle(m, z, m(z)) == ""


#: quadruped_aoa (fuzzing, session 13: its second oracle mismatch, in 6.7·10⁵ strides): RF lands with
#: its leg already lengthening, at 9.4e-5 (l0 per time unit), below the 1e-3 of the rule that fires an
#: event switched on at its surface and moving in its firing direction at once
SLOW_TOUCH_AND_GO = {
    "pattern": "asymmetric-1133",
    "z": [0.4138570603027577, 1.0236426482054797, 0.16831020731114568, -0.05604692137053985,
          0.33253570725485, -4.639998761594296e-05],
    "params": {"l_a": 1.0, "j": 0.6, "k_F": 20.0, "k_H": 20.0, "alpha_LH": 0.09,
               "alpha_RH": -0.8435968896948789, "alpha_LF": -1.444348774623956,
               "alpha_RF": -1.2458104806960253, "d_COM": 0.5, "t_swing": 0.61}}


def _stance_guard(f, e, p, k, tau):
    """The lift-off guard k along the post-touch-down flow from the event
    ``e``'s state, at the times ``tau`` after it: solve_ivp's DOP853 at
    rtol = atol = 1e-13 with steps of at most 1e-6 (an independent,
    tiny-step reference, the discrete state held)."""
    from scipy.integrate import solve_ivp

    mod = f.mod
    g = np.empty(mod.N_EVENTS)

    def rhs(t, y):
        dy = np.empty_like(y)
        mod.rhs(e.t + t, y, e.z, p, dy)
        return dy

    sol = solve_ivp(rhs, (0.0, float(tau[-1])), e.y, method="DOP853", rtol=1e-13, atol=1e-13,
                    max_step=1e-6, dense_output=True)
    out = []
    for s in tau:
        mod.events(e.t + s, sol.sol(s), e.z, p, g)
        out.append(g[k])
    return np.array(out)


def _guard_rate(f, e, p, k):
    """d g_k / dt at the event ``e``'s state along its vector field: central
    differences over 1e-5 (independent of the engine's RATE_STEP)."""
    g = np.empty(f.mod.N_EVENTS)
    dy = np.empty_like(e.y)
    f.mod.rhs(e.t, e.y, e.z, p, dy)
    f.mod.events(e.t + 1e-5, e.y + 1e-5 * dy, e.z, p, g)
    gp = g[k]
    f.mod.events(e.t - 1e-5, e.y - 1e-5 * dy, e.z, p, g)
    return (gp - g[k]) / 2e-5


def test_a_touch_down_with_the_leg_lengthening_slowly_lifts_off_at_once_whatever_the_rounding(fuzz):
    """docs/models.md M19. At RF's touch-down (t = 2.0674499885) its lift-off
    guard l - 1 is on its surface (|g| <= 6e-16, of either sign by the
    tolerance) and lengthens at 9.43e-5: along the stance flow (a tiny-step
    reference) the leg is longer than its rest length at once (g = 9.4e-12
    after 1e-7, growing), so a stance there would pull on the ground
    (F = k (1 - l) < 0, Q2): the leg leaves at once. Before (pinned in
    session 13) the sign of the guard's rounding decided: the oracle and
    the engine at 1e-10 (g = +2.2e-16) kept RF in stance, stretched, and
    fell at 2.3178. Now the engine at 1e-10, 1e-12, 1e-13 and the oracle at
    1e-11, 1e-12 lift RF off at the touch-down's instant."""
    case = SLOW_TOUCH_AND_GO
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    k = f.spec.event_names.index("liftoff_RF")
    g = np.empty(f.mod.N_EVENTS)
    signs = set()
    for rtol in (1e-10, 1e-12, 1e-13):
        m = f.pmap(case["pattern"], rtol).with_params(case["params"])
        ev = m.trajectory(z, dt_out=0).events
        q = next(i for i, e in enumerate(ev) if e.name == "touchdown_RF")
        td = ev[q]
        assert td.t == pytest.approx(2.0674499885, abs=1e-9)
        f.mod.events(td.t, td.y, td.z, m.p, g)
        assert abs(g[k]) <= 6e-16
        signs.add(np.sign(g[k]))
        assert _guard_rate(f, td, m.p, k) == pytest.approx(9.427e-5, rel=1e-3), rtol
        assert (ev[q + 1].name, ev[q + 1].t) == ("liftoff_RF", td.t), rtol
    assert signs == {1.0, -1.0}      # the rounding of either sign, one answer
    gs = _stance_guard(f, td, m.p, k, np.array([1e-7, 1e-6, 1e-5, 1e-4, 1e-3]))
    assert np.all(gs > 0) and np.all(np.diff(gs) > 0) and gs[0] == pytest.approx(9.43e-12, rel=1e-2)
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    for rtol in (1e-11, 1e-12):
        run = f._oracle_run(m, z, rtol, rtol)
        after = [(t, n) for t, n in f._log_events(run[5]) if t >= 2.06]
        assert [n for _, n in after[:2]] == ["touchdown_RF", "liftoff_RF"], rtol
        assert after[1][0] == after[0][0], rtol


def test_a_touch_down_with_the_leg_lengthening_slowly_agrees_with_the_oracle(fuzz):
    """(a strict xfail in session 13, before M19)"""
    case = SLOW_TOUCH_AND_GO
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    assert f.against_oracle(m, z, m(z)) == ""


def test_an_oracle_that_drops_the_slow_touch_and_go_is_caught_by_the_comparison(fuzz, monkeypatch):
    """A planted fault: the oracle with the rule before M19 (an event on its
    surface fires at once only faster than 1e-3, a slower one counts as
    crossed) keeps the slow touch-and-go's leg in stance and falls; the
    comparison with the engine (and the oracle's own second opinion at a
    looser tolerance, which drops it too) reports the mismatch. The same
    with the fault in a grazing stance's landing (its dip counted as
    crossed): its lift-off is dropped and seen."""
    from gaitatlas.hybrid import reference

    def before_m19(d, rate):
        return "fire" if d * rate > 1e-3 else "crossed"

    f = fuzz.Fuzzer("quadruped_aoa")
    for case in (SLOW_TOUCH_AND_GO, GRAZING_STANCE):
        z = np.array(case["z"])
        m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
        r = m(z)
        assert f.against_oracle(m, z, r) == ""
        with monkeypatch.context() as mp:
            mp.setattr(reference, "surface_rule", before_m19)
            text = f.against_oracle(m, z, r)
        assert "differ" in text, text
    assert f.against_oracle(m, z, r) == ""


#: quadruped_aoa (fuzzing, session 13): a stride that reaches the event limit (64) in a group of two
#: touch-downs at one instant
AT_THE_EVENT_LIMIT = {
    "pattern": "asymmetric-1133",
    "z": [0.47309840987058593, 1.0333901843681936, 0.1056485614025803, -0.09053664654218219,
          0.37650531341439786, 0.056959223606505766],
    "params": {"l_a": 1.2957204446314559, "j": 0.3945633999826148, "k_F": 25.89555963040311,
               "k_H": 20.0, "alpha_LH": 0.09, "alpha_RH": 0.09, "alpha_LF": 0.11,
               "alpha_RF": 0.43749955280835895, "d_COM": 0.5, "t_swing": 0.4858285230852817}}


def test_a_stride_that_reaches_the_event_limit_in_a_group_is_compared_up_to_the_limit(fuzz):
    """Both integrators stop at the event limit (MAX_EVENTS) at t = 7.8122413705
    in a group of LH's and RH's touch-downs; the engine applies the group
    but records its first 64 events, the oracle logs the group (65). The
    comparison takes the oracle's first 64: they agree; one event of them
    dropped or moved is still seen."""
    case = AT_THE_EVENT_LIMIT
    f = fuzz.Fuzzer("quadruped_aoa")
    z = np.array(case["z"])
    m = f.pmap(case["pattern"], fuzz.ORACLE_RTOL).with_params(case["params"])
    r = m(z)
    eng = [(e.t, e.name) for e in m.trajectory(z, dt_out=0).events]
    run = f._oracle_run(m, z, m.rtol, m.atol)
    ref = f._log_events(run[5])
    assert r.outcome.status == run[0] == fuzz.MAX_EVENTS and m.max_events == 64
    assert len(eng) == 64 and len(ref) == 65 and [n for _, n in ref[-2:]] == ["touchdown_LH", "touchdown_RH"]
    assert ref[-1][0] == ref[-2][0] == pytest.approx(7.8122413705, abs=1e-9)
    assert f.against_oracle(m, z, r) == ""
    assert "differ" in fuzz.compare_events(eng[:30] + eng[31:], ref[:64], False)[0]
    moved = eng[:30] + [(eng[30][0] + 2e-8, eng[30][1])] + eng[31:]
    assert "event times differ" in fuzz.compare_events(moved, ref[:64], False)[0]


#: quadruped_aoa (fuzzing, session 13, 10⁶ strides): two more touch-downs of the two classes above
#: (open then, M19 since), (pattern, z, params, the touch-down, its time, the lift-off guard's rate there)
SLOW_AT_THEIR_SURFACE = [
    ("quadruped_aoa", "asymmetric-3323",
     [1.3974007277540934, 0.862678544422512, 0.3459718697890687, -0.11593518477857861, 0.18005616462930446,
      0.3070180434934821, 0.4627290691794145, 0.4469844811184989],
     {"l_a": 1.0, "j": 0.49, "k_F": 12.54, "k_H": 6.552454791273959, "alpha_LH": -0.4896161754808448,
      "alpha_RH": 0.5338612331955535, "alpha_LF": -0.20074914126768828, "alpha_RF": 0.35, "d_COM": 0.53,
      "t_swing": 0.7617223390963496},
     "touchdown_LF", 1.7339150417, 8.77e-4),
    ("quadruped_aoa", "asymmetric-3323",
     [1.4883537220880916, 0.9654339805927724, 0.2645245977034396, -0.061132246500060994, 0.1422574788416462,
      0.2387591787630485, 0.3629627951192754, 0.4025203613598461],
     {"l_a": 1.0, "j": 0.49, "k_F": 12.54, "k_H": 14.525910644293166, "alpha_LH": 0.8688716739816265,
      "alpha_RH": -0.45655548111790756, "alpha_LF": 0.42, "alpha_RF": 1.0234497281340653, "d_COM": 0.53,
      "t_swing": 0.48578213931499714},
     "touchdown_RF", 10.9532279352, -4.08e-4),
    # the 10^6 run of quadruped_headed (session 13, second segment): RF lands lengthening at
    # 1.5e-4; the engine lifted it off at once, the oracle kept it in stance and fell at 1.6755
    ("quadruped_headed", "asymmetric-1133",
     [0.4138039315014007, 1.0237031885416, 0.16830545270809796, -0.05600396209155936, 0.33251235758690534,
      -4.229316913463529e-06, -1.1106423026709277e-05, 5.023180174196407e-06],
     {"l_a": 1.0, "j": 1.1435881234622978, "k_F": 20.0, "k_H": 22.90928843115635, "alpha_LH": 0.09,
      "alpha_RH": -1.2530812855206257, "alpha_LF": 0.11, "alpha_RF": -1.117641271875334,
      "d_COM": 0.04723785846545194, "t_swing": 0.61, "m_head": 0.22764366312130077,
      "j_head": 0.007310895636727084, "l_head": 0.4, "k_head": 5.0, "theta_rest": 0.5},
     "touchdown_RF", 1.6628184393, 1.46e-4),
]


@pytest.mark.parametrize("model, pattern, z, params, touch, t_touch, rate", SLOW_AT_THEIR_SURFACE)
def test_touch_downs_with_a_slow_lift_off_guard_lift_off_as_the_tiny_step_reference_says(
        fuzz, model, pattern, z, params, touch, t_touch, rate):
    """docs/models.md M19; where engine and oracle parted in session 13 (the
    engine lifted the leg off next, the oracle kept it in stance). The leg
    has just landed with its lift-off guard on its surface moving slower
    than the old fire-at-once rule's 1e-3. Lengthening (8.8e-4, 1.5e-4):
    along the stance flow (a tiny-step reference) the leg is longer than
    its rest length at once (it would pull, Q2), so it lifts off at the
    touch-down's instant (quadruped_headed's leg would shorten again
    7.9e-5 later, g'' = -3.7, after pulling for that long). Compressing
    (4.1e-4): the reference dips 1.6e-8 and comes back through zero 1.585e-4
    later; the lift-off is there. Both integrators now do that."""
    f = fuzz.Fuzzer(model)
    zz = np.array(z)
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params(params)
    ev = m.trajectory(zz, dt_out=0).events
    q = next(i for i, e in enumerate(ev) if e.name == touch and abs(e.t - t_touch) < 1e-8)
    leg = touch.split("_", 1)[1]
    k = f.spec.event_names.index("liftoff_" + leg)
    g = np.empty(f.mod.N_EVENTS)
    e = ev[q]
    f.mod.events(e.t, e.y, e.z, m.p, g)
    assert abs(g[k]) <= 2e-13 and _guard_rate(f, e, m.p, k) == pytest.approx(rate, rel=5e-3)
    tau = np.linspace(0.0, 4e-4, 4001)[1:]
    gs = _stance_guard(f, e, m.p, k, tau)
    if rate > 0:
        assert np.all(gs[:100] > 0) and gs[0] == pytest.approx(rate * 1e-7, rel=2e-2)
        t_lift = e.t
    else:
        # the reference's return through zero after its dip, to the grid's 1e-7
        assert np.all(gs[:100] < 0) and gs.min() < -1e-8
        i_up = int(np.flatnonzero(gs > 0)[0])
        t_lift = e.t + tau[i_up]
    assert ev[q + 1].name == "liftoff_" + leg
    assert ev[q + 1].t == pytest.approx(t_lift, abs=1.1e-7)
    if rate > 0:
        assert ev[q + 1].t == e.t
    run = f._oracle_run(m, zz, m.rtol, m.atol)
    after = [(t, n) for t, n in f._log_events(run[5]) if t >= t_touch - 1e-9]
    assert after[0][1] == touch and after[1][1] == "liftoff_" + leg
    assert after[1][0] == pytest.approx(ev[q + 1].t, abs=1e-9)


@pytest.mark.parametrize("model, pattern, z, params, touch, t_touch, rate", SLOW_AT_THEIR_SURFACE)
def test_touch_downs_with_a_slow_lift_off_guard_agree_with_the_oracle(fuzz, model, pattern, z, params, touch,
                                                                      t_touch, rate):
    """(strict xfails in session 13, before M19)"""
    f = fuzz.Fuzzer(model)
    zz = np.array(z)
    m = f.pmap(pattern, fuzz.ORACLE_RTOL).with_params(params)
    assert f.against_oracle(m, zz, m(zz)) == ""


def test_the_oracle_and_the_engine_take_a_guard_on_its_surface_alike():
    """docs/models.md M19: one rate step, and the rule's sign: any rate in
    the firing direction fires at once; none (or a rate away from it) leaves
    the event not crossed yet (fresh)."""
    from gaitatlas.hybrid import _kernel_template as engine
    from gaitatlas.hybrid import reference

    assert reference.RATE_STEP == engine.RATE_STEP == 1e-6
    assert [reference.surface_rule(d, r) for d, r in ((1, 1e-12), (-1, -1e-12), (1, 0.0), (1, -1e-12),
                                                        (-1, 2e-3))] == ["fire", "fire", "fresh", "fresh", "fresh"]
