"""Walking past its mid-stance lift-off above ω 4.80 (docs/results/omega-swing/README.md,
"Walking past its mid-stance lift-off"; docs/models.md §2 Decision 16).

From walking's tangency at ω = 5, 5.5, 6, √50 (the landing leg back at rest length in
double stance, located on walking's timed equations from the ends that ``walking_high.py``
reaches; stored below, Newton locates them again):

* the landing leg's first flight at its birth (:func:`gaitatlas.gaits.timed_pairs.flight_return`):
  lift-off at the guard's first root, the foot back on the ground at ``t_return``, the
  ``ratio`` (t_return − t_peak) / (t_peak − t_first) and the rule's verdict on the landing;
* the ω where that ratio is zero (the flight lands at the leg's length peak, with zero
  loading margin), by the secant method on the tangency curve: below it a branch with the
  flight is born, above it the landing is refused;
* at ω = 5 the branch with the flight (:func:`~gaitatlas.gaits.timed_pairs.pair_branch_start`,
  length 3e-3, then :func:`~gaitatlas.gaits.timed.follow_timed`), where its flight vanishes
  again (a second tangency of walking's equations, located), and walking's old schedule past
  it (followed to its end);
* at ω = 5 grounded running (carried from √5 at E 1.0442 by Newton in steps of 0.05 in ω)
  followed down in speed to its end, and on past it (``follow_through``).

Writes DIR/walking-pair.json (default: this folder)::

    python docs/results/omega-swing/walking_pair.py [DIR]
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
from gaitatlas.gaits.shooting import solve_shooting  # noqa: E402
from gaitatlas.gaits.timed import _away, follow_through, follow_timed  # noqa: E402
from gaitatlas.gaits.timed_critical import event_margin  # noqa: E402
from gaitatlas.jsonsafe import json_safe  # noqa: E402

LIFTOFF_R = 3            # the biped's event index (gaitatlas.models.biped.dynamics.LIFTOFF_R)
#: walking's mid-stance tangency (xd yd alpha_l alpha_r t_liftoff_l t_touchdown_l) and its time
TANGENCY = {
    5.0: ((0.16732652980793977, -0.13351778778213744, -0.05543237650258897, 0.30689224949888066,
           1.5415383818288062, 2.1904060189815078), 0.7401790036722882),
    5.5: ((0.16356243583982066, -0.13404108938408155, -0.04941860417298653, 0.2930147881083084,
           1.5638539670306364, 2.15440854945117), 0.7549465405545639),
    6.0: None, float(np.sqrt(50.0)): None,
}
#: the gait of the old equations past the tangency at which the first flight is measured:
#: a step of this along the branch (section units; E − E* ≈ 1.4e-5); the ratio's zero is
#: also located at the smaller steps PASTS (E − E* ≈ 1.4e-6, 1.4e-7): the ratio still moves
#: with the step there (it is the pair's shape at its birth only in the limit)
PAST = 1e-4
PASTS = (1e-4, 1e-5, 1e-6)
#: the held length (√(l0/g)) of the flight where the branch at ω = 5 is started
START_LENGTH = 3e-3
#: grounded running is carried to ω = 5 at this energy (M g l0)
GR_ENERGY = 1.0442
#: ω = 4.5: a gait of the branch between walking's and grounded running's low-speed ends
#: (found at ω 5 past the flight's arc, carried at fixed energy) and a walking gait at E = 1
#: (walking_high.py's carried start), both solving walking's timed equations
SEG2_45 = (0.25845694027317756, 0.030706014697307465, -0.08864271850363309, 0.32116454791588567,
           0.8545687258143436, 1.5341838207133285)
WALK_45 = (0.23784860068438052, 0.025997995926701458, -0.08883300184509753, 0.31776925966708763,
           0.9100613847457082, 1.6561807112050022)


def tangency(omega: float, guess, t_guess: float):
    st = te.walking(omega, guess)
    at = tp.locate_tangency(st, np.asarray(guess, float), 0, LIFTOFF_R, t_guess)
    return st, at


def past(st, u0, tg, step=PAST):
    t = np.linalg.svd(st.jacobian(u0))[2][-1]
    pr = tp.GuardProbe(st, 0, LIFTOFF_R)
    if pr(u0 + step * t, tg) < pr(u0 - step * t, tg):
        t = -t
    return solve_shooting(st.problem, u0 + step * t, energy=st.energy(u0 + step * t), tol=1e-12).u


def first_flight(omega, guess, t_guess, step=PAST):
    st, at = tangency(omega, guess, t_guess)
    if at is None:
        return None
    u0, tg = at
    fr = tp.flight_return(st, past(st, u0, tg, step), 0, LIFTOFF_R)
    return st, u0, tg, fr


def row(st, u0, tg, fr):
    return {"energy": st.energy(u0), "speed": st.speed(u0), "time": tg, "state": list(u0),
            "residual": float(np.max(np.abs(st.residual(u0)))),
            "flight": None if fr is None else {"t_first": fr.t_first, "t_peak": fr.t_peak, "t_second": fr.t_second,
                                               "t_return": fr.t_return, "ratio": fr.ratio, "verdict": fr.verdict}}


def sign_change(a, b, step=PAST):
    """The ω between a and b ((ω, tangency, its time, ratio)) where the ratio is zero: the
    secant method, each iterate's tangency located from the two last ones' extrapolation."""
    (wa, ua, ta, ra), (wb, ub, tb, rb) = a, b
    hist = []
    for _ in range(12):
        w = wb - rb * (wb - wa) / (rb - ra)
        s = (w - wb) / (wb - wa)
        got = first_flight(w, ub + s * (ub - ua), tb + s * (tb - ta), step)
        if got is None or got[3] is None or got[3].ratio is None:
            return {"omega": None, "history": hist}
        st, u, t, fr = got
        hist.append({"omega": w, "ratio": fr.ratio, "energy": st.energy(u), "speed": st.speed(u), "time": t})
        if abs(fr.ratio) < 1e-9 or abs(w - wb) < 1e-9:
            break
        wa, ua, ta, ra, wb, ub, tb, rb = wb, ub, tb, rb, w, u, t, fr.ratio
    return {"omega": hist[-1]["omega"], "history": hist}


def branch_rows(pieces):
    out = []
    for br, cr in pieces:
        s = br.stride
        E = [s.energy(p) for p in br.points]
        v = [s.speed(p) for p in br.points]
        out.append({"schedule": list(s.schedule.names), "points": len(br.points), "energy": [min(E), max(E)],
                    "speed": [min(v), max(v)], "last": {"energy": E[-1], "speed": v[-1], "state": list(br.points[-1])},
                    "stop": br.stop_reason,
                    "crossing": None if cr is None else {"change": cr.change, "events": list(cr.events),
                                                         "time": cr.at_time}})
    return out


def at_five() -> dict:
    """ω = 5: the branch with the landing leg's flight, where it ends, and walking past it."""
    w = 5.0
    st, u0, tg, fr = first_flight(w, *TANGENCY[w])
    pairs = [p for p in tp.touching_pairs(st, u0, tol=1e-6) if p[1] == LIFTOFF_R]
    ps = tp.pair_branch_start(st, u0, pairs, START_LENGTH)
    s, d = ps.stride, ps.stride.dim
    arc = follow_timed(s, ps.u, ps.tangent, energy_max=1.3, speed_max=2.0, max_points=400, ds=0.002, ds_max=0.01)
    P = np.asarray(arc.points)
    length = P[:, d + 1] - P[:, d]
    E = np.array([s.energy(p) for p in P])
    res = {"start": {"length": START_LENGTH, "energy": s.energy(ps.u), "speed": s.speed(ps.u), "state": list(ps.u),
                     "schedule": list(s.schedule.names), "energy_minus_tangency": s.energy(ps.u) - st.energy(u0)},
           "arc": {"points": len(P), "max_length": float(length.max()), "energy": [float(E.min()), float(E.max())],
                   "stop": arc.stop_reason, "last": list(P[-1])}}
    # where the flight closes: a tangency of walking's equations (the schedule without the pair)
    ul = P[-1]
    g0 = np.concatenate([ul[:d], ul[d + 2:]])
    old = te.walking(w, g0)
    at = tp.locate_tangency(old, g0, 0, LIFTOFF_R, 0.5 * (ul[d] + ul[d + 1]))
    ua, ta = at
    res["vanishes"] = {"energy": old.energy(ua), "speed": old.speed(ua), "time": ta, "state": list(ua),
                       "residual": float(np.max(np.abs(old.residual(ua))))}
    # walking's old schedule past it: the side on which the rule accepts it
    for sgn in (-1.0, 1.0):
        t = _away(old, ua, sgn)
        u1 = solve_shooting(old.problem, ua + 1e-3 * t, energy=old.energy(ua + 1e-3 * t), tol=1e-11).u
        if old.check(u1).ok:
            pieces = follow_through(old, u1, t, max_crossings=2, energy_max=1.3, speed_max=2.0, max_points=300,
                                    ds=0.002, ds_max=0.01)
            res["walking_past"] = {"direction": sgn, "pieces": branch_rows(pieces)}
            lastw = pieces[-1][0]
            ue = lastw.points[-1]
            res["walking_past"]["end_margin"] = event_margin(lastw.stride, ue, 1)
            break
    return res


