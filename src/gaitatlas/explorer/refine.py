"""Branch points located precisely: the root of the bordered determinant τ(s)
along the branch, or the minimum of σ₂(J − I), with tightly integrated maps
(and on each smooth piece where the map is only piecewise smooth)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from gaitatlas.continuation import ContinuationError, EvaluationFailure, NewtonFailure, newton_correct
from gaitatlas.gaits.poincare import MapFailure

from .options import MAX_RESIDUAL


def extra_multiplier_distance(J: np.ndarray) -> float:
    """|μ − 1| of the multiplier second closest to +1 (the first is the
    family's trivial one): the extra multiplier of a branch point."""
    d = np.sort(np.abs(np.linalg.eigvals(J) - 1.0))
    return float(d[1]) if d.size > 1 else float("inf")


#: the residual to which a refinement corrects its points (the accurate maps')
REFINE_NEWTON_TOL = 5e-11


def points_along(aprob, u0, t, tol: float = REFINE_NEWTON_TOL, max_iter: int = 30):
    """``point(sg)``: the point of the branch of ``aprob`` at pseudo-arclength
    sg from ``u0`` along the unit vector ``t`` (Newton's method to ``tol``),
    each sg corrected once. Newton starts from ``u0 + sg t``, or between the
    two points already corrected nearest on either side of sg where there
    are such: a root search's or a minimisation's later trials lie close to
    its earlier ones, so one iteration (always made) meets the tolerance
    there (docs/models.md M23)."""
    cache: dict[float, np.ndarray] = {}

    def point(sg):
        sg = float(sg)
        if sg not in cache:
            below = max((x for x in cache if x < sg), default=None)
            above = min((x for x in cache if x > sg), default=None)
            if below is None or above is None:
                guess = u0 + sg * t
            else:
                guess = cache[below] + ((sg - below) / (above - below)) * (cache[above] - cache[below])
            cache[sg] = newton_correct(aprob, guess, t, u0, sg, tol, max_iter, min_iter=1)[0]
        return cache[sg]

    return point


#: half the window of pseudo-arclength next to a root of τ in which σ₂(J − I)'s minimum
#: is searched when the root's extra multiplier is not within 1e-6 of +1 (M31)
NEAR_TAU_ROOT = 0.002


def refine_branch_point(afam, sp, seed_amplitude: float, direction=None):
    """The branch point, located with tightly integrated maps.

    The continuation detects a branch point by a sign change of the
    bordered determinant of its finite-difference Jacobian at the default
    tolerances, which places it only roughly: on the split in-place
    branches the extra multiplier moves by 0.02 per 0.001 of arclength.
    Here the branch near the detected point is corrected with maps at
    rtol = atol = 1e-12 and two estimates are made: (1) the root of
    τ(s) (:func:`tau_roots`), its sign change searched within ±5e-4,
    ±0.002 and then ±4 seed amplitudes of pseudo-arclength; (2) the
    minimum of σ₂(J − I). The one whose extra multiplier is closer to +1
    is kept; where the map is only piecewise smooth at the point the same
    root search also runs on each smooth piece (see below). Returns
    (point, σ₂ there, the monodromy used); σ₂ = nan and J = None if every
    search failed.

    On the split in-place orbits both legs lift off together, so a
    perturbation that parts them lands on one of two smooth pieces of the
    map and a central difference averages their derivatives. Each piece
    has the parent branch as fixed points and its own branch point; the
    new branch on that side leaves from it. There τ is formed with each
    piece's one-sided monodromy (GaitFamily.side_monodromy).
    """
    aprob = afam.problem(sp.u)
    t = sp.tangent if direction is None else np.asarray(direction, float)
    t = t / np.linalg.norm(t)
    failures = (NewtonFailure, MapFailure, EvaluationFailure, ContinuationError, np.linalg.LinAlgError)
    point = points_along(aprob, sp.u, t)

    candidates = tau_roots(afam, point, t, (0.0005, 0.002, 4.0 * seed_amplitude),
                           [afam.monodromy], failures)
    if not candidates or extra_multiplier_distance(candidates[0][1]) > 1e-6:
        found = {}

        def f(sg):
            try:
                u = point(sg)
                J = afam.monodromy(u)
            except failures:
                return 1.0
            val = float(np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)[-2])
            found[sg] = (u, J)
            return val

        if candidates:
            # τ changed sign here: σ₂'s minimum is searched next to that root, not over
            # the whole window, where the branch's neighbouring branch point can be the
            # deeper minimum (two 0.0146 apart on galloping in place; docs/models.md M31)
            s_tau = float(np.dot(candidates[0][0] - sp.u, t))
            bounds = (s_tau - NEAR_TAU_ROOT, s_tau + NEAR_TAU_ROOT)
        else:
            bounds = (-4.0 * seed_amplitude, 4.0 * seed_amplitude)
        try:
            minimize_scalar(f, bounds=bounds, method="bounded", options={"xatol": 1e-10, "maxiter": 80})
            f(0.0)
            candidates += list(found.values())
        except (ValueError, RuntimeError):
            pass
    if not candidates:
        return sp.u, float("nan"), None
    best = min(candidates, key=lambda uJ: extra_multiplier_distance(uJ[1]))
    if extra_multiplier_distance(best[1]) > 1e-6:
        try:  # the pieces met next to the best estimate so far (on the branch)
            orders = afam.kink_orders(best[0])
        except failures:
            orders = set()
        if len(orders) > 1:
            pieces = [lambda u, o=o: afam.side_monodromy(u, o) for o in sorted(orders)]
            candidates += tau_roots(afam, point, t, (0.002, 0.0005, 0.0002), pieces, failures)
            best = min(candidates, key=lambda uJ: extra_multiplier_distance(uJ[1]))
    u, J = best
    return u, float(np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)[-2]), J


