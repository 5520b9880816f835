"""Branches computed by worker processes (explorer/workers.py): the atlas is the
one a single process writes, an interrupted 2-worker run resumes to it, and bad
worker counts are refused."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import assert_bad_input, kill_after_tasks

from gaitatlas.atlas import Atlas
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.hybrid.model import ParameterError

EXE = [sys.executable, "-m", "gaitatlas.cli"]
ARGS = ["explore", "biped", "--pattern", "asymmetric-double-stance", "--energy-max", "2.0",
        "--max-branches", "12", "-q"]


def listing(path):
    """Everything stored: branches with their points' states and stop reasons,
    bifurcations with kinds, states and connections."""
    with Atlas.open(path) as a:
        brs = [(b["id"], b["pattern"], b["name"], b["stop_reason"],
                json.dumps([p["state"] for p in a.points(b["id"])]))
               for b in a.branches()]
        bifs = [(b["kind"], json.dumps(b["state"]), b["energy"]) for b in a.bifurcations()]
    return brs, bifs


def one_and_two_workers(args, tmp_path):
    """The listings of the atlases ``explore`` ARGS writes with one and with
    two workers."""
    out = {}
    for n in (1, 2):
        out[n] = tmp_path / f"w{n}.sqlite"
        p = subprocess.run(EXE + args + ["--out", str(out[n]), "--workers", str(n)], capture_output=True,
                           text=True, timeout=1800)
        assert p.returncode == 0, p.stderr
    return listing(out[1]), listing(out[2])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "one.sqlite"
    p = subprocess.run(EXE + ARGS + ["--out", str(path), "--workers", "1"], capture_output=True,
                       text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    return path


def test_two_workers_write_the_atlas_one_worker_writes(reference, tmp_path):
    # both from a fresh process: compiled kernels can round differently in the
    # last digit depending on what a process compiled first (docs/engine.md)
    path = tmp_path / "two.sqlite"
    p = subprocess.run(EXE + ARGS + ["--out", str(path), "--workers", "2"], capture_output=True,
                       text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    one, two = listing(reference), listing(path)
    assert len(one[0]) >= 8
    assert two == one


def test_kill_during_a_two_worker_exploration_then_resume_gives_the_same_atlas(reference, tmp_path):
    out = tmp_path / "killed.sqlite"
    proc = subprocess.Popen(EXE + ARGS + ["--out", str(out), "--workers", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    kill_after_tasks(proc, out, 3)
    with Atlas.open(out) as a:
        assert a.meta()["status"] != "complete"
        assert a.pending_count() > 0
    before = listing(out)[0]
    assert before and len(before) < len(listing(reference)[0])
    p = subprocess.run(EXE + ARGS + ["--out", str(out), "--resume", "--workers", "2"],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    after = listing(out)
    assert after == listing(reference)
    assert after[0][:len(before)] == before          # what was stored before the kill is untouched


@pytest.mark.parametrize("value", ["0", "-2"])
def test_a_worker_count_below_one_is_refused_in_one_line(tmp_path, value):
    out = tmp_path / "bad.sqlite"
    p = subprocess.run(EXE + ARGS + ["--out", str(out), "--workers", value], capture_output=True,
                       text=True, timeout=120)
    assert_bad_input(p.returncode, p.stderr, "--workers", before={}, root=tmp_path)


def test_the_api_checks_the_worker_count(tmp_path):
    with pytest.raises(ParameterError, match="workers"):
        explore(tmp_path / "x.sqlite", "biped", None, ExploreOptions(energy_max=1.5), workers=0)
    assert not os.path.exists(tmp_path / "x.sqlite")


def test_an_exploration_that_cannot_seed_leaves_no_file(tmp_path):
    """The leg pairs at J = 1: bounding in place is not reached from J = inf
    there (docs/models.md §6 Decision 5), so seeding it, asked for, is
    refused — in one line, and the new atlas file is removed again (with the
    default patterns it is left out: test_quadruped_pairs_finite_j)."""
    out = tmp_path / "pairs.sqlite"
    p = subprocess.run(EXE + ["explore", "quadruped_pairs", "--param", "J=1", "--energy-max", "1.3",
                              "--pattern", "bounding", "--out", str(out), "-q", "--workers", "1"],
                       capture_output=True, text=True, timeout=900)
    assert_bad_input(p.returncode, p.stderr, before={}, root=tmp_path)


@pytest.mark.slow
def test_two_workers_write_the_one_worker_atlas_in_the_novelty_order(tmp_path):
    """The "novelty" task order (quadruped_swing's, S7 Decision 13) changes as
    tasks are stored, and mirror images (M16) pair tasks across the queue: two
    workers still store what one stores (pronking at J = inf: S4 and the
    mirror, Decision 14), with the budget counting the followed branches
    (Decision 17)."""
    args = ["explore", "quadruped_swing", "--pattern", "pronking", "--no-scheduled", "--max-branches", "10",
            "--task-order", "novelty", "-q"]
    one, two = one_and_two_workers(args, tmp_path)
    # (S7 Decision 17: the budget counts the followed branches; the images come on top)
    images = sum("the image of task" in (b[3] or "") for b in one[0])
    assert len(one[0]) - images == 10 and images >= 3
    assert two == one


@pytest.mark.slow
def test_two_workers_write_the_one_worker_timed_stage(tmp_path):
    """The timed stage (explorer/timed.py, docs/models.md M14) computes its
    branches on the worker pool and stores them in order: two workers store
    what one stores — the swing grazes past walking's triple-humped ends,
    their footfall changes, and grounded running through the model's timed
    starts (single/double-stance and single-stance patterns, E ≤ 1.2)."""
    args = ["explore", "biped", "--pattern", "symmetric-single-double-stance", "--pattern",
            "symmetric-single-stance", "--energy-max", "1.2", "-q"]
    one, two = one_and_two_workers(args, tmp_path)
    kinds = [b[0] for b in one[1]]
    timed = [b for b in one[0] if b[1].endswith("+times")]
    assert kinds.count("swing_graze") >= 2 and kinds.count("footfall_change") >= 3
    assert any("grounded running" in b[2] for b in timed) and len(timed) >= 6
    assert two == one


@pytest.mark.slow
def test_two_workers_write_the_one_worker_degenerate_stage_and_profile_it(tmp_path):
    """The degenerate-point stage (M37) computes its points on the worker pool,
    submitted behind the timed stage's jobs, and the timed stage submits all
    its jobs at once (docs/models.md M42): two workers store what one stores —
    the skipping families of symmetric double stance's two degenerate points
    in place (E ≤ 4, as tests/test_degenerate.py). The 2-worker run's
    ``--profile`` holds each stage and each worker job, with both workers."""
    args = ["explore", "biped", "--pattern", "symmetric-double-stance", "--energy-max", "4", "--speed-max", "4",
            "-q"]
    out = {}
    for n in (1, 2):
        out[n] = tmp_path / f"w{n}.sqlite"
        p = subprocess.run(EXE + args + ["--out", str(out[n]), "--workers", str(n), "--profile",
                                         str(tmp_path / f"w{n}.jsonl")], capture_output=True, text=True,
                           timeout=1800)
        assert p.returncode == 0, p.stderr
    one, two = listing(out[1]), listing(out[2])
    assert two == one
    with Atlas.open(out[1]) as a:
        assert sum(bool((b.get("detail") or {}).get("degenerate")) for b in a.bifurcations()) == 2
        timed = sum(b["pattern"].endswith("+times") for b in a.branches())
    assert timed >= 8

    from gaitatlas.explorer.profile import read, summary

    ev = read(tmp_path / "w2.jsonl")
    names = [e["name"] for e in ev if e["kind"] == "stage"]
    for stage in ("in-place scans", "queue (period 1)", "timed_stage", "degenerate_stage"):
        assert stage in names
    jobs = [e for e in ev if e["kind"] == "job"]
    assert sum(j["fn"] == "_degenerate_point" for j in jobs) == 2
    assert len({j["worker"] for j in jobs}) == 2
    assert all(j["submit"] <= j["start"] <= j["end"] and j["cpu"] >= 0 for j in jobs)
    s = summary(ev)
    for r in s["stages"]:
        assert all(0.0 <= v <= r["wall"] + 1e-9 for v in r["idle"].values())
    assert 0.0 <= s["idle_fraction"] < 1.0
    # the 1-worker run: stages only, no jobs
    ev1 = read(tmp_path / "w1.jsonl")
    assert ev1 and not any(e["kind"] == "job" for e in ev1)
