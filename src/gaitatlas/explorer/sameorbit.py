"""A branch that runs along a stored branch of another section pattern: the
same gaits seen from another section (docs/models.md M41).

Two patterns whose sections have the same coordinates and whose maps end at
the same event (:func:`compatible_patterns`: the model's ``keys``,
``half_stride`` and ``section_touchdown_leg`` of its patterns; the biped's
two half-stride double-stance sections, the right touch-down with the left
leg in stance) are one map wherever both fire the same events: a periodic
orbit of one is a periodic orbit of the other, in the same coordinates, and
one branch of gaits is followed twice, once from each pattern's bifurcations.
Where a new branch's points lie on a stored branch of such a pattern (closer
than the duplicate tolerance to its polyline) and its own map fixes that
branch's gaits next to them (the stored points nearest its first, middle and
last points on it: |P(z) − z| ≤ MAX_RESIDUAL, the same footfall events in
both maps) and it ends where the stored branch ends, it is that branch seen
from its own section: from its start to its end (its first points may still
lie nearer the parent, as
:func:`~.geometry.retraces_stored_branch` allows) it is not stored, the task a
duplicate of the stored branch (connected to the task's bifurcation); where
it joins the stored branch after leaving every branch and runs along it to its
end, it ends at the junction ("rejoins branch N (the same gait seen from the P
section)"), joined to it there by a ``nonsmooth_end`` bifurcation (M26's and
M35's kind: the gaits go on as branch N). A branch that leaves the stored one
again (its map goes on past that branch's end) or ends inside it is stored
whole: its gaits past the end, and its end, are its own (the biped's skipping
in place in symmetric-single-double-stance stops at E 1.0151, inside the
symmetric-double-stance branch, where its continuation reads the simultaneous
touch-downs apart, and the timed stage goes on from there along gaits that
branch does not hold).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import distances_to_branches
from .options import MAX_RESIDUAL

#: the kind of the junction of a branch that joins the same gait's stored branch
JOIN_KIND = "nonsmooth_end"
#: a branch re-traces the stored one from its start if it lies on it from this point on
#: (the first points may still lie nearer the parent: :func:`~.geometry.retraces_stored_branch`)
FIRST_ON = 3
#: a junction: this many points on the stored branch, to the new branch's end
JOIN_POINTS = 3


@dataclass
class SameGait:
    """A stored branch ``which`` of ``pattern`` that a new branch runs along
    from its point ``k`` to its end (``start``: from its start), the largest
    distance of those points to its polyline and the largest |P(z) − z| of the
    new branch's map at that branch's checked gaits."""

    which: int
    pattern: str
    k: int
    start: bool
    distance: float
    residual: float

    def words(self) -> str:
        return f"the same gait seen from the {self.pattern} section"


def compatible_patterns(ex, pattern: str) -> list[str]:
    """The model's other patterns whose sections have ``pattern``'s
    coordinates and whose maps end at the same event (half a stride or a
    whole one, the same touch-down leg): where both maps fire the same
    events they are one map."""
    layer = ex.model.gait_layer()
    own = layer.patterns[pattern]
    return [name for name, q in layer.patterns.items()
            if name != pattern and tuple(q.keys) == tuple(own.keys) and q.half_stride == own.half_stride
            and q.section_touchdown_leg == own.section_touchdown_leg]


def _events(fam, z) -> tuple[str, ...]:
    return tuple(n for _, n in fam.evaluate(z).events if not n.startswith("arm_"))


def map_residual(ex, pattern: str, other: str, z) -> float:
    """|P(z) − z| (max norm) of ``pattern``'s map at a gait ``z`` of ``other``'s,
    inf where the map fails or the two maps fire other events at z."""
    own, theirs = ex.context(pattern).family, ex.context(other).family
    try:
        ev = own.evaluate(np.asarray(z, float))
        res = float(np.max(np.abs(ev.image - z)))
        if _events(own, z) != _events(theirs, z):
            return np.inf
    except Exception:  # noqa: BLE001 - the map fails there: not its gait
        return np.inf
    return res


def _nearest_stored(pts: np.ndarray, u) -> np.ndarray:
    return pts[int(np.argmin(np.linalg.norm(pts - np.asarray(u, float), axis=1)))]


def same_gait_branch(ex, pattern: str, period: int, points) -> SameGait | None:
    """The stored branch of a compatible pattern (:func:`compatible_patterns`)
    that the branch of ``points`` (of ``pattern``, period 1) runs along to its
    end, from its start or from a junction (module docstring), and ends where
    that one ends (its last point within the duplicate tolerance of the stored
    branch's first or last one), or None."""
    points = np.asarray(points, float)
    n = len(points)
    if period != 1 or n < 2:
        return None
    tol = ex.opt.duplicate_tol
    found = None
    for other in compatible_patterns(ex, pattern):
        ctx = ex.context(other)
        if not ctx.branch_points:
            continue
        d, which = distances_to_branches(ctx.branch_points, points)
        if not (d[-1] < tol and which[-1] >= 0):
            continue
        w = int(which[-1])
        on = (d < tol) & (which == w)
        k = n - 1
        while k > 0 and on[k - 1]:
            k -= 1
        start = k <= min(FIRST_ON, n - 1)
        if not start and (n - k < JOIN_POINTS or not np.any(d[:k] > 10 * tol)):
            continue
        pts = ctx.branch_points[w]
        if not min(np.linalg.norm(points[-1] - pts[0]), np.linalg.norm(points[-1] - pts[-1])) < tol:
            continue   # it ends inside the stored branch: an end of its own
        checked = {k, (k + n - 1) // 2, n - 1}
        res = max(map_residual(ex, pattern, other, _nearest_stored(pts, points[j])) for j in checked)
        if not res <= MAX_RESIDUAL:
            continue
        got = SameGait(w, other, 0 if start else k, start, float(np.max(d[k:])), res)
        if found is None or got.k < found.k:
            found = got
    return found


def join_same_gait(ex, pattern: str, bid: int, last, point_idx: float, same: SameGait) -> None:
    """Inside the caller's transaction: the JOIN_KIND bifurcation at the last
    point (record ``last``) of branch ``bid`` of ``pattern``, cut where it
    joins stored branch ``same.which`` of another section (M41), on both."""
    from gaitatlas.atlas import BifurcationRecord

    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        JOIN_KIND, pattern, last.state, last.energy, last.speed, [], last.multipliers, bid, point_idx, None,
        detail={"goes_on_as": same.which, "pattern": same.pattern, "distance": same.distance,
                "residual": same.residual, "same_gait": True}))
    ex.atlas.connect(bif, bid, "on")
    ex.atlas.connect(bif, same.which, "on")
