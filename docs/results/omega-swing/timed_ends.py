"""The ends of the biped's walking and grounded-running branches followed in (E, omega_swing)
with the event times as unknowns (docs/results/omega-swing/README.md, docs/models.md M14, M11).

Three codimension-one points of timed branches (:mod:`gaitatlas.gaits.timed_critical`),
each continued over omega_swing in [√5, √50] (k_leg = 20):

* ``flight-vanishing``: grounded running's footfall change, where the right
  lift-off meets the left touch-down of the running pattern
  (``symmetric-single-stance``, schedule liftoff_r, touchdown_l; a crossing);
* ``grounded-running-end``: grounded running's low-speed end, the loading
  limit (pattern ``symmetric-single-double-stance``, schedule liftoff_l,
  touchdown_l). For these reversible half strides the landing leg's loading
  margin equals the rate of the lift-off's function (to 1e-9), so the end is
  a lift-off graze, followed as the ``rate`` condition of the lift-off
  (regular there; the margin condition is not: the lift-off time has no
  first-order effect at a graze) held at 1e-7 so that the landing stays
  accepted;
* ``grounded-running-2-end``: the same at the low-speed end of another
  grounded-running branch, found from the running start at √50;
* ``walking-end``: the same condition at walking's low-speed end (the
  branch "4-beat hopping → skipping → walking → grounded running" of the
  ω = 3.5 atlas, whose event-driven continuation stalls there).

The starts are points of the three branches (17 digits, Newton corrects
them): grounded running's from ``examples/grounded_running.py`` at √5,
walking's from the timed continuation of the ω = 3.5 atlas's walking
branch. Along walking's curve the point where the landing leg of the
section starts to lengthen at once (``margin_end``) is the zero of that
leg's second derivative right after the landing (:func:`walking_end`; at it
the curve's augmented system is singular, so the derivative is taken on
both sides away from it and the root interpolated): past it the loading
limit is no longer walking's end. Independent check: at ω = 5 the flight-vanishing point is
located again by a one-parameter timed continuation at fixed ω and
:func:`~gaitatlas.gaits.timed.locate_crossing`.

Writes DIR/timed-critical.json (records ``{params, kind, energy, state, ...}``)
and DIR/timed-curves.json (default: this folder)::

    python docs/results/omega-swing/timed_ends.py [DIR]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule
from gaitatlas.gaits.timed import TimedStride, follow_timed, locate_crossing
from gaitatlas.gaits.timed_critical import (TimedCondition, TimedParameterStride, event_margin,
                                            follow_timed_condition, locate_condition)
from gaitatlas.jsonsafe import json_safe

RANGE = (float(np.sqrt(5.0)), float(np.sqrt(50.0)))
ENERGY = (0.9, 3.0)
#: a walking-end point whose landing's margin is below this (√(g l0)) is no longer walking's end:
#: the landing there is refused (the identity margin = lift-off rate, which holds to ~1e-7, broke)
MARGIN_FLOOR = -1e-5
#: the rate of the lift-off's function held at this (√(g l0)): the landing's margin stays ≥ 0
OFFSET = 1e-7
#: grounded running where the flight vanishes, ω = √5 (xd yd alpha_r alpha_l alphad_l t_liftoff_r t_touchdown_l)
CROSS = (0.36888359791107583, -2.860470376861419e-13, 0.21740527469448714, -0.2174052746946559,
         -0.36020022905906357, 1.2403820058220913, 1.2403820058220913)
#: grounded running at its loading limit, ω = √5 (xd yd alpha_l alpha_r t_liftoff_l t_touchdown_l)
GR_END = (0.2536561295363524, 0.04363340641710226, -0.14734041049654867, 0.17036629220631064,
          0.09170156231212384, 1.3248493091478433)
#: another grounded-running branch at its loading limit, ω = √50 (the model's running start,
#: corrected by Newton at √50, reaches it: examples/grounded_running.py's mechanism)
GR2_END = (0.18203900918254187, 0.022119940830130934, -0.11286409118252033,
           0.12096911551881515, 0.044804190789722996, 1.3640526306905114)
#: walking at its loading limit, ω = 3.5
WALK_END = (0.15874304937924752, 0.048463129643210145, -0.07252170213600155, 0.296329560709157,
            1.2905555581519121, 2.2308641612119557)


def stride(pattern: str, names: tuple[str, ...], omega: float, times) -> TimedStride:
    pm = PoincareMap("biped", pattern, {"omega_swing": float(omega), "k_leg": 20.0}, rtol=1e-12, atol=1e-12)
    kinds = tuple(pm.spec.event_names.index(n) for n in names)
    return TimedStride(pm, EventSchedule(kinds, names, np.asarray(times, float)))


def running(omega, u):
    return stride("symmetric-single-stance", ("liftoff_r", "touchdown_l"), omega, np.asarray(u)[5:])


def walking(omega, u):
    return stride("symmetric-single-double-stance", ("liftoff_l", "touchdown_l"), omega, np.asarray(u)[4:])


def curve_json(name, cur, make):
    rows = []
    for U, E in zip(cur.points, cur.energy):
        st = make(U[-1], U[:-1])
        rows.append({"omega_swing": float(U[-1]), "energy": float(E), "speed": st.speed(U[:-1])})
    return {"name": name, "condition": cur.condition.kind, "events": list(cur.condition.events),
            "pattern": cur.pattern, "ends": cur.stops, "points": rows}


#: the sides of walking's margin end whose curve points give the landing's second derivative
#: (away from the singular point at a = 0, where the augmented system is singular)
BELOW, ABOVE = (4.60, 4.79), (4.83, 5.00)
#: a curve point on the time-reversible solutions has its landing's margin equal to the held
#: rate (to ~3e-7); past the singular point another curve of the same condition does not
REVERSIBLE = 1e-6


def landing_acceleration(st, u) -> tuple[float, dict]:
    """a: the section leg's lift-off function's second time derivative right after its
    landing (√(g/l0)² l0 units of the guard), a second difference in time (one shooting pass
    per time, ``GuardProbe``) Richardson-extrapolated from steps 1e-3 and 5e-4 √(l0/g); the
    function is 0 at the landing and its rate (~1e-7) drops out of the difference."""
    from gaitatlas.gaits.timed_pairs import GuardProbe

    pr = GuardProbe(st, 0, st.pmap.spec.event_names.index("liftoff_r"))
    est = {h: (pr(u, 2 * h) - 2 * pr(u, h) + pr(u, 0.0)) / h ** 2 for h in (1e-3, 5e-4)}
    return 2 * est[5e-4] - est[1e-3], est


def margin_rows(cur, make) -> list[dict]:
    """a at walking's curve points (forward side) on both sides of its margin end, those on
    the time-reversible solutions only (landing margin below :data:`REVERSIBLE`)."""
    rows = []
    for U in cur.points:
        w, u = float(U[-1]), U[:-1]
        side = "below" if BELOW[0] <= w <= BELOW[1] else "above" if ABOVE[0] <= w <= ABOVE[1] else None
        st = make(w, u)
        if side is None or st.speed(u) <= 0:
            continue
        margin = event_margin(st, u, 1)
        a, est = landing_acceleration(st, u)
        rows.append({"omega_swing": w, "side": side, "energy": st.energy(u), "speed": st.speed(u), "a": a,
                     "landing_margin": margin, "reversible": abs(margin) < REVERSIBLE, "U": U})
    return rows


def walking_end(cur, make, cond):
    """Walking's margin end: where a, the landing leg's second derivative right after the
    landing, changes sign on walking's loading-limit curve (a < 0: the leg is loaded; a > 0: it
    lengthens at once). a is singular for the curve's augmented system there, so it is taken at
    the curve's reversible points away from it (:func:`margin_rows`), a cubic through them
    (a straight line if fewer than 5) gives its root, and the state is the curve located at the
    root's ω from the nearest point (or, if Newton fails on the singular system there, that
    nearest point's, said in ``state_at``)."""
    rows = [r for r in margin_rows(cur, make) if r["reversible"]]
    if len(rows) < 2 or not any(r["a"] < 0 for r in rows) or not any(r["a"] > 0 for r in rows):
        return None
    w, a = np.array([(r["omega_swing"], r["a"]) for r in rows]).T
    p = np.polyfit(w, a, 3 if len(rows) >= 5 else 1)
    lo, hi = max(w[a < 0]), min(w[a > 0])
    roots = [float(x.real) for x in np.roots(p) if abs(x.imag) < 1e-12 and lo <= x.real <= hi]
    if len(roots) != 1:
        return None
    root = roots[0]
    near = min(rows, key=lambda r: abs(r["omega_swing"] - root))
    U = near["U"]
    fam = TimedParameterStride(make(root, U[:-1]), "omega_swing")
    u = locate_condition(fam, cond, U[:-1], root)
    state_at = "root"
    if u is None:
        u, root_state = U[:-1], float(U[-1])
        state_at = f"the curve point at omega {root_state:.5f}"
    st = make(root if state_at == "root" else float(U[-1]), u)
    fits = {}
    for side in ("below", "above"):
        ws, as_ = np.array([(r["omega_swing"], r["a"]) for r in rows if r["side"] == side]).T
        if ws.size >= 2:
            sl, ic = np.polyfit(ws, as_, 1)
            fits[side] = float(-ic / sl)
    return {"params": {"omega_swing": root}, "kind": "margin_end", "energy": st.energy(u),
            "state": st.as_dict(u), "speed": st.speed(u), "curve": "rate", "pattern": st.pmap.pattern.name,
            "refined": state_at == "root", "state_at": state_at, "one_sided_roots": fits,
            "points": len(rows), "max_deviation": float(np.max(np.abs(np.polyval(p, w) - a))),
            "residual": float(np.max(np.abs(st.residual(u)))), "margin": event_margin(st, u, 1)}


