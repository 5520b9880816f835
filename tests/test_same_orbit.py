"""M41: a branch that runs along a stored branch of another section pattern with
the same coordinates and map end (the biped's symmetric-double-stance and
symmetric-single-double-stance: the right touch-down with the left leg in stance,
half a stride), from its start to where that one ends, is the same gait seen from
the other section, and is not stored twice.

A reduced atlas of the two patterns (E ≤ 1.2, no timed stage). Skipping in place
leaves both patterns' hopping in place at E 1.1726; the
symmetric-single-double-stance copy ends inside the symmetric-double-stance one
(at E 1.0151, where its continuation stops at the simultaneous touch-downs) and
is kept: its end is its own.
At its branch point (E 1.16) the forward and backward 4-beat hopping with one
swing oscillation (M45: so named from either section) leave it, gaits that symmetric-double-stance's skipping in place
has branched to already: those tasks are duplicates of the stored branches,
connected to their bifurcation (on main, 8b6751f, they were stored again, the
default atlas's B161–B164, 18 and 37 points, and the timed stage followed the
graze at B162's end again, B225: the same gaits as B202). Checked against what
the explorer does not use: the scipy reference integrator of the other
pattern's map maps every stored gait of the kept branch onto itself (the orbit
seen from the other section is the same orbit), and the other pattern's
continuation from the duplicate task's seed runs along the kept branch."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
import pytest

pytestmark = pytest.mark.xdist_group("same_orbit")

P2, P3 = "symmetric-double-stance", "symmetric-single-double-stance"


@pytest.fixture(scope="module")
def atlas_path(tmp_path_factory):
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("same_orbit") / "a.sqlite"
    explore(path, "biped", options=ExploreOptions(patterns=(P2, P3), energy_max=1.2, scheduled=False),
            workers=1).close()
    return path


@pytest.fixture(scope="module")
def con(atlas_path):
    con = sqlite3.connect(atlas_path)
    con.row_factory = sqlite3.Row
    yield con
    con.close()


def _points(con, bid):
    return np.array([list(json.loads(r["state"]).values())
                     for r in con.execute("SELECT state FROM points WHERE branch_id=? ORDER BY idx", (bid,))])


def _duplicates(con):
    return [r for r in con.execute("SELECT * FROM tasks WHERE status='duplicate' AND pattern=?", (P3,))
            if "the same gait seen from the symmetric-double-stance section" in (r["note"] or "")]


def test_compatible_patterns_are_the_same_map_end():
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions
    from gaitatlas.explorer.sameorbit import compatible_patterns

    ex = BranchComputer("biped", None, ExploreOptions())
    assert compatible_patterns(ex, P2) == [P3]
    assert compatible_patterns(ex, P3) == [P2]
    # a full stride from the same section is another map (its fixed points include asymmetric gaits)
    assert compatible_patterns(ex, "asymmetric-double-stance") == []


def test_the_second_copy_is_connected_not_stored(con):
    dups = _duplicates(con)
    assert len(dups) == 4   # forward and backward, each from both sides of the branch point
    kept_names = set()
    for t in dups:
        kept = con.execute("SELECT * FROM branches WHERE id=?", (t["branch_id"],)).fetchone()
        # named as main's P3 copies (B161–B164) were: M45, one orbit one class
        assert kept["pattern"] == P2 and kept["name"].startswith("4-beat hopping")
        kept_names.add(kept["name"])
        # the task's bifurcation (on P3's skipping in place) starts the kept branch
        bif = con.execute("SELECT * FROM bifurcations WHERE id=?", (t["bifurcation_id"],)).fetchone()
        on = con.execute("SELECT * FROM branches WHERE id=?", (bif["branch_id"],)).fetchone()
        assert bif["pattern"] == P3 and bif["kind"] == "branch_point"
        assert on["pattern"] == P3 and on["name"].startswith("skipping in place")
        roles = {r["branch_id"]: r["role"] for r in
                 con.execute("SELECT * FROM connections WHERE bifurcation_id=?", (bif["id"],))}
        assert roles[kept["id"]] == "start"
    assert kept_names == {f"4-beat hopping{w}, {d}, 1 swing osc." for d in ("forward", "backward") for w in
                          ("", " → skipping → double-humped walking → level walking → triple-humped walking")}
    # P3 keeps its hopping and skipping in place only
    names = sorted(r["name"] for r in con.execute("SELECT name FROM branches WHERE pattern=?", (P3,)))
    assert names == [f"hopping in place ({P3})", "skipping in place, left leg in front, 0 swing osc.",
                     "skipping in place, right leg in front, 0 swing osc."]


def test_a_copy_that_ends_inside_is_kept(con):
    """P3's skipping in place lies on P2's from its start, but ends 0.24 inside it
    (at E 1.0151 its continuation stops where the simultaneous touch-downs part in
    its reading; the timed stage goes on past that end): its end is its own."""
    for side in ("right", "left"):
        name = f"skipping in place, {side} leg in front, 0 swing osc."
        (b3,), (b2,) = ([r["id"] for r in con.execute("SELECT id FROM branches WHERE pattern=? AND name=?", (p, name))]
                        for p in (P3, P2))
        p3, p2 = _points(con, b3), _points(con, b2)
        assert np.min(np.linalg.norm(p2 - p3[-1], axis=1)) < 2e-3          # on it ...
        assert min(np.linalg.norm(p3[-1] - p2[0]), np.linalg.norm(p3[-1] - p2[-1])) > 0.2   # ... not at its end


def test_the_orbit_seen_from_the_other_section_is_the_kept_one(con):
    """Every third stored gait z of each kept P2 branch: the scipy reference
    integrator gives the same image from both sections' maps (P3's half stride
    is P2's: one orbit) to 1e-10 (measured: bit for bit), and P3's compiled map
    (rtol = atol = 1e-12) and that image fix z to 2e-9 (measured 1.15e-9: the
    stored gaits are the corrector's, periodic to its tolerance in the
    explorer's map)."""
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.hybrid.reference import reference_poincare_map

    maps = {p: PoincareMap("biped", p, rtol=1e-12, atol=1e-12) for p in (P2, P3)}
    dups = _duplicates(con)
    assert dups
    fixed = same = off = 0.0
    for t in dups:
        pts = _points(con, t["branch_id"])
        assert len(pts) >= 10
        for z in pts[::3]:
            fixed = max(fixed, float(np.max(np.abs(maps[P3].image(z) - z))))
            img = {}
            for p in (P2, P3):
                img[p], _, _, code, _ = reference_poincare_map(maps[p], z)
                assert img[p] is not None and code == 0
            same = max(same, float(np.max(np.abs(img[P3] - img[P2]))))
            off = max(off, float(np.max(np.abs(img[P3] - z))))
    assert fixed <= 2e-9 and same <= 1e-10 and off <= 2e-9


def test_the_duplicate_tasks_branch_runs_along_the_kept_one(con, atlas_path):
    """The P3 continuation from the duplicate task's seed (what main stored):
    every point from the fourth on within the duplicate tolerance of the kept
    branch's polyline, and P3's branch is found by same_gait_branch from its
    start; the same points behind an approach from elsewhere are a junction."""
    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer.driver import Explorer
    from gaitatlas.explorer.follow import compute_task
    from gaitatlas.explorer.geometry import distances_to_branches
    from gaitatlas.explorer.options import ExploreOptions
    from gaitatlas.explorer.sameorbit import same_gait_branch

    with Atlas.open(atlas_path) as atlas:
        ex = Explorer(atlas, "biped", None, ExploreOptions(patterns=(P2, P3), energy_max=1.2, scheduled=False))
        task = next(t for t in atlas.finished_tasks() if t.id == _duplicates(con)[0]["id"])
        res = compute_task(ex, task)
        assert res.outcome == "branch" and len(res.points) >= 8
        kept = task.branch_id
        d, which = distances_to_branches({kept: ex.context(P2).branch_points[kept]}, res.points)
        assert np.all(d[3:] < ex.opt.duplicate_tol) and np.all(which == kept)
        same = same_gait_branch(ex, P3, 1, res.points)
        assert same is not None and same.start and same.which == kept and same.pattern == P2
        assert same.residual <= 1e-9
        # an approach from 0.1 away (first along the kept branch's normal, then onto it)
        off = res.points[:4] + np.array([0.0, 0.1, 0.0, 0.0])
        joined = same_gait_branch(ex, P3, 1, np.vstack([off, res.points[4:]]))
        assert joined is not None and not joined.start and joined.k == 4 and joined.which == kept
        # a branch that leaves the kept one again is not it
        away = np.vstack([res.points, res.points[-1] + np.array([0.0, 0.1, 0.0, 0.0])])
        assert same_gait_branch(ex, P3, 1, away) is None


def test_a_footfall_change_located_twice_is_followed_once(con, atlas_path, tmp_path):
    """The timed stage's check (``timed.same_change_branch``): a piece past a
    footfall change that starts on a timed branch stored in the stage, of the
    same stride, whose stored gaits the stride fixes, is that branch; not one
    excluded (the pieces of its own run) nor one that starts 0.1 away."""
    import shutil

    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer.driver import Explorer
    from gaitatlas.explorer.options import ExploreOptions
    from gaitatlas.explorer.timed import _limits, _store_piece, graze_start, piece_records, same_change_branch
    from gaitatlas.gaits.timed import follow_timed

    path = tmp_path / "b.sqlite"
    shutil.copy(atlas_path, path)
    (bid,) = [r["id"] for r in con.execute(
        "SELECT id FROM branches WHERE pattern=? AND name LIKE '4-beat hopping → %walking, forward%'", (P2,))]
    with Atlas.open(path, writable=True) as atlas:
        ex = Explorer(atlas, "biped", None, ExploreOptions(patterns=(P2, P3), energy_max=1.2, scheduled=False))
        pts = np.array([list(p["state"].values()) for p in atlas.points(bid)])
        stride, un, ub = graze_start(ex, P2, pts)
        br = follow_timed(stride, un, un - ub, **_limits(ex, 8))
        assert len(br.points) >= 6
        with atlas.transaction():
            got = _store_piece(ex, br, "a test piece", {}, piece_records(br))
        assert got is not None
        tid = got[0]
        ex.ctx.setdefault(("timed polylines", P2), []).append((tid, np.asarray(br.points, float)[:, :stride.dim]))
        later = np.asarray(br.points[2:], float)
        assert float(np.max(np.abs(stride.residual(later[0])))) <= 1e-9
        assert same_change_branch(ex, stride, later) == tid
        assert same_change_branch(ex, stride, later, exclude=(tid,)) is None
        off = later.copy()
        off[:, 1] += 0.1
        assert same_change_branch(ex, stride, off) is None


def test_one_orbit_one_class_from_both_sections(con):
    """M45: the gait class is the orbit's. Every other stored gait z of each kept
    P2 branch (and of P2's skipping in place, which P3's copy lies on) has
    metrics from both sections' maps and the biped's classifier gives it the
    same class from either pattern, the stored one. Not vacuous: the kept
    branches pass 4-beat hopping near their branch point (E 1.16) — on
    `sameorbit` P2 named those gaits skipping and P3 4-beat hopping."""
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.gaits.metrics import gait_metrics
    from gaitatlas.models.biped.classes import classify

    maps = {p: PoincareMap("biped", p) for p in (P2, P3)}
    bids = {t["branch_id"] for t in _duplicates(con)}
    bids |= {r["id"] for r in con.execute("SELECT id FROM branches WHERE pattern=? AND name LIKE 'skipping in place%'",
                                          (P2,))}
    assert len(bids) == 6
    seen = set()
    for bid in sorted(bids):
        rows = con.execute("SELECT state, gait_class FROM points WHERE branch_id=? ORDER BY idx", (bid,)).fetchall()
        for r in rows[::2]:
            state = json.loads(r["state"])
            z = np.array(list(state.values()))
            cls = {p: classify(p, gait_metrics(maps[p], z, samples_per_stride=240), state) for p in (P2, P3)}
            assert cls[P2] == cls[P3] == r["gait_class"], (bid, state, cls, r["gait_class"])
            seen.add(cls[P2])
    assert {"4-beat hopping", "skipping", "skipping in place"} <= seen
