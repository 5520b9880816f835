"""Branch switching at simple branch points.

At a simple branch point ``u*`` the Jacobian ``J = F'(u*)`` has rank m-2: a
2-D right null space spanned by ``N = [n1, n2]`` and a left null vector
``psi``.  Curves through ``u*`` leave it in directions ``d = N a`` that solve
the algebraic bifurcation equation (ABE)

    psi . F''(u*)[N a, N a] = a^T Q a = 0,   Q_ij = psi . F''(u*)[n_i, n_j],

which has two distinct real roots (lines) iff ``Q`` is indefinite.  One root
is the tangent of the branch already computed, the other the new branch.  The
new branch is in general *not* orthogonal to the old one (e.g. transcritical
bifurcations), which is why the ABE is the default method.  ``F''`` is taken
by central second differences.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .branch import Branch, Seed, SpecialPoint
from .corrector import NewtonFailure, left_null_vector, newton_correct, null_space, unit_tangent
from .options import ContinuationOptions
from .problem import ContinuationError, ContinuationProblem

#: Relative step of the second differences, eps**(1/4) ~ 1.2e-4: balances the
#: O(h^2) truncation error against the O(eps/h^2) round-off error.
FD2_STEP = float(np.finfo(float).eps ** 0.25)


class BranchSwitchError(ContinuationError):
    """The point is not a simple branch point, or the new branch cannot be reached."""


def second_derivative(problem: ContinuationProblem, u: np.ndarray, v: np.ndarray, step: float = FD2_STEP) -> np.ndarray:
    """``F''(u)[v, v]`` by a central second difference along the unit direction ``v``."""
    v = v / np.linalg.norm(v)
    h = step * max(1.0, float(np.linalg.norm(u)))
    return (problem.residual(u + h * v) - 2.0 * problem.residual(u) + problem.residual(u - h * v)) / (h * h)


def bifurcation_directions(
    problem: ContinuationProblem,
    u: np.ndarray,
    tangent: np.ndarray,
    *,
    method: str = "abe",
    step: float = FD2_STEP,
) -> tuple[np.ndarray, np.ndarray]:
    """The directions of the old and the new branch at the branch point ``u``.

    Parameters
    ----------
    tangent:
        Tangent of the known branch at ``u`` (selects which root is "old").
    method:
        ``"abe"`` (algebraic bifurcation equation, default) or
        ``"orthogonal"`` (the null vector orthogonal to ``tangent``; exact for
        pitchforks only).

    Returns
    -------
    (d_old, d_new):
        Unit vectors in the 2-D null space of ``F'(u)``; ``d_old . tangent >= 0``.
        The sign of ``d_new`` is arbitrary.

    Raises
    ------
    BranchSwitchError
        If the ABE has no two distinct real roots (not a simple branch point).
    """
    J = problem.jacobian(u)
    N = null_space(J, 2)
    t_old = np.asarray(tangent, dtype=float)
    a_old = N.T @ t_old
    if method == "orthogonal":
        if np.linalg.norm(a_old) < 0.5:
            raise BranchSwitchError("the tangent is not in the null space of the Jacobian: not at a branch point")
        a_old = a_old / np.linalg.norm(a_old)
        a_new = np.array([-a_old[1], a_old[0]])
        return N @ a_old, N @ a_new
    if method != "abe":
        raise ValueError(f"method must be 'abe' or 'orthogonal', got {method!r}")

    psi = left_null_vector(J)
    n1, n2 = N[:, 0], N[:, 1]
    q11 = float(psi @ second_derivative(problem, u, n1, step))
    q22 = float(psi @ second_derivative(problem, u, n2, step))
    # F''[n1+n2, n1+n2] = q11 + 2 q12 + q22, with the direction normalised by 1/sqrt(2)
    q_sum = 2.0 * float(psi @ second_derivative(problem, u, n1 + n2, step))
    q12 = 0.5 * (q_sum - q11 - q22)
    Q = np.array([[q11, q12], [q12, q22]])
    w, R = np.linalg.eigh(Q)
    scale = max(abs(w[0]), abs(w[1]))
    if not (w[0] < 0.0 < w[1]) or min(-w[0], w[1]) < 1e-6 * scale:
        raise BranchSwitchError(
            f"the algebraic bifurcation equation has no two distinct real roots (eigenvalues {w[0]:.3e}, {w[1]:.3e}): "
            "not a simple branch point"
        )
    # in eigen-coordinates w0 y0^2 + w1 y1^2 = 0  =>  y = (sqrt(w1), +-sqrt(-w0))
    roots = [R @ np.array([np.sqrt(w[1]), sign * np.sqrt(-w[0])]) for sign in (1.0, -1.0)]
    dirs = [N @ (r / np.linalg.norm(r)) for r in roots]
    align = [abs(float(d @ t_old)) for d in dirs]
    d_old, d_new = (dirs[0], dirs[1]) if align[0] >= align[1] else (dirs[1], dirs[0])
    if float(d_old @ t_old) < 0:
        d_old = -d_old
    return d_old, d_new


def switch_branch(
    problem: ContinuationProblem,
    branch: Branch,
    special_point: SpecialPoint,
    *,
    amplitude: Optional[float] = None,
    method: str = "abe",
    options: Optional[ContinuationOptions] = None,
) -> tuple[Seed, Seed]:
    """Two seeds on the new branch through a branch point, one in each direction.

    Each seed ``(u0, t0)`` is the point at pseudo-arclength ``amplitude`` from
    the branch point along ``+d_new`` (resp. ``-d_new``), corrected onto the
    new branch by Newton (border ``d_new``), with its unit tangent pointing
    away from the branch point.  Continue with
    ``continuation(problem, Palc(), options, start=seed)``.

    Parameters
    ----------
    amplitude:
        Distance of the seeds from the branch point (units of ``u``).
        Default: ``|options.ds|``.
    method:
        ``"abe"`` or ``"orthogonal"``, see `bifurcation_directions`.
    options:
        Newton settings; default: the options the branch was computed with.
    """
    if special_point.kind != "branch_point":
        raise ValueError(f"special_point must be of kind 'branch_point', got {special_point.kind!r}")
    opts = options or branch.options or ContinuationOptions()
    amplitude = abs(opts.ds) if amplitude is None else float(amplitude)
    if not amplitude > 0:
        raise ValueError(f"amplitude must be > 0, got {amplitude!r}")
    u_bp = np.asarray(special_point.u, dtype=float)
    _, d_new = bifurcation_directions(problem, u_bp, special_point.tangent, method=method)
    seeds = []
    for d in (d_new, -d_new):
        try:
            u, _ = newton_correct(problem, u_bp + amplitude * d, d, u_bp, amplitude, opts.newton_tol, opts.newton_max_iter)
        except NewtonFailure as exc:
            raise BranchSwitchError(f"could not correct a point on the new branch: {exc}") from exc
        seeds.append(Seed(u, unit_tangent(problem.jacobian(u), orient=d)))
    return seeds[0], seeds[1]


# -- branch points with a null space of more than two dimensions (docs/models.md M21) -----------
#: two unit directions are one line when |d1 . d2| exceeds 1 - LINE_TOL
LINE_TOL = 1e-6


def _orth(A: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """An orthonormal basis of the columns of ``A`` (rank by ``tol``)."""
    if A.size == 0:
        return A.reshape(A.shape[0], 0)
    u, s, _ = np.linalg.svd(A, full_matrices=False)
    return u[:, s > tol * max(1.0, float(s[0]) if s.size else 1.0)]


def _intersection(A: np.ndarray, B: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """An orthonormal basis of the intersection of the spans of the orthonormal ``A`` and ``B``."""
    if A.shape[1] == 0 or B.shape[1] == 0:
        return A[:, :0]
    u, s, _ = np.linalg.svd(A.T @ B)
    return A @ u[:, : int(np.sum(s > 1.0 - tol))]


def _add_line(lines: list, d: np.ndarray) -> bool:
    d = d / np.linalg.norm(d)
    if any(abs(float(d @ e)) > 1.0 - LINE_TOL for e in lines):
        return False
    lines.append(d)
    return True


def isotropy_directions(null: np.ndarray, tangent: np.ndarray, symmetries=(), *,
                        tol: float = 1e-6) -> list[np.ndarray]:
    """The directions of the new branches at a branch point whose null space
    has more than two dimensions (docs/models.md M21).

    ``null`` (m, k): an orthonormal basis of the null space of ``F'(u*)``,
    k ≥ 2; ``tangent``: the known branch's tangent (in that null space);
    ``symmetries``: matrices S (m, m; orthogonal, e.g. signed permutations)
    with F(S u) = S F(u) that fix the point, S u* = u*: the isotropy
    subgroup of u* (with the identity left out; closed under composition).

    The new directions lie in K, the null space less the tangent (k − 1
    dimensions). With symmetries, K is first made exactly invariant (its
    projector averaged over the group) and the equivariant branching
    lemma's directions are returned: the lines of K fixed by a subgroup —
    the one-dimensional +1 eigenspaces of each S on K and the
    one-dimensional intersections of its larger ones, two at a time — each
    line's images under the symmetries added exactly (S d, so that tasks
    along them pair as mirror images, M16). Without symmetries (or where
    none gives a line): K's basis vectors and their sums and differences
    in pairs, (e_i ± e_j)/√2. Unit vectors, one per line (the sign
    arbitrary: a branch leaves along ±d), orthogonal to the tangent."""
    N = np.asarray(null, float)
    t = np.asarray(tangent, float)
    a = N.T @ t
    if not np.linalg.norm(a) > 0.5 * np.linalg.norm(t):
        raise BranchSwitchError("the tangent is not in the null space of the Jacobian: not at a branch point")
    a = a / np.linalg.norm(a)
    # K: the null space's complement of the tangent
    C = np.linalg.svd(np.eye(N.shape[1]) - np.outer(a, a))[0][:, : N.shape[1] - 1]
    K = N @ C
    syms = [np.asarray(S, float) for S in symmetries]
    lines: list[np.ndarray] = []
    if syms and K.shape[1] >= 1:
        P = K @ K.T
        Pbar = (P + sum(S @ P @ S.T for S in syms)) / (1 + len(syms))
        w, V = np.linalg.eigh(Pbar)
        if w[-K.shape[1]] > 1.0 - 1e-3:   # (K is invariant up to the null space's accuracy)
            K = V[:, -K.shape[1]:]
            spaces = []
            for S in syms:
                M = K.T @ S @ K
                if np.max(np.abs(M - M.T), initial=0.0) > 10 * tol:
                    continue   # S acts on K as a rotation: it fixes no line there
                mw, mv = np.linalg.eigh(0.5 * (M + M.T))
                fixed = K @ mv[:, mw > 0.5]
                if 0 < fixed.shape[1] < K.shape[1]:
                    spaces.append(fixed)
            candidates = [F[:, 0] for F in spaces if F.shape[1] == 1]
            big = [F for F in spaces if F.shape[1] > 1]
            for i in range(len(big)):
                for j in range(i + 1, len(big)):
                    X = _intersection(big[i], big[j], tol)
                    if X.shape[1] == 1:
                        candidates.append(X[:, 0])
            for d in candidates:
                if _add_line(lines, d):
                    d0 = lines[-1]
                    for S in syms:
                        _add_line(lines, S @ d0)
    if not lines:
        for i in range(K.shape[1]):
            _add_line(lines, K[:, i])
        for i in range(K.shape[1]):
            for j in range(i + 1, K.shape[1]):
                for sign in (1.0, -1.0):
                    _add_line(lines, (K[:, i] + sign * K[:, j]) / np.sqrt(2.0))
    return lines
