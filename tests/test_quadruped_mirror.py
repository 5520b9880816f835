"""The mirror image of ``quadruped_swing`` (docs/models.md M15, S7 Decision 11):
the model's section symmetry commutes with its maps, and an exploration that
stores the image of a branch instead of following it again stores the same
atlas as one that follows every task."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.atlas import Atlas
from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.gaits import PoincareMap
from gaitatlas.models import get_model
from gaitatlas.models.base import SectionSymmetry

MODEL = get_model("quadruped_swing")
J2 = {"k_leg": 10.0, "omega_swing": 4.47213595, "J": 2.0, "l_b": 0.5}


def _random_states(pm, rng, n):
    for _ in range(n):
        z = {"xd": rng.uniform(-1, 1), "y": rng.uniform(1.05, 1.6), "phi": rng.uniform(-0.1, 0.1),
             "phid": rng.uniform(-0.3, 0.3)}
        for k in pm.keys:
            if k.startswith("alpha_"):
                z[k] = rng.uniform(-0.4, 0.4)
            elif k.startswith("alphad_"):
                z[k] = rng.uniform(-1.0, 1.0)
        yield pm.vector({k: v for k, v in z.items() if k in pm.keys})


def _full(params):
    spec = MODEL.spec
    return spec.params_dict(spec.params(params))


@pytest.mark.parametrize("params, pattern", [
    ({}, "pronking"), ({}, "bounding"), ({}, "trotting"), ({}, "pacing"),
    (J2, "pronking"), (J2, "trotting"), (J2, "pacing")])
def test_the_mirror_image_commutes_with_the_map(params, pattern):
    """P(S z) = S P(z) with the same events (relabelled) at random apex states:
    an independent check of the symmetry the model declares (x → −x; at
    finite J hip and shoulder trade places)."""
    pm = PoincareMap("quadruped_swing", pattern, params)
    sym = MODEL.section_symmetry(pattern, pm.keys, _full(params))
    assert sym is not None
    S = sym.matrix
    assert np.allclose(S @ S, np.eye(len(pm.keys)))           # an involution
    assert np.allclose(np.abs(S).sum(axis=0), 1.0) and np.allclose(np.abs(S).sum(axis=1), 1.0)
    fam = GaitFamily(pm, 1e-6, "fd")
    rng = np.random.default_rng(3)
    n_ok = 0
    for z in _random_states(pm, rng, 30):
        a, b = pm(z), pm(sym(z))
        assert a.outcome.ok == b.outcome.ok
        if not a.outcome.ok:
            continue
        n_ok += 1
        assert np.max(np.abs(sym(a.z) - b.z)) < 1e-11
        assert b.length == pytest.approx(-a.length, abs=1e-11) and b.time == pytest.approx(a.time, abs=1e-11)
        assert [sym.event(e) for e in fam.signature(z)] == list(fam.signature(sym(z)))
    assert n_ok >= 8


@pytest.mark.parametrize("pattern", ["bounding", "bounding-fore-first"])
def test_at_finite_J_the_bounds_have_no_image_in_their_own_pattern(pattern):
    pm = PoincareMap("quadruped_swing", pattern, J2)
    assert MODEL.section_symmetry(pattern, pm.keys, _full(J2)) is None


def test_event_names_are_relabelled():
    sym = SectionSymmetry(np.eye(1), {"LH": "RF", "H": "F"})
    assert sym.event("touchdown_LH") == "touchdown_RF"
    assert sym.event("liftoff_LH#2") == "liftoff_RF#2"
    assert sym.event("ground_H") == "ground_F"
    assert sym.event("apex") == "apex"
    assert sym.event("touchdown_RH") == "touchdown_RH"


def _contents(path):
    with Atlas.open(path) as a:
        out = []
        for b in a.branch_records():
            pts = a.points(b.id)
            out.append((b.pattern, b.name, b.stop_reason, [p["gait_class"] for p in pts],
                        np.array([[p["state"][k] for k in b.keys] for p in pts])))
        return out, a.summary()


def test_an_exploration_storing_images_is_the_one_following_every_task(tmp_path):
    """Pronking at J = inf: the branches leaving pronking in place come in
    mirror pairs (forward and backward, extended and gathered suspension);
    stored as images they are the followed ones to 1e-7 (the continuation's
    tolerance), with the same names, classes and bifurcations. (A branch
    that ends where its map is not smooth may end a few points apart: the
    steps that fail there are not mirror images to the last digit.)"""
    opts = dict(patterns=("pronking",), scheduled=False, max_branches=7)
    explore(tmp_path / "a.sqlite", "quadruped_swing", options=ExploreOptions(**opts))
    explore(tmp_path / "b.sqlite", "quadruped_swing", options=ExploreOptions(mirror_images=False, **opts))
    (ours, sum_a), (theirs, sum_b) = _contents(tmp_path / "a.sqlite"), _contents(tmp_path / "b.sqlite")
    assert len(ours) == len(theirs) == 7
    assert sum_a["bifurcations"] == sum_b["bifurcations"]
    mirrored = 0
    for (pa, na, ra, ca, za), (pb, nb, rb, cb, zb) in zip(ours, theirs):
        assert (pa, na) == (pb, nb)
        mirrored += "mirror image of task" in ra
        n = min(len(za), len(zb))
        if "not smooth" not in rb:
            assert len(za) == len(zb)
        assert n >= 10 and ca[:n] == cb[:n]
        assert np.max(np.abs(za[:n] - zb[:n])) < 1e-7
    assert mirrored == 3
