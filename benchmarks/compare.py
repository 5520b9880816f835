"""Benchmarks of two versions measured in the same run: before and after a change.

    python benchmarks/compare.py REV [--rounds 3] [--only poincare_map atlas fit]

checks out ``REV`` (any git revision) into a temporary worktree, and for each
benchmark script runs that version's own script and this tree's one in turn,
``--rounds`` times each (after one warm-up run of each, so numba's on-disk
caches are filled and compilation is not timed), every run in a fresh
process with its own kernel caches. It parses each script's last line
(``key=value ...``), prints the median of every number for both versions and
the ratio after/before, and ends with one line per benchmark
``<name>: <key> before=<median> after=<median> ratio=<after/before>``.
Alternating the versions spreads any drift of the machine's load over both.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: benchmark script -> the figure its last line reports (lower is better)
FIGURES = {"poincare_map": "median_us", "atlas": "wall_s", "fit": "fit_s"}


def last_line_numbers(text: str) -> dict[str, float]:
    line = [ln for ln in text.strip().splitlines() if "=" in ln][-1]
    out = {}
    for part in line.split():
        k, _, v = part.partition("=")
        try:
            out[k] = float(v)
        except ValueError:
            pass
    return out


def run_script(tree: Path, cache: Path, name: str) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CACHE_DIR=str(cache / "numba"),
               GAITATLAS_CACHE=str(cache / "gaitatlas"))
    p = subprocess.run([sys.executable, str(tree / "benchmarks" / f"{name}.py")], cwd=tree, env=env,
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"error: {tree.name}/benchmarks/{name}.py failed: {p.stderr.strip()[-500:]}")
    return last_line_numbers(p.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rev", help="the git revision to compare with (before)")
    ap.add_argument("--rounds", type=int, default=3, help="timed runs of each version (>= 1)")
    ap.add_argument("--only", nargs="+", choices=sorted(FIGURES), default=list(FIGURES))
    args = ap.parse_args()
    if args.rounds < 1:
        raise SystemExit("error: --rounds must be >= 1")
    with tempfile.TemporaryDirectory(prefix="gaitatlas-compare-") as tmp:
        before = Path(tmp) / "before"
        p = subprocess.run(["git", "worktree", "add", "--detach", str(before), args.rev], cwd=ROOT,
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise SystemExit(f"error: cannot check out {args.rev}: {p.stderr.strip()}")
        try:
            trees = {"before": before, "after": ROOT}
            caches = {k: Path(tmp) / f"cache-{k}" for k in trees}
            summary = []
            for name in args.only:
                runs: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
                for k in trees:                                  # warm-up: compile, fill caches
                    run_script(trees[k], caches[k], name)
                for _ in range(args.rounds):
                    for k in trees:
                        runs[k].append(run_script(trees[k], caches[k], name))
                keys = sorted(set(runs["before"][0]) & set(runs["after"][0]))
                print(f"{name} ({args.rounds} rounds, medians):")
                for key in keys:
                    b = statistics.median(r[key] for r in runs["before"])
                    a = statistics.median(r[key] for r in runs["after"])
                    ratio = a / b if b else float("nan")
                    print(f"  {key:16s} before {b:12.4g}  after {a:12.4g}  after/before {ratio:.3f}")
                fig = FIGURES[name]
                if fig in keys:
                    b = statistics.median(r[fig] for r in runs["before"])
                    a = statistics.median(r[fig] for r in runs["after"])
                    summary.append(f"{name}: {fig} before={b:.4g} after={a:.4g} ratio={a / b:.3f}")
            for line in summary:
                print(line)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(before)], cwd=ROOT,
                           capture_output=True)


if __name__ == "__main__":
    main()
