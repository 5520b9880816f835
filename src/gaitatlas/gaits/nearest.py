"""The periodic gait nearest to given states and parameters (free parameters).

Published gaits come with rounded numbers: states to four decimals, parameters
to two. With the parameters as printed the nearby exact gait may not exist;
freeing chosen parameters within a small box (e.g. ±0.005, the rounding of
two decimals) lands on it. :func:`find_nearest` solves

    minimise   Σ ((u − u0) / s)²      over u = (free states, free parameters)
    subject to P(z(u); p(u)) − z(u) = 0     (periodicity, docs/models.md M5)
               |p − p0| ≤ box            (free parameters only)

by sequential linearisation (Gauss–Newton SQP): at each iterate u_k the
periodicity equations are linearised, and the point nearest to u0 on the
linearised constraints inside the box is the next iterate (the minimum-norm
solution when no bound is active, else a small quadratic programme solved
exactly by scipy's SLSQP). A fixed point satisfies periodicity and the
first-order optimality condition (u − u0)/s² ∈ range(Aᵀ) of the nearest-gait
problem; convergence is quadratic in the residual. (SLSQP on the nonlinear
problem directly, with its quasi-Newton Hessian and finite-difference
constraint Jacobians, stopped on the gallop with the parameters at the box
bounds and changes ten times larger; the linearised subproblems have none of
that.)
Scales ``s``: ``state_scale`` for states given by the user (default 1e-4, the
rounding of four decimals), ``box`` for parameters, 1 for swing timers
(unknowns of the problem, docs/models.md Q6), so the change is measured in units of
the printed rounding.

Periodicity has one redundant equation in a conservative model: energy is
conserved by the map, E(P(z; p); p) = E(z; p) for every z and p, so at a
periodic point ∇_z E is a left null vector of the constraint Jacobian
[J − I, ∂P/∂p]. The equations are therefore projected onto the orthogonal
complement of ∇_z E at the start (``redundancy="energy"``): m − 1 independent
equations whose zero set is the periodic family near the start (the dropped
component vanishes with them by energy conservation, to second order).
``redundancy="svd"`` instead drops the direction of the smallest singular
value of the start's constraint Jacobian (for a model without an energy);
``"none"`` keeps all m equations.

Derivatives: ∂P/∂z by the map's central differences, ∂P/∂p by central
differences with relative step ``fd_step``. A gait can sit on the edge of its
pattern: in the bound (docs/models.md Q6) LF and RF lift off together, so
raising α_LF alone by 1e-6 lets LF lift off after RF and the map reports a
broken footfall sequence, while lowering it is fine. Where a central
difference fails, that column is taken one-sided (forward, else backward) on
the side where the map is defined (first-order accurate; the Newton iteration
still converges, linearly at worst), so a search that starts on a periodic
gait never fails for its derivatives. The residual, its Jacobian, ∇E,
the projection, the bounded nearest-point step and the damped iteration are
the periodicity toolkit's (:mod:`gaitatlas.gaits.periodicity`); the given map
is never changed (the gait returned carries a map at its own parameters).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

from gaitatlas.hybrid.model import ParameterError

from .gait import Gait
from .periodic import PeriodicSolution
from .periodicity import (
    NearestStep,
    damped_newton,
    free_unknowns,
    redundancy_basis,
    residual_and_jacobian,
)
from .poincare import MapFailure, PoincareMap

DEFAULT_BOX = 0.005
DEFAULT_STATE_SCALE = 1e-4
REDUNDANCIES = ("energy", "svd", "none")


@dataclass
class NearestInfo:
    """What :func:`find_nearest` changed, in the user's units and scaled."""

    free_states: tuple[str, ...]
    free_params: tuple[str, ...]
    box: dict[str, float]
    state_change: dict[str, float]
    param_change: dict[str, float]
    scaled_change: float
    at_bound: tuple[str, ...]
    optimizer: str
    optimizer_message: str
    redundancy: str
    history: list[float] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {
            "free_states": list(self.free_states), "free_params": list(self.free_params),
            "box": dict(self.box), "state_change": dict(self.state_change),
            "param_change": dict(self.param_change), "scaled_change": self.scaled_change,
            "params_at_box_bound": list(self.at_bound), "optimizer": self.optimizer,
            "optimizer_message": self.optimizer_message, "redundancy": self.redundancy,
        }


