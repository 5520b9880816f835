"""The biped's mirror image x → −x (docs/models.md M16, M17): the model's
section symmetry commutes with every pattern's map, so the explorer stores a
backward branch as the image of its forward twin."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.gaits import PoincareMap
from gaitatlas.models import get_model

from conftest import BIPED_FORWARD

MODEL = get_model("biped")


@pytest.mark.parametrize("name", sorted(BIPED_FORWARD))
def test_the_mirror_commutes_with_the_maps(name):
    """P(S z) = S P(z), the same stride time, the opposite stride length and
    the same events, at the forward gaits of conftest.BIPED_FORWARD and at
    perturbed states near them (an independent check of the declared
    symmetry: S is not used by the map)."""
    pattern, state = BIPED_FORWARD[name]
    pm = PoincareMap("biped", pattern)
    spec = MODEL.spec
    (sym,) = MODEL.section_symmetries(pattern, pm.keys, spec.params_dict(spec.params(None)))
    fam = GaitFamily(pm, 1e-6, "fd")
    z0 = pm.vector(state)
    rng = np.random.default_rng(5)
    n_ok = 0
    for z in [z0] + [z0 + rng.uniform(-0.02, 0.02, z0.size) for _ in range(8)]:
        a, b = pm(z), pm(sym(z))
        assert a.outcome.ok == b.outcome.ok
        if not a.outcome.ok:
            continue
        n_ok += 1
        assert np.max(np.abs(sym(a.z) - b.z)) < 1e-10
        assert b.length == pytest.approx(-a.length, abs=1e-10)
        assert b.time == pytest.approx(a.time, abs=1e-10)
        assert fam.signature(z) == fam.signature(sym(z))
    assert n_ok >= 3
    # a backward gait: ẋ and the angles change sign, ẏ stays
    back = pm.as_dict(sym(z0))
    assert back["xd"] == -state["xd"] and back["yd"] == state["yd"]
    assert back["alpha_l"] == -state["alpha_l"]
