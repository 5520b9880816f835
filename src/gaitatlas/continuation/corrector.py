"""Tangents and the bordered Newton corrector shared by all algorithms.

The corrector solves the square system

    F(u) = 0,            (m-1 equations)
    b . (u - u_ref) = sigma        (1 equation)

for a border vector ``b`` (in pseudo-arclength continuation the previous unit
tangent).  Its Jacobian is the bordered matrix ``[J; b^T]``, regular at every
regular point of the curve *including folds* as long as ``b`` is not
orthogonal to the curve.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .problem import ContinuationProblem, ContinuationStop, EvaluationFailure


class NewtonFailure(Exception):
    """The corrector did not converge; the message says why."""


def unit_tangent(J: np.ndarray, orient: Optional[np.ndarray] = None) -> np.ndarray:
    """Unit null vector of the ``(m-1, m)`` Jacobian ``J`` (from its SVD).

    If ``orient`` is given the sign is chosen so that ``t . orient > 0``.
    """
    _, _, vt = np.linalg.svd(J, full_matrices=True)
    t = vt[-1].copy()
    if orient is not None and float(t @ orient) < 0.0:
        t = -t
    return t


def null_space(J: np.ndarray, k: int) -> np.ndarray:
    """Orthonormal basis ``(m, k)`` of the k right singular vectors of smallest singular value."""
    _, _, vt = np.linalg.svd(J, full_matrices=True)
    return vt[-k:].T.copy()


def left_null_vector(J: np.ndarray) -> np.ndarray:
    """Unit left singular vector of ``J`` for its smallest singular value."""
    u, _, _ = np.linalg.svd(J, full_matrices=True)
    return u[:, -1].copy()


def bordered_determinant(J: np.ndarray, t: np.ndarray) -> float:
    """``det([J; t^T])`` divided by the product of the row norms, in ``[-1, 1]``.

    Its sign flips at simple branch points, not at folds.  The normalisation
    (Hadamard's inequality) makes the value independent of the scaling of the
    equations and keeps it from over/underflowing for larger ``m``.
    """
    A = np.vstack([J, t[None, :]])
    sign, logdet = np.linalg.slogdet(A)
    if sign == 0.0:
        return 0.0
    norms = np.linalg.norm(A, axis=1)
    if np.any(norms == 0.0):
        return 0.0
    return float(sign * np.exp(logdet - np.sum(np.log(norms))))


#: correctors of `newton_correct` (and `ContinuationOptions.corrector`)
CORRECTORS = ("chord", "newton")

#: a chord iteration that reduces the residual by less than this factor is
#: slow: the chord corrector then gives up and Newton's method starts over
CHORD_SLOW = 0.25

#: chord iterations counted as one Newton iteration in the iteration count a
#: chord correction reports (step-size control): with a contraction of at
#: most CHORD_SLOW, three gain a factor of at least 64
CHORD_PER_NEWTON = 3


def newton_correct(
    problem: ContinuationProblem,
    u_guess: np.ndarray,
    border: np.ndarray,
    u_ref: np.ndarray,
    sigma: float,
    tol: float,
    max_iter: int,
    *,
    jacobian: Optional[np.ndarray] = None,
    min_iter: int = 0,
) -> tuple[np.ndarray, int]:
    """Solve ``F(u) = 0, border . (u - u_ref) = sigma`` by Newton's method.

    Converged when the max-norm of the full residual (F and the border
    equation) is ``<= tol``.  Returns ``(u, iterations)``.  Raises
    `NewtonFailure` on non-convergence within ``max_iter`` iterations,
    divergence (residual grown by 1e6), a non-finite residual, a singular
    bordered matrix or an `EvaluationFailure`; `ContinuationStop` propagates
    with the offending point attached as ``exc.u``.

    With ``jacobian`` (``dF/du`` at a nearby point, e.g. the last point of
    a branch, whose tangent step gave ``u_guess``) the chord method comes
    first: Newton's iteration with that Jacobian kept, one residual per
    iteration and no new Jacobian. It is accepted when it converges within
    ``max_iter`` iterations, each reducing the residual by at least the
    factor `CHORD_SLOW`; otherwise (slow, an evaluation that fails, a
    singular matrix) Newton's method starts over from ``u_guess``, exactly
    as without ``jacobian``. A chord correction reports as ``iterations``
    its iterations divided by `CHORD_PER_NEWTON`, rounded up (what step-size
    control compares with a Newton iteration count).

    ``min_iter``: iterations made even where the residual is within ``tol``
    before them (a guess already close to the curve, polished by Newton's
    quadratic step rather than accepted just within the tolerance).
    """
    if jacobian is not None:
        try:
            u, it = _iterate(problem, u_guess, border, u_ref, sigma, tol, max_iter,
                             chord=np.asarray(jacobian, dtype=float), min_iter=min_iter)
            return u, -(-it // CHORD_PER_NEWTON)
        except (NewtonFailure, ContinuationStop):
            pass  # Newton's method starts over from u_guess
    return _iterate(problem, u_guess, border, u_ref, sigma, tol, max_iter, min_iter=min_iter)


def _evaluate(fn, u: np.ndarray, what: str):
    """``fn(u)``: an EvaluationFailure becomes a NewtonFailure naming
    ``what``; a ContinuationStop goes on with the point attached."""
    try:
        return fn(u)
    except EvaluationFailure as exc:
        raise NewtonFailure(f"{what} evaluation failed: {exc}") from exc
    except ContinuationStop as exc:
        if exc.u is None:
            exc.u = u.copy()
        raise


def _iterate(problem, u_guess, border, u_ref, sigma, tol, max_iter,
             chord: Optional[np.ndarray] = None, min_iter: int = 0) -> tuple[np.ndarray, int]:
    """The iteration of `newton_correct`: Newton's method, or with ``chord``
    (a Jacobian kept for every iteration) the chord method, which also gives
    up (NewtonFailure) on an iteration reducing the residual by less than
    the factor `CHORD_SLOW`."""
    u = np.array(u_guess, dtype=float)
    A = None if chord is None else np.vstack([chord, border[None, :]])
    res0 = None
    for it in range(max_iter + 1):
        r = _evaluate(problem.residual, u, "residual")
        n = float(border @ (u - u_ref)) - sigma
        res = max(float(np.max(np.abs(r))), abs(n))
        if not np.isfinite(res):
            raise NewtonFailure("non-finite residual")
        if res <= tol and it >= min_iter:
            return u, it
        if chord is not None:
            if res0 is not None and res > CHORD_SLOW * res0:
                raise NewtonFailure(f"slow chord iteration (residual {res:.3e} from {res0:.3e})")
            res0 = res
        elif res0 is None:
            res0 = res
        elif res > 1e6 * max(res0, tol):
            raise NewtonFailure(f"diverged (residual {res:.3e} from {res0:.3e})")
        if it == max_iter:
            raise NewtonFailure(f"no convergence in {max_iter} iterations (residual {res:.3e})")
        if A is None:
            M = np.vstack([_evaluate(problem.jacobian, u, "Jacobian"), border[None, :]])
        else:
            M = A
        try:
            du = np.linalg.solve(M, -np.append(r, n))
        except np.linalg.LinAlgError as exc:
            raise NewtonFailure("singular bordered Jacobian") from exc
        if not np.all(np.isfinite(du)):
            raise NewtonFailure("non-finite Newton update")
        u = u + du
    raise AssertionError("unreachable")  # pragma: no cover

