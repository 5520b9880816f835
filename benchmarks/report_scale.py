"""The report page for an atlas with no branch and with many (10⁴ by default):
its size and its load time in Chromium, opened from ``file://`` under its
Content-Security-Policy.

    python benchmarks/report_scale.py [--branches 10000] [--points 3] [--rounds 3]

The large atlas is synthetic: the branches of a small hopper exploration,
each cut to ``--points`` points, copied until there are ``--branches`` of them
(every point a real gait, so the page regenerates real strides). For each
atlas it prints the time to write the page, its size, and the median over
``--rounds`` page loads of the time until the page says it is ready
(``body[data-ready='1']``), with the number of page errors and of CSP
violations; the last line is
``branches=<int> bytes=<int> write_s=<float> load_s=<float> empty_load_s=<float> errors=<int>``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"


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
    from playwright.sync_api import sync_playwright

    times, errors, violations = [], 0, 0
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        for _ in range(rounds):
            pg = b.new_page()
            errs, csp = [], []
            pg.on("pageerror", lambda e: errs.append(str(e)))
            pg.on("console", lambda m: csp.append(m.text) if "Content Security Policy" in m.text else None)
            t0 = time.perf_counter()
            pg.goto(html.resolve().as_uri(), timeout=600_000)
            pg.wait_for_selector("body[data-ready='1']", timeout=600_000)
            times.append(time.perf_counter() - t0)
            errors += len(errs)
            violations += len(csp)
            pg.close()
        b.close()
    return statistics.median(times), errors, violations


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--branches", type=int, default=10_000)
    ap.add_argument("--points", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--every", type=int, default=1000, help="animate every k-th point (the report's --every)")
    a = ap.parse_args(argv)
    from gaitatlas.atlas import Atlas
    from gaitatlas.viz.report import write_report

    tmp = Path(tempfile.mkdtemp(prefix="gaitatlas-report-scale-"))
    empty = tmp / "empty.sqlite"
    Atlas.create(empty, "hopper", "1", {}, {}).close()
    rep0 = write_report(empty, tmp / "empty")
    load0, err0, csp0 = load_times(rep0["path"], a.rounds)
    print(f"no branch: {rep0['bytes']} bytes, load {load0:.2f} s (median of {a.rounds}), "
          f"{err0} page errors, {csp0} CSP violations")
    big = synthetic_atlas(tmp / "big.sqlite", a.branches, a.points)
    t0 = time.perf_counter()
    rep = write_report(big, tmp / "big", every=a.every)
    write_s = time.perf_counter() - t0
    load, err, csp = load_times(rep["path"], a.rounds)
    print(f"{rep['branches']} branches, {rep['points']} points ({rep['animated']} animated): "
          f"{rep['bytes']} bytes ({rep['bytes'] / 1e6:.1f} MB), written in {write_s:.1f} s, load {load:.2f} s "
          f"(median of {a.rounds}), {err} page errors, {csp} CSP violations")
    print(f"branches={rep['branches']} bytes={rep['bytes']} write_s={write_s:.2f} load_s={load:.2f} "
          f"empty_load_s={load0:.2f} errors={err + err0 + csp + csp0}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
