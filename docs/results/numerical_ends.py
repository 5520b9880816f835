"""List the branches of an atlas that end in a numerical failure, with why
(issue 13 item 4, docs/models.md M17).

A branch ends in a numerical failure where the continuation's corrector
fails or stalls ("Newton corrector failed", "stalled") and nothing went on
past its end (no timed continuation past a graze, no footfall crossing).
For each such event-driven branch the script prints its last point (state,
energy, speed) and probes the pattern's map past it, along the secant of
the last two points: where the map first fails (bisection to 1e-12 in arc
length, section units) and how (a fall, a broken footfall sequence, a state
below the ground: a footfall change past which the pattern's map does not
exist), or that it does not fail within 0.05 (then the failure is the
corrector's: the branch is nearly singular there, e.g. a kink of two events
trading places, which the stop reason's "the events change within …"
names). Timed branches (``<pattern>+times``) are listed with their stop
reason only.

Run: ``.venv/bin/python docs/results/numerical_ends.py ATLAS [--json]``
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from gaitatlas.atlas import Atlas
from gaitatlas.atlas.store import stop_reason_class
from gaitatlas.gaits import PoincareMap

NUMERICAL = ("Newton corrector failed", "stalled")
#: how far past the last point the map is probed (section units)
PROBE = 0.05


def numerical(reason: str) -> bool:
    """Whether a stop reason is a numerical failure that nothing went on past."""
    cls = stop_reason_class(reason)
    return (any(cls.startswith(n) for n in NUMERICAL) and "continued with event times" not in reason
            and "goes on past" not in reason)


def probe(pm: PoincareMap, z1: np.ndarray, z0: np.ndarray) -> tuple[float | None, str]:
    """(distance past z1 at which the map first fails, its reason), or (None, "")."""
    d = z1 - z0
    n = np.linalg.norm(d)
    if not n > 0:
        return None, ""
    d = d / n

    def fails(s):
        r = pm(z1 + s * d)
        return None if r.outcome.ok else r.outcome.reason

    lo, hi = 0.0, 1e-7
    while hi < PROBE and fails(hi) is None:
        lo, hi = hi, 2 * hi
    if fails(min(hi, PROBE)) is None:
        return None, ""
    hi = min(hi, PROBE)
    for _ in range(60):
        if hi - lo < 1e-12:
            break
        m = 0.5 * (lo + hi)
        lo, hi = (lo, m) if fails(m) is not None else (m, hi)
    return hi, fails(hi) or ""


def ends(path: str) -> list[dict]:
    out = []
    with Atlas.open(path) as a:
        model = a.meta()["model"]
        params = a.meta().get("params")
        maps: dict[str, PoincareMap] = {}
        for b in a.branches():
            reason = b["stop_reason"] or ""
            if not numerical(reason):
                continue
            pts = a.points(b["id"])
            last = pts[-1]
            row = {"branch": b["id"], "name": b["name"], "pattern": b["pattern"], "points": len(pts),
                   "state": last["state"], "energy": last["energy"], "speed": last["speed"],
                   "stop_reason": reason}
            if "+" not in b["pattern"] and len(pts) >= 2:
                pm = maps.setdefault(b["pattern"], PoincareMap(model, b["pattern"], params))
                z1, z0 = pm.vector(last["state"]), pm.vector(pts[-2]["state"])
                dist, why = probe(pm, z1, z0)
                row["map_fails_past_end"] = dist
                row["map_failure"] = why
            out.append(row)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("atlas")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = ends(args.atlas)
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    for r in rows:
        past = r.get("map_fails_past_end")
        why = (f"map fails {past:.2e} past the end: {r['map_failure']}" if past is not None
               else ("map does not fail within 0.05 past the end: the corrector's failure"
                     if "map_fails_past_end" in r else "timed branch"))
        print(f"B{r['branch']} {r['name']} | {r['points']} pts | v {r['speed']:+.4f} | E {r['energy']:.4f} | "
              f"{stop_reason_class(r['stop_reason'])} | {why}")
    print(f"{len(rows)} branches end in a numerical failure")


if __name__ == "__main__":
    main()
