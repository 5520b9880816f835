"""M31: a branch point is refined next to where it was located, not onto the
branch's neighbouring branch point.

Galloping in place (the biped's ``asymmetric-double-stance``, 1 swing
oscillation) has two branch points 0.0146 apart in state: at E 1.42764 (a
complex pair's collision near +1, σ₂ ≈ 5e-6) and at E 1.42077, where two
multipliers besides the trivial ones reach +1 and bipedal galloping leaves.
Before M31 the second was refined onto the first whenever its root of τ was
read a little off (extra multiplier 4e-6 > 1e-6): σ₂'s minimisation over the
whole ±4 seed-amplitude window found the neighbour, and the galloping branch
from E 1.42077 was lost (or kept, depending on the last digits of a run).
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.gaits.poincare import PoincareMap

pytestmark = pytest.mark.xdist_group("biped-galloping-in-place")

PATTERN = "asymmetric-double-stance"


@pytest.fixture(scope="module")
def gallop_atlas(tmp_path_factory):
    a = explore(tmp_path_factory.mktemp("bp") / "a.sqlite", "biped",
                options=ExploreOptions(patterns=(PATTERN,), energy_max=2.0, speed_max=1.0))
    yield a
    a.close()


def _in_place_gallops(a):
    return [b for b in a.branches() if b["name"].startswith("galloping in place")]


def test_no_two_branch_points_of_a_branch_are_one(gallop_atlas):
    bps = [b for b in gallop_atlas.bifurcations() if b["kind"] == "branch_point"]
    many = 0
    for br in _in_place_gallops(gallop_atlas):
        on = [np.array(list(b["state"].values())) for b in bps if b["branches"][0] == br["id"]]
        many += len(on) >= 4    # E 1.65493, 1.42764, 1.42077, 1.40099
        for i in range(len(on)):
            for j in range(i):
                assert np.linalg.norm(on[i] - on[j]) > 1e-4, (br["id"], i, j)
    assert many == 2    # the two mirror images from E 1.70419


def test_the_galloping_branch_point_at_e_1_42077_is_found_and_followed(gallop_atlas):
    names = {b["id"]: b for b in gallop_atlas.branches()}
    pm = PoincareMap("biped", PATTERN, rtol=1e-12, atol=1e-12)
    found = 0
    for bif in gallop_atlas.bifurcations():
        if bif["kind"] != "branch_point" or abs(bif["energy"] - 1.420775) > 1e-4:
            continue
        found += 1
        z = pm.vector(bif["state"])
        J, image = pm.jacobian(z)
        assert np.max(np.abs(image - z)) < 1e-9
        # an independent reading: central differences of the tight map; besides the
        # trivial multiplier (energy) a second one at +1 — the branch point
        near_one = np.sort(np.abs(np.linalg.eigvals(J) - 1.0))
        assert near_one[1] < 1e-5, near_one
        # and the branch it starts is stored, a bipedal gallop
        new = [names[i] for i in bif["branches"][1:]]
        assert new and all(n["name"].startswith("bipedal galloping") and n["points"] > 5 for n in new)
    assert found == 2    # on both mirror images of galloping in place
