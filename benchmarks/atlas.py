"""Wall and CPU time of the full default biped exploration, with 1 and with N workers.

Runs ``gaitatlas explore biped`` (default options: all four footfall
patterns, the biped's default limits — the full range, docs/models.md M20) into a fresh temporary file, once with one process and
once with ``--workers N`` worker processes (default: all cores), each in a
subprocess with numba's compiled kernels taken from the on-disk cache (one
untimed ``--max-branches 1`` run first), and prints for each the wall time,
the CPU time (user + system of the command and its workers, from
``getrusage(RUSAGE_CHILDREN)``: on a shared machine the wall time also
counts the other jobs) and the number of branches, points and bifurcations,
then the speed-up and whether both atlases hold the same branches.
``--chord`` also runs the chord corrector (``--corrector chord``: the last
point's monodromy kept) with the same workers and prints the ratios. The last line is ``wall_s=<float> cpu_s=<float> branches=<int>
points=<int> bifurcations=<int>`` for one worker (the figure
``benchmarks/compare.py`` reads), followed by ``wall_workers_s=<float>
workers=<int> speedup=<float>`` and, with ``--chord``, the chord run's
figures. BLAS threads are limited to one. Target (issue 13): ≤ 180 s with
2 workers.

Measured (session 9, 2-core machine shared by five engineers, load 8–15;
``/usr/bin/time gaitatlas explore biped``, two workers, CPU = user +
system): session-8 code 69 branches, 2247 points, 194 bifurcations, CPU
111 s (wall 508 s); this version (Newton corrector, kept monodromies, the
step control of docs/continuation.md): the same 69 branches (names, energy
ranges, stop reasons), 2251 points, every bifurcation identical but the
scheduled stage's two landing grazes (4e-5 in energy), CPU 107 s (0.96;
wall 424 s). With ``--corrector chord``: 69 branches with the same names,
2227 points, the 51 branch points, 86 period doublings and 40 folds matched
to ≤ 1e-8 in state and energy (one more fold, at E 0.9888 on skipping →
walking; two footfall changes located by the leap 1.4e-3 apart in energy;
skipping in place ends at E 2.4688 instead of 2.4753), CPU 109 s (wall 875
s). The chord alone saves little CPU on this atlas (most of the cost is the
records, the special points' location and refinement, which use Newton's
method); the atlas is not far from the 180 s target in CPU but the wall
time on this loaded machine is 3–5 times it.

Measured (session 10, same machine, load 8–15; ``/usr/bin/time gaitatlas
explore biped``, two workers, CPU = user): session-9 code (main 2765dc7) 69
branches, 2251 points, 192 bifurcations, CPU 95.4 s (wall 376 s); with the
records' ``gait_metrics`` compiled/vectorised and one map less per
finite-difference Jacobian: CPU 59.9 s (0.63; wall 311 s), the same atlas
bitwise (every branch's name, stop reason and points, every bifurcation).
The biped's records are dearer than the quadrupeds' (half-stride patterns:
two maps and a relabelling per record), which is why it gains more. Its
seven tasks that end "no valid points (periodicity residual …)" now stop
after two points instead of following a whole branch (the continuation ends
at a branch's first invalid point once it has 8 points). ``--baseline REV``
runs git revision REV of the package in the same run and prints the ratios
this/baseline (``--workers-only``: only the run with ``--workers``).

Measured (session 13, load 10–20, 2 workers; docs/models.md M17): the default (E ≤ 3)
with the biped's mirror images 94 branches, 4090 points, 252 bifurcations, CPU 45.7 s
at load ≈ 17 (session 12, quiet: 91 branches, 47.9 CPU s; the saving of the images is to
be measured on the quiet machine);
``--full-range`` with ``--jacobian exact``: 184 branches, 23 479 points, 610
bifurcations, CPU 351 s (wall 1640 s at load ≈ 17), about 190 CPU s of it in the timed
stage, which runs in the writing process alone; with the biped's defaults of this code
(``auto``): 207 branches, 23 578 points, 1238 bifurcations, CPU 379 s (wall 1315 s at
load 5–12).

Measured (session 14, load 4–7; the default is now the full range, docs/models.md M20,
with the timed stage on the worker pool and its mirror images; the explorer API in a
process that prints its own and its children's CPU): 2 workers 208 branches, 23 670
points, 634 bifurcations, CPU 229.5 s (writer 20.7, workers 208.8), wall 395 s; 1 worker
the same atlas bit for bit, CPU 230.7 s, wall 694.5 s (CPU ratio 0.995, speed-up 1.76 at
that load). Session 13's full range: 379 CPU s.

Measured (session 18, docs/models.md M42; the runs with this code print each stage's wall,
the writer's and the workers' CPU and each worker's idle seconds, from ``explore --profile``,
and ``idle_fraction`` on the last line): at main 8b6751f the 2-worker default atlas's workers
idled 64 % of 2 × wall (the timed stage's jobs paced by the writer, 38 % idle; the degenerate
stage in the writer alone, 66 CPU s); with the timed stage's jobs all submitted at once, the
ends probed in the workers, the rejoin test boxed and the degenerate stage on the pool: 8–9 %,
the same atlas bit for bit; the two versions run at the same time (load 7–10): 697 s wall, 313
CPU s against 895 s, 304 CPU s.

Run: ``.venv/bin/python benchmarks/atlas.py [--workers N] [--one-only | --workers-only] [--chord] [--baseline REV] [--full-range | --small] [--no-profile]``
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from gaitatlas.explorer.profile import format_summary, read, summary  # noqa: E402
from gaitatlas.explorer.workers import default_workers  # noqa: E402

BIN = Path(sys.executable).with_name("gaitatlas")
#: ``--full-range``: no energy or speed cap a biped branch reaches, a branch budget the
#: full range does not reach (docs/models.md M17: 184 branches) — the biped's default
#: limits since session 14 (M20, §2 Decision 15), given explicitly (a ``--baseline`` REV
#: before them has E ≤ 3 as its default)
FULL_RANGE = ("--energy-max", "1000", "--speed-max", "100", "--max-branches", "1000")
#: ``--small``: the default limits before session 14 (E ≤ 3, |ẋ| ≤ 3, 150 branches)
SMALL = ("--energy-max", "3", "--speed-max", "3", "--max-branches", "150")


def run(workers: int, extra=(), label: str = "", env=None, profile: bool = False):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "atlas.sqlite")
        prof = ("--profile", os.path.join(d, "profile.jsonl")) if profile else ()
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([str(BIN), "explore", "biped", "--out", out, "-q", "--workers", str(workers), *extra,
                        *prof], check=True, stdout=subprocess.DEVNULL, env=env)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        s = json.loads(subprocess.run([str(BIN), "atlas", "summary", out, "--json"], check=True,
                                      capture_output=True, text=True).stdout)
        branches = json.loads(subprocess.run([str(BIN), "atlas", "branches", out, "--json"], check=True,
                                             capture_output=True, text=True).stdout)
        names = [(b["pattern"], b["name"], b["points"]) for b in branches]
        stages = summary(read(prof[1])) if profile else None
    print(f"default exploration{label}, {workers} worker(s): wall {wall:.1f} s, cpu {cpu:.1f} s, "
          f"{s['branches']} branches, {s['points']} points, {s['bifurcations']} bifurcations "
          f"{s['bifurcations_by_kind']}", flush=True)
    if stages is not None:
        print(format_summary(stages), flush=True)
    return wall, cpu, s, names, stages


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--one-only", action="store_true", help="only the one-worker run")
    ap.add_argument("--workers-only", action="store_true", help="only the run with --workers")
    ap.add_argument("--chord", action="store_true", help="also the chord corrector (--corrector chord)")
    ap.add_argument("--baseline", metavar="REV", default=None,
                    help="also run git revision REV of the package (the old path) and print the ratios")
    ap.add_argument("--full-range", action="store_true",
                    help=f"the full range, explicitly ({' '.join(FULL_RANGE)}; the biped's defaults)")
    ap.add_argument("--no-profile", action="store_true",
                    help="no per-stage breakdown (explore --profile, docs/models.md M42)")
    ap.add_argument("--small", action="store_true",
                    help=f"the defaults before session 14 ({' '.join(SMALL)})")
    args = ap.parse_args()
    scope = FULL_RANGE if args.full_range else SMALL if args.small else ()
    benv = None
    if args.baseline:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from _baseline import baseline_env

        benv, sha = baseline_env(args.baseline)
        print(f"baseline: {args.baseline} ({sha})", flush=True)
    for env in (None, benv) if benv is not None else (None,):
        with tempfile.TemporaryDirectory() as d:  # compile / load every kernel before timing
            subprocess.run([str(BIN), "explore", "biped", "--out", os.path.join(d, "w.sqlite"), "-q",
                            "--max-branches", "1", "--workers", "1"], check=True, stdout=subprocess.DEVNULL,
                           env=env)
    counts = ([args.workers] if args.workers_only else
              [1] if args.one_only or args.workers == 1 else [1, args.workers])
    res, base = {}, {}
    for n in counts:   # the two versions alternate
        res[n] = run(n, scope, profile=not args.no_profile)
        if benv is not None:
            base[n] = run(n, scope, f" (baseline {args.baseline})", benv)
    first = counts[0]
    wall, cpu, s, names, stages = res[first]
    line = (f"wall_s={wall:.2f} cpu_s={cpu:.1f} branches={s['branches']} points={s['points']} "
            f"bifurcations={s['bifurcations']}")
    if first != 1:
        line = f"workers={first} " + line
        if stages is not None:
            line += f" idle_fraction={stages['idle_fraction']:.3f}"
    if len(counts) > 1:
        wall_n, cpu_n, s_n, names_n, stages_n = res[args.workers]
        print(f"speed-up with {args.workers} workers: {wall / wall_n:.2f}; same branches: {names == names_n}")
        line += f" wall_workers_s={wall_n:.2f} cpu_workers_s={cpu_n:.1f} workers={args.workers} speedup={wall / wall_n:.2f}"
        if stages_n is not None:
            line += f" idle_fraction={stages_n['idle_fraction']:.3f}"
    for n in base:
        w, c, sb, nb, _ = base[n]
        print(f"{n} worker(s): this/baseline wall {res[n][0] / w:.2f}, cpu {res[n][1] / c:.2f}; "
              f"same branches: {res[n][3] == nb}")
    if base:
        line += f" baseline_wall_s={base[first][0]:.2f} baseline_cpu_s={base[first][1]:.1f} " \
                f"cpu_ratio={res[first][1] / base[first][1]:.2f}"
    if args.chord:
        other = {n: run(n, (*scope, "--corrector", "chord"), " (chord corrector)") for n in counts}
        for n in counts:
            w, c, sb, nb, _ = other[n]
            print(f"{n} worker(s): chord/newton wall {w / res[n][0]:.2f}, cpu {c / res[n][1]:.2f}; "
                  f"same branches: {res[n][3] == nb}")
        line += f" chord_wall_s={other[first][0]:.2f} chord_cpu_s={other[first][1]:.1f}"
    print(line)


if __name__ == "__main__":
    main()
