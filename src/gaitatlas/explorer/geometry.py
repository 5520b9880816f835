"""Where a new branch lies relative to the stored ones: distances to their
polylines, and the checks built on them (a seed on a stored branch, a branch
that re-traces one, a branch that leaves and rejoins one, a seed that is a
stored gait seen from another leg's event), and the stored bifurcations near
a point."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from gaitatlas.gaits.poincare import MapFailure
from gaitatlas.hybrid.model import ParameterError


def distances_to_branches(branch_points: Mapping[int, np.ndarray], us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``us``: the distance to the nearest branch of
    ``branch_points`` (branch id -> its points; the polyline through them)
    and that branch's id (−1 if none is stored)."""
    best = np.full(len(us), np.inf)
    which = np.full(len(us), -1)
    for bid, pts in branch_points.items():
        if len(pts) == 0:
            continue
        if len(pts) == 1:
            d = np.linalg.norm(us - pts[0], axis=1)
        else:
            a, ab = pts[:-1], pts[1:] - pts[:-1]
            den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
            rel = us[:, None, :] - a[None, :, :]                      # (points, segments, dim)
            t = np.clip(np.einsum("psi,si->ps", rel, ab) / den, 0.0, 1.0)
            d = np.min(np.linalg.norm(rel - t[:, :, None] * ab[None], axis=2), axis=1)
        closer = d < best
        best[closer], which[closer] = d[closer], bid
    return best, which


def distance_to_branches(branch_points: Mapping[int, np.ndarray], u: np.ndarray) -> tuple[float, int | None]:
    """The distance of one point ``u`` to the nearest stored branch and its id (None if none)."""
    d, which = distances_to_branches(branch_points, np.asarray(u, float)[None, :])
    return float(d[0]), (None if which[0] < 0 else int(which[0]))


def joins_stored_branch(d: np.ndarray, which: np.ndarray, tol: float) -> tuple[int, int] | None:
    """(k, id) if the branch, after it has left every stored branch, comes
    back onto stored branch ``id`` at its point k and runs along it for
    three points: a branch that leaves one branch and rejoins it (or
    another). There PALC slides onto the stored branch (the other half of
    the new branch may not exist in this section, e.g. where the other leg
    would land after the section's touch-down), so the branch ends at the
    junction and the bifurcation there connects the two. ``d``, ``which``:
    each point's distance to the nearest stored branch and its id (−1:
    none); ``tol``: the duplicate tolerance. None otherwise."""
    if len(d) < 4:
        return None
    away = np.flatnonzero(d > 10 * tol)
    if away.size == 0:
        return None
    for k in range(int(away[0]) + 1, len(d) - 2):
        if np.all(d[k:k + 3] < tol) and which[k] >= 0 and np.all(which[k:k + 3] == which[k]):
            return k, int(which[k])
    return None


def retraces_stored_branch(d: np.ndarray, which: np.ndarray, tol: float) -> tuple[int, float] | None:
    """(id, distance) if the branch re-traces stored branch ``id``: a branch
    met a second time from its other end, or a seed whose correction fell
    back onto a stored branch (the switching direction was poor). Its first
    point and its fourth lie on that branch — or its points 3 … 7 do (the
    first ones may still be nearer the parent, as where a branch is reached
    again at the far branch point where it rejoins its parent). ``d``,
    ``which``, ``tol`` as in :func:`joins_stored_branch`."""
    if len(d) >= 8 and np.all(d[3:8] < tol) and np.all(which[3:8] == which[3]) and which[3] >= 0:
        return int(which[3]), float(d[3:8].max())
    k = min(3, len(d) - 1)
    if which[k] >= 0 and which[k] == which[0] and max(d[k], d[0]) < tol:
        return int(which[k]), float(max(d[k], d[0]))
    return None


