"""Continuation of biped gaits, the explorer and the SQLite atlas."""

from __future__ import annotations

import json
import math
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from conftest import assert_bad_input, kill_after_tasks, snapshot

from gaitatlas.atlas import Atlas, AtlasError
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.gaits.poincare import PoincareMap

HOP_YD = -math.pi / (2 * math.sqrt(5))
SMALL = dict(patterns=("asymmetric-double-stance",), energy_max=2.0, max_branches=14)
EXE = [sys.executable, "-m", "gaitatlas.cli"]


@pytest.fixture(scope="module")
def hopping_atlas(hopping_atlas14_path):
    a = Atlas.open(hopping_atlas14_path)  # conftest: SMALL, built once per session
    yield a
    a.close()


def test_forward_hopping_branch_keeps_the_bifurcation_touchdown_speed(hopping_atlas):
    branches = hopping_atlas.branches()
    hop = [b for b in branches if b["name"].startswith("hopping, forward")]
    assert hop, [b["name"] for b in branches]
    pts = hopping_atlas.points(hop[0]["id"])
    yd = np.array([p["state"]["yd"] for p in pts])
    assert np.max(np.abs(yd - HOP_YD)) < 1e-6
    speeds = np.array([p["speed"] for p in pts])
    assert speeds.max() > 0.5 and np.all(speeds > 0)
    assert {p["gait_class"] for p in pts} == {"hopping"}


def test_every_stored_point_is_periodic_to_1e_9(hopping_atlas):
    pmap = PoincareMap("biped", "asymmetric-double-stance")
    rng = np.random.default_rng(1)
    worst = 0.0
    for b in hopping_atlas.branches():
        pts = hopping_atlas.points(b["id"])
        for p in [pts[i] for i in rng.choice(len(pts), size=min(8, len(pts)), replace=False)]:
            z = pmap.vector(p["state"])
            r = pmap(z)
            assert r.outcome.ok
            worst = max(worst, float(np.max(np.abs(r.z - z))))
            assert p["residual"] <= 1e-9
    assert worst <= 1e-9


def test_branch_points_have_a_second_neutral_direction(hopping_atlas):
    pmap = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    bps = [b for b in hopping_atlas.bifurcations() if b["kind"] == "branch_point"]
    assert len(bps) >= 3
    for b in bps:
        J, _ = pmap.jacobian(pmap.vector(b["state"]), 1e-6)
        sv = np.linalg.svd(J - np.eye(4), compute_uv=False)
        # J - I loses a second rank: the extra multiplier +1
        assert sv[-2] < 1e-5 * sv[0], (b["id"], sv)
        if b["extra_multiplier"] == pytest.approx(np.sort(np.abs(np.linalg.eigvals(J) - 1.0))[1], rel=1e-3):
            # located with the central-difference monodromy (not on a kink, see below)
            assert b["singular_value"] == pytest.approx(sv[-2], rel=1e-3, abs=1e-9)
        mu = np.sort(np.abs(np.linalg.eigvals(J) - 1.0))
        print(b["id"], b["state"], "sigma2 %.1e" % sv[-2], "|mu-1| %.1e %.1e" % (mu[0], mu[1]))
    in_place = [b for b in bps if b["speed"] == 0.0 and b["state"]["xd"] == 0.0]
    for b in in_place:
        mu = np.sort(np.abs(np.array([complex(*m) for m in b["multipliers"]]) - 1.0))
        assert mu[1] <= 1e-6, (b["id"], mu)
    first = min(in_place, key=lambda b: -b["state"]["yd"])
    assert first["state"]["yd"] == pytest.approx(HOP_YD, abs=1e-6)


def test_every_branch_point_has_its_extra_multiplier_at_plus_one(hopping_atlas):
    """|μ − 1| ≤ 1e-6 for the second multiplier at every branch point,
    recomputed here from the stored state: with central differences where
    the map is smooth, and with each smooth piece's one-sided monodromy where
    the point sits on a kink (the legs' simultaneous lift-offs on the split
    in-place orbits), the branch point being that of one piece."""
    from gaitatlas.continuation.gaits import GaitFamily

    pmap = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    fam = GaitFamily(pmap, 1e-6)
    bps = [b for b in hopping_atlas.bifurcations() if b["kind"] == "branch_point"]
    kinked = 0
    for b in bps:
        assert b["extra_multiplier"] <= 1e-6, (b["id"], b["extra_multiplier"])
        z = pmap.vector(b["state"])
        orders = fam.kink_orders(z)
        Js = [fam.monodromy(z)] + ([] if len(orders) == 1 else [fam.side_monodromy(z, o) for o in orders])
        kinked += len(orders) > 1
        best = min(np.sort(np.abs(np.linalg.eigvals(J) - 1.0))[1] for J in Js)
        assert best <= 2e-6, (b["id"], best, len(orders))
    assert kinked >= 2  # the galloping-in-place branch points


