"""The atlas report page (gaitatlas.viz.report, ``gaitatlas report``).

The page's embedded data is checked against the atlas in Python; Playwright
then drives Debian's Chromium (``/usr/bin/chromium``; these tests are skipped
where it is absent, except in CI, ``GAITATLAS_REQUIRE_BROWSER=1``, where they
fail) over the page opened from a ``file://`` URL: a
click on a point of a known branch, the URL fragment, the panel's values
against the atlas, the animation advancing, the filters, and no network
request. Screenshots go to the tests' tmp output.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_bad_result, snapshot
from typer.testing import CliRunner

from gaitatlas.atlas import Atlas
from gaitatlas.models import get_model
from gaitatlas.viz.atlas import load_atlas, point_compression
from gaitatlas.viz.report import (
    MAX_REPORT_BYTES, REPORT_NAME, VIEW_ABOVE, anim_frames, grf_code, grf_values, report_data, shown_value,
    text_label, track_code, track_values, write_report,
)

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--no-first-run"]
HOP = "asymmetric-double-stance"
# one worker builds the module's atlas (make test: -n 2 --dist loadgroup)
pytestmark = pytest.mark.xdist_group("report_browser")
EVERY = 3

#: CI sets this (``.ci/run``): there a missing Chromium fails the browser tests
#: instead of skipping them
REQUIRE_BROWSER = os.environ.get("GAITATLAS_REQUIRE_BROWSER") == "1"
ABSENT = f"{CHROMIUM} is absent (apt-get install chromium); the report page is not driven in a browser"
browser_only = pytest.mark.skipif(not CHROMIUM.exists() and not REQUIRE_BROWSER, reason=ABSENT)


@pytest.fixture(scope="module")
def atlas_path(hopping_atlas_path):
    return hopping_atlas_path  # conftest: HOP up to E 2.0, at most 10 branches


@pytest.fixture(scope="module")
def atlas(atlas_path):
    with Atlas.open(atlas_path) as a:
        yield {"branches": a.branches(), "points": {b["id"]: a.points(b["id"]) for b in a.branches()},
               "bifurcations": a.bifurcations()}


@pytest.fixture(scope="module")
def report(atlas_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    res = write_report(atlas_path, out, every=EVERY)
    return res


def _payload(path: Path) -> dict:
    text = path.read_text("utf-8")
    m = re.search(r'<script type="application/json" id="atlas-data">(.*?)</script>', text, re.S)
    assert m, "no embedded data"
    return json.loads(m.group(1).replace("<\\/", "</"))


# --- the file ----------------------------------------------------------------

def test_report_is_one_self_contained_file(report):
    path = report["path"]
    assert path.name == REPORT_NAME
    assert sorted(p.name for p in path.parent.iterdir()) == [REPORT_NAME]  # no temp left
    text = path.read_text("utf-8")
    assert report["bytes"] == path.stat().st_size <= MAX_REPORT_BYTES
    # nothing is loaded from elsewhere: no external scripts, styles, images or frames
    assert not re.search(r'<(script|link|img|iframe)[^>]+(src|href)\s*=', text, re.I)
    assert "Plotly" in text and "{{" not in text.split("<script>", 1)[0]
    # the embedded data sits in a JSON script that the page's HTML parser cannot end early
    payload = _payload(path)
    assert payload["meta"]["points"] == report["points"]


def test_embedded_data_matches_the_atlas(report, atlas, atlas_path):
    d = _payload(report["path"])
    data = load_atlas(atlas_path)
    assert [b["id"] for b in d["branches"]] == [b["id"] for b in atlas["branches"]]
    classes = [c["name"] for c in d["classes"]]
    n_anim = 0
    for b in d["branches"]:
        pts = atlas["points"][b["id"]]
        assert b["n"] == len(pts)
        # each value to 10 significant digits where that changes no digit the page shows
        assert b["cols"]["speed"] == [shown_value(p["speed"]) for p in pts]
        assert b["cols"]["energy"] == [shown_value(p["energy"]) for p in pts]
        np.testing.assert_allclose(b["cols"]["energy"], [p["energy"] for p in pts], rtol=1e-9, atol=0)
        assert [classes[c] for c in b["cls"]] == [p["gait_class"] for p in pts]
        assert b["stable"] == [int(p["stable"]) for p in pts]
        for k in pts[0]["state"]:
            assert b["cols"][k] == [shown_value(p["state"][k]) for p in pts]
        # every point's GRF was regenerated: its stride mean is body weight
        for p, grf in zip(pts, b["grf"]):
            total = np.sum([grf_values(grf[leg], d["meta"]["grfSamples"]) for leg in grf], axis=0)
            t = np.linspace(0, 1, len(total))
            assert np.trapezoid(total, t) == pytest.approx(1.0, abs=0.02), (b["id"], p["idx"])
        # animation frames: every EVERY-th point, the last one and the bifurcations' points
        want = set(range(0, len(pts), EVERY)) | {len(pts) - 1}
        want |= {f["point"] for f in d["bifurcations"] if f["branch"] == b["id"]}
        assert set(b["anim"]) == want
        n_anim += len(b["anim"])
        for i in b["anim"][:3]:
            a = anim_frames(d["anims"][f"{b['id']}:{i}"], d["meta"]["frames"])
            st = pts[i]["state"]
            # the stride starts at the section: x = 0, right foot landing at y = cos(alpha_r)
            assert a["trunk"][0] == pytest.approx([0.0, np.cos(st["alpha_r"])], abs=2e-3)
            assert a["legs"]["r"]["s"][0] == "1"
            assert a["L"] == pytest.approx(pts[i]["stride_length"])
        i = len(pts) // 2
        assert b["comp"][i] == pytest.approx(point_compression(data, data.branch(b["id"]), pts[i]),
                                             abs=1e-4)
    assert n_anim == report["animated"] == d["meta"]["animated"]
    assert len(d["bifurcations"]) == len(atlas["bifurcations"])
    # legs, their colours, class colours and key labels come from the model's declaration
    model = get_model(data.model)
    assert d["legs"] == list(model.legs) == ["l", "r"]
    assert d["legColors"] == dict(model.leg_colors)
    assert {c["name"]: c["color"] for c in d["classes"]} == {
        c: model.gait_classes[c] for c in classes}
    assert d["keyLabels"]["alpha_l"] == {"label": "αₗ", "plain": "α_l"}
    assert d["keyLabels"]["alphad_r"] == {"label": "α̇ᵣ", "plain": "α̇_r"}
    assert set(d["keyLabels"]) == set(model.key_labels)


def _frame_points(a: dict) -> np.ndarray:
    """Every drawn point of every frame of a decoded animation (frames x m x 2)."""
    n = len(a["trunk"])
    parts = [a["trunk"].reshape(n, -1, 2)]
    for L in a["legs"].values():
        parts += [L["j"].reshape(n, 1, 2), L["f"].reshape(n, 1, 2)]
    parts += [v.reshape(n, -1, 2) for v in a["seg"].values()]
    return np.concatenate(parts, axis=1)


def test_every_animation_frame_is_inside_its_view(report):
    # the page draws a stride at one scale (report.py anim_view): every
    # frame's trunk, joints and feet lie inside [bottom, top] and within the
    # half width of the trunk's mean x, the camera's centre
    d = _payload(report["path"])
    tops = []
    for key, anim in d["anims"].items():
        a = anim_frames(anim, d["meta"]["frames"])
        bottom, top, half = a["view"]
        pts = _frame_points(a)
        cx = a["trunk"][:, 0::2].mean(axis=1)
        assert np.all((pts[..., 1] > bottom) & (pts[..., 1] < top)), key
        assert np.all(np.abs(pts[..., 0] - cx[:, None]) < half), key
        assert bottom < 0.0 < top
        tops.append((float(pts[..., 1].max()), top))
    # the atlas has hops whose apex is above the fixed view the page had
    # (1.57 l0 over the ground): there the view grew with the track
    high = [t for t in tops if t[0] > VIEW_ABOVE]
    assert high and all(top > apex for apex, top in high)


def test_grf_code_keeps_the_rounded_samples():
    """The embedded GRF (integers of 1e-3 M g, the unloaded ends left out)
    decodes to the samples rounded to 1e-3, zeros inside a stance included."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        v = np.where(rng.random(61) < 0.5, 0.0, rng.uniform(-0.5, 40.0, 61))
        code = grf_code(v)
        assert all(isinstance(q, int) for q in code)
        np.testing.assert_array_equal(grf_values(code, 61), np.round(v, 3))
    assert grf_code(np.zeros(61)) == [] and grf_values([], 5).tolist() == [0.0] * 5
    assert grf_code([0, 0, 1.2344, 0, 0.0004, 2.0, 0]) == [2, 1234, 0, 0, 2000]
    with pytest.raises(ValueError):
        grf_code([0.0, float("nan")])