def tau_roots(afam, point, t, widths, monodromies, failures):
    """Branch points as roots of τ(s) = det[[J − I, ∇E], [tᵀ, 0]].

    τ is zero exactly where a second multiplier reaches +1 (the energy
    gradient spans what the range of J − I misses on the branch, so τ is
    smooth in s). Points corrected right at a branch point are
    ill-determined along the new branch (the bordered Jacobian is singular
    there), so for each width the branch is sampled by ``point(s)`` at
    regular points 1/4 … 1 width away on both sides, interpolated, and
    τ's sign change nearest s = 0 on the interpolant refined by Brent's
    method, once for each monodromy function in ``monodromies``. Returns
    the (point, monodromy) pairs whose periodicity residual is at most
    MAX_RESIDUAL, from the first width that gives any.
    """
    for width in widths:
        ss = np.concatenate([-width * np.linspace(1.0, 0.25, 4), width * np.linspace(0.25, 1.0, 4)])
        try:
            us = np.array([point(x) for x in ss])
        except failures:
            continue  # the branch ends (e.g. a fall) within this width
        coef = np.polynomial.polynomial.polyfit(ss, us, len(ss) - 1)
        out = []
        for monodromy in monodromies:
            def tau(x, monodromy=monodromy):
                u = np.polynomial.polynomial.polyval(x, coef)
                J = monodromy(u)
                m = J.shape[0]
                A = np.zeros((m + 1, m + 1))
                A[:m, :m] = J - np.eye(m)
                A[:m, m] = afam.energy_gradient(u)
                A[m, :m] = t
                return float(np.linalg.det(A))

            try:
                vals = [(float(x), tau(x)) for x in np.linspace(-width, width, 9)]
                brackets = [(a, b) for (a, fa), (b, fb) in zip(vals[:-1], vals[1:]) if fa * fb < 0]
                if not brackets:
                    continue
                a, b = min(brackets, key=lambda ab: min(abs(ab[0]), abs(ab[1])))
                root = brentq(tau, a, b, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=100)
                u = np.polynomial.polynomial.polyval(root, coef)
                if float(np.max(np.abs(afam.G(u)))) <= MAX_RESIDUAL:
                    out.append((u, monodromy(u)))
            except failures + (ValueError, RuntimeError):
                continue
        if out:
            return out
    return []


def period_doubling_direction(J: np.ndarray) -> tuple[np.ndarray, float]:
    """The unit null vector of J + I (the eigenvector of the multiplier −1,
    the right singular vector of J + I's smallest singular value) and that
    singular value."""
    m = J.shape[0]
    _, sv, vt = np.linalg.svd(J + np.eye(m))
    v = vt[-1]
    k = int(np.argmax(np.abs(v)))
    return v * np.sign(v[k]), float(sv[-1])


def refine_period_doubling(afam, sp, widths=(2e-3, 1e-2)):
    """The period doubling near the located point ``sp``, with tightly
    integrated maps (``afam``: the accurate gait family, rtol = atol =
    1e-12): the root of det(J + I) along the branch (the branch corrected at
    pseudo-arclength σ from ``sp.u`` along its tangent, Brent's method on
    σ ∈ [−w, w] for the first width w that brackets a sign change). Returns
    (point, monodromy there, the unit −1 eigenvector v of the monodromy
    (:func:`period_doubling_direction`), σ_min(J + I)); where no width
    brackets a root, the point is ``sp.u`` itself. Raises what the maps
    raise at ``sp.u``."""
    aprob = afam.problem(sp.u)
    t = np.asarray(sp.tangent, float)
    t = t / np.linalg.norm(t)
    failures = (NewtonFailure, MapFailure, EvaluationFailure, ContinuationError, np.linalg.LinAlgError)
    point = points_along(aprob, sp.u, t)

    def g(sg):
        J = afam.monodromy(point(sg))
        return float(np.linalg.det(J + np.eye(J.shape[0])))

    u = np.array(sp.u, float)
    for w in widths:
        try:
            a, b = g(-w), g(w)
            if a * b < 0:
                root = brentq(g, -w, w, xtol=1e-12, rtol=4 * np.finfo(float).eps, maxiter=60)
                cand = point(root)
                if float(np.max(np.abs(afam.G(cand)))) <= MAX_RESIDUAL:
                    u = cand
                break
        except failures + (ValueError, RuntimeError):
            continue
    J = afam.monodromy(u)
    v, sigma = period_doubling_direction(J)
    return u, J, v, sigma
