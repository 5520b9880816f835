"""Shared pieces of the test suite.

Session fixtures: the small atlases several test files read (each built once
per test process; a test that writes copies it first with
:func:`copy_atlas`):

- ``hopping_atlas_path``: the biped's asymmetric double-stance pattern
  (in-place hopping, forward hopping, galloping) up to E = 2.0 with at most
  10 branches;
- ``hopping_atlas14_path``: the same with at most 14 branches;
- ``docs_atlas_path``: the atlas the documentation's examples read (E ≤ 1.8,
  at most 6 branches);
- ``pairs_atlas_path``: ``quadruped_pairs`` at J = inf from pronking and
  bounding in place up to E = 1.72 and |speed| 0.3, short branches (every
  gait name of the model's default atlas, and folds).

Helpers: :func:`assert_bad_input` (the one check of every bad-input test:
exit 2, exactly one ``error:`` line, no traceback, the files left as they
were) and :func:`snapshot` (what a directory holds, to compare before and
after).
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

import pytest

# explorations in the tests are small: one process each (worker processes are
# tested where a test asks for them with --workers / workers=)
os.environ.setdefault("GAITATLAS_WORKERS", "1")

HOP = "asymmetric-double-stance"


#: periodic forward biped gaits (mid-branch points of the default atlas and the
#: double-humped walk of tests/test_gaits.py) as (pattern, first guess): the
#: exact-monodromy tests Newton-correct them
BIPED_FORWARD = {
    "running": ("symmetric-single-stance",
                {"xd": 0.9409372919, "yd": -0.3319767181, "alpha_r": 0.3345536499,
                 "alpha_l": -0.3762148401, "alphad_l": 0.6782155427}),
    # both legs lift off at one instant and land at one instant: the other
    # leg lands with the section's terminal touch-down
    "hopping": ("asymmetric-double-stance",
                {"xd": 1.1497378982, "yd": -0.7024814732, "alpha_l": 0.2707956644,
                 "alpha_r": 0.2707956645}),
    "skipping": ("symmetric-double-stance",
                 {"xd": 0.5495676907, "yd": -0.3195480498, "alpha_l": -0.2619914197,
                  "alpha_r": 0.2620060897}),
    "walking": ("symmetric-single-double-stance",
                {"xd": 0.3284, "yd": -0.0587, "alpha_l": -0.2183, "alpha_r": 0.3814}),
}


def load_script(relpath: str, name: str | None = None):
    """The repository's script ``relpath`` (``benchmarks/…``, ``examples/…``)
    imported as a module named ``name`` (default: from its path), registered
    in ``sys.modules`` so that its dataclasses work."""
    import importlib.util
    import sys

    path = Path(__file__).resolve().parents[1] / relpath
    name = name or "gaitatlas_script_" + path.stem
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _build(path: Path, **options) -> Path:
    from gaitatlas.explorer import ExploreOptions, explore

    explore(path, "biped", options=ExploreOptions(**options)).close()
    return path


@pytest.fixture(scope="session")
def hopping_atlas_path(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("atlas10") / "hop.sqlite", patterns=(HOP,), energy_max=2.0,
                  max_branches=10)


@pytest.fixture(scope="session")
def hopping_atlas14_path(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("atlas14") / "hop.sqlite", patterns=(HOP,), energy_max=2.0,
                  max_branches=14)


@pytest.fixture(scope="session")
def docs_atlas_path(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("docs-atlas") / "biped.sqlite", patterns=(HOP,), energy_max=1.8,
                  max_branches=6)


#: the options of ``pairs_atlas_path``: the energy reaches the split pronking in place (its pitchfork at
#: E 1.7042) and the bounds with gathered / extended suspension that leave it (E 1.42 … 1.65); short
#: branches (12 points) within |speed| 0.3 keep it cheap
PAIRS_ATLAS_OPTIONS = dict(energy_max=1.72, speed_max=0.3, max_points=2000, max_points_per_branch=25,
                           max_branches=80, scan_points=120, in_place_points=8, scheduled=False)


@pytest.fixture(scope="session")
def pairs_atlas_path(tmp_path_factory) -> Path:
    import math

    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("pairs-atlas") / "pairs.sqlite"
    explore(path, "quadruped_pairs", {"J": math.inf}, options=ExploreOptions(**PAIRS_ATLAS_OPTIONS)).close()
    return path


def copy_atlas(src: Path, dst: Path) -> Path:
    """Copy the (closed, checkpointed) atlas ``src`` to ``dst``."""
    shutil.copyfile(src, dst)
    return dst


def snapshot(root: Path) -> dict[str, str]:
    """{relative path: sha256} of every file under ``root`` (directories as '<dir>')."""
    root = Path(root)
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = "<dir>" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def assert_bad_input(code: int, stderr: str, needle: str | None = None, *, before: dict | None = None,
                     root: Path | None = None) -> str:
    """The promise of every bad input (docs/reliability.md): exit code 2,
    exactly one line on stderr, ``error: ...``, containing ``needle``, no
    traceback; with ``before`` (a :func:`snapshot` of ``root``) nothing
    under ``root`` was created or changed. Returns the line."""
    assert code == 2, (code, stderr[-2000:])
    assert "Traceback" not in stderr, stderr[-2000:]
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, stderr[-2000:]
    assert lines[0].startswith("error: "), lines[0]
    if needle is not None:
        assert needle in lines[0], (needle, lines[0])
    if before is not None:
        assert snapshot(root) == before, "a bad input created or changed files"
    return lines[0]


def footfall_beats(metrics) -> list[tuple[str, ...]]:
    """Legs in footfall order from the first touch-down after the stride's
    start; legs landing within 1e-4 of the stride of each other share a beat."""
    T = metrics.stride_time
    td = sorted((f.touchdown / T, f.leg) for f in metrics.footfalls)
    beats: list[list] = []
    for t, leg in td:
        if beats and t - beats[-1][0] < 1e-4:
            beats[-1][1].append(leg)
        else:
            beats.append([t, [leg]])
    return [tuple(sorted(b[1])) for b in beats]


def assert_bad_result(result, needle: str | None = None, *, before: dict | None = None,
                      root: Path | None = None) -> str:
    """:func:`assert_bad_input` for a ``typer.testing.CliRunner`` result (and no
    exception escaped the command)."""
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    return assert_bad_input(result.exit_code, result.stderr, needle, before=before, root=root)


#: the scope of the suite's "default" biped atlas: the explorer's defaults of
#: session 13 (E ≤ 3, |ẋ| ≤ 3, 150 branches). The biped's own default limits
#: (docs/models.md M20, §2 Decision 15) are the full range, several CPU
#: minutes: too dear for a fixture every such test shares
SMALL_DEFAULT = {"energy_max": 3.0, "speed_max": 3.0, "max_branches": 150, "max_swing_oscillations": 3}


@pytest.fixture(scope="session")
def default_atlas_path(tmp_path_factory) -> Path:
    """``gaitatlas explore biped --energy-max 3 --speed-max 3 --max-branches
    150 --max-swing-oscillations 3`` (:data:`SMALL_DEFAULT`, the session-13
    default; the swing limit its 3 too, docs/models.md M35; slow: a minute; ``GAITATLAS_DEFAULT_ATLAS``
    names one built before, to reuse)."""
    import os

    from gaitatlas.explorer import ExploreOptions, explore

    given = os.environ.get("GAITATLAS_DEFAULT_ATLAS")
    if given:
        return Path(given)
    path = tmp_path_factory.mktemp("default-atlas") / "biped.sqlite"
    explore(path, "biped", options=ExploreOptions(**SMALL_DEFAULT)).close()
    return path


@pytest.fixture(scope="session")
def full_default_atlas_path(tmp_path_factory) -> Path:
    """``gaitatlas explore biped`` with no options: the biped's default limits,
    the full range (docs/models.md M20; slow: CPU minutes, the one test that
    reads it is docs/atlas.md's structure table; ``GAITATLAS_FULL_ATLAS``
    names one built before, to reuse)."""
    import os

    from gaitatlas.explorer import ExploreOptions, explore
    from gaitatlas.explorer.workers import default_workers

    given = os.environ.get("GAITATLAS_FULL_ATLAS")
    if given:
        return Path(given)
    path = tmp_path_factory.mktemp("full-atlas") / "biped.sqlite"
    explore(path, "biped", options=ExploreOptions(), workers=default_workers()).close()
    return path


def kill_after_tasks(proc, path: Path, n_done: int, timeout: float = 600.0) -> None:
    """Wait until the exploration ``proc`` writing ``path`` has finished
    ``n_done`` tasks, then kill it with SIGKILL (no clean-up of any kind). The
    kill must happen mid-run: a run that ends on its own tests nothing."""
    import sqlite3
    import time

    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
        if not path.exists():
            continue
        try:
            c = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1)
            done = c.execute("SELECT COUNT(*) FROM tasks WHERE status!='pending'").fetchone()[0]
            c.close()
        except sqlite3.Error:
            continue
        if done >= n_done:
            break
    assert proc.poll() is None, "the exploration ended before it could be killed"
    proc.kill()
    proc.wait()


#: quadruped_aoa's named gaits of the trot's parameters (docs/quadruped.md, Q6)
QUADRUPED_NAMED = ("trot", "pace")


def quadruped_named_atlas(path: Path, names=QUADRUPED_NAMED) -> Path:
    """An atlas of ``quadruped_aoa`` (which has no starting families to explore
    from) holding each of its named gaits ``names`` — periodic at the named
    parameters, none freed — as a one-point branch of its pattern, recorded
    as the explorer records a point; gait class: the gait's name."""
    from dataclasses import replace

    import gaitatlas as ga
    from gaitatlas.atlas import Atlas, BranchRecord
    from gaitatlas.continuation.gaits import GaitFamily
    from gaitatlas.explorer.records import point_record
    from gaitatlas.models import get_model

    model = get_model("quadruped_aoa")
    gaits = [ga.find_named_gait("quadruped_aoa", n, free_params=())[0] for n in names]
    params = dict(gaits[0].params)
    assert all(dict(g.params) == params for g in gaits), "one atlas holds one parameter set"
    atlas = Atlas.create(path, "quadruped_aoa", gaits[0].pmap.spec.version, params, {})
    with atlas.transaction():
        for name, g in zip(names, gaits):
            rec = point_record(model, g.pmap, GaitFamily(g.pmap), g.z)
            atlas.add_branch(BranchRecord(g.pattern, f"named {name}", g.pmap.keys,
                                          stop_reason="one named gait"), [replace(rec, gait_class=name)])
    atlas.set_status("complete")
    atlas.close()
    return path


