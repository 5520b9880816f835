"""Periodic gaits by single shooting: Newton on P(z) - z = 0 (docs/models.md M5).

The periodicity equations of a conservative model have one redundant row, so
their solutions form one-parameter families. A family member is fixed by one
extra condition — the energy, or one coordinate held at its guessed value —
and the resulting consistent over-determined system [P(z) - z; c(z)] (m + 1
equations in m unknowns) is solved by Gauss–Newton with a least-squares step
(SVD), which converges quadratically because the system is consistent.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.status import Outcome

from .periodicity import FD_STEP, damped_newton, family_condition, residual, residual_and_jacobian
from .poincare import PoincareMap


@dataclass
class PeriodicSolution:
    """Result of the periodic-orbit solver (a result with a reason, never a crash)."""

    z: np.ndarray
    converged: bool
    residual: float
    iterations: int
    reason: str
    fix: str
    history: list[float] = field(default_factory=list)


def find_periodic(
    pmap: PoincareMap,
    guess,
    *,
    fix: str = "energy",
    energy: float | None = None,
    tol: float = 1e-9,
    max_iter: int = 30,
    fd_step: float = FD_STEP,
    jacobian: str = "fd",
) -> PeriodicSolution:
    """Newton (Gauss–Newton) for a periodic gait near ``guess``.

    ``guess`` is a vector in ``pmap.keys`` order or a mapping of keys.
    ``fix`` = "energy" holds the total energy at ``energy`` (default: the
    guess's), or the name of a coordinate held at its guessed value
    (:func:`~gaitatlas.gaits.periodicity.family_condition`).
    Converged when ‖P(z) - z‖∞ ≤ ``tol``; iterates on below ``tol`` while the
    residual still falls by half (down to the map's rounding floor, about
    1e-11 at rtol = atol = 1e-10). The iteration is the toolkit's
    :func:`~gaitatlas.gaits.periodicity.damped_newton` with least-squares
    steps on [P(z) − z; c(z)]. ``jacobian="exact"`` takes the monodromy from
    the variational equations (:func:`gaitatlas.gaits.monodromy.exact_jacobian`)
    instead of central differences with ``fd_step``.
    """
    if isinstance(guess, Mapping):
        z = pmap.vector(guess)
    else:
        z = np.array(guess, float)
    if z.shape != (pmap.dim,):
        raise ParameterError(f"guess needs {pmap.dim} values ({', '.join(pmap.keys)})")
    if not (tol > 0 and max_iter >= 1):
        raise ParameterError("tol must be > 0 and max_iter >= 1")
    pmap.full_state(z)   # a guess outside the section raises ParameterError here
    cond = family_condition(pmap, z, fix, energy)
    out = damped_newton(lambda u: residual_and_jacobian(pmap, u, fd_step=fd_step,
                                                        method=jacobian), z,
                        residual=lambda u: residual(pmap, u), condition=cond,
                        tol=tol, max_iter=max_iter, stop="residual")
    return PeriodicSolution(out.u, out.converged, out.residual, out.iterations, out.reason,
                            fix, out.history)


__all__ = ["find_periodic", "PeriodicSolution", "Outcome"]
