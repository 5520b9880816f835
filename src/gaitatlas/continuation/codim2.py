"""Two-parameter continuation of codimension-one points (docs/models.md M11).

A :class:`ParameterFamily` is a family of solution curves ``F(u; p) = 0``,
``F: R^n x R -> R^(n-1)``: at each value of the parameter ``p`` the points ``u``
form a curve along which a monitor ``E(u; p)`` (the *energy*) varies. Along
such a curve three kinds of codimension-one points occur:

* ``fold`` -- a turning point in E: the square matrix ``[F_u; grad_u E^T]`` is
  singular (the curve's tangent has dE = 0);
* ``branch_point`` -- ``F_u`` loses rank (n - 2): the bordered matrix
  ``[F_u; c^T]`` is singular for every border ``c`` (for a Poincaré map: a
  second Floquet multiplier +1); generic only with a symmetry (the
  symmetry-breaking pitchforks of the in-place gaits);
* ``period_doubling`` -- the family's map Jacobian ``M`` has a multiplier -1:
  ``M + I`` is singular.

Each is continued in ``(u, p)`` with a *minimally augmented* system: the
family's equations plus one scalar test function ``g(u, p)`` from the bordered
solve

    [[A, b], [d^T, 0]] [v; g] = [0; 1],

with ``A`` the matrix that is singular at the point and the borders ``b``,
``d`` its left and right singular vectors of the smallest singular value at the
last accepted point (re-chosen after each one; ``g = 0`` exactly where ``A`` is
singular, whatever the borders). For a branch point the family's equations are
singular on the curve (two solution surfaces cross there), so its system is

    F(u; p) + beta psi = 0,  g(u, p) = 0,  v . (u - u_ref) = 0

with the extra unknown ``beta``: ``psi`` is the left null vector of ``F_u``,
``v`` the null direction that leaves the parent curve (the bifurcating one),
``u_ref`` the last accepted point. The pin keeps the point on the parent
(symmetric) surface; ``beta`` is 0 exactly on it and measures how far the
problem is from having a branch point (an imperfection). A branch-point curve
ends where ``|beta|`` exceeds ``beta_tol``.

The curve of the augmented system is traced by the ordinary
``continuation(problem, Palc(), ContinuationOptions(...))`` in both directions
from the start; along it the codimension-two points are detected:

* the curve's turning point in ``p``: on a fold curve a **cusp** (a pair of
  folds is born or dies at that ``p``), on a branch-point curve
  ``branch_points_merge``, on a period-doubling curve
  ``period_doublings_merge``;
* two codimension-one conditions at once: ``fold_branch_point``,
  ``fold_period_doubling``, ``branch_point_period_doubling`` (sign changes of
  the other conditions' test functions along the curve);
* ``limit``: the curve leaves the parameter (or energy) range given.

Each is returned as a record ``{params, kind, energy, state, curve}`` (the
format of ``critical.json``, :func:`write_critical`).

Problem, algorithm and options are kept apart as in the one-parameter layer::

    fam = ParameterFamily(lambda u, a: [u[0] ** 3 - a * u[0] + u[1]], energy=lambda u, a: u[1], param="a")
    curve = follow_codim2(fam, "fold", u0, 1.0, options=ContinuationOptions(limits={"a": (-1, 2)}))
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Optional, Sequence

import numpy as np

from gaitatlas.jsonsafe import json_safe

from .branch import Branch, SpecialPoint, StopReason
from .corrector import bordered_determinant, null_space, unit_tangent
from .driver import continuation
from .options import ContinuationOptions
from .palc import Palc
from .problem import FD_STEP, ContinuationError, ContinuationProblem, EvaluationFailure, TestFunction, fd_jacobian

#: the codimension-one kinds that can be continued
KINDS = ("fold", "branch_point", "period_doubling")

#: kind of the codimension-two point at a turning point in p of a curve of each kind
TURNING_KIND = {"fold": "cusp", "branch_point": "branch_points_merge", "period_doubling": "period_doublings_merge"}

#: kind of the codimension-two point where a curve of kind a meets condition b
MEETING_KIND = {
    frozenset(("fold", "branch_point")): "fold_branch_point",
    frozenset(("fold", "period_doubling")): "fold_period_doubling",
    frozenset(("branch_point", "period_doubling")): "branch_point_period_doubling",
}

#: relative central-difference step of the test function's gradient (g is built
#: from F_u, so its differences are second differences of F)
G_STEP = 1e-5


# -----------------------------------------------------------------------------
# the problem: a family of curves
# -----------------------------------------------------------------------------
class ParameterFamily:
    """Solution curves ``F(u; p) = 0`` (``F: R^n x R -> R^(n-1)``) with an energy.

    Parameters
    ----------
    F:
        ``F(u, p) -> (n-1,)``; may raise `EvaluationFailure` where undefined.
    energy:
        ``E(u, p) -> float``, the monitor whose turning points are folds.
    jacobian:
        Optional ``(u, p) -> (F_u (n-1, n), F_p (n-1,))``; default central
        differences (relative step ``fd_step``).
    state_jacobian:
        Optional ``(u, p) -> F_u`` alone (where ``F_p`` costs extra
        evaluations, e.g. a map at p +- h): the test functions and their
        gradients need only ``F_u``. Default ``jacobian(u, p)[0]``.
    energy_gradient:
        Optional ``(u, p) -> grad_u E (n,)``; default central differences.
    map_jacobian:
        Optional ``(u, p) -> M (k, k)``: the Jacobian of the map whose fixed
        points the family is (needed for period doublings, ``M + I``
        singular).
    state:
        Optional ``(u, p) -> dict`` naming the point in records (default
        ``{"u[i]": u_i}``).
    params_of:
        Optional ``p -> dict`` of the model parameters in records (default
        ``{param: p}``; e.g. ``{"J": 1 / p}`` for a continuation in 1/J).
    point_check:
        Optional ``(u, p) -> None | str``; a string ends the curve there.
    update:
        Optional ``(u, p) -> bool`` called at every accepted point; return
        True if ``F`` was re-defined there (with the same zero set, e.g. a
        re-chosen projection).
    param:
        The parameter's name (monitor and limit key of the curves).
    fd_step, g_step:
        Relative central-difference steps of the default Jacobians and of the
        test function's gradient.
    """

    def __init__(
        self,
        F: Callable,
        *,
        energy: Callable,
        jacobian: Optional[Callable] = None,
        state_jacobian: Optional[Callable] = None,
        energy_gradient: Optional[Callable] = None,
        map_jacobian: Optional[Callable] = None,
        state: Optional[Callable] = None,
        params_of: Optional[Callable] = None,
        point_check: Optional[Callable] = None,
        update: Optional[Callable] = None,
        param: str = "p",
        fd_step: float = FD_STEP,
        g_step: float = G_STEP,
    ):
        if not (isinstance(param, str) and param and param not in ("energy", "beta")):
            raise ValueError(f"param must be a non-empty name other than 'energy' and 'beta', got {param!r}")
        for name, step in (("fd_step", fd_step), ("g_step", g_step)):
            if not (np.isfinite(step) and 0.0 < step < 1.0):
                raise ValueError(f"{name} must be in (0, 1), got {step!r}")
        self._F = F
        self._energy = energy
        self._jacobian = jacobian
        self._state_jacobian = state_jacobian
        self._energy_gradient = energy_gradient
        self._map_jacobian = map_jacobian
        self._state = state
        self._params_of = params_of
        self._point_check = point_check
        self._update = update
        self.param = param
        self.fd_step = float(fd_step)
        self.g_step = float(g_step)

    # -- evaluation ---------------------------------------------------------
    def residual(self, u, p) -> np.ndarray:
        return np.asarray(self._F(np.asarray(u, float), float(p)), dtype=float).reshape(-1)

    def jacobians(self, u, p) -> tuple[np.ndarray, np.ndarray]:
        """``(F_u, F_p)`` at ``(u, p)``."""
        u = np.asarray(u, float)
        if self._jacobian is not None:
            Fu, Fp = self._jacobian(u, float(p))
            return np.asarray(Fu, float), np.asarray(Fp, float).reshape(-1)
        Fu = fd_jacobian(lambda x: self.residual(x, p), u, self.fd_step)
        h = self.fd_step * max(1.0, abs(float(p)))
        Fp = (self.residual(u, p + h) - self.residual(u, p - h)) / (2 * h)
        return Fu, Fp

    def state_jacobian(self, u, p) -> np.ndarray:
        """``F_u`` at ``(u, p)`` (without ``F_p``)."""
        if self._state_jacobian is not None:
            return np.asarray(self._state_jacobian(np.asarray(u, float), float(p)), float)
        return self.jacobians(u, p)[0]

    def energy(self, u, p) -> float:
        return float(self._energy(np.asarray(u, float), float(p)))

    def energy_gradient(self, u, p) -> np.ndarray:
        u = np.asarray(u, float)
        if self._energy_gradient is not None:
            return np.asarray(self._energy_gradient(u, float(p)), float).reshape(-1)
        g = np.zeros(u.size)
        for j in range(u.size):
            h = self.fd_step * max(1.0, abs(u[j]))
            up, um = u.copy(), u.copy()
            up[j] += h
            um[j] -= h
            g[j] = (self.energy(up, p) - self.energy(um, p)) / (up[j] - um[j])
        return g

    @property
    def has_map(self) -> bool:
        return self._map_jacobian is not None

    def map_jacobian(self, u, p) -> np.ndarray:
        if self._map_jacobian is None:
            raise ValueError("this family has no map_jacobian: period doublings need one")
        return np.asarray(self._map_jacobian(np.asarray(u, float), float(p)), float)

    def state(self, u, p) -> dict:
        if self._state is not None:
            return {str(k): float(v) for k, v in dict(self._state(np.asarray(u, float), float(p))).items()}
        return {f"u[{i}]": float(x) for i, x in enumerate(np.asarray(u, float))}

    def params_of(self, p) -> dict:
        if self._params_of is not None:
            return {str(k): float(v) for k, v in dict(self._params_of(float(p))).items()}
        return {self.param: float(p)}

    def check(self, u, p) -> Optional[str]:
        if self._point_check is None:
            return None
        r = self._point_check(np.asarray(u, float), float(p))
        return None if r is None else str(r)

    def update(self, u, p) -> bool:
        return bool(self._update(np.asarray(u, float), float(p))) if self._update is not None else False

    # -- the one-parameter problem at fixed p --------------------------------
    def problem(self, p, u0) -> ContinuationProblem:
        """The one-parameter `ContinuationProblem` at fixed ``p`` from ``u0``:
        monitor ``energy`` (its folds), test function ``period_doubling``
        (``det(M + I)``) if the family has a map."""
        p = float(p)
        tests = {}
        if self.has_map:
            tests["period_doubling"] = TestFunction(
                lambda u: _det_plus(self.map_jacobian(u, p)), kind="period_doubling")
        return ContinuationProblem(
            lambda u: self.residual(u, p), u0,
            jacobian=lambda u: self.jacobians(u, p)[0],
            monitors={"energy": lambda u: self.energy(u, p)},
            test_functions=tests,
            point_check=lambda u: self.check(u, p),
            fd_step=self.fd_step,
        )


def _det_plus(M: np.ndarray) -> float:
    """det(M + I), the period-doubling test (sign change where a multiplier crosses -1)."""
    return float(np.linalg.det(M + np.eye(M.shape[0])))


def _det_plus_normalised(M: np.ndarray) -> float:
    """det(M + I) divided by the product of its row norms (Hadamard: in [-1, 1])."""
    A = M + np.eye(M.shape[0])
    norms = np.linalg.norm(A, axis=1)
    if np.any(norms == 0.0):
        return 0.0
    sign, logdet = np.linalg.slogdet(A)
    return 0.0 if sign == 0.0 else float(sign * np.exp(logdet - np.sum(np.log(norms))))


#: a meeting test whose largest |value| along a whole curve is below this is
#: identically zero there (the two conditions hold all along, e.g. a branch
#: point that is a period doubling too at every p): its sign changes are noise
#: and are not reported
IDENTICALLY_ZERO = 1e-9


def _smallest_singular(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    U, _, Vt = np.linalg.svd(A)
    return U[:, -1].copy(), Vt[-1].copy()


def bordered_test(A: np.ndarray, b: np.ndarray, d: np.ndarray) -> float:
    """``g`` of ``[[A, b], [d^T, 0]] [v; g] = [0; 1]``: zero exactly where the
    square ``A`` is singular (for borders with ``b`` not in the range of
    ``A`` and ``d`` not orthogonal to its null vector); near a singular ``A``
    with ``b``, ``d`` its singular vectors, ``g`` is about ``-sigma_min``."""
    k = A.shape[0]
    M = np.zeros((k + 1, k + 1))
    M[:k, :k] = A
    M[:k, k] = b
    M[k, :k] = d
    rhs = np.zeros(k + 1)
    rhs[k] = 1.0
    try:
        x = np.linalg.solve(M, rhs)
    except np.linalg.LinAlgError as exc:
        raise EvaluationFailure("singular bordered matrix of the test function") from exc
    return float(x[k])


# -----------------------------------------------------------------------------
# the augmented system
# -----------------------------------------------------------------------------
class Codim2Problem(ContinuationProblem):
    """The minimally augmented system of one codimension-one point of a
    `ParameterFamily`, as a `ContinuationProblem` in ``U = (u, [beta], p)``.

    ``kind`` is one of `KINDS`; ``u0``, ``p0`` a point near one of that kind
    (e.g. a special point of a one-parameter branch at ``p0``), ``tangent`` the
    one-parameter curve's tangent there and, for a branch point,
    ``null_space`` the 2-D null space of ``F_u`` (both as in
    `SpecialPoint`; estimated from ``F_u`` if not given).

    Monitors: ``energy`` and the parameter (component index). Test functions:
    the other codimension-one conditions (``fold``, ``branch_point``,
    ``period_doubling`` where the family has a map), with kinds of
    `MEETING_KIND`.

    ``gradient``: how the row of the test function ``g`` in the Jacobian is
    computed. ``"directional"`` (default): ``g_x = -w^T A_x v`` with ``v``,
    ``w`` the right and left solutions of the bordered system; the square
    matrix ``A`` is the Jacobian of a map of ``u`` (``[F; E]``, ``[F; c.u]``,
    ``P + u``), so ``w^T (dA/du_j) v = (w^T dA/dv)_j`` (symmetric second
    derivatives) and the whole u-row is one central difference of ``A``
    along ``v``; with one in p, four evaluations of ``A`` instead of
    ``2 (n + 1)`` (step ``family.g_step``). A period doubling whose map's
    state is only part of u (``map_jacobian`` smaller than n x n) keeps the
    coordinate differences. ``"coordinates"``: central differences of
    ``g`` in each coordinate of ``u`` and in ``p``.
    """

    GRADIENTS = ("directional", "coordinates")

    def __init__(self, family: ParameterFamily, kind: str, u0, p0: float, *, tangent=None,
                 null_space=None, beta_tol: float = 1e-6, gradient: str = "directional"):
        if kind not in KINDS:
            raise ValueError(f"kind {kind!r} must be one of {', '.join(KINDS)}")
        if gradient not in self.GRADIENTS:
            raise ValueError(f"gradient {gradient!r} must be one of {', '.join(self.GRADIENTS)}")
        self.gradient = gradient
        if kind == "period_doubling" and not family.has_map:
            raise ValueError("a period doubling needs a family with map_jacobian")
        self.family = family
        self.kind = kind
        self.beta_tol = float(beta_tol)
        u0 = np.asarray(u0, float).reshape(-1)
        self.n = n = u0.size
        self.has_beta = kind == "branch_point"
        self.ip = n + (1 if self.has_beta else 0)     # index of p in U
        U0 = np.concatenate([u0, [0.0] if self.has_beta else [], [float(p0)]])

        Fu = family.state_jacobian(u0, p0)
        if Fu.shape != (n - 1, n):
            raise ValueError(f"F_u must have shape {(n - 1, n)}, got {Fu.shape}")
        # the one-parameter tangent (reference orientation) and, for a branch
        # point, the bifurcating null direction, the left null vector and the pin
        if kind == "branch_point":
            N = null_space if null_space is not None else _null_basis(Fu, 2)
            N = np.asarray(N, float)
            c = N @ (N.T @ (tangent if tangent is not None else N[:, 0]))
            self.c = c / np.linalg.norm(c)
            v = N[:, 0] - (N[:, 0] @ self.c) * self.c
            if np.linalg.norm(v) < 1e-8:
                v = N[:, 1] - (N[:, 1] @ self.c) * self.c
            self.v = v / np.linalg.norm(v)
            self.psi = _smallest_singular(Fu)[0]
            self.u_ref = u0.copy()
        else:
            t = unit_tangent(Fu, orient=tangent) if tangent is not None else unit_tangent(Fu)
            self.c = t
        self._set_borders(u0, float(p0), Fu)

        tests: dict[str, TestFunction] = {}
        for other in KINDS:
            if other == kind or (other == "period_doubling" and not family.has_map):
                continue
            tests[f"meets {other}"] = TestFunction(self._meeting_test(other),
                                                   kind=MEETING_KIND[frozenset((kind, other))])
        super().__init__(
            self._residual, U0, jacobian=self._jac,
            monitors={"energy": lambda U: family.energy(U[:n], U[self.ip]), family.param: self.ip},
            test_functions=tests, point_check=self._check, fd_step=family.fd_step,
        )

    # -- pieces ---------------------------------------------------------------
    def split(self, U):
        U = np.asarray(U, float)
        return U[:self.n], (float(U[self.n]) if self.has_beta else 0.0), float(U[self.ip])

    def matrix(self, u, p, Fu=None) -> np.ndarray:
        """The square matrix that is singular at a point of this kind."""
        if self.kind == "period_doubling":
            M = self.family.map_jacobian(u, p)
            return M + np.eye(M.shape[0])
        if Fu is None:
            Fu = self.family.state_jacobian(u, p)
        row = self.family.energy_gradient(u, p) if self.kind == "fold" else self.c
        return np.vstack([Fu, row[None, :]])

    def _set_borders(self, u, p, Fu=None):
        A = self.matrix(u, p, Fu)
        self.b, self.d = _smallest_singular(A)

    def g(self, u, p, Fu=None) -> float:
        """The test function of this kind (zero on the curve)."""
        return bordered_test(self.matrix(u, p, Fu), self.b, self.d)

    def one_parameter_tangent(self, u, p, Fu=None) -> np.ndarray:
        """The unit tangent of the one-parameter curve at fixed p through u,
        oriented like the reference; on a branch-point curve the parent
        curve's direction within the 2-D null space."""
        if Fu is None:
            Fu = self.family.state_jacobian(u, p)
        if self.kind == "branch_point":
            N = _null_basis(Fu, 2)
            t = N @ (N.T @ self.c)
            nt = np.linalg.norm(t)
            return t / nt if nt > 0 else self.c
        return unit_tangent(Fu, orient=self.c)

    def _meeting_test(self, other: str):
        fam = self.family

        def test(U):
            u, _, p = self.split(U)
            try:
                if other == "period_doubling":
                    return _det_plus_normalised(fam.map_jacobian(u, p))
                Fu = fam.state_jacobian(u, p)
                t = self.one_parameter_tangent(u, p, Fu)
                if other == "fold":
                    gE = fam.energy_gradient(u, p)
                    return float(gE @ t) / max(float(np.linalg.norm(gE)), 1e-300)
                return bordered_determinant(Fu, t)
            except EvaluationFailure:
                return float("nan")

        return test

    # -- the system -------------------------------------------------------------
    def _residual(self, U) -> np.ndarray:
        u, beta, p = self.split(U)
        F = self.family.residual(u, p)
        if self.has_beta:
            F = F + beta * self.psi
        rows = [F, [self.g(u, p)]]
        if self.has_beta:
            rows.append([float(self.v @ (u - self.u_ref))])
        return np.concatenate(rows)

    def _jac(self, U) -> np.ndarray:
        u, beta, p = self.split(U)
        fam = self.family
        Fu, Fp = fam.jacobians(u, p)
        m = U.size
        rows = np.zeros((m - 1, m))
        rows[:self.n - 1, :self.n] = Fu
        rows[:self.n - 1, self.ip] = Fp
        if self.has_beta:
            rows[:self.n - 1, self.n] = self.psi
        r = self.n - 1
        if self.gradient == "directional":
            grad = self._g_gradient(u, p, Fu)
            if grad is not None:
                rows[r, :self.n], rows[r, self.ip] = grad
                if self.has_beta:
                    rows[r + 1, :self.n] = self.v
                return rows
        # the test function's gradient: central differences of g in u and p
        for j in list(range(self.n)) + [self.ip]:
            x = u if j < self.n else np.array([p])
            k = j if j < self.n else 0
            h = fam.g_step * max(1.0, abs(float(x[k])))
            vals = []
            for s in (1.0, -1.0):
                if j < self.n:
                    uu = u.copy()
                    uu[k] += s * h
                    vals.append(self.g(uu, p))
                else:
                    vals.append(self.g(u, p + s * h))
            rows[r, j] = (vals[0] - vals[1]) / (2 * h)
        if self.has_beta:
            rows[r + 1, :self.n] = self.v
        return rows

    def _g_gradient(self, u, p, Fu=None) -> Optional[tuple[np.ndarray, float]]:
        """(g_u, g_p) by the bordered system's left and right solutions
        (``gradient="directional"``): ``g_x = -w^T A_x v``, the u-row from
        one central difference of ``A`` along ``v``, the p-entry from one in
        p (relative step ``family.g_step``). None where ``A`` is not a
        Jacobian in all of u (a period doubling of a map whose state is
        only part of u: ``M`` smaller than n x n)."""
        A = self.matrix(u, p, Fu)
        k = A.shape[0]
        if k != self.n:
            return None
        M = np.zeros((k + 1, k + 1))
        M[:k, :k] = A
        M[:k, k] = self.b
        M[k, :k] = self.d
        rhs = np.zeros(k + 1)
        rhs[k] = 1.0
        try:
            v = np.linalg.solve(M, rhs)[:k]
            w = np.linalg.solve(M.T, rhs)[:k]
        except np.linalg.LinAlgError as exc:
            raise EvaluationFailure("singular bordered matrix of the test function") from exc
        step = self.family.g_step
        nv = float(np.linalg.norm(v))
        gu = np.zeros(self.n)
        if nv > 0.0:
            h = step * max(1.0, float(np.linalg.norm(u)))
            e = v / nv
            dA = (self.matrix(u + h * e, p) - self.matrix(u - h * e, p)) / (2.0 * h)
            gu = -(w @ dA) * nv
        hp = step * max(1.0, abs(float(p)))
        dAp = (self.matrix(u, p + hp) - self.matrix(u, p - hp)) / (2.0 * hp)
        gp = -float(w @ (dAp @ v))
        return gu, gp

    def _check(self, U) -> Optional[str]:
        u, beta, p = self.split(U)
        if self.has_beta and abs(beta) > self.beta_tol:
            return (f"no longer a branch point: |beta| = {abs(beta):.2e} > {self.beta_tol:g} "
                    "(the family's equations have no solution on the parent curve with F_u of rank n-2 here)")
        return self.family.check(u, p)

    def update(self, U, t) -> bool:
        """At an accepted point: re-choose borders (and for a branch point the
        parent direction, the pin, the left null vector); the family's own hook."""
        u, beta, p = self.split(U)
        changed = self.family.update(u, p)
        Fu = self.family.state_jacobian(u, p)
        if self.kind == "branch_point":
            N = _null_basis(Fu, 2)
            c = N @ (N.T @ self.c)
            self.c = c / np.linalg.norm(c)
            v = N @ (N.T @ self.v)
            v = v - (v @ self.c) * self.c
            self.v = v / np.linalg.norm(v)
            psi = _smallest_singular(Fu)[0]
            self.psi = psi if psi @ self.psi >= 0 else -psi
            self.u_ref = u.copy()
        else:
            self.c = unit_tangent(Fu, orient=self.c)
        self._set_borders(u, p, Fu)
        return True  # the borders changed (and maybe the family: changed)