def independent_crossing(cur, omega: float = 5.0) -> dict:
    """At ``omega``: the crossing located by a one-parameter timed
    continuation from a running gait at +0.01 in energy, against the curve."""
    from gaitatlas.gaits.shooting import solve_shooting

    i = int(np.argmin(np.abs(cur.points[:, -1] - omega)))
    U = cur.points[i]
    fam = TimedParameterStride(running(U[-1], U[:-1]), "omega_swing")
    st0 = fam.at(omega)
    u_c = locate_condition(fam, cur.condition, U[:-1], omega)    # the curve's point at omega
    e0 = st0.energy(u_c)
    guess = u_c.copy()
    guess[6] += 0.02                                              # touch-down after the lift-off: a flight
    sol = solve_shooting(st0.problem, guess, energy=e0 + 0.01, tol=1e-11)
    u = sol.u
    t = np.linalg.svd(st0.jacobian(u))[2][-1]
    if st0.energy(u + 1e-4 * t) > st0.energy(u):
        t = -t
    br = follow_timed(st0, u, t, ds_max=0.005, max_points=80)
    at = locate_crossing(st0, br.points[-1], br.rejected, 0, 1) if br.rejected is not None else None
    out = {"omega_swing": omega, "curve_energy": e0, "curve_speed": st0.speed(u_c),
           "one_parameter_end": br.stop_reason}
    if at is not None:
        out.update({"one_parameter_energy": st0.energy(at), "one_parameter_speed": st0.speed(at),
                    "difference_energy": abs(st0.energy(at) - e0),
                    "difference_state": float(np.max(np.abs(at - u_c)))})
    return out


