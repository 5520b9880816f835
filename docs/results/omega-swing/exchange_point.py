"""Where grounded running's low-speed end changes hands, bisected (docs/results/omega-swing/README.md,
"Walking past its mid-stance lift-off", "Where the graze changes hands"; docs/models.md §2 Decision 16).

``walking_pair.py``'s ``exchange`` brackets the ω where grounded running (the branch that reaches the
flight vanishing, carried from √5 at E 1.0442) stops ending at the lift-off graze (the landing's loading
limit) and ends at a mid-stance lift-off of its landing leg instead: (4.400, 4.405). Here that verdict is
bisected: grounded running is carried to 4.400 once, then to each bisection ω in one Newton step at fixed
energy, and followed down in speed (``follow_timed``, as in ``exchange``) to its end.

Writes DIR/exchange-point.json and adds the crossing's record (kind ``walking_grounded_running_crossing``)
to DIR/critical.json (default: this folder)::

    python docs/results/omega-swing/exchange_point.py [DIR] [--tol 1e-4]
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
from gaitatlas.gaits.timed import _away, follow_through, follow_timed, timed_record  # noqa: E402
from gaitatlas.jsonsafe import json_safe  # noqa: E402

BRACKET = (4.400, 4.405)


def carried_to(omega_lo: float) -> np.ndarray:
    """Grounded running at E wp.GR_ENERGY, carried from √5 to omega_lo in ω steps of at most 0.05."""
    st = te.walking(te.RANGE[0], te.GR_END)
    u = solve_shooting(st.problem, np.array(te.GR_END), tol=1e-11).u
    br = follow_timed(st, u, _away(st, u, 1.0), energy_max=wp.GR_ENERGY + 0.002, max_points=200, ds=0.002,
                      ds_max=0.005)
    Es = np.array([st.energy(p) for p in br.points])
    u = solve_shooting(st.problem, br.points[int(np.argmin(np.abs(Es - wp.GR_ENERGY)))], energy=wp.GR_ENERGY,
                       tol=1e-11).u
    w = te.RANGE[0]
    while w < omega_lo - 1e-12:
        w = min(round(w + 0.05, 10), omega_lo)
        u = solve_shooting(te.walking(w, u).problem, u, energy=wp.GR_ENERGY, tol=1e-11, max_iter=30).u
    return u


def carry(u: np.ndarray, w_from: float, w_to: float, step: float = 0.02) -> np.ndarray:
    """Grounded running at E wp.GR_ENERGY carried from w_from to w_to (Newton at fixed energy)."""
    w = w_from
    while abs(w - w_to) > 1e-12:
        w = round(w + float(np.clip(w_to - w, -step, step)), 10)
        u = solve_shooting(te.walking(w, u).problem, u, energy=wp.GR_ENERGY, tol=1e-11, max_iter=30).u
    return u


def end_at(w: float, u_lo: np.ndarray, ds_max: float = 0.005, points: int = 300) -> dict:
    u = solve_shooting(te.walking(w, u_lo).problem, u_lo, energy=wp.GR_ENERGY, tol=1e-11, max_iter=30).u
    st = te.walking(w, u)
    br = follow_timed(st, u, _away(st, u, -1.0), energy_max=1.3, speed_max=2.0, max_points=points,
                      ds=min(0.001, ds_max), ds_max=ds_max)
    last = br.points[-1]
    missed = br.ended_by.missed if br.ended_by is not None else None
    kind = "flight" if missed is not None and missed[2] > 0.5 else "graze"
    V = [st.speed(p) for p in br.points]
    k = int(np.argmin(V))
    if br.stop_reason.endswith("points"):
        kind = "open"
    return {"omega": w, "ds_max": ds_max, "end": kind, "energy": st.energy(last), "speed": st.speed(last), "state": list(last),
            "speed_min": float(V[k]), "energy_at_speed_min": st.energy(br.points[k]), "points": len(br.points),
            "class_last": timed_record(st, last).gait_class, "stop": br.stop_reason}


#: ω at which the neck between the two branches is measured (either side of the exchange)
NECK_ENERGY = 1.042
#: (ω, ds_max) at which the bracket's verdict is checked with smaller steps
STEP_CHECK = ((4.4002, 0.001), (4.40025, 0.001), (4.4003125, 0.001), (4.4002, 0.0005), (4.4003125, 0.0005))
#: ω at which the arms through grounded running's branch point are followed
ARMS_OMEGAS = (4.39, 4.5)
NECK_OMEGAS = (4.39, 4.3995, 4.4007, 4.41, 4.45, 4.46, 4.5)


def neck(w: float, u_lo: np.ndarray, points: int = 140) -> dict:
    """Grounded running at ω w followed down in speed past its fold in speed (the neck where it passes
    closest to the branch from walking's graze), and the second-smallest singular value σ₂ of the
    shooting Jacobian at each point (the smallest is the branch's own direction: one residual is
    redundant by energy); its smallest value below NECK_ENERGY (the graze at the end is singular too).
    σ₂ ≈ 0 is a branch point on the branch. Measured: one at every ω from 4.39 to 4.46 (σ₂ ~ 3e-6, the
    sign of the bordered determinant changing), none near the neck at 4.47–4.5 (σ₂ ≥ 2e-4), so it does
    not locate the exchange (README)."""
    u = solve_shooting(te.walking(w, u_lo).problem, u_lo, energy=wp.GR_ENERGY, tol=1e-11, max_iter=30).u
    st = te.walking(w, u)
    br = follow_timed(st, u, _away(st, u, -1.0), energy_max=1.3, speed_max=2.0, max_points=points, ds=0.001,
                      ds_max=0.002)
    sig = np.array([np.linalg.svd(st.jacobian(p), compute_uv=False)[-2] for p in br.points])
    # the lift-off graze at the branch's end is singular too (the lift-off time has no first-order
    # effect there): the neck is looked for below NECK_ENERGY only
    E = np.array([st.energy(p) for p in br.points])
    k = int(np.argmin(np.where(E < NECK_ENERGY, sig, np.inf)))
    smin = float(sig[k])
    p = br.points[k]
    return {"omega": w, "sigma2_min": float(smin), "index": k, "points": len(br.points), "energy": st.energy(p),
            "speed": st.speed(p), "state": list(p), "sigma2": sig.tolist(), "E": E.tolist(), "residual": float(np.max(np.abs(st.residual(p))))}


def branch_point_arms(w: float, u: np.ndarray, h: float = 3e-3) -> dict:
    """The branch point on grounded running at ω w (:func:`neck`) and the arms through it: Newton at
    fixed energy from the branch point displaced by ±h along the second null direction of the
    shooting Jacobian (orthogonal to the branch's tangent), then ``follow_timed`` from there."""
    r = neck(w, u)
    st = te.walking(w, u)
    ub = np.array(r["state"])
    vt = np.linalg.svd(st.jacobian(ub))[2]
    t1 = _away(st, ub, 1.0)
    v2 = vt[-2] - (vt[-2] @ t1) * t1 / (t1 @ t1)
    v2 /= np.linalg.norm(v2)
    arms = []
    for sgn in (1.0, -1.0):
        g = ub + sgn * h * v2
        sol = solve_shooting(st.problem, g, energy=st.energy(g), tol=1e-11, max_iter=30)
        if not sol.converged:
            arms.append({"sign": sgn, "converged": False})
            continue
        br = follow_timed(st, sol.u, sgn * v2, energy_max=1.3, speed_max=2.0, max_points=300, ds=0.001,
                          ds_max=0.005)
        seq, prev = [], None
        for p in br.points[::3]:
            c = timed_record(st, p).gait_class
            if c != prev:
                seq.append({"class": c, "energy": st.energy(p), "speed": st.speed(p)})
                prev = c
        last = br.points[-1]
        arms.append({"sign": sgn, "converged": True, "points": len(br.points), "energy": st.energy(last),
                     "speed": st.speed(last), "state": list(last), "stop": br.stop_reason, "classes": seq})
    r = {k: v for k, v in r.items() if k not in ("sigma2", "E")}
    return {"branch_point": r, "arms": arms}


#: ω at which the gap between grounded running and the branch from walking's graze is measured
GAP_OMEGAS = (4.41, 4.405, 4.402, 4.399, 4.395, 4.39)


#: ω close to the exchange at which the gap is measured with steps ≤ 5e-4 (the fit of ω*)
GAP_FINE = (4.4006, 4.4004, 4.4003, 4.40025, 4.4002, 4.4001, 4.4)


def _closest(A: np.ndarray, B: np.ndarray) -> tuple[float, int, int]:
    best = (np.inf, 0, 0)
    for j0 in range(0, len(B), 300):
        D = np.max(np.abs(A[:, None, :] - B[None, j0:j0 + 300, :]), axis=2)
        i, j = np.unravel_index(int(np.argmin(D)), D.shape)
        if D[i, j] < best[0]:
            best = (float(D[i, j]), int(i), int(j0 + j))
    return best


def gaps(u_lo: np.ndarray, omegas=GAP_OMEGAS, ds_max: float = 1e-3, points: int = 500) -> list[dict]:
    """The closest approach (max-norm over the section state and the event times, between the points of
    the two branches, steps ≤ 1e-3) of grounded running (followed down from E wp.GR_ENERGY) and the branch
    from walking's graze (``walking_pair.SEG2_45`` carried from ω 4.5 at its energy, followed up in
    speed) at each ω of ``omegas`` (in decreasing order)."""
    st = te.walking(4.5, wp.SEG2_45)
    us = solve_shooting(st.problem, np.array(wp.SEG2_45), tol=1e-12).u
    e0, ws, rows = st.energy(us), 4.5, []
    for w in omegas:
        while ws > w + 1e-12:
            ws = round(max(ws - 0.002, w), 10)
            us = solve_shooting(te.walking(ws, us).problem, us, energy=e0, tol=1e-11, max_iter=30).u
        s1 = te.walking(w, us)
        t = _away(s1, us, 1.0)
        if s1.speed(us + 1e-4 * t) < s1.speed(us):
            t = -t
        bs = follow_timed(s1, us, t, energy_max=1.3, speed_max=2.0, max_points=points, ds=0.5 * ds_max,
                          ds_max=ds_max)
        ug = solve_shooting(te.walking(w, u_lo).problem, u_lo, energy=wp.GR_ENERGY, tol=1e-11, max_iter=30).u
        s2 = te.walking(w, ug)
        bg = follow_timed(s2, ug, _away(s2, ug, -1.0), energy_max=1.3, speed_max=2.0, max_points=3 * points // 2,
                          ds=0.5 * ds_max, ds_max=ds_max)
        A, B = np.array(bs.points), np.array(bg.points)
        g, i, j = _closest(A, B)
        rows.append({"omega": w, "ds_max": ds_max, "gap": g, "grounded_running_end": s2.speed(B[-1]), "component": int(np.argmax(np.abs(A[i] - B[j]))),
                     "energy": s1.energy(A[i]), "speed": s1.speed(A[i]), "walking_side": list(A[i]),
                     "grounded_running": list(B[j])})
    return rows


def crossing(rows: list[dict]) -> dict:
    """ω* from the fine gaps: near a transversal crossing of two branches the two halves of the
    hyperbola are sqrt(c |ω − ω*|) apart, so gap² is linear in ω on either side; a straight line
    through gap² on each side (the three ω nearest on that side) and where each reaches zero. The
    crossing's state: the midpoint of the closest pair at the ω nearest ω*."""
    w = np.array([r["omega"] for r in rows])
    g2 = np.array([r["gap"] for r in rows]) ** 2
    k = int(np.argmin(g2))
    roots = {}
    for side, sel in (("below", w < w[k]), ("above", w > w[k])):
        ws, gs = w[sel], g2[sel]
        o = np.argsort(np.abs(ws - w[k]))[:3]
        a, b = np.polyfit(ws[o], gs[o], 1)
        roots[side] = {"omega": float(-b / a), "slope": float(a), "points": ws[o].tolist()}
    r = rows[k]
    mid = 0.5 * (np.array(r["walking_side"]) + np.array(r["grounded_running"]))
    return {"omega": 0.5 * (roots["below"]["omega"] + roots["above"]["omega"]), "roots": roots,
            "nearest": {"omega": r["omega"], "gap": r["gap"], "energy": r["energy"], "speed": r["speed"],
                        "state": list(mid)}}


#: the record's kind in critical.json
KIND = "walking_grounded_running_crossing"
UNKNOWNS = ("xd", "yd", "alpha_l", "alpha_r", "t_liftoff_l", "t_touchdown_l")


def record(res: dict, out: Path) -> None:
    """Add (or replace) the crossing's record in out/critical.json (the study's file, the schema
    ``{params, kind, energy, state}`` plus ``pattern``, ``refined`` and how it was ``located``)."""
    path = out / "critical.json"
    crit = json.loads(path.read_text()) if path.exists() else []
    c = res["crossing"]
    rec = {"params": {"omega_swing": c["omega"]}, "kind": KIND, "energy": c["nearest"]["energy"],
           "state": dict(zip(UNKNOWNS, c["nearest"]["state"])), "pattern": "symmetric-single-double-stance",
           "refined": True,
           "located": {"by": "exchange_point.py: gap**2 linear in omega on either side, roots",
                       "roots": [c["roots"]["below"]["omega"], c["roots"]["above"]["omega"]], "precision": 2e-5,
                       "state_at_omega": c["nearest"]["omega"], "state_gap": c["nearest"]["gap"]}}
    crit = [r for r in crit if r.get("kind") != KIND] + [rec]
    path.write_text(json.dumps(json_safe(crit), indent=1, sort_keys=True) + "\n")


def past_flight(w: float, u_lo: np.ndarray) -> dict:
    """Grounded running at ω w followed down in speed and on past its mid-stance lift-off
    (``follow_through``: the pair inserted by ``pair_appears``, from its birth where Newton falls onto
    the pair of length zero), with the gait classes along each piece."""
    u = carry(u_lo, BRACKET[0], w)
    st = te.walking(w, u)
    pieces = follow_through(st, u, _away(st, u, -1.0), max_crossings=2, energy_max=1.3, speed_max=2.0,
                            max_points=300, ds=0.001, ds_max=0.005)
    rows = wp.branch_rows(pieces)
    for (br, _), r in zip(pieces, rows):
        s = br.stride
        r["classes"] = [{"energy": s.energy(p), "speed": s.speed(p), "class": timed_record(s, p).gait_class}
                        for p in br.points[::max(1, len(br.points) // 10)]]
    return {"omega": w, "pieces": rows}


def main(out: Path, tol: float = 1e-4) -> dict:
    t0 = time.time()
    lo, hi = BRACKET
    u_lo = carried_to(lo)
    rows = [end_at(lo, u_lo), end_at(hi, u_lo)]
    assert rows[0]["end"] == "graze" and rows[1]["end"] == "flight", rows
    while hi - lo > tol:
        mid = round(0.5 * (lo + hi), 10)
        r = end_at(mid, u_lo)
        rows.append(r)
        print(f"omega {mid:.6f}: {r['end']} at v {r['speed']:.5f} E {r['energy']:.6f} (v_min {r['speed_min']:.5f})",
              flush=True)
        if r["end"] == "graze":
            lo = mid
        else:
            hi = mid
    res = {"bracket": [lo, hi], "rows": rows}
    # the verdict near the bracket with a smaller step: the continuation crosses the neck (onto walking's
    # side) or not depending on the step there
    res["step_check"] = [end_at(w, u_lo, ds_max=dm, points=1200) for w, dm in STEP_CHECK]
    res["neck"] = []
    for w in NECK_OMEGAS:
        r = neck(w, carry(u_lo, BRACKET[0], w))
        res["neck"].append({k: v for k, v in r.items() if k not in ("sigma2", "E")})
    res["arms"] = {repr(w): branch_point_arms(w, carry(u_lo, BRACKET[0], w)) for w in ARMS_OMEGAS}
    res["gap"] = gaps(u_lo)
    res["gap_fine"] = gaps(u_lo, GAP_FINE, ds_max=5e-4, points=1000)
    res["crossing"] = crossing(res["gap_fine"])
    res["past_flight_4.5"] = past_flight(4.5, u_lo)
    res["seconds"] = time.time() - t0
    out.mkdir(parents=True, exist_ok=True)
    (out / "exchange-point.json").write_text(json.dumps(json_safe(res), indent=1, sort_keys=True) + "\n")
    record(res, out)
    return res


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    tol = float(sys.argv[sys.argv.index("--tol") + 1]) if "--tol" in sys.argv else 1e-4
    if "--tol" in sys.argv:
        args = [a for a in args if a != sys.argv[sys.argv.index("--tol") + 1]]
    res = main(Path(args[0]) if args else Path(__file__).parent, tol)
    for r in res["step_check"]:
        print(f"omega {r['omega']:.7f} ds_max {r['ds_max']}: {r['end']} at v {r['speed']:.5f} E {r['energy']:.6f} "
              f"({r['points']} points)")
    for r in res["neck"]:
        print(f"omega {r['omega']:.4f}: branch point (sigma2 min {r['sigma2_min']:.1e}) at E {r['energy']:.6f} "
              f"v {r['speed']:.6f}")
    for w, a in res["arms"].items():
        for arm in a["arms"]:
            if arm["converged"]:
                print(f"omega {w} arm {arm['sign']:+.0f}: {arm['points']} points to v {arm['speed']:.5f} "
                      f"E {arm['energy']:.6f} ({arm['stop'][:60]}); " + " -> ".join(c["class"] for c in arm["classes"]))
    for r in res["gap"]:
        print(f"omega {r['omega']:.3f}: gap between the branches {r['gap']:.2e} (component {r['component']}) at "
              f"E {r['energy']:.5f} v {r['speed']:.5f}")
    for r in res["gap_fine"]:
        print(f"omega {r['omega']:.5f}: gap (steps <= 5e-4) {r['gap']:.2e} at E {r['energy']:.5f} v {r['speed']:.5f}; "
              f"grounded running ends at v {r['grounded_running_end']:.5f}")
    c = res["crossing"]
    print(f"the gap squared reaches zero at omega {c['roots']['below']['omega']:.6f} (from below) and "
          f"{c['roots']['above']['omega']:.6f} (from above): the crossing at omega {c['omega']:.6f}, "
          f"E {c['nearest']['energy']:.5f} v {c['nearest']['speed']:.5f}")
    for p in res["past_flight_4.5"]["pieces"]:
        print(f"omega 4.5 grounded running: {p['schedule']} {p['points']} points, E {p['energy']}, v {p['speed']}, "
              f"{p['stop'][:70]}")
        print("    classes: " + ", ".join(f"v {c['speed']:.3f} {c['class']}" for c in p["classes"]))
    print(f"exchange in omega ({res['bracket'][0]:.6f}, {res['bracket'][1]:.6f}); {res['seconds']:.0f} s")
