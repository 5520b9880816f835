"""A failed evaluation anywhere in an exploration ends that branch (or that
stage) with its reason; it never ends the exploration (issue 18, item 5).

The original case: ``gaitatlas explore biped --energy-max 100 --speed-max 20``
ran for minutes and died with a traceback, ``EvaluationFailure: fell (COM hit
the ground)``, raised by the finite-difference monodromy that confirms a
period-doubling candidate of the scheduled stage (``continue_beyond`` →
``_follow``), leaving the atlas "running". The tests here reproduce that call
cheaply and check the explorer's own safety net with injected failures on the
small hopper model.
"""

from __future__ import annotations

import inspect
import subprocess
import sys

import numpy as np
import pytest

from gaitatlas.atlas import Atlas, BranchRecord
from gaitatlas.continuation import EvaluationFailure
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.explorer import driver as explorer_driver
from gaitatlas.models import get_model
from gaitatlas.models.biped import scheduled_stage as S
from gaitatlas.models.biped.scheduled import ScheduledStride

FELL = "fell (COM hit the ground)"
HOP = dict(patterns=("hop",), energy_max=1.6, max_branches=6)


def _tasks(path):
    with Atlas.open(path) as a:
        return [dict(r) for r in a.conn.execute("SELECT id, status, branch_id, note FROM tasks ORDER BY id")]


def test_a_period_doubling_whose_monodromy_fails_is_dropped_not_raised(monkeypatch):
    """The monodromy that confirms a period doubling of the scheduled branch
    fails (as a perturbed stride that falls does): the branch is traced all
    the same, without that period doubling; before the fix the
    EvaluationFailure escaped ``trace_scheduled``/``continue_beyond``."""
    stride = ScheduledStride()
    u0 = [u for u in S.flight_vanishing_gaits(stride, energy_max=1.6) if u[0] > 0][0]
    ref = S.trace_scheduled(stride, u0, energy_max=1.6, max_points=80)
    assert len(ref.period_doublings) == 1  # the one below the loading limit (test_scheduled)
    real = S.monodromy

    def failing(st, u, *a, **kw):
        if inspect.stack()[1].function == "_follow":  # the confirmation, not the test function
            raise EvaluationFailure(FELL)
        return real(st, u, *a, **kw)

    monkeypatch.setattr(S, "monodromy", failing)
    trace = S.trace_scheduled(stride, u0, energy_max=1.6, max_points=80)
    assert trace.period_doublings == []
    assert np.array_equal(trace.points, ref.points)
    # continue_beyond goes through the same confirmation
    k = len(ref.points) // 2
    beyond = S.continue_beyond(stride, ref.points[k], ref.points[k - 1], energy_max=1.6, max_points=6)
    assert beyond.period_doublings == [] and len(beyond.points) >= 2


def test_a_failing_stage_branch_is_recorded_and_the_stage_goes_on(monkeypatch, tmp_path):
    """One branch of the timed stage (docs/models.md M14) whose continuation
    fails is a failed task with the reason; the other is stored and the
    atlas is complete."""
    from gaitatlas.explorer import timed as T

    real = T.follow_through
    calls = []

    def first_fails(stride, u0, tangent, **kw):
        calls.append(u0)
        if len(calls) == 1:
            raise EvaluationFailure(FELL)
        return real(stride, u0, tangent, **kw)

    monkeypatch.setattr(T, "follow_through", first_fails)
    path = tmp_path / "stage.sqlite"
    a = explore(path, "biped", options=ExploreOptions(patterns=("symmetric-single-stance",), energy_max=1.2,
                                                      max_branches=20))
    timed = [b for b in a.branches() if b["pattern"].endswith("+times")]
    # of the two starts (forward, backward) one failed: the other's running
    # and grounded-running branches are stored
    assert len(calls) == 2 and len(timed) == 2
    assert a.meta()["status"] == "complete" and a.meta()[T.DONE_FLAG] == "1"
    a.close()
    failed = [t for t in _tasks(path) if t["status"] == "failed" and FELL in (t["note"] or "")]
    assert len(failed) == 1 and "timed branch" in failed[0]["note"]