def test_bipedal_galloping_branches_off_forward_hopping(tmp_path):
    a = explore(tmp_path / "gallop.sqlite", "biped",
                options=ExploreOptions(patterns=("asymmetric-double-stance",), energy_max=3.0,
                                       max_branches=40))
    names = {b["id"]: b["name"] for b in a.branches()}
    gallops = [b for b in a.branches() if b["name"].startswith("bipedal galloping")]
    assert gallops
    # a galloping branch starts at a bifurcation that lies on a hopping branch
    starts = {f: [bid for bid in bif["branches"]] for bif in a.bifurcations() for f in [bif["id"]]}
    ok = False
    for g in gallops:
        for fid in g["from"]:
            if any(names[bid].startswith("hopping,") for bid in starts[fid] if bid != g["id"]):
                ok = True
    assert ok
    a.close()


def test_running_in_place_gives_running_with_one_two_three_swing_oscillations(tmp_path):
    a = explore(tmp_path / "run.sqlite", "biped",
                options=ExploreOptions(patterns=("symmetric-single-stance",), energy_max=3.0))
    runs = [b for b in a.branches() if b["name"].startswith("running,")]
    osc = {int(b["name"].split(", ")[2].split()[0]) for b in runs if len(b["name"].split(", ")) > 2}
    assert {1, 2, 3} <= osc
    directions = {b["name"].split(", ")[1] for b in runs}
    assert directions == {"forward", "backward"}
    a.close()


def test_atlas_is_plain_sqlite_with_the_documented_tables(hopping_atlas):
    conn = sqlite3.connect(hopping_atlas.path)
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"meta", "branches", "points", "bifurcations", "connections", "tasks"} <= tables
    # WAL while an exploration writes it; closed, a plain file (nothing beside it)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    assert not os.path.exists(f"{hopping_atlas.path}-wal")
    n = conn.execute("SELECT COUNT(*) FROM points").fetchone()[0]
    assert n == sum(b["points"] for b in hopping_atlas.branches())
    state = json.loads(conn.execute("SELECT state FROM points LIMIT 1").fetchone()[0])
    assert set(state) == {"xd", "yd", "alpha_l", "alpha_r"}
    conn.close()


def _atlas_fingerprint(path):
    with Atlas.open(path) as a:
        br = [(b["pattern"], b["name"], b["points"], round(b["energy_range"][1], 9)) for b in a.branches()]
        bf = [(b["kind"], tuple(round(v, 8) for v in b["state"].values())) for b in a.bifurcations()]
    return br, bf


def test_resume_after_a_kill_gives_the_same_atlas(tmp_path):
    args = ["explore", "biped", "--pattern", "asymmetric-double-stance", "--energy-max", "2.0",
            "--max-branches", "14", "-q"]
    ref = tmp_path / "ref.sqlite"
    subprocess.run(EXE + args + ["--out", str(ref)], check=True, capture_output=True, timeout=600)
    out = tmp_path / "killed.sqlite"
    proc = subprocess.Popen(EXE + args + ["--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    kill_after_tasks(proc, out, 2, timeout=300)
    with Atlas.open(out) as a:  # what the killed run left: incomplete, but whole branches
        before = {b["id"]: (b, a.points(b["id"])) for b in a.branches()}
        status, pending = a.meta()["status"], a.summary()["tasks_pending"]
    assert status == "running" and pending > 0
    assert 0 < len(before) < len(_atlas_fingerprint(ref)[0])
    assert all(b["points"] == len(pts) for b, pts in before.values())
    p = subprocess.run(EXE + args + ["--out", str(out), "--resume"], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    assert _atlas_fingerprint(out) == _atlas_fingerprint(ref)
    with Atlas.open(ref) as a:
        ref_status = a.meta()["status"]  # 'running' if the branch budget left tasks queued
    with Atlas.open(out) as a:  # resuming, not restarting: what was stored is untouched
        assert a.meta()["status"] == ref_status
        after = {b["id"]: b for b in a.branches()}
        for bid, (b, pts) in before.items():
            assert {k: after[bid][k] for k in ("name", "pattern", "points", "stop_reason")} == \
                {k: b[k] for k in ("name", "pattern", "points", "stop_reason")}
            assert a.points(bid) == pts


@pytest.mark.parametrize("extra, needle", [
    (["--max-points", "-5"], "--max-points"),
    (["--pattern", "trotting"], "unknown pattern"),
    (["--energy-max", "-1"], "energy_max"),
    (["--task-order", "newest"], "--task-order"),
    (["--branch-budget", "images"], "--branch-budget"),
])
def test_bad_explore_options_get_one_line_and_nothing_is_written(tmp_path, extra, needle):
    out = tmp_path / "bad.sqlite"
    before = snapshot(tmp_path)
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(out), "-q"] + extra,
                       capture_output=True, text=True, timeout=120)
    assert_bad_input(p.returncode, p.stderr, needle, before=before, root=tmp_path)


def test_existing_atlas_of_another_model_is_refused(tmp_path):
    path = tmp_path / "other.sqlite"
    Atlas.create(path, "bouncing_ball", "1", {"e": 1.0}, {}).close()
    with pytest.raises(AtlasError, match="bouncing_ball"):
        explore(path, "biped", options=ExploreOptions(**SMALL), resume=True)
    before = snapshot(tmp_path)
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(path), "--resume", "-q"],
                       capture_output=True, text=True, timeout=120)
    assert_bad_input(p.returncode, p.stderr, "bouncing_ball", before=before, root=tmp_path)
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(path), "-q"],
                       capture_output=True, text=True, timeout=120)
    assert_bad_input(p.returncode, p.stderr, "exists", before=before, root=tmp_path)


