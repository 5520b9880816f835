"""Continuation problems: an under-determined system F: R^m -> R^(m-1).

The solution set of ``F(u) = 0`` is (generically) a curve in R^m.  The
continuation layer never interprets the components of ``u``; a caller who
continues periodic gaits packs initial state, period and parameters into ``u``
and writes ``F`` as "periodicity residual + phase condition + ...".

Besides ``F`` a problem carries the per-point quantities the continuation
reports and reacts to:

* monitors -- named scalar functions of the point (energy, speed, or a
  component of ``u``).  They are recorded along the branch, used for fold
  detection (sign change of d(monitor)/ds) and for ``limits``;
* test functions -- named scalar functions whose sign change marks a special
  point of a user-defined ``kind`` (e.g. a Floquet multiplier + 1 for
  "period_doubling");
* ``point_check(u)`` -- returns ``None`` for a valid point or a string that ends
  the branch with that reason (e.g. "leg fully compressed").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Optional, Union

import numpy as np

Vector = np.ndarray
MonitorSpec = Union[Callable[[Vector], float], int]

#: Default relative step of the central finite differences, eps**(1/3) ~ 6.1e-6.
#: It balances the O(h^2) truncation error against the O(eps/h) round-off error
#: of a central difference, giving Jacobian entries accurate to ~eps**(2/3) ~ 4e-11
#: relative to the scale of F.  The actual step for component j is
#: ``fd_step * max(1, |u_j|)``.
FD_STEP = float(np.finfo(float).eps ** (1.0 / 3.0))


class ContinuationStop(Exception):
    """Raised by ``F`` (or a monitor) to end the branch cleanly.

    The branch keeps every point accepted so far and records ``reason`` as its
    stop message.  Use it for conditions that make *continuing* meaningless,
    e.g. "footfall sequence broken".  For a point where ``F`` merely cannot be
    evaluated (a trial point of a too-large step) raise `EvaluationFailure`
    instead: the step is then retried with a smaller step size.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = str(reason)
        #: The point at which it was raised, filled in by the corrector if known.
        self.u: Optional[Vector] = None


class EvaluationFailure(Exception):
    """Raised by ``F`` or the Jacobian when the point cannot be evaluated.

    The Newton corrector treats it like a divergence: the step is rejected and
    retried with a smaller step size.  Non-finite residuals are handled the same
    way without the need to raise.
    """


class ContinuationError(RuntimeError):
    """The continuation cannot start (e.g. the start point does not converge)."""


@dataclass(frozen=True)
class TestFunction:
    """A scalar function of the point whose sign change is a special point.

    Attributes
    ----------
    fn:
        ``fn(u) -> float``.  Only the sign matters for detection; the zero is
        then located along the branch to ``ContinuationOptions.refine_tol``.
    kind:
        Label of the special point, e.g. ``"period_doubling"``.
    """

    __test__ = False  # keep pytest from collecting this class

    fn: Callable[[Vector], float]
    kind: str = "event"


def period_doubling_test(monodromy: Callable[[Vector], np.ndarray]) -> TestFunction:
    """The period-doubling test det(M(u) + I) of a family whose point u has
    the monodromy ``monodromy(u)`` (its sign changes where a multiplier
    crosses -1); NaN where the monodromy cannot be evaluated."""

    def fn(u):
        try:
            M = monodromy(u)
        except EvaluationFailure:
            return float("nan")
        return float(np.linalg.det(M + np.eye(M.shape[0])))

    return TestFunction(fn, "period_doubling")


def fd_jacobian(f: Callable[[Vector], Vector], u: Vector, step: float = FD_STEP) -> np.ndarray:
    """Central finite-difference Jacobian of ``f`` at ``u``.

    Column j uses the step ``step * max(1, |u_j|)``; the divided difference uses
    the step actually representable in floating point.  Costs ``2 * len(u)``
    evaluations of ``f``.
    """
    u = np.asarray(u, dtype=float)
    cols = []
    for j in range(u.size):
        h = step * max(1.0, abs(u[j]))
        up = u.copy()
        um = u.copy()
        up[j] += h
        um[j] -= h
        cols.append((np.asarray(f(up), dtype=float) - np.asarray(f(um), dtype=float)) / (up[j] - um[j]))
    return np.column_stack(cols)


def component_name(i: int) -> str:
    """Monitor name used for the component ``u[i]`` (e.g. in ``limits``)."""
    return f"u[{i}]"


