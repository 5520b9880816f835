"""Sensitivity of a fit: how much the cost rises when one value is moved off the optimum.

For every free state and parameter u_i of a :class:`~gaitatlas.fitting.fit.FitResult`,
u_i is fixed at u*_i ± δ_i and all the other free values are re-optimised (under the same
periodicity and stride-time constraints, from the optimum); the increase of the cost
ΔC±_i = C(fixed at u*_i ± δ_i) − C* is reported. This is the *profile* of the cost along
u_i: a large increase means u_i is well determined by the data, a small one that the
other values can compensate for a change of u_i.

δ_i = ``delta`` · max(|u*_i|, 0.1) (1 % of the value by default; values below 0.1 in
magnitude, such as small pitch angles, get 1 % of 0.1).

**Predicted tolerance.** With independent noise of standard error se_lj on the measured
mean force of leg l at grid point j, a least-squares fit has, to first order, the
standard deviation

    σ_i = δ_i · sqrt(ΔC_noise / ΔC̄_i),   ΔC̄_i = (ΔC+_i + ΔC−_i) / 2,
    ΔC_noise = Σ_lj w_j² se_lj² / Σ_lj w_j

(w_j the trapezoid weights of the cost; for uniform noise σ and weights w, ΔC_noise =
w σ², the cost increase that a one-standard-deviation change of u_i costs). The standard
error of the mean curve is the data's sd / sqrt(n_strides) unless ``noise`` (the se, in
body weights) is given. Stride-to-stride variability of real gaits is correlated along
the stride, so for measured data σ_i is a lower bound; for synthetic data with white
noise it is the expected error of a recovery.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitatlas.gaits.poincare import MapFailure
from gaitatlas.hybrid.model import ParameterError

from .cost import _weights
from .fit import FitProblem, FitResult

__all__ = ["SensitivityEntry", "SensitivityResult", "noise_cost", "sensitivity"]


@dataclass(frozen=True)
class SensitivityEntry:
    """One free value: its optimum, the step δ, the cost increases and σ."""

    name: str
    kind: str              # "state" or "param"
    value: float
    delta: float
    increase_plus: float
    increase_minus: float
    sigma: float
    converged: bool

    @property
    def increase(self) -> float:
        """Mean of the two increases (the defined one if only one side is defined)."""
        vals = [v for v in (self.increase_plus, self.increase_minus) if np.isfinite(v)]
        return float(np.mean(vals)) if vals else float("nan")


@dataclass
class SensitivityResult:
    """Entries per free value, the optimum's cost and the noise level ΔC_noise."""

    cost: float
    relative_delta: float
    noise_cost: float
    noise_source: str
    entries: list[SensitivityEntry] = field(default_factory=list)

    def entry(self, name: str) -> SensitivityEntry:
        for e in self.entries:
            if e.name == name:
                return e
        raise KeyError(name)

    def to_dict(self) -> dict:
        return {
            "cost": self.cost, "relative_delta": self.relative_delta,
            "noise_cost": self.noise_cost, "noise_source": self.noise_source,
            "entries": [{"name": e.name, "kind": e.kind, "value": e.value, "delta": e.delta,
                         "increase_plus": e.increase_plus, "increase_minus": e.increase_minus,
                         "sigma": e.sigma, "converged": e.converged} for e in self.entries],
        }


def noise_cost(fit: FitResult, noise: float | np.ndarray | None = None) -> tuple[float, str]:
    """ΔC_noise (module doc) and where the standard errors came from."""
    data = fit.data
    gc = fit.problem.gc
    w = _weights(np.asarray(data.phase, float))
    if noise is None:
        se = np.asarray(data.sd)[gc.data_rows] / np.sqrt(max(1, data.n_strides))
        src = f"sd / sqrt(n_strides = {data.n_strides})"
    else:
        se = np.broadcast_to(np.asarray(noise, float), gc.target.shape)
        src = "given"
    num = float(np.sum((se ** 2) @ (w ** 2)))
    den = float(w.sum() * se.shape[0])
    return num / den, src


