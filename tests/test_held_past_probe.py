"""Numerical ends past a probe that left the branch (docs/models.md M39, §2
Decision 26): the skipping (B159, ``symmetric-double-stance``, v −1.1197,
E 11.2175) and bipedal galloping (B139, ``asymmetric-double-stance``, v
0.0204, E 14.0004) with four swing oscillations of the default atlas (main
8b6751f) end where their corrector stalls; M24's probe along the secant of
the last two points (1e-5 apart) is refused by the section ("footfall
sequence broken") at a point off the branch, where the map's multipliers
are 1e3 … 3e4. The timed continuation from KINK_BACK back holds the gaits
past that failure (the pattern's accurate map maps them onto themselves,
the scipy boundary-value problem solves them) and runs on to where the COM
comes down onto the stance foot: the fall's guard (the COM's height) 3.5e-4
along its last gait. Each against an independent check: the scipy
half stride or full stride (``models/biped/bvp.py``), the scipy reference
path, the COM's lowest height integrated by scipy."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import biped_atlas_with, store_branches

from gaitatlas.models.biped import bvp

pytestmark = pytest.mark.xdist_group("held_past_probe")

#: points of the default atlas (main 8b6751f), section keys (xd, yd, alpha_l,
#: alpha_r): the last one at least 0.05 back from the end (KINK_BACK), and the
#: last two (B159: its points 19, 35, 36; B139: 3, 26, 27)
SKIPPING = ([-1.0986424509895536, -4.387785079295155, 0.24423810581485966, -0.40612692175527493],
            [-1.1485071438113137, -4.384621943936473, 0.251196083126318, -0.41195351456289553],
            [-1.14852900877572, -4.3846205642412395, 0.25119928861449053, -0.4119560118940166])
GALLOPING = ([0.008487313792569189, -5.103507282744796, -0.13957469201199885, 0.19414152799408155],
             [0.021177043835134263, -5.1038495394428045, -0.11644519826954097, 0.24522979671243184],
             [0.02117995004735769, -5.103849517682232, -0.11644108409911967, 0.24524137404747579])
ENDS = {"skipping": ("symmetric-double-stance", SKIPPING, 3.69e-2,
                     "footfall sequence broken: the right leg is in the air at the left touch-down, 3.69e-02 past "
                     "the last point (the pattern's map along the secant of the last two points, M24; stalled: 10 "
                     "steps in a row below 0.001 ds_max)"),
        "galloping": ("asymmetric-double-stance", GALLOPING, 1.41e-2,
                      "footfall sequence broken: the left leg is in the air at the right touch-down, 1.41e-02 past "
                      "the last point (the pattern's map along the secant of the last two points, M24; stalled: 10 "
                      "steps in a row below 0.001 ds_max)")}


@pytest.fixture(scope="module")
def explorer():
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions

    return BranchComputer("biped", None, ExploreOptions(energy_max=15.0, speed_max=3.0))


@pytest.fixture(scope="module")
def results(explorer):
    from gaitatlas.explorer.timed import end_result

    return {name: end_result(explorer, pattern, np.array(pts), 300) for name, (pattern, pts, _, _) in ENDS.items()}


def _past(name, res):
    """(the end, the unit secant, the timed gaits of the branch beyond, the
    index of the first farther from the end than the probe's failure)."""
    _, pts, _, _ = ENDS[name]
    end, prev = np.array(pts[-1]), np.array(pts[-2])
    Q = np.asarray(res.through.pieces[0][0].points, float)
    d = np.linalg.norm(Q[:, :4] - end, axis=1)
    k = int(np.argmax(d > ENDS[name][2]))
    assert d[k] > ENDS[name][2]
    return end, (end - prev) / np.linalg.norm(end - prev), Q, k


@pytest.mark.parametrize("name", list(ENDS))
def test_the_probe_fails_off_the_branch_and_the_map_holds_the_gaits_past_it(explorer, results, name):
    from gaitatlas.explorer.ends import probe_past_end
    from gaitatlas.explorer.timed import HELD_PROBE, THROUGH_KIND, _segment_distance
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.hybrid.reference import reference_poincare_map

    pattern, pts, dist, _ = ENDS[name]
    res = results[name]
    assert res is not None and res.kind == THROUGH_KIND and res.what == HELD_PROBE and res.held
    end, e, Q, k = _past(name, res)
    # M24's probe along the secant: refused by the section ...
    d, out = probe_past_end(explorer.context(pattern).pmap, end, np.array(pts[-2]))
    assert d == pytest.approx(dist, abs=2e-4) and out.section_code
    # ... at a point off the timed branch (far more than the gaits' residuals)
    off = _segment_distance(Q[:, :4], end + d * e)
    assert 1e-4 < off < 2e-3 and float(res.turned[2]) == pytest.approx(off, rel=0.2)
    # the branch beyond starts at the end (its first gait just past it) and
    # runs past the probe's failure; there the pattern's accurate map and the
    # scipy reference path map its gaits onto themselves
    assert np.linalg.norm(Q[0, :4] - end) < 2e-2 and float(np.dot(Q[0, :4] - end, e)) > 0
    pm = PoincareMap("biped", pattern, rtol=1e-12, atol=1e-12)
    for u in list(Q[:k + 1:3]) + [Q[k]]:
        r = pm(u[:4])
        assert r.outcome.ok and np.linalg.norm(r.z - u[:4]) < 1e-9
    ref = PoincareMap("biped", pattern, rtol=1e-11, atol=1e-11)
    for u in (Q[0], Q[k]):
        z, _, _, scode, _ = reference_poincare_map(ref, u[:4])
        assert scode == 0 and np.linalg.norm(z - u[:4]) < 1e-7


def _scipy_residual(stride, u):
    """The scipy boundary-value problem's residual (max-norm) at timed gait
    u: the half stride for the half-stride pattern (with its energy drift),
    the full stride (bvp.residual, both touch-downs and lift-offs) else."""
    names, times = stride.schedule.names, u[4:]
    xd, yd, al, ar = u[:4]
    if stride.pmap.pattern.half_stride:
        r, drift = bvp.double_stance_half_stride(xd, yd, al, ar, list(zip(names, times)))
        return float(np.max(np.abs(r))), drift
    t = dict(zip(names, times))
    s = np.array([0.0, np.cos(ar), xd, yd, al, ar, 0.0, 0.0])
    ald = bvp.stance_rate(s, s[1] * np.tan(al))
    r = bvp.residual(np.array([xd, yd, ar, al, ald, t["touchdown_l"], t["liftoff_l"], t["liftoff_r"],
                               t["touchdown_r"]]))
    return float(np.max(np.abs(r))), 0.0


@pytest.mark.parametrize("name", list(ENDS))
def test_the_timed_gaits_past_the_end_solve_the_scipy_bvp(results, name):
    res = results[name]
    _, _, Q, k = _past(name, res)
    st = res.through.pieces[0][0].stride
    # the gaits from the end to past the probe's failure ...
    for u in list(Q[:k + 1:4]) + [Q[k]]:
        r, drift = _scipy_residual(st, u)
        assert r < 1e-8 and drift < 1e-9
    # ... and at the branch's end, the COM 3.5e-4 above the stance foot,
    # where bvp.residual's fixed rtol 1e-11 over the galloping's full stride
    # (11 √(l0/g)) leaves 8e-8 (the half stride's rtol 1e-12: 1e-8)
    r, drift = _scipy_residual(st, Q[-1])
    assert r < (1e-8 if st.pmap.pattern.half_stride else 2e-7) and drift < 1e-9


def _lowest_com(stride, u):
    """The COM's lowest height (the fall's guard) along the timed gait u, and
    its time: scipy on bvp.rhs from the section (both legs in stance, the
    right foot at sin α_r, the left at y tan α_l), the contacts switched at
    the scheduled events."""
    xd, yd, al, ar = u[:4]
    s = np.array([0.0, np.cos(ar), xd, yd, al, ar, 0.0, 0.0])
    feet, contact = [s[1] * np.tan(al), np.sin(ar)], [True, True]
    s[6], s[7] = bvp.stance_rate(s, feet[0]), bvp.stance_rate(s, feet[1])
    low, t_low, t0 = np.inf, 0.0, 0.0
    for name, te in sorted(zip(stride.schedule.names, u[4:]), key=lambda x: x[1]):
        sol = solve_ivp(bvp.rhs, (t0, te), s, method="DOP853", rtol=1e-12, atol=1e-12, args=(contact, feet),
                        dense_output=True)
        ts = np.linspace(t0, te, 4001)
        y = sol.sol(ts)[1]
        if y.min() < low:
            low, t_low = float(y.min()), float(ts[np.argmin(y)])
        s, t0 = sol.y[:, -1].copy(), te
        kind, leg = name.split("_")
        i = 0 if leg == "l" else 1
        if kind == "liftoff":
            s[4 + i] = np.arctan2(feet[i] - s[0], s[1])
            s[6 + i] = bvp.stance_rate(s, feet[i])
            contact[i] = False
        else:
            contact[i], feet[i] = True, s[0] + np.sin(s[4 + i])
            s[6 + i] = bvp.stance_rate(s, feet[i])
    return low, t_low


@pytest.mark.parametrize("name", list(ENDS))
def test_the_timed_branch_ends_where_the_com_comes_down_onto_the_stance_foot(results, name):
    from gaitatlas.explorer.ends import split_reason
    from gaitatlas.explorer.timed import _timed_end

    res = results[name]
    br = res.through.pieces[-1][0]
    assert len(res.through.pieces) == 1
    why = _timed_end(br)
    head, _ = split_reason(why)
    assert head == "fell"
    guard = float(re.search(r"fall's guard ([-+0-9.e]+)", why).group(1))
    assert 0 < guard < 1e-2
    # scipy: the COM's lowest height along the last gait is that guard, in
    # mid-stance, and it has fallen from the first gait past the end
    low, t = _lowest_com(br.stride, br.points[-1])
    assert low == pytest.approx(guard, rel=2e-2, abs=1e-6) and 0.35 < t < 0.45
    assert _lowest_com(br.stride, br.points[0])[0] > 5 * low


@pytest.fixture(scope="module")
def stored(tmp_path_factory, results):
    """A small atlas holding the two ends' last points as event-driven
    branches and the skipping's mirror image (B160), and what the timed
    stage stores past them (M39; the image's result mapped, M16)."""
    from gaitatlas.explorer.follow import own_symmetries
    from gaitatlas.explorer.timed import _store_graze, image_graze

    ends = [(name, pattern, pts, why) for name, (pattern, pts, _, why) in ENDS.items()]
    a, ex, ids = biped_atlas_with(tmp_path_factory.mktemp("held") / "a.sqlite", ends,
                                  energy_max=15.0, speed_max=3.0)
    pattern = ENDS["skipping"][0]
    sym = own_symmetries(ex, pattern)[0]
    image = [sym.matrix @ np.array(z) for z in SKIPPING]
    ids.update(store_branches(a, ex, [("image", pattern, image, ENDS["skipping"][3])]))
    recs = {b.id: b for b in a.branch_records()}
    with a.transaction():
        stage: dict = {}
        _store_graze(ex, recs[ids["skipping"]], results["skipping"], stage)
        _store_graze(ex, recs[ids["galloping"]], results["galloping"], stage)
        _store_graze(ex, recs[ids["image"]], image_graze(ex, results["skipping"], sym), stage,
                     f" (the mirror image of the one past branch {ids['skipping']})")
    yield a, ids, sym
    a.close()


def test_the_stage_stores_the_branch_beyond_and_the_event_driven_branch_goes_on_as_it(stored, results):
    from gaitatlas.atlas.store import split_timed, stop_reason_class
    from gaitatlas.explorer.ends import numerical_end, split_reason

    a, ids, sym = stored
    br = {b["id"]: b for b in a.branches()}
    bifs = [f for f in a.bifurcations() if f["kind"] == "nonsmooth_end"]
    assert len(bifs) == 3
    beyond = {}
    for name in ("skipping", "galloping", "image"):
        b = br[ids[name]]
        # goes on: not a numerical end any more, the probe's words kept at its head
        assert stop_reason_class(b["stop_reason"]) == "goes on past a nonsmooth end"
        assert not numerical_end(b["stop_reason"])
        assert b["stop_reason"].startswith("footfall sequence broken")
        (bif,) = [f for f in bifs if ids[name] in f["branches"]]
        (t,) = [x for x in bif["branches"] if x != ids[name]]
        assert f"as branch {t} (M39, bifurcation {bif['id']})" in b["stop_reason"]
        assert bif["detail"]["beyond"] == t and bif["detail"]["probe_failed_at"] == pytest.approx(ENDS.get(
            name, ENDS["skipping"])[2], abs=2e-4)
        tb = br[t]
        assert tb["pattern"] == ENDS.get(name, ENDS["skipping"])[0] + "+times"
        began, ends = split_timed(tb["stop_reason"])
        assert began.startswith(f"past the end of branch {ids[name]}")
        assert split_reason(ends)[0] == "fell" and "fall's guard" in ends
        beyond[name] = t
    assert "(the mirror image of the one past branch" in br[beyond["image"]]["stop_reason"]
    # the image's timed gaits are the skipping's mirrored, point by point
    P = np.array([list(q["state"].values()) for q in a.points(beyond["skipping"])])
    Q = np.array([list(q["state"].values()) for q in a.points(beyond["image"])])
    assert P.shape == Q.shape and P.shape[0] == len(results["skipping"].through.pieces[0][0].points)
    assert np.allclose(sym.matrix @ P[:, :4].T, Q[:, :4].T, rtol=0, atol=1e-9)


#: the reduced atlas: the skipping with four swing oscillations (B159/B160 of
#: the default atlas) is its 34th/35th branch; 57 branches on main (40 CPU s)
REDUCED = dict(patterns=("symmetric-double-stance",), energy_max=11.3, speed_max=1.2)


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("held-reduced") / "sds.sqlite"
    explore(path, "biped", options=ExploreOptions(**REDUCED)).close()
    a = Atlas.open(path)
    yield a
    a.close()


@pytest.mark.slow
def test_in_the_reduced_atlas_the_skipping_goes_on_as_a_timed_branch_to_a_fall(reduced):
    from gaitatlas.atlas.store import split_timed, stop_reason_class
    from gaitatlas.explorer.ends import numerical_end, split_reason
    from gaitatlas.gaits import PoincareMap

    a = reduced
    br = {b["id"]: b for b in a.branches()}
    ends = [b for b in br.values() if b["pattern"] == "symmetric-double-stance"
            and b["name"].endswith("4 swing osc.") and "(M39" in (b["stop_reason"] or "")]
    assert len(ends) == 2
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    speeds = []
    for b in ends:
        assert stop_reason_class(b["stop_reason"]) == "goes on past a nonsmooth end"
        assert not numerical_end(b["stop_reason"])
        t = int(re.search(r"as branch (\d+) \(M39", b["stop_reason"]).group(1))
        began, end = split_timed(br[t]["stop_reason"])
        assert began.startswith(f"past the end of branch {b['id']}")
        assert split_reason(end)[0] == "fell"
        assert 0 < float(re.search(r"fall's guard ([-+0-9.e]+)", end).group(1)) < 1e-2
        last = a.points(b["id"])[-1]["state"]
        z_end = np.array([last[k] for k in ("xd", "yd", "alpha_l", "alpha_r")])
        pts = a.points(t)
        names = [k[2:] for k in pts[0]["state"] if k.startswith("t_")]
        past = 0
        for p in pts:
            s = p["state"]
            z = np.array([s[k] for k in ("xd", "yd", "alpha_l", "alpha_r")])
            if np.linalg.norm(z - z_end) > 3.7e-2 and past:
                break
            past += np.linalg.norm(z - z_end) > 3.7e-2
            # a fixed point of the accurate map, a solution of the scipy half stride
            r = pm(z)
            assert r.outcome.ok and np.linalg.norm(r.z - z) < 1e-9
            res, drift = bvp.double_stance_half_stride(*z, [(n, s["t_" + n]) for n in names])
            assert np.max(np.abs(res)) < 1e-8 and drift < 1e-9
        assert past
        speeds.append(pts[-1]["speed"])
    assert speeds[0] == pytest.approx(-speeds[1], abs=1e-9) and abs(speeds[0]) == pytest.approx(1.1572, abs=1e-3)
