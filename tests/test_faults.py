"""Faults (issue 18, item 2): damaged, newer, read-only and full-disk atlases
give one clear line, exit code 2 and leave the original as it was; a second
writer is refused; a report reads one consistent snapshot while an
exploration writes; kill -9 at random moments, then ``--resume``, gives the
atlas of an uninterrupted run (``benchmarks/faults.py``; 3 kills here,
``GAITATLAS_KILLS`` for more)."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import assert_bad_input, load_script, snapshot

from gaitatlas.atlas import Atlas, AtlasError, BranchRecord
from gaitatlas.atlas.store import SCHEMA_VERSION
from gaitatlas.explorer import ExploreOptions, explore

ROOT = Path(__file__).resolve().parents[1]
EXE = [sys.executable, "-m", "gaitatlas.cli"]
HOP = dict(patterns=("hop",), energy_max=1.6, max_branches=6)


@pytest.fixture(scope="module")
def faults():
    return load_script("benchmarks/faults.py", "gaitatlas_bench_faults")


@pytest.fixture(scope="module")
def hop_atlas(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("hop") / "hop.sqlite"
    explore(path, "hopper", options=ExploreOptions(**HOP)).close()
    return path


def _run(args, cwd, **kw):
    return subprocess.run(EXE + args, cwd=cwd, capture_output=True, text=True, timeout=600, **kw)


def _damage(src: Path, dst: Path, how: str) -> None:
    shutil.copyfile(src, dst)
    data = bytearray(dst.read_bytes())
    if how == "truncated":
        dst.write_bytes(bytes(data[: len(data) // 2]))
    elif how == "corrupted":
        page = 4096
        for k in range(2, len(data) // page):  # every page after the schema's: garbage
            data[k * page + 100: k * page + 300] = os.urandom(200)
        dst.write_bytes(bytes(data))
    elif how == "newer schema":
        c = sqlite3.connect(dst)
        with c:
            c.execute("UPDATE meta SET value=? WHERE key='schema_version'", (str(SCHEMA_VERSION + 1),))
        c.close()
    elif how == "not an atlas":
        dst.write_bytes(b"hello, I am a text file\n" * 400)
    elif how == "empty":
        dst.write_bytes(b"")


MESSAGES = {"truncated": "damaged", "corrupted": "damaged", "newer schema": "newer than this gaitatlas",
            "not an atlas": "not a gaitatlas atlas", "empty": "not a gaitatlas atlas"}
COMMANDS = {
    "summary": ["atlas", "summary", "a.sqlite"],
    "branches": ["atlas", "branches", "a.sqlite", "--json"],
    "report": ["report", "a.sqlite", "--out", "rep", "-q"],
    "show": ["show", "atlas", "a.sqlite", "--out", "a.png"],
    "resume": ["explore", "hopper", "--out", "a.sqlite", "--resume", "-q"],
}


@pytest.mark.parametrize("how", sorted(MESSAGES))
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_damaged_or_newer_atlas_is_one_line_and_left_as_it_was(hop_atlas, tmp_path, how, command):
    _damage(hop_atlas, tmp_path / "a.sqlite", how)
    before = snapshot(tmp_path)
    p = _run(COMMANDS[command], tmp_path)
    line = assert_bad_input(p.returncode, p.stderr, before=before, root=tmp_path)
    assert MESSAGES[how] in line, line


def test_a_truncated_atlas_is_detected_when_opened(hop_atlas, tmp_path):
    # the first pages (meta) survive a truncation: reading them is not enough
    _damage(hop_atlas, tmp_path / "a.sqlite", "truncated")
    with pytest.raises(AtlasError, match="damaged"):
        Atlas.open(tmp_path / "a.sqlite")


def test_a_read_only_atlas_is_refused_for_writing(hop_atlas, tmp_path, monkeypatch):
    path = tmp_path / "a.sqlite"
    shutil.copyfile(hop_atlas, path)
    path.chmod(0o444)
    before = snapshot(tmp_path)
    if os.geteuid() == 0:  # root writes through file modes: the refusal is simulated
        real = os.access
        monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == path and mode == os.W_OK
                            else real(p, mode))
        with pytest.raises(AtlasError, match="read-only"):
            explore(path, "hopper", resume=True)
    else:
        p = _run(COMMANDS["resume"], tmp_path)
        assert_bad_input(p.returncode, p.stderr, "read-only", before=before, root=tmp_path)
    assert snapshot(tmp_path) == before
    # reading it is fine
    p = _run(COMMANDS["summary"], tmp_path)
    assert p.returncode == 0 and "hopper" in p.stdout


def _full_disk(limit: int):
    def pre():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG
    return pre


def _rows(path):
    c = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return {t: c.execute(f"SELECT * FROM {t} ORDER BY 1, 2").fetchall()
                for t in ("meta", "branches", "points", "bifurcations", "connections", "tasks")}
    finally:
        c.close()


def test_a_full_disk_is_one_line_and_the_stored_branches_stay(tmp_path):
    # a new atlas that cannot be written: nothing is left behind
    p = _run(["explore", "hopper", "--out", "new.sqlite", "-q"], tmp_path, preexec_fn=_full_disk(2048))
    assert_bad_input(p.returncode, p.stderr)
    assert list(tmp_path.iterdir()) == []
    # an atlas that fills the disk while it grows: killed early, resumed on a full disk
    path = tmp_path / "a.sqlite"
    explore(path, "hopper", options=ExploreOptions(patterns=("hop",), energy_max=1.6, max_branches=1)).close()
    c = sqlite3.connect(path)
    with c:  # as an interrupted run leaves it: more to do
        c.execute("UPDATE meta SET value=? WHERE key='options'", (json.dumps(ExploreOptions(**HOP).as_dict()),))
        c.execute("UPDATE meta SET value='running' WHERE key='status'")
    c.close()
    rows = _rows(path)
    pending_before = len([t for t in rows["tasks"] if t[5] == "pending"])
    assert pending_before > 0
    p = _run(["explore", "hopper", "--out", "a.sqlite", "--resume", "-q"], tmp_path,
             preexec_fn=_full_disk(path.stat().st_size + 4096))
    line = assert_bad_input(p.returncode, p.stderr)
    # SQLite says "database or disk is full" for ENOSPC and "disk I/O error" for
    # the EFBIG of this simulation (a file size limit)
    assert "full" in line or "I/O error" in line, line
    assert "--resume" in line
    after = _rows(path)  # nothing stored before is lost or changed (whole branches may be added)
    for table in ("branches", "points", "bifurcations", "connections"):
        assert set(rows[table]) <= set(after[table]), table
    assert after["meta"] == rows["meta"]
    with Atlas.open(path) as a:
        assert a.conn.execute("PRAGMA quick_check").fetchone()[0] == "ok"
    # with room again, the resume goes on
    p = _run(["explore", "hopper", "--out", "a.sqlite", "--resume", "-q"], tmp_path)
    assert p.returncode == 0, p.stderr
    with Atlas.open(path) as a:
        assert a.meta()["status"] == "complete" and a.n_branches() > len(rows["branches"])


def test_a_second_writer_is_refused(tmp_path):
    path = tmp_path / "a.sqlite"
    proc = subprocess.Popen(EXE + ["explore", "biped", "--out", str(path), "-q"], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 300
        while not path.exists() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None and path.exists()
        p = _run(["explore", "biped", "--out", "a.sqlite", "--resume", "-q"], tmp_path)
        assert_bad_input(p.returncode, p.stderr, "being written by another process")
        p = _run(["explore", "biped", "--out", "a.sqlite", "-q"], tmp_path)
        assert_bad_input(p.returncode, p.stderr, "exists")
        with pytest.raises(AtlasError, match="another process"):
            Atlas.open(path, writable=True)
        p = _run(["atlas", "summary", "a.sqlite"], tmp_path)  # reading goes on
        assert p.returncode == 0 and "status: running" in p.stdout, p.stderr
    finally:
        proc.kill()
        proc.wait()
    # the writer is gone (kill -9 releases its lock): the atlas can be continued
    Atlas.open(path, writable=True).close()


def test_a_report_reads_one_snapshot_while_an_exploration_writes(hop_atlas, tmp_path, monkeypatch):
    """Deterministic: a writer commits a new branch and a bifurcation on it in
    the middle of the report's reads; the report sees neither."""
    from gaitatlas.viz import atlas as viz_atlas

    path = tmp_path / "a.sqlite"
    shutil.copyfile(hop_atlas, path)
    with Atlas.open(path) as a:
        n_branches, n_bifs = a.n_branches(), len(a.bifurcations())
    writer = Atlas.open(path, writable=True)
    real_points = Atlas.points
    wrote = []

    def points_then_write(self, bid):
        if not wrote and self is not writer:
            with writer.transaction():
                new = writer.add_branch(BranchRecord("hop", "written meanwhile", ("xd", "yd", "alpha_leg")), [])
                from gaitatlas.atlas import BifurcationRecord

                f = writer.add_bifurcation(BifurcationRecord("fold", "hop", {"xd": 0.0}, 1.0, 0.0))
                writer.connect(f, new, "on")
            wrote.append(new)
        return real_points(self, bid)

    monkeypatch.setattr(Atlas, "points", points_then_write)
    data = viz_atlas.load_atlas(path)
    writer.close()
    assert wrote  # the write happened during the reads
    assert len(data.branches) == n_branches and len(data.bifurcations) == n_bifs
    ids = {b["id"] for b in data.branches}
    assert all(set(f["branches"]) <= ids for f in data.bifurcations)
    with Atlas.open(path) as a:  # and it is there for the next reader
        assert a.n_branches() == n_branches + 1