def test_track_code_and_shown_values():
    """Animation tracks (first frame, then changes, in 1e-3 l0) decode to the
    tracks rounded to 1e-3; a value is embedded to 10 significant digits
    unless that changes a digit the page shows (then unrounded)."""
    rng = np.random.default_rng(4)
    for k in (2, 4):
        tr = np.cumsum(rng.normal(0, 0.05, (40, k)), axis=0) + 3.0
        np.testing.assert_array_equal(track_values(track_code(tr), 40), np.round(tr, 3))
    for x in rng.uniform(-1e3, 1e3, 2000).tolist() + rng.uniform(-1e-3, 1e-3, 500).tolist():
        r = shown_value(x)
        assert r == x or (r == float(f"{x:.10g}") and all(f"{r:.{nd}f}" == f"{x:.{nd}f}" for nd in (3, 4, 5)))
        assert abs(r - x) <= 1e-9 * abs(x)
    # 0.015624999999 shows 0.01562; to 10 digits it is 1/64 exactly, which toFixed(5) rounds up
    # (JavaScript: a tie away from zero) to 0.01563: kept unrounded
    assert shown_value(0.015624999999) == 0.015624999999
    assert shown_value(None) is None and math.isnan(shown_value(float("nan")))


def test_page_labels_from_latex():
    assert text_label(r"$\alpha_l$") == ("αₗ", "α_l")
    assert text_label(r"$\dot\varphi$") == ("φ̇", "φ̇")
    assert text_label(r"$\dot x$") == ("ẋ", "ẋ")
    # no Unicode subscript for every letter: then the underscore stays
    assert text_label(r"$\theta_{head}$") == ("θ_head", "θ_head")
    assert text_label(r"$x_{12}$") == ("x₁₂", "x_12")
    assert text_label("plain") == ("plain", "plain")