class _Problem:
    """Residual r(u) = P(z(u); p(u)) − z(u) and its Jacobian (memoised) in the
    unknowns u = (free states by value, free parameter groups by their common
    change from the given values)."""

    def __init__(self, pmap: PoincareMap, z0, p0, si, pi, fd_step):
        self.pmap, self.z0, self.p0 = pmap, z0, p0
        self.si, self.pi, self.fd_step = si, pi, fd_step
        self._cache: dict[bytes, tuple] = {}

    def split(self, u):
        """States and parameters of u."""
        z = self.z0.copy()
        p = self.p0.copy()
        z[self.si] = u[:len(self.si)]
        for d, idx in zip(u[len(self.si):], self.pi):
            p[idx] = self.p0[idx] + d
        return z, p

    def residual(self, u) -> np.ndarray:
        z, p = self.split(u)
        return self.pmap.with_params(p).image(z) - z

    def both(self, u):
        key = np.asarray(u, float).tobytes()
        if key in self._cache:
            return self._cache[key]
        z, p = self.split(u)
        try:
            out = residual_and_jacobian(self.pmap, z, p, self.si, self.pi, self.fd_step)
        except (MapFailure, ParameterError):
            out = one_sided_residual_and_jacobian(self.pmap, z, p, self.si, self.pi,
                                                  self.fd_step)
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out
        return out


def one_sided_residual_and_jacobian(pmap: PoincareMap, z, p, state_idx, param_groups,
                                    fd_step: float):
    """(P(z; p) − z, its Jacobian in the free unknowns) as
    :func:`~gaitatlas.gaits.periodicity.residual_and_jacobian`, column by
    column: central differences where both perturbed maps are defined, else
    the one-sided difference on the side where the map is defined (a gait on
    the edge of its pattern, module doc). Raises :class:`MapFailure` (naming
    the unknown) only when the map fails at z or on both sides of an unknown."""
    pm = pmap.with_params(p)
    z = np.asarray(z, float)
    f0 = pm.image(z)
    names = pm.spec.parameter_names

    def column(evaluate, h, what):
        vals = {}
        for sgn in (+1, -1):
            try:
                vals[sgn] = evaluate(sgn * h)
            except (MapFailure, ParameterError) as exc:
                vals[sgn] = exc
        ok = [sgn for sgn in (+1, -1) if isinstance(vals[sgn], np.ndarray)]
        if len(ok) == 2:
            return (vals[1] - vals[-1]) / (2 * h)
        if len(ok) == 1:
            return ok[0] * (vals[ok[0]] - f0) / h
        exc = vals[1]
        if isinstance(exc, MapFailure):
            o = exc.outcome
            raise MapFailure(type(o)(o.status, f"{o.reason} (on both sides of the perturbed "
                                     f"{what})", o.model_code, o.section_code)) from None
        raise exc

    A = np.zeros((z.size, len(state_idx) + len(param_groups)))
    for col, j in enumerate(state_idx):
        h = fd_step * max(1.0, abs(z[j]))

        def at_state(d, j=j):
            zz = z.copy()
            zz[j] += d
            return pm.image(zz)

        A[:, col] = column(at_state, h, pm.keys[j])
        A[j, col] -= 1.0
    for col, idx in enumerate(param_groups, start=len(state_idx)):
        h = fd_step * max(1.0, float(np.max(np.abs(pm.p[idx]))))

        def at_param(d, idx=idx):
            pp = pm.p.copy()
            pp[idx] += d
            return pm.with_params(pp).image(z)

        A[:, col] = column(at_param, h, "+".join(names[i] for i in idx))
    return f0 - z, A


