"""Test functions along a branch and location of their sign changes.

Three families of scalar test functions ``g(u, t, J)`` are evaluated at each
accepted point:

* ``"fold:<monitor>"`` -- d(monitor)/ds = grad(monitor) . t; a sign change is a
  fold (turning point) of the branch in that monitor;
* ``"branch_point"`` -- ``det([J; t^T])`` normalised by its row norms.  Along a regular branch with a
  continuously oriented tangent the bordered matrix is regular, so the
  determinant keeps its sign through folds and changes sign exactly at simple
  branch points (where ``J`` loses rank);
* the user test functions of the problem.

A sign change between two consecutive points is located by a bracketing root
finder (Brent's method: bisection safeguarded inverse-quadratic/secant steps)
in the pseudo-arclength ``sigma`` measured from the left point: each trial
``sigma`` is turned into a curve point by Newton on
``F(u) = 0, t_left . (u - u_left) = sigma``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from .corrector import NewtonFailure, bordered_determinant, newton_correct, unit_tangent
from .options import ContinuationOptions
from .problem import ContinuationProblem, EvaluationFailure

TestFn = Callable[[np.ndarray, np.ndarray, np.ndarray], float]


@dataclass
class PointState:
    """A corrected point with everything evaluated there (internal)."""

    u: np.ndarray
    t: np.ndarray
    J: np.ndarray
    s: float = 0.0
    h: float = 0.0
    iterations: int = 0
    monitors: dict[str, float] = field(default_factory=dict)
    tests: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class TestSpec:
    """One test function: its branch-wide name, special-point kind/name and g.

    ``uses_jacobian``: whether ``g`` reads the tangent and the Jacobian (a
    fold's or a branch point's test) or the point only (the problem's own
    test functions): a zero of the latter is located without a Jacobian at
    its trial points (docs/models.md M23)."""

    __test__ = False

    key: str
    kind: str
    name: str
    g: TestFn
    uses_jacobian: bool = True


def build_tests(problem: ContinuationProblem, options: ContinuationOptions) -> list[TestSpec]:
    """The test functions selected by ``options`` for ``problem``."""
    specs: list[TestSpec] = []
    if options.detect_folds is True:
        fold_names = list(problem.monitors)
    elif options.detect_folds is False:
        fold_names = []
    else:
        fold_names = list(options.detect_folds)
        unknown = [n for n in fold_names if n not in problem.monitors]
        if unknown:
            raise ValueError(
                f"detect_folds names {unknown} are not monitors of the problem (monitors: {sorted(problem.monitors)})"
            )
    for name in fold_names:
        specs.append(TestSpec(f"fold:{name}", "fold", name, _fold_test(problem, name)))
    if options.detect_branch_points:
        specs.append(TestSpec("branch_point", "branch_point", "branch_point", lambda u, t, J: bordered_determinant(J, t)))
    if options.detect_events:
        for name, tf in problem.test_functions.items():
            specs.append(TestSpec(name, tf.kind, name, _user_test(tf.fn), uses_jacobian=False))
    return specs


def _fold_test(problem: ContinuationProblem, name: str) -> TestFn:
    return lambda u, t, J: problem.monitor_derivative(name, u, t)


def _user_test(fn) -> TestFn:
    return lambda u, t, J: float(fn(u))


def evaluate_tests(specs: list[TestSpec], u, t, J) -> dict[str, float]:
    return {spec.key: float(spec.g(u, t, J)) for spec in specs}


def sign_changed(a: float, b: float) -> bool:
    """True if ``b`` is on the other side of zero than ``a`` (``b == 0`` counts).

    A value that lands exactly on zero is reported once, on arrival.
    """
    return (a < 0.0 <= b) or (a > 0.0 >= b)


@dataclass
class Located:
    """Result of `locate_zero`."""

    sigma: float
    u: np.ndarray
    t: np.ndarray
    J: np.ndarray
    value: float
    refined: bool


def point_at(
    problem: ContinuationProblem, options: ContinuationOptions, left: PointState, right_u: np.ndarray, sigma: float,
    sigma_right: float, *, with_jacobian: bool = True,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The curve point at pseudo-arclength ``sigma`` from ``left`` (Newton from the chord
    between the two points), its unit tangent and Jacobian (None, None without
    ``with_jacobian``)."""
    guess = left.u + (sigma / sigma_right) * (right_u - left.u)
    # Newton's method whichever the corrector: a special point is refined and
    # switched at from this point, which the chord's linear convergence leaves
    # only just within newton_tol (on the biped's galloping in place that sent
    # the refinement of a branch point to its neighbour ΔE 0.007 away)
    u, _ = newton_correct(problem, guess, left.t, left.u, sigma, options.newton_tol, options.newton_max_iter)
    if not with_jacobian:
        return u, None, None
    return (u, *tangent_and_jacobian(problem, u, left.t))


