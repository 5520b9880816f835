"""``simulate``: run a model through the compiled engine and record a trajectory."""

from __future__ import annotations

import importlib

import numpy as np

from .compile import load_kernel
from .model import ModelSpec, ParameterError
from .status import ENGINE_REASONS, MODEL_FAILURE, Outcome, STOPPED
from .trajectory import Event, Trajectory
from .warmup import await_entry


def model_spec(model: str | ModelSpec) -> ModelSpec:
    """The :class:`ModelSpec` of a model given by name (``"biped"``) or spec."""
    if isinstance(model, ModelSpec):
        return model
    from gaitatlas.models import get_model

    return get_model(model).spec


def check_tolerances(rtol: float, atol: float) -> None:
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (np.isfinite(v) and 1e-15 <= v <= 1e-2):
            raise ParameterError(f"{name}={v:g} is outside its allowed range [1e-15, 1e-2]")


def simulate(
    model: str | ModelSpec,
    y0,
    z0,
    params=None,
    *,
    t_max: float = 10.0,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    h_max: float = np.inf,
    dt_out: float = 0.01,
    stop_event: str | int | None = None,
    stop_count: int = 1,
    max_events: int = 1000,
    section: str | None = None,
) -> Trajectory:
    """Integrate from (y0, z0) until ``t_max``, the ``stop_count``-th
    ``stop_event``, the model's own stop rule, or a failure.

    ``dt_out`` is the sampling interval in model time units (0: only the event
    points). The returned trajectory's ``outcome`` says why the run ended.
    A non-finite entry of ``y0`` or ``z0`` raises :class:`ParameterError`
    naming it (the engine would end such a run at once as NON_FINITE).
    """
    spec = model_spec(model)
    mod = importlib.import_module(spec.module)
    if isinstance(params, np.ndarray):
        p = np.asarray(params, float)
    else:
        p = spec.params(params)
    check_tolerances(rtol, atol)
    if not (t_max > 0 and np.isfinite(t_max)):
        raise ParameterError(f"t_max={t_max:g} must be positive and finite")
    if dt_out < 0:
        raise ParameterError(f"dt_out={dt_out:g} must be >= 0")
    if max_events < 1:
        raise ParameterError(f"max_events={max_events} must be >= 1")
    y = np.array(y0, float).copy()
    z = np.array(z0, float).copy()
    if y.shape != (mod.N_STATE,) or z.shape != (mod.N_DISC,):
        raise ParameterError(
            f"state shapes {y.shape}, {z.shape} do not match model {spec.name} "
            f"({mod.N_STATE}, {mod.N_DISC})"
        )
    for name, arr, names in (("y0", y, spec.state_names), ("z0", z, None)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            what = names[bad[0]] if names is not None and bad[0] < len(names) else f"entry {bad[0]}"
            raise ParameterError(f"{name} must be finite: {what} is {arr[bad[0]]}")
    if isinstance(stop_event, str):
        k_stop = spec.event_index(stop_event)
    else:
        k_stop = -1 if stop_event is None else int(stop_event)
    kernel = load_kernel(spec.module, section)
    n_cap = 2 * max_events + 2 + (int(np.ceil(t_max / dt_out)) + 1 if dt_out > 0 else 0)
    out_t = np.empty(n_cap)
    out_y = np.empty((n_cap, y.size))
    out_z = np.empty((n_cap, z.size))
    ev_t = np.empty(max_events)
    ev_k = np.empty(max_events, np.int64)
    ev_y = np.empty((max_events, y.size))
    ev_z = np.empty((max_events, z.size))
    if dt_out == 0:
        dt_rec = np.inf  # record only event points (and the ends)
    else:
        dt_rec = dt_out
    await_entry(kernel.integrate)
    status, mcode, t_end, n_ev, n_out, n_steps, n_rhs = kernel.integrate(
        0.0, y, z, p, float(t_max), float(rtol), float(atol), float(h_max), k_stop,
        int(stop_count), ev_t, ev_k, ev_y, ev_z, dt_rec, out_t, out_y, out_z,
    )
    if n_out < n_cap and (n_out == 0 or out_t[n_out - 1] != t_end):
        out_t[n_out], out_y[n_out], out_z[n_out] = t_end, y, z
        n_out += 1
    reason = spec.failure_reason(mcode) if status == MODEL_FAILURE else ENGINE_REASONS[status]
    evs = [
        Event(float(ev_t[i]), int(ev_k[i]), spec.event_names[int(ev_k[i])], ev_y[i].copy(), ev_z[i].copy())
        for i in range(n_ev)
    ]
    return Trajectory(
        t=out_t[:n_out].copy(), y=out_y[:n_out].copy(), z=out_z[:n_out].copy(), events=evs,
        outcome=Outcome(int(status), reason, int(mcode)), state_names=spec.state_names,
        discrete_names=spec.discrete_names, n_steps=int(n_steps), n_rhs=int(n_rhs),
    )


__all__ = ["simulate", "model_spec", "STOPPED"]