def _frozen_map(v):
    """A read-only copy of a mapping option (options objects are frozen)."""
    return MappingProxyType(dict(v)) if isinstance(v, Mapping) else v


@dataclass(frozen=True)
class NearestOptions:
    """The knobs of :func:`find_nearest` (validated on construction).

    ``free_states``: section coordinates the solver may change (None: all); the
    others keep their given values. ``free_params``: parameters (or parameter
    groups of the model's gait layer) freed within ``box`` (a half-width, or one
    per parameter) around their given values. ``state_scale``: the scale of a
    change of a given state (a number, or one per state). ``unknown_states`` (and
    every ``timer_*`` key) are scaled by 1 instead: their given values are rough
    guesses. ``redundancy``: ``"energy"``, ``"svd"`` or ``"none"`` (module doc).
    ``tol``: the step (scaled) at which the iteration stops; ``max_iter``: its
    maximum number of steps; ``fd_step``: the relative finite-difference step of
    ∂P/∂p.
    """

    free_states: Sequence[str] | None = None
    free_params: Sequence[str] = ()
    box: float | Mapping[str, float] = DEFAULT_BOX
    state_scale: float | Mapping[str, float] = DEFAULT_STATE_SCALE
    unknown_states: Sequence[str] = ()
    redundancy: str = "energy"
    tol: float = 1e-9
    max_iter: int = 100
    fd_step: float = 1e-6

    def __post_init__(self):
        for name in ("free_params", "unknown_states") + (("free_states",) if self.free_states
                                                          is not None else ()):
            v = getattr(self, name)
            if isinstance(v, str):
                raise ParameterError(f"{name} must be a sequence of names, got the string {v!r}")
            object.__setattr__(self, name, tuple(v))
        object.__setattr__(self, "box", _frozen_map(self.box))
        object.__setattr__(self, "state_scale", _frozen_map(self.state_scale))
        boxes = self.box.items() if isinstance(self.box, Mapping) else [(None, self.box)]
        for k, b in boxes:
            if not (isinstance(b, (int, float, np.integer, np.floating)) and np.isfinite(b)
                    and b > 0):
                raise ParameterError(f"box{'' if k is None else ' for ' + k} must be a "
                                     f"positive number, got {b!r}")
        scales = (self.state_scale.values() if isinstance(self.state_scale, Mapping)
                  else [self.state_scale])
        for v in scales:
            if not (isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v)
                    and v > 0):
                raise ParameterError(f"state_scale must be positive, got {v!r}")
        if self.redundancy not in REDUNDANCIES:
            raise ParameterError(f"redundancy={self.redundancy!r} must be 'energy', 'svd' or "
                                 "'none'")
        if not self.tol > 0:
            raise ParameterError(f"tol must be > 0, got {self.tol!r}")
        if not (isinstance(self.max_iter, (int, np.integer)) and self.max_iter >= 1):
            raise ParameterError(f"max_iter must be an integer >= 1, got {self.max_iter!r}")
        if not 1e-12 < self.fd_step < 0.1:
            raise ParameterError(f"fd_step must be in (1e-12, 0.1), got {self.fd_step!r}")


