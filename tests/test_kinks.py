"""The biped's kinks: numerical ends where nothing changes (docs/models.md M26, §2 Decision 18).

Two pairs of the default atlas's branches of ``symmetric-single-double-stance``
end in the corrector's failure where the map does not fail past the end
(M24's "kink"): forward hopping with two swing oscillations at E 17.9921
(B59/B60) and skipping in place with one at E 2.4753 (B57/B58). On both the
two legs' lift-offs and touch-downs are simultaneous all along (legs together;
legs mirrored in place); the pattern's map is only piecewise smooth across
the branch (a left touch-down first ends the half stride only while the right
foot is within the contact tolerance of the ground, else a further half stride
follows), so the corrector's steps off the branch jump. The timed
continuation (event times as unknowns, the same schedule) passes the end with
no footfall change; its points past the end solve the scipy boundary-value
problem of ``models/biped/bvp.py`` (nothing of the compiled engine) and are
fixed points of the event-driven maps of the pattern and of
``symmetric-double-stance`` (the same gaits, stored there as B45 and B43,
which go on past the end): the gait goes on, the end was the corrector's.
The points below are the default atlas's (d6643ed): the branch's point
KINK_BACK before its end and its last two points."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.models.biped import bvp

PATTERN = "symmetric-single-double-stance"

#: (point ≥ KINK_BACK before the end, last but one, last) of B59 (forward hopping,
#: 2 swing oscillations, legs together) and B57 (skipping in place, 1 swing oscillation,
#: legs mirrored); the direction across the branch (the split of the legs); the energy at the end
HOPPING = ([[5.351147212976692, -2.3313337532864264, 0.957798104725401, 0.9577981047254686],
            [5.4264215991313085, -2.3254056605199747, 0.969963920074668, 0.9699639200783017],
            [5.426421741749742, -2.3254056489358836, 0.9699639433184137, 0.9699639433220474]],
           [0.0, 0.0, 1.0, -1.0], 17.992111449150002)
IN_PLACE = ([[-1.629685329903892e-12, -1.8126268203526783, -0.5179067339700844, 0.5179067339684007],
             [3.156336444042177e-14, -1.8155067419178377, -0.5965006924957361, 0.5965006924960294],
             [-1.2459929379088283e-12, -1.8155082865084589, -0.5965400054002201, 0.596540005388739]],
            [0.0, 0.0, 1.0, 1.0], 2.47531949984369)
CASES = {"hopping": HOPPING, "in place": IN_PLACE}


def _explorer():
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions

    return BranchComputer("biped", None, ExploreOptions(patterns=(PATTERN,)))


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    from gaitatlas.explorer.timed import crossing_result, through_result

    pts, split, e_end = CASES[request.param]
    ex = _explorer()
    pts = np.array(pts)
    res = through_result(ex, PATTERN, pts, 300)
    return request.param, ex, pts, np.array(split) / np.sqrt(2.0), e_end, res, crossing_result(ex, PATTERN, pts, 300)


def test_the_end_is_a_kink_where_the_map_jumps_across_the_branch(case):
    """The map does not fail along the secant past the end (M24's kink), but
    across the branch it is only piecewise smooth: a split of the legs of
    1e-5 one way moves the image linearly (|P(z) − z| ≈ 5e-5 and 1.4e-5), the
    other way it jumps by more than 1 (a further half stride: the left foot
    lands first with the right one above the contact tolerance) or the
    biped falls."""
    from gaitatlas.explorer.ends import probe_past_end
    from gaitatlas.gaits import PoincareMap

    _, _, pts, split, *_ = case
    pm = PoincareMap("biped", PATTERN)
    assert probe_past_end(pm, pts[-1], pts[-2]) == (None, None)
    z = pts[-1]
    moved = []
    for sign in (1.0, -1.0):
        zz = z + sign * 1e-5 * split
        r = pm(zz)
        moved.append(float(np.linalg.norm(r.z - zz)) if r.outcome.ok else np.inf)
    assert 1e-6 < min(moved) < 1e-4         # one side: linear
    assert max(moved) > 1.0                 # the other: a further half stride, or a fall


def test_no_footfall_change_but_the_timed_continuation_passes_the_end(case):
    """crossing_result finds no footfall change; through_result's timed
    continuation has a point before the end and THROUGH_POINTS past it, the
    lift-offs and the touch-downs tied (to 1e-9) along it, the energy past
    the end beyond the end's in the branch's direction."""
    from gaitatlas.explorer.timed import THROUGH_KIND, THROUGH_POINTS

    name, ex, pts, split, e_end, res, crossing = case
    assert crossing is None
    assert res is not None and res.kind == THROUGH_KIND
    assert res.turned == ["liftoff_l = liftoff_r", "touchdown_l = touchdown_r"]
    piece = res.through.pieces[0][0]
    st = piece.stride
    e = (pts[-1] - pts[-2]) / np.linalg.norm(pts[-1] - pts[-2])
    s = [float(np.dot(u[:st.dim] - pts[-1], e)) for u in piece.points[:1 + THROUGH_POINTS]]
    assert s[0] < 0 < s[1] < s[2] < s[3]
    energies = [st.energy(u) for u in piece.points[:1 + THROUGH_POINTS]]
    going_up = ex.context(PATTERN).pmap.energy(pts[-1]) > ex.context(PATTERN).pmap.energy(pts[0])
    assert energies[0] == pytest.approx(e_end, abs=0.1)
    assert all((x > e_end) if going_up else (x < e_end) for x in energies[1:])


def test_the_gaits_past_the_end_solve_the_oracle_and_both_maps(case):
    """The timed gaits before and past the end solve the scipy boundary-value
    problem (bvp.double_stance_half_stride, the schedule's event times) to
    1e-8 and conserve its energy across every event to 1e-9; each is a fixed
    point (1e-8) of the event-driven map of the pattern and of
    symmetric-double-stance's (the same gaits in the other half-stride
    reading, where the default atlas's B45 and B43 hold them)."""
    from gaitatlas.explorer.timed import THROUGH_POINTS
    from gaitatlas.gaits import PoincareMap

    *_, res, _ = case
    piece = res.through.pieces[0][0]
    st = piece.stride
    maps = [PoincareMap("biped", p) for p in (PATTERN, "symmetric-double-stance")]
    for u in piece.points[:1 + THROUGH_POINTS]:
        z, t = u[:st.dim], u[st.dim:]
        order = np.argsort(t, kind="stable")
        r, drift = bvp.double_stance_half_stride(*z, [(st.schedule.names[i], t[i]) for i in order])
        assert np.max(np.abs(r)) < 1e-8
        assert drift < 1e-9
        for pm in maps:
            img = pm(z)
            assert img.outcome.ok and np.max(np.abs(img.z - z)) < 1e-8


def _rec(ex, bid):
    return next(r for r in ex.atlas.branch_records() if r.id == bid)


def _atlas_with(tmp_path, ex_opts, branches):
    """An Explorer on a new atlas holding ``branches`` ((pattern, points) each, stored as event-driven branches)."""
    from gaitatlas.atlas import Atlas, BranchRecord
    from gaitatlas.explorer.driver import Explorer
    from gaitatlas.explorer.options import ExploreOptions

    opts = ExploreOptions(patterns=(PATTERN, "symmetric-double-stance"), **ex_opts)
    atlas = Atlas.create(tmp_path / "a.sqlite", "biped", "1", {}, opts.as_dict())
    probe = Explorer(atlas, "biped", None, opts)
    ids = []
    for pattern, pts in branches:
        ctx = probe.context(pattern)
        recs = [probe.record(ctx, np.asarray(z, float)) for z in pts]
        assert all(r is not None for r in recs)
        ids.append(atlas.add_branch(BranchRecord(pattern, "test", ctx.pmap.keys,
                                                 "Newton corrector failed at step 9; the map does not fail"), recs))
    return Explorer(atlas, "biped", None, opts), ids


def test_the_end_is_joined_to_the_stored_branch_that_holds_its_gaits(case, tmp_path):
    """Where a stored branch of a compatible pattern (symmetric-double-stance,
    the same section) holds the timed continuation's points on both sides of
    the end, the branch is joined to it by a nonsmooth_end bifurcation and no
    branch is added; its stop reason says where the gait goes on, and the
    end no longer counts as a numerical one (numerical_ends.py)."""
    from gaitatlas.explorer.ends import numerical_end
    from gaitatlas.explorer.timed import THROUGH_KIND, _store_graze

    _, _, pts, _, _, res, _ = case
    piece = res.through.pieces[0][0]
    other = [u[:piece.stride.dim] for u in piece.points[:6]]
    ex, (b, o) = _atlas_with(tmp_path, {}, [(PATTERN, pts), ("symmetric-double-stance", other)])
    n = ex.atlas.n_branches()
    _store_graze(ex, _rec(ex, b), res, {})
    assert ex.atlas.n_branches() == n
    bif = [f for f in ex.atlas.bifurcations() if f["kind"] == THROUGH_KIND]
    assert len(bif) == 1 and bif[0]["branches"] == [b, o] and bif[0]["detail"]["stored_before"]
    reason = _rec(ex, b).stop_reason
    assert f"as branch {o} (stored before)" in reason and not numerical_end(reason)


def test_with_nothing_stored_beyond_the_timed_branch_is_stored(case, tmp_path):
    """With no stored branch holding the gaits past the end, the timed
    continuation from the first point past it is followed and stored (a
    branch of the pattern's timed reading, its first point past the end and
    its gaits periodic to 1e-9), joined to the branch by the bifurcation."""
    from gaitatlas.explorer.timed import THROUGH_KIND, _store_graze

    _, _, pts, _, _, res, _ = case
    ex, (b,) = _atlas_with(tmp_path, {"max_points_per_branch": 12}, [(PATTERN, pts)])
    _store_graze(ex, _rec(ex, b), res, {})
    bif = [f for f in ex.atlas.bifurcations() if f["kind"] == THROUGH_KIND]
    assert len(bif) == 1 and not bif[0]["detail"]["stored_before"]
    new = bif[0]["detail"]["beyond"]
    assert bif[0]["branches"] == sorted([b, new])
    rec = _rec(ex, new)
    assert rec.pattern == ex.model.timed_pattern_name(PATTERN)
    points = ex.atlas.points(new)
    assert len(points) >= 3 and all(p["residual"] <= 1e-9 for p in points)
    e = (pts[-1] - pts[-2]) / np.linalg.norm(pts[-1] - pts[-2])
    first = np.array([points[0]["state"][k] for k in ("xd", "yd", "alpha_l", "alpha_r")])
    assert float(np.dot(first - pts[-1], e)) > 0


#: two points of the default atlas's forward hopping with two swing oscillations in
#: symmetric-double-stance (B45), past its fold at E 22.27, on the way down
HOPPING_PAST_FOLD = ([6.139540264053232, -2.1428506602225807, 1.202187856287628, 1.2021878563138704],
                     [6.114861548582022, -2.1388725750123023, 1.2050321746780033, 1.205032174820002])


def test_no_skipping_branch_point_on_fast_forward_hopping():
    """§2 Decision 18: skipping would leave forward hopping where the split
    of the legs' multiplier c of the half-stride map is +1 (Decision 17).
    Read smoothly (the timed stride, the two lift-offs and the two
    touch-downs scheduled apart though simultaneous), c rises from 0.373 at
    E 21.50 to 0.695 at E 20.42 (where the event-driven map's one-sided
    reading stored a branch point) and stays below 0.75 down to E 20.03:
    no skipping branch point. The gaits solve the scipy oracle to 1e-8."""
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
    from gaitatlas.gaits.timed import TimedStride, follow_timed

    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    z0, z1 = (np.array(z) for z in HOPPING_PAST_FOLD)
    sched = EventSchedule.from_map(pm, z0)
    assert sched.names == ("liftoff_l", "liftoff_r", "touchdown_l", "touchdown_r")
    st = TimedStride(pm, sched)
    u = solve_shooting(st.problem, np.concatenate([z0, sched.times]), tol=1e-11).u
    t = np.linalg.svd(st.jacobian(u))[2][-1]
    t = t if np.dot(t[:4], z1 - z0) > 0 else -t
    br = follow_timed(st, u, t, energy_max=30.0, speed_max=10.0, max_points=45, ds_max=0.01)
    split = np.array([0.0, 0.0, 1.0, -1.0]) / np.sqrt(2.0)
    cs, es = [], []
    for v in br.points:
        w, V = np.linalg.eig(st.monodromy(v))
        k = int(np.argmax([abs(np.dot(split, np.real(V[:, i]))) / np.linalg.norm(V[:, i]) for i in range(4)]))
        cs.append(float(w[k].real))
        es.append(st.energy(v))
    assert min(es) < 20.1 and es[0] == pytest.approx(21.5032, abs=1e-3)
    assert cs[0] == pytest.approx(0.373, abs=2e-3)
    assert np.all(np.diff(cs) > 0) and max(cs) < 0.75
    near = int(np.argmin(np.abs(np.array(es) - 20.4262)))
    assert cs[near] == pytest.approx(0.695, abs=0.01)
    for v in br.points[::15]:
        order = np.argsort(v[4:], kind="stable")
        r, drift = bvp.double_stance_half_stride(*v[:4], [(sched.names[i], v[4 + i]) for i in order])
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
