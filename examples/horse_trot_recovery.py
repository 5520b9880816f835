"""Parameter recovery: fit the quadruped_aoa trot to its own noisy per-limb forces.

1. The trot of docs/models.md Q6 (``quadruped_aoa``, named gait ``trot``) is made exactly
   periodic (Newton on the states, parameters as printed).
2. Its vertical force per limb (LH, RH, LF, RF) over ``n_strides`` strides is written as a
   dimensional recording of a horse of ``mass`` kg (leg length by the horse rule
   l0 = 0.135 m·mass^0.37, forces in N), sampled at ``rate`` Hz, with Gaussian noise of
   ``noise`` × the peak force added.
3. The recording goes through the data layer like a measurement (segmentation at the LH
   touch-downs, averaging, body-weight normalisation).
4. The trot is fitted to it from a perturbed start (k_H, k_F +-5 %, alpha_H, alpha_F
   +-5 %), freeing all section states and those four parameters, and the recovered
   values are compared with the true ones and with the tolerances the sensitivity study
   predicts for this noise.

Run:  python examples/horse_trot_recovery.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from gaitatlas.fitting import AveragingOptions, GrfRecording, stride_average
from gaitatlas.fitting.cost import model_legs, model_stride
from gaitatlas.fitting.fit import FIT_STARTS, FitOptions, fit_gait
from gaitatlas.gaits.nearest import NearestOptions, find_nearest
from gaitatlas.units import G, Scale

MODEL = "quadruped_aoa"
GAIT = "trot"
FREE_PARAMS = ("k_H", "k_F", "alpha_H", "alpha_F")
#: the perturbed start: parameter → relative change
PERTURBATION = {"k_H": -0.05, "k_F": +0.05, "alpha_LH": -0.05, "alpha_RH": -0.05,
                "alpha_LF": +0.05, "alpha_RF": +0.05}


def true_gait():
    """The exactly periodic trot (states Newton-corrected, parameters as printed)."""
    st = FIT_STARTS[MODEL][GAIT]
    gait, _ = find_nearest(MODEL, st.pattern, st.state, st.params, NearestOptions(free_params=()))
    assert gait.solution.converged, gait.solution.reason
    return gait


def synthetic_recording(gait, *, mass: float = 500.0, n_strides: int = 30,
                        rate: float = 500.0, noise: float = 0.01, seed: int = 1) -> GrfRecording:
    """Per-limb vertical forces [N] of ``gait`` over ``n_strides`` strides with noise."""
    scale = Scale.horse(mass)
    t, g, T, _ = model_stride(gait.pmap, gait.z)
    keep = np.concatenate([np.diff(t) > 0, [True]])      # drop duplicated event samples
    ts = np.arange(0.0, n_strides * T * scale.time, 1.0 / rate)
    tm = (ts / scale.time) % T                            # model time within the stride
    forces = np.stack([np.interp(tm, t[keep], g[keep, i]) for i in range(g.shape[1])])
    forces *= mass * G                                    # body weights -> N
    rng = np.random.default_rng(seed)
    forces = forces + rng.normal(0.0, noise * forces.max(), forces.shape)
    return GrfRecording.from_arrays(ts, forces, model_legs(gait.pmap), units="N",
                                    source="<synthetic trot>")


def perturbed_params(params: dict) -> dict:
    return {k: v * (1 + PERTURBATION.get(k, 0.0)) for k, v in params.items()}


def run(*, noise: float = 0.01, n_strides: int = 30, mass: float = 500.0, seed: int = 2,
        method: str = "SLSQP", phase_offset: bool = True):
    """(true gait, data, fit result) of the recovery experiment."""
    gait = true_gait()
    rec = synthetic_recording(gait, mass=mass, n_strides=n_strides, noise=noise, seed=seed)
    data = stride_average(rec, AveragingOptions(reference_leg="LH"), mass=mass)
    start = FIT_STARTS[MODEL][GAIT]
    opts = FitOptions(params=perturbed_params(start.params), free_params=FREE_PARAMS,
                      mass=mass, method=method, phase_offset=phase_offset)
    fit = fit_gait(MODEL, data, GAIT, opts)
    return gait, data, fit


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="write recovery.json and figures here")
    ap.add_argument("--noise", type=float, default=0.01)
    args = ap.parse_args(argv)
    from gaitatlas.fitting.sensitivity import sensitivity

    gait, data, fit = run(noise=args.noise)
    sens = sensitivity(fit)
    truth = {**gait.state, **{k: gait.params[k] for k in ("k_H", "k_F")},
             "alpha_H": gait.params["alpha_LH"], "alpha_F": gait.params["alpha_LF"]}
    got = {**fit.state, **{k: fit.params[k] for k in ("k_H", "k_F")},
           "alpha_H": fit.params["alpha_LH"], "alpha_F": fit.params["alpha_LF"]}
    print(f"fit: converged {fit.converged}, cost {fit.cost:.3g}, R2 mean {fit.r2_mean:.5f}, "
          f"{fit.fit_time_s:.1f} s")
    print(f"{'name':>10} {'true':>10} {'fitted':>10} {'error':>10} {'3 sigma':>10}")
    rows = {}
    for e in sens.entries:
        if e.name not in truth:      # the phase offset: a nuisance value, its truth is the
            print(f"{e.name:>10} {'':>10} {e.value:10.5f} {'':>10} {3 * e.sigma:10.2e}")
            continue                 # data layer's touch-down detection delay
        err = got[e.name] - truth[e.name]
        rows[e.name] = {"true": truth[e.name], "fitted": got[e.name], "error": err,
                        "sigma": e.sigma}
        print(f"{e.name:>10} {truth[e.name]:10.5f} {got[e.name]:10.5f} {err:10.2e} "
              f"{3 * e.sigma:10.2e}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "fitting-trot-recovery.json").write_text(json.dumps(rows, indent=2))
        from gaitatlas.fitting.report import fit_figure, sensitivity_figure

        fit_figure(fit, args.out / "fitting-trot-recovery.png")
        sensitivity_figure(sens, args.out / "fitting-trot-sensitivity.png")


if __name__ == "__main__":
    main()
