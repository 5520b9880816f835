"""Where galloping can leave forward hopping: the literature's boundary-value problem at every hopping gait.

A galloping branch leaves a hopping branch where the gait equations lose one
more rank in the direction that moves the two touch-downs apart. This module
follows a forward-hopping branch (an independent implementation:
double stance integrated by scipy's DOP853 to the lift-off, the flight in closed
form, the landing time an unknown, so the feet may pass through the ground in
flight) and at every gait evaluates the Jacobian of the literature's
formulation (:func:`.bvp.residual`: all four event times unknowns) on
each side of the simultaneous landing: the left foot landing just *before* the
right one, and just *after* it. Its second-smallest singular value σ₂ vanishes
exactly at a galloping branch point (the smallest is the energy redundancy).
By the left–right mirror symmetry both sides must vanish together.

    python -m gaitatlas.models.biped.hopping_galloping out/atlas.sqlite --branch 17 --energy-max 10

prints, every few gaits, E, ẋ at the touch-down, the landing feet's height rate at touch-down
(< 0: landing from above, the event-driven rule B4) and σ₂ of both sides, then
every local minimum of σ₂ (a branch point when it is ≈ 0).

Units: √(g l0), M g l0, √(l0/g). Used for docs/atlas.md.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.integrate import solve_ivp

from gaitatlas.continuation import ContinuationOptions, EvaluationFailure, Palc, RedundantSystem, continuation

from . import bvp

OMEGA = np.sqrt(bvp.W2)
BEFORE, AFTER = -1, +1   # the left foot lands just before / just after the right one


def _double_stance(xd, yd, a):
    """Both legs land at angle a (both feet at x = sin a, y = cos a); integrate
    to their common lift-off (l = 1 upward). Returns the lift-off time, the
    state (x, y, ẋ, ẏ) there and the feet's position."""
    foot = np.sin(a)

    def f(t, s):
        dx = foot - s[0]
        g = 2.0 * bvp.K * (1.0 / np.hypot(dx, s[1]) - 1.0)
        return [s[2], s[3], -g * dx, g * s[1] - 1.0]

    def lift_off(t, s):
        return np.hypot(foot - s[0], s[1]) - 1.0

    lift_off.terminal, lift_off.direction = True, 1.0
    s0 = np.array([0.0, np.cos(a), xd, yd])
    t0 = 1e-6  # the legs start at rest length: step off the event first
    s1 = s0 + t0 * np.array(f(0.0, s0))
    sol = solve_ivp(f, (t0, 20.0), s1, method="DOP853", rtol=1e-12, atol=1e-12, events=lift_off)
    if not sol.t_events[0].size:
        raise EvaluationFailure("the legs do not lift off")
    return float(sol.t_events[0][0]), sol.y_events[0][0], foot


def hop_flight(u):
    """State at time T of a hop started at (ẋ, ẏ, α) with both legs in stance:
    (ẋ, ẏ, α, α̇, foot height y − cos α) at T (the flight in closed form)."""
    xd, yd, a, T = u
    tlo, s, foot = _double_stance(xd, yd, a)
    if not T > tlo:
        raise EvaluationFailure("T before the lift-off")
    dx = foot - s[0]
    l2 = dx * dx + s[1] * s[1]
    alo, ado = np.arctan2(dx, s[1]), (-s[2] * s[1] - dx * s[3]) / l2   # B5: α, α̇ continuous
    t = T - tlo
    y, ydT = s[1] + s[3] * t - 0.5 * t * t, s[3] - t
    al = alo * np.cos(OMEGA * t) + ado / OMEGA * np.sin(OMEGA * t)     # B3 in the air
    ald = -alo * OMEGA * np.sin(OMEGA * t) + ado * np.cos(OMEGA * t)
    return s[2], ydT, al, ald, y - np.cos(al), tlo


def hop_residual(u):
    """Periodic hop: (ẋ, ẏ, α) return and the feet reach the ground at T; 4 equations, one redundant."""
    xd, yd, a, T = u
    xdT, ydT, aT, _, h, _ = hop_flight(u)
    return np.array([xdT - xd, ydT - yd, aT - a, h])


def hop_energy(u):
    xd, yd, a, _ = u
    return 0.5 * (xd * xd + yd * yd) + np.cos(a)


