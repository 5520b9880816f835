"""The literature's studies of docs/results/ regenerated on coarse grids:
each documented command run with fewer values, patterns and energies, and
its codimension-two points compared with the committed ``critical.json``
(the curves do not depend on the grid of atlases they are started from, so a
point the coarse run finds is the committed one to the continuation's
accuracy)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import load_script

from gaitatlas.continuation.codim2 import read_critical

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
BIN = Path(sys.executable).parent


def _points(recs, param):
    return [(r["kind"], r["params"][param], r["energy"]) for r in recs if r["kind"] != "limit"]


def test_pairs_j_study_on_a_coarse_grid(tmp_path):
    """J = inf and 2 only, pronking in place only, E <= 2, branch points only:
    the branch points of pronking in place followed in 1/J from the J = 2
    atlas meet the pitch mode's period doubling at the J of the committed
    study (and of docs/results/pairs-J, found from J = 1000 by another
    start: 3.977236581, 3.441235570 and 3.249689981) to 1e-6."""
    out = tmp_path / "s"
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "quadruped_pairs", "--param", "J", "--values", "inf,2",
                        "--pattern", "pronking", "--energy-max", "2", "--max-branches", "1", "--critical",
                        "--critical-kinds", "branch_point", "--workers", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    coarse = _points(read_critical(out / "critical.json"), "J")
    committed = _points(read_critical(RESULTS / "pairs-J" / "study" / "critical.json"), "J")
    found = [p for p in coarse if p[0] == "branch_point_period_doubling"]
    assert sorted(round(j, 4) for _, j, _ in found) == [3.2497, 3.4412, 3.9772]
    for kind, j, e in found:
        assert any(k == kind and abs(jj - j) < 1e-6 and abs(ee - e) < 1e-6 for k, jj, ee in committed), (kind, j, e)
    for want_j, want_e in ((3.977236581, 1.986960506), (3.441235570, 1.704192587), (3.249689981, 1.614433215)):
        assert any(abs(j - want_j) < 1e-6 and abs(e - want_e) < 1e-6 for _, j, e in found)


def test_pairs_j_bounding_study_on_a_coarse_grid(tmp_path):
    """Issue 14's J study with bounding (docs/results/pairs-J/study-j2-4: J = 2 and 4):
    J = 2 and 3.5 only, pronking (the one-flight bounds' pattern), E <= 1.72,
    10 branches, folds only. The closed branch of bounds with gathered and
    extended suspension at J = 2 turns at two folds (E 1.4826, 1.4855) that
    meet in a cusp as J grows: the cusp of issue 14's command run to its end
    (docs/results/pairs-J/study-full: nine values, both patterns, every kind;
    checked at J*(1 -+ 1e-3) by check_critical.py: two folds below, none
    above) is found again to 1e-6. (study-j2-4's cusp, 3.193555, was located
    with finite-difference monodromies and coordinate differences of the
    test function, 2e-5 lower in J: docs/results/pairs-J/README.md.)"""
    out = tmp_path / "s"
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "quadruped_pairs", "--param", "J", "--values", "2,3.5",
                        "--pattern", "pronking", "--energy-max", "1.72", "--max-branches", "10", "--critical",
                        "--critical-kinds", "fold", "--critical-points", "40", "--workers", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr
    coarse = [p for p in _points(read_critical(out / "critical.json"), "J") if p[0] == "cusp"]
    committed = [p for p in _points(read_critical(RESULTS / "pairs-J" / "study-full" / "critical.json"), "J")
                 if p[0] == "cusp"]
    assert len(coarse) == 1, coarse
    (_, j, e), = coarse
    assert j == pytest.approx(3.1936, abs=1e-4) and e == pytest.approx(1.4781, abs=1e-4)
    assert any(abs(jj - j) < 1e-6 and abs(ee - e) < 1e-6 for _, jj, ee in committed), (j, e, committed)


def test_zeta_swing_study_on_a_coarse_grid(tmp_path):
    """zeta = 0 and 0.1 only, running in place only, E <= 1.15: its
    pitchforks followed in zeta merge where the committed study says (the
    split-leg pair at zeta 0.004437, the one-oscillation pitchfork at
    0.0835) to 1e-6."""
    out = tmp_path / "s"
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "biped", "--param", "zeta_swing", "--values", "0,0.1",
                        "--pattern", "apex-alternating", "--energy-max", "1.15", "--max-branches", "1",
                        "--no-scheduled", "--critical", "--critical-kinds", "branch_point", "--workers", "1",
                        "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    coarse = [p for p in _points(read_critical(out / "critical.json"), "zeta_swing") if p[0] == "branch_points_merge"]
    committed = _points(read_critical(RESULTS / "zeta-swing" / "critical.json"), "zeta_swing")
    assert sorted(round(z, 3) for _, z, _ in coarse) == [0.004, 0.084]
    for kind, z, e in coarse:
        assert any(k == kind and abs(zz - z) < 1e-6 and abs(ee - e) < 1e-6 for k, zz, ee in committed), (kind, z, e)


def test_omega_swing_study_on_a_coarse_grid(tmp_path):
    """omega_swing = 3.5 and 4 only (the documented patterns and limits),
    folds only: walking's fold starts where the committed study's does
    (the same atlas at 3.5) and reaches omega = 4 on the committed curve."""
    import json

    import numpy as np

    out = tmp_path / "s"
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "biped", "--param", "omega_swing", "--values", "3.5,4",
                        "--pattern", "symmetric-single-stance", "--pattern", "symmetric-single-double-stance",
                        "--energy-max", "1.15", "--speed-max", "0.8", "--max-branches", "14", "--critical",
                        "--critical-kinds", "fold", "--workers", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    walking = lambda c: "walking" in (c["branch"] or "")  # noqa: E731
    (coarse,) = [c for c in json.loads((out / "critical-curves.json").read_text())["curves"] if walking(c)]
    (ref,) = [c for c in json.loads((RESULTS / "omega-swing" / "critical-curves.json").read_text())["curves"]
              if walking(c)]
    assert coarse["start"]["energy"] == pytest.approx(ref["start"]["energy"], abs=1e-9)
    p, e = np.array(ref["params"]), np.array(ref["energy"])
    i = np.argsort(p)
    for w, ee in zip(coarse["params"], coarse["energy"]):
        assert abs(np.interp(w, p[i], e[i]) - ee) < 2e-4, (w, ee)
    assert max(coarse["params"]) == pytest.approx(4.0, abs=1e-9)


def test_zeta_loop_vanishes_where_its_two_folds_meet():
    """The committed cusp of the two-oscillation running loop
    (docs/results/zeta-swing/loop-curve.json: zeta 0.0768528465, E 5.4925226),
    checked without the two-parameter continuation that found it: at fixed
    zeta 1e-4 and 1e-5 below it, one-parameter continuations in E find two
    folds that bracket the cusp's energy; their distance shrinks as the square
    root of the distance in zeta (a fold pair meeting), and the line through
    the two squared distances reaches 0 at the cusp's zeta to 1e-7; 1e-4
    above it there is no gait at the cusp's energy (Newton from the cusp's
    state fails)."""
    import json

    import numpy as np

    from gaitatlas.gaits import PoincareMap
    from gaitatlas.gaits.gait import find_periodic

    z = load_script("docs/results/zeta-swing/zeta_loop.py")
    loop = json.loads((RESULTS / "zeta-swing" / "loop-curve.json").read_text())
    (cusp,) = [r for r in loop["records"] if r["kind"] == "cusp" and r["energy"] > 2.0][:1]
    zc, ec = cusp["params"]["zeta_swing"], cusp["energy"]
    assert abs(zc - 0.0768528465) < 1e-9 and abs(ec - 5.4925226) < 1e-6
    widths = []
    for dz in (1e-4, 1e-5):
        pm = PoincareMap("biped", z.PATTERN, {"zeta_swing": zc - dz}, rtol=1e-12, atol=1e-12)
        g = find_periodic(pm, cusp["state"], fix="energy", tol=1e-10)
        assert g.converged, dz
        folds = z.folds_at(zc - dz, g.z, ec)
        assert len(folds) == 2 and folds[0] < ec < folds[1], (dz, folds)
        widths.append((zc - dz, folds[1] - folds[0]))
    (z1, w1), (z2, w2) = widths
    assert abs(w1 / w2 - np.sqrt(10.0)) < 0.02, widths
    z_meet = z1 + (z2 - z1) * w1 ** 2 / (w1 ** 2 - w2 ** 2)
    assert abs(z_meet - zc) < 1e-7, (z_meet, zc)
    pm = PoincareMap("biped", z.PATTERN, {"zeta_swing": zc + 1e-4}, rtol=1e-12, atol=1e-12)
    assert not find_periodic(pm, cusp["state"], fix="energy", tol=1e-10).converged


def test_pairs_gathered_bound_fold_ends_in_a_cusp():
    """Issue 14's J study to its end (docs/results/pairs-J/study-full): the fold
    of the bounds leaving forward pronking (E 2.5831 at J = 2, the extended
    backward / gathered forward bound) followed in (E, 1/J) turns in J at a
    cusp, J 0.719651, E 2.303347: a pair of folds born as J rises. Regenerated
    from another point of that fold curve (the committed record where it meets
    a period doubling, J 0.7294) by the study's own task with a coarse step:
    the same cusp to 1e-6. Checked without the two-parameter continuation
    (one-parameter runs in E, docs/results/pairs-J/check_critical.py): at
    J*(1 + 1e-3) two folds within 2e-3 of E*, at J*(1 - 1e-3) none."""
    from dataclasses import asdict

    from gaitatlas.studies.critical import Axis, CriticalOptions, follow_bifurcation

    check = load_script("docs/results/pairs-J/check_critical.py")
    recs = read_critical(RESULTS / "pairs-J" / "study-full" / "critical.json")
    (cusp,) = [r for r in recs if r["kind"] == "cusp" and 0.70 < r["params"]["J"] < 0.74
               and 2.28 < r["energy"] < 2.33]
    j, e = cusp["params"]["J"], cusp["energy"]
    assert j == pytest.approx(0.719651, abs=1e-6) and e == pytest.approx(2.303347, abs=1e-6)
    (start,) = [r for r in recs if r["kind"] == "fold_period_doubling" and r["pattern"] == "pronking"
                and j + 0.005 < r["params"]["J"] < j + 0.02 and abs(r["energy"] - e) < 0.03][:1]
    params = {"J": start["params"]["J"]}
    axis = Axis("J", True, (1 / 0.76, 1 / 0.70))
    out = follow_bifurcation("quadruped_pairs", params, "pronking", "fold", start["state"], None, asdict(axis),
                             [2.2, 2.5], CriticalOptions(kinds=("fold",), max_points=25, ds=0.04).as_dict())
    assert out["error"] is None, out["error"]
    found = [r for r in out["records"] if r["kind"] == "cusp"]
    assert len(found) == 1, out["records"]
    assert found[0]["params"]["J"] == pytest.approx(j, abs=1e-6) and found[0]["energy"] == pytest.approx(e, abs=1e-6)
    fixed = {"k_leg": 20.0, "omega_swing": 5 ** 0.5, "l_b": 0.5, "zeta_swing": 0.0}
    folds_above, _, stops = check.specials("quadruped_pairs", {**fixed, "J": j * (1 + 1e-3)}, "pronking",
                                           cusp["state"], e - 0.01, e + 0.01)
    assert len(folds_above) == 2 and all(abs(f - e) < 2e-3 for f in folds_above), folds_above
    folds_below, _, stops = check.specials("quadruped_pairs", {**fixed, "J": j * (1 - 1e-3)}, "pronking",
                                           cusp["state"], e - 0.01, e + 0.01)
    assert folds_below == [] and stops == ["limit reached", "limit reached"], (folds_below, stops)
