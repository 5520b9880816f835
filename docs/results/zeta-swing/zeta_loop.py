"""The biped's detached running branch with two swing oscillations (apex section,
``apex-alternating``) and its folds followed in (E, zeta_swing) (docs/results/zeta-swing/README.md).

At zeta_swing = 0 the forward running branches with two swing oscillations
leave running in place at the pitchforks E = 1.2931 and 1.5049; for
zeta > 0.063158 that pitchfork pair has merged and the branches are joined
into one, detached from running in place. The start: the branch from the
upper pitchfork at E = 1.5877 and zeta = 0 (state from a zeta = 0 atlas, Newton
corrects it), carried at fixed energy to zeta = 0.065 in 13 steps; the branch
followed in E both ways there, its fold followed with the two-parameter
continuation (docs/models.md M11) over zeta in [0, 0.3], E in [1, 6]. The
fold curve's turning point in zeta (a ``cusp``: the pair of folds that bound
the loop meets) is where the loop vanishes. Independent check: one-parameter
continuations in E at fixed zeta just below and above it, started from the
cusp's gait, find two folds below and none above.

Writes DIR/loop-curve.json (default: this folder) and prints the records.

    python docs/results/zeta-swing/zeta_loop.py [DIR]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from gaitatlas.continuation import ContinuationError, ContinuationOptions, Palc, continuation
from gaitatlas.continuation.codim2 import follow_codim2
from gaitatlas.continuation.gaits import GaitFamily, GaitParameterFamily
from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.gait import find_periodic
from gaitatlas.jsonsafe import json_safe

PATTERN = "apex-alternating"
#: running, forward, 2 swing oscillations, from the pitchfork at E 1.5049, at E = 1.5877 and zeta = 0
START = {"xd": 0.4196549040023933, "y": 1.4996905051256324, "alpha_l": -0.0021295664374194425,
         "alphad_l": 0.4244881835090191, "alpha_r": 0.002129566414281488, "alphad_r": 0.42448818352189865}
ZETA = 0.065
ENERGY = (1.0, 6.0)


def folds_at(zeta: float, z, energy: float, window: float = 1.0) -> list[float]:
    """The folds in E of the branch through the section state ``z`` (a gait
    at ``zeta``, corrected by Newton at its energy) within energy ± window,
    small steps both ways."""
    pm = PoincareMap("biped", PATTERN, {"zeta_swing": float(zeta)}, rtol=1e-12, atol=1e-12)
    fam = GaitFamily(pm, 1e-6)
    out = []
    for ds in (1e-3, -1e-3):
        try:
            br = continuation(fam.problem(np.asarray(z, float)), Palc(), ContinuationOptions(
                ds=ds, ds_max=5e-3, newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",),
                limits={"energy": (energy - window, energy + window)}, max_points=400))
        except ContinuationError:
            continue
        out += [float(sp.monitors["energy"]) for sp in br.special_points if sp.kind == "fold"]
    return sorted(set(round(e, 7) for e in out))


def main(out: Path) -> dict:
    t0 = time.time()
    s = dict(START)
    for z in np.linspace(0.0, ZETA, 14):
        pm = PoincareMap("biped", PATTERN, {"zeta_swing": float(z)}, rtol=1e-12, atol=1e-12)
        g = find_periodic(pm, s, fix="energy", tol=1e-10)
        if not g.converged:
            raise RuntimeError(f"the start did not carry to zeta = {z}")
        s = pm.as_dict(g.z)
    fam = GaitFamily(pm, 1e-6)
    z0 = pm.vector(s)
    folds = []
    for ds in (0.02, -0.02):
        br = continuation(fam.problem(z0), Palc(), ContinuationOptions(
            ds=ds, ds_max=0.05, newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",),
            limits={"energy": ENERGY}, max_points=250))
        folds += [sp for sp in br.special_points if sp.kind == "fold"]
    (fold,) = folds[:1]
    print(f"zeta={ZETA}: fold at E={fold.monitors['energy']:.9f} ({time.time() - t0:.0f} s)")
    gp = GaitParameterFamily(pm, "zeta_swing", reference_signature=fam.signature(fold.u))
    curve = follow_codim2(gp.family, "fold", fold.u, ZETA, tangent=fold.tangent, options=ContinuationOptions(
        ds=0.01, ds_max=0.03, newton_tol=1e-9, newton_max_iter=12, detect_folds=("zeta_swing",),
        detect_branch_points=False, limits={"zeta_swing": (0.0, 0.3), "energy": ENERGY}, max_points=250))
    cusps = [r for r in curve.records if r["kind"] == "cusp" and r["energy"] > 2.0]
    check = {}
    if cusps:
        # the folds of the one-parameter branches through curve points below the cusp, at their zeta
        zc, ec = cusps[0]["params"]["zeta_swing"], cusps[0]["energy"]
        for dz in (1e-4, 1e-5):
            below = [i for i in range(len(curve.params)) if curve.energy[i] < ec and curve.points[i][0] > 0]
            i = min(below, key=lambda i: abs(curve.params[i] - (zc - dz)))
            check[f"{curve.params[i]:.7f}"] = {"curve_energy": float(curve.energy[i]),
                                               "folds": folds_at(curve.params[i], curve.points[i], curve.energy[i])}
    res = {"start": {"zeta_swing": ZETA, "energy": fold.monitors["energy"]},
           "zeta_swing": curve.params.tolist(), "energy": curve.energy.tolist(),
           "records": curve.records, "stop": list(curve.stop), "check": check,
           "points": curve.points.tolist()}
    out.mkdir(parents=True, exist_ok=True)
    (out / "loop-curve.json").write_text(json.dumps(json_safe(res), indent=1) + "\n")
    for r in curve.records:
        print(f"{r['kind']:20s} zeta={r['params']['zeta_swing']:.9f} E={r['energy']:.9f}"
              f"{'' if r['refined'] else ' (unrefined)'}")
    print("folds near the cusp at fixed zeta:", check)
    print(f"({time.time() - t0:.0f} s)")
    return res


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