def main(out: Path) -> dict:
    """The records and curves, written to ``out`` (the exact shooting Jacobians, the default)."""
    return _main(out)


def _main(out: Path) -> dict:
    t0 = time.time()
    records, curves = [], []
    cross = TimedCondition("crossing", (0, 1))
    c1 = follow_timed_condition(running(RANGE[0], CROSS), "omega_swing", cross, np.array(CROSS),
                                param_range=RANGE, energy_range=ENERGY, ds=0.02, ds_max=0.05, max_points=150)
    rate = TimedCondition("rate", (0,), OFFSET)
    c2 = follow_timed_condition(walking(RANGE[0], GR_END), "omega_swing", rate, np.array(GR_END),
                                param_range=RANGE, energy_range=ENERGY, ds=0.02, ds_max=0.05, max_points=150)
    c4 = follow_timed_condition(walking(RANGE[1], GR2_END), "omega_swing", rate, np.array(GR2_END),
                                param_range=RANGE, energy_range=ENERGY, ds=0.02, ds_max=0.05, max_points=150)

    def refused(st, u):
        m = event_margin(st, u, 1)
        return None if m > MARGIN_FLOOR else f"the landing is refused (margin {m:.2e})"

    c3 = follow_timed_condition(walking(3.5, WALK_END), "omega_swing", rate, np.array(WALK_END),
                                param_range=RANGE, energy_range=ENERGY, ds=0.02, ds_max=0.05, max_points=150,
                                point_check=refused)
    for name, cur, make in (("flight-vanishing", c1, running), ("grounded-running-end", c2, walking),
                            ("walking-end", c3, walking), ("grounded-running-2-end", c4, walking)):
        for r in cur.records:
            r["on"] = name
            st = make(r["params"]["omega_swing"], list(r["state"].values()))
            u = np.array(list(r["state"].values()))
            r["residual"] = float(np.max(np.abs(st.residual(u))))
            records.append(r)
        curves.append(curve_json(name, cur, make))
    end = walking_end(c3, walking, rate)
    if end is not None:
        end["on"] = "walking-end"
        records.append(end)
    check = independent_crossing(c1)
    # the explorer's timed stage at ω = √10 (its start carried by homotopy) reports the flight
    # vanishing at v 0.670, E 1.1926 (docs/results/omega-swing/README.md): the curve at √10
    fam = TimedParameterStride(running(RANGE[0], CROSS), "omega_swing")
    w10 = float(np.sqrt(10.0))
    i = int(np.argmin(np.abs(c1.points[:, -1] - w10)))
    u10 = locate_condition(fam, cross, c1.points[i][:-1], w10)
    check["sqrt10"] = {"energy": fam.at(w10).energy(u10), "speed": fam.at(w10).speed(u10)}
    result = {"records": records, "check": check, "seconds": time.time() - t0}
    out.mkdir(parents=True, exist_ok=True)
    (out / "timed-critical.json").write_text(json.dumps(json_safe(records), indent=1, sort_keys=True) + "\n")
    (out / "timed-curves.json").write_text(json.dumps(json_safe({"curves": curves, "check": check}),
                                                      indent=1, sort_keys=True) + "\n")
    return result


if __name__ == "__main__":
    res = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent)
    for r in res["records"]:
        print(f"{r['on']:22s} {r['kind']:16s} omega {r['params']['omega_swing']:.9f} E {r['energy']:.9f} "
              f"v {r.get('speed', float('nan')):+.5f} residual {r['residual']:.1e}")
    print("check:", json.dumps(json_safe(res["check"])))
    print(f"{res['seconds']:.0f} s")