def tangent_and_jacobian(problem: ContinuationProblem, u: np.ndarray, orient: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The unit tangent (oriented along ``orient``) and the Jacobian at the curve point ``u``;
    NewtonFailure where the Jacobian cannot be evaluated."""
    try:
        J = problem.jacobian(u)
    except EvaluationFailure as exc:
        raise NewtonFailure(str(exc)) from exc
    return unit_tangent(J, orient=orient), J


def locate_zero(
    problem: ContinuationProblem,
    options: ContinuationOptions,
    left: PointState,
    right: PointState,
    g: TestFn,
    g_left: float,
    g_right: float,
    *,
    uses_jacobian: bool = True,
    xtol: float | None = None,
) -> Located:
    """Locate the zero of ``g`` between ``left`` and ``right`` (a sign change).

    The zero is bracketed in ``sigma`` in ``[0, t_left . (u_right - u_left)]``
    and located to ``xtol`` (default ``options.refine_tol``).  If a trial point fails to converge,
    the secant estimate is returned with ``refined=False``. Without
    ``uses_jacobian`` (``g`` reads the point only, ``g(u, None, None)``) the
    trial points get no Jacobian: only the located point does, the same as
    with it (docs/models.md M23).
    """
    sigma_right = float(left.t @ (right.u - left.u))
    cache: dict[float, tuple] = {0.0: (left.u, left.t, left.J, g_left), sigma_right: (right.u, right.t, right.J, g_right)}

    def f(sigma: float) -> float:
        if sigma not in cache:
            u, t, J = point_at(problem, options, left, right.u, sigma, sigma_right, with_jacobian=uses_jacobian)
            value = float(g(u, t, J))
            if not np.isfinite(value):
                # a test function undefined at a trial point (e.g. a failing
                # evaluation): keep the secant estimate, unrefined
                raise NewtonFailure(f"test function is {value} at a trial point")
            cache[sigma] = (u, t, J, value)
        return cache[sigma][3]

    if g_left == 0.0:
        return Located(0.0, left.u, left.t, left.J, 0.0, True)
    if g_right == 0.0:
        return Located(sigma_right, right.u, right.t, right.J, 0.0, True)
    try:
        if not sigma_right > 0.0:
            raise NewtonFailure("degenerate bracket")
        sigma, info = brentq(
            f, 0.0, sigma_right, xtol=options.refine_tol if xtol is None else xtol, rtol=4 * np.finfo(float).eps,
            maxiter=options.refine_max_iter, full_output=True, disp=False,
        )
        value = f(sigma)
        u, t, J, _ = cache[sigma]
        if J is None:
            t, J = tangent_and_jacobian(problem, u, left.t)
        return Located(float(sigma), u, t, J, value, bool(info.converged))
    except NewtonFailure:
        sigma = sigma_right * g_left / (g_left - g_right)
        frac = sigma / sigma_right if sigma_right != 0.0 else 0.5
        u = left.u + frac * (right.u - left.u)
        t = left.t + frac * (right.t - left.t)
        t = t / np.linalg.norm(t)
        J = left.J if frac < 0.5 else right.J
        return Located(float(sigma), u, t, J, float("nan"), False)
