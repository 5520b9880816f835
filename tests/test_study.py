"""Parameter studies (docs/studies.md): one atlas per value, each a Dask task.

Every atlas of a study is checked against an independent single-process
``explore`` of the same parameters (the explorer in this test process, no
Dask): a local study, a study resumed after kill -9, and a study on a real
Dask cluster (a ``dask scheduler`` and two ``dask worker`` processes on
localhost) that loses a worker mid-study. Small hopper atlases (a few
seconds each).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_bad_result, snapshot

MODEL = "hopper"
PARAM = "omega_swing"
VALUES = (2.2, 2.5, 2.8, 3.1)
CLI_OPTIONS = ["--pattern", "hop", "--energy-max", "1.4", "--max-branches", "3", "--no-scheduled"]
BIN = Path(sys.executable).parent


def explore_options():
    from gaitatlas.explorer import ExploreOptions

    return ExploreOptions(patterns=("hop",), energy_max=1.4, max_branches=3, scheduled=False)


def cache_env() -> dict:
    env = dict(os.environ)
    root = Path(__file__).resolve().parents[1] / ".cache"
    env.setdefault("NUMBA_CACHE_DIR", str(root / "numba"))
    env.setdefault("GAITATLAS_CACHE", str(root / "gaitatlas"))
    return env


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[float, Path]:
    """The single-process atlas of every value (explore in this process, workers=1)."""
    from gaitatlas.explorer import explore

    root = tmp_path_factory.mktemp("reference")
    out = {}
    for v in VALUES:
        path = root / f"{v}.sqlite"
        explore(path, MODEL, {PARAM: v}, explore_options(), workers=1).close()
        out[v] = path
    return out


def atlas_tables(path: Path) -> dict:
    """The branches, every branch's points and the bifurcations of an atlas."""
    from gaitatlas.atlas import Atlas

    with Atlas.open(path) as a:
        branches = a.branches()
        return {"meta": {k: v for k, v in a.meta().items() if k != "status"}, "status": a.meta()["status"],
                "branches": branches, "points": {b["id"]: a.points(b["id"]) for b in branches},
                "bifurcations": a.bifurcations()}


def assert_same_atlas(path: Path, ref: Path) -> None:
    got, want = atlas_tables(path), atlas_tables(ref)
    assert got["status"] == want["status"]  # "running" where max_branches ended it
    assert got["branches"], "an empty atlas compares equal to anything"
    # the continuation's numbers (states, energies, multipliers, branches, bifurcations) equal to
    # the last bit; the stride metrics that the compiled samplers read off a gait (stride time and
    # length, footfalls) to 1e-12: a sampler compiled in another process may round its last bits
    # otherwise (session 13's fresh clone: 2 of 85 stride times 1.1e-14 apart; the compile-order
    # question of session 11, open)
    metrics = ("stride_time", "stride_length", "footfalls")
    for bid in want["points"]:
        for a, b in zip(got["points"][bid], want["points"][bid], strict=True):
            assert {k: v for k, v in a.items() if k not in metrics} == \
                {k: v for k, v in b.items() if k not in metrics}
            assert a["stride_time"] == pytest.approx(b["stride_time"], rel=1e-12, abs=1e-12)
            assert a["stride_length"] == pytest.approx(b["stride_length"], rel=1e-12, abs=1e-12)
            assert [f["leg"] for f in a["footfalls"]] == [f["leg"] for f in b["footfalls"]]
            for f, g in zip(a["footfalls"], b["footfalls"]):
                assert f["touchdown"] == pytest.approx(g["touchdown"], abs=1e-12)
                assert f["liftoff"] == pytest.approx(g["liftoff"], abs=1e-12)
    got.pop("points"), want.pop("points")
    assert got == want


def index_rows(root: Path) -> list[tuple]:
    c = sqlite3.connect(f"file:{root / 'study.sqlite'}?mode=ro", uri=True, timeout=5)
    try:
        return c.execute("SELECT id, value, path, status, worker FROM atlases ORDER BY id").fetchall()
    finally:
        c.close()


