"""Periodic gaits by single shooting: Newton on P(z) - z = 0 (MODELS.md M5).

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

from .poincare import MapFailure, PoincareMap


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


def _fix_condition(pmap: PoincareMap, z0: np.ndarray, fix: str, energy: float | None):
    if fix == "energy":
        e0 = pmap.energy(z0) if energy is None else float(energy)

        def cond(z):
            return pmap.energy(z) - e0

        def grad(z, h=1e-7):
            g = np.zeros_like(z)
            for j in range(z.size):
                zp, zm = z.copy(), z.copy()
                zp[j] += h
                zm[j] -= h
                g[j] = (pmap.energy(zp) - pmap.energy(zm)) / (2 * h)
            return g

        return cond, grad
    if fix not in pmap.keys:
        raise ParameterError(
            f"--fix {fix!r} is not a section coordinate of pattern {pmap.pattern.name}; "
            f"allowed: energy, {', '.join(pmap.keys)}"
        )
    j = pmap.keys.index(fix)
    c0 = float(z0[j])
    e = np.zeros(z0.size)
    e[j] = 1.0
    return (lambda z: z[j] - c0), (lambda z: e)


def find_periodic(
    pmap: PoincareMap,
    guess,
    *,
    fix: str = "energy",
    energy: float | None = None,
    tol: float = 1e-9,
    max_iter: int = 30,
    fd_step: float = 1e-6,
) -> PeriodicSolution:
    """Newton (Gauss–Newton) for a periodic gait near ``guess``.

    ``guess`` is a vector in ``pmap.keys`` order or a mapping of keys.
    ``fix`` = "energy" holds the total energy at ``energy`` (default: the
    guess's), or the name of a coordinate held at its guessed value.
    Converged when ‖P(z) - z‖∞ ≤ ``tol``; iterates on below ``tol`` while the
    residual still falls by half (down to the map's rounding floor, about
    1e-11 at rtol = atol = 1e-10).
    """
    if isinstance(guess, Mapping):
        z = pmap.vector(guess)
    else:
        z = np.array(guess, float)
    if z.shape != (pmap.dim,):
        raise ParameterError(f"guess needs {pmap.dim} values ({', '.join(pmap.keys)})")
    if not (tol > 0 and max_iter >= 1):
        raise ParameterError("tol must be > 0 and max_iter >= 1")
    try:
        pmap.full_state(z)
    except ParameterError:
        raise
    cond, grad = _fix_condition(pmap, z, fix, energy)
    history: list[float] = []
    res = np.inf
    for it in range(max_iter + 1):
        try:
            jac, pz = pmap.jacobian(z, fd_step)
        except MapFailure as exc:
            return PeriodicSolution(z, False, res, it, f"map failed: {exc.outcome.reason}", fix, history)
        r = pz - z
        res = float(np.max(np.abs(r)))
        history.append(res)
        done = res <= tol and abs(cond(z)) <= tol
        stalled = len(history) >= 2 and res > 0.5 * history[-2]
        if done and (stalled or res <= 1e-3 * tol):
            return PeriodicSolution(z, True, res, it, "converged", fix, history)
        if stalled and len(history) >= 4 and history[-1] > 0.5 * history[-4]:
            ok = done
            return PeriodicSolution(z, ok, res, it, "converged" if ok else
                                    "stalled above the tolerance", fix, history)
        if it == max_iter:
            break
        A = np.vstack([jac - np.eye(pmap.dim), grad(z)[None, :]])
        b = -np.concatenate([r, [cond(z)]])
        dz, *_ = np.linalg.lstsq(A, b, rcond=None)
        # damp steps that would make the map undefined or increase the residual
        lam = 1.0
        for _ in range(12):
            trial = z + lam * dz
            try:
                r_trial = pmap.image(trial) - trial
                if np.max(np.abs(r_trial)) < max(res, 1e-14) * 1.5 or lam < 1e-3:
                    break
            except (MapFailure, ParameterError):
                pass
            lam *= 0.5
        z = z + lam * dz
    return PeriodicSolution(z, False, res, max_iter, "no convergence within max_iter", fix, history)


__all__ = ["find_periodic", "PeriodicSolution", "Outcome"]