def test_report_data_rejects_bad_options(atlas_path):
    for kw in ({"every": 0}, {"frames": 2}, {"grf_samples": 3}):
        with pytest.raises(ValueError):
            report_data(atlas_path, **kw)


# --- the CLI -------------------------------------------------------------------

def _app():
    from gaitatlas.cli import app

    return app


def test_cli_report_prints_size(atlas_path, tmp_path):
    out = tmp_path / "rep"
    r = CliRunner().invoke(_app(), ["report", str(atlas_path), "--out", str(out), "-q"])
    assert r.exit_code == 0, r.output
    assert (out / REPORT_NAME).is_file()
    m = re.search(r"wrote .*atlas\.html \(([\d.]+) MB", r.output)
    assert m and float(m.group(1)) == pytest.approx((out / REPORT_NAME).stat().st_size / 1e6, abs=0.06)


@pytest.mark.parametrize("what", ["missing", "junk", "empty-db", "out-is-file", "every"])
def test_cli_report_bad_input(tmp_path, atlas_path, what):
    import sqlite3

    src, extra, out = atlas_path, [], tmp_path / "rep"
    if what == "missing":
        src = tmp_path / "nope.sqlite"
    elif what == "junk":
        src = tmp_path / "junk.sqlite"
        src.write_text("hello")
    elif what == "empty-db":
        src = tmp_path / "other.sqlite"
        sqlite3.connect(src).execute("CREATE TABLE t(a)").connection.close()
    elif what == "out-is-file":
        out = tmp_path / "file.txt"
        out.write_text("x")
    else:
        extra = ["--every", "0"]
    before = snapshot(tmp_path)
    r = CliRunner().invoke(_app(), ["report", str(src), "--out", str(out), "-q", *extra])
    assert_bad_result(r, before=before, root=tmp_path)