def _profile(fit: FitResult, i: int, value: float, maxiter: int) -> tuple[float | None, bool]:
    """The optimum cost with free value i fixed at ``value`` (others re-optimised)."""
    base: FitProblem = fit.problem
    u_star = base.pack(*base.split(_u_of(fit)))
    u = u_star.copy()
    u[i] = value
    z, p = base.split(u)
    others_s = tuple(k for k in base.free_states if k != base.names[i])
    others_p = tuple(k for k in base.free_params if k != base.names[i])
    if not others_s and not others_p and not base.phase_offset:
        try:
            return base.gc.cost(z, p=p), True
        except MapFailure:
            return None, False
    is_offset = base.names[i] == "phase_offset"
    sub = FitProblem(base.pmap, base.gc, z, p, others_s, others_p, None, base.redundancy,
                     base.fd_step, Q=base.Q, stride_time_target=base.stride_time_target,
                     phase_offset=base.phase_offset and not is_offset,
                     offset0=value if is_offset else base.offset(u_star))
    # keep the bounds of the full problem
    for j, name in enumerate(sub.names):
        k = base.names.index(name)
        sub.lo[j], sub.hi[j] = base.lo[k], base.hi[k]
    try:
        us, ok, _, _ = sub.optimise(sub.pack(z, p), maxiter=maxiter)
    except (MapFailure, ParameterError):
        return None, False
    c = sub.cost(us)
    feas = float(np.max(np.abs(sub.constraint(us)))) if c is not None else np.inf
    return c, bool(ok and feas < 1e-6)


def _u_of(fit: FitResult) -> np.ndarray:
    prob = fit.problem
    z = prob.pmap.vector(fit.state)
    p = prob.pmap.spec.params(fit.params)
    return prob.pack(z, p, fit.phase_offset)


def sensitivity(fit: FitResult, delta: float = 0.01, *, noise=None, names=None,
                maxiter: int = 200) -> SensitivityResult:
    """Fix each free value at ±δ of the optimum, re-optimise the others (module doc).

    ``names`` restricts the study to some of the free values (default: all).
    """
    if fit.problem is None:
        raise ParameterError("the fit result carries no problem (was it loaded from JSON?)")
    if not (0 < delta < 0.5):
        raise ParameterError(f"delta={delta:g} must be in (0, 0.5)")
    prob = fit.problem
    u_star = _u_of(fit)
    c_star = fit.cost
    nc, src = noise_cost(fit, noise)
    out = SensitivityResult(float(c_star), float(delta), float(nc), src)
    if names is not None:
        bad = [n for n in names if n not in prob.names]
        if bad:
            raise ParameterError(f"not a free value of the fit: {', '.join(bad)} "
                                 f"(free: {', '.join(prob.names)})")
    for i, name in enumerate(prob.names):
        if names is not None and name not in names:
            continue
        d = delta * max(abs(u_star[i]), 0.1)
        incs, conv = [], True
        for sign in (+1, -1):
            c, ok = _profile(fit, i, u_star[i] + sign * d, maxiter)
            conv &= ok
            incs.append(np.nan if c is None else max(c - c_star, 0.0))
        # one side may be undefined (the footfall pattern ends there): use the other
        mean_inc = float(np.nanmean(incs)) if np.any(np.isfinite(incs)) else np.nan
        sigma = d * np.sqrt(nc / mean_inc) if mean_inc > 0 else np.inf
        kind = ("state" if name in prob.free_states else
                "offset" if name == "phase_offset" else "param")
        out.entries.append(SensitivityEntry(name, kind, float(u_star[i]), float(d),
                                            float(incs[0]), float(incs[1]), float(sigma),
                                            bool(conv)))
    return out


def save_json(result: SensitivityResult, path: str | Path) -> None:
    import json

    Path(path).write_text(json.dumps(result.to_dict(), indent=2))
