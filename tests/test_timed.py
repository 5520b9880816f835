"""Branches with event times as unknowns (docs/models.md M14, gaitatlas.gaits.timed).

Independent checks: the scheduled formulation of §2 Decision 9
(``models/biped/scheduled.py``: lift-offs found by the engine's event search,
the landing placed by hand) and its reference numbers (flight vanishing at
v 0.348, E 1.0445; period doubling at v 0.246; loading-limit end v 0.240);
the model's own energy function; the loading condition recomputed from the
state.
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.models.biped import dynamics as D
from gaitatlas.models.biped.scheduled import ScheduledStride, monodromy as scheduled_monodromy

from conftest import load_script


@pytest.fixture(scope="module")
def through():
    ex = load_script("examples/grounded_running.py", "grounded_running")
    pieces, summary = ex.grounded_running()
    return pieces, summary


def _scheduled_u(stride, u):
    """The scheduled unknowns (ẋ, ẏ, α_r, α_l, α̇_l, τ, σ) of a timed gait of either pattern."""
    k = dict(zip(stride.keys, u))
    if stride.pmap.pattern.name == "symmetric-single-stance":
        tau = k["t_touchdown_l"]
        return np.array([k["xd"], k["yd"], k["alpha_r"], k["alpha_l"], k["alphad_l"], tau,
                         k["t_liftoff_r"] - tau])
    y0 = np.cos(k["alpha_r"])
    sl = y0 * np.tan(k["alpha_l"])
    ald = (-k["xd"] * y0 - sl * k["yd"]) / (sl * sl + y0 * y0)     # the stance leg's kinematic rate
    return np.array([k["xd"], k["yd"], k["alpha_r"], k["alpha_l"], ald, k["t_touchdown_l"], k["t_liftoff_l"]])


def test_running_goes_on_into_grounded_running_with_the_scheduled_stage_numbers(through):
    pieces, summary = through
    assert [p["pattern"] for p in summary["pieces"]] == ["symmetric-single-stance", "symmetric-single-double-stance"]
    run, grounded = summary["pieces"]
    fc = run["footfall_change"]
    assert fc["events"] == ["liftoff_r", "touchdown_l"]
    # the flight vanishes where the scheduled stage's σ = 0 gait is (Decision 9)
    assert fc["speed"] == pytest.approx(0.348, abs=1e-3)
    assert fc["energy"] == pytest.approx(1.0445, abs=1e-4)
    st = ScheduledStride()
    at = pieces[0][1].at
    u_s = _scheduled_u(pieces[0][0].stride, at)
    assert abs(u_s[6]) < 1e-9
    assert np.max(np.abs(st.residual(u_s))) < 1e-8
    # one period doubling, the multiplier at −1, at the stage's speed
    (pd,) = grounded["period_doublings"]
    assert pd["speed"] == pytest.approx(0.246, abs=1e-3)
    assert min(abs(complex(*m) + 1) for m in pd["multipliers"]) < 1e-6
    # the low-speed end is the loading limit: the stage stopped at v 0.2402
    # with a loading margin 1.3e-3 left; the timed branch is restarted with
    # smaller steps until the next point's landing is not loaded
    assert 0.238 < grounded["lowest_speed"] <= 0.2402
    assert "the landing leg is not loaded" in grounded["end"]
    br = pieces[1][0]
    xd, yd, ar = (float(dict(zip(br.stride.keys, br.points[-1]))[k]) for k in ("xd", "yd", "alpha_r"))
    assert 0 < xd * np.sin(ar) - np.cos(ar) * yd < 1e-3


def test_timed_grounded_running_solves_the_scheduled_equations(through):
    pieces, _ = through
    br = pieces[1][0]
    st = ScheduledStride()
    for u in br.points[1::3]:
        u_s = _scheduled_u(br.stride, u)
        assert u_s[6] > 0                        # double support: grounded running
        assert np.max(np.abs(st.residual(u_s))) < 1e-8
        m = st.metrics(u_s)
        assert m.gait_class == "grounded running"
        # the landing foot comes up from below, and the landing leg is loaded
        assert m.landing_foot_rate > 0.05
        assert m.loading_margin > 0
        # the multipliers of the two formulations (the scheduled map has an
        # extra structural 0: a stance leg's α̇ is not free); next to the
        # loading limit the scheduled map's central differences step across
        # the graze (a perturbed landing no longer loads its leg): not there
        if m.loading_margin < 0.02:
            continue
        mu_t = np.sort_complex(np.linalg.eigvals(br.stride.monodromy(u)))
        mu_s = np.linalg.eigvals(scheduled_monodromy(st, u_s))
        mu_s = np.sort_complex(np.delete(mu_s, np.argmin(np.abs(mu_s))))
        assert np.max(np.abs(mu_t - mu_s)) < 1e-5


def test_the_feasibility_rule_reads_a_landing_from_below_and_energy_is_conserved(through):
    pieces, _ = through
    for br, _cr in pieces:
        s = br.stride
        for u in br.points[::4]:
            c = s.check(u)
            assert c.ok, c.reason
            k_td = list(s.schedule.kinds).index(D.TOUCHDOWN_L)
            assert c.against[k_td]                   # B4 would not fire: the foot rises
            ps = s.problem.evaluate(u)
            e0 = s.energy(u)
            for i in range(s.m):                     # after every event, the model's energy
                assert D.energy(ps.ev_y[i], ps.ev_z[i], s.pmap.p) == pytest.approx(e0, abs=1e-9)
            assert np.max(np.abs(s.residual(u))) < 1e-9


def test_the_rule_ends_with_the_physical_reason(through):
    pieces, _ = through
    grounded = pieces[1][0]
    assert grounded.rejected is not None
    verdict = grounded.stride.check(grounded.rejected)
    assert not verdict.ok and "not loaded" in verdict.reason
    # and the footfall change is a trade of the right lift-off with the section's touch-down
    run = pieces[0][0]
    assert run.ended_by.swapped == [(0, 1)]


def test_the_default_rule_refuses_an_event_against_its_direction():
    from gaitatlas.models.base import Model

    assert Model.timed_event_check(None, 0, None, None, None, True)
    assert Model.timed_event_check(None, 0, None, None, None, False) is None



def test_only_a_model_with_its_own_timed_rule_searches_for_landing_grazes():
    """Under the base class's rule an event against its firing direction is
    never physical, so every timed gait it accepts has none (``against`` all
    False) and no event turns at zero along a timed branch: the explorer's
    timed stage skips the search there (explorer/timed.py admits_grazes).
    The biped's rule admits a loaded landing from below (§2 Decision 12)."""
    from gaitatlas.explorer.timed import admits_grazes
    from gaitatlas.models import get_model

    assert admits_grazes(get_model("biped"))
    for name in ("quadruped_pairs", "quadruped_swing", "hopper", "quadruped_aoa"):
        assert not admits_grazes(get_model(name)), name