# --- in the browser --------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        if REQUIRE_BROWSER:
            pytest.fail(f"{ABSENT} (GAITATLAS_REQUIRE_BROWSER=1)")
        pytest.skip(ABSENT)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, report):
    ctx = browser.new_context(viewport={"width": 1400, "height": 1400})
    pg = ctx.new_page()
    pg.requests = []
    pg.errors = []
    pg.on("request", lambda r: pg.requests.append(r.url))
    pg.on("pageerror", lambda e: pg.errors.append(str(e)))
    yield pg
    ctx.close()


def _open(page, report, fragment: str = ""):
    url = report["path"].resolve().as_uri() + fragment
    page.goto(url)
    page.wait_for_selector("body[data-ready='1']", timeout=45_000)
    return url


def _panel(page) -> dict:
    return page.evaluate("""() => {
        const g = id => document.getElementById(id);
        return {branch: g('panel-body').dataset.branch, point: g('panel-body').dataset.point,
                hidden: g('panel-body').hidden, cls: g('m-class').textContent,
                speed: g('m-speed').dataset.value, speedText: g('m-speed').textContent,
                energy: g('m-energy').dataset.value, stable: g('m-stable').textContent,
                note: g('anim-note').textContent, shown: g('anim-note').dataset.shown,
                frame: Number(g('anim-frame').dataset.frame), error: g('panel-error').hidden ? '' : g('panel-error').textContent,
                bif: g('p-bif').textContent, hash: location.hash};
    }""")


ISOLATED_POINT_JS = """([plotIndex, bid, minPx]) => {
    // page coordinates of an isolated point of branch bid in a 2-D view:
    // no other drawn point or marker within minPx pixels
    const R = gaitatlasReport, plot = R.plots[plotIndex], gd = plot.div, fl = gd._fullLayout;
    const box = gd.getBoundingClientRect();
    const px = (x, y) => [box.left + fl._size.l + fl.xaxis.l2p(x), box.top + fl._size.t + fl.yaxis.l2p(y)];
    const all = [];
    gd.data.forEach(t => { if (t.meta && t.meta.kind !== 'selected' && t.visible !== false)
        t.x.forEach((x, k) => { if (x !== null) all.push({p: px(x, t.y[k]), cd: t.customdata[k], kind: t.meta.kind}); }); });
    const b = R.data.branches.find(b => b.id === bid);
    for (let i = 1; i < b.n - 1; i++) {
        const p = px(R.value(b, i, plot.keys[0]), R.value(b, i, plot.keys[1]));
        if (p[0] < box.left + fl._size.l + 5 || p[1] < box.top + fl._size.t + 5) continue;
        const near = all.filter(q => Math.hypot(q.p[0] - p[0], q.p[1] - p[1]) < minPx &&
            !(q.kind === 'branch' && q.cd[0] === bid && q.cd[1] === i));
        if (!near.length) return {idx: i, x: p[0], y: p[1]};
    }
    return null;
}"""


def _forward_branch(atlas, cls="hopping"):
    for b in atlas["branches"]:
        pts = atlas["points"][b["id"]]
        if all(p["gait_class"] == cls for p in pts) and np.median([p["speed"] for p in pts]) > 0:
            return b["id"]
    raise AssertionError(f"no forward {cls} branch in the test atlas")


@browser_only
def test_click_on_a_point_shows_its_gait(page, report, atlas, tmp_path):
    _open(page, report)
    assert _panel(page)["hidden"]
    bid = _forward_branch(atlas)
    hit = page.evaluate(ISOLATED_POINT_JS, [1, bid, 14])   # the speed-energy view
    assert hit, "no isolated point to click"
    page.mouse.move(hit["x"], hit["y"])
    page.mouse.click(hit["x"], hit["y"])
    page.wait_for_function(f"document.getElementById('panel-body').dataset.point === '{hit['idx']}'",
                           timeout=10_000)
    p = atlas["points"][bid][hit["idx"]]
    panel = _panel(page)
    assert (int(panel["branch"]), int(panel["point"])) == (bid, hit["idx"])
    assert float(panel["speed"]) == shown_value(p["speed"])
    assert panel["speedText"].startswith(f"{p['speed']:.5f}")
    assert float(panel["energy"]) == shown_value(p["energy"])
    assert panel["cls"] == p["gait_class"]
    assert panel["stable"] == ("stable" if p["stable"] else "unstable")
    assert panel["hash"] == f"#branch={bid}&point={hit['idx']}"
    # the multipliers and the footfall/GRF panel are drawn for this point
    n_mult = page.evaluate("document.querySelectorAll('#p-mult li').length")
    assert n_mult == len(p["multipliers"])
    n_grf = page.evaluate("document.getElementById('plot-grf').data.filter(t => t.name && t.name.startsWith('leg')).length")
    assert n_grf == 2
    page.screenshot(path=str(tmp_path / "report-click.png"), full_page=True)
    assert (tmp_path / "report-click.png").stat().st_size > 20_000
    assert not page.errors


