"""Bounding in place at finite J (docs/models.md §6 Decision 5).

At J = ∞ bounding in place is the one-coordinate family of the apex height y
(legs vertical, everything else 0). At finite J each stance pitches the
trunk, so its apex state has φ̇ ≠ 0, swinging legs and a horizontal velocity
that alternates from flight to flight (the stride length is 0). By the
fore–aft mirror symmetry combined with time reversal the start apex has
φ = 0, α_F = −α_H and α̇_F = α̇_H.

:func:`bounding_in_place` finds it by Gauss–Newton on these symmetric
states (unknowns ẋ, φ̇, α_H, α̇_H at the given y; all eight equations
P(z) = z and a zero stride length, which keeps it off the moving branches
with the same mirror symmetry), continued

1. in s = 1/J from 0 (the J = ∞ state) to the asked J at the family's start
   height ``IN_PLACE_START``, then
2. in y from the nearest member already found at these parameters.

Imposing the symmetry keeps the continuation on the symmetric family where
asymmetric branches cross it (the in-place branch points). Maps at rtol = atol = 1e-12, Jacobians by central differences (step 1e-7);
a member is accepted when |P(z) − z| ≤ 1e-10 in every coordinate. Members
are cached per parameter set, so the scan's many calls march short steps.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from gaitatlas.models.base import FamilyNotFound

#: a member is periodic to this (every coordinate of P(z) − z)
TOL = 1e-10
#: Newton iterations per step
MAX_ITER = 10
#: the smallest continuation step (in 1/J and in y) before giving up
MIN_STEP = 1e-5

_CACHE: dict[tuple, dict] = {}


def _pmap(params: Mapping[str, float]):
    from gaitatlas.gaits.poincare import PoincareMap

    return PoincareMap("quadruped_pairs", "bounding", dict(params), rtol=1e-12, atol=1e-12)


def _embed(keys) -> np.ndarray:
    """E (8 × 5): the symmetric apex states z = E u, u = (ẋ, y, φ̇, α_H, α̇_H),
    φ = 0, α_F = −α_H, α̇_F = α̇_H."""
    E = np.zeros((len(keys), 5))
    for name, col, sign in (("xd", 0, 1), ("y", 1, 1), ("phid", 2, 1), ("alpha_H", 3, 1),
                            ("alphad_H", 4, 1), ("alpha_F", 3, -1), ("alphad_F", 4, 1)):
        E[keys.index(name), col] = sign
    return E


def _newton(pm, z0: np.ndarray, yi: int) -> np.ndarray:
    """Gauss–Newton for P(z) = z on the symmetric states (y held): four
    unknowns, eight equations (a solution solves all of them)."""
    from gaitatlas.gaits.poincare import MapFailure

    E = _embed(pm.keys)
    u = np.linalg.lstsq(E, z0, rcond=None)[0]
    free = [0, 2, 3, 4]
    n = z0.size
    for _ in range(MAX_ITER):
        z = E @ u
        try:
            J, pz = pm.jacobian(z, 1e-7)
        except MapFailure as exc:
            raise FamilyNotFound(str(exc)) from None
        # the stride length (0: in place) is the ninth equation: without it the
        # iteration may slide onto a moving branch with the same mirror symmetry
        length = pm(z).length
        F = np.append(pz - z, length)
        if np.max(np.abs(F)) <= TOL:
            return z
        dl = np.zeros(len(free))
        for c, j in enumerate(free):
            h = 1e-7 * max(1.0, abs(u[j]))
            up, um = u.copy(), u.copy()
            up[j] += h
            um[j] -= h
            rp, rm = pm(E @ up), pm(E @ um)
            if not (rp.outcome.ok and rm.outcome.ok):
                raise FamilyNotFound(rp.outcome.reason if not rp.outcome.ok else rm.outcome.reason)
            dl[c] = (rp.length - rm.length) / (2 * h)
        A = np.vstack([((J - np.eye(n)) @ E)[:, free], dl])
        du = np.linalg.lstsq(A, -F, rcond=None)[0]
        if not np.all(np.isfinite(du)) or np.max(np.abs(du)) > 0.3:
            raise FamilyNotFound("Newton step too large")
        u[free] += du
    z = E @ u
    r = pm(z)
    if r.outcome.ok and max(np.max(np.abs(r.z - z)), abs(r.length)) <= TOL:
        return z
    raise FamilyNotFound("Newton did not converge")


def _march(solve, s0: float, z0: np.ndarray, s1: float, h0: float, prev=None,
           out: list | None = None) -> list[tuple[float, np.ndarray]]:
    """Natural-parameter continuation of solve(s, guess) from (s0, z0) to s1
    (secant predictor, step halved on failure); the members found are
    appended to ``out`` (also when it fails on the way)."""
    out = [] if out is None else out
    s, z = s0, z0
    h = h0
    while (s1 - s) * np.sign(s1 - s0) > 1e-15:
        t = s + np.sign(s1 - s0) * min(h, abs(s1 - s))
        guess = z if prev is None else z + (z - prev[1]) * (t - s) / (s - prev[0])
        try:
            zt = solve(t, guess)
        except FamilyNotFound:
            h /= 2
            if h < MIN_STEP:
                raise
            continue
        prev = (s, z)
        s, z = t, zt
        out.append((s, z))
        h = min(h * 1.5, h0)
    return out


def _key(params: Mapping[str, float]) -> tuple:
    return tuple(sorted((k, float(v)) for k, v in params.items()))


def bounding_in_place(y: float, params: Mapping[str, float]) -> dict[str, float] | None:
    """The apex state of bounding in place with apex height ``y`` (l0) at
    ``params``; None at J = ∞ (the one-coordinate state)."""
    from gaitatlas.models._spring_trunk.declare import IN_PLACE_START

    from .dynamics import SPEC

    p = SPEC.params_dict(SPEC.params(params))
    J = float(p["J"])
    if math.isinf(J):
        return None
    key = _key(p)
    entry = _CACHE.get(key)
    pm = _pmap(p)
    yi = pm.keys.index("y")
    if entry is None:
        # 1. from J = inf at the start height, in s = 1/J
        rigid = _pmap({**p, "J": math.inf})
        z_inf = rigid.vector({"y": IN_PLACE_START})
        z0 = pm.vector({k: v for k, v in zip(rigid.keys, z_inf)})

        def at_s(s, guess):
            return _newton(pm.with_params({"J": 1.0 / s}), guess, yi)

        s_t = 1.0 / J
        s_first = min(1e-3, s_t)
        try:
            first = at_s(s_first, z0)
            path = _march(at_s, s_first, first, s_t, h0=min(0.05, s_t))
        except FamilyNotFound as exc:
            _CACHE[key] = entry = {"members": [], "failure": (
                f"bounding in place is not reached from J = inf at y0 = {IN_PLACE_START:g} "
                f"by continuation in 1/J ({exc}); explore with --pattern pronking")}
            raise FamilyNotFound(entry["failure"]) from None
        z_start = path[-1][1] if path else first
        _CACHE[key] = entry = {"members": [(IN_PLACE_START, z_start)], "failure": None}
    if entry["failure"]:
        raise FamilyNotFound(entry["failure"])
    members = entry["members"]
    ys = np.array([m[0] for m in members])
    i = int(np.argmin(np.abs(ys - y)))
    y0, z0 = members[i]
    if abs(y0 - y) > 1e-14:
        prev = None
        # the neighbour on the other side gives the secant predictor
        for j in (i - 1, i + 1):
            if 0 <= j < len(members) and (members[j][0] - y0) * (y - y0) < 0:
                prev = members[j]

        def at_y(t, guess):
            g = guess.copy()
            g[yi] = t
            return _newton(pm, g, yi)

        path: list = []
        try:
            _march(at_y, y0, z0, y, h0=0.05 * max(1.0, abs(y0)), prev=prev, out=path)
        finally:
            members.extend(path)
            members.sort(key=lambda m: m[0])
        z = path[-1][1]
    else:
        z = z0
    return pm.as_dict(z)
