"""Resuming an atlas with other options (docs/models.md M29): a larger
branch budget goes on to it and gives the atlas explored to that budget
directly; options the stored branches were followed with are refused in one
line, the file untouched."""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
import sys

import pytest
from conftest import assert_bad_input, snapshot

from gaitatlas.atlas import Atlas
from gaitatlas.explorer import ExploreOptions, ResumeRefused, explore

EXE = [sys.executable, "-m", "gaitatlas.cli"]
#: every table but meta, rows in id order: the whole atlas as stored (the
#: floats as the JSON text and REALs written, compared exactly)
TABLES = {"branches": "id", "points": "branch_id, idx", "bifurcations": "id",
          "connections": "bifurcation_id, branch_id, role", "tasks": "id"}


def _rows(path) -> dict[str, list[tuple]]:
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return {t: con.execute(f"SELECT * FROM {t} ORDER BY {order}").fetchall() for t, order in TABLES.items()}
    finally:
        con.close()


@pytest.fixture
def stopped(hopping_atlas_path, tmp_path):
    """A copy of the session's atlas that its budget of 10 branches stopped
    with tasks left (conftest: the biped's asymmetric double stance, E <= 2)."""
    path = tmp_path / "a.sqlite"
    shutil.copy(hopping_atlas_path, path)
    return path


def test_a_resume_with_a_larger_branch_budget_gives_the_atlas_explored_to_it(stopped, hopping_atlas14_path):
    with Atlas.open(stopped) as a:
        s = a.summary()
    assert (s["status"], s["branches"], s["budget_reached"], s["limits"]["max_branches"]) == \
        ("running", 10, "max_branches", 10)
    assert s["tasks_pending"] > 0
    before = _rows(stopped)
    # a plain resume keeps the stored budget: nothing is added, and the line says how to go on
    explore(stopped, "biped", resume=True).close()
    assert _rows(stopped) == before
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(stopped), "--resume", "-q"], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert _rows(stopped) == before
    assert (f"10 branches, {s['points']} points, {s['bifurcations']} bifurcations (running: stopped at "
            f"--max-branches 10 with {s['tasks_pending']} tasks pending; go on with --resume --max-branches N)"
            in p.stdout)
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(stopped), "--resume", "--max-branches", "14",
                              "--workers", "1", "-q"], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    after, ref = _rows(stopped), _rows(hopping_atlas14_path)
    # the same rows as the atlas explored to 14 branches at once, float for
    # float: the resume runs the same pending tasks in the same order with
    # the same options but the budget, and every branch's computation
    # depends on its task and the stored atlas alone
    assert {t: len(r) for t, r in after.items()} == {t: len(r) for t, r in ref.items()}
    assert after == ref
    assert len(after["branches"]) == 14
    # what was stored before the resume is untouched
    for t in ("branches", "points", "bifurcations"):
        assert after[t][:len(before[t])] == before[t]
    assert set(before["connections"]) < set(after["connections"])
    with Atlas.open(stopped) as a, Atlas.open(hopping_atlas14_path) as r:
        s, s_ref = a.summary(), r.summary()
        assert a.meta()["options"] == r.meta()["options"]   # the new budget is stored
    assert s == s_ref
    assert s["limits"]["max_branches"] == 14
    if s["budget_reached"]:   # the end line says which budget stopped it and how to go on
        assert f"stopped at --max-branches 14 with {s['tasks_pending']} tasks pending" in p.stdout
    else:
        assert "(complete)" in p.stdout


@pytest.mark.parametrize("extra, needle", [
    (["--energy-max", "2.5"], "--energy-max (2.0 stored, 2.5 asked)"),
    (["--speed-max", "1"], "--speed-max"),
    (["--pattern", "symmetric-single-stance"], "--pattern"),
    (["--no-scheduled"], "--scheduled"),
    (["--max-swing-oscillations", "2"], "--max-swing-oscillations"),
    (["--jacobian", "exact"], "--jacobian"),
])
def test_a_resume_that_changes_what_the_stored_branches_were_followed_with_is_refused(stopped, extra, needle):
    before = snapshot(stopped.parent)
    p = subprocess.run(EXE + ["explore", "biped", "--out", str(stopped), "--resume", "--max-branches", "14",
                              "-q", *extra], capture_output=True, text=True, timeout=300)
    line = assert_bad_input(p.returncode, p.stderr, needle, before=before, root=stopped.parent)
    assert "only --max-branches and --max-points change on resume" in line


def test_the_python_resume_refuses_the_same_and_takes_a_repeated_option(stopped):
    before = _rows(stopped)
    with pytest.raises(ResumeRefused, match="energy_max") as info:
        explore(stopped, "biped", resume=True, changes={"energy_max": 2.5, "max_branches": 14})
    assert info.value.refused == [("energy_max", 2.0, 2.5)]
    # options as ExploreOptions: the fields other than the defaults are the ones asked for
    with pytest.raises(ResumeRefused, match="speed_max"):
        explore(stopped, "biped", options=ExploreOptions(speed_max=1.0), resume=True)
    with pytest.raises(TypeError, match="resume"):
        explore(stopped.with_name("new.sqlite"), "biped", changes={"max_branches": 3})
    assert _rows(stopped) == before
    # the stored value asked for again, and a smaller budget: nothing to do
    explore(stopped, "biped", resume=True, changes={"energy_max": 2.0, "max_branches": 8}).close()
    assert _rows(stopped) == before
    with Atlas.open(stopped) as a:
        assert a.summary()["limits"]["max_branches"] == 8