@browser_only
def test_fragment_selects_and_follows_changes(page, report, atlas):
    bid = _forward_branch(atlas)
    idx = 4
    _open(page, report, f"#branch={bid}&point={idx}")
    panel = _panel(page)
    p = atlas["points"][bid][idx]
    assert (int(panel["branch"]), int(panel["point"])) == (bid, idx)
    assert float(panel["speed"]) == shown_value(p["speed"]) and panel["cls"] == p["gait_class"]
    # a changed fragment selects the new point (e.g. a shared link pasted)
    other = atlas["branches"][-1]["id"]
    page.evaluate(f"location.hash = '#branch={other}&point=0'")
    page.wait_for_function(f"document.getElementById('panel-body').dataset.branch === '{other}'")
    q = atlas["points"][other][0]
    panel = _panel(page)
    assert float(panel["speed"]) == shown_value(q["speed"]) and panel["cls"] == q["gait_class"]
    # a fragment naming no point says so
    page.evaluate("location.hash = '#branch=999&point=0'")
    page.wait_for_function("!document.getElementById('panel-error').hidden")
    assert "no branch 999" in _panel(page)["error"]
    assert not page.errors


@browser_only
def test_animation_advances_and_says_when_it_shows_a_neighbour(page, report, atlas, tmp_path):
    bid = _forward_branch(atlas)
    _open(page, report, f"#branch={bid}&point=3")          # 3 = EVERY: frames of its own
    first = _panel(page)
    assert "this point" in first["note"]
    x0 = page.evaluate("Number(document.getElementById('anim-frame').dataset.comX)")
    img0 = page.evaluate("document.getElementById('anim').toDataURL()")
    page.wait_for_timeout(700)
    later = _panel(page)
    assert later["frame"] > first["frame"] + 5
    x1 = page.evaluate("Number(document.getElementById('anim-frame').dataset.comX)")
    assert x1 != x0                                     # a forward gait moves on
    assert page.evaluate("document.getElementById('anim').toDataURL()") != img0
    page.locator("#panel").screenshot(path=str(tmp_path / "report-panel.png"))
    # a point without frames plays the nearest sampled one and the panel says so
    page.evaluate(f"location.hash = '#branch={bid}&point=4'")
    page.wait_for_function("document.getElementById('panel-body').dataset.point === '4'")
    panel = _panel(page)
    assert "No frames are stored for point 4" in panel["note"] and panel["shown"] == "3"
    # pause stops it
    page.click("#anim-play")
    f0 = _panel(page)["frame"]
    page.wait_for_timeout(300)
    assert _panel(page)["frame"] == f0


@browser_only
def test_the_animation_of_a_high_hop_shows_every_frame_whole(page, report):
    # the animation with the highest apex: each frame the page draws lies
    # inside the world rectangle it shows (dataset.view), the old fixed view
    # (VIEW_ABOVE over the ground) cut it
    d = _payload(report["path"])
    key = max(d["anims"], key=lambda k: d["anims"][k]["view"][1])
    a = anim_frames(d["anims"][key], d["meta"]["frames"])
    pts = _frame_points(a)
    assert pts[..., 1].max() > VIEW_ABOVE
    bid, idx = key.split(":")
    _open(page, report, f"#branch={bid}&point={idx}")
    n = len(a["trunk"])
    seen = set()
    for _ in range(12):
        page.wait_for_timeout(90)
        frame, view = page.evaluate("[Number(document.getElementById('anim-frame').dataset.frame),"
                                    " JSON.parse(document.getElementById('anim-frame').dataset.view)]")
        k, loop = frame % n, frame // n
        p = pts[k] + [loop * a["L"], 0.0]
        x0, x1, y0, y1 = view
        assert np.all((p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1)), (frame, view)
        seen.add(k)
    assert len(seen) > 5
    assert not page.errors


