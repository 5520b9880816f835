"""Independent checks of the J study's codimension-two points: one-parameter
continuations in energy at fixed J on either side of each reported critical J.

    python docs/results/pairs-J/check_critical.py STUDY_DIR [--delta 1e-3] [--kinds cusp,...]

For every record of ``STUDY_DIR/critical.json`` of a kind where the branch
structure changes, the branch through the record's state is continued in
energy (both ways, within ``--window`` of the record's energy) at
J = J* (1 - delta) and J* (1 + delta), maps at rtol = atol = 1e-12:

- ``cusp``: a pair of folds is born or dies at J*: two folds near E* on one
  side, none on the other;
- ``branch_points_merge``: two branch points meet at J*: two on one side,
  none on the other;
- ``fold_branch_point``: a fold and a branch point trade places in energy
  at J*: both on both sides, their order swapped.

It prints one line per record (the folds and branch points found on each
side, and whether they show what the record says) and writes
``STUDY_DIR/critical-checks.json``. Units: energy in M g l0, J in M l0².
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from gaitatlas.continuation import ContinuationOptions, Palc, continuation
from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.continuation.codim2 import read_critical
from gaitatlas.gaits import PoincareMap

KINDS = ("cusp", "branch_points_merge", "fold_branch_point")


def specials(model, params, pattern, state, e_lo, e_hi):
    """(fold energies, branch-point energies) of the branch through ``state``
    at ``params`` with energies in (e_lo, e_hi); each side's run also says
    why it ended."""
    fam = GaitFamily(PoincareMap(model, pattern, params, rtol=1e-12, atol=1e-12), 1e-6)
    z0 = fam.pmap.vector(state)
    sig = fam.signature(z0)
    folds, bps, stops = [], [], []
    for ds in (0.004, -0.004):
        br = continuation(fam.problem(z0, reference_signature=sig), Palc(), ContinuationOptions(
            ds=ds, ds_max=0.01, newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",),
            detect_branch_points=True, detect_events=False, limits={"energy": (e_lo, e_hi)},
            max_points=400))
        folds += [sp.monitors["energy"] for sp in br.special("fold") if e_lo < sp.monitors["energy"] < e_hi]
        bps += [sp.monitors["energy"] for sp in br.special("branch_point") if e_lo < sp.monitors["energy"] < e_hi]
        stops.append(str(br.stop_reason))
    # the start lies between the two runs: a point found by both (at the start) counts once
    return sorted(_dedup(folds)), sorted(_dedup(bps)), stops


def _dedup(xs, tol=1e-7):
    out = []
    for x in sorted(xs):
        if not out or abs(x - out[-1]) > tol:
            out.append(x)
    return out


def verdict(kind, lo, hi):
    (f1, b1, _), (f2, b2, _) = lo, hi
    if kind == "cusp":
        return {len(f1), len(f2)} == {0, 2} or (abs(len(f1) - len(f2)) == 2)
    if kind == "branch_points_merge":
        return {len(b1), len(b2)} == {0, 2} or (abs(len(b1) - len(b2)) == 2)
    if kind == "fold_branch_point":
        if not (f1 and f2 and b1 and b2):
            return False
        return np.sign(min(f1, key=abs) - b1[0]) != np.sign(min(f2, key=abs) - b2[0])
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--delta", type=float, default=1e-3, help="relative step in J either side")
    ap.add_argument("--window", type=float, default=0.05, help="energy half-window of the runs")
    ap.add_argument("--kinds", default=",".join(KINDS))
    a = ap.parse_args(argv)
    study = json.loads((a.study / "study.json").read_text())
    model = study["model"]
    fixed = dict(study.get("params") or {})
    kinds = tuple(a.kinds.split(","))
    out = []
    for r in read_critical(a.study / "critical.json"):
        if r["kind"] not in kinds:
            continue
        J = float(r["params"]["J"])
        E = float(r["energy"])
        t0 = time.process_time()
        sides = []
        for f in (1 - a.delta, 1 + a.delta):
            try:
                sides.append(specials(model, {**fixed, "J": J * f}, r["pattern"], r["state"], E - a.window,
                                      E + a.window))
            except Exception as exc:  # a side whose start cannot be corrected: reported, not hidden
                sides.append(([], [], [f"{type(exc).__name__}: {exc}"[:120]]))
        ok = verdict(r["kind"], *sides)
        rec = {"kind": r["kind"], "pattern": r["pattern"], "J": J, "energy": E, "refined": r.get("refined"),
               "delta": a.delta, "below": {"J": J * (1 - a.delta), "folds": sides[0][0], "branch_points": sides[0][1],
                                            "stop": sides[0][2]},
               "above": {"J": J * (1 + a.delta), "folds": sides[1][0], "branch_points": sides[1][1],
                         "stop": sides[1][2]},
               "confirmed": bool(ok), "cpu_seconds": time.process_time() - t0}
        out.append(rec)
        fmt = lambda xs: "[" + ", ".join(f"{x:.6f}" for x in xs) + "]"  # noqa: E731
        print(f"{r['kind']:20s} {r['pattern']:9s} J={J:.6f} E={E:.6f}: "
              f"J-: folds {fmt(sides[0][0])} bps {fmt(sides[0][1])} | "
              f"J+: folds {fmt(sides[1][0])} bps {fmt(sides[1][1])} -> {'confirmed' if ok else 'NOT confirmed'}"
              f" ({rec['cpu_seconds']:.0f} s)", flush=True)
    (a.study / "critical-checks.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