def complete_ids(root: Path) -> set[int]:
    try:
        return {r[0] for r in index_rows(root) if r[3] == "complete"}
    except sqlite3.Error:
        return set()


def wait_for(cond, timeout: float, what: str, proc=None):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if cond():
            return
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"{what}: the process ended first ({proc.returncode}): "
                                 f"{proc.stderr.read()[-2000:] if proc.stderr else ''}")
        time.sleep(0.1)
    raise AssertionError(f"{what}: not within {timeout} s")


def check_study(root: Path, reference: dict, values) -> None:
    """Every atlas of the study at ``root`` equals its single-process run; the
    index has one row per value, none twice; study.json says the same."""
    rows = index_rows(root)
    assert [r[1] for r in rows] == list(values)
    assert len({r[2] for r in rows}) == len(rows) == len(values)
    assert all(r[3] == "complete" for r in rows), rows
    files = sorted(p.name for p in (root / "atlases").iterdir())
    assert files == sorted(Path(r[2]).name for r in rows), files  # no temporary file left
    for r in rows:
        assert_same_atlas(root / r[2], reference[r[1]])
    js = json.loads((root / "study.json").read_text())
    assert js["status"] == "complete" and js["critical"] is None
    assert [a["params"][PARAM] for a in js["atlases"]] == list(values)
    for a, r in zip(js["atlases"], rows):
        assert a["atlas"] == r[2]
        with_file = atlas_tables(root / a["atlas"])
        assert a["summary"]["branches"] == len(with_file["branches"])
        assert a["summary"]["points"] == sum(len(p) for p in with_file["points"].values())


# --- values ---------------------------------------------------------------------

def test_values_a_b_n_and_lists_are_checked_against_the_declared_range():
    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.models import get_model
    from gaitatlas.studies import parse_values, study_parameter

    p = study_parameter(get_model(MODEL), PARAM)
    assert parse_values("2:3:5", p) == tuple(np.linspace(2, 3, 5))
    assert parse_values("0:1:3", p) == (0.0, 0.5, 1.0)          # omega_swing's range is [0, inf)
    assert parse_values("2.5", p) == (2.5,) == parse_values("2.5:9:1", p)
    assert parse_values(" 3, 2.5 ,1e-1", p) == (3.0, 2.5, 0.1)
    for text, needle in [("", "empty"), ("1:2:0", "empty range"), ("1:2:-3", "empty range"),
                         ("1:2", "a:b:n"), ("1:2:x", "not an integer"), ("1,,2", "empty entry"),
                         ("1,a", "'a' is not a number"), ("1,1", "given twice"),
                         ("-1:2:3", "allowed range [0, inf)"), ("nan", "not a number"),
                         ("inf", "allowed range"), ("1:1:3", "3 times")]:
        with pytest.raises(ParameterError, match=f"values of {PARAM}") as e:
            parse_values(text, p)
        assert needle in str(e.value), (text, str(e.value))
    k = study_parameter(get_model(MODEL), "k_leg")
    with pytest.raises(ParameterError, match=r"values of k_leg: parameter k_leg=0 is outside its allowed range \(0, inf\)"):
        parse_values("0,1", k)
    with pytest.raises(ParameterError, match="unknown parameter 'k_lag' for model hopper; known: k_leg, omega_swing"):
        study_parameter(get_model(MODEL), "k_lag")


# --- bad input ------------------------------------------------------------------