@browser_only
def test_filters_hide_classes_and_patterns(page, report, atlas):
    _open(page, report)
    vis = """(cls) => gaitatlasReport.plots.map(p => p.div.data
        .filter(t => t.meta && t.meta.kind === 'branch')
        .map(t => [t.meta.cls, t.meta.pattern, t.visible !== false]))"""
    before = page.evaluate(vis, None)
    assert all(v for plot in before for _, _, v in plot)
    page.click("input[data-cls='hopping']")
    after = page.evaluate(vis, None)
    for plot in after:
        assert plot and all(v == (c != "hopping") for c, _, v in plot)
    page.click(f"input[data-pattern='{HOP}']")
    after = page.evaluate(vis, None)
    assert all(not v for plot in after for _, _, v in plot)
    bifs = page.evaluate("""() => gaitatlasReport.plots.map(p => p.div.data
        .filter(t => t.meta && t.meta.kind === 'bifurcation').map(t => t.visible !== false))""")
    assert all(not v for plot in bifs for v in plot)


@browser_only
def test_bifurcation_click_and_3d_view_and_no_network(page, report, atlas, tmp_path):
    _open(page, report)
    # the 3-D view is a WebGL scene; in every view one trace per (class,
    # stability, pattern) holds the runs of all branches, null between two
    # runs, each point's [branch, index] in customdata: every stored point once
    assert page.evaluate("!!document.querySelector('#plot3d .gl-container canvas')")
    views = page.evaluate("""() => gaitatlasReport.plots.map(p => p.div.data.filter(t => t.meta.kind === 'branch')
        .map(t => ({key: [t.meta.cls, t.meta.stable, t.meta.pattern].join('|'), n: t.x.length,
                    cd: t.customdata.filter(c => c !== null),
                    gaps: t.x.map((x, k) => x === null ? k : -1).filter(k => k >= 0),
                    gapsCd: t.customdata.filter(c => c === null).length})))""")
    n_points = sum(len(v) for v in atlas["points"].values())
    for traces in views:
        keys = [t["key"] for t in traces]
        assert len(keys) == len(set(keys)) < len(atlas["branches"])   # grouped, not one per branch or run
        seen = {(c[0], c[1]) for t in traces for c in t["cd"]}
        assert seen == {(b, i) for b, pts in atlas["points"].items() for i in range(len(pts))}
        # a run shares its end point with the next run of its branch (the line goes on)
        assert n_points <= sum(len(t["cd"]) for t in traces) < 2 * n_points
        for t in traces:
            assert len(t["gaps"]) == t["gapsCd"] and 0 not in t["gaps"] and t["n"] - 1 not in t["gaps"]
            assert all(g2 - g1 > 1 for g1, g2 in zip(t["gaps"], t["gaps"][1:]))
    # click a bifurcation marker in the speed-energy view: the one farthest from
    # every other drawn point (plotly's hover prefers the larger marker anyway)
    hit = page.evaluate("""() => {
        const R = gaitatlasReport, gd = R.plots[1].div, fl = gd._fullLayout, box = gd.getBoundingClientRect();
        const px = (x, y) => [box.left + fl._size.l + fl.xaxis.l2p(x), box.top + fl._size.t + fl.yaxis.l2p(y)];
        const all = [];
        gd.data.forEach(t => { if (t.meta.kind !== 'selected')
            t.x.forEach((x, k) => { if (x !== null) all.push({p: px(x, t.y[k]), cd: t.customdata[k], kind: t.meta.kind}); }); });
        let best = null;
        all.filter(q => q.kind === 'bifurcation').forEach(q => {
            const d = Math.min(...all.filter(o => o !== q).map(o => Math.hypot(o.p[0] - q.p[0], o.p[1] - q.p[1])));
            if (!best || d > best.d) best = {d: d, x: q.p[0], y: q.p[1], id: q.cd[2]};
        });
        return best;
    }""")
    assert hit, "no bifurcation drawn"
    f = next(f for f in atlas["bifurcations"] if f["id"] == hit["id"])
    xy = [hit["x"], hit["y"]]
    page.mouse.move(*xy)
    page.mouse.click(*xy)
    page.wait_for_function("document.getElementById('p-bif').textContent.length > 0", timeout=10_000)
    panel = _panel(page)
    assert re.search(rf"bifurcation [A-Z]+{f['id']} ", panel["bif"]), panel["bif"]
    assert int(panel["branch"]) in f["branches"]
    page.screenshot(path=str(tmp_path / "report-bifurcation.png"), full_page=True)
    # only the file itself was requested (no CDN, no fonts)
    assert all(u.startswith(("file:", "data:", "blob:")) for u in page.requests), page.requests
    assert not page.errors


