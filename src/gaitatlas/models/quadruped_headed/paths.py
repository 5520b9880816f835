"""The paths to the headed horse gaits (docs/quadruped.md, "Horse gaits"; the module
doc of :mod:`gaitatlas.models.quadruped_headed.named`): continuation in the head's
mass from a headless gait, continuation in the parameters, and the least-squares
search from a printed row.

Continuation here follows a curve of periodic gaits of one pattern through a
homotopy of parameters p(s), s from 0 to 1: the unknowns are (z, s), the equations
Qᵀ (P(z; p(s)) − z) = 0 (the periodicity equations without their redundant
direction ∇_z E, :func:`gaitatlas.gaits.periodicity.redundancy_basis`) and one
held section coordinate z_k = z_k(0) (or the energy, ``hold="energy"``).
Pseudo-arclength steps (tangent from the null vector of the bordered Jacobian,
Newton on the step's hyperplane; steps halved on failure, grown by 1.3 up to
``h_max``) pass folds in s; the last step lands on s = 1 by Newton at p(1).

The head-mass homotopy scales the head's mass, inertia and neck stiffness by s
(``m_head = s m2``, ``j_head = s j2``, ``k_head = s k_head``: the neck's own
frequency stays that of the target) at fixed total mass, with l_head and
theta_rest at their targets, and moves the trunk's and legs' parameters
linearly from the headless gait's to the target's. At s → 0 the head is a
weightless pendulum driven by the trunk; the start solves for its periodic
swing with the trunk on the headless gait.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.periodicity import energy_gradient
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.hybrid.model import ParameterError

MODEL = "quadruped_headed"
HEAD = ("m_head", "j_head", "k_head")
#: the smallest head scale used (s = 0 makes the neck's inertia vanish)
S_MIN = 1e-4


@dataclass
class PathResult:
    """The end of a continuation: reached s = 1 or not, the state and parameters
    there, and the path's points (s, section state)."""

    reached: bool
    s: float
    z: np.ndarray
    params: dict
    keys: tuple[str, ...]
    points: list[tuple[float, np.ndarray]] = field(default_factory=list)

    @property
    def state(self) -> dict[str, float]:
        return {k: float(v) for k, v in zip(self.keys, self.z)}