def _invoke(*args):
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    return CliRunner().invoke(app, ["study", MODEL, *args, *CLI_OPTIONS])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path):
    from gaitatlas.atlas.study_index import StudyIndex

    other = tmp_path / "other"
    other.mkdir()
    # a study folder of another study (its index alone is enough to tell)
    StudyIndex.create(other / "study.sqlite", {"model": MODEL, "model_version": "1", "param": "k_leg",
                                               "values": [20.0, 21.0], "param2": None, "values2": None,
                                               "params": {}, "options": {}}, []).close()
    # this study, begun (every atlas pending), to resume
    from gaitatlas.studies import StudyPlan

    plan = StudyPlan.make(MODEL, PARAM, "2,3", options=explore_options())
    begun = tmp_path / "begun"
    begun.mkdir()
    StudyIndex.create(begun / "study.sqlite", plan.meta(),
                      [(a.value, a.value2, a.params, a.path) for a in plan.atlases()]).close()
    (tmp_path / "afile").write_text("x")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    out = str(tmp_path / "new")
    cases = [
        (["--param", "k_lag", "--values", "1,2", "--out", out], "unknown parameter 'k_lag' for model hopper"),
        (["--param", PARAM, "--values", "2:3:0", "--out", out], "empty range"),
        (["--param", PARAM, "--values", "2,-1", "--out", out], "omega_swing=-1 is outside its allowed range [0, inf)"),
        (["--param", PARAM, "--values", "2,3", "--param2", "k_leg", "--values2", "0:1:2", "--out", out],
         "k_leg=0 is outside its allowed range"),
        (["--param", PARAM, "--values", "2,3", "--param2", "k_leg", "--out", out], "--values2"),
        (["--param", PARAM, "--values", "2,3", "--fixed", f"{PARAM}=2", "--out", out], "study parameter"),
        (["--param", PARAM, "--values", "2,3", "--out", str(other)], "holds another study"),
        (["--param", PARAM, "--values", "2,3", "--out", str(other), "--resume"], "holds another study"),
        (["--param", PARAM, "--values", "2,3", "--out", str(tmp_path / "afile")], "is a file"),
        (["--param", PARAM, "--values", "2,3", "--out", str(tmp_path / "busy")], "holds other files"),
        (["--param", PARAM, "--values", "2,3", "--out", out, "--resume"], "holds no study"),
        (["--param", PARAM, "--values", "2,3", "--out", out, "--workers", "0"], "--workers 0"),
        (["--param", PARAM, "--values", "2,3", "--out", out, "--scheduler", "nowhere"], "tcp://HOST:PORT"),
        (["--param", PARAM, "--values", "2,3", "--out", out, "--scheduler", f"tcp://127.0.0.1:{_free_port()}",
          "--timeout", "1"], "cannot reach the Dask scheduler"),
        (["--param", PARAM, "--values", "2,3", "--out", str(begun), "--resume", "--scheduler",
          f"tcp://127.0.0.1:{_free_port()}", "--timeout", "1"], "cannot reach the Dask scheduler"),
        (["--param", PARAM, "--values", "2,3", "--out", str(begun)], "holds this study already (running)"),
    ]
    for args, needle in cases:
        before = snapshot(tmp_path)
        assert_bad_result(_invoke(*args), needle, before=before, root=tmp_path)
    assert not Path(out).exists()


# --- a local study equals single-process explorations ---------------------------

def test_a_local_study_equals_single_process_explorations(tmp_path, reference):
    import gaitatlas as ga

    values = VALUES[:3]
    seen = []
    study = ga.run_study(tmp_path / "s", MODEL, PARAM, list(values),
                         options=ga.StudyOptions(explore=explore_options(), workers=2), progress=seen.append)
    with study:
        assert study.summary()["complete"] == 3
        assert [e.params[PARAM] for e in study.entries()] == list(values)
        assert len({e.worker for e in study.entries()}) >= 1
        assert study.critical() == []
    check_study(tmp_path / "s", reference, values)
    assert [p.done for p in seen] == [0, 1, 2, 3] and seen[-1].total == 3
    # the same folder again is this study: refused without --resume; resumed, there is nothing
    # left to do: no scheduler is asked (this one does not exist), no atlas is touched
    with pytest.raises(ga.StudyError, match="holds this study already"):
        ga.run_study(tmp_path / "s", MODEL, PARAM, list(values), options=ga.StudyOptions(explore=explore_options()))
    atlases = snapshot(tmp_path / "s" / "atlases")
    nowhere = ga.StudyOptions(explore=explore_options(), scheduler=f"tcp://127.0.0.1:{_free_port()}", timeout=1)
    ga.run_study(tmp_path / "s", MODEL, PARAM, "2.2,2.5,2.8", options=nowhere, resume=True).close()
    assert snapshot(tmp_path / "s" / "atlases") == atlases
    check_study(tmp_path / "s", reference, values)


