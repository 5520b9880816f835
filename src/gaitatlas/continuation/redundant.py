"""Square systems with one redundant equation (e.g. conservative periodic orbits).

``G: R^m -> R^m`` whose Jacobian has rank m-1 on the solution set: one
combination of the equations, ``psi . G`` with ``psi`` the left null vector of
``G'``, vanishes automatically to first order.  For periodic orbits of a
conservative system written as ``G(x) = Phi(x) - x`` this is energy
conservation and ``psi`` is the energy gradient.  Newton cannot be applied to
the square singular system, so `RedundantSystem` reduces it to m-1 equations

    F(u) = P^T G(u),    P: m x (m-1) with orthonormal columns (method="project")

Method choice
-------------
``"project"`` (default) projects out the left-null direction: ``P`` spans
``psi0``'s orthogonal complement.  Every equation contributes, the scaling of
``G`` is preserved (``P`` is orthonormal) and ``P^T G'`` keeps the nonzero
singular values of ``G'`` up to the factor ``|psi . psi0|``.  ``"drop"``
deletes the equation ``i`` with the largest ``|psi_i|`` (``P`` = identity
without column i); it is cheaper to interpret (the remaining equations are
the user's) but worse conditioned when ``psi`` has several large entries.

``psi`` drifts along the branch.  After each accepted point the quality
(``|psi . psi0|`` for "project", ``|psi_i| / max|psi|`` for "drop") is
checked and ``P`` is re-chosen when it falls below ``rechoose_below``.  A
re-chosen ``P`` has the same zero set locally, and its orientation is chosen
so that the branch-point test function ``det([P^T G'; t^T])`` keeps its sign
(it equals ``det(P^T B) det([B^T G'; t^T])`` for an orthonormal basis ``B`` of
the range of ``G'``, so only the sign of ``det(P^T B)`` must be preserved).
Without that, a re-choice would be reported as a spurious branch point.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from .problem import FD_STEP, ContinuationProblem, fd_jacobian


def _complement(psi: np.ndarray) -> np.ndarray:
    """Orthonormal basis (m, m-1) of the orthogonal complement of ``psi``."""
    q, _ = np.linalg.qr(np.column_stack([psi, np.eye(psi.size)]))
    return q[:, 1:psi.size].copy()


def _polar(M: np.ndarray) -> np.ndarray:
    """The orthogonal factor of the polar decomposition of ``M``."""
    u, _, vt = np.linalg.svd(M)
    return u @ vt


class RedundantSystem(ContinuationProblem):
    """A `ContinuationProblem` from a square ``G`` with one redundant equation.

    Parameters
    ----------
    G:
        ``G(u) -> array (m,)``.
    u0:
        Initial guess, shape ``(m,)``.
    jacobian:
        Optional ``G'(u) -> (m, m)``; default central finite differences.
    left_null:
        Optional ``psi(u) -> (m,)``, the left null vector of ``G'(u)`` (e.g.
        the energy gradient).  Default: the left singular vector of the
        smallest singular value of ``G'(u)``.
    method:
        ``"project"`` (default) or ``"drop"``, see the module docstring.
    rechoose_below:
        Quality threshold in ``(0, 1)`` below which ``P`` is re-chosen.
    **kwargs:
        ``monitors``, ``test_functions``, ``point_check``, ``fd_step`` as for
        `ContinuationProblem` (they see the full point ``u``).

    Attributes
    ----------
    projection:
        The current ``P`` (m, m-1); ``F(u) = P.T @ G(u)``.
    dropped:
        For ``method="drop"`` the index of the dropped equation, else None.
    n_updates:
        How many times ``P`` was re-chosen.
    """

    def __init__(
        self,
        G: Callable[[np.ndarray], np.ndarray],
        u0,
        *,
        jacobian: Optional[Callable[[np.ndarray], np.ndarray]] = None,
        left_null: Optional[Callable[[np.ndarray], np.ndarray]] = None,
        method: str = "project",
        rechoose_below: float = 0.7,
        fd_step: float = FD_STEP,
        **kwargs,
    ):
        if method not in ("project", "drop"):
            raise ValueError(f"method must be 'project' or 'drop', got {method!r}")
        if not 0.0 < rechoose_below < 1.0:
            raise ValueError(f"rechoose_below must be in the open interval (0, 1), got {rechoose_below!r}")
        self.G = G
        self._G_jacobian = jacobian
        self._left_null = left_null
        self.method = method
        self.rechoose_below = float(rechoose_below)
        self._cache: tuple[bytes, np.ndarray] | None = None
        self.n_updates = 0
        super().__init__(
            lambda u: self.projection.T @ self.full_residual(u),
            u0,
            jacobian=lambda u: self.projection.T @ self.full_jacobian(u),
            fd_step=fd_step,
            **kwargs,
        )
        psi, _ = self._left_null_and_range(self.u0)
        self.projection, self.dropped = self._candidate(psi, None, None)
        self._normal = self._normal_of(psi)

    # -- the square system ------------------------------------------------
    def full_residual(self, u: np.ndarray) -> np.ndarray:
        """``G(u)``, shape ``(m,)``."""
        g = np.asarray(self.G(u), dtype=float).reshape(-1)
        if g.size != self.dim:
            raise ValueError(f"G must return m = {self.dim} values, got {g.size}")
        return g

    def full_jacobian(self, u: np.ndarray) -> np.ndarray:
        """``G'(u)``, shape ``(m, m)`` (cached for the last point)."""
        key = np.asarray(u, dtype=float).tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        if self._G_jacobian is None:
            JG = fd_jacobian(self.full_residual, u, self.fd_step)
        else:
            JG = np.asarray(self._G_jacobian(u), dtype=float)
            if JG.shape != (self.dim, self.dim):
                raise ValueError(f"jacobian must return shape {(self.dim, self.dim)}, got {JG.shape}")
        self._cache = (key, JG)
        return JG

    def _left_null_and_range(self, u):
        """Unit left null vector ``psi`` of ``G'(u)`` and an orthonormal basis of its range."""
        if self._left_null is not None:
            psi = np.asarray(self._left_null(u), dtype=float).reshape(-1)
            psi = psi / np.linalg.norm(psi)
            return psi, _complement(psi)
        U, _, _ = np.linalg.svd(self.full_jacobian(u))
        return U[:, -1].copy(), U[:, :-1].copy()

    # -- choice of the reduction ------------------------------------------
    def _normal_of(self, psi):
        if self.method == "project":
            return psi.copy()
        e = np.zeros(self.dim)
        e[self.dropped] = 1.0
        return e

    def _candidate(self, psi, P_old, B):
        if self.method == "drop":
            i = int(np.argmax(np.abs(psi)))
            P = np.delete(np.eye(self.dim), i, axis=1)
        else:
            i = None
            P = _complement(psi) if P_old is None else B @ _polar(B.T @ P_old)
        if P_old is not None and np.sign(np.linalg.det(P.T @ B)) != np.sign(np.linalg.det(P_old.T @ B)):
            P[:, 0] = -P[:, 0]
        return P, i

    def quality(self, psi: np.ndarray) -> float:
        """How well the current reduction suits the left null vector ``psi`` (1 = ideal)."""
        if self.method == "project":
            return abs(float(psi @ self._normal))
        return abs(float(psi[self.dropped])) / float(np.max(np.abs(psi)))

    def update(self, u: np.ndarray, t: np.ndarray) -> bool:
        """Re-choose ``P`` at the accepted point ``u`` if its quality is too low."""
        psi, B = self._left_null_and_range(u)
        if self.quality(psi) >= self.rechoose_below:
            return False
        self.projection, self.dropped = self._candidate(psi, self.projection, B)
        self._normal = self._normal_of(psi)
        self.n_updates += 1
        return True
