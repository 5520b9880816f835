"""Where the biped's forward skipping branches end, and whether one meets forward hopping
(issue 13, docs/models.md §2 Decision 17; docs/atlas.md, "Skipping past E 3").

Reads an atlas of the skipping and hopping patterns beyond the default limits,

    gaitatlas explore biped -p symmetric-double-stance -p asymmetric-double-stance \\
        --energy-max 100 --speed-max 20 --max-branches 400 --out skip.sqlite

(238 CPU s, 12.8 min wall at load 9–12; 126 branches, 13 356 points), and writes
``docs/results/skipping-ends.json``:

- ``branches``: every forward branch of a skipping gait (gait class ``skipping``,
  the backward ones are their mirror images, M16) and every timed branch that
  goes on from one (a ``footfall_change`` or ``swing_graze`` whose branches
  include a skipping one): pattern, speed and energy ranges, stop reason, the last
  point's state, the lowest COM height over that gait's (half) stride (the
  compiled engine; ``tests/test_skipping_ends.py`` checks it with scipy) and the
  distance (section coordinates ẋ, ẏ, α_l, α_r) from the last point and from the
  whole branch to the nearest stored hopping gait (legs together, α_l = α_r);
- ``slow_skipping``: the slow skipping with one swing oscillation (from skipping in
  place at E 1.1398), which the event-driven map follows to v 0.541, E 1.1679, where
  the right leg's second landing and the left landing coincide (a kink of the map:
  ``stalled``). From its point ``START_INDEX`` the timed equations
  (:func:`gaitatlas.gaits.timed.follow_through`) cross it: the located crossing, the
  new schedule and pattern, and the end of the stretch beyond.

Run: ``.venv/bin/python docs/results/skipping_ends.py ATLAS [--write docs/results/skipping-ends.json]``
Units: √(g l0), M g l0, √(l0/g).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from gaitatlas.atlas import Atlas
from gaitatlas.atlas.store import stop_reason_class
from gaitatlas.continuation import EvaluationFailure
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
from gaitatlas.gaits.timed import TimedGait, TimedStride, follow_through, footfall_schedule

KEYS = ("xd", "yd", "alpha_l", "alpha_r")
#: the point of the slow skipping branch the timed equations start from (the
#: branch's last points creep onto the kink; from here the timed branch has
#: points on both sides of nothing but the crossing)
START_INDEX = 9


def _min_height(pattern: str, state: dict) -> float:
    """The lowest COM height y over the gait's (half) stride (l0)."""
    if pattern.endswith("+times"):
        tr = TimedGait("biped", pattern, state).simulate(1, dt_out=0.001)
    else:
        pm = PoincareMap("biped", pattern, rtol=1e-12, atol=1e-12)
        tr = pm.trajectory(np.array([state[k] for k in pm.keys]), dt_out=0.001)
    return float(np.min(np.asarray(tr.y)[:, 1]))


def _slow_skipping(points: list[dict]) -> dict:
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    z = np.array([points[START_INDEX]["state"][k] for k in pm.keys])
    zp = np.array([points[START_INDEX - 3]["state"][k] for k in pm.keys])
    sched = footfall_schedule(pm, z, EventSchedule.from_map(pm, z))
    st = TimedStride(pm, sched)
    sol = solve_shooting(st.problem, np.concatenate([z, sched.times]), tol=1e-11)
    t = np.linalg.svd(st.jacobian(sol.u))[2][-1]
    if np.dot(t[:pm.dim], z - zp) < 0:
        t = -t                                     # on in the branch's direction (faster)
    pieces = follow_through(st, sol.u, t, max_crossings=1, energy_max=100.0, speed_max=20.0, max_points=200,
                            ds_max=0.02)
    out = {"start": {k: float(v) for k, v in zip(pm.keys, z)}, "start_index": START_INDEX, "pieces": []}
    for br, cr in pieces:
        s = br.stride
        piece = {"pattern": s.pmap.pattern.name, "schedule": list(s.schedule.names), "keys": list(s.keys),
                 "points": len(br.points), "first": [float(x) for x in br.points[0]],
                 "last": [float(x) for x in br.points[-1]],
                 "speed": [float(s.speed(br.points[0])), float(s.speed(br.points[-1]))],
                 "energy": [float(s.energy(br.points[0])), float(s.energy(br.points[-1]))],
                 "stop_reason": br.stop_reason}
        if cr is not None:
            piece["crossing"] = {"events": cr.events, "change": cr.change,
                                 "at": None if cr.at is None else [float(x) for x in cr.at],
                                 "speed": None if cr.at is None else float(s.speed(cr.at)),
                                 "energy": None if cr.at is None else float(s.energy(cr.at)),
                                 "to_pattern": cr.stride.pmap.pattern.name,
                                 "to_schedule": list(cr.stride.schedule.names)}
        out["pieces"].append(piece)
    return out