def test_local_workers_start_with_the_study_process_imports_and_not_its_locks(tmp_path):
    """docs/models.md M18: a local cluster's workers are forked from the study's process (Linux),
    so they have the explorer imported before their first task; a lock fd that process holds
    is closed in them, so the lock ends with the study's process, not with its workers."""
    from gaitatlas.atlas._files import exclusive_lock, release
    from gaitatlas.studies import StudyOptions
    from gaitatlas.studies.runner import _close, connect

    if not sys.platform.startswith("linux"):
        pytest.skip("local workers are forked on Linux only")
    held = tmp_path / "held"
    held.write_text("")
    fd = exclusive_lock(held, RuntimeError("refused"))
    client, cluster = connect(StudyOptions(workers=2))
    try:
        has = client.run(eval, "'gaitatlas.explorer' in __import__('sys').modules")
        assert list(has.values()) == [True, True]
        # the parent releases the lock while its forked workers live: it is free at once
        release(None, fd)
        fd = None
        again = exclusive_lock(held, RuntimeError("still held by a worker"))
        release(None, again)
    finally:
        if fd is not None:
            release(None, fd)
        _close(client, cluster)


def test_two_parameters_give_one_atlas_per_pair(tmp_path):
    from gaitatlas.studies import StudyPlan

    plan = StudyPlan.make(MODEL, PARAM, "2:3:3", param2="k_leg", values2="20,25", params=None,
                          options=explore_options())
    got = [(a.params[PARAM], a.params["k_leg"], a.path) for a in plan.atlases()]
    assert got == [(v, k, f"atlases/atlas-{i:04d}.sqlite")
                   for i, (v, k) in enumerate((v, k) for v in (2.0, 2.5, 3.0) for k in (20.0, 25.0))]


# --- resumed after kill -9 --------------------------------------------------------