#: the last point and the point two before it of the default atlas's event-driven
#: branch "running, forward, 2 swing osc." (symmetric-single-stance), which ends
#: where its landing becomes tangential (inputs read from an atlas, not results)
GRAZE_END = {"xd": 1.4853179943415145, "yd": -0.810161317804701, "alpha_r": 0.4570382424072997,
             "alpha_l": 0.6070877894476027, "alphad_l": 0.39109285276526046}
GRAZE_BEFORE = {"xd": 1.485317198079332, "yd": -0.8101612889301757, "alpha_r": 0.45703806446535966,
                "alpha_l": 0.6070875147472368, "alphad_l": 0.39109280838669885}


def test_past_a_landing_graze_the_timed_branch_is_the_scheduled_one():
    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.gaits.shooting import EventSchedule
    from gaitatlas.gaits.timed import TimedStride, follow_timed
    from gaitatlas.models.biped.scheduled_stage import continue_beyond

    pmap = PoincareMap("biped", "symmetric-single-stance", rtol=1e-12, atol=1e-12)
    zn, zb = pmap.vector(GRAZE_END), pmap.vector(GRAZE_BEFORE)
    sn, sb = EventSchedule.from_map(pmap, zn), EventSchedule.from_map(pmap, zb)
    assert sn.names == sb.names == ("liftoff_r", "arm_l", "touchdown_l")
    stride = TimedStride(pmap, sn)
    un, ub = np.concatenate([zn, sn.times]), np.concatenate([zb, sb.times])
    br = follow_timed(stride, un, un - ub, energy_max=3.0, max_points=100)
    assert br.stop_reason.startswith("energy")
    # past the graze the landing comes from below and the event-driven map differs
    c = stride.check(br.points[1])
    assert c.ok and c.against[2]
    assert not stride.problem.check(br.points[1]).ok
    # the scheduled formulation's continuation from the same two points (Decision 10)
    st = ScheduledStride()

    def scheduled(u):
        k = dict(zip(stride.keys, u))
        tau = k["t_touchdown_l"]
        return np.array([k["xd"], k["yd"], k["alpha_r"], k["alpha_l"], k["alphad_l"], tau, k["t_liftoff_r"] - tau])

    tr = continue_beyond(st, scheduled(un), scheduled(ub), energy_max=3.0)
    v_sched = st.metrics(tr.points[-1]).speed
    assert stride.speed(br.points[-1]) == pytest.approx(v_sched, abs=1e-6)
    assert stride.energy(br.points[-1]) == pytest.approx(3.0, abs=1e-9)
    for u in br.points[1::4]:
        assert np.max(np.abs(st.residual(scheduled(u)))) < 1e-8


