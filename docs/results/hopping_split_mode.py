"""The split (galloping) mode along forward hopping with scheduled landings.

Forward hopping (both legs land and lift off together) is continued with the
landing time as an unknown (the feet may pass through the ground in flight, as
in gaitatlas.gaits.scheduled), from the middle of a forward-hopping branch of an
atlas up to an energy limit. At every printed point: the landing feet's height
rate at touch-down (< 0: landing from above, the event-driven rule B4; > 0:
from below) and the multiplier of the split mode (the legs' angles moving
apart), from the full-stride map in which each leg lands at the root of its own
foot height. A galloping branch leaves hopping where that multiplier passes +1.

    python docs/results/hopping_split_mode.py out/atlas.sqlite --branch 15 --energy-max 8

Units: √(g l0), M g l0, √(l0/g). Used for docs/atlas.md ("Galloping that rejoins
forward hopping").
"""

from __future__ import annotations

import argparse

import numpy as np

from gaitatlas.atlas import Atlas
from gaitatlas.continuation import (ContinuationOptions, EvaluationFailure, Palc, RedundantSystem,
                                    continuation)
from gaitatlas.gaits.scheduled import ScheduledStride
from gaitatlas.hybrid.status import T_MAX
from gaitatlas.models import biped as B

S = ScheduledStride()


def start(xd, yd, al, ar):
    """Right touch-down at x = 0 with the left leg in stance (MODELS.md B7);
    lifted legs may land only at their scheduled times."""
    y, z = np.zeros(B.N_STATE), np.zeros(B.N_DISC)
    y[B.Y], y[B.XD], y[B.YD], y[B.AL], y[B.AR] = np.cos(ar), xd, yd, al, ar
    z[B.LOCK] = z[B.LOCK + 1] = 1.0
    for i, (a, foot) in enumerate(((al, np.cos(ar) * np.tan(al)), (ar, np.sin(ar)))):
        z[B.PHASE + i], z[B.FOOT + i] = B.STANCE, foot
        y[B.ALD + i] = S._rate(i, y, z)
    return y, z


def hop_residual(u):
    """(ẋ, ẏ, α, T): one hop with both legs landing at T (4 equations, one redundant)."""
    xd, yd, a, T = u
    if not T > 0.05:
        raise EvaluationFailure("T must be > 0")
    y, z = start(xd, yd, a, a)
    st, *_ = S._run(y, z, 0.0, T)
    if st != T_MAX or z[B.PHASE] == B.STANCE or z[B.PHASE + 1] == B.STANCE:
        raise EvaluationFailure("the legs do not both lift off before T")
    return np.array([y[B.XD] - xd, y[B.YD] - yd, y[B.AR] - a, y[B.Y] - np.cos(y[B.AR])])


def hop_energy(u):
    y, z = start(u[0], u[1], u[2], u[2])
    return float(B.energy(y, z, S.p))


def _landing_time(y, z, t0, i, guess):
    t = guess
    for _ in range(40):
        y2, z2 = y.copy(), z.copy()
        S._run(y2, z2, t0, t)
        h = y2[B.Y] - np.cos(y2[B.AL + i])
        if abs(h) < 1e-14:
            break
        t -= h / (y2[B.YD] + np.sin(y2[B.AL + i]) * y2[B.ALD + i])
    return t


def stride_image(zs, T0):
    """The full-stride map of (ẋ, ẏ, α_l, α_r), each leg landing at the root of
    its foot height next to T0; a left leg landing after the right one is
    placed at y tan α_l, as the double-stance section does (B7)."""
    y, z = start(*zs)
    t0 = 0.7 * T0
    if S._run(y, z, 0.0, t0)[0] != T_MAX:
        raise EvaluationFailure("stride")
    tl, tr = _landing_time(y, z, t0, 0, T0), _landing_time(y, z, t0, 1, T0)
    if tl <= tr:
        S._run(y, z, t0, tl)
        S._land_left(y, z)
        S._run(y, z, tl, tr)
        return np.array([y[B.XD], y[B.YD], np.arctan2(z[B.FOOT] - y[B.X], y[B.Y]), y[B.AR]])
    S._run(y, z, t0, tr)
    return np.array([y[B.XD], y[B.YD], y[B.AL], y[B.AR]])


def split_multiplier(u, h=1e-6):
    xd, yd, a, T = u
    z0 = np.array([xd, yd, a, a])
    cols = []
    for j in range(4):
        d = np.zeros(4)
        d[j] = h * max(1.0, abs(z0[j]))
        cols.append((stride_image(z0 + d, T) - stride_image(z0 - d, T)) / (2 * d[j]))
    w, V = np.linalg.eig(np.column_stack(cols))
    return w[np.argmax(np.abs(V[2] - V[3]))].real


def landing_rate(u):
    xd, yd, a, T = u
    y, z = start(xd, yd, a, a)
    S._run(y, z, 0.0, T)
    return float(y[B.YD] + np.sin(y[B.AL]) * y[B.ALD])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    ap.add_argument("--branch", type=int, default=15, help="a forward-hopping branch of the atlas")
    ap.add_argument("--energy-max", type=float, default=8.0)
    ap.add_argument("--every", type=int, default=3, help="print every n-th point")
    args = ap.parse_args()
    with Atlas.open(args.atlas) as a:
        pts = a.points(args.branch)
    p = pts[len(pts) // 2]
    u0 = np.array([p["state"]["xd"], p["state"]["yd"], p["state"]["alpha_r"], p["stride_time"]])
    for ds in (-0.02, 0.02):
        prob = RedundantSystem(hop_residual, u0, monitors={"energy": hop_energy, "xd": 0})
        opts = ContinuationOptions(ds=ds, ds_max=0.1, ds_min=1e-7, max_points=600, newton_tol=1e-10,
                                   newton_max_iter=15, detect_folds=False, detect_branch_points=False,
                                   detect_events=False, limits={"energy": (0.0, args.energy_max), "xd": (0.0, 6.0)})
        br = continuation(prob, Palc(), opts)
        print(f"branch {args.branch}, direction {ds:+g}: {len(br.points)} points, {br.stop_message}")
        prev = None
        for k, u in enumerate(br.points):
            mu = split_multiplier(u)
            flip = prev is not None and (prev - 1.0) * (mu - 1.0) < 0
            # a sign change through infinity (the map is singular at a landing
            # graze) is not a crossing of +1
            through_inf = flip and prev * mu < 0
            if k % args.every == 0 or flip:
                note = ("   <- passes through infinity" if through_inf else "   <- crosses +1") if flip else ""
                print(f"  E {hop_energy(u):.4f}  v {u[0]:+.4f}  yd {u[1]:+.4f}  T {u[3]:.4f}  "
                      f"landing rate {landing_rate(u):+.4f}  split multiplier {mu:+.4f}{note}")
            prev = mu


if __name__ == "__main__":
    main()
