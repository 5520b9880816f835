"""Random-restart search for periodic gaits of one footfall pattern of the biped.

``gaitatlas.gaits.search.random_gaits`` (Newton with the speed fixed, from random
section states) in batches of 200 guesses for a wall-time budget; every distinct
converged gait, classified, is summarised per class: how many, speed and
energy ranges, smallest flight and double-support fractions, and the largest
vertical GRF at mid single support. It backs what docs/atlas.md says the
default atlas does not contain (grounded running), independently of the
continuation: a gait the explorer missed would show up here.

    python docs/results/gait_search.py symmetric-single-stance --seconds 300
    python docs/results/gait_search.py symmetric-single-double-stance --seconds 300 --seed 2

Ranges of the random guesses (units √(g l0), rad) are the options below.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections import defaultdict

import numpy as np

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.search import random_gaits

# guesses: key -> (lo, hi), per pattern
RANGES = {
    "symmetric-single-stance": {"xd": (0.05, 2.0), "yd": (-1.5, 0.3), "alpha_r": (0.0, 0.7),
                                "alpha_l": (-0.8, 0.8), "alphad_l": (-3.0, 3.0)},
    "symmetric-single-double-stance": {"xd": (0.01, 2.0), "yd": (-0.8, 0.3), "alpha_r": (0.005, 0.8),
                                       "alpha_l": (-0.8, -0.005)},
    "symmetric-double-stance": {"xd": (0.01, 2.0), "yd": (-0.8, 0.3), "alpha_r": (0.005, 0.8),
                                "alpha_l": (-0.8, -0.005)},
    "asymmetric-double-stance": {"xd": (0.01, 2.0), "yd": (-1.5, 0.3), "alpha_r": (-0.8, 0.8),
                                 "alpha_l": (-0.8, 0.8)},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pattern", choices=sorted(RANGES))
    ap.add_argument("--seconds", type=float, default=120.0, help="wall-time budget")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--distinct", type=float, default=1e-3, help="two gaits closer than this are one")
    ap.add_argument("--json", action="store_true", help="print every gait as a JSON line too")
    args = ap.parse_args()

    pm = PoincareMap("biped", args.pattern, {})
    found, seen, tries, t0, batch = [], [], 0, time.time(), 0
    while time.time() - t0 < args.seconds:
        new = random_gaits(pm, RANGES[args.pattern], 200, seed=(args.seed, batch), distinct=args.distinct,
                           known=seen)
        batch += 1
        tries += 200
        seen.extend(pm.vector(g.state) for g in new)
        found.extend(new)
        if args.json:
            for g in new:
                print(json.dumps(dataclasses.asdict(g)), flush=True)
    per_class = defaultdict(list)
    for g in found:
        per_class[g.gait_class].append(dataclasses.asdict(g))
    print(f"{args.pattern}: {tries} guesses in {time.time() - t0:.0f} s, {len(found)} distinct gaits")
    for name, recs in sorted(per_class.items()):
        col = {k: np.array([r[k] for r in recs], float) for k in recs[0] if k not in ("gait_class", "state")}
        fmid = col["force_mid_single"][np.isfinite(col["force_mid_single"])]
        print(f"  {name:28s} {len(recs):5d}  v {col['speed'].min():+.3f}..{col['speed'].max():+.3f}"
              f"  E {col['energy'].min():.3f}..{col['energy'].max():.3f}"
              f"  min flight {col['flight'].min():.3f}  min double {col['double'].min():.3f}"
              + (f"  max F(mid single) {fmid.max():.2f}" if fmid.size else ""))


if __name__ == "__main__":
    main()
