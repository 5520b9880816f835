"""The explorer's default monodromy, ``jacobian="auto"`` (docs/models.md M17):
central differences of the event-driven map, and the exact monodromy where a
difference's perturbed map fails — next to the end of a branch whose
neighbour falls or breaks its footfall sequence a few 1e-6 further on."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.continuation.problem import EvaluationFailure
from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.poincare import MapFailure

HOP = "asymmetric-double-stance"
#: galloping in place (left leg in front, 1 swing oscillation) 1e-6 before
#: the place, 2.35e-6 past its branch's last point at full range, where the
#: map falls (COM hits the ground): the central difference in ẏ (step 1.2e-6)
#: reaches past it
NEAR_FALL = np.array([5.58e-10, -1.205186095682, 0.831291054213, -0.831291053598])


def _one_sided_column(pm, z, j, h=1e-6):
    """The second-order one-sided difference of column j towards the side on
    which both of its maps succeed (an independent check)."""
    f0 = pm(z).z
    for s in (1.0, -1.0):
        e = np.zeros(z.size)
        e[j] = s * h
        a, b = pm(z + e), pm(z + 2 * e)
        if a.outcome.ok and b.outcome.ok:
            return s * (-3 * f0 + 4 * a.z - b.z) / (2 * h)
    raise AssertionError(f"no side of coordinate {j} succeeds")


def test_auto_is_exact_where_a_perturbed_map_falls():
    pm = PoincareMap("biped", HOP)
    assert pm(NEAR_FALL).outcome.ok
    with pytest.raises(MapFailure, match="at the perturbed"):
        pm.jacobian(NEAR_FALL)
    fd = GaitFamily(pm, 1e-6, "fd")
    with pytest.raises(EvaluationFailure, match="fell"):
        fd.monodromy(NEAR_FALL)
    auto = GaitFamily(pm, 1e-6, "auto")
    J = auto.monodromy(NEAR_FALL)
    assert auto.n_exact == 1
    assert np.array_equal(J, pm.jacobian(NEAR_FALL, method="exact")[0])
    # the ẋ and ẏ columns against one-sided differences (measured: within
    # 4e-4); in α the map is smooth only on a 1e-7 scale here (∂P_ẋ/∂α_r by
    # one-sided differences of step 1e-5, 1e-6, 3e-7: −5.7, 2.5, 0.84, the
    # exact 0.855): not checked
    for j in (0, 1):
        assert np.max(np.abs(J[:, j] - _one_sided_column(pm, NEAR_FALL, j))) < 2e-3
    # the family's trivial multiplier, 1e-6 off the in-place orbit (measured 0.9999916)
    assert np.min(np.abs(np.linalg.eigvals(J) - 1.0)) < 1e-4


def test_auto_is_the_central_difference_elsewhere():
    """Where every perturbed map succeeds "auto" is "fd", bit for bit (the
    default atlas below the failures is the one central differences give)."""
    pm = PoincareMap("biped", HOP)
    z = pm.vector({"xd": 1.1497378982, "yd": -0.7024814732, "alpha_l": 0.2707956644,
                   "alpha_r": 0.2707956645})
    auto = GaitFamily(pm, 1e-6, "auto")
    assert np.array_equal(auto.monodromy(z), GaitFamily(pm, 1e-6, "fd").monodromy(z))
    assert auto.n_exact == 0