class ContinuationProblem:
    """``F: R^m -> R^(m-1)`` with an initial guess and per-point quantities.

    Parameters
    ----------
    F:
        ``F(u) -> array of shape (m-1,)``.  May raise `ContinuationStop` to end
        the branch or `EvaluationFailure` to reject the current trial step.
    u0:
        Initial guess of a point on the curve, shape ``(m,)`` with ``m >= 2``.
        It is corrected by Newton's method before continuation starts.
    jacobian:
        Optional ``J(u) -> array (m-1, m)``.  Default: central finite
        differences of ``F`` with relative step ``fd_step`` (see `FD_STEP`).
    monitors:
        ``{name: fn(u) -> float}`` or ``{name: j}`` for the component ``u[j]``.
    test_functions:
        ``{name: TestFunction(fn, kind)}``; a bare callable gets ``kind=name``.
    point_check:
        ``point_check(u) -> None | str``; a string ends the branch with that
        reason and the offending point is not added to the branch.
    fd_step:
        Relative finite-difference step (Jacobian and monitor derivatives).
    """

    def __init__(
        self,
        F: Callable[[Vector], Vector],
        u0,
        *,
        jacobian: Optional[Callable[[Vector], np.ndarray]] = None,
        monitors: Optional[Mapping[str, MonitorSpec]] = None,
        test_functions: Optional[Mapping[str, Union[TestFunction, Callable[[Vector], float]]]] = None,
        point_check: Optional[Callable[[Vector], Optional[str]]] = None,
        fd_step: float = FD_STEP,
    ):
        u0 = np.array(u0, dtype=float)
        if u0.ndim != 1 or u0.size < 2:
            raise ValueError(f"u0 must be a 1-D array with at least 2 entries, got shape {u0.shape}")
        if not np.all(np.isfinite(u0)):
            raise ValueError("u0 must be finite")
        if not (np.isfinite(fd_step) and 0.0 < fd_step < 1.0):
            raise ValueError(f"fd_step must be in (0, 1), got {fd_step!r}")
        self.F = F
        self.u0 = u0
        self.dim = int(u0.size)
        self.fd_step = float(fd_step)
        self._user_jacobian = jacobian
        self.point_check = point_check

        self.monitors: dict[str, MonitorSpec] = {}
        for name, spec in dict(monitors or {}).items():
            if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
                if not -self.dim <= int(spec) < self.dim:
                    raise ValueError(f"monitor {name!r}: component index must be in [0, {self.dim - 1}], got {spec}")
                self.monitors[str(name)] = int(spec) % self.dim
            elif callable(spec):
                self.monitors[str(name)] = spec
            else:
                raise ValueError(f"monitor {name!r} must be a callable or a component index, got {spec!r}")

        self.test_functions: dict[str, TestFunction] = {}
        for name, spec in dict(test_functions or {}).items():
            name = str(name)
            if name == "branch_point" or name.startswith("fold:"):
                raise ValueError(f"test function name {name!r} is reserved (no 'branch_point', no 'fold:*')")
            if isinstance(spec, TestFunction):
                self.test_functions[name] = spec
            elif callable(spec):
                self.test_functions[name] = TestFunction(spec, kind=name)
            else:
                raise ValueError(f"test function {name!r} must be a TestFunction or callable, got {spec!r}")

        #: Evaluation counters (residual calls, Jacobian calls); finite-difference
        #: Jacobians also count their residual calls.
        self.n_residual = 0
        self.n_jacobian = 0

    # -- evaluation -------------------------------------------------------
    def residual(self, u: Vector) -> Vector:
        """``F(u)`` as a float array of shape ``(m-1,)`` (shape-checked)."""
        self.n_residual += 1
        r = np.asarray(self.F(u), dtype=float).reshape(-1)
        if r.size != self.dim - 1:
            raise ValueError(
                f"F must return m-1 = {self.dim - 1} values for a point of size m = {self.dim}, got {r.size}"
                + ("; for a square system with one redundant equation use RedundantSystem" if r.size == self.dim else "")
            )
        return r

    def jacobian(self, u: Vector) -> np.ndarray:
        """``dF/du`` at ``u``, shape ``(m-1, m)``."""
        self.n_jacobian += 1
        if self._user_jacobian is None:
            return fd_jacobian(self.residual, u, self.fd_step)
        J = np.asarray(self._user_jacobian(u), dtype=float)
        if J.shape != (self.dim - 1, self.dim):
            raise ValueError(f"jacobian must return shape {(self.dim - 1, self.dim)}, got {J.shape}")
        return J

    def monitor_values(self, u: Vector) -> dict[str, float]:
        """All monitors at ``u``."""
        return {name: self.monitor_value(name, u) for name in self.monitors}

    def monitor_value(self, name: str, u: Vector) -> float:
        spec = self.monitors[name]
        return float(u[spec]) if isinstance(spec, int) else float(spec(u))

    def monitor_derivative(self, name: str, u: Vector, t: Vector) -> float:
        """d(monitor)/ds along the unit tangent ``t``.

        Exact (``t[j]``) for a component monitor, otherwise a central difference
        along ``t`` with step ``fd_step * max(1, |u|)``.
        """
        spec = self.monitors[name]
        if isinstance(spec, int):
            return float(t[spec])
        h = self.fd_step * max(1.0, float(np.linalg.norm(u)))
        return (float(spec(u + h * t)) - float(spec(u - h * t))) / (2.0 * h)

    def check(self, u: Vector) -> Optional[str]:
        """``point_check(u)`` or ``None`` if there is no check."""
        if self.point_check is None:
            return None
        reason = self.point_check(u)
        return None if reason is None else str(reason)

    def update(self, u: Vector, t: Vector) -> bool:
        """Hook called after a point is accepted; return True if the residual changed.

        Stateful problems (see `RedundantSystem`) may re-define ``F`` here while
        keeping its zero set; the continuation then re-evaluates the Jacobian at
        the point.  The default does nothing.
        """
        return False