def _null_basis(A: np.ndarray, k: int) -> np.ndarray:
    return null_space(A, k)


# -----------------------------------------------------------------------------
# following a curve and its records
# -----------------------------------------------------------------------------
@dataclass
class Codim2Curve:
    """A traced curve of codimension-one points.

    ``points`` (N, n) the states u, ``params`` (N,) the parameter, ``energy``
    (N,), ``beta`` (N,) (zeros except for branch points), in order along the
    curve (the backward half reversed, then the forward half); ``records``
    the codimension-two points found on it (`critical records`, ordered
    along the curve), ``stop`` the stop messages of the (backward, forward)
    halves, ``branches`` the two `Branch` objects of ``U``.
    """

    kind: str
    param: str
    points: np.ndarray
    params: np.ndarray
    energy: np.ndarray
    beta: np.ndarray
    records: list[dict]
    stop: tuple[str, ...]
    branches: tuple[Branch, ...] = field(repr=False, default=())
    #: set by callers that know it, e.g. (kind, energy) of the one-parameter point it started from
    start: tuple = ()


def _record(problem: Codim2Problem, U, kind: str, refined: bool = True, **extra) -> dict:
    u, beta, p = problem.split(U)
    fam = problem.family
    rec = {
        "params": fam.params_of(p),
        "kind": kind,
        "energy": fam.energy(u, p),
        "state": fam.state(u, p),
        "curve": problem.kind,
        "refined": bool(refined),
    }
    rec.update(extra)
    return rec


