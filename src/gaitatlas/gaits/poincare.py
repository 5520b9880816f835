"""Poincaré (stride) maps of a model's footfall patterns (docs/models.md M4; the
biped's sections B7, B8)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from gaitatlas.hybrid.compile import load_kernel
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import check_tolerances, model_spec
from gaitatlas.hybrid.warmup import await_entry
from gaitatlas.hybrid.status import (
    BAD_START,
    ENGINE_REASONS,
    MODEL_FAILURE,
    Outcome,
)
from gaitatlas.hybrid.trajectory import Event, Trajectory
from gaitatlas.models import default_model

from .patterns import Pattern, gait_layer


#: the most trajectory samples one map's recording may allocate
MAX_SAMPLES = 5e7


class MapFailure(RuntimeError):
    """A map evaluation that did not reach its section; carries the outcome."""

    def __init__(self, outcome: Outcome):
        super().__init__(outcome.reason)
        self.outcome = outcome


@dataclass(frozen=True)
class MapResult:
    """P(z) with the stride (or half-stride) time and length and the outcome."""

    z: np.ndarray
    time: float
    length: float
    outcome: Outcome
    n_events: int
    n_steps: int


class PoincareMap:
    """The section-to-section map of one model and footfall pattern.

    ``P = PoincareMap("biped", "asymmetric-double-stance")``; ``model`` None
    is the default model (:func:`gaitatlas.models.default_model`); ``pattern``
    may be any pattern of the model's gait layer (default: the model's
    default, for the biped ``symmetric-single-stance``). ``P(z)`` maps the
    reduced section coordinates ``z`` (order ``P.keys``) to the next section
    (after relabelling for half-stride patterns). Integration tolerances
    ``rtol``/``atol`` are those of the compiled DOP853 engine.

    ``arm_tolerance``, ``placement_tolerance`` and ``arming`` are section
    options (the biped's: :mod:`gaitatlas.models.biped.section`); None takes
    the section's default. The model's gait layer checks them
    (``GaitLayer.options``); ``section_options`` holds them as used.

    ``period`` is 1: one application of the map (its n-fold iterate, for
    gaits of period n, is :class:`~gaitatlas.gaits.iterated.IteratedMap`).
    """

    period = 1

    def __init__(
        self,
        model: str | None = None,
        pattern: str | Pattern | None = None,
        params: Mapping[str, float] | None = None,
        *,
        rtol: float = 1e-10,
        atol: float = 1e-10,
        t_max: float = 50.0,
        max_events: int = 64,
        arm_tolerance: float | None = None,
        placement_tolerance: float | None = None,
        arming: str | None = None,
    ):
        self.spec = model_spec(default_model() if model is None else model)
        self.layer = gait_layer(self.spec.name)
        self.pattern = self.layer.get(pattern)
        self.model_module = importlib.import_module(self.spec.module)
        self.p = self.spec.params(params)
        self.pattern = self.layer.at_params(self.pattern, self.spec.params_dict(self.p))
        if self.layer.check is not None:
            self.layer.check(self.pattern, self.spec.params_dict(self.p))
        check_tolerances(rtol, atol)
        if not (t_max > 0 and np.isfinite(t_max)):
            raise ParameterError(f"t_max={t_max:g} must be positive and finite")
        if max_events < 2:
            raise ParameterError(f"max_events={max_events} must be >= 2")
        given = {"arm_tolerance": arm_tolerance, "placement_tolerance": placement_tolerance,
                 "arming": arming}
        self.section_options = self.layer.section_options(
            {k: v for k, v in given.items() if v is not None})
        cfg = self.layer.cfg(self.pattern, self.section_options)
        self.kernel = load_kernel(self.spec.module, self.layer.section_module)
        self._map = self.kernel.poincare_map_packed
        await_entry(self._map)  # compiled by the warm-up worker: wait, not a second copy
        self._pack(np.asarray(cfg, dtype=float), int(max_events))
        self.rtol, self.atol, self.t_max = rtol, atol, t_max

    # -- the engine's buffers ---------------------------------------------
    def _pack(self, cfg: np.ndarray, max_events: int) -> None:
        """(Re)allocate the two buffers of the engine's packed call (layout:
        ``kernel.packed_layout``): the tolerances, t_max, cfg, the info
        vector, the event log and the workspace live there, so a map costs
        one five-argument call. ``cfg``, ``_info`` and ``_ev_*`` are views
        into them; ``p`` stays a separate argument (callers swap it)."""
        lay = self.kernel.packed_layout(len(cfg), max_events)
        n_f, n_i = lay["sizes"]
        old = getattr(self, "_buf", None)
        buf = np.zeros(n_f)
        ibuf = np.zeros(n_i, np.int64)
        if old is not None:
            buf[:3] = old[:3]
        ibuf[:3] = len(cfg), max_events, max_events
        views = {}
        for name, spec in lay.items():
            if name == "sizes":
                continue
            which, start, shape = spec
            arr = buf if which == "f" else ibuf
            views[name] = arr[start:start + int(np.prod(shape))].reshape(shape)
        views["cfg"][:] = cfg
        self._buf, self._ibuf = buf, ibuf
        self._cfg = views["cfg"]
        self._info = views["info"]
        self._ev_t, self._ev_k = views["ev_t"], views["ev_k"]
        self._ev_y, self._ev_z = views["ev_y"], views["ev_z"]

    @property
    def cfg(self) -> np.ndarray:
        """The section's configuration vector (a view into the engine's buffer)."""
        return self._cfg

    @cfg.setter
    def cfg(self, value) -> None:
        value = np.asarray(value, dtype=float)
        if value.shape == self._cfg.shape:
            self._cfg[:] = value
        else:
            self._pack(value, self.max_events)

    @property
    def rtol(self) -> float:
        return float(self._buf[0])

    @rtol.setter
    def rtol(self, value: float) -> None:
        self._buf[0] = value

    @property
    def atol(self) -> float:
        return float(self._buf[1])

    @atol.setter
    def atol(self, value: float) -> None:
        self._buf[1] = value

    @property
    def t_max(self) -> float:
        return float(self._buf[2])

    @t_max.setter
    def t_max(self, value: float) -> None:
        self._buf[2] = value

    @property
    def max_events(self) -> int:
        return int(self._ibuf[2])

    @max_events.setter
    def max_events(self, value: int) -> None:
        self._pack(self._cfg.copy(), int(value))

    # -- basic properties -------------------------------------------------
    @property
    def keys(self) -> tuple[str, ...]:
        return self.pattern.keys

    @property
    def params(self) -> dict[str, float]:
        return self.spec.params_dict(self.p)

    @property
    def dim(self) -> int:
        return len(self.pattern.keys)

    def vector(self, state: Mapping[str, float]) -> np.ndarray:
        """Reduced coordinates from a mapping of state keys (missing keys: 0)."""
        unknown = set(state) - set(self.keys)
        if unknown:
            raise ParameterError(
                f"unknown state key(s) {', '.join(sorted(unknown))} for pattern "
                f"{self.pattern.name}; allowed: {', '.join(self.keys)}"
            )
        z = np.array([float(state.get(k, 0.0)) for k in self.keys])
        if not np.all(np.isfinite(z)):
            raise ParameterError("state values must be finite numbers")
        return z

    def as_dict(self, z: np.ndarray) -> dict[str, float]:
        return {k: float(v) for k, v in zip(self.keys, z)}

    def with_params(self, p) -> "PoincareMap":
        """This map at parameters ``p`` (a vector in parameter order, or a
        mapping of changes), leaving this map's ``p`` as it is: a shallow
        copy that shares the compiled kernel, the section configuration and
        the engine's work buffers (read a result before the next call)."""
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        if isinstance(p, Mapping):
            other.p = self.spec.params({**self.params, **p})
        else:
            other.p = np.array(p, dtype=float)
            if other.p.shape != self.p.shape:
                raise ParameterError(f"p has {other.p.size} values; model {self.spec.name} "
                                     f"has {self.p.size} parameters")
        if self.layer.specialize is not None and self.layer.at_params(self.pattern, other.params).keys != self.keys:
            raise ParameterError(f"the section coordinates of pattern {self.pattern.name} change "
                                 f"between these parameters; make a new map")
        return other

    # -- evaluation -------------------------------------------------------
    def _outcome(self) -> Outcome:
        status = int(self._info[0])
        mcode = int(self._info[1])
        scode = int(self._info[2])
        if status == BAD_START or scode:
            reason = self.layer.reasons.get(scode, f"section code {scode}")
        elif status == MODEL_FAILURE:
            reason = self.spec.failure_reason(mcode)
        else:
            reason = ENGINE_REASONS[status]
        return Outcome(status, reason, mcode, scode)

    def __call__(self, z) -> MapResult:
        z = np.ascontiguousarray(z, dtype=float)
        if z.shape != (self.dim,):
            raise ParameterError(
                f"section state has {z.size} values; pattern {self.pattern.name} needs "
                f"{self.dim} ({', '.join(self.keys)})"
            )
        out = np.zeros(self.dim)
        self._map(z, self.p, out, self._buf, self._ibuf)
        return MapResult(out, float(self._info[3]), float(self._info[7]), self._outcome(),
                         int(self._info[4]), int(self._info[5]))

    def image(self, z) -> np.ndarray:
        """P(z), raising :class:`MapFailure` if the map is undefined at z."""
        r = self(z)
        if not r.outcome.ok:
            raise MapFailure(r.outcome)
        return r.z

    def jacobian(self, z, step: float = 1e-6, method: str = "fd") -> tuple[np.ndarray, np.ndarray]:
        """The Jacobian ∂P/∂z (M7) and P(z).

        ``method="fd"``: central finite differences, step h_j = step *
        max(1, |z_j|); truncation error O(h²), rounding error O(tol / h):
        with rtol = atol = 1e-10 the default 1e-6 balances the two near
        1e-4 … 1e-5 absolute accuracy of the entries at worst, typically far
        better. ``method="exact"``: the variational equations through the
        map's events (:func:`gaitatlas.gaits.monodromy.exact_jacobian`;
        ``step`` unused), accurate to the integration tolerance; needs the
        model's exact Jacobians. Raises :class:`MapFailure` when a
        (perturbed) map fails.
        """
        if method == "exact":
            from .monodromy import exact_jacobian

            ex = exact_jacobian(self, z)
            return ex.jac, ex.image
        if method != "fd":
            raise ParameterError(f"method={method!r} is not one of: fd, exact")
        if not (1e-12 < step < 1e-1):
            raise ParameterError(f"step={step:g} is outside its allowed range (1e-12, 0.1)")
        z = np.ascontiguousarray(z, dtype=float)
        jac = np.zeros((self.dim, self.dim))
        center = np.zeros(self.dim)
        await_entry(self.kernel.map_jacobian)
        code = self.kernel.map_jacobian(
            z, self.p, self.cfg, self.rtol, self.atol, self.t_max, self.max_events, step, jac,
            center, self._info,
        )
        if code != 0:
            outcome = self._outcome()
            if code >= 2:
                j = (code - 2) // 2
                outcome = Outcome(outcome.status,
                                  f"{outcome.reason} (at the perturbed {self.keys[j]})",
                                  outcome.model_code, outcome.section_code)
            raise MapFailure(outcome)
        return jac, center

    # -- full states, energy and trajectories -----------------------------
    def full_state(self, z) -> tuple[np.ndarray, np.ndarray]:
        """The engine's (y, z_discrete) at the section for reduced coordinates z."""
        z = np.ascontiguousarray(z, dtype=float)
        y = np.zeros(self.model_module.N_STATE)
        d = np.zeros(self.model_module.N_DISC)
        code = self.kernel.section_start(z, self.p, self.cfg, y, d)
        if code != 0:
            raise ParameterError(self.layer.reasons.get(code, f"section code {code}"))
        return y, d

    def energy(self, z) -> float:
        """Total energy (M g l0) of the section state z."""
        y, d = self.full_state(z)
        return float(self.model_module.energy(y, d, self.p))

    def trajectory(self, z, dt_out: float = 0.005) -> Trajectory:
        """The recorded trajectory of one map application from z (no relabelling)."""
        y, d = self.full_state(z)
        mod = self.model_module
        if dt_out > 0:
            if self.t_max / dt_out > MAX_SAMPLES:
                raise ParameterError(f"dt_out={dt_out:g} is too small: t_max={self.t_max:g} would need more "
                                     f"than {MAX_SAMPLES:g} samples")
            n_cap = 2 * self.max_events + 4 + int(self.t_max / dt_out) + 1
        else:
            # events only (0) or every accepted step (< 0): size from a first run
            r = self(z)
            n_cap = 4 * self.max_events + 4 + (4 * r.n_steps + 16 if dt_out < 0 else 0)
        out_t = np.empty(n_cap)
        out_y = np.empty((n_cap, mod.N_STATE))
        out_z = np.empty((n_cap, mod.N_DISC))
        ev_t = np.empty(self.max_events)
        ev_k = np.empty(self.max_events, np.int64)
        ev_y = np.empty((self.max_events, mod.N_STATE))
        ev_z = np.empty((self.max_events, mod.N_DISC))
        stop_event, stop_count = self.kernel.section_stop(self.cfg)
        await_entry(self.kernel.integrate)
        status, mcode, t_end, n_ev, n_out, n_steps, n_rhs = self.kernel.integrate(
            0.0, y, d, self.p, self.t_max, self.rtol, self.atol, np.inf, stop_event, stop_count,
            ev_t, ev_k, ev_y, ev_z, float(dt_out), out_t, out_y, out_z,
        )
        reason = self.spec.failure_reason(mcode) if status == MODEL_FAILURE else ENGINE_REASONS[status]
        names = self.spec.event_names
        evs = [Event(float(ev_t[i]), int(ev_k[i]), names[int(ev_k[i])], ev_y[i].copy(), ev_z[i].copy())
               for i in range(n_ev)]
        return Trajectory(out_t[:n_out].copy(), out_y[:n_out].copy(), out_z[:n_out].copy(), evs,
                          Outcome(int(status), reason, int(mcode)), self.spec.state_names,
                          self.spec.discrete_names, int(n_steps), int(n_rhs))


__all__ = ["PoincareMap", "MapResult", "MapFailure"]
