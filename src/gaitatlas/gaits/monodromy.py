"""Exact derivatives of a Poincaré map (docs/models.md M7; docs/engine.md,
"Exact derivatives"): the monodromy matrix ∂P/∂z from the variational
equations and saltation matrices, with ∂P/∂p and the derivative of the
stride time.

One evaluation runs the event-driven map once (its event log gives the event
times and indices), then replays the stride in the model's compiled
variational module (:func:`gaitatlas.hybrid.compile.load_variational`):
the fixed-mode flow with its tangent between events, the saltation update at
each event, the terminal event's time shift at the end. The section's start
map zr → w = (y, zc) and end map w → P are algebraic; their derivatives are
fourth-order central differences (steps 1e-4: truncation ~1e-16 · the fifth
derivative, rounding ~1e-12), falling back to second order with smaller steps
where a perturbation would change the section's discrete decisions.

Needs the model's exact Jacobians (``models/<name>/jacobians.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitatlas.hybrid.compile import load_variational

from .poincare import MapFailure, PoincareMap

#: step of the section maps' fourth-order central differences
SECTION_STEP = 1e-4


@dataclass(frozen=True)
class ExactJacobian:
    """∂P/∂z (``jac``, M7), P(z) (``image``), ∂P/∂p (``jac_p``, parameter
    order of the model, or None), the stride (or half-stride) time and its
    derivatives ∂T/∂z (``time_grad``) and ∂T/∂p (``time_grad_p``)."""

    jac: np.ndarray
    image: np.ndarray
    jac_p: np.ndarray | None
    time: float
    time_grad: np.ndarray
    time_grad_p: np.ndarray | None
    n_events: int
    n_steps: int


def variational_module(pmap: PoincareMap):
    """The compiled variational module of the map's model (cached)."""
    return load_variational(pmap.spec.module)


def _fd4(fun, x0, step=SECTION_STEP):
    """Jacobian of fun at x0 by fourth-order central differences, falling back
    to second order with step 1e-7 where fun(x ± h) is not defined (None)."""
    f0 = fun(x0)
    cols = []
    for j in range(x0.size):
        h = step * max(1.0, abs(x0[j]))
        vals = []
        for s in (2, 1, -1, -2):
            x = x0.copy()
            x[j] += s * h
            vals.append(fun(x))
        if any(v is None for v in vals):
            h = 1e-7 * max(1.0, abs(x0[j]))
            xp, xm = x0.copy(), x0.copy()
            xp[j] += h
            xm[j] -= h
            fp, fm = fun(xp), fun(xm)
            if fp is None or fm is None:
                raise MapFailure(_undefined())
            cols.append((fp - fm) / (2 * h))
        else:
            cols.append((-vals[0] + 8 * vals[1] - 8 * vals[2] + vals[3]) / (12 * h))
    return f0, np.array(cols).T.reshape(f0.size, x0.size)


def _undefined():
    from gaitatlas.hybrid.status import BAD_START, Outcome

    return Outcome(BAD_START, "section map not differentiable here", 0, 0)


def _start_jacobian(pmap: PoincareMap, zr: np.ndarray, var, with_p: bool):
    """w0(zr) and ∂w0/∂zr (N_W × m), and ∂w0/∂p (N_W × N_PARAM) or None."""
    mod = pmap.model_module
    zc = np.asarray(var.ZC)
    disc = np.ones(mod.N_DISC, bool)
    disc[zc] = False
    y0, z0 = pmap.full_state(zr)
    ref = z0[disc].copy()

    def w_of(x, p=pmap.p):
        y = np.zeros(mod.N_STATE)
        d = np.zeros(mod.N_DISC)
        if pmap.kernel.section_start(x, p, pmap.cfg, y, d) != 0:
            return None
        if not np.array_equal(d[disc], ref):
            return None
        return np.concatenate([y, d[zc]])

    _, S = _fd4(w_of, zr)
    Sp = None
    if with_p:
        _, Sp = _fd4(lambda q: w_of(zr, q), pmap.p.copy())
    return y0, z0, S, Sp


def _end_jacobian(pmap: PoincareMap, y, z, var, with_p: bool):
    """∂P/∂w at the end state (m × N_W) and ∂P/∂p there (or None)."""
    mod = pmap.model_module
    zc = np.asarray(var.ZC)
    n = mod.N_STATE
    m = pmap.dim

    def p_of(w, p=pmap.p):
        yy = w[:n].copy()
        dd = z.copy()
        dd[zc] = w[n:]
        out = np.zeros(m)
        code, _ = pmap.kernel.section_end(yy, dd, p, pmap.cfg, out)
        return None if code != 0 else out

    w = np.concatenate([y, z[zc]])
    _, E = _fd4(p_of, w)
    Ep = None
    if with_p:
        _, Ep = _fd4(lambda q: p_of(w, q), pmap.p.copy())
    return E, Ep


def exact_jacobian(pmap: PoincareMap, zr, *, params: bool = False,
                   err_all: bool = True) -> ExactJacobian:
    """The exact monodromy matrix ∂P/∂z of ``pmap`` at section state ``zr``
    (M7), with ∂P/∂p when ``params`` (model parameter order).

    Error control of the variational flow on the state and its
    sensitivities (``err_all``; False: on the state alone, which is not
    enough where the state is simpler than its perturbations — on an
    in-place orbit x and the leg angles stay 0 and the steps grow as if the
    motion were vertical); tolerances are the map's. Raises
    :class:`MapFailure` where the map fails (or its replay does).
    """
    var = variational_module(pmap)
    zr = np.ascontiguousarray(zr, dtype=float)
    r = pmap(zr)
    if not r.outcome.ok:
        raise MapFailure(r.outcome)
    n_ev = r.n_events
    ev_t = pmap._ev_t[:n_ev].copy()
    ev_k = pmap._ev_k[:n_ev].copy()
    ev_z = pmap._ev_z[:n_ev].copy()
    image = r.z.copy()
    y, z, S, Sp = _start_jacobian(pmap, zr, var, params)
    m = pmap.dim
    npar = int(var.N_PARAM) if params else 0
    T = np.zeros((int(var.N_W), m + npar))
    T[:, :m] = S
    if params:
        T[:, m:] = Sp
    stop_event, _ = pmap.kernel.section_stop(pmap.cfg)
    dT = np.zeros(m + npar)
    code, t_end, steps = var.stride_tangent(y, z, pmap.p, T, npar, pmap.rtol, pmap.atol,
                                            bool(err_all), ev_t, ev_k, ev_z, n_ev,
                                            int(stop_event), dT)
    if code != 0:
        from gaitatlas.hybrid.status import Outcome

        raise MapFailure(Outcome(r.outcome.status, f"variational replay failed (code {code})",
                                 0, 0))
    E, Ep = _end_jacobian(pmap, y, z, var, params)
    jac = E @ T[:, :m]
    jac_p = None
    if params:
        jac_p = E @ T[:, m:] + Ep
    return ExactJacobian(jac, image, jac_p, float(r.time), dT[:m].copy(),
                         dT[m:].copy() if params else None, n_ev, int(steps))


__all__ = ["ExactJacobian", "exact_jacobian", "variational_module"]
