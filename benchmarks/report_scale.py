"""The report page for atlases with no branch and with many (100 and 10⁴ by
default): its size and its load time in Chromium, opened from ``file://``
under its Content-Security-Policy.

    python benchmarks/report_scale.py [--branches 100 10000] [--points 3] [--rounds 3]
                                      [--before OLD_REPORT_JS] [--before-rounds 1] [--memo]

The large atlases are synthetic: the branches of a small hopper exploration,
each cut to ``--points`` points, copied until there are ``--branches`` of
them (every point a real gait, so the page regenerates real strides). For
each atlas it prints the time to write the page, its size, and the median
over ``--rounds`` page loads of the time until the page says it is ready
(``body[data-ready='1']``) and the load event, with the number of page
errors and of CSP violations, and the page's own clock (when its script
began to draw, when it was ready).

``--before FILE`` also renders the same payload with the page logic of an
earlier version (its ``report.js``, e.g. ``git show
2765dc7:src/gaitatlas/viz/report_assets/report.js > old.js``) and loads it
``--before-rounds`` times in the same run: before and after on one machine
under one load. ``--memo`` regenerates each distinct stored point once (the
synthetic atlas repeats a few dozen): the page is the same, the write time
then is not the real one (session 7: about 24 min for 10⁴ branches).

The last line is ``branches=<int> bytes=<int> write_s=<float> load_s=<float>
empty_load_s=<float> errors=<int>`` (the largest atlas; with ``--before``
also ``before_load_s=<float>``).
"""

from __future__ import annotations

import argparse
import functools
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--no-first-run"]


def synthetic_atlas(path: Path, n_branches: int, n_points: int) -> Path:
    from gaitatlas.atlas import Atlas, PointRecord
    from gaitatlas.atlas.store import BranchRecord
    from gaitatlas.explorer import ExploreOptions, explore

    small = path.with_name("small.sqlite")
    if not small.exists():
        explore(small, "hopper", options=ExploreOptions(patterns=("hop",), energy_max=1.6, max_branches=6)).close()
    with Atlas.open(small) as a:
        meta = a.meta()
        src = [(b, a.points(b["id"])[:n_points]) for b in a.branches()]
    out = Atlas.create(path, meta["model"], meta["model_version"], meta["params"], meta["options"])
    with out.transaction():
        for i in range(n_branches):
            b, pts = src[i % len(src)]
            recs = [PointRecord(p["state"], p["energy"], p["speed"], p["stride_time"], p["stride_length"],
                                p["residual"], p["multipliers"], p["stable"], p["footfalls"], p["gait_class"],
                                p["swing_oscillations"], p["humps"], "") for p in pts]
            out.add_branch(BranchRecord(b["pattern"], f"{b['name']} #{i}", list(pts[0]["state"]), "copy"), recs)
        out.set_meta("status", "complete")
    out.close()
    return path


def load_times(html: Path, rounds: int) -> tuple[float, int, int]:
    """(median wall time from navigation to the load event and the page's
    ``data-ready``, page errors, CSP violations); also prints the median of
    the page's own clock: when its script began drawing, and was ready."""
    from playwright.sync_api import sync_playwright

    times, errors, violations, own = [], 0, 0, []
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for _ in range(rounds):
            pg = b.new_page()
            errs, csp = [], []
            pg.on("pageerror", lambda e: errs.append(str(e)))
            pg.on("console", lambda m: csp.append(m.text) if "Content Security Policy" in m.text else None)
            t0 = time.perf_counter()
            pg.goto(html.resolve().as_uri(), timeout=900_000)
            pg.wait_for_selector("body[data-ready='1']", timeout=900_000)
            times.append(time.perf_counter() - t0)
            own.append(pg.evaluate("(() => { const t = (window.gaitatlasReport || {}).times || {};"
                                   " return [t.t0 || null, t.ready || null]; })()"))
            errors += len(errs)
            violations += len(csp)
            pg.close()
        b.close()
    if own and all(a is not None and r is not None for a, r in own):
        print(f"   (the page's own clock, median: drawing began {statistics.median(a for a, _ in own) / 1e3:.2f} s "
              f"and it was ready {statistics.median(r for _, r in own) / 1e3:.2f} s after navigation)", flush=True)
    return statistics.median(times), errors, violations


