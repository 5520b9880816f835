"""Walking above ω 4.80 (docs/results/omega-swing/README.md, "Walking above ω ≈ 4.80"):
carried from ω = 3.5 at E = 1 (Newton at fixed energy, ω in steps of 0.05), then at
ω = 5, 5.5, 6 followed down in energy with the event times as unknowns
(:func:`gaitatlas.gaits.timed.follow_through`, which inserts a pair of events where one appears,
M14 item 4). At each branch's end the pair insertion is tried by hand as
:func:`gaitatlas.gaits.timed_pairs.pair_appears` does it (the pair at the missed event's two
roots, Newton at the rejected point's energy) and its result printed: the times of the pair;
and the events that the event-driven map fires from gaits of the old equations a little past
the end (where the flow goes once the pair has appeared).

Writes DIR/walking-high.json (default: this folder)::

    python docs/results/omega-swing/walking_high.py [DIR]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import timed_ends as te  # noqa: E402

from gaitatlas.gaits import timed_pairs as tp  # noqa: E402
from gaitatlas.gaits.shooting import EventSchedule, solve_shooting  # noqa: E402
from gaitatlas.gaits.timed import TimedStride, follow_through, follow_timed  # noqa: E402
from gaitatlas.jsonsafe import json_safe  # noqa: E402

E0 = 1.0
TARGETS = (5.0, 5.5, 6.0)


def tangent_down(st, u):
    t = np.linalg.svd(st.jacobian(u))[2][-1]
    return -t if st.energy(u + 1e-5 * t) > st.energy(u) else t


def try_pair(br) -> dict | None:
    """The pair insertion at the end of ``br`` (a missed event), as pair_appears does it."""
    end = br.ended_by
    if end is None or end.missed is None or br.rejected is None:
        return None
    st, u = br.stride, np.asarray(br.rejected, float)
    i, k, t_ev = end.missed
    j = st.model.timed_event_partner(k)
    names = st.pmap.spec.event_names
    roots = tp._pair_roots(st, u, i, k, t_ev)
    out = {"missed": names[k], "partner": None if j is None else names[j], "roots": roots}
    if roots is None or j is None:
        return out
    new = TimedStride(st.pmap, tp._with_pair(st.schedule, i, k, j, *roots, names))
    d = st.dim
    guess = np.concatenate([u[:d], u[d:d + i], list(roots), u[d + i:]])
    sol = solve_shooting(new.problem, guess, energy=st.energy(u), tol=1e-10, max_iter=20)
    out.update({"converged": bool(sol.converged), "times": list(map(float, sol.u[d:])),
                "pair_length": float(sol.u[d + i + 1] - sol.u[d + i]),
                "verdict": new.check(sol.u).reason if sol.converged else None})
    out["event_driven"] = event_driven_past(br)
    return out


def event_driven_past(br, steps=(2e-4, 1e-3, 3e-3)) -> list[dict]:
    """The events the event-driven map fires from the section state of the old equations'
    gait a little past the branch's end (``steps`` in energy, M g l0): where the flow goes
    once the pair has appeared, and how far that stride is from closing (its residual on the
    timed equations of the schedule it fired)."""
    st, u_last = br.stride, np.asarray(br.points[-1], float)
    e_last = st.energy(u_last)
    t = np.linalg.svd(st.jacobian(u_last))[2][-1]
    if st.energy(u_last + 1e-5 * t) < e_last:
        t = -t
    rate = (st.energy(u_last + 1e-6 * t) - e_last) / 1e-6
    names, d, rows = st.pmap.spec.event_names, st.dim, []
    for de in steps:
        sol = solve_shooting(st.problem, u_last + t * de / rate, energy=e_last + de, tol=1e-11)
        if not sol.converged:
            continue
        tr = st.pmap.trajectory(sol.u[:d], dt_out=0)
        evs = [(names[int(e.kind)] if not hasattr(e, "name") else e.name, float(e.t)) for e in tr.events]
        sched = EventSchedule(tuple(names.index(n) for n, _ in evs), tuple(n for n, _ in evs),
                              np.array([x for _, x in evs]))
        res = TimedStride(st.pmap, sched).residual(np.concatenate([sol.u[:d], sched.times]))
        rows.append({"energy_step": de, "events": evs, "outcome": tr.outcome.reason,
                     "residual": float(np.max(np.abs(res)))})
    return rows


def main(out: Path) -> dict:
    t0 = time.time()
    st = te.walking(3.5, te.WALK_END)
    u = solve_shooting(st.problem, np.array(te.WALK_END), tol=1e-11).u
    br = follow_timed(st, u, -tangent_down(st, u), energy_max=E0 + 0.01, max_points=200, ds=0.005, ds_max=0.01)
    E = np.array([st.energy(p) for p in br.points])
    u = solve_shooting(st.problem, br.points[int(np.argmax(E >= E0))], energy=E0, tol=1e-11).u
    w, starts = 3.5, {}
    while w < max(TARGETS) - 1e-9:
        w = round(w + 0.05, 10)
        sol = solve_shooting(te.walking(w, u).problem, u, energy=E0, tol=1e-11, max_iter=30)
        if not sol.converged:
            break
        u = sol.u
        if any(abs(w - x) < 1e-9 for x in TARGETS):
            starts[w] = u.copy()
    result = {"energy": E0, "omega": {}}
    for w, u in starts.items():
        st = te.walking(w, u)
        pieces = []
        for br, cr in follow_through(st, u, tangent_down(st, u), max_crossings=4, energy_max=1.3, speed_max=2.0,
                                     max_points=400, ds=0.002, ds_max=0.01):
            s = br.stride
            Es, vs = [s.energy(p) for p in br.points], [s.speed(p) for p in br.points]
            pieces.append({"schedule": list(s.schedule.names), "points": len(br.points),
                           "fold_energy": min(Es), "speed_at_fold": vs[int(np.argmin(Es))],
                           "last_energy": Es[-1], "last_speed": vs[-1], "stop": br.stop_reason,
                           "crossing": None if cr is None else {"change": cr.change, "events": list(cr.events)},
                           "pair_by_hand": try_pair(br) if cr is None else None})
        result["omega"][str(w)] = {"start_speed": st.speed(u), "pieces": pieces}
    result["seconds"] = time.time() - t0
    out.mkdir(parents=True, exist_ok=True)
    (out / "walking-high.json").write_text(json.dumps(json_safe(result), indent=1, sort_keys=True) + "\n")
    return result


if __name__ == "__main__":
    res = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent)
    for w, r in res["omega"].items():
        for p in r["pieces"]:
            print(f"omega {w}: {p['schedule']} fold E {p['fold_energy']:.5f} (v {p['speed_at_fold']:.4f}), last E "
                  f"{p['last_energy']:.5f} v {p['last_speed']:.4f}: {p['stop']}")
            if p["pair_by_hand"]:
                q = {k: v for k, v in p["pair_by_hand"].items() if k != "event_driven"}
                print("   pair by hand:", json.dumps(json_safe(q))[:300])
                for r in p["pair_by_hand"]["event_driven"]:
                    print(f"   event-driven map {r['energy_step']:g} past the end: "
                          + ", ".join(f"{n} {t:.4f}" for n, t in r["events"]) + f" (residual {r['residual']:.2f})")
    print(f"{res['seconds']:.0f} s")