# --- the page's Content-Security-Policy, and an atlas with no branch (issue 18, item 4) ---

def test_the_page_declares_a_policy_that_forbids_the_network(report):
    from gaitatlas.viz.report import content_security_policy

    text = report["path"].read_text(encoding="utf-8")
    m = re.search(r'<meta http-equiv="Content-Security-Policy" content="([^"]+)">', text)
    assert m and text.index(m.group(0)) < text.index("<script")  # before any script
    csp = dict(d.strip().split(" ", 1) for d in m.group(1).replace("&#x27;", "'").split(";"))
    assert csp["default-src"] == "'none'" and csp["connect-src"] == "'none'"
    assert "unsafe-inline" not in csp["script-src"] and "unsafe-eval" not in csp["script-src"]
    assert csp["script-src"].count("'sha256-") == 2  # the page's own two scripts, nothing else
    assert all("http" not in v for v in csp.values())
    assert "'sha256-" in content_security_policy(["x"])


@browser_only
def test_under_its_policy_the_page_works_and_nothing_reaches_the_network(browser, report):
    pg = browser.new_page()
    errors, violations, requests = [], [], []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.on("console", lambda m: violations.append(m.text) if "Content Security Policy" in m.text else None)
    pg.on("requestfinished", lambda r: requests.append(r.url))  # a refused request never finishes
    pg.goto(report["path"].resolve().as_uri())
    pg.wait_for_selector("body[data-ready='1']", timeout=45_000)
    assert errors == [] and violations == []  # the page itself needs nothing the policy forbids
    # what a script on the page might try: all refused
    tried = pg.evaluate("""async () => {
        const out = {};
        try { await fetch('https://example.com/a'); out.fetch = 'sent'; } catch (e) { out.fetch = 'refused'; }
        out.img = await new Promise(r => { const i = new Image(); i.onload = () => r('loaded');
                                           i.onerror = () => r('refused'); i.src = 'https://example.com/b.png'; });
        const s = document.createElement('script'); s.textContent = 'window.__injected = 1';
        document.body.appendChild(s); out.script = window.__injected ? 'ran' : 'refused';
        return out;
    }""")
    assert tried == {"fetch": "refused", "img": "refused", "script": "refused"}, tried
    assert len(violations) >= 3
    assert all(u.startswith(("file:", "data:", "blob:")) for u in requests), requests
    pg.close()


def test_an_atlas_with_no_branch_gives_a_page(tmp_path):
    path = tmp_path / "empty.sqlite"
    Atlas.create(path, "hopper", "1", {}, {}).close()
    res = write_report(path, tmp_path / "rep")
    assert res["branches"] == 0 and res["points"] == 0 and res["path"].stat().st_size > 100_000
    r = CliRunner().invoke(_app(), ["report", str(path), "--out", str(tmp_path / "rep2"), "-q"])
    assert r.exit_code == 0, r.output


@browser_only
def test_an_atlas_with_no_branch_opens_without_errors(browser, tmp_path):
    path = tmp_path / "empty.sqlite"
    Atlas.create(path, "hopper", "1", {}, {}).close()
    html = write_report(path, tmp_path / "rep")["path"]
    pg = browser.new_page()
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(html.resolve().as_uri())
    pg.wait_for_selector("body[data-ready='1']", timeout=45_000)
    assert errors == []
    assert "0 branches" in pg.inner_text("#summary") or "no branch" in pg.inner_text("#summary").lower()
    pg.close()
