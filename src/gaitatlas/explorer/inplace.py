"""The in-place scan's +1 crossings checked with the exact monodromy (docs/models.md M35).

The scan (:func:`~gaitatlas.gaits.scan.scan_in_place`) finds where det(J_odd − I)
changes sign with central-difference monodromies. Near full compression the
entries of J reach 10⁴ and the extra multiplier is the small eigenvalue of a
block whose entries cancel to that size: the differences' error moves it by
O(0.1), so they report +1 crossings that the map does not have (the biped's
hopping in place at E 19.7685: the differences read μ = 1.0000000, the exact
monodromy −0.00129, and the map itself, P(u ± a v) − (u ± a v) = ∓0.0895 a
from a = 1e-3 to 1e-6, agrees with the exact one) or locate them off
(running in place: E 9.7405 for the exact 9.8150). So each +1 crossing is
checked with the model's exact monodromy (variational equations, M25)
wherever that has one: kept where J − I is rank-deficient there to
BRANCH_POINT_SV; else the exact crossing is looked for within
:data:`RELOCATE_SPACINGS` grid spacings of the scan's and taken instead; where
there is none the crossing is not a branch point (stored as ``nonsmooth``,
its ``detail`` saying why, and no branch is queued: §2 Decision 23).

The −1 crossings (period doublings) are checked the same way
(``multiplier=-1``, docs/models.md M43): kept where the exact monodromy has a
multiplier within PERIOD_DOUBLING_TOL of −1, else relocated onto the exact
crossing (det(J_odd + I)) within the same window, else ``nonsmooth`` (hopping
in place at E 9.8965: the differences read −1, the exact monodromy's
multipliers are 0, 6e-5, 0.954, 1 and 1.3e4, and so is the map's difference
quotient along the differences' eigenvector, |P(u + a v) − u + a v| / a = 0.96
from a = 1e-3 to 1e-7).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from gaitatlas.gaits.scan import in_place_state

from .options import BRANCH_POINT_SV, PERIOD_DOUBLING_TOL

#: the window (in the scan's grid spacings, either side) in which an in-place
#: +1 crossing the exact monodromy does not confirm is looked for again
RELOCATE_SPACINGS = 2.0
#: samples of det(J_odd − I) in that window
RELOCATE_SAMPLES = 17
#: the note of a task from a relocated crossing: its branch is followed with the exact
#: monodromy (the differences mislocated the crossing; next to full compression their
#: Newton steps do not converge: the biped's E 9.8187, residual 2.8e-9 after 15 iterations)
EXACT_NOTE = " (exact monodromy: a relocated crossing, M35)"


@dataclass
class CheckedCrossing:
    """An in-place +1 crossing after the exact check: ``key_value`` (the
    family coordinate), ``J`` (the monodromy stored with it: the exact one
    where it was computed, else None: the caller's), ``sigma2`` (σ₂ of J − I,
    NaN where not computed), ``eigenvector`` (the new branch's direction,
    None: the scan's), ``kind`` ("branch_point" or "nonsmooth") and
    ``detail`` (what the check found, for the bifurcation's detail)."""

    key_value: float
    kind: str = "branch_point"
    #: (None where the crossing is confirmed: it is stored with the differences' J, as before M35)
    J: np.ndarray | None = None
    sigma2: float = float("nan")
    eigenvector: np.ndarray | None = None
    detail: dict = field(default_factory=dict)


def exact_monodromy(pmap, z):
    """The exact monodromy of ``pmap`` at ``z``, or None where the model has
    none (or the variational run fails there)."""
    try:
        return pmap.jacobian(z, method="exact")[0]
    except Exception:  # noqa: BLE001 - no exact Jacobians, or a failing run: keep the scan's
        return None


def _odd(pmap, key, J):
    keep = [i for i, k in enumerate(pmap.keys) if k != key]
    return J[np.ix_(keep, keep)], keep


def _odd_test(pmap, key, v, multiplier=1):
    J = exact_monodromy(pmap, in_place_state(pmap, v, key))
    if J is None:
        return np.nan
    A, _ = _odd(pmap, key, J)
    return float(np.linalg.det(A - multiplier * np.eye(A.shape[0])))


def _sigma2(J) -> float:
    return float(np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)[-2])


def _direction(pmap, key, J, multiplier=1) -> np.ndarray:
    """The unit null vector of the odd block of J − ``multiplier`` I (zero along ``key``)."""
    A, keep = _odd(pmap, key, J)
    v = np.linalg.svd(A - multiplier * np.eye(A.shape[0]))[2][-1]
    out = np.zeros(len(pmap.keys))
    out[keep] = v
    return out / np.linalg.norm(out)


def _measure(J, multiplier) -> float:
    """How far J is from having the crossing: σ₂ of J − I (+1: the family's own
    +1 is the other null direction), |μ + 1| of the multiplier nearest −1 (−1, M43)."""
    if multiplier == 1:
        return _sigma2(J)
    return float(np.min(np.abs(np.linalg.eigvals(J) + 1.0)))


def check_crossing(pmap, key: str, value: float, spacing: float, energy, multiplier: int = 1) -> CheckedCrossing:
    """The ``multiplier`` (+1, or −1: M43) crossing the scan found at ``key`` =
    ``value`` of the in-place family of ``pmap`` (an accurate map), checked
    with the exact monodromy (module docstring). ``spacing``: the scan's grid
    spacing; ``energy``: the family's energy at a key value (for the detail).
    ``sigma2`` is σ₂ of J − I for +1, |μ + 1| for −1."""
    tol, label = (BRANCH_POINT_SV, "M35") if multiplier == 1 else (PERIOD_DOUBLING_TOL, "M43")
    J = exact_monodromy(pmap, in_place_state(pmap, value, key))
    if J is None:
        return CheckedCrossing(value)
    s2 = _measure(J, multiplier)
    if s2 <= tol:
        return CheckedCrossing(value, sigma2=s2)   # (stored as before: the differences' J)
    mu = np.linalg.eigvals(_odd(pmap, key, J)[0])
    near = complex(mu[np.argmin(np.abs(mu - multiplier))])
    found = (f"the exact monodromy's σ₂ of J − I there is {s2:.2g} (its multiplier nearest +1 {near.real:.6g})"
             if multiplier == 1 else f"the exact monodromy's multiplier nearest −1 there is {near.real:.6g}")
    w = RELOCATE_SPACINGS * abs(spacing)
    grid = np.linspace(value - w, value + w, RELOCATE_SAMPLES)
    tests = np.array([_odd_test(pmap, key, v, multiplier) for v in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], tests[:-1], tests[1:]):
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb < 0:
            roots.append(brentq(lambda v: _odd_test(pmap, key, v, multiplier), a, b, xtol=1e-12))
    for r in sorted(roots, key=lambda r: abs(r - value)):
        Jr = exact_monodromy(pmap, in_place_state(pmap, r, key))
        if Jr is not None and _measure(Jr, multiplier) <= tol:
            return CheckedCrossing(r, J=Jr, sigma2=_measure(Jr, multiplier),
                                   eigenvector=_direction(pmap, key, Jr, multiplier),
                                   detail={"relocated": {"from_energy": float(energy(value)),
                                                         "why": f"{found} ({label})"}})
    sign = "+1" if multiplier == 1 else "−1"
    return CheckedCrossing(value, kind="nonsmooth", J=J, sigma2=s2, detail={
        "not_a_branch_point": (f"the finite-difference monodromy's {sign} crossing at E {energy(value):.6g} is not "
                               f"the map's: {found}, and none within {RELOCATE_SPACINGS:g} grid spacings "
                               f"({label})")})


def task_context(ex, task):
    """The pattern context a task is followed in: its pattern's, with the exact
    monodromy for a task from a relocated in-place crossing (EXACT_NOTE)."""
    ctx = ex.context(task.pattern, task.period)
    if task.period != 1 or not (task.note or "").endswith(EXACT_NOTE):
        return ctx
    key = ("exact context", task.pattern)
    if key not in ex.ctx:
        from gaitatlas.continuation.gaits import GaitFamily

        ex.ctx[key] = type(ctx)(ctx.pmap, GaitFamily(ctx.pmap, ex.opt.fd_step, "exact"), ctx.branch_points)
    return ex.ctx[key]