def relabelled_on_branch(model, pmap, branch_points, seed: np.ndarray, outcome,
                         tol: float) -> tuple[int, float] | None:
    """(id, distance) if a seed whose map failed with ``outcome`` is, seen
    from another leg's event (``model.relabel_seed``: e.g. the other leg lands
    after the section leg's touch-down), a gait within ``2 tol`` of stored
    branch ``id``; None otherwise."""
    try:
        z = model.relabel_seed(pmap, seed, outcome)
    except (MapFailure, ParameterError, ValueError):
        return None
    if z is None:
        return None
    d, which = distance_to_branches(branch_points, z)
    if which is None or not d < 2 * tol:
        return None
    return which, d


def _states(atlas, keys, pattern: str, kind: str, branch_id: int | None = None, period: int = 1):
    """(id, section vector) of every stored bifurcation of ``kind`` or
    ``nonsmooth`` in the pattern on branches of ``period`` (only those on
    ``branch_id`` if given)."""
    for bid, s in atlas.bifurcation_states(pattern, (kind, "nonsmooth"), branch_id, period=period):
        yield bid, np.array([s[k] for k in keys])


def bifurcation_on(atlas, keys, pattern: str, branch_id: int, state: np.ndarray, radius: float) -> int | None:
    """The branch point (or nonsmooth point) of stored branch ``branch_id``
    nearest to ``state``, if closer than ``radius``."""
    near = [(float(np.linalg.norm(v - state)), bid)
            for bid, v in _states(atlas, keys, pattern, "branch_point", branch_id)]
    d, bid = min(near, default=(np.inf, None))
    return bid if d < radius else None


def find_bifurcation(atlas, keys, pattern: str, state: np.ndarray, kind: str, tol: float,
                     period: int = 1) -> int | None:
    """A stored bifurcation of ``kind`` (or nonsmooth) of the pattern on a
    branch of ``period`` within ``tol`` of ``state``."""
    for bid, v in _states(atlas, keys, pattern, kind, period=period):
        if np.linalg.norm(v - state) < tol:
            return bid
    return None


class OrbitPolylines(dict):
    """The stored branches of one pattern and period n > 1 (branch id -> its
    points, as ``_PatternContext.branch_points``), seen as sets of orbits:
    :meth:`items` yields each branch once per section state of its orbits —
    its points z₁ and their images z₂ = P(z₁), …, zₙ (``images(points)``
    gives the list of the n − 1 image polylines) — so every distance of
    this module is the distance to the nearest state of a stored orbit. A
    gait of period n has n section states, each the start of the same
    orbit: a branch found from another of them (a seed that is another
    stride's start, or a branch reached from its other end) is recognised
    as the stored one."""

    def __init__(self, images):
        super().__init__()
        self._images_of = images
        self.images: dict[int, list[np.ndarray]] = {}

    def __setitem__(self, bid, pts) -> None:
        pts = np.asarray(pts, float)
        super().__setitem__(bid, pts)
        self.images[bid] = self._images_of(pts) if len(pts) else []

    def __delitem__(self, bid) -> None:
        super().__delitem__(bid)
        self.images.pop(bid, None)

    def items(self):
        for bid, pts in super().items():
            yield bid, pts
            for img in self.images.get(bid, ()):
                yield bid, img


def orbit_images(pmap, period: int):
    """The function (points z₁ -> the ``period`` − 1 polylines of their images
    z₂ … zₙ under the one-map ``pmap``) of :class:`OrbitPolylines`; a point
    whose map fails is left out of the image polylines."""
    def images(pts: np.ndarray) -> list[np.ndarray]:
        out: list[list[np.ndarray]] = [[] for _ in range(period - 1)]
        for z in pts:
            zk = np.asarray(z, float)
            for k in range(period - 1):
                r = pmap(zk)
                if not r.outcome.ok:
                    break
                zk = r.z.copy()
                out[k].append(zk)
        return [np.array(o).reshape(-1, pts.shape[1]) for o in out]

    return images