def test_atlas_cli_json_views(hopping_atlas):
    path = str(hopping_atlas.path)
    s = json.loads(subprocess.run(EXE + ["atlas", "summary", path, "--json"], capture_output=True,
                                  text=True, check=True).stdout)
    assert s["model"] == "biped" and s["branches"] == len(hopping_atlas.branches())
    # every limit the exploration applied: SMALL's, the biped's own (Model.explore_limits), the defaults
    assert s["limits"] == {"energy_max": 2.0, "speed_max": 100.0, "max_swing_oscillations": 7, "max_period": 1,
                           "max_branches": 14, "max_points": 200000, "max_points_per_branch": 250}
    br = json.loads(subprocess.run(EXE + ["atlas", "branches", path, "--json"], capture_output=True,
                                   text=True, check=True).stdout)
    assert {"id", "name", "pattern", "points", "gait_classes", "speed_range", "energy_range",
            "from", "to"} <= set(br[0])
    bf = json.loads(subprocess.run(EXE + ["atlas", "bifurcations", path, "--json"],
                                   capture_output=True, text=True, check=True).stdout)
    assert {"id", "kind", "branches", "state", "energy", "speed", "extra_multiplier"} <= set(bf[0])
    for b in bf:  # the reported distance is that of the stored multipliers
        mu = np.array([complex(*m) for m in b["multipliers"]])
        if b["kind"] == "branch_point":
            assert b["extra_multiplier"] == pytest.approx(np.sort(np.abs(mu - 1.0))[1], rel=1e-12)
        elif b["kind"] == "period_doubling":
            assert b["extra_multiplier"] == pytest.approx(np.min(np.abs(mu + 1.0)), rel=1e-12)
        elif b["kind"] == "fold":
            assert b["extra_multiplier"] is None
    pts = json.loads(subprocess.run(EXE + ["atlas", "points", path, "--branch", str(br[1]["id"]),
                                           "--json"], capture_output=True, text=True,
                                    check=True).stdout)
    assert len(pts) == br[1]["points"]
    assert {"state", "speed", "energy", "gait_class", "multipliers", "footfalls"} <= set(pts[0])
    root = hopping_atlas.path.parent
    before = snapshot(root)
    p = subprocess.run(EXE + ["atlas", "points", path, "--branch", "9999", "--json"],
                       capture_output=True, text=True)
    assert_bad_input(p.returncode, p.stderr, "9999", before=before, root=root)


def test_event_counts_may_change_by_whole_phases_only():
    from gaitatlas.continuation.gaits import event_counts, same_events_up_to_phases

    walk = event_counts(("liftoff_l", "touchdown_l"))
    skip = event_counts(("liftoff_l", "liftoff_r", "touchdown_r", "touchdown_l"))
    graze = event_counts(("liftoff_l", "liftoff_r", "touchdown_l"))
    assert same_events_up_to_phases(skip, walk)          # a flight phase of r is born
    assert not same_events_up_to_phases(graze, walk)     # a lift-off without its landing
    assert not same_events_up_to_phases(event_counts(("liftoff_l", "fall")), walk)


def test_single_double_stance_pattern_grows_walking_out_of_4_beat_hopping(tmp_path):
    """docs/models.md B8: from bouncing in place the single/double-stance pattern
    gives 4-beat hopping, which turns into walking as the speed grows; the
    walking branch passes double-humped, level and triple-humped walking."""
    a = explore(tmp_path / "walk.sqlite", "biped",
                options=ExploreOptions(patterns=("symmetric-single-double-stance",), energy_max=1.2))
    walks, past_graze = [], []
    for b in a.branches():
        pts = a.points(b["id"])
        seq = [p["gait_class"] for p in pts]
        if "triple-humped walking" in seq:
            # the event-driven branches, and the timed stage's continuations of
            # their triple-humped walking past the swing foot's graze (M14)
            (walks if b["pattern"] == "symmetric-single-double-stance" else past_graze).append((b, pts, seq))
    assert len(walks) == 2  # forward and its mirror image, backward
    grazes = {f["id"]: f for f in a.bifurcations() if f["kind"] == "swing_graze"}
    changes = {f["id"]: f for f in a.bifurcations() if f["kind"] == "footfall_change"}
    # past a footfall change: the backward walking past the two flights (docs/models.md §2 Decision 14)
    past_change = [w for w in past_graze if w[0]["from"] and w[0]["from"][0] in changes]
    past_graze = [w for w in past_graze if w[0]["from"] and w[0]["from"][0] in grazes]
    assert len(past_graze) == 2
    assert len(past_change) == 1
    b, pts, seq = past_change[0]
    assert changes[b["from"][0]]["detail"]["change"] == "vanished"
    assert seq[0] == "triple-humped walking" and "double-humped walking" in seq
    assert all(p["speed"] < 0 for p in pts)
    for b, pts, seq in past_graze:
        assert set(seq) == {"triple-humped walking"}
        # it starts at a swing graze at the end of an event-driven walking branch,
        # and goes on to lower speeds than that branch reaches as walking
        graze = grazes[b["from"][0]]
        parent = next(w for w in walks if w[0]["id"] in graze["branches"])
        assert abs(pts[0]["speed"]) == pytest.approx(abs(graze["speed"]), abs=1e-6)
        slowest_walk = min(abs(p["speed"]) for p in parent[1] if p["gait_class"] == "triple-humped walking")
        assert min(abs(p["speed"]) for p in pts) < 0.5 * slowest_walk
    speeds = sorted(np.median([p["speed"] for p in pts]) for _, pts, _ in walks)
    assert speeds[0] < 0 < speeds[1]
    for b, pts, seq in walks:
        firsts = [seq.index(c) for c in ("4-beat hopping", "skipping", "double-humped walking",
                                          "level walking", "triple-humped walking")]
        assert firsts == sorted(firsts), seq
        # walking has no flight phase and one stance per leg; 4-beat hopping two
        walk = pts[seq.index("double-humped walking")]
        assert len(walk["footfalls"]) == 2
        assert len(pts[0]["footfalls"]) == 4
        assert all(p["residual"] <= 1e-9 for p in pts)
        # it starts at the split in-place branch point (legs land together, split)
        start = [f for f in a.bifurcations() if f["id"] in b["from"]][0]
        assert start["speed"] == pytest.approx(0.0, abs=1e-6)
        assert start["state"]["alpha_l"] == pytest.approx(-start["state"]["alpha_r"], abs=1e-6)
        assert abs(start["state"]["alpha_l"]) > 0.3
        walking = [p for p in pts if p["gait_class"].endswith("walking")]
        assert max(abs(p["speed"]) for p in walking) > 0.3
    a.close()