def test_a_killed_study_resumes_keeping_its_complete_atlases(tmp_path, reference):
    import psutil

    import gaitatlas as ga

    root = tmp_path / "s"
    values = VALUES[:3]
    cmd = [str(BIN / "gaitatlas"), "study", MODEL, "--param", PARAM, "--values", ",".join(map(str, values)),
           "--out", str(root), "--workers", "1", *CLI_OPTIONS]
    proc = subprocess.Popen(cmd, env=cache_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    children = []
    try:
        wait_for(lambda: complete_ids(root), 300, "a first atlas", proc)
        children = psutil.Process(proc.pid).children(recursive=True)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    done = complete_ids(root)
    assert done and len(done) < len(values), "the study was not killed mid-study"
    # the local cluster's workers end with the study's process (none is left computing)
    gone, alive = psutil.wait_procs(children, timeout=30)
    for p in alive:
        p.kill()
    assert not alive, alive
    kept = {i: ((root / f"atlases/atlas-{i:04d}.sqlite").stat().st_mtime_ns,
                (root / f"atlases/atlas-{i:04d}.sqlite").read_bytes()) for i in done}
    # leftovers a kill can leave: a half-written atlas, and a damaged "final" one
    todo = sorted(set(range(len(values))) - done)
    (root / "atlases" / f".atlas-{todo[0]:04d}.sqlite.partial-999999").write_bytes(b"half")
    (root / "atlases" / f"atlas-{todo[-1]:04d}.sqlite").write_bytes(b"SQLite format 3\0 broken")
    study = ga.run_study(root, MODEL, PARAM, ",".join(map(str, values)), resume=True,
                         options=ga.StudyOptions(explore=explore_options(), workers=1))
    study.close()
    for i, (mtime, data) in kept.items():
        f = root / f"atlases/atlas-{i:04d}.sqlite"
        assert f.stat().st_mtime_ns == mtime and f.read_bytes() == data, f"complete atlas {i} was touched"
    check_study(root, reference, values)


# --- a real Dask cluster that loses a worker ------------------------------------

def _start(args, env):
    return subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def _kill_group(proc) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def test_a_study_on_a_real_cluster_survives_a_killed_worker(tmp_path, reference):
    import psutil
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = cache_env()
    dask = str(BIN / "dask")
    procs = [_start([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], env)]
    root = tmp_path / "s"
    study = client = None
    try:
        workers = [_start([dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                           "--name", f"w{k}"], env) for k in range(2)]
        procs += workers
        client = Client(address, timeout=60)
        client.wait_for_workers(2, timeout=120)
        pid_of = client.run(os.getpid)  # worker address -> pid of its process
        cmd = [str(BIN / "gaitatlas"), "study", MODEL, "--param", PARAM, "--values",
               ",".join(map(str, VALUES)), "--out", str(root), "--scheduler", address, *CLI_OPTIONS]
        study = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for(lambda: complete_ids(root), 300, "a first atlas", study)
        # kill the worker that computed the first atlas while it computes another one
        first = next(r for r in index_rows(root) if r[3] == "complete")
        victim_pid = int(first[4].rsplit(":", 1)[1])
        victim = next(a for a, p in pid_of.items() if p == victim_pid)
        wait_for(lambda: client.processing().get(victim), 60, "the next task on that worker", study)
        assert len(complete_ids(root)) < len(VALUES), "the study ended before a worker could be killed"
        group = next(w for w in workers
                     if victim_pid in [q.pid for q in psutil.Process(w.pid).children(recursive=True)])
        _kill_group(group)   # the nanny and its worker: gone for good
        out, err = study.communicate(timeout=300)
        assert study.returncode == 0, err[-3000:]
        assert f"{len(VALUES)} atlases, {len(VALUES)} complete, 0 failed (complete)" in out
        check_study(root, reference, VALUES)
        # the killed worker's atlases are those finished before the kill; the other did the rest
        by = [int(r[4].rsplit(":", 1)[1]) for r in index_rows(root)]
        assert victim_pid in by and len(set(by)) == 2 and set(by) <= set(pid_of.values())
    finally:
        if client is not None:
            client.close()
        if study is not None and study.poll() is None:
            study.kill()
            study.wait()
        for p in reversed(procs):
            _kill_group(p)


# --- options ----------------------------------------------------------------------

@pytest.mark.parametrize("kw, message", [
    ({"workers": 0}, "option workers=0 must be an integer >= 1 or None"),
    ({"workers": True}, "option workers=True must be an integer"),
    ({"timeout": 0.0}, r"option timeout=0.0 is outside its allowed range \(0, inf\) s"),
    ({"timeout": float("nan")}, "option timeout=nan"),
    ({"scheduler": "127.0.0.1:8786"}, "must be an address like tcp://HOST:PORT"),
    ({"explore": {"energy_max": 2}}, "must be an ExploreOptions"),
])
def test_study_options_are_checked_when_made(kw, message):
    import dataclasses

    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.studies import StudyOptions

    with pytest.raises(ParameterError, match=message):
        StudyOptions(**kw)
    with pytest.raises(dataclasses.FrozenInstanceError):
        StudyOptions().workers = 2


def test_explore_and_study_take_the_same_explorer_options():
    import typer

    from gaitatlas.cli import app

    cmds = typer.main.get_command(app).commands

    def opts(name):
        return {p.name: (tuple(p.opts), p.default, p.help) for p in cmds[name].params}

    explore, study = opts("explore"), opts("study")
    shared = ["pattern", "energy_max", "speed_max", "max_swing", "max_points", "max_branches", "scheduled",
              "cross", "jacobian"]
    for name in shared:
        assert explore[name] == study[name], name
    # the limits not given are the model's (M20): no fixed default on the command line
    for name in ("energy_max", "speed_max", "max_branches"):
        assert explore[name][1] is None and "model's own" in explore[name][2], name
    assert "explore_args" not in explore and "explore_args" not in study
