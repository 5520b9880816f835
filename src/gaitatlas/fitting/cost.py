"""The fitting cost: measured versus model vertical ground reaction force per leg.

For a mean stride of measured forces (a :class:`~gaitatlas.fitting.StrideAverage` in body
weights on normalised stride time φ = t/T ∈ [0, 1]) and a model gait through section
state z with parameters p,

    cost(z, p) = Σ_legs ∫₀¹ (F_model,leg(φ) − F_data,leg(φ))² dφ          [(M g)²]

by the trapezoid rule on the data's phase grid, and per leg

    R²_leg = 1 − SS_res / SS_tot,  SS_res = ∫ (F_model − F_data)² dφ,
                                   SS_tot = ∫ (F_data − F̄_data)² dφ,

with F̄_data the leg's stride mean (same trapezoid weights).

**Model stride.** One map application from z is integrated with dense output (about
``n_samples`` samples per full stride plus the states just before and after every
event). For a half-stride pattern (symmetric gaits, docs/models.md M6) the second half of the
stride is the first half relabelled: F_leg(t) = F_twin(leg)(t − T/2) for t ∈ [T/2, T),
with twin l↔r, LH↔RH, LF↔RF, and T = twice the half-stride time. On a periodic gait this
is exact; off it (during an optimisation, before the periodicity constraints are met) it
is the force the symmetric gait would have. The twin of a leg is the model's
``contralateral`` leg (:attr:`gaitatlas.models.base.Model.contralateral`). For a full-stride pattern the stride is the
map's trajectory itself.

**Alignment.** Measured strides start at the touch-down of the data's reference leg, as
the data layer detects it: the upward crossing of a force threshold (by default 5 % of
that leg's peak). The model stride is rotated so that the model leg mapped to the
reference leg crosses the *same* threshold (in body weights; it is the data's mean
reference-leg force at φ = 0, since every measured stride starts exactly at the crossing)
upward at φ = 0 (``align="threshold"``, the default). The threshold-crossing delay is then
the same in model and data, and a model fitted to its own forces is recovered without a
phase bias. ``align="touchdown"`` uses the model's exact touch-down event instead. If the
aligned leg crosses the threshold more than once per stride (several stances), the
crossing giving the lowest cost is used. For the ``biped`` the section is the right
touch-down, so with the data's reference leg ``r`` the model stride starts near the
section; for ``biped_slip`` (mid-stance section) and the quadrupeds (RF lift-off) it
starts at the aligned leg's touch-down inside the stride.

**Legs.** Model legs are matched to data legs by name (``l``, ``r``; ``LH``, ``RH``,
``LF``, ``RF``), or by ``leg_map`` {model leg: data leg}. Data legs without a model leg are
an error; model legs without data are left out of the cost.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.hybrid.model import ParameterError

from .averaging import StrideAverage
from .errors import GrfDataError

__all__ = [
    "DEFAULT_SAMPLES",
    "GrfCost",
    "ModelCurves",
    "model_legs",
    "model_stride",
    "model_twins",
    "r_squared",
    "stride_cost",
]

#: dense samples per full model stride
DEFAULT_SAMPLES = 2000


def model_legs(pmap: PoincareMap) -> tuple[str, ...]:
    """Leg names of the model (from its ``phase_<leg>`` discrete states)."""
    return tuple(n[len("phase_"):] for n in pmap.spec.discrete_names if n.startswith("phase_"))


def model_twins(pmap: PoincareMap) -> dict[str, str]:
    """The contralateral leg of each model leg (the model's ``contralateral``): the leg
    that does the same half a stride later in a half-stride (relabelled) pattern."""
    from gaitatlas.models import get_model

    twins = dict(get_model(pmap.spec.name).contralateral)
    missing = [leg for leg in model_legs(pmap) if leg not in twins]
    if missing:
        raise ParameterError(f"model {pmap.spec.name} declares no contralateral leg of "
                             f"{', '.join(missing)} (Model.contralateral), which the "
                             f"half-stride pattern {pmap.pattern.name} needs")
    return twins


def _weights(phase: np.ndarray) -> np.ndarray:
    """Trapezoid weights on ``phase`` (they sum to phase[-1] − phase[0])."""
    d = np.diff(phase)
    w = np.zeros(phase.size)
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


def stride_cost(model: np.ndarray, data: np.ndarray, phase: np.ndarray) -> float:
    """Σ_legs ∫ (model − data)² dφ by the trapezoid rule; arrays (n_legs, N)."""
    w = _weights(np.asarray(phase, float))
    return float(np.sum(((np.asarray(model) - np.asarray(data)) ** 2) @ w))


def r_squared(model: np.ndarray, data: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """R² per leg, 1 − SS_res/SS_tot with trapezoid weights; arrays (n_legs, N)."""
    w = _weights(np.asarray(phase, float))
    data = np.atleast_2d(data)
    model = np.atleast_2d(model)
    mean = (data @ w) / w.sum()
    ss_res = ((model - data) ** 2) @ w
    ss_tot = ((data - mean[:, None]) ** 2) @ w
    return 1.0 - ss_res / ss_tot


@dataclass(frozen=True)
class ModelCurves:
    """Model forces of one gait on the data's phase grid, and the stride they come from.

    ``forces`` (n_legs, N) in body weights on ``phase``, rows in the order of ``legs``
    (data leg names; ``model_legs`` the matching model legs). ``stride_time``,
    ``stride_length``, ``speed`` in model units (sqrt(l0/g), l0, sqrt(g l0)).
    ``shift`` is the model time [sqrt(l0/g)] after the section at which φ = 0 lies.
    ``t``/``grf`` the dense full-stride samples (times from the section, forces per
    model leg in ``model_legs`` order) for plotting.
    """

    phase: np.ndarray
    legs: tuple[str, ...]
    model_legs: tuple[str, ...]
    forces: np.ndarray
    stride_time: float
    stride_length: float
    shift: float
    t: np.ndarray = field(repr=False)
    grf: np.ndarray = field(repr=False)

    @property
    def speed(self) -> float:
        return self.stride_length / self.stride_time

    def curve(self, leg: str) -> np.ndarray:
        return self.forces[self.legs.index(leg)]


def model_stride(pmap: PoincareMap, z, n_samples: int = DEFAULT_SAMPLES, module=None,
                 twins: Mapping[str, str] | None = None):
    """Dense samples of one full model stride from section state z (parameters ``pmap.p``;
    another parameter set: ``pmap.with_params(p)``).

    Returns (t, grf, T, L): times from the section (the states just before and after each
    event included), vertical force per model leg (:func:`model_legs` order) in body
    weights, stride time and length. A half-stride pattern's second half is the first
    relabelled (module doc; ``twins`` default: :func:`model_twins`). Raises
    :class:`MapFailure` where the map is undefined.
    """
    z = np.asarray(z, float)
    mod = module or importlib.import_module(pmap.spec.module)
    legs = model_legs(pmap)
    r = pmap(z)
    if not r.outcome.ok:
        raise MapFailure(r.outcome)
    half = pmap.pattern.half_stride
    dt = r.time * (2 if half else 1) / n_samples
    tr = pmap.trajectory(z, dt_out=dt)
    if not tr.outcome.ok:
        raise MapFailure(tr.outcome)
    grf = np.zeros((tr.t.size, len(legs)))
    vg = mod.vertical_grf
    p = pmap.p
    ys, zs = tr.y, tr.z
    for k in range(tr.t.size):
        vg(ys[k], zs[k], p, grf[k])          # each row is written in place
    if not half:
        return tr.t, grf, r.time, r.length
    twins = model_twins(pmap) if twins is None else twins
    twin = [legs.index(twins[leg]) for leg in legs]
    return (np.concatenate([tr.t, tr.t + r.time]), np.concatenate([grf, grf[:, twin]]),
            2 * r.time, 2 * r.length)


class GrfCost:
    """The cost of a model gait against a measured mean stride (see the module doc).

    ``GrfCost(pmap, data)``; ``cost(z, p=p)`` / ``curves(z, p=p)`` at parameters ``p``
    (default: ``pmap.p``; ``pmap`` is never changed). Raises :class:`MapFailure` where
    the map is undefined.
    """

    def __init__(
        self,
        pmap: PoincareMap,
        data: StrideAverage,
        *,
        leg_map: Mapping[str, str] | None = None,
        align: str = "threshold",
        n_samples: int = DEFAULT_SAMPLES,
    ):
        if data.units != "bw":
            raise GrfDataError(data.source, "forces are not normalised to body weight; "
                                            "use stride_average(..., normalise=True)")
        if align not in ("threshold", "touchdown"):
            raise ParameterError(f"align={align!r} must be 'threshold' or 'touchdown'")
        if not (int(n_samples) == n_samples and n_samples >= 100):
            raise ParameterError(f"n_samples={n_samples} must be an integer >= 100")
        self.pmap, self.data, self.align, self.n_samples = pmap, data, align, int(n_samples)
        self.module = importlib.import_module(pmap.spec.module)
        self.all_model_legs = model_legs(pmap)
        self.twins = model_twins(pmap) if pmap.pattern.half_stride else {}
        mapping = dict(leg_map) if leg_map else {leg: leg for leg in self.all_model_legs
                                                 if leg in data.legs}
        for m, d in mapping.items():
            if m not in self.all_model_legs:
                raise ParameterError(f"leg_map: {m!r} is not a leg of model {pmap.spec.name} "
                                     f"(legs: {', '.join(self.all_model_legs)})")
            if d not in data.legs:
                raise GrfDataError(data.source, f"leg_map: no data leg {d!r}; "
                                                f"legs are {', '.join(data.legs)}")
        unmatched = [d for d in data.legs if d not in mapping.values()]
        if unmatched:
            raise GrfDataError(
                data.source,
                f"data leg(s) {', '.join(unmatched)} match no leg of model {pmap.spec.name} "
                f"(legs: {', '.join(self.all_model_legs)}); name the columns after the model's "
                f"legs or pass leg_map")
        if data.reference_leg not in mapping.values():
            raise GrfDataError(data.source, f"the reference leg {data.reference_leg!r} has no "
                                            "model leg")
        self.leg_map = mapping
        self.model_order = tuple(m for m in self.all_model_legs if m in mapping)
        self.data_order = tuple(mapping[m] for m in self.model_order)
        self.data_rows = np.array([data.index(d) for d in self.data_order])
        self.target = np.asarray(data.mean)[self.data_rows]
        self.phase = np.asarray(data.phase, float)
        self.weights = _weights(self.phase)
        inv = {d: m for m, d in mapping.items()}
        self.align_leg = inv[data.reference_leg]
        ref = np.asarray(data.curve(data.reference_leg))
        thr = float(ref[0])
        self.threshold = thr if (align == "threshold" and 0.0 < thr < 0.5 * ref.max()) else 0.0

    # -- the model stride ------------------------------------------------------------
    def _map(self, p) -> PoincareMap:
        return self.pmap if p is None else self.pmap.with_params(p)

    def stride(self, z, p=None) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Dense samples of one full stride from z: (t, grf (n, n_model_legs), T, L)."""
        return model_stride(self._map(p), z, self.n_samples, self.module, self.twins)

    def _crossings(self, t, f, T) -> list[float]:
        """Upward crossings of the threshold by force f(t) over one period (times in [0, T))."""
        thr = self.threshold
        if thr <= 0.0:
            return []
        a, b = f[:-1], f[1:]
        idx = np.flatnonzero((a < thr) & (b >= thr))
        out = []
        for k in idx:
            dtk = t[k + 1] - t[k]
            frac = 0.0 if dtk <= 0 or b[k] == a[k] else (thr - a[k]) / (b[k] - a[k])
            out.append(float((t[k] + frac * dtk) % T))
        # wrap-around crossing between the last and the first sample
        if f[-1] < thr <= f[0] and not idx.size:
            out.append(0.0)
        return out

    def _touchdowns(self, z, T, pm: PoincareMap) -> list[float]:
        tr = pm.trajectory(z, dt_out=0.0)
        leg = self.align_leg
        half = pm.pattern.half_stride
        th = T / 2 if half else T
        out = [e.t % T for e in tr.events if e.name == f"touchdown_{leg}"]
        if half:
            twin = self.twins[leg]
            out += [(e.t + th) % T for e in tr.events if e.name == f"touchdown_{twin}"]
        # a stance leg at the section whose touch-down is the section (the biped's r)
        if not out:
            sec = getattr(pm.pattern, "section_touchdown_leg", None)
            if sec == leg:
                out = [0.0]
        return out

    def curves(self, z, offset: float = 0.0, p=None) -> ModelCurves:
        """Model forces on the data grid for the gait through z at parameters ``p``
        (default: ``pmap.p``).

        ``offset`` (a fraction of the stride) moves the model's φ = 0 from the aligned
        start t0 to t0 + offset·T (the fits' optional free phase offset).
        """
        z = np.asarray(z, float)
        pm = self._map(p)
        t, g, T, L = model_stride(pm, z, self.n_samples, self.module, self.twins)
        cols = [self.all_model_legs.index(m) for m in self.model_order]
        ia = self.all_model_legs.index(self.align_leg)
        starts = self._crossings(t, g[:, ia], T) if self.threshold > 0 else []
        if not starts:
            starts = self._touchdowns(z, T, pm)
        if not starts:
            raise _no_touchdown(self.align_leg)
        # periodic extension over three strides for interpolation at t0 + (φ + offset) T
        tt = np.concatenate([t - T, t, t + T])
        gg = np.concatenate([g, g, g])
        best = None
        for t0 in starts:
            t0 = t0 + float(offset) * T
            tq = t0 + self.phase * T
            tq = np.clip(tq, tt[0], tt[-1])
            F = np.stack([np.interp(tq, tt, gg[:, c]) for c in cols])
            c = float(np.sum(((F - self.target) ** 2) @ self.weights))
            if best is None or c < best[0]:
                best = (c, t0, F)
        _, t0, F = best
        return ModelCurves(self.phase, self.data_order, self.model_order, F, T, L, t0, t, g)

    def cost(self, z, offset: float = 0.0, p=None) -> float:
        c = self.curves(z, offset, p)
        return stride_cost(c.forces, self.target, self.phase)

    def r2(self, curves: ModelCurves) -> dict[str, float]:
        vals = r_squared(curves.forces, self.target, self.phase)
        return {leg: float(v) for leg, v in zip(self.data_order, vals)}


def _no_touchdown(leg: str) -> MapFailure:
    from gaitatlas.hybrid.status import MODEL_FAILURE, Outcome

    return MapFailure(Outcome(MODEL_FAILURE, f"the model leg {leg} never touches down in the "
                                             "stride, so the stride cannot be aligned"))
