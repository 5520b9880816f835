"""The bifurcations of the default atlas (``gaitatlas explore biped``), checked
independently of the explorer (issue 18, item 6).

The explorer locates branch points and period doublings with its own
continuation test functions and its (one-sided, at kinks) monodromy. Here,
for every one stored on an event-driven pattern:

- the ``solve_ivp`` oracle (``hybrid/reference.py``, rtol 1e-12) maps the
  stored state back onto itself: |P(z) − z| ≤ 1e-8;
- on the branch it was found on, the multiplier crosses the circle where
  it says: between the stored points on either side, the real multiplier
  nearest −1 (period doubling) or the one nearest +1 other than the
  family's trivial one (branch point) moves from one side of −1 (+1) to
  the other, with Jacobians by central differences of the engine's map at
  rtol 1e-12 (``PoincareMap.jacobian``, not the explorer's monodromy). Where
  the map has a kink at a neighbour (two events trade places, the split
  in-place orbits) central differences mean nothing and the point is
  counted as kinked instead;
- a branch point lies on at least two stored branches (within 3 × the seed
  amplitude): two branches do meet there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitatlas.atlas import Atlas
from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.explorer import ExploreOptions
from gaitatlas.explorer.geometry import distances_to_branches
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.models import get_model

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("default_atlas")]


def _real(mu):
    mu = np.asarray(mu)
    return mu[np.abs(mu.imag) < 1e-9].real


def _extra(J, kind):
    """The signed distance of the multiplier that crosses: μ + 1 of the real one
    nearest −1, or μ − 1 of the real one second nearest +1 (the nearest is the
    family's trivial multiplier); None if there is no such real multiplier."""
    mu = _real(np.linalg.eigvals(J))
    if kind == "period_doubling":
        return None if mu.size == 0 else float(mu[np.argmin(np.abs(mu + 1))] + 1)
    if mu.size < 2:
        return None
    order = np.argsort(np.abs(mu - 1))
    return float(mu[order[1]] - 1)


def test_branch_points_and_period_doublings_of_the_default_atlas(default_atlas_path):
    layer = get_model("biped").gait_layer()
    amp = ExploreOptions().seed_amplitude
    with Atlas.open(default_atlas_path) as a:
        bifs = [b for b in a.bifurcations() if b["kind"] in ("branch_point", "period_doubling")
                and b["pattern"] in layer.patterns]
        places = a.bifurcation_places()
        points = {b["id"]: a.points(b["id"]) for b in a.branches()}
        patterns = {b["id"]: b["pattern"] for b in a.branches()}
    maps = {p: PoincareMap("biped", p, rtol=1e-12, atol=1e-12) for p in {b["pattern"] for b in bifs}}
    fams = {p: GaitFamily(m, 1e-6) for p, m in maps.items()}
    counts = {"periodic": 0, "crossing": 0, "kinked": 0, "meeting": 0}
    kinds = {"branch_point": 0, "period_doubling": 0}
    for b in bifs:
        m = maps[b["pattern"]]
        kinds[b["kind"]] += 1
        z = m.vector(b["state"])
        z_ref, _, _, _, _ = reference_poincare_map(m, z)
        assert z_ref is not None, b
        assert np.max(np.abs(z_ref - z)) <= 1e-8, (b["id"], b["kind"], np.max(np.abs(z_ref - z)))
        counts["periodic"] += 1
        bid, idx = places[b["id"]]
        if bid not in points:  # found while seeding: the branch it lies on
            bid = b["branches"][0]
        pts = [m.vector(p["state"]) for p in points[bid]]
        if idx is None:  # the stored point nearest to it
            idx = int(np.argmin([np.linalg.norm(x - z) for x in pts]))
        lo = max(0, math.floor(idx) - (1 if float(idx).is_integer() else 0))
        hi = min(len(pts) - 1, math.ceil(idx) + (1 if float(idx).is_integer() else 0))
        sides = (pts[lo], pts[hi])
        if any(len(fams[b["pattern"]].kink_orders(x)) > 1 for x in (z, *sides)):
            counts["kinked"] += 1
        else:
            e_lo, e_hi = (_extra(m.jacobian(x, 1e-6)[0], b["kind"]) for x in sides)
            assert e_lo is not None and e_hi is not None, b
            assert e_lo * e_hi <= 0 or min(abs(e_lo), abs(e_hi)) <= 1e-6, (b["id"], b["kind"], e_lo, e_hi)
            counts["crossing"] += 1
        if b["kind"] == "branch_point":
            branch_pts = {i: np.array([m.vector(p["state"]) for p in points[i]])
                          for i in b["branches"] if patterns[i] == b["pattern"]}
            near = [i for i, pts_i in branch_pts.items()
                    if distances_to_branches({i: pts_i}, z[None, :])[0][0] <= 3 * amp]
            assert len(near) >= 2 or len(b["branches"]) < 2, (b["id"], b["branches"], near)
            counts["meeting"] += len(near) >= 2
    print(kinds, counts)
    assert kinds["branch_point"] >= 5 and kinds["period_doubling"] >= 1
    assert counts["crossing"] >= 0.5 * len(bifs)