def test_reports_written_during_an_exploration_are_consistent(tmp_path):
    from gaitatlas.viz.atlas import load_atlas

    path = tmp_path / "a.sqlite"
    proc = subprocess.Popen(EXE + ["explore", "biped", "--out", str(path), "-p", "asymmetric-double-stance",
                                   "--energy-max", "2.0", "--max-branches", "10", "-q"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    loads = 0
    try:
        while proc.poll() is None and loads < 30:
            time.sleep(0.2)
            if not path.exists():
                continue
            try:
                data = load_atlas(path)
            except AtlasError as exc:
                assert "being created" in str(exc) or "schema" in str(exc), exc
                continue
            ids = {b["id"] for b in data.branches}
            assert all(b["n_points"] == len(b["points"]) for b in data.branches)
            assert all(set(f["branches"]) <= ids for f in data.bifurcations)
            loads += 1
    finally:
        proc.wait(timeout=900)
    assert proc.returncode == 0 and loads >= 3


def test_kill_9_at_random_moments_then_resume_gives_the_uninterrupted_atlas(faults, tmp_path):
    n = int(os.environ.get("GAITATLAS_KILLS", "3"))
    counts = faults.kill_and_resume(n, seed=18, workdir=tmp_path, log=print)
    print(counts)
    assert counts["kills"] == n and counts["different"] == 0 and counts["equal"] == n


def test_a_closed_writer_leaves_no_lock_for_a_forked_child_to_close(hop_atlas, tmp_path):
    """A forked child closes its copies of the parent's lock fds (M18), in
    ``subprocess`` with ``preexec_fn`` too. An atlas writer closed before
    must leave none behind: its fd number is reused by the child's pipes,
    and closing one there failed the child before exec (EBADF, exit 255,
    found by the full-disk test in session 13's fresh-clone run)."""
    from gaitatlas.atlas import _files

    path = tmp_path / "w.sqlite"
    shutil.copyfile(hop_atlas, path)
    a = Atlas.open(path, writable=True)
    fd = a._lock_fd
    assert fd in _files._HELD
    a.close()
    assert fd not in _files._HELD          # (another test's writer may still hold its own)
    p = subprocess.run([sys.executable, "-c", "print('child ran')"], capture_output=True, text=True,
                       timeout=120, preexec_fn=lambda: None)
    assert p.returncode == 0 and p.stdout == "child ran\n", (p.returncode, p.stderr)
    with Atlas.open(path, writable=True) as a:           # a held lock is still the child's to close
        fd = a._lock_fd
        assert fd in _files._HELD
        p = subprocess.run([sys.executable, "-c", f"import os; os.fstat({fd})"], capture_output=True,
                           text=True, timeout=120, preexec_fn=lambda: None, close_fds=False, pass_fds=())
        assert p.returncode != 0 and "Bad file descriptor" in p.stderr
