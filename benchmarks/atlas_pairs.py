"""Wall time of ``gaitatlas explore quadruped_pairs --param J=inf`` (issue 14's
target: 60 s on this machine), defaults otherwise.

Each repeat runs the command in a subprocess (warm kernel cache: a first,
untimed ``--max-branches 1`` run fills it) and prints its wall time, its CPU
time (user + system of the command and its workers, from
``getrusage(RUSAGE_CHILDREN)``: on a shared machine the wall time also
counts the other jobs) and the atlas's branches, points and bifurcations;
then the medians and their ratio to the 60 s target. ``--chord`` also
runs ``--corrector chord``, alternating with the default (``newton``), and
prints the ratios. ``--param`` replaces J=inf
(e.g. ``--param J=2``), ``--workers`` sets ``$GAITATLAS_WORKERS`` (default:
the command's own default, all cores), ``--baseline REV`` also runs git
revision REV of the package (exported once to ``.cache/baseline/``, its own
kernel caches; alternating with this tree) and prints the ratios this/baseline,
``--profile`` runs one exploration
in this process under cProfile instead and prints where the time goes.

Measured (session 8, 2-core machine shared by five jobs, load 6–9):
``benchmarks/atlas_pairs.py`` (two workers): 70 branches, 3879 points, wall
626 s, CPU 165 s (ratio 10.4 to the target; the CPU time alone is 2.8 times
it). ``--profile`` (one worker, cold cache; cProfile counts wall time, so on
this machine about four times the CPU time): 715 s exploring after 209 s
compiling, 685 s of it following branches: 52 421 finite-difference
Jacobians of the map (12 maps each, 375 s in the compiled kernel: about 13
per stored point, from the corrector's full Newton iterations — 8 793
corrections, 44 551 Jacobians — and the bifurcation tests) and 107 701
single maps (294 s). Four branches hold 947 of the points: two split
bounding-in-place branches ending at the 250-point budget (E 1.094–1.230)
and two bounds with two suspensions (235 and 212 points). The in-place
scans and seeding take 24 s.

Measured (session 9, same machine, load 8–19; each a separate
``/usr/bin/time gaitatlas explore quadruped_pairs --param J=inf``, two
workers; CPU = user + system):

- session-8 code: 70 branches, 3879 points, 122 bifurcations; CPU 220 s
  (wall 412 s).
- the monodromies of a branch's points kept for their records
  (``GaitFamily``) and the chord corrector: the same 70 branches (names and
  stop reasons), 3839 points, the 122 bifurcations matched (branch points,
  period doublings, folds to ≤ 5e-8 in state and energy); CPU 159 s (0.73).
- and the step control (a correction needing more than 80 % of its Newton
  iterations shrinks the next step; the stall rule at 1e-3 ds_max, was 1e-4):
  70 branches, 2858 points, 122 bifurcations of the same kinds; CPU 118 s
  (0.54). Why the split bounding-in-place branches spent 250 points over
  ΔE 0.14: after E 1.226 they creep towards a front foot's graze, where the
  map's derivative grows without bound (σ_max(J − I) ≈ 1e4) and Newton needs
  12–15 iterations at every step of 2e-5: 190 points for ΔE 0.003. Eight
  branches crept so (the two bounds with two suspensions, four pronking
  branches); they now end as "stalled" 0.0004–0.01 lower in energy (in
  place: E 1.2255 instead of the budget's 1.2295) with 54–156 points instead
  of 150–250. The branch points, period doublings and folds match to ≤
  2e-8; the nonsmooth candidates at the kinks near E 1.949 move by up to 2e-3;
  one of the four pronking branches from E 1.6896 is named "bounding with
  gathered suspension" (it ends at E 2.2035 by a fall instead of stalling at
  2.2159) and a period doubling on it lies at E 1.6908 instead of 1.7009.
- the same with ``--corrector newton`` (the default since: it keeps the
  content exactly): 70 branches with the same names, 3117 points, all 122
  bifurcations identical to the session-8 atlas; only the eight creeping
  branches end earlier (as above); CPU 129 s (0.59; wall 380 s).
- ``benchmarks/atlas_pairs.py --chord --workers 2`` (same run; measured
  when the chord was the default, with ``--baseline`` for newton):
  chord wall 484 s, CPU 119.7 s, 2938 points; newton (``--corrector newton``,
  with the same step control) wall 819 s, CPU 121.8 s, 3117 points: CPU ratio
  0.98. Near the map's noise floor (newton_tol 5e-10, maps at 1e-10) Newton
  from the tangent predictor mostly needs two iterations, and the chord falls
  back to it wherever it contracts slowly, so the chord saves little here;
  the savings are the step control and the kept monodromies. The wall times
  are the machine's load (the CPU time alone, 120 s for two workers, is twice
  the target).

Measured (session 10, same machine, load 8–15; each ``/usr/bin/time gaitatlas
explore quadruped_pairs --param J=inf`` with two workers; CPU = user):
session-9 code (main 2765dc7) CPU 121.1 s (wall 456 s); this version CPU 93.4 s
(0.77; wall 326 s): the same atlas bitwise (70 branches with the same names
and stop reasons, 3117 points, all 122 bifurcations identical: compared
point by point and by ``atlas branches/bifurcations --json``). The savings:
the records' ``gait_metrics`` (2.7 → 1.1 ms a point: the dense samples'
energy and vertical GRF in one compiled loop, numpy's Simpson, the first
map not integrated twice), one map less per finite-difference Jacobian
(the map at the point is the Newton residual's), and branches whose points
turn invalid (swing oscillations, residual) ending there instead of being
followed to their end and cut when stored (two tasks here). ``--profile``
before the change (one worker, cProfile's wall time on the loaded machine,
548 s for 94 s CPU): 57 % in 38 744 finite-difference Jacobians (12.4 per
stored point; 8608 Newton corrections: 3914 continuation steps, 2064 in the
accurate refinement of branch points, 1902 locating special points), the
branch-point refinement with rtol 1e-12 maps 26 % (its σ₂ minimisation
alone 15 %), the records 15 %, the two in-place scans and their records 5 %
(before the workers start), the footfall-change leaps 2 %. Of 1097
continuation corrections on the first 25 branches 122 failed and 106 took
10–14 Newton iterations (near grazes and at branch ends, where the step is
halved down to ds_min): they take more than half of the steps' Jacobians.
Both workers are busy to the end: 96 % of the pool's span (21 worker-s idle
of 1062), after 41 s of seeding in one process (7 % of the wall time).
The CPU time alone (≈ 90 s for two workers) is still 1.5 times the 60 s
target; the wall time on this machine is the other jobs' load.

Measured (session 11, same machine, load 6–8; CPU = user + system of the
command and its two workers): the default run (with the timed stage) never
ended before: after the queue the timed stage hung in one shooting pass (a
far-off Newton iterate integrated an interval 2.3e4 backwards into NaN, and
the fixed-mode flow looped for ever on the NaN step; main 6a8eeba, lead's
quiet run: over 10 CPU minutes and still going). With the engine's
non-finite check the stage took 46 s CPU (38 branches taken up, 25 timed
branches followed, 23–52 points each for branches 35, 36, 41, 42, and
nothing stored: every point past those ends has its events in their firing
direction, so no landing graze); with the probe (3 points before the whole
branch) 1.6 s; and since the model keeps the base class's timed rule the
search is skipped (0 s). ``benchmarks/atlas_pairs.py``: 70 branches, 3118
points, 122 bifurcations (all tables identical to ``--no-scheduled``'s),
CPU 93.5 s, wall 177.7 s at load ~7 (the lead's quiet ``--no-scheduled``
run: wall 58.2 s, CPU 104 s: the default run's wall needs a quiet
machine). On the quiet machine after the merge (main 8e05691, load ≈ 1.5,
nothing else running): **wall 39.0 s, CPU 74.9 s**, 70 branches, 3118
points, 122 bifurcations (ratio 0.65 to the 60 s target).

Measured (session 15, main f342cab against bfdba7b, the end of session
12/13; ``--baseline bfdba7b --workers 1``, one run each, load 13–22, ``nice
-n 19``): this tree CPU 93.6 s (wall 840 s), bfdba7b CPU 109.0 s (wall
1092 s): this/baseline CPU 0.86, both 70 branches, 3118 points, 122
bifurcations. The 47.7 s -> 57.4 s reported between session 12/13 and the
end of session 13 is no cost per point (the atlas and the CPU time did not
grow): wall times on the shared machine.

Run: ``.venv/bin/python benchmarks/atlas_pairs.py [--repeats N] [--param J=inf] [--workers N] [--chord]
[--baseline REV] [--profile]``
"""