def _relocate(problem: Codim2Problem, branch: Branch, sp: SpecialPoint, algorithm, options) -> SpecialPoint:
    """A special point whose location failed (a secant estimate), located
    again by a short run with steps an eighth of the one that bracketed it,
    from the point before it; ``sp`` itself if that does not refine it."""
    from dataclasses import replace

    i = sp.index
    if not 0 <= i < len(branch) - 1:
        return sp
    step = float(branch.steps[i + 1]) if branch.steps[i + 1] > 0 else abs(options.ds)
    h = max(options.ds_min, step / 8.0)
    local = replace(options, ds=h, ds_max=max(h, step / 4.0), ds_min=min(options.ds_min, h), max_points=24,
                    detect_loop=False)
    try:
        problem.update(branch.points[i], branch.tangents[i])
        again = continuation(problem, algorithm, local, start=(branch.points[i], branch.tangents[i]))
    except (ContinuationError, EvaluationFailure, np.linalg.LinAlgError, ValueError):
        return sp
    for other in again.special_points:
        if other.name == sp.name and other.refined:
            return replace(other, index=i, s=float(branch.arclength[i]) + other.s)
    return sp


def _records_of(problem: Codim2Problem, branch: Branch, algorithm=None, options=None) -> list[dict]:
    out = []
    for sp in branch.special_points:
        if not sp.refined and algorithm is not None and sp.kind != "fold":
            sp = _relocate(problem, branch, sp, algorithm, options)
        if sp.kind == "fold":
            if sp.name != problem.family.param:
                continue
            kind = TURNING_KIND[problem.kind]
        else:
            kind = sp.kind
            values = branch.test_values.get(sp.name)
            if values is not None and not np.nanmax(np.abs(values), initial=0.0) > IDENTICALLY_ZERO:
                continue
        out.append(_record(problem, sp.u, kind, sp.refined, s=float(sp.s)))
    if branch.stop_reason == StopReason.LIMIT:
        out.append(_record(problem, branch.points[-1], "limit", True, s=float(branch.arclength[-1]),
                           reason=branch.reason))
    return out


