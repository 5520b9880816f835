"""The biped as the literature's boundary-value problem: all four event times scheduled.

An independent re-implementation (scipy's DOP853 on the equations of docs/models.md
B1–B3, nothing of the compiled engine) of the formulation of the model's authors: one full stride from a right touch-down
at x = 0; unknowns the section state (ẋ, ẏ, α_r, α_l, α̇_l), the left touch-down
time ρ, the left and right lift-off times λ and μ, and the stride time T; the
contact configuration between events follows from the times' order. Equations:
periodicity (5), feet on the ground at both touch-downs (2), legs at rest length at
both lift-offs (2); one is redundant (energy). Nothing forbids a stance leg to pass
its rest length between its events (it then pulls) or a landing leg to lengthen at
once (the landing pulls): gaitatlas's own formulations stop there, this one goes on.
An oracle beside the engine's own (:mod:`gaitatlas.hybrid.reference`); the model's
default parameters (k_leg = 20, ω_swing² = 5).

    python -m gaitatlas.models.biped.bvp grounded
        the grounded-running branch continued past the loading limit where
        gaitatlas stops it (docs/atlas.md)
    python -m gaitatlas.models.biped.bvp branch out/atlas.sqlite 43 12 --energy-max 4
        an asymmetric-double-stance branch of an atlas, from its point 12, both ways

Units: √(g l0), M g l0, √(l0/g). Used for docs/atlas.md.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.integrate import solve_ivp

from gaitatlas.continuation import ContinuationOptions, EvaluationFailure, Palc, RedundantSystem, continuation

K, W2 = 20.0, 5.0  # k_leg, ω_swing² (docs/models.md §2 defaults)


def rhs(t, s, contact, feet):
    """B1–B3 for s = (x, y, ẋ, ẏ, α_l, α_r, α̇_l, α̇_r), legs in ``contact``
    with their feet at x = ``feet`` (a stance leg's angle follows its foot)."""
    x, y, xd, yd = s[:4]
    fx = fy = 0.0
    for c, f in zip(contact, feet):
        if c:
            dx = f - x
            g = K * (1.0 / np.hypot(dx, y) - 1.0)   # F / l, B1 (negative: the leg pulls)
            fx -= g * dx
            fy += g * y
    out = np.empty(8)
    out[:4] = xd, yd, fx, fy - 1.0                 # B2
    for i, (c, f) in enumerate(zip(contact, feet)):
        if c:  # stance: the angle follows the foot
            dx = f - x
            l2 = dx * dx + y * y
            r = (-xd * y - dx * yd) / l2
            out[4 + i] = r
            out[6 + i] = ((-fx * y - dx * (fy - 1.0)) - r * 2.0 * (y * yd - dx * xd)) / l2
        else:  # swing, B3
            a = s[4 + i]
            out[4 + i] = s[6 + i]
            out[6 + i] = (-(np.cos(a) * fx + np.sin(a) * fy) if any(contact) else 0.0) - W2 * a
    return out


def stance_rate(s, foot):
    x, y, xd, yd = s[:4]
    dx = foot - x
    return (-xd * y - dx * yd) / (dx * dx + y * y)


def residual(u):
    """The nine equations at u = (ẋ, ẏ, α_r, α_l, α̇_l, ρ, λ, μ, T): periodicity
    of (ẋ, ẏ, α_r, α_l, α̇_l), the feet's heights at both touch-downs, the legs'
    lengths − 1 at both lift-offs. Event times are taken modulo T."""
    xd, yd, ar, al, ald, rho, lam, mu, T = u
    if not T > 0.2:
        raise EvaluationFailure("T must be > 0.2")
    rho, lam, mu = rho % T, lam % T, mu % T
    s = np.array([0.0, np.cos(ar), xd, yd, al, ar, ald, 0.0])
    feet = [0.0, np.sin(ar)]
    contact = [rho > lam, True]   # the left leg is in stance at the start if it landed last
    if contact[0]:
        feet[0] = s[1] * np.tan(al)
        s[6] = stance_rate(s, feet[0])
    s[7] = stance_rate(s, feet[1])
    t0, out = 0.0, {}
    for te, name in sorted([(rho, "left touch-down"), (lam, "left lift-off"), (mu, "right lift-off"), (T, "end")]):
        if te > t0:
            sol = solve_ivp(rhs, (t0, te), s, method="DOP853", rtol=1e-11, atol=1e-11, args=(contact, feet))
            if not sol.success:
                raise EvaluationFailure(sol.message)
            s = sol.y[:, -1].copy()
        t0 = te
        if name == "left touch-down":
            out["hl"] = s[1] - np.cos(s[4])
            contact[0], feet[0] = True, s[0] + np.sin(s[4])
            s[6] = stance_rate(s, feet[0])
        elif name == "left lift-off":
            if not contact[0]:
                raise EvaluationFailure("the left leg lifts off while in the air")
            out["ll"] = np.hypot(feet[0] - s[0], s[1]) - 1.0
            contact[0] = False
        elif name == "right lift-off":
            out["lr"] = np.hypot(feet[1] - s[0], s[1]) - 1.0
            contact[1] = False
        else:
            out["hr"] = s[1] - np.cos(s[5])
    return np.array([s[2] - xd, s[3] - yd, s[5] - ar, s[4] - al, s[6] - ald,
                     out["hl"], out["hr"], out["ll"], out["lr"]])


def state_energy(s, contact, feet) -> float:
    """Total energy (M g l0) of state s: kinetic + gravitational + the stance legs' springs."""
    e = 0.5 * (s[2] * s[2] + s[3] * s[3]) + s[1]
    for c, f in zip(contact, feet):
        if c:
            e += 0.5 * K * (1.0 - np.hypot(f - s[0], s[1])) ** 2
    return float(e)


def double_stance_half_stride(xd, yd, al, ar, events, rtol: float = 1e-12):
    """:func:`half_stride` from a double-stance right touch-down (B7: the
    left leg in stance, its foot at y tan α_l)."""
    return half_stride(xd, yd, al, ar, events, rtol=rtol)


def half_stride(xd, yd, al, ar, events, ald=None, rtol: float = 1e-12):
    """Any schedule of a half-stride gait from a right touch-down at x = 0,
    however many contacts each leg makes: with ``ald`` None the left leg is
    in stance there (a double-stance section, B7: its foot at y tan α_l),
    else in swing at angle ``al`` and rate ``ald`` (a single-stance
    section). ``events`` (name, time) in time order, names ``liftoff_l|r``
    and ``touchdown_l|r``, the last the left touch-down that ends the half
    stride. Between events the contact configuration follows from them; a
    lift-off keeps the leg's kinematic angle and rate, a touch-down puts the
    foot at x + sin α. Returns (residual, energy drift): the periodicity after
    relabelling the legs (ẋ, ẏ; for a double-stance end the right leg's
    stance angle against α_l and the left leg's angle against α_r; for a
    single-stance end, the right leg in the air, α_l, α_r, α̇_r against α_r,
    α_l, α̇_l), then each event's guard (leg length − 1 before a lift-off,
    foot height before a touch-down); and the largest change of the total
    energy across an event and over the half stride."""
    s = np.zeros(8)
    s[1], s[2], s[3], s[4], s[5] = np.cos(ar), xd, yd, al, ar
    single = ald is not None
    feet = [0.0 if single else s[1] * np.tan(al), np.sin(ar)]
    contact = [not single, True]
    s[6] = ald if single else stance_rate(s, feet[0])
    s[7] = stance_rate(s, feet[1])
    e0 = state_energy(s, contact, feet)
    drift = 0.0
    t0, guards = 0.0, []
    for name, te in events:
        if te > t0:
            sol = solve_ivp(rhs, (t0, te), s, method="DOP853", rtol=rtol, atol=rtol, args=(contact, feet))
            if not sol.success:
                raise EvaluationFailure(sol.message)
            s = sol.y[:, -1].copy()
        t0 = te
        kind, leg = name.split("_")
        i = 0 if leg == "l" else 1
        before = state_energy(s, contact, feet)
        drift = max(drift, abs(before - e0))
        if kind == "liftoff":
            if not contact[i]:
                raise EvaluationFailure(f"{name}: the leg is in the air")
            guards.append(np.hypot(feet[i] - s[0], s[1]) - 1.0)
            s[4 + i] = np.arctan2(feet[i] - s[0], s[1])
            s[6 + i] = stance_rate(s, feet[i])
            contact[i] = False
        else:
            if contact[i]:
                raise EvaluationFailure(f"{name}: the leg is in stance")
            guards.append(s[1] - np.cos(s[4 + i]))
            contact[i], feet[i] = True, s[0] + np.sin(s[4 + i])
            s[6 + i] = stance_rate(s, feet[i])
        drift = max(drift, abs(state_energy(s, contact, feet) - before))
    if not contact[0]:
        raise EvaluationFailure("the half stride does not end with a left touch-down")
    if single:
        if contact[1]:
            raise EvaluationFailure("the right leg is in stance at the end of a single-stance half stride")
        per = [s[2] - xd, s[3] - yd, s[4] - ar, s[5] - al, s[7] - ald]
    else:
        if not contact[1]:
            raise EvaluationFailure("the half stride does not end in double stance")
        per = [s[2] - xd, s[3] - yd, np.arctan2(feet[1] - s[0], s[1]) - al, s[4] - ar]
    return np.array(per + guards), drift


def energy(u):
    """Total energy (M g l0) at the right touch-down."""
    xd, yd, ar, al, _, rho, lam, _, T = u
    e = 0.5 * (xd * xd + yd * yd) + np.cos(ar)
    if rho % T > lam % T:
        e += 0.5 * K * (1.0 - np.cos(ar) / np.cos(al)) ** 2
    return float(e)


def loading(u):
    """ẋ sin α_r − y ẏ at the right touch-down: > 0 when the landing leg shortens (is loaded)."""
    return float(u[0] * np.sin(u[2]) - np.cos(u[2]) * u[1])


def follow(u0, ds, energy_max, points):
    """The branch of solutions through u0, ``points`` steps of initial size
    ``ds`` (its sign the direction), within E ∈ (0.9, energy_max)."""
    prob = RedundantSystem(residual, u0, monitors={"energy": energy, "xd": 0})
    opts = ContinuationOptions(ds=ds, ds_max=0.05, ds_min=1e-7, max_points=points, newton_tol=1e-9,
                               newton_max_iter=12, detect_folds=False, detect_branch_points=False,
                               detect_events=False, limits={"energy": (0.9, energy_max), "xd": (-9.0, 9.0)})
    return continuation(prob, Palc(), opts)


def show(br, every):
    """Print every ``every``-th point of branch ``br``."""
    print(f"  {len(br.points)} points: {br.stop_message}")
    for j, u in enumerate(br.points):
        if j % every and j != len(br.points) - 1:
            continue
        T = u[8]
        print(f"  E {energy(u):.4f}  xd {u[0]:+.4f}  yd {u[1]:+.4f}  alpha_r {u[2]:+.4f}  alpha_l {u[3]:+.4f}  "
              f"rho/T {(u[5] % T) / T:.4f}  lam/T {(u[6] % T) / T:.4f}  mu/T {(u[7] % T) / T:.4f}  T {T:.4f}  "
              f"loading {loading(u):+.4f}")


def from_point(p) -> np.ndarray:
    """The unknowns of a stored asymmetric-double-stance atlas point ``p``
    (its ``state``, ``footfalls`` and ``stride_time``); α̇_l of the left leg in
    stance at the section from its foot."""
    s = p["state"]
    left = [f for f in p["footfalls"] if f["leg"] == "l"][0]
    right = [f for f in p["footfalls"] if f["leg"] == "r"][0]
    u0 = np.array([s["xd"], s["yd"], s["alpha_r"], s["alpha_l"], 0.0, left["touchdown"], left["liftoff"],
                   right["liftoff"], p["stride_time"]])
    y0, fl = np.cos(u0[2]), np.cos(u0[2]) * np.tan(u0[3])
    u0[4] = (-u0[0] * y0 - fl * u0[1]) / (fl * fl + y0 * y0)
    return u0


def grounded_start() -> np.ndarray:
    """The unknowns of a grounded-running gait: point 5 of the timed branch
    (docs/models.md M14) that the running gait ``timed.TIMED_RUNNING`` runs
    into where its flight vanishes."""
    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
    from gaitatlas.gaits.timed import TimedStride, follow_through

    from .timed import TIMED_RUNNING

    pmap = PoincareMap("biped", "symmetric-single-stance", rtol=1e-12, atol=1e-12)
    names = ("liftoff_r", "touchdown_l")
    st = TimedStride(pmap, EventSchedule(tuple(pmap.spec.event_names.index(n) for n in names), names,
                                         np.array([TIMED_RUNNING["t_" + n] for n in names])))
    sol = solve_shooting(st.problem, np.array([TIMED_RUNNING[k] for k in st.keys]), tol=1e-11)
    t = np.linalg.svd(st.jacobian(sol.u))[2][-1]
    pieces = follow_through(st, sol.u, -t if t[0] > 0 else t, max_crossings=1, ds_max=0.02)
    grounded = pieces[-1][0]
    k = dict(zip(grounded.stride.keys, grounded.points[5]))
    xd, yd, ar, al, tau, sig = k["xd"], k["yd"], k["alpha_r"], k["alpha_l"], k["t_touchdown_l"], k["t_liftoff_l"]
    y0, fl = np.cos(ar), np.cos(ar) * np.tan(al)
    ald = (-xd * y0 - fl * yd) / (fl * fl + y0 * y0)
    T = 2 * tau
    return np.array([xd, yd, ar, al, ald, tau, sig % T, tau + sig, T])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("grounded")
    g.add_argument("--energy-max", type=float, default=1.3)
    b = sub.add_parser("branch")
    b.add_argument("atlas")
    b.add_argument("branch", type=int)
    b.add_argument("point", type=int)
    b.add_argument("--energy-max", type=float, default=4.0)
    for p in (g, b):
        p.add_argument("--points", type=int, default=150)
        p.add_argument("--every", type=int, default=5)
    args = ap.parse_args(argv)
    if args.cmd == "grounded":
        u0 = grounded_start()
    else:
        from gaitatlas.atlas import Atlas

        with Atlas.open(args.atlas) as a:
            u0 = from_point(a.points(args.branch)[args.point])
    print(f"start: residual {np.max(np.abs(residual(u0))):.1e}, E {energy(u0):.4f}")
    for ds in (0.01, -0.01):
        print(f"direction {ds:+g}:")
        show(follow(u0, ds, args.energy_max, args.points), args.every)


if __name__ == "__main__":
    main()