H_SPLIT = 1e-6


def _split_matrix() -> tuple[np.ndarray, np.ndarray]:
    """(M, M⁻¹): z = M w with w = (ẋ, ẏ, (α_l + α_r)/2, α_l − α_r) (keys xd, yd, alpha_l, alpha_r)."""
    M = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 1, -0.5]], float)
    return M, np.linalg.inv(M)


def split_multiplier(pattern: str, state: dict, side: int = 0) -> float:
    """The multiplier of the split mode δ = α_l − α_r of a hopping gait (legs
    together: α_l = α_r is invariant, so the monodromy in w = (ẋ, ẏ, σ, δ) has
    the block form [[A, b], [0, c]] and c is the mode's multiplier) of the
    half-stride map of ``symmetric-double-stance``: event-driven, a central
    difference in δ (``side`` 0) or the second-order one-sided one towards
    δ > 0 or < 0 (``side`` ±1: the map has a kink where the legs part); timed
    (``+times``), the timed map's exact monodromy. c = +1: a skipping branch
    (the lead alternates) leaves hopping; c = −1: a galloping one (the same lead)."""
    M, Mi = _split_matrix()
    if pattern.endswith("+times"):
        g = TimedGait("biped", pattern, state)
        return float((Mi @ g.stride.monodromy(g.u) @ M)[3, 3])
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-12, atol=1e-12)
    z = np.array([state[k] for k in pm.keys])
    e = M[:, 3] * H_SPLIT

    def d(zz):
        r = pm(zz)
        if not r.outcome.ok:
            raise RuntimeError(r.outcome.reason)
        return float((Mi @ r.z)[3])
    if side == 0:
        return (d(z + e) - d(z - e)) / (2 * H_SPLIT)
    return side * (-3 * d(z) + 4 * d(z + side * e) - d(z + 2 * side * e)) / (2 * H_SPLIT)