def homotopy(pmap_at: Callable[[float], PoincareMap], z0, s0: float = 0.0, *,
             hold: str = "energy", h0: float = 0.02, h_max: float = 0.05,
             max_steps: int = 400, tol: float = 1e-10) -> PathResult:
    """Pseudo-arclength continuation of the periodic gait z0 of ``pmap_at(s0)`` to
    s = 1 (module doc). ``pmap_at(s)``: the map at the homotopy's parameters."""
    cache: dict[float, PoincareMap] = {}

    def pm(s):
        key = round(float(s), 13)
        if key not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[key] = pmap_at(key)
        return cache[key]

    first = pm(s0)
    keys = first.keys
    e0 = first.energy(np.asarray(z0, float))
    k_hold = None if hold == "energy" else keys.index(hold)
    x0 = None if k_hold is None else float(z0[k_hold])

    def equations(w):
        z, s = w[:-1], w[-1]
        m = pm(s)
        J, pz = m.jacobian(z)
        r = pz - z
        A = np.zeros((z.size, z.size + 1))
        A[:, :-1] = J - np.eye(z.size)
        hs = 1e-6
        A[:, -1] = (pm(s + hs).image(z) - pm(s - hs).image(z)) / (2 * hs)
        g = energy_gradient(m, z, relative=True)
        Q, _ = np.linalg.qr(np.column_stack([g / np.linalg.norm(g), np.eye(z.size)]))
        Q = Q[:, 1:]
        if k_hold is None:
            es = (pm(s + hs).energy(z) - pm(s - hs).energy(z)) / (2 * hs)
            c, dc = m.energy(z) - e0, np.concatenate([energy_gradient(m, z), [es]])
        else:
            c, dc = z[k_hold] - x0, np.eye(z.size + 1)[k_hold]
        return np.concatenate([Q.T @ r, [c]]), np.vstack([Q.T @ A, dc]), r

    def null(JG, prev=None):
        t = np.linalg.svd(JG)[2][-1]
        if prev is not None and t @ prev < 0:
            t = -t
        return t

    w = np.concatenate([np.asarray(z0, float), [s0]])
    _, JG, _ = equations(w)
    t = null(JG)
    t = t if t[-1] > 0 else -t
    h = h0
    points = [(s0, w[:-1].copy())]
    for _ in range(max_steps):
        if w[-1] >= 1.0 or h < 1e-6 or w[-1] < s0 - 1e-9:
            break
        wp = w + h * t
        wc, ok = wp.copy(), False
        try:
            for _ in range(10):
                G, JG, r = equations(wc)
                if np.max(np.abs(r)) <= tol and abs(G[-1]) <= tol:
                    ok = True
                    break
                wc = wc + np.linalg.solve(np.vstack([JG, t]),
                                          -np.concatenate([G, [t @ (wc - wp)]]))
        except (MapFailure, ParameterError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            h /= 2
            continue
        if wc[-1] > 1.0:     # land on s = 1
            wl = w + (1.0 - w[-1]) / (wc[-1] - w[-1]) * (wc - w)
            sol = find_periodic(pm(1.0), wl[:-1], fix=hold, energy=e0, tol=tol)
            if sol.converged:
                w = np.concatenate([sol.z, [1.0]])
                points.append((1.0, sol.z.copy()))
                break
            h /= 2
            continue
        t = null(JG, t)
        w = wc
        points.append((float(w[-1]), w[:-1].copy()))
        h = min(1.3 * h, h_max)
    end = pm(w[-1])
    return PathResult(bool(w[-1] >= 1.0), float(w[-1]), w[:-1].copy(), dict(end.params), keys,
                      points)


def head_mass_path(pattern: str, headless_state: Mapping[str, float],
                   headless_params: Mapping[str, float], target: Mapping[str, float], *,
                   hold: str = "phid", s0: float = 1e-3, **kw) -> PathResult:
    """Continuation in the head's mass (module doc) from the headless gait
    (``headless_state`` at ``headless_params``, a periodic gait of
    ``quadruped_aoa``) to the headed parameters ``target``."""
    base = PoincareMap(MODEL, pattern, {**target, **dict(headless_params)})
    names = base.spec.parameter_names
    tgt = PoincareMap(MODEL, pattern, target).p
    src = base.p.copy()
    for n in HEAD + ("l_head", "theta_rest"):
        src[names.index(n)] = tgt[names.index(n)]
    head_idx = [names.index(n) for n in HEAD]

    def pmap_at(s):
        p = src + s * (tgt - src)
        p[head_idx] = max(s, S_MIN) * tgt[head_idx]
        return base.with_params(p)

    pm0 = pmap_at(s0)
    guess = {k: float(headless_state.get(k, 0.0)) for k in pm0.keys}
    guess["theta"] = float(target["theta_rest"])
    guess["thetad"] = 0.0
    start = find_periodic(pm0, guess, fix=hold, tol=1e-10)
    if not start.converged:
        raise MapFailure(pm0(start.z).outcome) if not pm0(start.z).outcome.ok else \
            ParameterError(f"no periodic head swing at s = {s0}: {start.reason}")
    return homotopy(pmap_at, start.z, s0, hold=hold, **kw)


def parameter_path(pattern: str, state: Mapping[str, float], params: Mapping[str, float],
                   target: Mapping[str, float], *, hold: str = "xd", **kw) -> PathResult:
    """Continuation of the headed gait ``state`` at ``params`` to the parameters
    ``target``, moved linearly."""
    base = PoincareMap(MODEL, pattern, dict(params))
    tgt = PoincareMap(MODEL, pattern, {**dict(params), **dict(target)}).p
    src = base.p.copy()
    z0 = base.vector(state)
    return homotopy(lambda s: base.with_params(src + s * (tgt - src)), z0, 0.0, hold=hold, **kw)


#: the parameter groups the least-squares search moves (a pair's angles together)
LS_GROUPS = {"j": ("j",), "k_H": ("k_H",), "k_F": ("k_F",), "alpha_H": ("alpha_LH", "alpha_RH"),
             "alpha_F": ("alpha_LF", "alpha_RF"), "d_COM": ("d_COM",), "l_a": ("l_a",),
             "l_head": ("l_head",), "j_head": ("j_head",), "k_head": ("k_head",),
             "theta_rest": ("theta_rest",), "m_head": ("m_head",)}


def least_squares_gait(pattern: str, state: Mapping[str, float], params: Mapping[str, float],
                       box: float = 0.005, *, trials: int = 1, spread: float = 0.01,
                       seed: int = 0, max_nfev: int = 300) -> PathResult | None:
    """A periodic gait near a printed row by least squares on the periodicity
    residual: all section states free, the parameter groups ``LS_GROUPS`` within
    ±``box`` of ``params`` (scipy's bounded trust-region least squares, states
    scaled by 0.01, parameters by the box; a failed map counts as residual 1).
    The first trial starts at the row, further ones at states perturbed by
    N(0, ``spread``) (seeded). Returns the first gait with max|P(z) − z| ≤ 1e-9
    (``reached``; ``s`` unused) or None."""
    from scipy.optimize import least_squares

    pm = PoincareMap(MODEL, pattern, dict(params))
    names = pm.spec.parameter_names
    z0, p0 = pm.vector(state), pm.p.copy()
    idx = [np.array([names.index(n) for n in g]) for g in LS_GROUPS.values()]

    def split(u):
        p = p0.copy()
        for d, i in zip(u[z0.size:], idx):
            p[i] += d
        return u[:z0.size], p

    def residual(u):
        z, p = split(u)
        try:
            return pm.with_params(p).image(z) - z
        except (MapFailure, ParameterError):
            return np.ones(z.size)

    rng = np.random.default_rng(seed)
    lb = np.concatenate([np.full(z0.size, -np.inf), np.full(len(idx), -box)])
    scale = np.concatenate([np.full(z0.size, 0.01), np.full(len(idx), box)])
    for trial in range(trials):
        zs = z0 + (rng.normal(0.0, spread, z0.size) if trial else 0.0)
        u0 = np.concatenate([zs, np.zeros(len(idx))])
        r = least_squares(residual, u0, bounds=(lb, -lb), x_scale=scale, xtol=1e-15,
                          ftol=1e-15, gtol=1e-15, max_nfev=max_nfev)
        if np.max(np.abs(r.fun)) <= 1e-9:
            z, p = split(r.x)
            return PathResult(True, 1.0, z, dict(pm.with_params(p).params), pm.keys)
    return None


__all__ = ["PathResult", "homotopy", "head_mass_path", "parameter_path", "least_squares_gait"]