def find_nearest(
    model: str,
    pattern: str,
    guess: Mapping[str, float],
    params: Mapping[str, float] | None = None,
    options: NearestOptions = NearestOptions(),
    *,
    pmap: PoincareMap | None = None,
) -> tuple[Gait, NearestInfo]:
    """The periodic gait nearest to (``guess``, ``params``); see the module doc.

    ``options`` (:class:`NearestOptions`): which states and parameters are free
    and how far, the scales and the solver's settings. A free parameter's name
    may be a parameter group of the model's gait layer (quadrupeds: ``alpha_H``,
    ``alpha_F`` move both legs of a pair), and in a symmetric gait a leg's
    parameter is tied to its contralateral twin (the group moves as one, so the
    model stays left-right symmetric). ``pmap``: the map to use (at ``params``);
    default: built from ``model``, ``pattern`` and ``params``.
    Returns the :class:`Gait` (its ``solution`` says whether it converged and
    why not) and a :class:`NearestInfo` with the changes.
    """
    o = options
    box, state_scale, unknown_states = o.box, o.state_scale, o.unknown_states
    redundancy, tol, max_iter, fd_step = o.redundancy, o.tol, o.max_iter, o.fd_step
    if pmap is None:
        pmap = PoincareMap(model, pattern, params)
    keys = pmap.keys
    z0 = pmap.vector(guess)
    p0 = pmap.p.copy()
    unknowns = free_unknowns(pmap, o.free_states, o.free_params)
    free_states, free_params = unknowns.states, unknowns.params
    boxes = {k: float(box[k] if isinstance(box, Mapping) else box) for k in free_params}
    si, pi = unknowns.state_idx, unknowns.param_groups
    scales = []
    for k in free_states:
        if k in unknown_states or k.startswith("timer_"):
            scales.append(1.0)
        else:
            scales.append(float(state_scale[k] if isinstance(state_scale, Mapping)
                                else state_scale))
    scales += [boxes[k] for k in free_params]
    s = np.array(scales)
    if not np.all(np.isfinite(s) & (s > 0)):
        raise ParameterError("state_scale must be positive")
    bounds = [(None, None)] * len(si)
    for k, idx in zip(free_params, pi):
        lo, hi = -boxes[k], boxes[k]
        for j in idx:   # keep every member inside its allowed range
            par = pmap.spec.parameters[j]
            eps = 1e-12 * max(1.0, abs(p0[j]))
            if np.isfinite(par.low):
                lo = max(lo, par.low - p0[j] + eps)
            if np.isfinite(par.high):
                hi = min(hi, par.high - p0[j] - eps)
        bounds.append((lo, hi))
    u0 = np.concatenate([z0[si], np.zeros(len(pi))])
    prob = _Problem(pmap, z0, p0, si, pi, fd_step)
    try:
        _, A0 = prob.both(u0)
    except (MapFailure, ParameterError) as exc:
        start = pmap(z0).outcome
        if not start.ok or not isinstance(exc, MapFailure):
            raise MapFailure(start) from None
        raise          # the map is defined at the start, not on both sides of an unknown
    Q = redundancy_basis(pmap, z0, A0, redundancy)

    lo_b = np.array([b[0] if b[0] is not None else -np.inf for b in bounds])
    hi_b = np.array([b[1] if b[1] is not None else np.inf for b in bounds])
    out = damped_newton(prob.both, u0, residual=prob.residual, projection=Q,
                        step=NearestStep(u0, s, lo_b, hi_b), lower=lo_b, upper=hi_b,
                        tol=tol, max_iter=max_iter, stop="step", accept_floor=1e-6,
                        min_damping=0.0)
    u, history = out.u, out.history
    z, p = prob.split(u)
    pm = pmap.with_params(p)
    res_final = history[-1] if history else np.inf
    sol = PeriodicSolution(z, out.converged, res_final, len(history), out.reason, "nearest",
                           history)
    gait = Gait(pm.spec.name, pm.params, pm.pattern.name, z, pm.spec.version, sol)
    gait.__dict__["pmap"] = pm
    dz = {k: float(z[keys.index(k)] - z0[keys.index(k)]) for k in free_states}
    dp = {k: float(d) for k, d in zip(free_params, u[len(si):])}
    at_bound = tuple(k for k in free_params
                     if abs(abs(dp[k]) - boxes[k]) <= 1e-9 * max(1.0, boxes[k]))
    info = NearestInfo(free_states, free_params, boxes, dz, dp,
                       float(np.linalg.norm((u - u0) / s)), at_bound,
                       "Gauss-Newton SQP (SLSQP subproblems)", out.message, redundancy, history)
    return gait, info


__all__ = ["find_nearest", "NearestInfo", "NearestOptions", "DEFAULT_BOX", "DEFAULT_STATE_SCALE"]
