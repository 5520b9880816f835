"""Result data structures: `Branch`, `SpecialPoint`, `StopReason`, `Seed`."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, NamedTuple, Optional

import numpy as np


class StopReason(str, Enum):
    """Why a branch ended (the value is the human-readable reason)."""

    MAX_POINTS = "max points reached"
    MIN_STEP = "step size below minimum"
    LIMIT = "limit reached"
    POINT_CHECK = "point check failed"
    STOPPED = "stopped by problem"
    CLOSED_LOOP = "closed loop"

    def __str__(self) -> str:
        return self.value


class Seed(NamedTuple):
    """A start point and start direction: ``continuation(..., start=seed)``.

    ``u`` is a point on (or near) the curve, ``tangent`` the direction to go;
    only its orientation matters, it is re-computed from the Jacobian at ``u``.
    """

    u: np.ndarray
    tangent: np.ndarray


@dataclass
class SpecialPoint:
    """A located special point of a branch.

    Attributes
    ----------
    kind:
        ``"fold"``, ``"branch_point"``, or the ``kind`` of a user test function.
    name:
        The monitor name for a fold, ``"branch_point"``, or the test-function name.
    index:
        The point lies between ``branch.points[index]`` and ``points[index + 1]``.
    s:
        Pseudo-arclength coordinate along the branch (same scale as
        ``Branch.arclength``).
    u, tangent:
        The point (on the curve to ``newton_tol``) and the unit tangent there,
        oriented along the branch.
    value:
        The test-function value at ``u`` (~0 when ``refined``).
    refined:
        True if the zero was located to ``refine_tol``; False if the refinement
        failed and ``u`` is a secant estimate (then possibly off the curve).
    monitors:
        All monitor values at ``u``.
    null_space:
        For branch points: orthonormal basis ``(m, 2)`` of the 2-D null space
        of the Jacobian at ``u``; otherwise None.
    """

    kind: str
    name: str
    index: int
    s: float
    u: np.ndarray
    tangent: np.ndarray
    value: float
    refined: bool
    monitors: dict[str, float]
    null_space: Optional[np.ndarray] = None


@dataclass
class Branch:
    """An ordered set of points along a solution curve.

    Attributes
    ----------
    points:
        ``(n, m)`` points in continuation order; ``points[0]`` is the corrected start.
    tangents:
        ``(n, m)`` unit tangents oriented in the direction of travel.
    arclength:
        ``(n,)`` cumulative pseudo-arclength, ``arclength[0] = 0``.  Each step
        adds ``t_prev . (u_i - u_{i-1})``, which equals the step size.
    steps:
        ``(n,)`` step size used to reach each point (0 for the first).
    newton_iterations:
        ``(n,)`` Newton iterations of each correction; -1 for points not
        produced by a step (the located limit crossing, the loop-closing copy
        of the start).
    monitors:
        ``{name: (n,) array}`` monitor values at the points.
    test_values:
        ``{name: (n,) array}`` test-function values at the points; names are
        ``"fold:<monitor>"`` (d monitor/ds), ``"branch_point"``
        (det of the bordered Jacobian ``[J; t^T]`` divided by the product of
        its row norms, in [-1, 1]) and the user test-function names.
    special_points:
        Located special points ordered by ``s``.
    stop_reason:
        A `StopReason`.
    stop_message:
        Details; for ``POINT_CHECK`` and ``STOPPED`` exactly the reason string
        given by the problem.
    stop_point:
        The rejected point for ``POINT_CHECK`` / ``STOPPED`` if known, else None.
    stats:
        Counters: residual and Jacobian evaluations, rejected steps, Newton failures.
    """

    points: np.ndarray
    tangents: np.ndarray
    arclength: np.ndarray
    steps: np.ndarray
    newton_iterations: np.ndarray
    monitors: dict[str, np.ndarray]
    test_values: dict[str, np.ndarray]
    special_points: list[SpecialPoint]
    stop_reason: StopReason
    stop_message: str
    stop_point: Optional[np.ndarray] = None
    options: Any = None
    algorithm: Any = None
    stats: dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def special(self, kind: Optional[str] = None, name: Optional[str] = None) -> list[SpecialPoint]:
        """Special points filtered by ``kind`` and/or ``name``."""
        return [
            sp
            for sp in self.special_points
            if (kind is None or sp.kind == kind) and (name is None or sp.name == name)
        ]

    @property
    def reason(self) -> str:
        """The stop message if there is one, else the stop reason text."""
        return self.stop_message or self.stop_reason.value

    def __repr__(self) -> str:
        kinds: dict[str, int] = {}
        for sp in self.special_points:
            kinds[sp.kind] = kinds.get(sp.kind, 0) + 1
        return f"Branch({len(self)} points, special={kinds}, stop={self.stop_reason.value!r}: {self.stop_message!r})"
