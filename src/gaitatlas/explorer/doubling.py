"""The period doublings of continued branches checked with the exact monodromy (docs/models.md M43).

A branch's −1 crossing is located and refined with the accurate map's
central-difference monodromy (:func:`~.refine.refine_period_doubling`). Where
J's entries reach 10³–10⁴ (near full compression) or the map has a kink (legs
in step: two events at one instant, their order the rounding's choice) the
differences read a multiplier −1 that the map does not have, or locate it off
(of the biped's default atlas's 260 event-driven doublings, 19 are none and 9
lie off the exact monodromy's, M43).
So each one is checked with the model's exact monodromy (variational equations,
M25) wherever that has one: kept where a multiplier of the exact J is within
PERIOD_DOUBLING_TOL of −1 (stored as before, with the differences' J); else the
root of det(J + I) of the exact monodromy along the branch is looked for
(:func:`_relocated`) and taken where a multiplier is within PERIOD_DOUBLING_TOL
of −1 there (``detail.relocated``); else the point is ``nonsmooth`` with
``detail.not_a_branch_point`` and queues nothing. The in-place family's −1
crossings: :func:`~.inplace.check_crossing` with ``multiplier=-1``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import numpy as np

from scipy.optimize import brentq

from gaitatlas.continuation import ContinuationError, EvaluationFailure, NewtonFailure
from gaitatlas.gaits.poincare import MapFailure

from .inplace import exact_monodromy
from .options import ACCURATE_FD_STEP, MAX_RESIDUAL, PERIOD_DOUBLING_TOL
from .refine import period_doubling_direction, points_along

#: the pseudo-arclengths (either side) at which a branch is sampled for the
#: exact monodromy's −1 crossing near a doubling it does not confirm
RELOCATE_AT = (1e-5, 1e-4, 1e-3, 2e-3, 1e-2)


@dataclass
class CheckedDoubling:
    """A located period doubling after the exact check: ``kind``
    ("period_doubling" or "nonsmooth"); where relocated or found false, ``u``,
    ``J`` (the exact monodromy there), ``direction`` (the −1 eigenvector, None
    where not a doubling) and ``sigma`` (σ_min(J + I)); None where it is kept
    as located. ``detail``: what the check found."""

    kind: str = "period_doubling"
    u: np.ndarray | None = None
    J: np.ndarray | None = None
    direction: np.ndarray | None = None
    sigma: float = float("nan")
    detail: dict = field(default_factory=dict)


def distance_to_minus_one(J) -> float:
    """|μ + 1| of the multiplier of J nearest −1."""
    return float(np.min(np.abs(np.linalg.eigvals(J) + 1.0)))


def exact_family(ex, pattern: str, period: int = 1):
    """The gait family of ``ex``'s accurate map of ``pattern`` with exact monodromies."""
    key = ("exact accurate family", pattern, int(period))
    if key not in ex.ctx:
        from gaitatlas.continuation.gaits import GaitFamily

        ex.ctx[key] = GaitFamily(ex.accurate_map(pattern, period), ACCURATE_FD_STEP, "exact")
    return ex.ctx[key]


def _relocated(efam, u, tangent):
    """(point, exact monodromy) of the root of det(J + I) of the exact
    monodromy along the branch of ``efam`` through ``u`` nearest ``u``, where
    a multiplier is within PERIOD_DOUBLING_TOL of −1 there; (None, None) where
    there is none. The branch is sampled at pseudo-arclength :data:`RELOCATE_AT`
    either side (a doubling next to a branch's end has the end within 1e-4 on
    one side: the biped's B35 at E 1.4002, B59 at E 14.006) and each sign
    change between neighbouring samples is refined by Brent's method (at a
    kink, where det(J + I) jumps, the root found has no multiplier at −1)."""
    t = np.asarray(tangent, float)
    t = t / np.linalg.norm(t)
    point = points_along(efam.problem(u), u, t)
    failures = (NewtonFailure, MapFailure, EvaluationFailure, ContinuationError, np.linalg.LinAlgError)

    def g(sg):
        J = efam.monodromy(u if sg == 0 else point(sg))
        return float(np.linalg.det(J + np.eye(J.shape[0])))

    vals = []
    for sg in sorted({0.0, *RELOCATE_AT, *(-x for x in RELOCATE_AT)}):
        try:
            vals.append((sg, g(sg)))
        except failures:
            continue
    brackets = [(a, b) for (a, fa), (b, fb) in zip(vals[:-1], vals[1:]) if fa * fb < 0]
    for a, b in sorted(brackets, key=lambda ab: min(abs(ab[0]), abs(ab[1]))):
        try:
            root = brentq(g, a, b, xtol=1e-12, rtol=4 * np.finfo(float).eps, maxiter=60)
            ur = u if root == 0 else point(root)
            if float(np.max(np.abs(efam.G(ur)))) > MAX_RESIDUAL:
                continue
            Jr = efam.monodromy(ur)
        except failures + (ValueError, RuntimeError):
            continue
        if distance_to_minus_one(Jr) <= PERIOD_DOUBLING_TOL:
            return np.array(ur, float), Jr
    return None, None


def check_doubling(efam, u, tangent) -> CheckedDoubling:
    """The period doubling located at ``u`` (``tangent``: the branch's there)
    checked with the exact monodromies of ``efam`` (:func:`exact_family`;
    module docstring)."""
    u = np.asarray(u, float)
    J = exact_monodromy(efam.pmap, u)
    if J is None:
        return CheckedDoubling()      # no exact monodromy: as located
    d0 = distance_to_minus_one(J)
    if d0 <= PERIOD_DOUBLING_TOL:
        return CheckedDoubling()
    mu = np.linalg.eigvals(J)
    near = complex(mu[np.argmin(np.abs(mu + 1.0))])
    found = f"the exact monodromy's multiplier nearest −1 there is {near.real:.6g}" + (
        f"{near.imag:+.3g}i" if abs(near.imag) > 1e-12 else "")
    e0 = float(efam.pmap.energy(u))
    ur, Jr = _relocated(efam, u, tangent)
    if Jr is not None:
        dr, sr = period_doubling_direction(Jr)
        return CheckedDoubling(u=ur, J=Jr, direction=dr, sigma=sr, detail={
            "relocated": {"from_energy": e0, "why": found + " (M43)"}})
    return CheckedDoubling("nonsmooth", u=u, J=J, sigma=period_doubling_direction(J)[1], detail={
        "not_a_branch_point": (f"the finite-difference monodromy's −1 crossing at E {e0:.6g} is not the "
                               f"map's: {found}, and no multiplier reaches −1 on the branch nearby (M43)")})
