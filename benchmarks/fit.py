"""Wall time of one fit from a supplied starting guess, on one core.

Three fits (SLSQP, one start each, after a warm-up that compiles/loads the kernels):

- ``biped_slip`` walk on the shipped human walking data (stride time matched, l0 0.9 m),
  start: the named walk (k_leg 20, alpha0 0.35);
- ``quadruped_aoa`` trot on synthetic per-limb forces (1 % noise, 30 strides of a 500 kg
  horse), start 5 % off in k_H, k_F, alpha_H, alpha_F (examples/horse_trot_recovery.py);
- ``biped`` (swing legs) walk on the human data from its walking-pattern start.

Thread pools are limited to one thread (set before numpy/numba load). The last line,
``fit_s=<float>``, is the slowest of the first two (target: <= 60 s).

Run: ``.venv/bin/python benchmarks/fit.py [--repeats N]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from gaitatlas.fitting import AveragingOptions, load_builtin, stride_average  # noqa: E402
from gaitatlas.fitting.fit import FIT_STARTS, FitOptions, fit_gait  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _trot_example():
    spec = importlib.util.spec_from_file_location(
        "horse_trot_recovery", ROOT / "examples" / "horse_trot_recovery.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})   # one core
    except (AttributeError, OSError):
        pass
    human = stride_average(load_builtin("human-walking"),
                           AveragingOptions(mirror_half_stride=True))
    ex = _trot_example()
    gait = ex.true_gait()
    rec = ex.synthetic_recording(gait, seed=2)
    trot_data = stride_average(rec, AveragingOptions(reference_leg="LH"), mass=500.0)
    trot_params = ex.perturbed_params(FIT_STARTS["quadruped_aoa"]["trot"].params)
    cases = [
        ("biped_slip walk, human walking data",
         lambda: fit_gait("biped_slip", human, "walk")),
        ("quadruped_aoa trot, synthetic horse data, start 5 % off",
         lambda: fit_gait("quadruped_aoa", trot_data, "trot",
                          FitOptions(params=trot_params, free_params=ex.FREE_PARAMS,
                                     mass=500.0, phase_offset=True))),
        ("biped (swing legs) walk, human walking data",
         lambda: fit_gait("biped", human, "walk")),
    ]
    worst = 0.0
    for k, (name, run) in enumerate(cases):
        run()                                   # warm-up: kernels, caches
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res = run()
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        print(f"{name}: median {med:.2f} s over {args.repeats} "
              f"(converged {res.converged}, {res.iterations} iterations, "
              f"{res.problem.n_cost} cost evaluations, R² mean {res.r2_mean:.4f})")
        if k < 2:
            worst = max(worst, med)
    print(f"fit_s={worst:.3f}")


if __name__ == "__main__":
    main()