def test_the_explorer_grows_grounded_running_out_of_running(tmp_path):
    """The explorer's timed stage (default ``scheduled``; single-stance
    pattern, E ≤ 1.2): its branches, their bifurcations and their JSON (event
    times stored); a resumed complete exploration adds nothing."""
    import json

    from typer.testing import CliRunner

    from gaitatlas.cli import app
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path / "a.sqlite"
    explore(path, "biped", options=ExploreOptions(patterns=("symmetric-single-stance",), energy_max=1.2)).close()
    run = CliRunner()
    res = run.invoke(app, ["atlas", "branches", str(path), "--json"])
    assert res.exit_code == 0, res.output
    branches = {b["id"]: b for b in json.loads(res.output)}
    grounded = [b for b in branches.values() if b["pattern"] == "symmetric-single-double-stance+times"]
    running = [b for b in branches.values() if b["pattern"] == "symmetric-single-stance+times"]
    assert len(grounded) == 2 and len(running) == 2          # forward and backward
    for b in grounded:
        assert "grounded running" in b["gait_classes"]
        assert 0.238 < min(abs(v) for v in b["speed_range"]) <= 0.2402
        assert "not loaded" in b["stop_reason"]
    res = run.invoke(app, ["atlas", "bifurcations", str(path), "--json"])
    assert res.exit_code == 0, res.output
    bifs = json.loads(res.output)
    changes = [b for b in bifs if b["kind"] == "footfall_change" and b["pattern"].endswith("+times")]
    assert len(changes) == 2
    for b in changes:
        assert b["speed"] == pytest.approx(0.348, abs=1e-3) or b["speed"] == pytest.approx(-0.348, abs=1e-3)
        assert b["energy"] == pytest.approx(1.0445, abs=1e-4)
        assert b["detail"]["to_pattern"] == "symmetric-single-double-stance+times"
        # the flight vanishes: the right lift-off at the left touch-down
        assert b["event_times"]["t_rlo"] == pytest.approx(b["event_times"]["t_section"], abs=1e-9)
        kinds = {branches[i]["pattern"] for i in b["branches"]}
        assert kinds == {"symmetric-single-stance+times", "symmetric-single-double-stance+times"}
    pds = [b for b in bifs if b["kind"] == "period_doubling" and b["pattern"].endswith("+times")]
    assert sorted(round(abs(b["speed"]), 3) for b in pds) == [0.246, 0.246]
    res = run.invoke(app, ["atlas", "summary", str(path), "--json"])
    assert res.exit_code == 0, res.output
    n = json.loads(res.output)["branches"]
    # a stored timed gait regenerates (the figures' and the report's point_gait)
    from gaitatlas.atlas import Atlas
    from gaitatlas.models.biped import dynamics as Dy
    from gaitatlas.viz.atlas import load_atlas, point_gait
    data = load_atlas(path)
    b = grounded[0]
    with Atlas.open(path) as a:
        p = a.points(b["id"])[3]
    g = point_gait(data, b, p)
    tr = g.simulate(1, p["stride_time"] / 200)
    assert tr.outcome.ok and tr.t[-1] == pytest.approx(p["stride_time"], abs=1e-9)
    e = [Dy.energy(y, z, g.pmap.p) for y, z in zip(tr.y, tr.z)]
    assert max(e) - min(e) < 1e-8 and e[0] == pytest.approx(p["energy"], abs=1e-9)
    explore(path, "biped", resume=True).close()
    from gaitatlas.atlas import Atlas
    with Atlas.open(path) as a:
        assert a.summary()["branches"] == n and a.meta()["timed_done"] == "1"