def landing_rate(u):
    """d/dt of the feet's height at touch-down (< 0: from above)."""
    _, ydT, aT, adT, _, _ = hop_flight(u)
    return float(ydT + np.sin(aT) * adT)


def bvp_point(u, side):
    """The hop as a point of :mod:`.bvp`'s unknowns, the left touch-down
    placed 1e-10 T before (side BEFORE) or after (AFTER) the right one."""
    xd, yd, a, T = u
    _, _, _, swing_rate, _, tlo = hop_flight(u)
    y0, foot = np.cos(a), np.sin(a)
    v = np.array([xd, yd, a, a, (-xd * y0 - foot * yd) / (foot * foot + y0 * y0), 0.0, tlo, tlo, T])
    v[5] = T * (1.0 - 1e-10) if side == BEFORE else T * 1e-10
    if side == AFTER:  # the left leg starts in the air: its angular rate is the swing rate at T
        v[4] = swing_rate
    return v


def sigma2(u, side, h=1e-7):
    """Second-smallest singular value of :mod:`.bvp`'s Jacobian at the hop
    ``u``, differentiated on one side of the simultaneous landing (the left
    touch-down time is only moved away from the right one)."""
    v = bvp_point(u, side)
    f0 = bvp.residual(v)
    J = np.empty((f0.size, v.size))
    for j in range(v.size):
        d = np.zeros(v.size)
        d[j] = h * max(1.0, abs(v[j]))
        if j == 5:
            J[:, j] = ((f0 - bvp.residual(v - d)) if side == BEFORE else (bvp.residual(v + d) - f0)) / d[j]
        elif j == 8 and side == BEFORE:
            J[:, j] = (bvp.residual(v + d) - f0) / d[j]
        else:
            J[:, j] = (bvp.residual(v + d) - bvp.residual(v - d)) / (2.0 * d[j])
    return float(np.linalg.svd(J, compute_uv=False)[-2])


def hopping_branch(u0, energy_max, ds=0.02, points=1500):
    """Both directions from u0 = (ẋ, ẏ, α, T), joined in the order along the
    branch (from its low-speed end; the energy need not grow monotonically:
    the branch may fold)."""
    halves = []
    for sign in (1.0, -1.0):
        prob = RedundantSystem(hop_residual, u0, monitors={"energy": hop_energy, "xd": 0})
        opts = ContinuationOptions(ds=sign * ds, ds_max=0.05, ds_min=1e-7, max_points=points, newton_tol=1e-10,
                                   newton_max_iter=15, detect_folds=False, detect_branch_points=False,
                                   detect_events=False, limits={"energy": (0.0, energy_max), "xd": (0.0, 12.0)})
        halves.append(list(continuation(prob, Palc(), opts).points))
    a, b = halves
    pts = a[::-1] + b[1:]
    return pts if pts[0][0] <= pts[-1][0] else pts[::-1]


def local_minima(rows, col):
    """The rows whose column ``col`` is below both neighbours'."""
    return [r for a, r, b in zip(rows, rows[1:], rows[2:]) if r[col] < a[col] and r[col] < b[col]]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    ap.add_argument("--branch", type=int, required=True, help="a forward-hopping branch of the atlas")
    ap.add_argument("--energy-max", type=float, default=10.0)
    ap.add_argument("--every", type=int, default=4, help="print every n-th gait")
    args = ap.parse_args(argv)
    from gaitatlas.atlas import Atlas

    with Atlas.open(args.atlas) as a:
        pts = a.points(args.branch)
    p = pts[len(pts) // 2]
    u0 = np.array([p["state"]["xd"], p["state"]["yd"], p["state"]["alpha_r"], p["stride_time"]])
    rows = []
    for k, u in enumerate(hopping_branch(u0, args.energy_max)):
        r = (hop_energy(u), u[0], landing_rate(u), sigma2(u, BEFORE), sigma2(u, AFTER))
        rows.append(r)
        if k % args.every == 0:
            print("E %.4f  xd %+.4f  landing rate %+.4f  sigma2 left before %.5f  left after %.5f" % r, flush=True)
    for col, name in ((3, "left before"), (4, "left after")):
        for r in local_minima(rows, col):
            print(f"local minimum of sigma2 ({name}): E {r[0]:.4f}  xd {r[1]:+.4f}  sigma2 {r[col]:.1e}")


if __name__ == "__main__":
    main()
