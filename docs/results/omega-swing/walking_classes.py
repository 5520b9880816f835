"""The gait classes along the branch that contains walking, ω over (4.40, √50)
(docs/results/omega-swing/README.md, "Is walking's branch the merge?"; docs/models.md §2 Decision 16).

Walking at E = 1 (``walking_pair.WALK_45``, ω 4.5; carried in ω by Newton at fixed energy, steps of at
most 0.05) is followed up and down in energy with the event times as unknowns (``follow_through``: pairs
appearing are inserted, M14 item 4); every point is classed by the model's own classifier
(``timed_record(...).gait_class``, the vertical GRF's humps) and the points where the class changes are
listed (v, E).

Writes DIR/walking-classes.json (default: this folder)::

    python docs/results/omega-swing/walking_classes.py [DIR] [--omega 4.75,5.25]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import timed_ends as te  # noqa: E402
import walking_pair as wp  # noqa: E402

from gaitatlas.gaits.shooting import solve_shooting  # noqa: E402
from gaitatlas.gaits.timed import _away, follow_through, timed_record  # noqa: E402
from gaitatlas.jsonsafe import json_safe  # noqa: E402

OMEGAS = (4.5, 4.75, 5.25)


def carried(w: float) -> np.ndarray:
    u, w0 = np.array(wp.WALK_45), 4.5
    st = te.walking(w0, u)
    u = solve_shooting(st.problem, u, tol=1e-12).u
    while abs(w0 - w) > 1e-12:
        w0 = round(w0 + float(np.clip(w - w0, -0.05, 0.05)), 10)
        u = solve_shooting(te.walking(w0, u).problem, u, energy=1.0, tol=1e-11, max_iter=30).u
    return u


def survey(w: float) -> dict:
    u = carried(w)
    st = te.walking(w, u)
    out = {"omega": w, "start": {"energy": st.energy(u), "speed": st.speed(u)}}
    for sgn, key in ((1.0, "one_way"), (-1.0, "other_way")):
        pieces = follow_through(st, u, _away(st, u, sgn), max_crossings=2, energy_max=1.3, speed_max=2.0,
                                max_points=300, ds=0.002, ds_max=0.01)
        rows = wp.branch_rows(pieces)
        for (br, _), r in zip(pieces, rows):
            s = br.stride
            seq, prev = [], None
            for p in br.points:
                c = timed_record(s, p).gait_class
                if c != prev:
                    seq.append({"class": c, "energy": s.energy(p), "speed": s.speed(p)})
                    prev = c
            r["classes"] = seq
        out[key] = rows
    return out


def main(out: Path, omegas=OMEGAS) -> dict:
    t0 = time.time()
    res = {"omega": {}}
    for w in omegas:
        res["omega"][repr(w)] = survey(w)
        print(f"omega {w}: done ({time.time() - t0:.0f} s)", flush=True)
    res["seconds"] = time.time() - t0
    out.mkdir(parents=True, exist_ok=True)
    (out / "walking-classes.json").write_text(json.dumps(json_safe(res), indent=1, sort_keys=True) + "\n")
    return res


if __name__ == "__main__":
    argv = sys.argv[1:]
    omegas = OMEGAS
    if "--omega" in argv:
        i = argv.index("--omega")
        omegas = tuple(float(x) for x in argv[i + 1].split(","))
        argv = argv[:i] + argv[i + 2:]
    res = main(Path(argv[0]) if argv else Path(__file__).parent, omegas)
    for w, r in res["omega"].items():
        print(f"omega {float(w):.4f}: start E {r['start']['energy']:.4f} v {r['start']['speed']:.4f}")
        for key in ("one_way", "other_way"):
            for p in r[key]:
                print(f"  {key} {p['schedule']} {p['points']} points, E {p['energy']}, v {p['speed']}: {p['stop'][:70]}")
                print("    " + " -> ".join(f"{c['class']} (v {c['speed']:.4f}, E {c['energy']:.5f})"
                                           for c in p["classes"]))