def _correct_at_fixed_param(problem: Codim2Problem, options: ContinuationOptions) -> None:
    """Newton on the augmented system with p held at its start value (the
    start of a curve is often a codimension-one point of a nearby problem,
    e.g. J = inf's state at a large finite J); on success the problem starts
    from there (borders re-chosen), otherwise it is left as it was."""
    from .corrector import NewtonFailure, newton_correct

    e = np.zeros(problem.dim)
    e[problem.ip] = 1.0
    try:
        U, _ = newton_correct(problem, problem.u0, e, problem.u0, 0.0, options.newton_tol,
                              max(options.newton_max_iter, 20))
    except (NewtonFailure, EvaluationFailure, np.linalg.LinAlgError):
        return
    problem.u0 = U
    problem.update(U, None)


def follow_codim2(
    family: ParameterFamily,
    kind: str,
    u0,
    p0: float,
    algorithm: Optional[Palc] = None,
    options: Optional[ContinuationOptions] = None,
    *,
    tangent=None,
    null_space=None,
    both_directions: bool = True,
    beta_tol: float = 1e-6,
    gradient: str = "directional",
) -> Codim2Curve:
    """Follow the codimension-one point of ``kind`` at ``(u0, p0)`` in
    (energy, p): the augmented `Codim2Problem` traced by
    ``continuation(problem, algorithm, options)`` (default ``Palc()`` and
    ``ContinuationOptions(detect_folds=(param,), detect_branch_points=False)``;
    ``options.limits`` may bound ``family.param`` and ``"energy"``), in both
    directions unless ``both_directions`` is False (then in the direction of
    ``options.ds``, which by default increases p).

    The start is first corrected at fixed ``p0`` (Newton on the augmented
    system; the start may be a point of a nearby problem, such as the state
    at J = inf used at a large finite J), then the curve is traced. Folds of the options other than the parameter's are ignored in the
    records (a curve turning in energy is no codimension-two point).
    ``gradient``: the test function's row in the augmented Jacobian
    (`Codim2Problem`: ``"directional"`` or ``"coordinates"``).
    Raises `ContinuationError` if the start cannot be corrected.
    """
    algorithm = Palc() if algorithm is None else algorithm
    if options is None:
        options = ContinuationOptions(detect_folds=(family.param,), detect_branch_points=False)
    halves = []
    directions = (-1.0, 1.0) if both_directions else (1.0,)
    for sign in directions:
        problem = Codim2Problem(family, kind, u0, p0, tangent=tangent, null_space=null_space, beta_tol=beta_tol,
                                gradient=gradient)
        _correct_at_fixed_param(problem, options)
        opts = options if sign > 0 else replace(options, ds=-options.ds)
        branch = continuation(problem, algorithm, opts)
        halves.append((problem, branch))
    pts, recs, stops = [], [], []
    for i, (problem, branch) in enumerate(halves):
        P = branch.points
        r = _records_of(problem, branch, algorithm, options)
        if i == 0 and len(halves) == 2:
            P = P[::-1]
            r = r[::-1]
        elif i == 1 and len(halves) == 2:
            P = P[1:]
        pts.append(P)
        recs.extend(r)
        stops.append(branch.reason)
    U = np.vstack(pts)
    problem = halves[0][0]
    n = problem.n
    return Codim2Curve(
        kind=kind,
        param=family.param,
        points=U[:, :n].copy(),
        params=U[:, problem.ip].copy(),
        energy=np.array([family.energy(x[:n], x[problem.ip]) for x in U]),
        beta=U[:, n].copy() if problem.has_beta else np.zeros(len(U)),
        records=recs,
        stop=tuple(stops),
        branches=tuple(b for _, b in halves),
    )


