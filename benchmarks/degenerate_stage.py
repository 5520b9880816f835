"""CPU time and points of the degenerate-point stage alone (docs/models.md M37, M40).

Builds the reduced biped atlas of tests/test_degenerate.py (``-p
symmetric-double-stance --energy-max 4 --speed-max 4``: the degenerate points
at E 1.24674 and 3.22066) in a child process per run and times the stage by
itself (the process's CPU time across ``degenerate_stage``: it runs after the
timed stage, in the explorer's own process), with the branches and points it
added. With ``--baseline REV`` (default ``main``) the same run for that
revision of the package (benchmarks/_baseline.py), the two alternated, and
the ratio of the medians. The last line reads
``stage_cpu=<s> baseline_cpu=<s> ratio=<float> points=<n> baseline_points=<n>``.

Measured (session 18, load 14–18, nice 19; M40 against main 8b6751f): stage_cpu=10.32
baseline_cpu=22.22 ratio=0.464 points=2260 baseline_points=3138 (docs/models.md
§2 Decision 27).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from statistics import median

sys.path.insert(0, str(Path(__file__).resolve().parent))

CHILD = r"""
import json, sys, time
import gaitatlas.explorer.degenerate as dg
from gaitatlas.explorer import ExploreOptions, explore
orig, out = dg.degenerate_stage, {}
def timed(ex):
    before = {b.id for b in ex.atlas.branch_records()}
    c0 = time.process_time()
    orig(ex)
    out["cpu"] = time.process_time() - c0
    new = [b for b in ex.atlas.branch_records() if b.id not in before]
    out["branches"], out["points"] = len(new), sum(len(ex.atlas.points(b.id)) for b in new)
dg.degenerate_stage = timed
explore(sys.argv[1], "biped", options=ExploreOptions(patterns=("symmetric-double-stance",), energy_max=4.0,
                                                      speed_max=4.0)).close()
print(json.dumps(out))
"""


def _run(env) -> dict:
    with tempfile.TemporaryDirectory() as d:
        p = subprocess.run([sys.executable, "-c", CHILD, str(Path(d) / "a.sqlite")], env=env,
                           capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(p.stderr[-2000:])
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", metavar="REV", default="main")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)
    from _baseline import baseline_env

    here = dict(os.environ)
    base, sha = baseline_env(args.baseline)
    ours, theirs = [], []
    for k in range(args.repeats):
        for env, acc, what in ((here, ours, "this tree"), (base, theirs, f"baseline {sha}")):
            r = _run(env)
            acc.append(r)
            print(f"run {k + 1} {what}: stage CPU {r['cpu']:.2f} s, {r['branches']} branches, {r['points']} points",
                  flush=True)
    c, cb = median(r["cpu"] for r in ours), median(r["cpu"] for r in theirs)
    print(f"stage_cpu={c:.2f} baseline_cpu={cb:.2f} ratio={c / cb:.3f} points={ours[0]['points']} "
          f"baseline_points={theirs[0]['points']}")


if __name__ == "__main__":
    main()