from __future__ import annotations

import argparse
import os
import resource
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 60.0
BIN = Path(sys.executable).with_name("gaitatlas")


def _run(out: Path, param: str, extra=(), env=None) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([str(BIN), "explore", "quadruped_pairs", "--param", param, "--out", str(out), "-q", *extra],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _counts(path: Path) -> tuple[int, int, int]:
    con = sqlite3.connect(path)
    try:
        return tuple(con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
                     for t in ("branches", "points", "bifurcations"))
    finally:
        con.close()


def _profile(param: str, corrector: str) -> None:
    import cProfile
    import pstats

    from gaitatlas.commands._common import parse_assignments
    from gaitatlas.explorer import ExploreOptions, explore

    with tempfile.TemporaryDirectory() as d:
        prof = cProfile.Profile()
        t0, c0 = time.perf_counter(), time.process_time()
        prof.enable()
        a = explore(Path(d) / "p.sqlite", "quadruped_pairs", parse_assignments(param, "--param", allow_infinite=True),
                    ExploreOptions(corrector=corrector), workers=1)
        prof.disable()
        s = a.summary()
        a.close()
        print(f"wall_s={time.perf_counter() - t0:.1f} cpu_s={time.process_time() - c0:.1f} "
              f"branches={s['branches']} points={s['points']}")
        pstats.Stats(prof).sort_stats("cumulative").print_stats(30)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--param", default="J=inf")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--chord", action="store_true",
                    help="also run the chord corrector (--corrector chord), alternating, and print the ratio")
    ap.add_argument("--baseline", metavar="REV", default=None,
                    help="also run git revision REV of the package (the old path), alternating, and print "
                         "the ratios")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--corrector", default="newton", help="the corrector of --profile")
    args = ap.parse_args()
    if args.profile:
        _profile(args.param, args.corrector)
        return
    env = dict(os.environ)
    if args.workers is not None:
        env["GAITATLAS_WORKERS"] = str(args.workers)
    runs = {"newton": ((), env)}
    if args.chord:
        runs["chord"] = (("--corrector", "chord"), env)
    if args.baseline:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from _baseline import baseline_env

        benv, sha = baseline_env(args.baseline, env)
        runs["baseline"] = ((), benv)
        print(f"baseline: {args.baseline} ({sha})", flush=True)
    walls: dict[str, list[float]] = {k: [] for k in runs}
    cpus: dict[str, list[float]] = {k: [] for k in runs}
    with tempfile.TemporaryDirectory() as d:
        for name, (_, e) in runs.items():
            if name != "chord":
                _run(Path(d) / f"warm-{name}.sqlite", args.param, ("--max-branches", "1"), e)
        for i in range(args.repeats):
            for name, (extra, e) in runs.items():
                out = Path(d) / f"{name}{i}.sqlite"
                wall, cpu = _run(out, args.param, extra, e)
                nb, npts, nbif = _counts(out)
                walls[name].append(wall)
                cpus[name].append(cpu)
                print(f"run {i + 1} ({name}): wall {wall:.1f} s  cpu {cpu:.1f} s  {nb} branches  {npts} points  "
                      f"{nbif} bifurcations", flush=True)
    w, c = statistics.median(walls["newton"]), statistics.median(cpus["newton"])
    line = f"wall_s={w:.1f} cpu_s={c:.1f} target_s={TARGET_S:g} ratio={w / TARGET_S:.2f}"
    for other in ("chord", "baseline"):
        if other not in runs:
            continue
        wo, co = statistics.median(walls[other]), statistics.median(cpus[other])
        if other == "chord":
            print(f"chord corrector: wall {wo:.1f} s, cpu {co:.1f} s; chord/newton: wall {wo / w:.2f}, "
                  f"cpu {co / c:.2f}")
        else:
            print(f"baseline {args.baseline}: wall {wo:.1f} s, cpu {co:.1f} s; this/baseline: wall {w / wo:.2f}, "
                  f"cpu {c / co:.2f}")
        line += f" {other}_wall_s={wo:.1f} {other}_cpu_s={co:.1f} {other}_cpu_ratio={(co / c if other == 'chord' else c / co):.2f}"
    print(line)


if __name__ == "__main__":
    main()