def follow_special_point(family: ParameterFamily, sp: SpecialPoint, p0: float, algorithm=None, options=None,
                         **kwargs) -> Codim2Curve:
    """`follow_codim2` from a `SpecialPoint` of a one-parameter branch at ``p0``
    (kind ``fold`` of the monitor ``energy``, ``branch_point`` or
    ``period_doubling``), with its tangent and null space."""
    kind = sp.kind
    if kind == "fold" and sp.name != "energy":
        raise ValueError(f"a fold in {sp.name!r} is not a fold in energy")
    if kind not in KINDS:
        raise ValueError(f"special point kind {kind!r} cannot be continued (kinds: {', '.join(KINDS)})")
    return follow_codim2(family, kind, sp.u, p0, algorithm, options, tangent=sp.tangent,
                         null_space=sp.null_space, **kwargs)


def merge_records(records: Sequence[Mapping], tol: float = 1e-6, loose: float = 1e-2) -> list[dict]:
    """One record per codimension-two point: the same point is met by every
    curve through it (a branch point crossing a period doubling is found on
    both curves). Records of one kind whose parameters agree to ``tol``
    (relative to max(1, |p|)) and energies to ``tol`` are one point (the
    first refined one is kept); an unrefined record (a secant estimate) within
    ``loose`` of a refined one of its kind is dropped. ``limit`` records are
    kept as they are (each is the end of its own curve). Order: by kind, then
    parameters, then energy."""
    def close(a, b, t):
        if a["kind"] != b["kind"] or set(a["params"]) != set(b["params"]):
            return False
        for k, v in a["params"].items():
            w = b["params"][k]
            if not abs(v - w) <= t * max(1.0, abs(v)):
                return False
        return abs(a["energy"] - b["energy"]) <= t * max(1.0, abs(a["energy"]))

    recs = sorted((dict(r) for r in records), key=lambda r: not r.get("refined", True))
    out: list[dict] = []
    for r in recs:
        if r["kind"] == "limit":
            out.append(r)
            continue
        if any(close(r, o, tol) for o in out):
            continue
        if not r.get("refined", True) and any(o.get("refined", True) and close(r, o, loose) for o in out):
            continue
        out.append(r)
    return sorted(out, key=lambda r: (r["kind"], tuple(sorted(r["params"].items())), r["energy"]))


