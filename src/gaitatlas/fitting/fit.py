"""Fit a periodic gait of a model to a measured mean stride of vertical forces.

:func:`fit_gait` solves

    minimise    cost(z, p) = Σ_legs ∫₀¹ (F_model − F_data)² d(t/T)     (fitting.cost)
    over        u = (free section states z, free parameters p)
    subject to  Qᵀ (P(z; p) − z) = 0                  (periodicity, docs/models.md M5)
                lo ≤ u ≤ hi                            (bounds)

from one or more periodic starting gaits, with SLSQP (default), trust-constr or IPOPT
(``method="ipopt"``, only if ``cyipopt`` is installed).

**The redundant periodicity equation.** In a conservative model the map keeps the
energy, E(P(z; p); p) = E(z; p), so the m equations P(z) − z = 0 have rank m − 1 on the
periodic family and a constrained optimiser given all m of them sees a singular
constraint Jacobian (SLSQP then stalls or reports an incompatible linearisation). The
equations are projected onto the orthogonal complement of n = ∇_z E at the start
(``redundancy="energy"``, the default; ``"svd"`` drops the direction of the smallest
singular value of the start's constraint Jacobian instead, for maps without an energy):
Q is an orthonormal basis of n⊥ (m × (m − 1)). The dropped component nᵀ(P(z) − z) then
vanishes with the kept ones near the family, because ∇E(z)ᵀ(P(z) − z) = O(|P(z) − z|²) by
energy conservation, as long as ∇E(z) is not orthogonal to n, which holds along a fit.
Every result is checked on the *full* residual max|P(z) − z| and, after the optimiser,
polished by Newton on the states with the parameters held
(:func:`gaitatlas.gaits.nearest.find_nearest`). (A least-squares penalty
cost + w |P(z) − z|² would avoid the projection but only meets periodicity as w → ∞.)

**Starts.** The given start (a named gait or ``pattern`` + ``state`` + ``params``) is
first corrected to a periodic gait (Newton on the states, parameters held). ``starts``
adds more: an integer N draws N starts with every free parameter perturbed uniformly by up
to ±10 % and every free state by ±5 % (seeded, ``seed``), each corrected to a periodic
gait; or a list of mappings {state or parameter: value}. The best converged fit wins.

**Dimensional results.** Stride time and speed come out in model units and, with a leg
length l0, in seconds and m/s (t·sqrt(l0/g), v·sqrt(g l0), :mod:`gaitatlas.units`). The
leg length is ``leg_length`` [m] if given; otherwise 0.9 m (a typical human leg length)
for the shipped human walking data; otherwise the horse rule l0 = 0.135 m·mass^0.37 if
``mass`` [kg] is given; otherwise unknown (the dimensional values are then None). The
leg length at which the model's stride time equals the measured one,
l0 = g (T_s / T_model)², is always reported (``leg_length_from_stride_time_m``).

Units of the result: states as the model's section keys (docs/models.md §0; normalised),
parameters in the units of the model's parameter table (``param_units``), forces in body
weights M g.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import partial
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np
from scipy.optimize import minimize

from gaitatlas.gaits.nearest import NearestOptions, find_nearest
from gaitatlas.gaits.periodicity import (
    FD_STEP,
    free_unknowns,
    redundancy_basis,
    residual,
    residual_and_jacobian,
)
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.units import G, horse_leg_length, stride_to_si

from .averaging import StrideAverage
from .cost import DEFAULT_SAMPLES, GrfCost, ModelCurves

__all__ = [
    "FIT_STARTS",
    "FitOptions",
    "FitResult",
    "FitStart",
    "HUMAN_LEG_LENGTH",
    "METHODS",
    "fit_gait",
    "named_gait_starts",
    "resolve_leg_length",
    "resolve_start",
]

METHODS = ("SLSQP", "trust-constr", "ipopt")

#: typical human leg length [m] used for the shipped human walking data
HUMAN_LEG_LENGTH = 0.9
HUMAN_DATA_FILE = "human_walking_vgrf_one_foot.csv"

#: tolerance on the full periodicity residual max|P(z) − z| for a converged fit
PERIODIC_TOL = 1e-8


@dataclass(frozen=True)
class FitStart:
    """A named starting gait for fitting: pattern, section state, parameters, and the
    parameters freed by default."""

    pattern: str
    state: dict
    params: dict
    free_params: tuple[str, ...]
    doc: str = ""


def named_gait_starts(model, free_params: Sequence[str]) -> dict[str, FitStart]:
    """Fit starts from a model's named gaits (:meth:`Model.named_gaits`,
    :class:`~gaitatlas.gaits.named.NamedGait`), each with the section state in
    its pattern's keys and ``free_params`` freed by default; for a model's
    :meth:`~gaitatlas.models.base.Model.fit_starts`."""
    from gaitatlas.models import get_model

    m = get_model(model)
    layer = m.gait_layer()
    return {name: FitStart(g.pattern, g.guess(layer.get(g.pattern).keys), dict(g.params),
                           tuple(free_params), g.doc)
            for name, g in m.named_gaits().items()}


class _Starts(dict):
    """FIT_STARTS[model] → {gait name: FitStart}: the model's
    :meth:`~gaitatlas.models.base.Model.fit_starts`, asked on first use."""

    def __missing__(self, model):
        from gaitatlas.models import get_model

        val = dict(get_model(model).fit_starts())
        self[model] = val
        return val


FIT_STARTS: Mapping[str, dict[str, FitStart]] = _Starts()


def resolve_start(model: str, gait: str | None, pattern: str | None, state: Mapping | None,
                  params: Mapping | None) -> tuple[str, dict, dict, tuple[str, ...], str]:
    """(pattern, state, params, default free params, gait name) of a request."""
    params = dict(params or {})
    state = dict(state or {})
    if gait is not None and gait in FIT_STARTS[model]:
        st = FIT_STARTS[model][gait]
        full_params = {**st.params, **params}
        full_state = {**st.state, **state}
        pat = pattern or st.pattern
        return pat, full_state, full_params, st.free_params, gait, dict(st.params)
    if gait is not None and pattern is None:
        known = ", ".join(FIT_STARTS[model]) or "none"
        raise ParameterError(f"unknown gait {gait!r} for model {model}; known: {known} "
                             f"(or give a pattern and a state)")
    pat = pattern or gait
    if not state:
        raise ParameterError("a start state is needed with a pattern (no named gait given)")
    return pat, state, params, (), gait or pat, None


def resolve_leg_length(leg_length: float | None, mass: float | None,
                       data: StrideAverage) -> tuple[float | None, str]:
    """Leg length [m] for the dimensional results and where it came from (module doc)."""
    if leg_length is not None:
        if not (np.isfinite(leg_length) and leg_length > 0):
            raise ParameterError(f"leg length {leg_length!r} must be a positive number (m)")
        return float(leg_length), "given"
    if str(data.source).endswith(HUMAN_DATA_FILE):
        return HUMAN_LEG_LENGTH, f"typical human leg length ({HUMAN_LEG_LENGTH} m)"
    if mass is not None:
        return horse_leg_length(mass), "horse rule 0.135 m * mass^0.37"
    return None, "unknown (give a leg length or a mass)"


@dataclass
class FitResult:
    """Outcome of :func:`fit_gait` (units in the module doc)."""

    model: str
    gait: str
    pattern: str
    converged: bool
    message: str
    cost: float
    r2: dict[str, float]
    r2_mean: float
    state: dict[str, float]
    params: dict[str, float]
    param_units: dict[str, str]
    free_states: tuple[str, ...]
    free_params: tuple[str, ...]
    stride_time: float
    speed: float
    stride_time_s: float | None
    speed_m_s: float | None
    leg_length_m: float | None
    leg_length_source: str
    leg_length_from_stride_time_m: float
    measured_stride_time_s: float
    periodicity_residual: float
    method: str
    redundancy: str
    n_starts: int
    start_costs: list[float]
    iterations: int
    fit_time_s: float
    curves: ModelCurves = field(repr=False)
    data: StrideAverage = field(repr=False)
    match_stride_time: bool = False
    phase_offset: float | None = None
    problem: "FitProblem | None" = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """The JSON summary (``gaitatlas fit`` writes it to fit.json)."""
        return {
            "model": self.model,
            "gait": self.gait,
            "pattern": self.pattern,
            "converged": bool(self.converged),
            "message": self.message,
            "cost": float(self.cost),
            "r2": {k: float(v) for k, v in self.r2.items()},
            "r2_mean": float(self.r2_mean),
            "state": dict(self.state),
            "params": dict(self.params),
            "param_units": dict(self.param_units),
            "free_states": list(self.free_states),
            "free_params": list(self.free_params),
            "stride_time": self.stride_time,
            "speed": self.speed,
            "stride_time_s": self.stride_time_s,
            "speed_m_s": self.speed_m_s,
            "leg_length_m": self.leg_length_m,
            "leg_length_source": self.leg_length_source,
            "leg_length_from_stride_time_m": self.leg_length_from_stride_time_m,
            "measured_stride_time_s": self.measured_stride_time_s,
            "periodicity_residual": self.periodicity_residual,
            "method": self.method,
            "redundancy": self.redundancy,
            "match_stride_time": self.match_stride_time,
            "phase_offset": self.phase_offset,
            "n_starts": self.n_starts,
            "start_costs": [float(c) for c in self.start_costs],
            "iterations": self.iterations,
            "fit_time_s": self.fit_time_s,
            "data": {"source": str(self.data.source), "legs": list(self.data.legs),
                     "n_strides": int(self.data.n_strides),
                     "reference_leg": self.data.reference_leg,
                     "mirrored": list(self.data.mirrored)},
        }


class FitProblem:
    """Variables, cost and periodicity constraints of one fit (scaled variables).

    u = (free states in ``free_states`` order, free parameter groups); a group's value
    is that of its first member, the others move by the same change. The optimiser sees
    w = u / scale.
    """

    def __init__(self, pmap: PoincareMap, cost: GrfCost, z0, p0, free_states, free_params,
                 bounds: Mapping[str, tuple[float, float]] | None, redundancy: str,
                 fd_step: float, Q: np.ndarray | None = None,
                 stride_time_target: float | None = None, phase_offset: bool = False,
                 offset0: float = 0.0):
        self.pmap, self.gc = pmap, cost
        self.phase_offset = bool(phase_offset)
        self.offset0 = float(offset0)
        self.stride_time_target = stride_time_target
        self.z0 = np.array(z0, float)
        self.p0 = np.array(p0, float)
        unknowns = free_unknowns(pmap, tuple(free_states), free_params)
        self.free_states, self.free_params = unknowns.states, unknowns.params
        self.si = np.array(unknowns.state_idx, int)
        self.pi = unknowns.param_groups
        self.names = self.free_states + self.free_params + (
            ("phase_offset",) if self.phase_offset else ())
        self.n = len(self.names)
        if self.n == 0:
            raise ParameterError("nothing to fit: no free states and no free parameters")
        u0 = self.pack(self.z0, self.p0)
        self.scale = np.maximum(np.abs(u0), 0.1)
        lo = np.full(self.n, -np.inf)
        hi = np.full(self.n, np.inf)
        for col, idx in enumerate(self.pi, start=len(self.si)):
            for j in idx:
                par = pmap.spec.parameters[j]
                eps = 1e-9 * max(1.0, abs(self.p0[j]))
                off = self.p0[j] - self.p0[idx[0]]
                if np.isfinite(par.low):
                    lo[col] = max(lo[col], par.low - off + eps)
                if np.isfinite(par.high):
                    hi[col] = min(hi[col], par.high - off - eps)
        if self.phase_offset:
            lo[-1], hi[-1] = -0.25, 0.25
        for k, (a, b) in (bounds or {}).items():
            if k not in self.names:
                raise ParameterError(f"bounds for {k!r}, which is not a free state or parameter "
                                     f"({', '.join(self.names)})")
            a = -np.inf if a is None else float(a)
            b = np.inf if b is None else float(b)
            if not a < b:
                raise ParameterError(f"bounds for {k}: lower {a:g} must be below upper {b:g}")
            i = self.names.index(k)
            lo[i], hi[i] = max(lo[i], a), min(hi[i], b)
        self.lo, self.hi = lo, hi
        self.redundancy = redundancy
        self.fd_step = float(fd_step)
        self._cost_cache: dict[bytes, float] = {}
        self._con_cache: dict[bytes, tuple] = {}
        self.n_cost = 0
        self.bad_cost: float | None = None
        if Q is None:
            r, A = self.residual_and_jacobian(u0)
            if r is None:
                raise MapFailure(pmap.with_params(self.p0)(self.z0).outcome)
            Q = redundancy_basis(pmap, self.z0, A, redundancy, p=self.split(u0)[1])
        self.Q = Q

    # -- variables -------------------------------------------------------------------
    def pack(self, z, p, offset: float | None = None) -> np.ndarray:
        u = np.concatenate([np.asarray(z)[self.si], [p[idx[0]] for idx in self.pi]])
        if self.phase_offset:
            u = np.append(u, self.offset0 if offset is None else offset)
        return u

    def offset(self, u) -> float:
        """The phase offset (fraction of the stride): u's last value if it is free, else
        the fixed ``offset0``."""
        return float(u[-1]) if self.phase_offset else self.offset0

    def split(self, u) -> tuple[np.ndarray, np.ndarray]:
        z = self.z0.copy()
        p = self.p0.copy()
        z[self.si] = u[:len(self.si)]
        for v, idx in zip(u[len(self.si):len(self.si) + len(self.pi)], self.pi):
            p[idx] = self.p0[idx] - self.p0[idx[0]] + v
        return z, p

    def state_dict(self, z) -> dict[str, float]:
        return self.pmap.as_dict(z)

    def params_dict(self, p) -> dict[str, float]:
        return self.pmap.spec.params_dict(p)

    # -- cost ------------------------------------------------------------------------
    def curves(self, u) -> ModelCurves:
        z, p = self.split(u)
        return self.gc.curves(z, self.offset(u), p=p)

    def cost(self, u) -> float | None:
        """Cost at u, or None where the map fails."""
        key = np.asarray(u, float).tobytes()
        if key in self._cost_cache:
            return self._cost_cache[key]
        z, p = self.split(u)
        try:
            c = self.gc.cost(z, self.offset(u), p=p)
        except (MapFailure, ParameterError):
            c = None
        self.n_cost += 1
        if len(self._cost_cache) > 512:
            self._cost_cache.clear()
        self._cost_cache[key] = c
        return c

    def cost_or_penalty(self, u) -> float:
        c = self.cost(u)
        if c is None:
            return 10.0 * (self.bad_cost or 1.0)
        return c

    def cost_grad(self, u) -> np.ndarray:
        g = np.zeros(self.n)
        for i in range(self.n):
            h = self.fd_step * self.scale[i]
            up, um = u.copy(), u.copy()
            up[i] += h
            um[i] -= h
            cp, cm = self.cost(up), self.cost(um)
            c0 = self.cost(u)
            if cp is not None and cm is not None:
                g[i] = (cp - cm) / (2 * h)
            elif cp is not None and c0 is not None:
                g[i] = (cp - c0) / h
            elif cm is not None and c0 is not None:
                g[i] = (c0 - cm) / h
        return g

    # -- periodicity -----------------------------------------------------------------
    def residual_and_jacobian(self, u):
        """(P(z) − z, [∂/∂u]) at u, or (None, None) where the map fails."""
        key = np.asarray(u, float).tobytes()
        if key in self._con_cache:
            return self._con_cache[key]
        z, p = self.split(u)
        try:
            r, A = residual_and_jacobian(self.pmap, z, p, self.si, self.pi, FD_STEP)
            # the phase offset, if fitted, does not enter the periodicity equations
            out = (r, np.hstack([A, np.zeros((A.shape[0], self.n - A.shape[1]))]))
        except (MapFailure, ParameterError):
            out = (None, None)
        if len(self._con_cache) > 256:
            self._con_cache.clear()
        self._con_cache[key] = out
        return out

    def stride_time(self, u) -> float | None:
        """Full-stride time of the map from u (model units), None where it fails."""
        z, p = self.split(u)
        r = self.pmap.with_params(p)(z)
        if not r.outcome.ok:
            return None
        return r.time * (2 if self.pmap.pattern.half_stride else 1)

    def _time_row(self, u):
        T = self.stride_time(u)
        if T is None:
            return None, None
        g = np.zeros(self.n)
        for i in range(self.n):
            h = 1e-6 * self.scale[i]
            up, um = u.copy(), u.copy()
            up[i] += h
            um[i] -= h
            tp, tm = self.stride_time(up), self.stride_time(um)
            if tp is None or tm is None:
                return None, None
            g[i] = (tp - tm) / (2 * h)
        T0 = self.stride_time_target
        return (T - T0) / T0, g / T0

    @property
    def n_constraints(self) -> int:
        return self.Q.shape[1] + (self.stride_time_target is not None)

    def constraint(self, u) -> np.ndarray:
        r, _ = self.residual_and_jacobian(u)
        if r is None:
            return np.ones(self.n_constraints)
        c = self.Q.T @ r
        if self.stride_time_target is not None:
            t = self._time_value(u)
            c = np.append(c, 1.0 if t is None else t)
        return c

    def _time_value(self, u):
        T = self.stride_time(u)
        if T is None:
            return None
        return (T - self.stride_time_target) / self.stride_time_target

    def constraint_jac(self, u) -> np.ndarray:
        r, A = self.residual_and_jacobian(u)
        if r is None:
            return np.zeros((self.n_constraints, self.n))
        B = self.Q.T @ A
        if self.stride_time_target is not None:
            _, g = self._time_row(u)
            B = np.vstack([B, np.zeros(self.n) if g is None else g])
        return B

    def full_residual(self, u) -> float:
        z, p = self.split(u)
        try:
            return float(np.max(np.abs(residual(self.pmap, z, p))))
        except (MapFailure, ParameterError):
            return float("inf")

    # -- optimisation ----------------------------------------------------------------
    def optimise(self, u0, method: str = "SLSQP", maxiter: int = 200, ftol: float = 1e-12):
        """Minimise the cost from u0 under the projected periodicity constraints.

        Returns (u, success, message, iterations).
        """
        u0 = np.clip(np.asarray(u0, float), self.lo, self.hi)
        c0 = self.cost(u0)
        if c0 is None:
            z, p = self.split(u0)
            raise MapFailure(self.pmap.with_params(p)(z).outcome)
        self.bad_cost = c0
        fs = 1.0 / max(c0, 1e-12)            # objective scaled to 1 at the start
        sc = self.scale

        def f(w):
            return fs * self.cost_or_penalty(w * sc)

        def df(w):
            return fs * self.cost_grad(w * sc) * sc

        def c(w):
            return self.constraint(w * sc)

        def dc(w):
            return self.constraint_jac(w * sc) * sc[None, :]

        w0 = u0 / sc
        bnds = [(lo / s if np.isfinite(lo) else None, hi / s if np.isfinite(hi) else None)
                for lo, hi, s in zip(self.lo, self.hi, sc)]
        m = method.lower()
        if m == "slsqp":
            res = minimize(f, w0, jac=df, method="SLSQP", bounds=bnds,
                           constraints=[{"type": "eq", "fun": c, "jac": dc}],
                           options={"maxiter": maxiter, "ftol": ftol})
            return res.x * sc, bool(res.success), str(res.message), int(res.nit)
        if m == "trust-constr":
            from scipy.optimize import Bounds, NonlinearConstraint

            lo = np.array([b[0] if b[0] is not None else -np.inf for b in bnds])
            hi = np.array([b[1] if b[1] is not None else np.inf for b in bnds])
            from scipy.optimize import BFGS

            import warnings

            with warnings.catch_warnings():
                # BFGS updates with a zero step near the end are harmless
                warnings.filterwarnings("ignore", message="delta_grad == 0.0")
                res = minimize(f, w0, jac=df, method="trust-constr", hess=BFGS(),
                               bounds=Bounds(lo, hi),
                               constraints=[NonlinearConstraint(c, 0.0, 0.0, jac=dc,
                                                                hess=BFGS())],
                               options={"maxiter": maxiter * 5, "gtol": 1e-9, "xtol": 1e-12})
            ok = bool(res.success) or res.status in (1, 2)
            return res.x * sc, ok, str(res.message), int(res.nit)
        if m == "ipopt":
            try:
                from cyipopt import minimize_ipopt
            except ImportError:
                raise ParameterError("method 'ipopt' needs the cyipopt package "
                                     "(pip install cyipopt); use SLSQP or trust-constr") from None
            res = minimize_ipopt(f, w0, jac=df, bounds=bnds,
                                 constraints=[{"type": "eq", "fun": c, "jac": dc}],
                                 options={"max_iter": maxiter, "tol": 1e-10,
                                          "hessian_approximation": "limited-memory",
                                          "print_level": 0})
            return res.x * sc, bool(res.success), str(res.message), int(getattr(res, "nit", 0))
        raise ParameterError(f"method {method!r} must be one of {', '.join(METHODS)}")


def _periodic_start(pmap: PoincareMap, state: Mapping[str, float], p, tol: float = 1e-9,
                    from_params: np.ndarray | None = None):
    """Newton-correct a start to a periodic gait (states only, parameters ``p`` held).

    If that fails and ``from_params`` (parameters at which ``state`` is a good start, e.g.
    a named gait's) is given, walk the parameters from there to ``p`` in steps,
    correcting the state at each (natural-parameter continuation, steps halved on
    failure). Returns z or raises :class:`_StartError`.
    """
    target = np.asarray(p, float)

    def correct(st, at):
        try:
            gait, _ = find_nearest(pmap.spec.name, pmap.pattern.name, st,
                                   options=NearestOptions(free_params=(), tol=tol),
                                   pmap=pmap.with_params(at))
        except (MapFailure, ParameterError) as exc:
            return None, str(exc)
        if not gait.solution.converged:
            return None, f"{gait.solution.reason}, residual {gait.solution.residual:.2g}"
        return np.array(gait.z, float), ""

    z, why = correct(state, target)
    if z is not None or from_params is None or np.allclose(from_params, target):
        if z is None:
            raise _StartError(f"the start is not near a periodic gait ({why})")
        return z
    p_from = np.asarray(from_params, float)
    z, why = correct(state, p_from)
    if z is None:
        raise _StartError(f"the start is not near a periodic gait ({why})")
    s, ds = 0.0, 0.25
    while s < 1.0 and ds > 1e-3:
        s_new = min(1.0, s + ds)
        zn, why = correct(pmap.as_dict(z), p_from + s_new * (target - p_from))
        if zn is None:
            ds /= 2
            continue
        z, s = zn, s_new
        ds = min(0.5, ds * 1.5)
    if s < 1.0:
        raise _StartError(f"no periodic gait found on the way from the named gait's "
                          f"parameters to the requested ones (stopped at {s:.0%}: {why})")
    return z


class _StartError(RuntimeError):
    """A start that is not near a periodic gait."""
    pass


def _polish(prob: FitProblem, u) -> tuple[np.ndarray, float]:
    """Newton on the free states with the parameters of u held: the exact periodic gait
    (kept only if it lowers the full periodicity residual)."""
    z, p = prob.split(u)
    pm = prob.pmap.with_params(p)
    res0 = prob.full_residual(u)
    try:
        gait, _ = find_nearest(pm.spec.name, pm.pattern.name, pm.as_dict(z),
                               options=NearestOptions(free_states=prob.free_states,
                                                      free_params=(), tol=1e-10),
                               pmap=pm)
    except (MapFailure, ParameterError):
        return u, res0
    un = u.copy()
    un[:len(prob.si)] = np.asarray(gait.z, float)[prob.si]
    res = prob.full_residual(un)
    return (un, res) if res < res0 else (u, res0)


def _random_starts(rng, prob: FitProblem, z0, p0, n: int) -> list[dict]:
    out = []
    for _ in range(n):
        d = {}
        for k in prob.free_states:
            v = z0[prob.pmap.keys.index(k)]
            d[k] = v * (1 + rng.uniform(-0.05, 0.05)) if abs(v) > 1e-3 else v + rng.uniform(-0.005, 0.005)
        for k, idx in zip(prob.free_params, prob.pi):
            v = p0[idx[0]]
            d[k] = v * (1 + rng.uniform(-0.10, 0.10))
        out.append(d)
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass(frozen=True)
class FitOptions:
    """The knobs of :func:`fit_gait` (validated on construction).

    The start: ``pattern`` (with ``state``, when the gait given to :func:`fit_gait` is
    no named start, or to change a named start's pattern), ``state``/``params`` override
    the named start's values.
    What is fitted: ``free_states`` (None: all section coordinates), ``free_params``
    (None: the named start's; ``biped_slip``: k_leg, alpha0; ``biped``: k_leg,
    omega_swing; quadrupeds: k_H, k_F, alpha_H, alpha_F; a parameter group name moves
    all its members), ``bounds`` {name: (lo, hi)} on free states/parameters (parameters
    also stay inside the model's ranges).
    The search: ``starts`` (a number of random starts around the given one, drawn with
    ``seed``, or a list of {name: value} starts), ``method`` (:data:`METHODS`),
    ``redundancy`` (``"energy"``, ``"svd"``, ``"none"``), ``maxiter``, ``fd_step``.
    The data side: ``leg_length`` [m] / ``mass`` [kg] (module doc), ``leg_map`` {model
    leg: data leg}, ``align`` (``"threshold"`` or ``"touchdown"``), ``n_samples``.
    ``match_stride_time`` adds the equality constraint T_model·sqrt(l0/g) = the measured
    mean stride time (needs a leg length, see the module doc); default (None): on when
    the leg length is known. The cost alone compares force shapes on normalised time and
    leaves the time scale free, and along that direction it is nearly flat (a stiffer,
    faster gait of the same shape), so without the stride time the fitted parameters
    are poorly determined.
    ``phase_offset=True`` frees a shift of the model stride against the data's stride
    start (a fraction of the stride, within ±0.25, starting at the threshold
    alignment), for data whose touch-down detection is biased (noise at the threshold).
    """

    pattern: str | None = None
    state: Mapping[str, float] | None = None
    params: Mapping[str, float] | None = None
    free_states: Sequence[str] | None = None
    free_params: Sequence[str] | None = None
    bounds: Mapping[str, tuple[float | None, float | None]] | None = None
    starts: int | Sequence[Mapping[str, float]] = 0
    seed: int = 0
    method: str = "SLSQP"
    leg_length: float | None = None
    mass: float | None = None
    leg_map: Mapping[str, str] | None = None
    align: str = "threshold"
    redundancy: str = "energy"
    n_samples: int = DEFAULT_SAMPLES
    maxiter: int = 200
    fd_step: float = FD_STEP
    match_stride_time: bool | None = None
    phase_offset: bool = False

    def __post_init__(self):
        put = partial(object.__setattr__, self)
        for name in ("state", "params", "bounds", "leg_map"):
            v = getattr(self, name)
            if v is not None:
                if not isinstance(v, Mapping):
                    raise ParameterError(f"{name} must be a mapping {{name: value}}, got {v!r}")
                put(name, MappingProxyType(dict(v)))
        for name in ("free_states", "free_params"):
            v = getattr(self, name)
            if v is not None:
                if isinstance(v, str):
                    raise ParameterError(f"{name} must be a sequence of names, got the "
                                         f"string {v!r}")
                put(name, tuple(v))
        for k, ab in (self.bounds or {}).items():
            a, b = ab
            a = -np.inf if a is None else float(a)
            b = np.inf if b is None else float(b)
            if not a < b:
                raise ParameterError(f"bounds for {k}: lower {a:g} must be below upper {b:g}")
        if isinstance(self.starts, (int, np.integer)) and not isinstance(self.starts, bool):
            if self.starts < 0:
                raise ParameterError(f"starts={self.starts} must be an integer >= 0 or a "
                                     "list of starts")
        elif isinstance(self.starts, (str, Mapping)) or not isinstance(self.starts, Sequence):
            raise ParameterError(f"starts={self.starts!r} must be an integer >= 0 or a list "
                                 "of starts")
        else:
            put("starts", tuple(MappingProxyType(dict(d)) for d in self.starts))
        if not isinstance(self.seed, (int, np.integer)):
            raise ParameterError(f"seed={self.seed!r} must be an integer")
        if not (isinstance(self.method, str) and self.method.lower() in
                [m.lower() for m in METHODS]):
            raise ParameterError(f"method {self.method!r} must be one of {', '.join(METHODS)}")
        if self.leg_length is not None and not (_is_number(self.leg_length)
                                                and np.isfinite(self.leg_length)
                                                and self.leg_length > 0):
            raise ParameterError(f"leg length {self.leg_length!r} must be a positive "
                                 "number (m)")
        if self.mass is not None and not (_is_number(self.mass) and np.isfinite(self.mass)
                                          and self.mass > 0):
            raise ParameterError(f"mass {self.mass!r} must be a positive number (kg)")
        if self.align not in ("threshold", "touchdown"):
            raise ParameterError(f"align={self.align!r} must be 'threshold' or 'touchdown'")
        if self.redundancy not in ("energy", "svd", "none"):
            raise ParameterError(f"redundancy={self.redundancy!r} must be 'energy', 'svd' or "
                                 "'none'")
        if not (_is_number(self.n_samples) and int(self.n_samples) == self.n_samples
                and self.n_samples >= 100):
            raise ParameterError(f"n_samples={self.n_samples} must be an integer >= 100")
        if not (isinstance(self.maxiter, (int, np.integer)) and self.maxiter >= 1):
            raise ParameterError(f"maxiter={self.maxiter!r} must be an integer >= 1")
        if not (_is_number(self.fd_step) and 1e-12 < self.fd_step < 0.1):
            raise ParameterError(f"fd_step={self.fd_step!r} must be in (1e-12, 0.1)")
        if self.match_stride_time not in (None, True, False):
            raise ParameterError(f"match_stride_time={self.match_stride_time!r} must be "
                                 "True, False or None")
        if self.phase_offset not in (True, False):
            raise ParameterError(f"phase_offset={self.phase_offset!r} must be True or False")


def fit_gait(
    model: str,
    data: StrideAverage,
    gait: str | None = None,
    options: FitOptions = FitOptions(),
) -> FitResult:
    """Fit a periodic gait of ``model`` to the mean stride ``data`` (see the module doc).

    ``gait``: a named start (:data:`FIT_STARTS`: ``biped_slip`` walk/run, the quadrupeds'
    trot/pace/walk/bound/gallop/tolt, the ``biped``'s walk) or, with ``options.state``, a
    pattern name. ``options`` (:class:`FitOptions`): the start's overrides, what is
    free, the optimiser and the data side (leg length, leg map, alignment).
    """
    o = options
    pattern, state, params = o.pattern, o.state, o.params
    free_states, free_params, bounds = o.free_states, o.free_params, o.bounds
    starts, seed, method, redundancy = o.starts, o.seed, o.method, o.redundancy
    leg_length, mass, leg_map, align = o.leg_length, o.mass, o.leg_map, o.align
    n_samples, maxiter, fd_step = o.n_samples, o.maxiter, o.fd_step
    match_stride_time, phase_offset = o.match_stride_time, o.phase_offset
    if method.lower() == "ipopt":
        try:
            import cyipopt  # noqa: F401
        except ImportError:
            raise ParameterError("method 'ipopt' needs the cyipopt package "
                                 "(pip install cyipopt); use SLSQP or trust-constr") from None
    t_start = time.perf_counter()
    pat, st, par, default_free, gait_name, named_par = resolve_start(model, gait, pattern,
                                                                     state, params)
    pmap = PoincareMap(model, pat, par)
    missing = [k for k in pmap.keys if k not in st]
    if missing:
        raise ParameterError(f"the start state lacks {', '.join(missing)} (pattern "
                             f"{pmap.pattern.name} needs {', '.join(pmap.keys)})")
    extra = sorted(set(st) - set(pmap.keys))
    if extra:
        raise ParameterError(f"the start state has {', '.join(extra)}, which pattern "
                             f"{pmap.pattern.name} does not use ({', '.join(pmap.keys)})")
    l0, l0_source = resolve_leg_length(leg_length, mass, data)
    gc = GrfCost(pmap, data, leg_map=leg_map, align=align, n_samples=n_samples)
    T_target = None
    if match_stride_time is None:
        match_stride_time = l0 is not None
    if match_stride_time:
        if l0 is None:
            raise ParameterError("matching the stride time needs a leg length (give the leg "
                                 "length or the mass)")
        T_target = float(data.stride_time_mean) / math.sqrt(l0 / G)
    fs = tuple(pmap.keys) if free_states is None else tuple(free_states)
    fp = tuple(default_free) if free_params is None else tuple(free_params)
    p_base = pmap.p.copy()
    try:
        z0 = _periodic_start(pmap, st, p_base, from_params=None if named_par is None
                             else pmap.spec.params(named_par))
    except _StartError as exc:
        raise ParameterError(f"{model} {gait_name}: {exc}") from None
    prob = FitProblem(pmap, gc, z0, p_base, fs, fp, bounds, redundancy, fd_step,
                      stride_time_target=T_target, phase_offset=phase_offset)

    # the list of starts: the corrected given start, then the extra ones
    start_list: list[tuple[np.ndarray, np.ndarray]] = [(z0, p_base.copy())]
    extra_starts = (_random_starts(np.random.default_rng(seed), prob, z0, p_base, starts)
                    if isinstance(starts, (int, np.integer)) else list(starts))
    for d in extra_starts:
        unknown = set(d) - set(pmap.keys) - set(prob.free_params) - set(pmap.spec.parameter_names)
        if unknown:
            raise ParameterError(f"start has unknown key(s) {', '.join(sorted(unknown))}")
        u = prob.pack(z0, p_base)
        for k, v in d.items():
            if k in prob.names:
                u[prob.names.index(k)] = float(v)
        z, p = prob.split(u)
        for k, v in d.items():
            if k in pmap.keys and k not in prob.names:
                z[pmap.keys.index(k)] = float(v)
        try:
            zs = _periodic_start(pmap, pmap.as_dict(z), p)
        except (_StartError, MapFailure, ParameterError):
            continue
        start_list.append((zs, p.copy()))

    best = None
    costs: list[float] = []
    for zs, ps in start_list:
        u0 = prob.pack(zs, ps)
        # non-free states must be those of the base problem: rebuild with this start
        sub = FitProblem(pmap, gc, zs, ps, prob.free_states, prob.free_params, bounds,
                         redundancy, fd_step, Q=prob.Q, stride_time_target=T_target,
                         phase_offset=phase_offset)
        sub.lo, sub.hi = prob.lo.copy(), prob.hi.copy()
        try:
            u, ok, msg, nit = sub.optimise(u0, method=method, maxiter=maxiter)
        except MapFailure as exc:
            costs.append(float("nan"))
            continue
        u, res = _polish(sub, u)
        c = sub.cost(u)
        if c is None:
            costs.append(float("nan"))
            continue
        costs.append(float(c))
        conv = bool(ok and res <= PERIODIC_TOL)
        cand = (not conv, c, u, sub, conv, msg, nit, res)
        if best is None or (cand[0], cand[1]) < (best[0], best[1]):
            best = cand
    if best is None:
        raise ParameterError(f"{model} {gait_name}: every start failed (the map is undefined "
                             "along the optimisation)")
    _, c, u, sub, conv, msg, nit, res = best
    curves = sub.curves(u)
    z, p = sub.split(u)
    r2 = gc.r2(curves)
    T, v = curves.stride_time, curves.speed
    if l0 is not None:
        T_s, v_ms = stride_to_si(T, v, l0)
    else:
        T_s = v_ms = None
    l_from_T = G * (data.stride_time_mean / T) ** 2
    units = {q.name: q.unit for q in pmap.spec.parameters}
    message = msg if conv else (msg if res <= PERIODIC_TOL else
                                f"{msg}; periodicity residual {res:.2g} above {PERIODIC_TOL:g}")
    return FitResult(
        model=pmap.spec.name, gait=gait_name, pattern=pmap.pattern.name, converged=conv,
        message=message, cost=float(c), r2=r2, r2_mean=float(np.mean(list(r2.values()))),
        state=pmap.as_dict(z), params=pmap.spec.params_dict(p), param_units=units,
        free_states=sub.free_states, free_params=sub.free_params,
        stride_time=float(T), speed=float(v),
        stride_time_s=None if T_s is None else float(T_s),
        speed_m_s=None if v_ms is None else float(v_ms),
        leg_length_m=l0, leg_length_source=l0_source,
        leg_length_from_stride_time_m=float(l_from_T),
        measured_stride_time_s=float(data.stride_time_mean),
        periodicity_residual=float(res), method=method, redundancy=redundancy,
        n_starts=len(start_list), start_costs=costs, iterations=int(nit),
        fit_time_s=time.perf_counter() - t_start, curves=curves, data=data,
        match_stride_time=bool(match_stride_time),
        phase_offset=sub.offset(u) if phase_offset else None, problem=sub,
    )