def test_the_timed_start_is_carried_to_other_parameters(tmp_path):
    """At ω_swing = √10 the biped's timed start (a gait at the defaults) is
    carried over by Newton; its branch runs through the flight vanishing into
    grounded running, whose gaits solve the scheduled equations at that ω
    (independent). The speeds are regression pins (measured here)."""
    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer import ExploreOptions, explore

    w = float(np.sqrt(10.0))
    path = tmp_path / "w.sqlite"
    explore(path, "biped", {"omega_swing": w}, ExploreOptions(patterns=("symmetric-single-stance",),
                                                              energy_max=1.3)).close()
    st = ScheduledStride({"omega_swing": w})
    with Atlas.open(path) as a:
        grounded = [b for b in a.branches() if b["pattern"] == "symmetric-single-double-stance+times"]
        assert len(grounded) == 2
        changes = [f for f in a.bifurcations() if f["kind"] == "footfall_change"]
        assert sorted(round(abs(f["speed"]), 3) for f in changes) == [0.670, 0.670]     # pin
        for b in grounded:
            for p in a.points(b["id"])[::7]:
                s = p["state"]
                y0 = np.cos(s["alpha_r"])
                sl = y0 * np.tan(s["alpha_l"])
                ald = (-s["xd"] * y0 - sl * s["yd"]) / (sl * sl + y0 * y0)
                u = np.array([s["xd"], s["yd"], s["alpha_r"], s["alpha_l"], ald, s["t_touchdown_l"],
                              s["t_liftoff_l"]])
                r = st.residual(u)
                assert np.max(np.abs(r[:6])) < 1e-8          # periodicity and the landing
                # the lift-off time: the scheduled formulation locates it by the
                # engine's event search; at these long double supports (σ up to
                # 0.3) the two differ by up to 8e-7
                assert abs(r[6]) < 1e-5
                assert st.loading_margin(u) > 0


def test_without_an_energy_cap_the_timed_start_still_reaches_grounded_running(tmp_path):
    """At full range (E ≤ 1000) the timed running through the model's start
    runs up in energy to the per-branch budget; the start is then followed
    through its other end, the flight vanishing (v 0.348, E 1.0445, the
    independent scheduled formulation's number above), into grounded running
    to its physical end (a pulling leg) — not back from the budget's end,
    which spent the budget again before reaching the start (docs/models.md
    M17 item 6)."""
    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer import ExploreOptions
    from gaitatlas.explorer import timed as T
    from gaitatlas.explorer.driver import Explorer
    from gaitatlas.models import get_model

    m = get_model("biped")
    opt = ExploreOptions(patterns=("symmetric-single-stance",), energy_max=1000.0, speed_max=100.0)
    p = m.spec.params_dict(m.spec.params(None))
    a = Atlas.create(tmp_path / "start.sqlite", m.spec.name, m.spec.version, p, opt.as_dict())
    ex = Explorer(a, m, p, opt)
    with a.transaction():
        for pattern, state in m.timed_starts(p):      # (forward and backward)
            T._from_start(ex, pattern, dict(state), 1000, {})
    grounded = [b for b in a.branches() if "grounded running" in b["name"]]
    assert len(grounded) == 2 and all("pulling leg" in b["stop_reason"] for b in grounded)
    bifs = [b for b in a.bifurcations() if b["kind"] == "footfall_change"]
    assert len(bifs) == 2
    for b in bifs:
        assert abs(b["speed"]) == pytest.approx(0.348, abs=1e-3) and b["energy"] == pytest.approx(1.0445, abs=1e-4)
    a.close()


