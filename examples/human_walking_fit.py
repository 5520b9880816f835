"""Fit biped_slip and the swing-leg biped to the shipped human walking forces.

The recording (one foot, GaitAnalysisToolKit 0.2.0, Apache-2.0) is averaged over its 45
strides, mirrored half a stride for the other foot and normalised by body weight. Then

- ``biped_slip`` walk (mid-stance section), stride time matched at l0 = 0.9 m,
- the same with a free start shift (``phase_offset``) and with a free stride time,
- the swing-leg ``biped`` from its walking-pattern start (symmetric-single-double-stance),

are fitted; R², parameters, stride time and speed are printed, and with ``--out DIR``
the figures of docs/fitting.md are written (fitting-human-biped_slip.png,
fitting-human-biped_slip-sensitivity.png, fitting-human-biped.png).

Run:  python examples/human_walking_fit.py [--out docs/img]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gaitatlas.fitting import AveragingOptions, load_builtin, stride_average
from gaitatlas.fitting.fit import FitOptions, fit_gait
from gaitatlas.fitting.report import fit_figure, sensitivity_figure
from gaitatlas.fitting.sensitivity import sensitivity


def _line(label, fit):
    pars = ", ".join(f"{k} {fit.params[k]:.4g}" for k in fit.params if k != "dalpha_l")
    dim = (f", stride {fit.stride_time_s:.3f} s, {fit.speed_m_s:.3f} m/s"
           if fit.stride_time_s is not None else "")
    print(f"{label:38s} R² {fit.r2_mean:.4f} ({'converged' if fit.converged else 'not converged'}"
          f"), {pars}{dim}, {fit.fit_time_s:.2f} s")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="write the figures here")
    args = ap.parse_args(argv)
    human = stride_average(load_builtin("human-walking"), AveragingOptions(mirror_half_stride=True))
    print(f"{human.n_strides} strides of {human.stride_time_mean:.3f} s, duty factor "
          f"{human.duty('r'):.3f}, body weight {human.body_weight:.0f} N")
    slip = fit_gait("biped_slip", human, "walk")
    _line("biped_slip walk (stride time matched)", slip)
    shifted = fit_gait("biped_slip", human, "walk", FitOptions(phase_offset=True))
    _line("biped_slip walk + phase offset", shifted)
    free = fit_gait("biped_slip", human, "walk", FitOptions(match_stride_time=False))
    _line("biped_slip walk, free stride time", free)
    biped = fit_gait("biped", human, "walk", FitOptions(starts=3, seed=0))
    _line("biped walking pattern (4-beat hopping)", biped)
    sens = sensitivity(slip)
    for e in sens.entries:
        print(f"  {e.name:7s} {e.value:9.5f}  +1 %: {e.increase_plus:.3g}  -1 %: "
              f"{e.increase_minus:.3g}  sigma {e.sigma:.2g}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        fit_figure(slip, args.out / "fitting-human-biped_slip.png")
        sensitivity_figure(sens, args.out / "fitting-human-biped_slip-sensitivity.png")
        fit_figure(biped, args.out / "fitting-human-biped.png")


if __name__ == "__main__":
    main()