def test_a_failing_stage_is_noted_and_the_exploration_completes(monkeypatch, tmp_path):
    hopper = get_model("hopper")

    def broken_stage(ex):
        with ex.atlas.transaction():  # a stage writes in a transaction; the failure rolls it back
            ex.atlas.add_branch(BranchRecord("hop", "half written", ("xd", "yd", "alpha_leg")), [])
            raise EvaluationFailure(FELL)

    monkeypatch.setattr(type(hopper), "explore_stages", lambda self: (broken_stage,))
    path = tmp_path / "hop.sqlite"
    a = explore(path, "hopper", options=ExploreOptions(**HOP))
    meta = a.meta()
    assert meta["status"] == "complete"
    assert meta["stage_failed:broken_stage"] == f"EvaluationFailure: {FELL}"
    assert "half written" not in [b["name"] for b in a.branches()]
    a.close()


def test_a_task_whose_evaluation_fails_is_failed_with_its_reason(monkeypatch, tmp_path):
    """An evaluation that fails inside a task (after it began writing) rolls the
    task's transaction back, marks it failed with the reason, and the
    exploration goes on with the other tasks."""
    ref = explore(tmp_path / "ref.sqlite", "hopper", options=ExploreOptions(**HOP))
    n_ref = len(ref.branches())
    ref.close()
    assert n_ref >= 3
    real = explorer_driver.run_task
    seen = []

    def second_fails(ex, task):
        seen.append(task.id)
        if len(seen) == 2:
            with ex.atlas.transaction():
                ex.atlas.add_branch(BranchRecord("hop", "half written", ("xd", "yd", "alpha_leg")), [])
                raise EvaluationFailure(FELL)
        return real(ex, task)

    monkeypatch.setattr(explorer_driver, "run_task", second_fails)
    path = tmp_path / "hop.sqlite"
    a = explore(path, "hopper", options=ExploreOptions(**HOP))
    names = [b["name"] for b in a.branches()]
    assert a.meta()["status"] == "complete"
    assert "half written" not in names
    a.close()
    tasks = {t["id"]: t for t in _tasks(path)}
    bad = tasks[seen[1]]
    assert bad["status"] == "failed" and bad["note"] == f"evaluation failed: EvaluationFailure: {FELL}"
    assert len(seen) >= 3  # the tasks after it ran
    assert all(t["status"] != "pending" for t in tasks.values())


def test_the_cli_reports_a_failed_task_without_a_traceback(tmp_path):
    """The command line through a failing evaluation: exit 0, no traceback
    (the failure is injected in a child process through a sitecustomize-like
    wrapper of the engine's map)."""
    out = tmp_path / "cli.sqlite"
    code = f"""
import sys
from gaitatlas.continuation import EvaluationFailure
import gaitatlas.explorer.driver as d
real = d.run_task
n = []
def bad(ex, task):
    n.append(1)
    if len(n) == 2:
        raise EvaluationFailure({FELL!r})
    return real(ex, task)
d.run_task = bad
from gaitatlas.cli import app
sys.argv = ["gaitatlas", "explore", "hopper", "--out", {str(out)!r}, "--energy-max", "1.6",
            "--max-branches", "6", "-q"]
app()
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr and p.stderr == ""
    assert "(complete)" in p.stdout


@pytest.mark.parametrize("exc", [np.linalg.LinAlgError("singular matrix"), EvaluationFailure(FELL)])
def test_evaluation_failures_are_the_ones_the_net_catches(exc):
    assert isinstance(exc, explorer_driver.EVALUATION_FAILURES)
    assert not isinstance(KeyError("x"), explorer_driver.EVALUATION_FAILURES)  # bugs still surface
