"""Algorithm-independent settings of a continuation run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Optional, Union


def _fail(name: str, allowed: str, value) -> None:
    raise ValueError(f"{name} must be {allowed}, got {value!r}")


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _positive(name: str, value) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        _fail(name, "a finite number > 0", value)


@dataclass(frozen=True)
class ContinuationOptions:
    """Settings of `continuation` (step sizes are pseudo-arclength in units of ``u``).

    Attributes
    ----------
    ds:
        Initial step; its sign selects the direction relative to the start
        tangent.  ``ds_min <= |ds| <= ds_max``.
    ds_min, ds_max:
        Step-size bounds, ``0 < ds_min <= ds_max``.  The branch ends with
        "step size below minimum" when a step smaller than ``ds_min`` would be
        needed.
    max_points:
        Maximum number of points on the branch including the start, ``>= 1``.
    newton_tol:
        Max-norm of the residual at which Newton has converged, ``> 0``.
    newton_max_iter:
        Newton iterations per correction, ``>= 1`` (and chord iterations
        before Newton's method takes over).
    corrector:
        ``"newton"`` (default): Newton's method, a new Jacobian every
        iteration. ``"chord"``: the corrector first iterates with the
        Jacobian of the last point of the branch kept, and where that
        converges slowly Newton's method starts over
        (`gaitatlas.continuation.corrector.newton_correct`); every accepted
        point still gets its own Jacobian (tangent, test functions). Where
        a Jacobian costs many residuals (finite differences of a map) the
        chord is cheaper; its points meet ``newton_tol`` but, converging
        linearly, do not overshoot it as Newton's quadratic steps do.
    detect_folds:
        ``True`` for folds in every monitor, ``False`` for none, or a sequence
        of monitor names.  A fold is a sign change of d(monitor)/ds.
    detect_branch_points:
        Detect sign changes of ``det([J; t^T])``.
    detect_events:
        Detect sign changes of the problem's test functions.
    refine_tol:
        Special points are located to this pseudo-arclength, ``> 0``.
    refine_max_iter:
        Iterations of the bracketing root finder per special point, ``>= 1``.
    branch_point_tol:
        Branch points are located to this pseudo-arclength, ``> 0``; default
        ``None``: ``refine_tol``. Coarser where a refinement of its own
        follows every branch point (the explorer's, docs/models.md M23): its
        test, the bordered determinant of a finite-difference Jacobian, has
        no sign to 1e-10 and its Brent search halves down to ``refine_tol``.
    limits:
        ``{monitor name or component index: (lo, hi)}`` with ``lo < hi``.  When
        the branch leaves ``[lo, hi]`` the crossing is located, added as last
        point, and the branch ends with reason "limit reached".  The start
        point is exempt (its correction may move it slightly outside); a
        branch starting outside ends as soon as it moves farther out.
    detect_loop:
        End the branch with reason "closed loop" when it passes through its
        start point again (in the direction it started); the start point is
        then appended as the last point.
    loop_tol:
        Distance (in ``u``) from the start counting as "passing through it".
        Default ``None``: a quarter of the current step, which is larger than
        the chord-to-curve distance for any step the corrector accepts.
    """

    ds: float = 0.01
    ds_min: float = 1e-8
    ds_max: float = 0.1
    max_points: int = 500
    newton_tol: float = 1e-10
    newton_max_iter: int = 10
    corrector: str = "newton"
    detect_folds: Union[bool, tuple[str, ...]] = True
    detect_branch_points: bool = True
    detect_events: bool = True
    refine_tol: float = 1e-10
    refine_max_iter: int = 100
    branch_point_tol: Optional[float] = None
    limits: Mapping[Union[str, int], tuple[float, float]] = field(default_factory=dict)
    detect_loop: bool = True
    loop_tol: Optional[float] = None

    def __post_init__(self):
        _positive("ds_min", self.ds_min)
        _positive("ds_max", self.ds_max)
        if self.ds_min > self.ds_max:
            raise ValueError(f"ds_min must be <= ds_max (0 < ds_min <= ds_max), got ds_min={self.ds_min!r}, ds_max={self.ds_max!r}")
        if not (isinstance(self.ds, (int, float)) and math.isfinite(self.ds) and self.ds_min <= abs(self.ds) <= self.ds_max):
            _fail("ds", f"nonzero with ds_min <= |ds| <= ds_max = [{self.ds_min}, {self.ds_max}]", self.ds)
        if not (_is_int(self.max_points) and self.max_points >= 1):
            _fail("max_points", "an integer >= 1", self.max_points)
        _positive("newton_tol", self.newton_tol)
        if not (_is_int(self.newton_max_iter) and self.newton_max_iter >= 1):
            _fail("newton_max_iter", "an integer >= 1", self.newton_max_iter)
        if self.corrector not in ("chord", "newton"):
            _fail("corrector", "'chord' or 'newton'", self.corrector)
        _positive("refine_tol", self.refine_tol)
        if not (_is_int(self.refine_max_iter) and self.refine_max_iter >= 1):
            _fail("refine_max_iter", "an integer >= 1", self.refine_max_iter)
        if self.loop_tol is not None:
            _positive("loop_tol", self.loop_tol)
        if self.branch_point_tol is not None:
            _positive("branch_point_tol", self.branch_point_tol)
        if not isinstance(self.detect_folds, bool):
            if isinstance(self.detect_folds, str):
                folds = (self.detect_folds,)
            else:
                try:
                    folds = tuple(self.detect_folds)
                except TypeError:
                    _fail("detect_folds", "a bool or a sequence of monitor names", self.detect_folds)
            if not all(isinstance(n, str) for n in folds):
                _fail("detect_folds", "a bool or a sequence of monitor names", self.detect_folds)
            object.__setattr__(self, "detect_folds", folds)
        limits = {}
        for key, bounds in dict(self.limits).items():
            if not (isinstance(key, str) or _is_int(key)):
                _fail("limits key", "a monitor name or a component index", key)
            try:
                lo, hi = (float(b) for b in bounds)
            except (TypeError, ValueError):
                _fail(f"limits[{key!r}]", "a pair (lo, hi) with lo < hi", bounds)
            if not lo < hi or math.isnan(lo) or math.isnan(hi):
                _fail(f"limits[{key!r}]", "a pair (lo, hi) with lo < hi", bounds)
            limits[key] = (lo, hi)
        object.__setattr__(self, "limits", limits)