def grounded_running_five() -> dict:
    st = te.walking(te.RANGE[0], te.GR_END)
    u = solve_shooting(st.problem, np.array(te.GR_END), tol=1e-11).u
    br = follow_timed(st, u, _away(st, u, 1.0), energy_max=GR_ENERGY + 0.002, max_points=200, ds=0.002, ds_max=0.005)
    Es = np.array([st.energy(p) for p in br.points])
    u = solve_shooting(st.problem, br.points[int(np.argmin(np.abs(Es - GR_ENERGY)))], energy=GR_ENERGY, tol=1e-11).u
    w = te.RANGE[0]
    while w < 5.0 - 1e-9:
        w = min(round(w + 0.05, 10), 5.0)
        u = solve_shooting(te.walking(w, u).problem, u, energy=GR_ENERGY, tol=1e-11, max_iter=30).u
    st = te.walking(5.0, u)
    out = {"start": {"energy": st.energy(u), "speed": st.speed(u), "margin": event_margin(st, u, 1),
                     "verdict": st.check(u).reason}}
    pieces = follow_through(st, u, _away(st, u, -1.0), max_crossings=2, energy_max=1.3, speed_max=2.0,
                            max_points=300, ds=0.001, ds_max=0.005)
    out["down"] = branch_rows(pieces)
    return out