def test_split_in_place_orbits_are_galloping_and_skipping_in_place(hopping_atlas, tmp_path):
    names = [b["name"] for b in hopping_atlas.branches()]
    gallop = [n for n in names if n.startswith("galloping in place")]
    assert len(gallop) >= 2, names
    assert {n.split(", ")[1] for n in gallop} == {"left leg in front", "right leg in front"}
    a = explore(tmp_path / "skip.sqlite", "biped",
                options=ExploreOptions(patterns=("symmetric-double-stance",), energy_max=1.2))
    skip = [b for b in a.branches() if b["name"].startswith("skipping in place")]
    assert len(skip) == 2
    for b in skip:
        for p in a.points(b["id"])[1:]:
            assert abs(p["speed"]) < 1e-6
            assert abs(p["state"]["alpha_l"] + p["state"]["alpha_r"]) < 1e-6  # split legs
            assert abs(p["state"]["alpha_l"]) > 1e-5
    a.close()


def test_seed_whose_other_leg_lands_late_is_a_stored_branch_seen_from_that_leg(tmp_path):
    """Next to a branch point one side of the new branch has the other leg land
    after the section touch-down (the section reports LEFT/RIGHT_NOT_IN_STANCE);
    seen from that leg's touch-down (legs relabelled) it is a stored branch, so
    the task is a duplicate and the bifurcation connects to that branch."""
    from gaitatlas.models.biped.relabel import relabelled_state
    from gaitatlas.models.biped.section import LEFT_NOT_IN_STANCE, RIGHT_NOT_IN_STANCE

    a = explore(tmp_path / "relabel.sqlite", "biped",
                options=ExploreOptions(patterns=("asymmetric-double-stance",), energy_max=2.0))
    pmap = PoincareMap("biped", "asymmetric-double-stance")
    rows = a.conn.execute("SELECT bifurcation_id, branch_id, seed FROM tasks WHERE status='duplicate' "
                          "AND note LIKE '%seen from the other leg%'").fetchall()
    assert len(rows) >= 2
    connected = {b["id"]: b["branches"] for b in a.bifurcations()}
    for bif, branch, seed in rows:
        seed = np.array(json.loads(seed))
        code = pmap(seed).outcome.section_code
        assert code in (LEFT_NOT_IN_STANCE, RIGHT_NOT_IN_STANCE)
        z = relabelled_state(pmap, seed, "l" if code == LEFT_NOT_IN_STANCE else "r")
        pts = np.array([pmap.vector(p["state"]) for p in a.points(branch)])
        assert np.min(np.linalg.norm(pts - z, axis=1)) < 0.01  # on (or next to) that branch
        assert branch in connected[bif]
    a.close()


