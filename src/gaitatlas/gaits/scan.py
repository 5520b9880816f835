"""Scans along bouncing in place: where Floquet multipliers cross ±1.

Bouncing in place of a footfall pattern (all legs vertical, ẋ = 0) is a
periodic orbit for every value of one section coordinate, the family's key:
the touch-down speed ẏ0 < 0 at a touch-down section (docs/models.md B8), the
apex height at an apex section. The model's
:class:`~gaitatlas.models.base.StartingFamily` of the pattern names the key,
where the family starts and in which direction it runs (without one: ``yd``
from −0.02 downward). Moving along the family maps the section state onto
itself, so the key's column of the monodromy matrix is its unit vector
(multiplier +1, the family direction) and the other multipliers are those of
the block without the key's row and column (by the fore–aft mirror symmetry
it splits further into the odd and even directions); a bifurcation is where
one of them crosses +1 (a new branch, e.g. forward hopping) or −1 (period
doubling). The scan tracks det(J_odd ∓ I) on a grid of the key and refines
every sign change by Brent's method. (Field names ``yd0`` hold the key's
value whatever the key is.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from scipy.optimize import brentq

from gaitatlas.hybrid.model import ParameterError

from .poincare import MapFailure, PoincareMap


@dataclass(frozen=True)
class Crossing:
    yd0: float
    multiplier: int
    eigenvector: dict[str, float]
    eigenvalue: complex


@dataclass
class ScanResult:
    pattern: str
    end_yd0: float
    end_reason: str
    crossings: list[Crossing] = field(default_factory=list)
    grid: np.ndarray | None = None
    fd_step: float = 1e-6
    key: str = "yd"

    def as_dict(self) -> dict:
        return {
            "pattern": self.pattern,
            "key": self.key,
            "end": {"yd0": self.end_yd0, "reason": self.end_reason},
            "crossings": [
                {"yd0": c.yd0, "multiplier": c.multiplier, "eigenvector": c.eigenvector}
                for c in self.crossings
            ],
            "fd_step": self.fd_step,
        }


def in_place_state(pmap: PoincareMap, yd0: float, key: str = "yd") -> np.ndarray:
    """The in-place section state with the family coordinate ``key`` at ``yd0``."""
    return pmap.vector({key: yd0})


def _odd_block(pmap: PoincareMap, yd0: float, step: float, key: str = "yd") -> np.ndarray:
    jac, _ = pmap.jacobian(in_place_state(pmap, yd0, key), step)
    keep = [i for i, k in enumerate(pmap.keys) if k != key]
    return jac[np.ix_(keep, keep)]


def family_of(pmap: PoincareMap):
    """The model's starting family of the map's pattern (key, start,
    direction), or the default one (``yd`` from −0.02 downward)."""
    from gaitatlas.models import get_model
    from gaitatlas.models.base import StartingFamily

    for fam in get_model(pmap.spec.name).starting_families():
        if fam.pattern == pmap.pattern.name:
            return fam
    return StartingFamily(pmap.pattern.name)


def find_in_place_end(pmap: PoincareMap, tol: float = 1e-10, *, key: str = "yd", start: float = -1e-3,
                      direction: int = -1) -> tuple[float, str]:
    """The value of the family coordinate ``key`` (from ``start`` in
    ``direction``) where bouncing in place stops existing, and why; by
    default the touch-down speed ẏ0 < 0."""
    d = 1.0 if direction > 0 else -1.0
    ok = start
    step = 1.0
    bad = start + d * step
    reason = ""
    while True:
        r = pmap(in_place_state(pmap, bad, key))
        if not r.outcome.ok:
            reason = r.outcome.reason
            break
        ok = bad
        step *= 2.0
        bad = start + d * step
        if step > 1e4:
            raise MapFailure(r.outcome)
    while abs(ok - bad) > tol:
        mid = 0.5 * (ok + bad)
        r = pmap(in_place_state(pmap, mid, key))
        if r.outcome.ok:
            ok = mid
        else:
            bad = mid
            reason = r.outcome.reason
    return ok, reason


#: the largest |P(z) − z| of the scan's in-place start (a family that is not
#: one-coordinate at the given parameters is refused)
IN_PLACE_RESIDUAL = 1e-6

#: halvings of a grid interval in which two multipliers pass ±1 (or a complex
#: pair meets on the real axis beyond it): crossings closer than the grid
#: spacing / 2**MAX_SPLIT_DEPTH stay unresolved
MAX_SPLIT_DEPTH = 12


def _split_brackets(evaluate, col, a, va, b, vb, depth):
    """Sub-intervals of [a, b] whose ends have opposite signs of test ``col``
    (det(J_odd ∓ I)), found by halving while the ends' counts of real
    multipliers beyond ±1 differ by two or more. ``va``, ``vb`` = (test value,
    count) at a and b."""
    changes = np.sign(va[0]) * np.sign(vb[0]) < 0
    if abs(vb[1] - va[1]) < 2 or depth == 0:
        return [(a, b)] if changes else []
    mid = 0.5 * (a + b)
    try:
        tests, counts = evaluate(mid)
    except MapFailure:
        return [(a, b)] if changes else []
    vm = (tests[col], counts[col])
    return (_split_brackets(evaluate, col, a, va, mid, vm, depth - 1)
            + _split_brackets(evaluate, col, mid, vm, b, vb, depth - 1))


def check_in_place_start(pmap: PoincareMap, key: str, start: float, family=None) -> None:
    """Raise ParameterError unless the in-place state with ``key`` = ``start``
    is a periodic motion of ``pmap`` (within IN_PLACE_RESIDUAL): a family that
    is not the one-coordinate in-place family at these parameters. A
    ``family`` (:class:`~gaitatlas.models.base.StartingFamily`) with a
    ``state`` gives the state instead where it is not one-coordinate."""
    from gaitatlas.models.base import FamilyNotFound

    z0 = in_place_state(pmap, start, key)
    if family is not None and family.state is not None:
        try:
            st = family.state(start, pmap.params)
        except FamilyNotFound as exc:
            raise ParameterError(f"pattern {pmap.pattern.name}: {exc}") from None
        if st is not None:
            z0 = pmap.vector(st)
    r0 = pmap(z0)
    if not r0.outcome.ok:
        raise ParameterError(f"{key}={start:g} is no in-place motion of pattern {pmap.pattern.name}: "
                             f"{r0.outcome.reason}")
    if not np.max(np.abs(r0.z - z0)) <= IN_PLACE_RESIDUAL:
        raise ParameterError(f"the in-place start {key}={start:g} of pattern {pmap.pattern.name} is not "
                             f"periodic at these parameters (|P(z) - z| = {np.max(np.abs(r0.z - z0)):.1e}): "
                             f"the family is not the one-coordinate in-place family here")


def scan_in_place(
    model: str | None,
    pattern: str,
    params: Mapping[str, float] | None = None,
    *,
    points: int = 400,
    yd_start: float | None = None,
    key: str | None = None,
    direction: int | None = None,
    xtol: float = 1e-8,
    fd_step: float = 1e-6,
    rtol: float = 1e-12,
    atol: float = 1e-12,
) -> ScanResult:
    """Every value of the family coordinate between ``yd_start`` and the
    family's end where a multiplier of the odd block crosses ±1.

    ``model`` None is the default model; ``pattern`` one of its footfall
    patterns (for the biped e.g. ``"asymmetric-double-stance"``). The family
    coordinate ``key``, its start ``yd_start`` and ``direction`` default to
    the model's starting family of the pattern (the biped's: ẏ0 from −0.02
    downward).

    ``points`` grid points (uniform in ẏ0) bracket the sign changes, each
    refined by Brent's method to ``xtol``. Two crossings between neighbouring
    grid points cancel in the determinant; they are found by halving the
    interval wherever the number of real multipliers beyond ±1 changes by two
    or more (down to the grid spacing / 2**MAX_SPLIT_DEPTH).

    The monodromy is a central difference with relative step ``fd_step`` of
    maps integrated at ``rtol``/``atol`` (map errors near 1e-13, so the
    rounding error of the entries is near 1e-7). Close to full compression
    the entries grow large and the map turns strongly nonlinear on the scale
    of a larger step: there the crossings move with the step (at 1e-5 the
    two last ones on running in place are lost), which is why the step is
    small and the integration tight.
    """
    if points < 10:
        raise ParameterError(f"points={points} must be >= 10")
    pmap = PoincareMap(model, pattern, params, rtol=rtol, atol=atol)
    fam = family_of(pmap)
    key = fam.key if key is None else key
    direction = fam.direction if direction is None else direction
    yd_start = fam.start if yd_start is None else yd_start
    if key not in pmap.keys:
        raise ParameterError(f"key {key!r} is not a section coordinate of pattern {pmap.pattern.name}; "
                             f"allowed: {', '.join(pmap.keys)}")
    d = 1 if direction > 0 else -1
    if key == "yd" and d < 0 and not yd_start < 0:
        raise ParameterError(f"yd_start={yd_start:g} must be negative (a downward touch-down)")
    check_in_place_start(pmap, key, yd_start)
    end, reason = find_in_place_end(pmap, key=key, start=yd_start, direction=d)
    if (end - yd_start) * d < 0:
        raise ParameterError(f"yd_start={yd_start:g} lies beyond the family's end at {end:g}")
    margin = 1e-5 * abs(end)
    grid = np.linspace(yd_start, end - d * margin, points)
    m = len(pmap.keys) - 1
    eye = np.eye(m)

    seen: dict[float, tuple] = {}
    blocks: dict[float, np.ndarray] = {}

    def evaluate(yd):
        """det(J_odd − I), det(J_odd + I) and the numbers of real multipliers
        beyond +1 and beyond −1 (each value of the key once: Brent's method
        starts at the grid points, and both tests halve the same intervals;
        the odd block kept for the located crossings' eigenvectors)."""
        yd = float(yd)
        if yd not in seen:
            J = blocks[yd] = _odd_block(pmap, yd, fd_step, key)
            w = np.linalg.eigvals(J)
            real = w[np.abs(w.imag) <= 1e-9 * np.maximum(1.0, np.abs(w))].real
            seen[yd] = ((np.linalg.det(J - eye), np.linalg.det(J + eye)),
                        (int(np.sum(real > 1)), int(np.sum(real < -1))))
        return seen[yd]

    vals, counts = [], []
    for k, yd in enumerate(grid):
        try:
            v, c = evaluate(yd)
        except MapFailure:
            # a perturbed map fails this close to full compression: stop here
            grid = grid[:k]
            break
        vals.append(v)
        counts.append(c)
    crossings: list[Crossing] = []
    for col, mult in ((0, 1), (1, -1)):
        brackets = []
        for i in range(len(grid) - 1):
            a, b = grid[i], grid[i + 1]
            fa, fb = vals[i][col], vals[i + 1][col]
            # two multipliers beyond ±1 appearing or vanishing between two
            # grid points are two crossings (their det sign changes cancel) or
            # a complex pair meeting on the real axis: halving tells them apart
            brackets += _split_brackets(evaluate, col, a, (fa, counts[i][col]), b, (fb, counts[i + 1][col]),
                                        MAX_SPLIT_DEPTH)
        for a, b in brackets:
            root = brentq(lambda yd: evaluate(yd)[0][col], a, b, xtol=xtol, rtol=1e-15)
            # Brent's root is its last trial (evaluated): its block is kept
            J = blocks.get(float(root))
            if J is None:
                J = _odd_block(pmap, root, fd_step, key)
            w, V = np.linalg.eig(J)
            j = int(np.argmin(np.abs(w - mult)))
            v = np.real(V[:, j])
            v /= np.linalg.norm(v)
            if v[np.argmax(np.abs(v))] < 0:
                v = -v
            keys = [k for k in pmap.keys if k != key]
            crossings.append(Crossing(float(root), mult, {k: float(x) for k, x in zip(keys, v)},
                                      complex(w[j])))
    crossings.sort(key=lambda c: d * c.yd0)  # from the start outward
    return ScanResult(pmap.pattern.name, float(end), reason, crossings, grid, fd_step, key)
