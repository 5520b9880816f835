"""The periodicity toolkit: one place for the equations of a periodic gait.

A periodic gait solves P(z; p) − z = 0 (docs/models.md M5) for its section
state z at parameters p. Everything that solves these equations — ``find``
(:func:`gaitatlas.gaits.periodic.find_periodic`), the nearest-gait search
(:func:`gaitatlas.gaits.nearest.find_nearest`), the fits
(:mod:`gaitatlas.fitting.fit`) and the gait families of the continuation
(:class:`gaitatlas.continuation.gaits.GaitFamily`) — uses the pieces here:

- :func:`free_unknowns`: the free states and parameter groups, checked;
- :func:`residual` and :func:`residual_and_jacobian`: P(z; p) − z and its
  Jacobian in the free unknowns (chosen state coordinates and parameter
  groups that move together);
- :func:`energy_gradient`: ∇_z E by central differences (the one copy);
- :func:`family_condition`: the extra equation that picks one member of the
  one-parameter family of a conservative model (energy or a held state key);
- :func:`redundancy_basis`: the projection that drops the redundant
  periodicity equation;
- :func:`damped_newton`: one damped (Gauss–)Newton iteration with the step
  rules and stopping rules its callers need.

Parameters are always passed explicitly: a function given ``p`` evaluates the
map at ``p`` through :meth:`PoincareMap.with_params`, a view of the map at
those parameters, and never changes the map it was given.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import lsq_linear, minimize

from gaitatlas.hybrid.model import ParameterError

from .poincare import MapFailure, PoincareMap

#: relative central-difference step of the monodromy and of the parameter columns
FD_STEP = 1e-6
#: central-difference step of the energy gradient (energies are cheap and smooth:
#: no integration, only the section's state reconstruction)
ENERGY_STEP = 1e-7


def at_params(pmap: PoincareMap, p=None) -> PoincareMap:
    """``pmap`` itself for ``p`` None, else the map at parameters ``p``."""
    return pmap if p is None else pmap.with_params(p)


# -- the unknowns ---------------------------------------------------------------
@dataclass(frozen=True)
class Unknowns:
    """The free unknowns of a periodicity problem: section coordinates
    (``states``, at ``state_idx`` of z) and parameter groups (``params``,
    each moving the parameters at one index array of ``param_groups``)."""

    states: tuple[str, ...]
    params: tuple[str, ...]
    state_idx: list[int]
    param_groups: list[np.ndarray]


def free_unknowns(pmap: PoincareMap, free_states: Sequence[str] | None = None,
                  free_params: Sequence[str] = ()) -> Unknowns:
    """Check and index the free states (default: all section coordinates) and
    free parameters of ``pmap``. A parameter name may be a group of the
    model's gait layer (``GaitLayer.param_groups``: parameters that move
    together, such as the two legs of a pair); a name whose group is already
    freed (a leg tied to its twin) is dropped. Raises :class:`ParameterError`
    naming what is allowed."""
    keys = pmap.keys
    names = pmap.spec.parameter_names
    states = tuple(keys) if free_states is None else tuple(free_states)
    for k in states:
        if k not in keys:
            raise ParameterError(f"free state {k!r} is not a section coordinate of pattern "
                                 f"{pmap.pattern.name}; allowed: {', '.join(keys)}")
    groups = dict(pmap.layer.param_groups(pmap.pattern)) if pmap.layer.param_groups else {}
    chosen: list[str] = []
    seen: set[tuple[str, ...]] = set()
    for k in free_params:
        if k not in names and k not in groups:
            known = ", ".join(tuple(names) + tuple(g for g in groups if g not in names))
            raise ParameterError(f"free parameter {k!r} is not a parameter of model "
                                 f"{pmap.spec.name}; known: {known}")
        members = tuple(groups.get(k, (k,)))
        if members in seen:   # tied to a parameter already freed (same group)
            continue
        seen.add(members)
        chosen.append(k)
    if len(set(states)) != len(states):
        raise ParameterError("a free state is named twice")
    return Unknowns(states, tuple(chosen), [keys.index(k) for k in states],
                    [np.array([names.index(m) for m in groups.get(k, (k,))]) for k in chosen])


# -- the equations --------------------------------------------------------------
def residual(pmap: PoincareMap, z, p=None) -> np.ndarray:
    """P(z; p) − z (``p`` default: the map's). Raises :class:`MapFailure`."""
    z = np.asarray(z, float)
    return at_params(pmap, p).image(z) - z


def residual_and_jacobian(pmap: PoincareMap, z, p=None, state_idx=None,
                          param_groups: Sequence = (), fd_step: float = FD_STEP,
                          method: str = "fd"):
    """(P(z; p) − z, its Jacobian with respect to the free unknowns).

    The unknowns are the state coordinates ``z[state_idx]`` (default: all)
    and, for each index array in ``param_groups``, one common change of those
    parameters (a group such as both legs' stiffness moves together).
    Columns: the monodromy minus identity for the states (central differences,
    relative step ``fd_step``, :meth:`PoincareMap.jacobian`), then central
    differences of P in each parameter group (step
    ``fd_step * max(1, max |p_group|)``). ``pmap`` is not changed.
    ``method="exact"``: both from the variational equations instead
    (:func:`gaitatlas.gaits.monodromy.exact_jacobian`; a group's column is
    the sum of its parameters' columns).
    Raises :class:`MapFailure` or :class:`ParameterError` where a map fails.
    """
    z = np.asarray(z, float)
    pm = at_params(pmap, p)
    p = pm.p
    idx_s = np.arange(z.size) if state_idx is None else state_idx
    if method == "exact":
        from .monodromy import exact_jacobian

        ex = exact_jacobian(pm, z, params=len(param_groups) > 0)
        A = np.zeros((z.size, len(idx_s) + len(param_groups)))
        A[:, :len(idx_s)] = (ex.jac - np.eye(z.size))[:, idx_s]
        for col, idx in enumerate(param_groups, start=len(idx_s)):
            A[:, col] = ex.jac_p[:, np.asarray(idx)].sum(axis=1)
        return ex.image - z, A
    if method != "fd":
        raise ParameterError(f"method={method!r} is not one of: fd, exact")
    J, pz = pm.jacobian(z, fd_step)
    A = np.zeros((z.size, len(idx_s) + len(param_groups)))
    A[:, :len(idx_s)] = (J - np.eye(z.size))[:, idx_s]
    for col, idx in enumerate(param_groups, start=len(idx_s)):
        h = fd_step * max(1.0, float(np.max(np.abs(p[idx]))))
        pp, pmn = p.copy(), p.copy()
        pp[idx] += h
        pmn[idx] -= h
        fp = pm.with_params(pp).image(z)
        fm = pm.with_params(pmn).image(z)
        A[:, col] = (fp - fm) / (2 * h)
    return pz - z, A


def energy_gradient(pmap: PoincareMap, z, p=None, *, step: float = ENERGY_STEP,
                    relative: bool = False) -> np.ndarray:
    """∇_z E(z; p), the gradient of the total energy in the section coordinates.

    Central differences with step h_j = ``step`` (default 1e-7), or
    ``step * max(1, |z_j|)`` with ``relative=True``; the truncation error is
    O(h²) and the rounding error O(1e-16 / h), both below 1e-9. The energy
    is conserved by the map, so ∇E is a left null vector of J − I on a
    periodic orbit (the redundant periodicity equation).
    """
    pm = at_params(pmap, p)
    z = np.array(z, float)
    g = np.zeros(z.size)
    for j in range(z.size):
        h = step * max(1.0, abs(z[j])) if relative else step
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        g[j] = (pm.energy(zp) - pm.energy(zm)) / (2 * h)
    return g


def family_condition(pmap: PoincareMap, z0, fix: str = "energy", energy: float | None = None,
                     p=None) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The condition c(z) = 0 that picks one gait of a family, as
    ``cond(z) -> (c, dc/dz)`` (one row).

    ``fix="energy"`` holds the total energy at ``energy`` (default: that of
    ``z0``); otherwise ``fix`` names a section coordinate held at its value
    in ``z0``.
    """
    pm = at_params(pmap, p)
    z0 = np.asarray(z0, float)
    if fix == "energy":
        e0 = pm.energy(z0) if energy is None else float(energy)

        def cond(z):
            return np.array([pm.energy(z) - e0]), energy_gradient(pm, z)[None, :]

        return cond
    if fix not in pm.keys:
        raise ParameterError(
            f"--fix {fix!r} is not a section coordinate of pattern {pm.pattern.name}; "
            f"allowed: energy, {', '.join(pm.keys)}"
        )
    j = pm.keys.index(fix)
    c0 = float(z0[j])
    e = np.zeros((1, z0.size))
    e[0, j] = 1.0

    def cond(z):
        return np.array([z[j] - c0]), e

    return cond


def redundancy_basis(pmap: PoincareMap, z, A, redundancy: str = "energy", p=None) -> np.ndarray:
    """An orthonormal basis Q (m × (m − 1)) of the periodicity equations
    without their redundant direction, so that Qᵀ (P(z) − z) = 0 are m − 1
    independent equations near ``z``.

    ``redundancy="energy"``: the direction dropped is n = ∇_z E at z (energy
    conservation makes nᵀ(P(z) − z) = O(|P(z) − z|²), relative step 1e-7);
    ``"svd"``: the left singular vector of the smallest singular value of the
    constraint Jacobian ``A`` (for a map without an energy); ``"none"``: Q = I.
    """
    z = np.asarray(z, float)
    m = z.size
    if redundancy == "none":
        return np.eye(m)
    if redundancy == "energy":
        g = energy_gradient(pmap, z, p, relative=True)
        n = g / np.linalg.norm(g)
    elif redundancy == "svd":
        U, _, _ = np.linalg.svd(A)
        n = U[:, -1]
    else:
        raise ParameterError(f"redundancy={redundancy!r} must be 'energy', 'svd' or 'none'")
    # orthonormal basis of the complement of n (m x (m - 1))
    Q, _ = np.linalg.qr(np.column_stack([n, np.eye(m)]))
    return Q[:, 1:m]


# -- Newton steps -----------------------------------------------------------------
@dataclass(frozen=True)
class Step:
    """A Newton step ``du``, its length in the step's metric (``size``), the
    length of the iterate in that metric (``reference``) and how it was found."""

    du: np.ndarray
    size: float
    reference: float
    message: str


def least_squares_step(u, F, J) -> Step:
    """The Gauss–Newton step: the least-squares (minimum-norm where J is
    rank-deficient) solution of J du = −F."""
    du, *_ = np.linalg.lstsq(J, -F, rcond=None)
    return Step(du, float(np.linalg.norm(du)), float(np.linalg.norm(u)), "least-squares step")


class TruncatedStep:
    """The Gauss–Newton step with the singular values of J below ``rcond``
    times the largest left out (the minimum-norm step of the well-posed
    part). Near a branch point the equations' Jacobian is nearly singular
    (σ_min ~ 1e-6 σ_max): the full step's component along the near-null
    direction is the residual's rounding divided by σ_min, and Newton wanders
    along it instead of converging; the truncated step converges
    quadratically to the point of the solution set nearest the start."""

    def __init__(self, rcond: float = 1e-7):
        self.rcond = float(rcond)

    def __call__(self, u, F, J) -> Step:
        du, *_ = np.linalg.lstsq(J, -F, rcond=self.rcond)
        return Step(du, float(np.linalg.norm(du)), float(np.linalg.norm(u)), "truncated least-squares step")


class NearestStep:
    """The step to the point nearest to ``origin`` on the linearised equations.

    In the scaled variables w = (u − origin) / ``scale`` it is the w nearest
    to 0 with J_w w = J_w w_now − F (J_w = J · scale) inside the bounds
    ``lower``/``upper`` on u: the minimum-norm solution when no bound is
    active, otherwise the small quadratic programme solved by SLSQP (its
    constraints are linear, so it is exact), and where the equations cannot
    be met inside the bounds the bounded least-squares solution. Sizes are
    measured in w.
    """

    def __init__(self, origin, scale, lower=None, upper=None):
        self.origin = np.asarray(origin, float)
        self.scale = np.asarray(scale, float)
        n = self.origin.size
        lo = np.full(n, -np.inf) if lower is None else np.asarray(lower, float)
        hi = np.full(n, np.inf) if upper is None else np.asarray(upper, float)
        self.wlo = (lo - self.origin) / self.scale
        self.whi = (hi - self.origin) / self.scale

    def __call__(self, u, F, J) -> Step:
        s = self.scale
        B = J * s
        w_now = (u - self.origin) / s
        w_new, message = _nearest_point(B, B @ w_now - F, self.wlo, self.whi, w_now)
        return Step((w_new - w_now) * s, float(np.linalg.norm(w_new - w_now)),
                    float(np.linalg.norm(w_now)), message)


def _nearest_point(B, b, wlo, whi, w_now):
    """The point w nearest to 0 with B w = b inside the bounds (see NearestStep)."""
    w = np.linalg.pinv(B, rcond=1e-10) @ b
    if np.all(w >= wlo) and np.all(w <= whi):
        return w, "minimum-norm step"
    x0 = np.clip(w_now, wlo, whi)
    bnds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
            for lo, hi in zip(wlo, whi)]
    res = minimize(lambda v: 0.5 * float(v @ v), x0, jac=lambda v: v, method="SLSQP",
                   bounds=bnds,
                   constraints=[{"type": "eq", "fun": lambda v: B @ v - b,
                                 "jac": lambda v: B}],
                   options={"maxiter": 200, "ftol": 1e-16})
    if res.success and np.max(np.abs(B @ res.x - b)) <= 1e-9 * max(1.0, np.max(np.abs(b))):
        return np.clip(res.x, wlo, whi), "bounded step (SLSQP)"
    ls = lsq_linear(B, b, bounds=(wlo, whi))
    return ls.x, "no step meets periodicity inside the box: least-squares step"


# -- the damped Newton ------------------------------------------------------------
@dataclass
class NewtonResult:
    """Outcome of :func:`damped_newton` (a result with a reason, never a crash).

    ``u`` the last iterate, ``residual`` max|P − z| there, ``iterations`` the
    steps taken, ``history`` the residual at every iterate evaluated,
    ``steps`` the step sizes, ``message`` how the last step was found.
    """

    u: np.ndarray
    converged: bool
    residual: float
    iterations: int
    reason: str
    history: list[float] = field(default_factory=list)
    steps: list[float] = field(default_factory=list)
    message: str = ""


def _failure_reason(exc: Exception) -> str:
    if isinstance(exc, MapFailure):
        return f"map failed: {exc.outcome.reason}"
    return f"map failed: {exc}"


def damped_newton(
    system: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    u0,
    *,
    residual: Callable[[np.ndarray], np.ndarray],
    step: Callable[[np.ndarray, np.ndarray, np.ndarray], Step] = least_squares_step,
    projection: np.ndarray | None = None,
    condition: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
    lower=None,
    upper=None,
    tol: float = 1e-9,
    max_iter: int = 30,
    stop: str = "residual",
    accept_floor: float = 1e-14,
    min_damping: float = 1e-3,
) -> NewtonResult:
    """Damped Newton on the periodicity equations r(u) = P(z(u); p(u)) − z(u) = 0.

    ``system(u)`` returns (r, ∂r/∂u) and ``residual(u)`` r alone; both raise
    :class:`MapFailure` or :class:`ParameterError` where the map fails. The
    equations solved are F = [Qᵀ r; c] = 0 with Q = ``projection`` (default:
    all equations) and the optional ``condition(u) -> (c, ∂c/∂u)`` (a family
    condition, :func:`family_condition`). At each iterate ``step(u, F, ∂F/∂u)``
    gives the step (:func:`least_squares_step`, or :class:`NearestStep` for
    the point nearest to a given one, which also keeps free parameters inside
    their box); the step is halved (at most 12 times) until the full residual
    max|r| is below 1.5 max(max|r(u)|, ``accept_floor``) (or the factor is
    below ``min_damping``, where the map is still defined), and the new
    iterate is clipped to [``lower``, ``upper``].

    Converged when max|r| ≤ ``tol`` and max|c| ≤ ``tol``; it iterates on below
    ``tol`` until the iteration reaches the map's rounding floor, judged by
    ``stop``:

    - ``"residual"``: stop once the residual no longer halves (or is below
      1e-3 ``tol``); a residual that stopped halving for three iterations
      above ``tol`` is a stall;
    - ``"step"``: stop once the step is negligible (≤ 1e-7 of the iterate's
      length in the step's metric, or the residual below 1e-3 ``tol``) or no
      longer shrinks (by half over three steps); a residual that did not
      halve in five iterations above ``tol`` is a stall.

    At most ``max_iter`` steps (``max_iter + 1`` evaluations).
    """
    if stop not in ("residual", "step"):
        raise ParameterError(f"stop={stop!r} must be 'residual' or 'step'")
    u = np.array(u0, float)
    lo = np.full(u.size, -np.inf) if lower is None else np.asarray(lower, float)
    hi = np.full(u.size, np.inf) if upper is None else np.asarray(upper, float)
    history: list[float] = []
    steps: list[float] = []
    message = ""
    res = np.inf

    def result(converged, reason, it):
        return NewtonResult(u, converged, res, it, reason, history, steps, message)

    for it in range(max_iter + 1):
        try:
            r, A = system(u)
            c, C = condition(u) if condition is not None else (np.zeros(0), np.zeros((0, u.size)))
        except (MapFailure, ParameterError) as exc:
            return result(False, _failure_reason(exc), it)
        res = float(np.max(np.abs(r)))
        history.append(res)
        done = res <= tol and (c.size == 0 or float(np.max(np.abs(c))) <= tol)
        F = r if projection is None else projection.T @ r
        J = A if projection is None else projection.T @ A
        if c.size:
            F = np.concatenate([F, c])
            J = np.vstack([J, C])
        if stop == "residual":
            stalled = len(history) >= 2 and res > 0.5 * history[-2]
            if done and (stalled or res <= 1e-3 * tol):
                return result(True, "converged", it)
            if stalled and len(history) >= 4 and history[-1] > 0.5 * history[-4]:
                return result(done, "converged" if done else "stalled above the tolerance", it)
            if it == max_iter:
                break
            st = step(u, F, J)
        else:
            st = step(u, F, J)
            message = st.message
            steps.append(st.size)
            small = st.size <= 1e-7 * max(1.0, st.reference)
            if done and (small or res <= 1e-3 * tol):
                return result(True, "converged", it)
            if done and len(steps) >= 4 and steps[-1] > 0.5 * steps[-4]:
                return result(True, "converged", it)   # the step stagnates at the rounding level
            if len(history) >= 6 and res > tol and res > 0.5 * history[-6]:
                return result(False, "stalled above the tolerance", it)
            if it == max_iter:
                break
        message = st.message
        du = st.du
        lam = 1.0
        for _ in range(12):
            trial = u + lam * du
            try:
                rt = residual(trial)
                if np.max(np.abs(rt)) < max(res, accept_floor) * 1.5 or lam < min_damping:
                    break
            except (MapFailure, ParameterError):
                pass
            lam *= 0.5
        u = np.clip(u + lam * du, lo, hi)
    return result(False, "no convergence within max_iter", max_iter)


__all__ = [
    "ENERGY_STEP", "FD_STEP", "NearestStep", "NewtonResult", "Step", "Unknowns", "at_params",
    "damped_newton", "energy_gradient", "family_condition", "free_unknowns", "least_squares_step",
    "redundancy_basis", "residual", "residual_and_jacobian", "TruncatedStep",
]