def _polyline_distance(pts: np.ndarray, u: np.ndarray) -> float:
    a, b = pts[:-1], pts[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", u - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - u, axis=1)))


def test_a_branch_that_rejoins_a_stored_branch_ends_at_their_branch_point(hopping_atlas):
    """Galloping that leaves galloping in place (E 1.655) and rejoins another
    galloping-in-place branch (E 1.929) ends at the junction, connected to the
    branch point there, instead of re-tracing the stored branch beyond it."""
    keys = ("xd", "yd", "alpha_l", "alpha_r")
    branches = {b["id"]: b for b in hopping_atlas.branches()}
    bifs = {f["id"]: f for f in hopping_atlas.bifurcations()}

    def states(bid):
        return np.array([[p["state"][k] for k in keys] for p in hopping_atlas.points(bid)])

    joined = [b for b in branches.values() if (b["stop_reason"] or "").startswith("rejoins branch")]
    assert joined, [b["stop_reason"] for b in branches.values()]
    for b in joined:
        other = int(b["stop_reason"].split()[2])
        assert other in branches and other != b["id"]
        junctions = [f for f in b["to"] if other in bifs[f]["branches"] and bifs[f]["kind"] == "branch_point"]
        assert len(junctions) == 1, (b["id"], b["to"])
        f = bifs[junctions[0]]
        assert f["extra_multiplier"] <= 1e-6
        mine, theirs = states(b["id"]), states(other)
        bp = np.array([f["state"][k] for k in keys])
        assert np.linalg.norm(mine[-1] - bp) < 0.02          # it ends at the junction
        near = [_polyline_distance(theirs, u) < 2e-3 for u in mine]
        assert sum(near[len(near) // 2:]) <= 3                  # and does not run along the other branch
        assert b["energy_range"][1] == pytest.approx(f["energy"], abs=2e-3)


@pytest.fixture(scope="module")
def galloping_loop_atlas(tmp_path_factory):
    """Hopping and galloping up to E 21.6 (the default limit is 3): long enough
    for the forward-hopping branch with two swing oscillations per flight and
    the galloping branch that leaves it and rejoins it."""
    path = tmp_path_factory.mktemp("atlas") / "gallop.sqlite"
    a = explore(path, "biped", options=ExploreOptions(
        patterns=("asymmetric-double-stance",), energy_max=21.6, speed_max=6.3,
        max_swing_oscillations=2, max_branches=30))
    yield a
    a.close()


def test_bipedal_galloping_leaves_and_rejoins_a_forward_hopping_branch(galloping_loop_atlas):
    """The explorer, on its own: a galloping branch starts at one branch point
    of a forward-hopping branch and ends at another branch point of the same
    branch, 17 energy units higher. Both junctions are checked independently
    of the explorer: they are hops of scipy's integrator with the flight in
    closed form (docs/results/hopping_galloping_points.py), and there the
    literature's boundary-value problem loses a second rank on both sides of
    the simultaneous landing (σ₂ → 0), which it does not halfway between."""
    from gaitatlas.models.biped import hopping_galloping as hgp
    a = galloping_loop_atlas
    branches = {b["id"]: b for b in a.branches()}
    bifs = {f["id"]: f for f in a.bifurcations()}
    loops = []
    for g in branches.values():
        if not g["name"].startswith("bipedal galloping") or g["gait_classes"] != ["bipedal galloping (leaping)"]:
            continue
        for f1 in g["from"]:
            for f2 in g["to"]:
                if bifs[f1]["kind"] == bifs[f2]["kind"] == "branch_point":
                    hosts = set(bifs[f1]["branches"]) & set(bifs[f2]["branches"]) - {g["id"]}
                    hosts = [h for h in hosts if branches[h]["name"].startswith("hopping, forward")]
                    if hosts:
                        loops.append((g, bifs[f1], bifs[f2], branches[hosts[0]]))
    assert loops, [(b["id"], b["name"], b["from"], b["to"]) for b in branches.values()]
    g, f1, f2, host = loops[0]
    assert f2["energy"] - f1["energy"] > 15.0
    # stored once: reached again from the far junction, it is recognised
    at_f2 = [b["id"] for b in branches.values()
             if b["name"].startswith("bipedal galloping") and f2["id"] in b["from"] + b["to"]]
    assert at_f2 == [g["id"]]
    assert g["energy_range"] == pytest.approx([f1["energy"], f2["energy"]], abs=0.01)
    pts = a.points(g["id"])
    split = np.array([p["state"]["alpha_l"] - p["state"]["alpha_r"] for p in pts])
    assert abs(split[0]) < 0.02 and abs(split[-1]) < 0.02 and np.max(np.abs(split)) > 0.1
    assert max(p["residual"] for p in pts) <= 1e-9
    pmap = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-12, atol=1e-12)
    hops = []
    for f in (f1, f2):
        assert f["extra_multiplier"] <= 1e-6
        s = f["state"]
        assert s["alpha_l"] == pytest.approx(s["alpha_r"], abs=1e-6)   # a hop
        T = pmap(pmap.vector(s)).time
        hops.append(np.array([s["xd"], s["yd"], s["alpha_r"], T]))
    mid = a.points(host["id"])
    mid = min(mid, key=lambda p: abs(p["energy"] - 0.5 * (f1["energy"] + f2["energy"])))
    hops.append(np.array([mid["state"]["xd"], mid["state"]["yd"], mid["state"]["alpha_r"], mid["stride_time"]]))
    sig = []
    for u in hops:
        assert np.max(np.abs(hgp.hop_residual(u))) <= 1e-7
        sig.append([hgp.sigma2(u, side) for side in (hgp.BEFORE, hgp.AFTER)])
    sig = np.array(sig)
    assert np.all(sig[:2] < 1e-4), sig
    assert np.all(sig[2] > 2e-2), sig


# -- the atlas's record types and queries; the explorer asks the model ------------

def _rec(state, gait_class="hopping", speed=0.5, swing=1):
    from gaitatlas.atlas import PointRecord

    return PointRecord(state=state, energy=1.5, speed=speed, stride_time=1.0, stride_length=speed,
                       residual=1e-12, multipliers=[[1.0, 0.0], [0.5, 0.0]], stable=False, footfalls=[],
                       gait_class=gait_class, swing_oscillations=swing, humps={}, signature="a b")


def test_atlas_records_and_queries_round_trip_and_a_failed_transaction_writes_nothing(tmp_path):
    from gaitatlas.atlas import BifurcationRecord, BranchRecord, TaskRecord

    a = Atlas.create(tmp_path / "rec.sqlite", "m", "1", {"k": 1.0}, {})
    keys = ("xd", "yd")
    with a.transaction():
        b1 = a.add_branch(BranchRecord("p", "in place", keys, "scan end"),
                          [_rec({"xd": 0.0, "yd": -0.1}), _rec({"xd": 0.0, "yd": -0.2})])
        b2 = a.add_branch(BranchRecord("p", "hopping", keys, "limit", parent_task=7), [_rec({"xd": 0.1, "yd": -0.2})])
        b3 = a.add_branch(BranchRecord("q", "other", keys, "limit", parent_task=8), [_rec({"xd": 0.2, "yd": -0.3})])
        f1 = a.add_bifurcation(BifurcationRecord("branch_point", "p", {"xd": 0.0, "yd": -0.2}, 1.02, 0.0,
                                                 branch_id=b1, point_idx=1.0, singular_value=1e-7))
        f2 = a.add_bifurcation(BifurcationRecord("nonsmooth", "p", {"xd": 0.3, "yd": -0.4}, 1.1, 0.3))
        f3 = a.add_bifurcation(BifurcationRecord("fold", "p", {"xd": 0.5, "yd": -0.5}, 1.2, 0.5))
        a.connect(f1, b1, "on")
        a.connect(f1, b2, "start")
        a.connect(f3, b2, "on")
        t = a.add_task("p", f1, [0.01, -0.2], [1.0, 0.0], note="forward")
        a.add_task("p", f1, [0.0, -0.2], [0.0, 1.0], note="switching failed: x", status="failed")
        a.set_meta("stage_done", "1")
    assert (a.n_branches(), a.n_points(), a.pending_count()) == (3, 4, 1)
    assert a.pending_tasks() == [TaskRecord(t, "p", f1, [0.01, -0.2], [1.0, 0.0], "pending", None, "forward")]
    assert a.seeded("p") and not a.seeded("q") and not a.seeded("r")
    assert [b.id for b in a.branch_records(("p",))] == [b1, b2]
    assert a.branch_records()[2] == BranchRecord("q", "other", ["xd", "yd"], "limit", "complete", 8, b3, 1)
    # the lookups the duplicate checks use: kinds in the pattern, or connected to one branch
    assert [i for i, _ in a.bifurcation_states("p", ("branch_point", "nonsmooth"))] == [f1, f2]
    assert a.bifurcation_states("p", ("fold",)) == [(f3, {"xd": 0.5, "yd": -0.5})]
    assert [i for i, _ in a.bifurcation_states("p", ("branch_point", "nonsmooth"), b2)] == [f1]
    assert a.bifurcation_places() == {f1: (b1, 1.0), f2: (None, None), f3: (None, None)}
    with a.transaction():
        a.append_stop_reason(b2, "; and more")
    assert a.branch_records(("p",))[1].stop_reason == "limit; and more"
    assert a.meta()["stage_done"] == "1"
    with pytest.raises(RuntimeError):
        with a.transaction():
            a.add_branch(BranchRecord("p", "half", keys), [_rec({"xd": 1.0, "yd": -1.0})])
            a.finish_task(t, "done", None)
            raise RuntimeError("crash")
    assert (a.n_branches(), a.n_points(), a.pending_count()) == (3, 4, 1)
    a.close()


class _MirrorWords:
    """A stand-in model: only what branch naming asks."""

    def in_place_side(self, state):
        return state["front"] - state["back"]

    def in_place_side_names(self):
        return ("front ahead", "back ahead")

    def plain_classes(self):
        return ("bouncing in place",)


def test_branch_names_take_the_mirror_words_and_plain_classes_from_the_model():
    from gaitatlas.explorer.naming import branch_name

    m = _MirrorWords()
    split = [_rec({"front": 0.2, "back": -0.2}, "galloping in place", 0.0, 2) for _ in range(3)]
    assert branch_name(m, split) == "galloping in place, front ahead, 2 swing osc."
    mirror = [_rec({"front": -0.2, "back": 0.2}, "galloping in place", 0.0, 2) for _ in range(3)]
    assert branch_name(m, mirror) == "galloping in place, back ahead, 2 swing osc."
    plain = [_rec({"front": 0.0, "back": 0.0}, "bouncing in place", 0.0, 1) for _ in range(3)]
    assert branch_name(m, plain) == "bouncing in place"
    moving = ([_rec({"front": 0.0, "back": 0.0}, "a", -0.3, 1)] * 2
              + [_rec({"front": 0.0, "back": 0.0}, "b", -0.2, 3)] * 3)
    assert branch_name(m, moving) == "a → b, backward, 3 swing osc."


def test_explore_options_take_the_model_patterns_and_check_names_against_its_gait_layer():
    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.models import get_model

    biped = get_model("biped")
    assert ExploreOptions().patterns is None
    assert ExploreOptions().for_model(biped).patterns == tuple(biped.explore_patterns)
    assert len(biped.explore_patterns) == 4
    assert ExploreOptions(patterns=["asymmetric-double-stance"]).for_model(biped).patterns == (
        "asymmetric-double-stance",)
    with pytest.raises(ParameterError, match="unknown pattern 'trotting'; known: symmetric-single-stance"):
        ExploreOptions(patterns=("trotting",)).for_model(biped)


def test_the_energy_limit_of_a_starting_family_without_an_inverse_is_found_numerically():
    """Without ``at_energy`` the explorer inverts the family's energy; on the
    biped's bouncing in place that agrees with the closed form it declares."""
    import dataclasses

    from gaitatlas.explorer.seeding import key_limit
    from gaitatlas.models import get_model

    fam = get_model("biped").starting_families()[1]
    bare = dataclasses.replace(fam, at_energy=None)
    for e in (1.2, 2.0, 3.0):
        assert key_limit(bare, e, -2.5) == pytest.approx(key_limit(fam, e, -2.5), abs=1e-12)
        assert key_limit(fam, e, -2.5) == pytest.approx(-math.sqrt(2 * (e - 1)), abs=1e-15)
    assert key_limit(bare, 5.0, -2.5) is None           # the family ends below E = 5 (4.125 at its end)
    assert key_limit(dataclasses.replace(bare, energy=None), 2.0, -2.5) is None


def test_no_sql_outside_the_atlas_package():
    """Every SQL statement of gaitatlas is in gaitatlas.atlas (the atlas in
    store.py, a study's index in study_index.py): no other module calls
    ``execute``/``executemany``/``executescript``, reaches for a
    connection or opens a database with ``sqlite3.connect``."""
    import ast
    from pathlib import Path

    import gaitatlas

    root = Path(gaitatlas.__file__).parent
    hits = []
    for f in sorted(root.rglob("*.py")):
        if f.relative_to(root).parts[0] == "atlas":
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in ("execute", "executemany", "executescript", "conn"):
                hits.append(f"{f.relative_to(root)}:{node.lineno} .{node.attr}")
            if isinstance(node, ast.Attribute) and node.attr == "connect" and isinstance(node.value, ast.Name) \
                    and node.value.id == "sqlite3":
                hits.append(f"{f.relative_to(root)}:{node.lineno} sqlite3.connect")
    assert not hits, hits
    planted = ast.parse("import sqlite3\nc = sqlite3.connect('x')\n")
    assert any(isinstance(n, ast.Attribute) and n.attr == "connect" for n in ast.walk(planted))
    assert (root / "atlas" / "study_index.py").exists()


def test_novelty_order_runs_the_branches_leaving_each_gait_class_in_turns(tmp_path):
    """``pending_tasks(order="novelty")`` (S7 Decision 13): within a period the
    tasks whose parent class (the gait class of the parent branch's point at
    the task's bifurcation) has had the fewest tasks run go first; "queue"
    keeps the oldest first; the key is the stored atlas's alone."""
    from gaitatlas.atlas import BifurcationRecord, BranchRecord

    a = Atlas.create(tmp_path / "nov.sqlite", "m", "1", {}, {})
    keys = ("xd", "yd")
    with a.transaction():
        # an in-place family whose point 1 is of class "in place", a forward branch of class "hopping"
        fam = a.add_branch(BranchRecord("p", "in place", keys, "scan end"),
                           [_rec({"xd": 0.0, "yd": -0.1}, "in place"), _rec({"xd": 0.0, "yd": -0.2}, "in place")])
        fwd = a.add_branch(BranchRecord("p", "hopping", keys, "limit", parent_task=1),
                           [_rec({"xd": 0.1, "yd": -0.2}), _rec({"xd": 0.2, "yd": -0.2})])
        f_in = [a.add_bifurcation(BifurcationRecord("branch_point", "p", {"xd": 0.0, "yd": -0.2}, 1.0 + i, 0.0,
                                                    branch_id=fam, point_idx=1.0)) for i in range(3)]
        f_fw = a.add_bifurcation(BifurcationRecord("branch_point", "p", {"xd": 0.2, "yd": -0.2}, 2.0, 0.2,
                                                   branch_id=fwd, point_idx=0.9))
        done = [a.add_task("p", f, [0.0, -0.2], [1.0, 0.0], status="done") for f in f_in[:2]]
        t_in = a.add_task("p", f_in[2], [0.0, -0.3], [1.0, 0.0])          # a third split of the family
        t_fw = [a.add_task("p", f_fw, [0.2, -0.2], [s, 0.0]) for s in (1.0, -1.0)]
        t_p2 = a.add_task("p", f_fw, [0.2, -0.2], [0.0, 1.0], period=2)
        t_root = a.add_task("p", None, [0.0, -0.5], [0.0, 1.0])
    assert done == [1, 2]
    assert [t.id for t in a.pending_tasks()] == [t_in, *t_fw, t_root, t_p2]
    # two "in place" tasks have run, none of "hopping" (point 0.9 rounds to point 1) nor of ""
    assert [t.id for t in a.pending_tasks(order="novelty")] == [*t_fw, t_root, t_in, t_p2]
    with a.transaction():
        a.finish_task(t_fw[0], "done")
        a.finish_task(t_root, "failed")
    # "hopping" has had one, "" one, "in place" two: the oldest of the first two first
    assert [t.id for t in a.pending_tasks(order="novelty")] == [t_fw[1], t_in, t_p2]
    assert [t.id for t in a.pending_tasks(max_period=1, order="novelty")] == [t_fw[1], t_in]
    with pytest.raises(ValueError, match="task order 'newest'"):
        a.pending_tasks(order="newest")
    a.close()


def test_task_order_option_is_checked_and_taken_from_the_model():
    from gaitatlas.explorer import ExploreOptions
    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.models import get_model

    with pytest.raises(ParameterError, match="task_order"):
        ExploreOptions(task_order="newest")
    assert ExploreOptions().for_model(get_model("biped")).task_order == "queue"
    assert ExploreOptions().for_model(get_model("quadruped_swing")).task_order == "novelty"
    assert ExploreOptions(task_order="queue").for_model(get_model("quadruped_swing")).task_order == "queue"


def test_branch_budget_option_is_checked_and_taken_from_the_model(tmp_path):
    """S7 Decision 17: quadruped_swing's budget counts the followed branches;
    Atlas.n_branches("followed") leaves out the branches stored as images."""
    from gaitatlas.atlas import Atlas, BranchRecord, PointRecord
    from gaitatlas.explorer import ExploreOptions
    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.models import get_model

    with pytest.raises(ParameterError, match="branch_budget"):
        ExploreOptions(branch_budget="images")
    assert ExploreOptions().for_model(get_model("biped")).branch_budget == "stored"
    assert ExploreOptions().for_model(get_model("quadruped_swing")).branch_budget == "followed"
    assert ExploreOptions(branch_budget="stored").for_model(get_model("quadruped_swing")).branch_budget == "stored"
    a = Atlas.create(tmp_path / "b.sqlite", "biped", 1, {}, {})
    rec = PointRecord(state={"y": 1.0}, energy=1.0, speed=0.0, stride_time=1.0, stride_length=0.0,
                      residual=0.0, multipliers=[[1.0, 0.0]], stable=False, footfalls=[], gait_class="x",
                      swing_oscillations=0, humps={}, signature="")
    with a.transaction():
        for reason in ("energy limit", "energy limit (the image of task 1's branch)",
                       "stalled (the image of task 2's branch); goes on past a footfall change (a, b)"):
            a.add_branch(BranchRecord("p", "n", ["y"], reason), [rec])
    assert a.n_branches() == a.n_branches("stored") == 3 and a.n_branches("followed") == 1
    with pytest.raises(ValueError, match="branch budget"):
        a.n_branches("images")
    a.close()


def test_the_limits_not_given_are_the_model_s(tmp_path):
    """docs/models.md M20: the explorer's energy and speed caps and branch
    and point budgets default to the model's (the biped's: none it reaches,
    §2 Decision 15), to E ≤ 3, |ẋ| ≤ 3, 150 branches and 20 000 points where
    it declares none; a given
    one wins, and the atlas keeps the limits it was explored with."""
    import json

    from gaitatlas.explorer import ExploreOptions
    from gaitatlas.explorer.options import DEFAULT_LIMITS
    from gaitatlas.models import get_model

    biped = ExploreOptions().for_model(get_model("biped"))
    assert (biped.energy_max, biped.speed_max, biped.max_branches, biped.max_points) == (1000.0, 100.0, 1000, 200000)
    assert biped.max_swing_oscillations == 7     # a budget (M35, §2 Decision 23)
    other = ExploreOptions().for_model(get_model("quadruped_pairs"))
    assert ((other.energy_max, other.speed_max, other.max_branches, other.max_points,
             other.max_swing_oscillations) == (3.0, 3.0, 150, 20000, 3) == tuple(DEFAULT_LIMITS.values()))
    swing = ExploreOptions().for_model(get_model("quadruped_swing"))
    assert (swing.energy_max, swing.speed_max, swing.max_branches) == (3.0, 3.0, 100)
    given = ExploreOptions(energy_max=1.2, max_branches=7).for_model(get_model("biped"))
    assert (given.energy_max, given.speed_max, given.max_branches) == (1.2, 100.0, 7)
    path = tmp_path / "a.sqlite"
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(path), "-q", "-p", "asymmetric-double-stance",
                              "--energy-max", "1.2", "--max-branches", "2"], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    with Atlas.open(path) as a:
        opts = a.meta()["options"]
    assert (opts["energy_max"], opts["speed_max"], opts["max_branches"], opts["max_points"]) == (1.2, 100.0, 2, 200000), \
        json.dumps(opts)


def test_summary_limits_name_every_limit_of_the_options():
    """``limits`` (LIMIT_OPTIONS) lists every option that bounds an exploration: the model's
    limits (DEFAULT_LIMITS, Model.explore_limits) and every max_* / *_max option."""
    from dataclasses import fields

    from gaitatlas.atlas.store import LIMIT_OPTIONS
    from gaitatlas.explorer.options import DEFAULT_LIMITS

    bounds = {f.name for f in fields(ExploreOptions) if f.name.startswith("max_") or f.name.endswith("_max")}
    bounds.discard("ds_max")   # the continuation's largest step: numerics, not a bound of the atlas
    assert bounds | set(DEFAULT_LIMITS) <= set(LIMIT_OPTIONS)
    assert len(bounds) == 7
