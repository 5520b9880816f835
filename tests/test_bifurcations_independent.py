"""The bifurcations of the default atlas (``gaitatlas explore biped``), checked
independently of the explorer (issue 18, item 6).

The explorer locates branch points and period doublings with its own
continuation test functions and its (one-sided, at kinks) monodromy. Here,
for every one stored on an event-driven pattern:

- the ``solve_ivp`` oracle (``hybrid/reference.py``, rtol 1e-12) maps the
  stored state back onto itself: |P(z) − z| ≤ 1e-8;
- on the branch it was found on, a multiplier passes the circle where it
  says: between the stored points on either side, det(J + I) (period
  doubling) or Π(μ − 1) over the multipliers but the family's trivial one
  (branch point) changes sign, with Jacobians by central differences of the engine's map at
  rtol 1e-12 (``PoincareMap.jacobian``, not the explorer's monodromy). Where
  the map has a kink at a neighbour (two events trade places, the split
  in-place orbits) central differences mean nothing and the point is
  counted as kinked instead;
- a branch point lies on at least two stored branches (within 3 × the seed
  amplitude): two branches do meet there.
"""

from __future__ import annotations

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


def _extra(J, kind):
    """A number that changes sign where a multiplier passes the circle at
    the bifurcation: det(J + I) = Π(μ + 1) at a period doubling, and at a
    branch point Π(μ − 1) over the multipliers other than the family's
    trivial one (the nearest to +1). A complex pair counts |μ − 1|² > 0: on
    the in-place families the extra multiplier reaches +1 as a complex pair
    that meets on the real axis there and splits, one of them through +1."""
    mu = np.linalg.eigvals(J)
    if kind == "period_doubling":
        return float(np.real(np.prod(mu + 1)))
    rest = np.delete(mu, np.argmin(np.abs(mu - 1)))
    return float(np.real(np.prod(rest - 1)))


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
        pts = np.array([m.vector(p["state"]) for p in points[bid]])
        # the stored points on either side: the segment of the branch's polyline
        # nearest to the bifurcation (its stored index is that of the
        # continuation, not always of these points, e.g. on a seeded family)
        a, ab = pts[:-1], pts[1:] - pts[:-1]
        tt = np.clip(np.einsum("ij,ij->i", z - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
        k = int(np.argmin(np.linalg.norm(a + tt[:, None] * ab - z, axis=1)))
        lo, hi = (max(0, k - 1), min(len(pts) - 1, k + 2)) if tt[k] in (0.0, 1.0) else (k, k + 1)
        sides = (pts[lo], pts[hi])
        if any(len(fams[b["pattern"]].kink_orders(x)) > 1 for x in (z, *sides)):
            counts["kinked"] += 1
        else:
            e_lo, e_hi = (_extra(m.jacobian(x, 1e-6)[0], b["kind"]) for x in sides)
            assert e_lo is not None and e_hi is not None, b
            assert e_lo * e_hi <= 0 or min(abs(e_lo), abs(e_hi)) <= 1e-9, (b["id"], b["kind"], e_lo, e_hi)
            counts["crossing"] += 1
        if b["kind"] == "branch_point":
            # the branches of its pattern, and those of a pattern with the same section
            # coordinates that hold a gait seen from both sections (stored once, M41)
            branch_pts = {i: np.array([m.vector(p["state"]) for p in points[i]])
                          for i in b["branches"] if patterns[i] == b["pattern"]
                          or (i in points and set(points[i][0]["state"]) == set(m.keys))}
            near = [i for i, pts_i in branch_pts.items()
                    if distances_to_branches({i: pts_i}, z[None, :])[0][0] <= 3 * amp]
            assert len(near) >= 2 or len(b["branches"]) < 2, (b["id"], b["branches"], near)
            counts["meeting"] += len(near) >= 2
    print(kinds, counts)
    assert kinds["branch_point"] >= 5 and kinds["period_doubling"] >= 1
    # measured on the default atlas (regression pin, session 7): 137 bifurcations
    # (51 branch points, 86 period doublings), all periodic by the oracle; 58
    # with the crossing checked, 79 next to a kink; 50 branch points where two
    # stored branches meet; session 18: 120 (49, 71), 47 crossings checked, 73 kinked, 49
    # meeting — the gaits seen from both half-stride double-stance sections are stored once
    # (docs/models.md M41) and false period doublings are stored nonsmooth (M43)
    assert counts["crossing"] >= 45 and counts["meeting"] >= 45


def test_the_bifurcation_table_of_the_default_atlas_lists_every_point(default_atlas_path):
    """`atlas bifurcations --json` on the default atlas: every stored
    bifurcation, with the event times of its stride: from its pattern's
    Poincaré map, or the stored ones of the timed stage's gaits (their
    patterns, ``<pattern>+times``, have no map of their own; docs/models.md M14)."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    with Atlas.open(default_atlas_path) as a:
        stored = a.bifurcations()
    r = subprocess.run([str(Path(sys.executable).parent / "gaitatlas"), "atlas", "bifurcations",
                        str(default_atlas_path), "--json"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    listed = json.loads(r.stdout)
    assert len(listed) == len(stored) > 100
    model = get_model("biped")
    patterns = set(model.gait_layer().patterns)
    assert {b["pattern"] for b in listed} - patterns      # the stage's patterns are there
    for b in listed:
        assert b["event_times"][model.section_time_key] > 0, b["id"]
        if b["pattern"] not in patterns:
            times = [v for k, v in b["state"].items() if k.startswith("t_")]
            assert b["event_times"][model.section_time_key] == times[-1]