def test_a_timed_stride_pickles_and_its_mirror_image_solves_the_mirrored_equations():
    """The timed stage's worker processes return timed branches (pickled
    strides: the map rebuilt from model, pattern, parameters and
    tolerances); the mirror image (M16) of a timed gait u = (z, t) is (S z,
    t) with the events relabelled: it solves the image stride's shooting
    equations as u solves its own (independent: the residual is evaluated
    afresh by the engine)."""
    import pickle

    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
    from gaitatlas.gaits.timed import TIME_KEY, TimedStride
    from gaitatlas.models import get_model

    m = get_model("biped")
    p = m.spec.params_dict(m.spec.params(None))
    pattern, state = next(iter(m.timed_starts(p)))
    pmap = PoincareMap("biped", pattern, p, rtol=1e-12, atol=1e-12)
    names = tuple(k[len(TIME_KEY):] for k in state if k.startswith(TIME_KEY))
    st = TimedStride(pmap, EventSchedule(tuple(pmap.spec.event_names.index(n) for n in names), names,
                                         np.array([state[TIME_KEY + n] for n in names])))
    u = solve_shooting(st.problem, np.array([state[k] for k in st.keys]), tol=1e-11).u
    back = pickle.loads(pickle.dumps(st))
    assert back.keys == st.keys and back.schedule.names == st.schedule.names
    assert np.array_equal(back.residual(u), st.residual(u))
    (sym,) = m.section_symmetries(pattern, pmap.keys, p)
    img = st.image(sym)
    v = st.image_point(sym, u)
    assert np.max(np.abs(st.residual(u))) < 1e-10 and np.max(np.abs(img.residual(v))) < 1e-10
    assert img.speed(v) == pytest.approx(-st.speed(u), abs=1e-10) and img.energy(v) == pytest.approx(st.energy(u))
    assert v[0] == -u[0] and np.array_equal(v[st.dim:], u[st.dim:])


def test_a_multiplier_held_at_minus_one_is_no_period_doubling_of_a_timed_branch():
    """gaits/timed.timed_pd_test (docs/models.md M20): a multiplier held at −1
    by the gait's symmetry (timed forward hopping: −1 to 1e-11 along the
    whole branch) gives det(M + I) of random sign; the test leaves it out,
    while a real multiplier crossing −1 still changes its sign, and a
    complex pair on the unit circle leaves it positive."""
    from gaitatlas.gaits.timed import PD_HELD_TOL, timed_pd_test

    rng = np.random.default_rng(3)

    def mono(mus):
        Q = np.linalg.qr(rng.normal(size=(len(mus), len(mus))))[0]
        return lambda u: Q @ np.diag(mus) @ Q.T

    signs = set()
    for k in range(40):   # held at −1 (noise 1e-11), the other multipliers fixed
        held = [-1.0 + 1e-11 * rng.normal(), 0.3, 2.0, 1.0]
        full = np.linalg.det(mono(held)(None) + np.eye(4))
        signs.add(np.sign(full))
        assert timed_pd_test(mono(held)).fn(None) > 0
    assert signs == {-1.0, 1.0}             # det(M + I) alone flips at random
    # a conservative period doubling: a pair on the unit circle (positive)
    # meets at −1 and leaves along the negative axis (μ, 1/μ: negative), the
    # held multiplier beside it
    th = 3.0
    pair = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    M = np.block([[pair, np.zeros((2, 2))], [np.zeros((2, 2)), np.diag([-1.0 + 1e-12, 0.5])]])
    assert timed_pd_test(lambda u: M).fn(None) > 0
    assert timed_pd_test(mono([-1.0 + 1e-12, -0.9, -1 / 0.9, 0.5])).fn(None) < 0
    cross = [timed_pd_test(mono([mu, 1.0, 0.5])).fn(None) for mu in (-0.98, -1.02)]
    assert cross[0] > 0 > cross[1] and PD_HELD_TOL < 1e-6
