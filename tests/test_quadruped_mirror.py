"""The mirror image of ``quadruped_swing`` (docs/models.md M16, S7 Decision 11):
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
from gaitatlas.models.quadruped_swing.families import bounding_in_place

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


@pytest.mark.parametrize("params, pattern, n_syms", [
    ({}, "pronking", 47), ({}, "bounding", 7), ({}, "trotting", 4), ({}, "pacing", 4),
    (J2, "pronking", 7), (J2, "bounding", 7), (J2, "trotting", 2), (J2, "pacing", 2)])
def test_the_symmetries_commute_with_the_maps(params, pattern, n_syms):
    """P'(S z) = S P(z) with the same events (relabelled) at random apex
    states, P' the map of the symmetry's pattern: an independent check of the
    symmetries the model declares (x → −x, at finite J with hip and shoulder
    trading places, the bounds' image in the other bound's pattern; LF ↔ RF
    between trotting and pacing; at J = inf the relabellings of legs between
    the girdles that keep the pattern's groups, S7 Decision 14: for pronking
    every permutation of the four legs)."""
    pm = PoincareMap("quadruped_swing", pattern, params)
    fam = GaitFamily(pm, 1e-6, "fd")
    syms = MODEL.section_symmetries(pattern, pm.keys, _full(params))
    assert len(syms) == n_syms
    for sym in syms:
        other = PoincareMap("quadruped_swing", sym.pattern or pattern, params)
        assert other.keys == pm.keys
        ofam = GaitFamily(other, 1e-6, "fd")
        S = sym.matrix
        assert np.allclose(np.abs(S).sum(axis=0), 1.0) and np.allclose(np.abs(S).sum(axis=1), 1.0)
        assert np.allclose(sym.inverse()(sym(np.arange(len(pm.keys)))), np.arange(len(pm.keys)))
        rng = np.random.default_rng(3)
        n_ok = 0
        states = _random_states(pm, rng, 40)
        if pattern == "bounding" and params:
            # the pitching bound in place (S7 Decision 9), pushed: random apexes rarely bound
            base = pm.vector(bounding_in_place(1.05, params))
            states = (base + rng.uniform(-0.02, 0.02, base.size) for _ in range(20))
        for z in states:
            a, b = pm(z), other(sym(z))
            assert a.outcome.ok == b.outcome.ok
            if not a.outcome.ok:
                continue
            n_ok += 1
            assert np.max(np.abs(sym(a.z) - b.z)) < 1e-11
            sign = S[pm.keys.index("xd"), pm.keys.index("xd")]      # -1: a mirror image
            assert b.length == pytest.approx(sign * a.length, abs=1e-11)
            assert b.time == pytest.approx(a.time, abs=1e-11)
            assert [sym.event(e) for e in fam.signature(z)] == list(ofam.signature(sym(z)))
        assert n_ok >= 4


def test_event_names_are_relabelled():
    """Leg a plays the part of legs[a]: what legs[a] did in the run from z, a
    does in the run from S z."""
    sym = SectionSymmetry(np.eye(1), {"LH": "RF", "RF": "LF", "LF": "LH", "H": "F", "F": "H"})
    assert sym.event("touchdown_RF") == "touchdown_LH"
    assert sym.event("liftoff_LH#2") == "liftoff_LF#2"
    assert sym.event("ground_H") == "ground_F"
    assert sym.event("apex") == "apex"
    assert sym.event("touchdown_RH") == "touchdown_RH"
    inv = sym.inverse()
    assert inv.event(sym.event("touchdown_LF")) == "touchdown_LF"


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
    # (the queue oldest first: the first seven branches are the in-place family and its
    # mirror pairs; the model's own "novelty" order takes branches of other classes first)
    # (the budget counts every stored branch here, images too: S7 Decision 17's "followed" count
    # would store more branches with images than without)
    opts = dict(patterns=("pronking",), scheduled=False, max_branches=7, task_order="queue",
                branch_budget="stored")
    explore(tmp_path / "a.sqlite", "quadruped_swing", options=ExploreOptions(**opts))
    explore(tmp_path / "b.sqlite", "quadruped_swing", options=ExploreOptions(mirror_images=False, **opts))
    (ours, sum_a), (theirs, sum_b) = _contents(tmp_path / "a.sqlite"), _contents(tmp_path / "b.sqlite")
    assert len(ours) == len(theirs) == 7
    assert sum_a["bifurcations"] == sum_b["bifurcations"]
    mirrored = 0
    for (pa, na, ra, ca, za), (pb, nb, rb, cb, zb) in zip(ours, theirs):
        assert (pa, na) == (pb, nb)
        mirrored += "image of task" in ra
        n = min(len(za), len(zb))
        if "not smooth" not in rb:
            assert len(za) == len(zb)
        assert n >= 10 and ca[:n] == cb[:n]
        assert np.max(np.abs(za[:n] - zb[:n])) < 1e-7
    assert mirrored >= 3
