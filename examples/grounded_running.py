"""Running into grounded running with the generic event-time mechanism (docs/models.md M14).

From a running gait of the default biped whose landing foot comes back *up*
to the ground (it passed below it in swing: the event-driven map, whose B4
fires only on a downward crossing, never finds it), the timed branch
(:mod:`gaitatlas.gaits.timed`: the shooting equations with the event times as
unknowns and the timed feasibility rule) is followed down in speed; where
the right lift-off crosses the left touch-down (the flight vanishes) it goes
on in the walking pattern ``symmetric-single-double-stance`` as grounded
running, through a period doubling, to where the landing leg stops being
loaded (§2 Decision 12). No model-specific code: the biped only answers the
model hooks (``timed_discrete_state``, ``timed_event_check``,
``timed_patterns``).

Run:  python examples/grounded_running.py [--json]
The numbers are those of §2 Decision 9's scheduled stage: flight vanishing
at v 0.348, E 1.0445, a period doubling at v 0.246, the end at the loading
limit (v 0.240).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

#: a running gait of the biped (section: the right touch-down, pattern
#: symmetric-single-stance; the times of the right lift-off and of the left
#: touch-down, √(l0/g)), to 8 digits; Newton corrects it at its energy
from gaitatlas.models.biped.timed import TIMED_RUNNING as RUNNING  # noqa: E402


def running_start(params=None):
    """(stride, u, tangent towards lower speed) of the corrected running gait."""
    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
    from gaitatlas.gaits.timed import TimedStride

    pmap = PoincareMap("biped", "symmetric-single-stance", params, rtol=1e-12, atol=1e-12)
    names = ("liftoff_r", "touchdown_l")
    kinds = tuple(pmap.spec.event_names.index(n) for n in names)
    times = np.array([RUNNING["t_" + n] for n in names])
    stride = TimedStride(pmap, EventSchedule(kinds, names, times))
    u0 = np.array([RUNNING[k] for k in stride.keys])
    sol = solve_shooting(stride.problem, u0, tol=1e-11)
    if not sol.converged:
        raise RuntimeError(f"the running gait did not converge: {sol.newton.reason}")
    t = np.linalg.svd(stride.jacobian(sol.u))[2][-1]
    return stride, sol.u, (-t if t[0] > 0 else t)


def grounded_running(params=None, ds_max: float = 0.02):
    """The pieces of :func:`~gaitatlas.gaits.timed.follow_through` from the running gait, and a summary."""
    from gaitatlas.gaits.timed import follow_through

    stride, u, t = running_start(params)
    pieces = follow_through(stride, u, t, max_crossings=2, ds_max=ds_max, max_points=300)
    summary = {"pieces": []}
    for br, cr in pieces:
        st = br.stride
        speeds = [st.speed(p) for p in br.points]
        piece = {"pattern": st.pmap.pattern.name, "events": list(st.schedule.names), "points": len(br.points),
                 "speed_range": [min(speeds), max(speeds)], "end": br.stop_reason,
                 "period_doublings": [{"speed": pd.speed, "energy": st.energy(pd.u),
                                       "multipliers": [[float(m.real), float(m.imag)] for m in pd.multipliers]}
                                      for pd in br.period_doublings],
                 "lowest_speed": min(speeds, key=abs)}
        if cr is not None and cr.at is not None:
            piece["footfall_change"] = {"events": cr.events, "to_pattern": cr.stride.pmap.pattern.name,
                                        "speed": st.speed(cr.at), "energy": st.energy(cr.at),
                                        "state": st.as_dict(cr.at)}
        summary["pieces"].append(piece)
    return pieces, summary


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args(argv)
    _, summary = grounded_running()
    if args.json:
        print(json.dumps(summary, indent=1))
        return
    for p in summary["pieces"]:
        lo, hi = p["speed_range"]
        print(f"{p['pattern']} ({' '.join(p['events'])}): {p['points']} points, v {lo:.4f} … {hi:.4f}")
        for pd in p["period_doublings"]:
            print(f"  period doubling at v {pd['speed']:.4f}, E {pd['energy']:.5f}")
        if "footfall_change" in p:
            fc = p["footfall_change"]
            print(f"  footfall change ({', '.join(fc['events'])}) at v {fc['speed']:.4f}, E {fc['energy']:.5f}"
                  f" -> {fc['to_pattern']}")
        print(f"  ends: {p['end']}")
    print(f"lowest speed {summary['pieces'][-1]['lowest_speed']:.4f}")


if __name__ == "__main__":
    main()
