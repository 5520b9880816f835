"""kill -9 of an exploration at random moments, then ``--resume``: the same atlas
as an uninterrupted run (issue 18, item 2).

    python benchmarks/faults.py [--kills 20] [--seed 0] [--model hopper] [--energy-max 1.6] [--max-branches 6]

Runs the exploration once uninterrupted (its wall time T), then ``--kills``
times: starts it, sends SIGKILL after a uniform random time, and
runs ``--resume`` (or, where the kill came before the atlas file existed,
the exploration afresh, as a user would). The moment is drawn after the
atlas file appears (start-up and kernel loading come before), uniformly over
the time the uninterrupted run spent writing it. Each result is compared with the
uninterrupted one: every row of branches, points, bifurcations and
connections (ids included; floats rounded to 1e-9). Prints one line per kill
and ends with ``kills=<int> equal=<int> fresh=<int> different=<int>``.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = [sys.executable, "-m", "gaitatlas.cli"]


def _rounded(row):
    return tuple(round(v, 9) if isinstance(v, float) else v for v in row)


def fingerprint(path) -> dict:
    """Every stored row that makes the atlas (not the task queue's notes)."""
    c = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        out = {}
        for table, order in (("branches", "id"), ("points", "branch_id, idx"), ("bifurcations", "id"),
                             ("connections", "bifurcation_id, branch_id")):
            out[table] = [_rounded(r) for r in c.execute(f"SELECT * FROM {table} ORDER BY {order}")]
        out["status"] = c.execute("SELECT value FROM meta WHERE key='status'").fetchone()[0]
        return out
    finally:
        c.close()


def explore_args(model: str, energy_max: float, max_branches: int, out: Path) -> list[str]:
    return EXE + ["explore", model, "--out", str(out), "--energy-max", str(energy_max),
                  "--max-branches", str(max_branches), "-q"]


def run_killed(args: list[str], out: Path, after: float) -> str:
    """Start ``args``, SIGKILL it ``after`` seconds after ``out`` appears (if it still runs),
    then resume (or start afresh when no atlas exists yet); 'resumed',
    'fresh' or 'finished' (it ended before the kill: resumed all the same)."""
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while proc.poll() is None and not out.exists():  # start-up and kernel loading
        time.sleep(0.01)
    try:
        proc.wait(timeout=after)
        how = "finished"
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        how = "resumed"
    if not out.exists():
        how = "fresh"
        p = subprocess.run(args, capture_output=True, text=True, timeout=1800)
    else:
        p = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=1800)
    if p.returncode != 0:
        raise RuntimeError(f"{how} run failed ({p.returncode}): {p.stderr.strip()[-500:]}")
    return how


def kill_and_resume(n: int, seed: int = 0, model: str = "hopper", energy_max: float = 1.6,
                    max_branches: int = 6, workdir: Path | None = None, log=print) -> dict:
    rng = random.Random(seed)
    tmp = Path(workdir or tempfile.mkdtemp(prefix="gaitatlas-faults-"))
    ref = tmp / "ref.sqlite"
    t0 = time.perf_counter()
    proc = subprocess.Popen(explore_args(model, energy_max, max_branches, ref), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    t_file = None
    while proc.poll() is None:
        if t_file is None and ref.exists():
            t_file = time.perf_counter() - t0
        time.sleep(0.02)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"the uninterrupted run failed ({proc.returncode})")
    t_file = wall if t_file is None else t_file
    want = fingerprint(ref)
    counts = {"kills": 0, "equal": 0, "fresh": 0, "different": 0, "wall_s": wall, "file_s": t_file}
    for i in range(n):
        out = tmp / f"killed-{i}.sqlite"
        after = rng.uniform(0.0, wall - t_file)  # after the atlas file appeared: while it is written
        how = run_killed(explore_args(model, energy_max, max_branches, out), out, after)
        got = fingerprint(out)
        same = got == want
        counts["kills"] += 1
        counts["equal"] += same
        counts["fresh"] += how == "fresh"
        counts["different"] += not same
        log(f"kill {i + 1}/{n} after {after:.2f} s of {wall:.2f} s: {how}, "
            f"{'equal' if same else 'DIFFERENT'} ({len(got['branches'])} branches)")
    return counts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default="hopper")
    ap.add_argument("--energy-max", type=float, default=1.6)
    ap.add_argument("--max-branches", type=int, default=6)
    a = ap.parse_args(argv)
    c = kill_and_resume(a.kills, a.seed, a.model, a.energy_max, a.max_branches)
    print(f"kills={c['kills']} equal={c['equal']} fresh={c['fresh']} different={c['different']}")
    return 0 if c["different"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
