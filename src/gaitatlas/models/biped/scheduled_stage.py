"""Branches of scheduled-touch-down gaits (``.scheduled``): the independent check of the timed stage.

:func:`flight_vanishing_gaits` finds the gaits whose flight phase has just
vanished (σ = 0: the right leg lifts off exactly when the left one lands) by
Newton from a grid of guesses — every branch that turns from running into
grounded running or walking crosses σ = 0 there — and :func:`trace_scheduled`
follows the branch through such a gait both ways with pseudo-arclength
continuation on the redundant system G(u) = 0 (one equation redundant by
energy conservation), until an energy or speed limit, the point budget, or a
point where a landing leg stops being loaded. :func:`continue_beyond` goes on
from an event-driven branch that ends at a landing graze.

Until session 10 the explorer ran these as the biped's own stage; now its
timed stage (docs/models.md M14, :mod:`gaitatlas.explorer.timed`) gives the
same branches from the generic mechanism, and this module stays as the
formulation they are tested against (``tests/test_timed.py``, Decision 9):
its lift-offs are the engine's events and its landing is placed by hand,
independently of the shooting equations.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from dataclasses import dataclass

from gaitatlas.atlas import PointRecord
from gaitatlas.continuation import (ContinuationOptions, EvaluationFailure, Palc, RedundantSystem, Seed,
                                    StopReason, continuation, period_doubling_test)
from gaitatlas.gaits.floquet import multipliers_and_stability
from gaitatlas.models import biped as B

from .scheduled import ScheduledStride, monodromy

#: guesses of the σ = 0 search: speeds ẋ (√(g l0)), leg angles α_r = −α_l (rad),
#: half-stride times τ (√(l0/g)); ẏ = 0 (a symmetric landing at the top)
GUESS_SPEEDS = (0.2, 0.4, 0.7, 1.0, 1.4, 1.9)
GUESS_ANGLES = (0.1, 0.2, 0.35, 0.5)
GUESS_TIMES = (0.9, 1.2, 1.6, 2.2, 3.0)
#: shorter half strides (√(l0/g)) are the degenerate zero-length solutions
#: (τ → 0 with α_l = α_r solves G trivially), not gaits
MIN_HALF_STRIDE = 0.1
#: a branch end whose landing leg's loading margin (ẋ sin α_r − y ẏ) is below
#: this (√(g l0) l0) ends at the loading limit
LOADING_END = 1e-2


def flight_vanishing_gaits(stride: ScheduledStride, *, speed_max: float = 3.0, energy_max: float = 3.0,
                           distinct: float = 1e-3, tol: float = 1e-10) -> list[np.ndarray]:
    """Distinct solutions with σ = 0, 0 < ẋ ≤ ``speed_max`` and E ≤ ``energy_max``
    that load their legs, from the grid ``GUESS_*`` (deterministic), followed by
    their mirror images (ẋ, α, α̇ → −ẋ, −α, −α̇: the same gaits backward)."""
    found: list[np.ndarray] = []
    # plus the model's own time scales: a full vertical oscillation on one leg
    # (the in-place limit of the flight vanishing) and half a swing period
    k, w = float(stride.p[B.K_LEG]), float(stride.p[B.OMEGA])
    times = sorted(set(GUESS_TIMES) | {2 * np.pi / np.sqrt(k), np.pi / w} - {np.inf})
    for xd in GUESS_SPEEDS:
        if xd > speed_max:
            continue
        for a in GUESS_ANGLES:
            for tau in times:
                y0 = np.cos(a)
                sl = -y0 * np.tan(a)
                ald = (-xd * y0) / (sl * sl + y0 * y0)
                guess = np.array([xd, 0.0, a, -a, ald, tau])

                def r(v):
                    try:
                        return stride.residual(np.concatenate([v, [0.0]]))
                    except EvaluationFailure:
                        return np.full(7, 1e3)

                sol = least_squares(r, guess, method="lm", xtol=1e-14, ftol=1e-14, max_nfev=600)
                u = np.concatenate([sol.x, [0.0]])
                if not np.all(np.isfinite(sol.fun)) or np.max(np.abs(sol.fun)) > tol:
                    continue
                if not (0 < u[0] <= speed_max and u[5] > MIN_HALF_STRIDE and stride.energy(u) <= energy_max):
                    continue
                if stride.check(u) is not None:
                    continue
                if any(np.linalg.norm(u - f) < distinct for f in found):
                    continue
                found.append(u)
    # each forward gait has its mirror image, the same gait backward
    mirror = [np.array([-u[0], u[1], -u[2], -u[3], -u[4], u[5], u[6]]) for u in found]
    return found + mirror


@dataclass
class ScheduledPD:
    """A period doubling on a scheduled branch: the point, its half-stride
    multipliers, forward speed (√(g l0)) and fractional index on the branch."""

    u: np.ndarray
    multipliers: np.ndarray
    speed: float
    index: float


@dataclass
class ScheduledTrace:
    points: np.ndarray           # (n, 7), ordered by increasing |ẋ|
    reasons: list[str]           # why the low- and the high-speed end stop
    period_doublings: list[ScheduledPD]


def _follow(stride, u0, ds, *, energy_max, speed_max, max_points, ds_max, newton_tol, start=None):
    """One continuation run of G(u) = 0 from ``u0`` (or the ``start`` seed) and
    its period doublings: (branch, [(special point, multipliers)]); a sign
    change of det(J + I) without a multiplier through −1 is dropped."""
    prob = RedundantSystem(stride.residual, u0, monitors={"energy": stride.energy, "xd": 0},
                           point_check=stride.check, test_functions={"pd": period_doubling_test(lambda u: monodromy(stride, u))})
    opts = ContinuationOptions(ds=ds, ds_max=ds_max, ds_min=1e-7, max_points=max(2, max_points),
                               newton_tol=newton_tol, newton_max_iter=15, detect_folds=("energy",),
                               detect_branch_points=False, detect_events=True,
                               limits={"energy": (0.0, energy_max), "xd": (-speed_max, speed_max)})
    br = continuation(prob, Palc(), opts, start=start)
    pds = []
    for sp in br.special_points:
        if sp.kind == "period_doubling":
            # a candidate whose finite-difference monodromy or metrics cannot
            # be evaluated (a perturbed stride falls) is not confirmed: dropped
            try:
                mu = np.linalg.eigvals(monodromy(stride, sp.u))
                speed = stride.metrics(sp.u).speed
            except EvaluationFailure:
                continue
            if np.min(np.abs(mu + 1.0)) <= 1e-4:
                pds.append((sp, mu, speed))
    return br, pds


def trace_scheduled(stride: ScheduledStride, u0, *, energy_max: float = 3.0, speed_max: float = 3.0,
                    max_points: int = 250, ds: float = 0.01, ds_max: float = 0.05,
                    newton_tol: float = 1e-10) -> ScheduledTrace:
    """The branch through ``u0`` both ways, ordered by increasing |ẋ|, with
    its period doublings (a real half-stride multiplier through −1, located by
    the continuation's test function det(J + I)) and why each end stops."""
    halves, reasons, pds = [], [], []
    for sign in (-1.0, 1.0):
        br, found = _follow(stride, u0, sign * ds, energy_max=energy_max, speed_max=speed_max,
                            max_points=max_points // 2, ds_max=ds_max, newton_tol=newton_tol)
        reason = br.stop_message
        last = br.points[-1]
        if br.stop_reason is not StopReason.LIMIT and 0.0 < stride.loading_margin(last) < LOADING_END:
            reason = (f"the landing leg stops being loaded at touch-down (loading margin "
                      f"{stride.loading_margin(last):.1e} at the last point)")
        halves.append(br.points)
        reasons.append(reason)
        pds += [(sign, sp, mu, speed) for sp, mu, speed in found]
    n0 = len(halves[0])
    pts = np.concatenate([halves[0][::-1], halves[1][1:]])
    out = []
    for sign, sp, mu, speed in pds:
        idx = (n0 - 1 - sp.index) if sign < 0 else (n0 - 1 + sp.index)
        out.append([sp.u.copy(), mu, speed, idx])
    if abs(pts[0, 0]) > abs(pts[-1, 0]):
        pts, reasons = pts[::-1], reasons[::-1]
        for o in out:
            o[3] = len(pts) - 1 - o[3]
    period_doublings = [ScheduledPD(u, mu, speed, float(i)) for u, mu, speed, i in out]
    return ScheduledTrace(pts, reasons, period_doublings)


def continue_beyond(stride: ScheduledStride, u_end, u_before, *, energy_max: float = 3.0,
                    speed_max: float = 3.0, max_points: int = 250, ds: float = 0.01, ds_max: float = 0.05,
                    newton_tol: float = 1e-10) -> ScheduledTrace:
    """The scheduled branch from ``u_end`` (the last point of an event-driven
    branch that ends at a landing graze) onwards, in the direction of the
    secant ``u_end − u_before``: past the graze the landing foot rises through
    the ground level, which only the scheduled formulation allows."""
    u_end = np.asarray(u_end, float)
    t0 = u_end - np.asarray(u_before, float)
    if not np.linalg.norm(t0) > 0:
        raise ValueError("continue_beyond: u_end and u_before must differ")
    br, found = _follow(stride, u_end, ds, energy_max=energy_max, speed_max=speed_max, max_points=max_points,
                        ds_max=ds_max, newton_tol=newton_tol, start=Seed(u_end, t0 / np.linalg.norm(t0)))
    pds = [ScheduledPD(sp.u.copy(), mu, speed, float(sp.index)) for sp, mu, speed in found]
    return ScheduledTrace(br.points, ["the event-driven branch's landing graze", br.stop_message], pds)


def scheduled_record(stride: ScheduledStride, u) -> PointRecord | None:
    """The atlas record of one scheduled gait (None if it cannot be evaluated)."""
    try:
        m = stride.metrics(u)
        res = float(np.max(np.abs(stride.residual(u))))
        mu, stable = multipliers_and_stability(monodromy(stride, u))
    except EvaluationFailure:
        return None
    return PointRecord(
        state=stride.as_dict(u), energy=m.energy, speed=m.speed, stride_time=m.stride_time,
        stride_length=m.stride_length, residual=res,
        multipliers=[[float(x.real), float(x.imag)] for x in mu], stable=stable,
        footfalls=m.footfalls, gait_class=m.gait_class, swing_oscillations=m.swing_oscillations,
        humps={"l": m.humps, "r": m.humps}, signature="scheduled touch-down")
