"""``Gait``: a periodic gait, reproducible from what is stored.

A gait is fixed by the model name and version, its parameters, the footfall
pattern (which fixes the Poincaré section) and the section state z.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Mapping

import numpy as np

from .floquet import Floquet, classify_multipliers
from .metrics import GaitMetrics, gait_metrics
from .periodic import PeriodicSolution, find_periodic
from .poincare import PoincareMap
from .stride import stride_trajectory

DEFAULT_FD_STEP = 1e-6
ZERO_COLUMN_TOL = 1e-6  # relative size of J·v below which v is a structural null vector


def structural_zeros(pmap: PoincareMap, z, J: np.ndarray) -> tuple[str, ...]:
    """Confirmed structural zeros of the monodromy matrix J at z, as reasons:
    the pattern's inert keys whose columns vanish (up to the finite
    differences' accuracy) and the flow direction f if J f = 0."""
    pat = pmap.pattern
    scale = max(1.0, float(np.max(np.abs(J))))
    reasons = [
        f"{k} acts only on its leg's phase (the leg is ready before its touch-down "
        f"condition fires), not on the motion"
        for k in pat.inert_keys
        if k in pmap.keys and np.max(np.abs(J[:, pmap.keys.index(k)])) <= ZERO_COLUMN_TOL * scale]
    flow = getattr(pmap.layer, "flow", None)
    if pat.flow_zero and flow is not None:
        f = np.asarray(flow(pmap, z), float)
        if np.linalg.norm(J @ f) <= ZERO_COLUMN_TOL * np.linalg.norm(J) * np.linalg.norm(f):
            reasons.append(pat.flow_zero)
    return tuple(reasons)


@dataclass
class Gait:
    model: str
    params: dict[str, float]
    pattern: str
    z: np.ndarray
    model_version: str = ""
    solution: PeriodicSolution | None = field(default=None, repr=False)

    @cached_property
    def pmap(self) -> PoincareMap:
        return PoincareMap(self.model, self.pattern, self.params)

    @property
    def state(self) -> dict[str, float]:
        return self.pmap.as_dict(self.z)

    def simulate(self, strides: int = 1, dt_out: float = 0.005):
        """The trajectory of ``strides`` full strides from the section state."""
        return stride_trajectory(self.pmap, self.z, strides, dt_out)

    def floquet(self, step: float = DEFAULT_FD_STEP) -> Floquet:
        """Multipliers of the pattern's map (the half-stride map for symmetric
        patterns), from a central-difference monodromy matrix with ``step``.

        Patterns with ``full_stride_multipliers`` (the quadrupeds, docs/models.md
        Q5) report the full stride of a half-stride pattern instead: the
        eigenvalues of J(P(z))·J(z). A zero column of the monodromy matrix for
        one of the pattern's ``inert_keys`` (a swing timer that only decides
        when its leg is ready, not the motion) is a trivial multiplier 0.
        """
        J, pz = self.pmap.jacobian(self.z, step)
        pat = self.pmap.pattern
        half = pat.half_stride
        if pat.full_stride_multipliers and pat.half_stride:
            J2, _ = self.pmap.jacobian(pz, step)
            J = J2 @ J
            half = False
        reasons = self._zero_reasons(J, pat)
        return classify_multipliers(J, single_stance=pat.single_stance, fd_step=step,
                                    half_stride=half, zero_reasons=reasons)

    def _zero_reasons(self, J: np.ndarray, pat) -> tuple[str, ...]:
        zeros = getattr(self.pmap.layer, "zeros", None)
        if zeros is not None:
            return tuple(zeros(self.pmap, self.z, J))
        return structural_zeros(self.pmap, self.z, J)

    def metrics(self) -> GaitMetrics:
        return gait_metrics(self.pmap, self.z)

    def to_dict(self, fd_step: float = DEFAULT_FD_STEP) -> dict:
        """Machine-readable summary (the CLI's ``find --json``)."""
        out = {
            "model": self.model,
            "model_version": self.model_version,
            "params": dict(self.params),
            "pattern": self.pattern,
            "converged": bool(self.solution.converged) if self.solution else None,
            "residual": float(self.solution.residual) if self.solution else None,
            "iterations": int(self.solution.iterations) if self.solution else None,
            "reason": self.solution.reason if self.solution else None,
            "state": self.state,
        }
        try:
            m = self.metrics()
            fl = self.floquet(fd_step)
        except Exception as exc:  # noqa: BLE001 - a failed evaluation is a result
            from .poincare import MapFailure

            if not isinstance(exc, MapFailure):
                raise
            out["reason"] = f"{out['reason']}; gait evaluation failed: {exc.outcome.reason}"
            out["converged"] = False
            return out
        out.update({
            "speed": m.speed,
            "stride_time": m.stride_time,
            "stride_length": m.stride_length,
            "energy": m.energy,
            "map": "half-stride" if fl.half_stride else "full-stride",
            "fd_step": fl.fd_step,
            "multipliers": [mu.as_pair() for mu in fl.multipliers],
            "trivial_multipliers": [{"value": mu.as_pair(), "why": mu.why} for mu in fl.trivial],
            "stable": fl.stable,
            "footfalls": [{"leg": f.leg, "touchdown": f.touchdown, "liftoff": f.liftoff}
                          for f in m.footfalls],
            "duty_factors": m.duty_factors,
            "grf_humps": m.humps,
            "mean_vertical_grf": m.mean_vertical_grf,
        })
        return out


def find_gait(
    model: str,
    pattern: str,
    guess: Mapping[str, float],
    *,
    fix: str = "energy",
    params: Mapping[str, float] | None = None,
    tol: float = 1e-9,
) -> Gait:
    """Newton-correct ``guess`` to a periodic gait (see :func:`find_periodic`)."""
    pmap = PoincareMap(model, pattern, params)
    sol = find_periodic(pmap, guess, fix=fix, tol=tol)
    g = Gait(pmap.spec.name, pmap.params, pmap.pattern.name, sol.z, pmap.spec.version, sol)
    g.__dict__["pmap"] = pmap
    return g
