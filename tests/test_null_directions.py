"""M21 on quadruped_swing (J = inf): forward pronking's branch point at E 2.6035,
where the four legs' split modes (S4's three-dimensional standard
representation) cross +1 together, gives the explorer seven directions — the
three pairings of the legs (girdles: the bounds; diagonals and laterals: the
gallops at speed 1.42) and one leg against three (the half-bounds) — each
checked here by Newton's method off the point and the model's own names."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.explorer.driver import BranchComputer
from gaitatlas.explorer.follow import MULTIPLE_NULL_SV, multiple_null_directions, section_symmetries
from gaitatlas.explorer.options import ExploreOptions
from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.gait import Gait
from gaitatlas.models import get_model

MODEL = "quadruped_swing"
LEGS = ("LH", "RH", "LF", "RF")
#: the branch point (tests/test_quadruped_swing.py: PRONK_BRANCH_POINT; regression pin)
PRONK_BRANCH_POINT = {"xd": 1.42881308573, "y": 1.58273043164, "alphad_LH": 1.2314192454,
                      "alphad_RH": 1.2314192454, "alphad_LF": 1.2314192454, "alphad_RF": 1.2314192454}


def _split(pm, z0, v, eps):
    """The gait at pseudo-arclength eps from z0 along the unit v (Newton, bordered)."""
    z = z0 + eps * v
    for _ in range(12):
        J, pz = pm.jacobian(z, 1e-6)
        if np.max(np.abs(pz - z)) < 1e-11:
            break
        A = np.vstack([J - np.eye(z.size), v[None, :]])
        z = z + np.linalg.lstsq(A, np.append(z - pz, eps - v @ (z - z0)), rcond=None)[0]
    r = pm(z)
    assert r.outcome.ok and np.max(np.abs(r.z - z)) < 1e-10
    m = Gait(MODEL, pm.params, "pronking", z).metrics()
    return z, m, get_model(MODEL).classify("pronking", m, pm.as_dict(z))


@pytest.fixture(scope="module")
def directions():
    ex = BranchComputer(MODEL, {}, ExploreOptions(patterns=("pronking",)))
    pm = PoincareMap(MODEL, "pronking", {}, rtol=1e-12, atol=1e-12)
    u = pm.vector(PRONK_BRANCH_POINT)
    J, _ = pm.jacobian(u, 1e-6)
    sv = np.linalg.svd(J - np.eye(u.size), compute_uv=False)
    # the branch's own direction: the part of the null space every leg permutation fixes
    N = np.linalg.svd(J - np.eye(u.size))[2][-4:].T
    syms = [S.matrix for S in section_symmetries(ex, "pronking") if np.allclose(S(u), u, atol=1e-9)]
    fixed = sum([np.eye(u.size)] + syms) / (1 + len(syms))
    t = np.linalg.svd(fixed @ N)[0][:, 0]
    dirs, k = multiple_null_directions(ex, ex.context("pronking").pmap, J, u, t)
    return pm, u, sv, len(syms), dirs, k


def test_forward_pronkings_branch_point_has_a_four_dimensional_null_space_and_seven_directions(directions):
    pm, u, sv, n_syms, dirs, k = directions
    assert np.sum(sv <= MULTIPLE_NULL_SV) == k == 4 and sv[-5] > 1.0     # (1.05 against 6e-8)
    assert n_syms == 23          # S4 less the identity (the mirror moves a forward gait)
    assert len(dirs) == 7
    legs = np.array([[pm.as_dict(d)[f"alpha_{leg}"] for leg in LEGS] for d in dirs])
    # pure leg-angle splits of sum zero: 3 pairings (+-1/2 each) and 4 of one leg against three
    assert np.allclose(legs.sum(axis=1), 0, atol=1e-9)
    pairs = [row for row in legs if np.allclose(np.abs(row), 0.5, atol=1e-9)]
    singles = [row for row in legs if np.isclose(np.max(np.abs(row)), np.sqrt(3) / 2, atol=1e-9)]
    assert len(pairs) == 3 and len(singles) == 4


@pytest.mark.parametrize("pairing,names", [
    # (legs that move together first, the classes on the two sides of the point)
    (("LH", "RH"), {"bounding with gathered suspension", "bounding with extended suspension"}),
    (("LH", "RF"), {"rotary gallop"}),
    (("LH", "LF"), {"transverse gallop"}),
])
def test_the_pairings_lead_to_the_bounds_and_to_the_fast_gallops(directions, pairing, names):
    """The gallops leave forward pronking at speed 1.42 (S7 Decision 7: the
    session-13 explorer followed one direction here, the half-bounds')."""
    pm, u, _, _, dirs, _ = directions
    d = next(d for d in dirs if all(abs(pm.as_dict(d)[f"alpha_{leg}"] - pm.as_dict(d)[f"alpha_{pairing[0]}"]) < 1e-9
                                    for leg in pairing) and abs(pm.as_dict(d)[f"alpha_{pairing[0]}"]) > 0.4)
    got = set()
    for eps in (0.02, -0.02):
        z, m, name = _split(pm, u, d, eps)
        got.add(name)
        assert m.speed == pytest.approx(1.42, abs=0.03)
        # the pairing's legs land together, the other two together
        td = {f.leg: f.touchdown for f in m.footfalls}
        other = tuple(leg for leg in LEGS if leg not in pairing)
        assert abs(td[pairing[0]] - td[pairing[1]]) < 1e-6 and abs(td[other[0]] - td[other[1]]) < 1e-6
    assert got == names
