"""The two-parameter step of a study (``gaitatlas study ... --critical``,
studies/critical.py, docs/studies.md): the atlases' branch points followed
in (E, omega_swing) for the hopper, checked against the closed form of its
first branch point (the flight lasts half a swing period: E = 1 + pi^2 /
(8 omega^2)) and against the branch points the explorer found on its own in
the other atlases; the index's ``critical`` table is ``critical.json``; a
resume keeps the step's files or redoes them when an atlas changed or the
step was killed."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_bad_input, snapshot

import gaitatlas as ga
from gaitatlas.atlas.study_index import StudyIndex
from gaitatlas.continuation.codim2 import read_critical
from gaitatlas.studies.critical import CURVES_NAME

VALUES = (2.2, 2.5, 2.8)
BIN = Path(sys.executable).parent
EXPLORE = ["--pattern", "hop", "--energy-max", "1.4", "--max-branches", "3", "--no-scheduled"]
CRIT = ["--critical", "--critical-kinds", "branch_point"]


def _closed(omega):
    return 1 + math.pi ** 2 / (8 * np.asarray(omega) ** 2)


def _run(root, *extra):
    return subprocess.run([str(BIN / "gaitatlas"), "study", "hopper", "--param", "omega_swing", "--values",
                           ",".join(map(str, VALUES)), *EXPLORE, "--workers", "1", *CRIT, "--out", str(root),
                           *extra], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("crit") / "s"
    r = _run(root)
    assert r.returncode == 0, r.stderr
    assert "critical.json:" in r.stdout.splitlines()[-1]
    return root


def test_branch_point_curves_agree_with_the_closed_form_and_the_other_atlases(study):
    curves = json.loads((study / CURVES_NAME).read_text())["curves"]
    assert curves and all(c["kind"] == "branch_point" for c in curves)
    # the first branch point: one curve (from the first atlas; the others' points lie on it)
    first = [c for c in curves if abs(c["energy"][0] - _closed(c["params"][0])) < 1e-5]
    assert len(first) == 1 and first[0]["start"]["atlas"] == 0
    w, E = np.array(first[0]["params"]), np.array(first[0]["energy"])
    assert w.min() == pytest.approx(2.2, abs=1e-9) and w.max() == pytest.approx(2.8, abs=1e-9)
    assert np.max(np.abs(E - _closed(w))) < 1e-6
    # every branch point of every atlas (the explorer's own one-parameter location) is on
    # the closed form, or starts a curve, or is where a curve from another atlas ends, to 1e-6
    ends = [(c["params"][i], c["energy"][i]) for c in curves for i in (0, -1)]
    n_ends = 0
    with ga.open_study(study) as st:
        for e in st.entries():
            with st.open_atlas(e) as a:
                for b in a.bifurcations():
                    if b["kind"] != "branch_point":
                        continue
                    w0, e0 = e.params["omega_swing"], b["energy"]
                    if abs(e0 - _closed(w0)) < 1e-6:
                        continue
                    if any(c["start"]["atlas"] == e.id and abs(c["start"]["energy"] - e0) < 1e-12 for c in curves):
                        continue
                    gap = min(abs(we - w0) + abs(ee - e0) for we, ee in ends)
                    assert gap < 1e-6, (w0, e0, gap)
                    n_ends += 1
    assert n_ends >= 1   # (2.8: the second branch point, the end of the curve from 2.5)


def test_the_index_holds_critical_json_and_study_json_names_it(study):
    recs = read_critical(study / "critical.json")
    assert recs and {"params", "kind", "energy", "state"} <= set(recs[0])
    assert all(set(r["params"]) == {"omega_swing"} for r in recs)
    ends = [r for r in recs if r["kind"] == "limit"]
    for r in ends:   # a curve ends at the parameter's range or at the energy limit (--energy-max)
        assert (round(r["params"]["omega_swing"], 6) in (2.2, 2.8)
                or r["energy"] == pytest.approx(1.4, abs=1e-9)), r
    for r in ends:
        if abs(r["energy"] - _closed(r["params"]["omega_swing"])) < 1e-5:
            assert r["state"]["xd"] == pytest.approx(0, abs=1e-9)   # hopping in place
    with ga.open_study(study) as st:
        rows = st.critical()
        meta = st.meta()["critical"]
    assert [(r["kind"], r["energy"]) for r in rows] == [(r["kind"], r["energy"]) for r in recs]
    assert meta["status"] == "complete" and meta["records"] == len(recs)
    assert json.loads((study / "study.json").read_text())["critical"] == "critical.json"


def test_resume_keeps_the_step_or_redoes_it(study, tmp_path):
    import shutil

    root = tmp_path / "s"
    shutil.copytree(study, root)
    before = (root / "critical.json").read_bytes()
    mtime = (root / "critical.json").stat().st_mtime_ns
    r = _run(root, "--resume")
    assert r.returncode == 0, r.stderr
    assert (root / "critical.json").stat().st_mtime_ns == mtime     # nothing to do: kept, not rewritten
    # killed in the step: the meta key says running; a resume redoes it (the same records)
    with StudyIndex.open(root / "study.sqlite", writable=True) as ix:
        ix.set_critical_meta({"status": "running", "options": {}})
    r = _run(root, "--resume")
    assert r.returncode == 0, r.stderr
    assert (root / "critical.json").stat().st_mtime_ns != mtime
    assert _energies(root / "critical.json") == pytest.approx(_energies_bytes(before), abs=1e-9)
    # an atlas redone: the old results are removed at once, then computed again
    (root / "atlases" / "atlas-0002.sqlite").unlink()
    r = _run(root, "--resume")
    assert r.returncode == 0, r.stderr
    assert _energies(root / "critical.json") == pytest.approx(_energies_bytes(before), abs=1e-9)
    # without --critical a resume with an atlas redone leaves no stale step behind
    (root / "atlases" / "atlas-0001.sqlite").unlink()
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "hopper", "--param", "omega_swing", "--values",
                        ",".join(map(str, VALUES)), *EXPLORE, "--workers", "1", "--out", str(root), "--resume"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert not (root / "critical.json").exists() and not (root / CURVES_NAME).exists()
    with ga.open_study(root) as st:
        assert st.critical() == [] and "critical" not in st.meta()


def _energies(path):
    return _energies_bytes(Path(path).read_bytes())


def _energies_bytes(b):
    return sorted(round(r["energy"], 9) for r in json.loads(b))


@pytest.mark.parametrize("extra, message", [
    (["--param2", "k_leg", "--values2", "20,21"], "has no two-parameter step"),
    (["--critical-energy", "2:1"], "energy_range"),
    (["--critical-kinds", "cusp"], "critical kinds"),
])
def test_bad_critical_options_are_one_line_exit_2(tmp_path, extra, message):
    before = snapshot(tmp_path)
    r = _run(tmp_path / "s", *extra)
    assert_bad_input(r.returncode, r.stderr, message, before=before, root=tmp_path)


def test_one_value_is_refused(tmp_path):
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "hopper", "--param", "omega_swing", "--values", "2.2",
                        *EXPLORE, *CRIT, "--out", str(tmp_path / "s")], capture_output=True, text=True, timeout=120)
    assert_bad_input(r.returncode, r.stderr, "at least two values", before={}, root=tmp_path)


CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--no-first-run"]


def test_the_two_parameter_figure_names_its_curves(study, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from gaitatlas.viz.study import study_figure

    fig = study_figure(study)
    lines = [a for a in fig.axes[0].get_lines() if (a.get_gid() or "").startswith("curve_")]
    curves = json.loads((study / CURVES_NAME).read_text())["curves"]
    assert len(lines) == len(curves)
    assert all(ln.get_label().startswith("branch point on hopping in place") for ln in lines[:1])
    r = subprocess.run([str(BIN / "gaitatlas"), "show", "study", str(study), "--out", str(tmp_path / "d.png")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and (tmp_path / "d.png").stat().st_size > 10_000, r.stderr


@pytest.mark.skipif(not CHROMIUM.exists(), reason=f"{CHROMIUM} is absent")
def test_the_study_page_slides_through_the_atlases(study, tmp_path):
    from playwright.sync_api import sync_playwright

    out = tmp_path / "page"
    r = subprocess.run([str(BIN / "gaitatlas"), "report", str(study), "--out", str(out), "--every", "8",
                        "--frames", "8"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "3 atlases, with the two-parameter diagram" in r.stdout
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        pg = b.new_page()
        urls, errors = [], []
        pg.on("request", lambda q: urls.append(q.url))
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto((out / "study.html").resolve().as_uri() + "#atlas=1")
        get = "() => [document.getElementById('atlas-frame').getAttribute('src'), " \
              "document.getElementById('atlas-label').textContent, document.getElementById('atlas-slider').value]"
        src, label, value = pg.evaluate(get)
        assert src == "atlases/atlas-0001/atlas.html" and label.startswith("omega_swing = 2.5") and value == "1"
        pg.fill("#atlas-slider", "2")   # (sets the value and fires input)
        src, label, value = pg.evaluate(get)
        assert src == "atlases/atlas-0002/atlas.html" and label.startswith("omega_swing = 2.8")
        assert pg.evaluate("() => location.hash") == "#atlas=2"
        pg.wait_for_timeout(500)
        frame = pg.frame_locator("#atlas-frame")
        assert frame.locator("body").count() == 1
        b.close()
    assert not errors, errors
    assert all(u.startswith("file://") or u.startswith("data:") for u in urls), urls


def test_two_workers_follow_curves_of_one_kind_together_with_the_one_worker_result(study, tmp_path):
    """With two workers a wave holds two branch points of one kind at once
    (studies/critical.py ``width``); a curve whose start lies on one taken
    before it is dropped, so the curves and critical.json are the
    one-worker study's."""
    root = tmp_path / "s2"
    r = subprocess.run([str(BIN / "gaitatlas"), "study", "hopper", "--param", "omega_swing", "--values",
                        ",".join(map(str, VALUES)), *EXPLORE, "--workers", "2", *CRIT, "--out", str(root)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    one = json.loads((study / CURVES_NAME).read_text())["curves"]
    two = json.loads((root / CURVES_NAME).read_text())["curves"]
    assert [(c["start"]["atlas"], c["start"]["bifurcation"]) for c in two] == \
        [(c["start"]["atlas"], c["start"]["bifurcation"]) for c in one]
    for a, b in zip(one, two):
        assert np.allclose(a["params"], b["params"], rtol=0, atol=1e-12)
        assert np.allclose(a["energy"], b["energy"], rtol=0, atol=1e-12)
    ra, rb = read_critical(study / "critical.json"), read_critical(root / "critical.json")
    assert [(x["kind"], round(x["energy"], 9)) for x in ra] == [(x["kind"], round(x["energy"], 9)) for x in rb]