def hopping_split(brs: dict, pts: dict) -> list[dict]:
    """The split-mode multiplier along every forward-hopping branch of the
    half-stride hopping pattern (event-driven and timed) and along the
    full-stride branches whose gaits that pattern does not hold."""
    out = []
    for i, b in sorted(brs.items()):
        p = pts[i]
        if b["gait_classes"][:1] != ["hopping"] or max(q["speed"] for q in p) < 0.05:
            continue
        if b["pattern"] not in ("symmetric-double-stance", "symmetric-double-stance+times",
                                "asymmetric-double-stance"):
            continue
        if b["pattern"] == "asymmetric-double-stance" and not str(b["name"]).startswith("hopping"):
            continue
        sides = (1, -1) if b["pattern"] == "asymmetric-double-stance" else (0,)
        rows = []
        for q in p[::max(1, len(p) // 40)] + [p[-1]]:
            if abs(q["state"]["alpha_l"] - q["state"]["alpha_r"]) > 1e-8:
                continue                                   # past a landing graze: split by the section's placement
            try:
                cs = [split_multiplier(b["pattern"], q["state"], s) for s in sides]
            except (RuntimeError, EvaluationFailure, MapFailure):
                continue                                   # the map fails there (a fall just past the end)
            rows.append([q["energy"], q["speed"]] + cs)
        if rows:
            out.append({"id": i, "name": b["name"], "pattern": b["pattern"], "sides": list(sides),
                        "samples": rows, "state_first": p[0]["state"], "state_last": p[-1]["state"]})
    return out


def ends(path: str) -> dict:
    with Atlas.open(path) as a:
        brs = {b["id"]: b for b in a.branches()}
        pts = {i: a.points(i) for i in brs}
        bifs = a.bifurcations()
    hop = np.array([[p["state"][k] for k in KEYS] for i in brs for p in pts[i]
                    if p["gait_class"] == "hopping" and all(k in p["state"] for k in KEYS)])
    skipping = {i for i, b in brs.items() if "skipping" in b["gait_classes"]}
    onward = {i for f in bifs if f["kind"] in ("footfall_change", "swing_graze") and set(f["branches"]) & skipping
              for i in f["branches"] if brs[i]["pattern"].endswith("+times")}
    rows = []
    for i in sorted(skipping | onward):
        b, p = brs[i], pts[i]
        if max(q["speed"] for q in p) < 0.05 or (i in skipping and "hopping" in b["gait_classes"]):
            continue          # backward (mirror images), in place, or forward hopping itself
        last = p[-1]
        row = {"id": i, "name": b["name"], "pattern": b["pattern"], "points": len(p),
               "speed_range": b["speed_range"], "energy_range": b["energy_range"],
               "stop_reason": b["stop_reason"], "stop_class": stop_reason_class(b["stop_reason"] or ""),
               "last": {"speed": last["speed"], "energy": last["energy"], "state": last["state"],
                        "multipliers": last["multipliers"]},
               "min_height_last": _min_height(b["pattern"], last["state"])}
        if all(k in last["state"] for k in KEYS) and hop.size:
            zs = np.array([[q["state"][k] for k in KEYS] for q in p])
            d = np.linalg.norm(zs[:, None, :] - hop[None, :, :], axis=2)
            row["hopping_distance_last"] = float(d[-1].min())
            row["hopping_distance_min"] = float(d.min())
        rows.append(row)
    slow = next(i for i in sorted(skipping) if brs[i]["pattern"] == "symmetric-double-stance"
                and brs[i]["name"].startswith("skipping, forward, 1 swing osc.")
                and brs[i]["energy_range"][0] > 1.1 and brs[i]["speed_range"][0] > 0)
    with Atlas.open(path) as a:
        meta = a.meta()
    return {"atlas": {"options": {k: meta["options"][k] for k in ("patterns", "energy_max", "speed_max")},
                      "branches": len(brs), "points": sum(len(v) for v in pts.values())},
            "branches": rows, "slow_skipping": {"branch": slow, **_slow_skipping(pts[slow])},
            "hopping_split": hopping_split(brs, pts),
            "galloping_points": [{"id": f["id"], "energy": f["energy"], "speed": f["speed"], "state": f["state"],
                                  "branches": f["branches"]} for f in bifs
                                 if f["kind"] == "period_doubling" and f["pattern"].startswith("symmetric-double-stance")
                                 and any(b for b in f["branches"] if brs[b]["gait_classes"][:1] == ["hopping"])
                                 and (f["speed"] or 0) > 0.05]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("atlas")
    ap.add_argument("--write", metavar="JSON", help="write the result there (else print it)")
    args = ap.parse_args(argv)
    out = ends(args.atlas)
    text = json.dumps(out, indent=1) + "\n"
    if args.write:
        with open(args.write, "w") as f:
            f.write(text)
    for r in out["branches"]:
        print(f"B{r['id']} {r['pattern']} {r['name']}: v {r['speed_range'][0]:.3f}..{r['speed_range'][1]:.3f} "
              f"E {r['energy_range'][0]:.3f}..{r['energy_range'][1]:.3f}; min y {r['min_height_last']:.4g}; "
              f"hop dist {r.get('hopping_distance_min', float('nan')):.3g}; {r['stop_class']}")
    for h in out["hopping_split"]:
        c = np.array([r[2:] for r in h["samples"]])
        print(f"B{h['id']} {h['pattern']} {h['name']}: split multiplier {c.min():+.4f}..{c.max():+.4f} "
              f"(sides {h['sides']}; E {h['samples'][0][0]:.3f}..{h['samples'][-1][0]:.3f})")
    for pc in out["slow_skipping"]["pieces"]:
        print(pc["pattern"], pc["schedule"], pc["points"], "v", pc["speed"], "E", pc["energy"], pc["stop_reason"][:120])
    if not args.write:
        print(text)


if __name__ == "__main__":
    main()