@pytest.fixture(scope="session")
def quadruped_atlas_path(tmp_path_factory) -> Path:
    return quadruped_named_atlas(tmp_path_factory.mktemp("quadruped-atlas") / "quadruped.sqlite")


def biped_atlas_with(path: Path, branches, **options):
    """A biped atlas at ``path`` holding ``branches`` — (name, pattern, section
    states, stop reason) each — as stored event-driven branches, recorded by an
    :class:`~gaitatlas.explorer.driver.Explorer` with ``ExploreOptions(**options)``:
    the atlas (open), the explorer and the branches' ids by name. For tests of
    what the timed stage stores past such ends."""
    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer.driver import Explorer
    from gaitatlas.explorer.options import ExploreOptions
    from gaitatlas.models import get_model

    m = get_model("biped")
    opt = ExploreOptions(**options)
    p = m.spec.params_dict(m.spec.params(None))
    a = Atlas.create(path, m.spec.name, m.spec.version, p, opt.as_dict())
    ex = Explorer(a, m, p, opt)
    return a, ex, store_branches(a, ex, branches)


def store_branches(a, ex, branches) -> dict:
    """Store ``branches`` — (name, pattern, section states, stop reason) each —
    in atlas ``a`` as event-driven branches recorded by explorer ``ex``: their ids by name."""
    import numpy as np

    from gaitatlas.atlas import BranchRecord

    ids = {}
    for name, pattern, pts, why in branches:
        ctx = ex.context(pattern)
        recs = [ex.record(ctx, np.array(z)) for z in pts]
        assert all(r is not None for r in recs)
        with a.transaction():
            ids[name] = a.add_branch(BranchRecord(pattern, ex.branch_name(recs), ctx.pmap.keys, why), recs)
    return ids