def memoise_strides():
    """Regenerate each distinct stored point once (its stride does not
    depend on the branch it was copied into)."""
    from gaitatlas.viz import report

    orig = report._point_record

    @functools.lru_cache(maxsize=None)
    def cached(pattern, state, T, frames, grf_samples):
        return orig(cached.data, {"pattern": pattern}, cached.point, cached.pmaps, grf_samples=grf_samples,
                    frames=frames, legs_all=cached.legs_all)

    def record(data, b, p, pmaps, *, grf_samples, frames, legs_all):
        cached.data, cached.point, cached.pmaps, cached.legs_all = data, p, pmaps, legs_all
        key = (b["pattern"], json.dumps(p["state"], sort_keys=True), float(p["stride_time"]), frames, grf_samples)
        return cached(*key)

    report._point_record = record


def render_with(payload: dict, app_js: str | None) -> str:
    """The page of ``payload``; with ``app_js`` the page logic of another version."""
    from gaitatlas.viz import report

    if app_js is None:
        return report.render_report(payload)
    orig = report._asset
    report._asset = lambda name: app_js if name == "report.js" else orig(name)
    try:
        return report.render_report(payload)
    finally:
        report._asset = orig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--branches", type=int, nargs="+", default=[100, 10_000])
    ap.add_argument("--points", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--every", type=int, default=1000, help="animate every k-th point (the report's --every)")
    ap.add_argument("--before", type=Path, default=None, help="report.js of an earlier version, loaded too")
    ap.add_argument("--before-rounds", type=int, default=1)
    ap.add_argument("--memo", action="store_true", help="regenerate each distinct stored point once")
    a = ap.parse_args(argv)
    from gaitatlas.atlas import Atlas
    from gaitatlas.viz.report import report_data, write_report

    if a.memo:
        memoise_strides()
    before_js = a.before.read_text("utf-8") if a.before else None
    tmp = Path(tempfile.mkdtemp(prefix="gaitatlas-report-scale-"))
    empty = tmp / "empty.sqlite"
    Atlas.create(empty, "hopper", "1", {}, {}).close()
    rep0 = write_report(empty, tmp / "empty")
    load0, err0, csp0 = load_times(rep0["path"], a.rounds)
    print(f"no branch: {rep0['bytes']} bytes, load {load0:.2f} s (median of {a.rounds}), "
          f"{err0} page errors, {csp0} CSP violations", flush=True)
    errors = err0 + csp0
    last = None
    for n in a.branches:
        big = synthetic_atlas(tmp / f"big{n}.sqlite", n, a.points)
        t0 = time.perf_counter()
        payload = report_data(big, every=a.every)
        html = render_with(payload, None)
        write_s = time.perf_counter() - t0
        page = tmp / f"big{n}" / "atlas.html"
        page.parent.mkdir()
        page.write_text(html, encoding="utf-8")
        size = page.stat().st_size
        m = payload["meta"]
        load, err, csp = load_times(page, a.rounds)
        errors += err + csp
        print(f"{len(payload['branches'])} branches, {m['points']} points ({m['animated']} animated): "
              f"{size} bytes ({size / 1e6:.1f} MB), written in {write_s:.1f} s{' (memoised strides)' if a.memo else ''}, "
              f"load {load:.2f} s (median of {a.rounds}), {err} page errors, {csp} CSP violations", flush=True)
        last = f"branches={len(payload['branches'])} bytes={size} write_s={write_s:.2f} load_s={load:.2f}"
        if before_js is not None:
            old = tmp / f"big{n}-before" / "atlas.html"
            old.parent.mkdir()
            old.write_text(render_with(payload, before_js), encoding="utf-8")
            bload, berr, bcsp = load_times(old, a.before_rounds)
            errors += berr + bcsp
            print(f"   the same payload with {a.before}: {old.stat().st_size} bytes, load {bload:.2f} s "
                  f"(median of {a.before_rounds}), {berr} page errors, {bcsp} CSP violations; "
                  f"after / before = {load / bload:.3f}", flush=True)
            last += f" before_load_s={bload:.2f}"
    print(f"{last} empty_load_s={load0:.2f} errors={errors}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