# -----------------------------------------------------------------------------
# critical.json
# -----------------------------------------------------------------------------
REQUIRED_KEYS = ("params", "kind", "energy", "state")


def write_critical(path, records: Sequence[Mapping]) -> Path:
    """Write ``records`` (each with ``params``, ``kind``, ``energy``, ``state``)
    as the JSON list ``critical.json`` at ``path``, atomically: a temporary
    file in the same directory, then a rename (a reader sees the old file or
    the new one, never a part). Infinite values are written as the strings
    ``"inf"`` / ``"-inf"`` (JSON has no infinity), NaN as null. Returns the path."""
    path = Path(path)
    out = []
    for i, rec in enumerate(records):
        missing = [k for k in REQUIRED_KEYS if k not in rec]
        if missing:
            raise ValueError(f"record {i} lacks {', '.join(missing)} (each needs {', '.join(REQUIRED_KEYS)})")
        out.append(json_safe(dict(rec)))
    text = json.dumps(out, indent=1, sort_keys=True) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=str(path.parent))
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def read_critical(path) -> list[dict]:
    """The records of a ``critical.json`` (``"inf"`` strings in ``params`` read back as float inf)."""
    recs = json.loads(Path(path).read_text())
    for rec in recs:
        rec["params"] = {k: (float(v) if isinstance(v, str) else v) for k, v in rec["params"].items()}
    return recs


__all__ = [
    "Codim2Curve", "Codim2Problem", "G_STEP", "KINDS", "MEETING_KIND", "ParameterFamily", "TURNING_KIND",
    "bordered_test", "follow_codim2", "follow_special_point", "merge_records", "read_critical", "write_critical",
]