def junction_45() -> dict:
    """ω = 4.5: walking (from E = 1 down) and the branch SEG2_45 (down and up) followed to their
    ends; the lift-off graze (rate 0 of the section's lift-off, held at te.OFFSET) located from
    each end; the gait classes along SEG2_45's branch."""
    from gaitatlas.gaits.timed import timed_record
    from gaitatlas.gaits.timed_critical import TimedCondition, TimedParameterStride, locate_condition

    w = 4.5
    rate = TimedCondition("rate", (0,), te.OFFSET)
    out = {}
    for name, u0, sides in (("walking", WALK_45, (-1.0,)), ("between", SEG2_45, (-1.0, 1.0))):
        st = te.walking(w, u0)
        u0 = solve_shooting(st.problem, np.array(u0), tol=1e-12).u
        fam = TimedParameterStride(st, "omega_swing")
        for sgn in sides:
            br = follow_timed(st, u0, _away(st, u0, sgn), energy_max=1.3, speed_max=2.0, max_points=300,
                              ds=0.002, ds_max=0.01)
            g = locate_condition(fam, rate, br.points[-1], w)
            classes = []
            for p in br.points[::max(1, len(br.points) // 8)]:
                r = timed_record(st, p)
                classes.append({"energy": st.energy(p), "speed": st.speed(p), "class": r.gait_class})
            key = f"{name}_{'down' if sgn < 0 else 'up'}"
            out[key] = {"points": len(br.points), "stop": br.stop_reason,
                        "last": {"energy": st.energy(br.points[-1]), "speed": st.speed(br.points[-1])},
                        "graze": {"energy": st.energy(g), "speed": st.speed(g), "state": list(g),
                                  "residual": float(np.max(np.abs(st.residual(g)))), "verdict": st.check(g).reason},
                        "classes": classes, "sample": list(br.points[len(br.points) // 2])}
    a, b = np.array(out["walking_down"]["graze"]["state"]), np.array(out["between_down"]["graze"]["state"])
    out["walking_graze_difference"] = float(np.max(np.abs(a - b)))
    return out


#: the ω grid on which grounded running's low-speed end is classified (the exchange lies in it)
EXCHANGE_GRID = (4.0, 4.4, 4.405, 4.41, 4.415, 4.42, 4.425, 4.45, 4.5)


def exchange() -> dict:
    """Grounded running (carried from √5 at E 1.0442, in ω steps of at most 0.05) followed down
    in speed at each ω of EXCHANGE_GRID: whether it ends at the lift-off graze (the landing's
    loading limit, `graze`) or at a mid-stance lift-off of its landing leg (`flight`)."""
    st = te.walking(te.RANGE[0], te.GR_END)
    u = solve_shooting(st.problem, np.array(te.GR_END), tol=1e-11).u
    br = follow_timed(st, u, _away(st, u, 1.0), energy_max=GR_ENERGY + 0.002, max_points=200, ds=0.002, ds_max=0.005)
    Es = np.array([st.energy(p) for p in br.points])
    u = solve_shooting(st.problem, br.points[int(np.argmin(np.abs(Es - GR_ENERGY)))], energy=GR_ENERGY, tol=1e-11).u
    w, rows = te.RANGE[0], []
    for target in EXCHANGE_GRID:
        while w < target - 1e-12:
            w = min(round(w + 0.05, 10), target)
            u = solve_shooting(te.walking(w, u).problem, u, energy=GR_ENERGY, tol=1e-11, max_iter=30).u
        st = te.walking(w, u)
        br = follow_timed(st, u, _away(st, u, -1.0), energy_max=1.3, speed_max=2.0, max_points=300, ds=0.001,
                          ds_max=0.005)
        last = br.points[-1]
        missed = br.ended_by.missed if br.ended_by is not None else None
        kind = "flight" if missed is not None and missed[2] > 0.5 else "graze"
        rows.append({"omega": w, "end": kind, "energy": st.energy(last), "speed": st.speed(last),
                     "speed_min": float(min(st.speed(p) for p in br.points)), "stop": br.stop_reason})
    return {"rows": rows}


def main(out: Path) -> dict:
    t0 = time.time()
    result = {"omega": {}}
    got = {}
    for w in (5.0, 5.5):
        st, u0, tg, fr = first_flight(w, *TANGENCY[w])
        got[w] = (w, np.asarray(u0, float), tg, fr.ratio)
        result["omega"][repr(w)] = row(st, u0, tg, fr)
    # 6 and √50 from the 5.5 tangency, carried in ω steps of 0.25 (Newton on the tangency)
    u, t, w = np.array(TANGENCY[5.5][0]), TANGENCY[5.5][1], 5.5
    for target in (6.0, float(np.sqrt(50.0))):
        while w < target - 1e-12:
            w = min(w + 0.25, target)
            st, at = tangency(w, u, t)
            u, t = at
        st, u0, tg, fr = first_flight(w, u, t)
        result["omega"][repr(w)] = row(st, u0, tg, fr)
    result["ratio_zero"] = {}
    for step in PASTS:
        ends = [(w, u, t, first_flight(w, u, t, step)[3].ratio) for w, u, t, _ in (got[5.0], got[5.5])]
        result["ratio_zero"][repr(step)] = sign_change(*ends, step)
    result["at_5"] = at_five()
    result["grounded_running_5"] = grounded_running_five()
    result["junction_4.5"] = junction_45()
    result["exchange"] = exchange()
    result["seconds"] = time.time() - t0
    out.mkdir(parents=True, exist_ok=True)
    (out / "walking-pair.json").write_text(json.dumps(json_safe(result), indent=1, sort_keys=True) + "\n")
    return result


if __name__ == "__main__":
    res = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent)
    for w, r in res["omega"].items():
        f = r["flight"]
        print(f"omega {float(w):.6f}: tangency E {r['energy']:.7f} v {r['speed']:.5f} t {r['time']:.5f}; first flight "
              f"ratio {f['ratio']:+.5f}, landing {f['verdict'] or 'loaded'}")
    for step, z in res["ratio_zero"].items():
        h = z["history"][-1]
        print(f"step {step}: the ratio is zero at omega {z['omega']:.6f} (E {h['energy']:.7f} v {h['speed']:.5f}; "
              f"{len(z['history'])} secant steps, last ratio {h['ratio']:.1e})")
    a = res["at_5"]
    print(f"omega 5: start {a['start']['schedule']} E {a['start']['energy']:.8f} v {a['start']['speed']:.5f}; arc "
          f"{a['arc']['points']} points, longest flight {a['arc']['max_length']:.5f}, E {a['arc']['energy']}, "
          f"{a['arc']['stop']}")
    print(f"   the flight vanishes at E {a['vanishes']['energy']:.8f} v {a['vanishes']['speed']:.5f} "
          f"t {a['vanishes']['time']:.5f}")
    for p in a.get("walking_past", {}).get("pieces", []):
        print(f"   walking past it: {p['schedule']} {p['points']} points, E {p['energy']}, v {p['speed']}, last "
              f"E {p['last']['energy']:.7f} v {p['last']['speed']:.5f}: {p['stop']}")
    g = res["grounded_running_5"]
    print(f"omega 5 grounded running from E {g['start']['energy']:.4f} v {g['start']['speed']:.5f} "
          f"({g['start']['verdict']})")
    for p in g["down"]:
        print(f"   {p['schedule']} {p['points']} points, E {p['energy']}, v {p['speed']}, last E "
              f"{p['last']['energy']:.7f} v {p['last']['speed']:.5f}: {p['stop']} {p['crossing']}")
    j = res["junction_4.5"]
    for k in ("walking_down", "between_down", "between_up"):
        r = j[k]
        print(f"omega 4.5 {k}: {r['points']} points, last E {r['last']['energy']:.7f} v {r['last']['speed']:.5f} "
              f"({r['stop'][:60]}); graze E {r['graze']['energy']:.9f} v {r['graze']['speed']:.7f}: "
              f"{r['graze']['verdict'][:60]}")
        print("    classes: " + ", ".join(f"v {c['speed']:.3f} {c['class']}" for c in r["classes"]))
    print(f"omega 4.5: walking's graze and the lower graze of the branch between differ by "
          f"{j['walking_graze_difference']:.1e} in state")
    for r in res["exchange"]["rows"]:
        print(f"omega {r['omega']:.3f}: grounded running down to v {r['speed_min']:.5f}, ends at v {r['speed']:.5f} "
              f"E {r['energy']:.7f} ({r['end']}: {r['stop'][:70]})")
    print(f"{res['seconds']:.0f} s")
