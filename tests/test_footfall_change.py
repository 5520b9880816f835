"""Footfall changes along a branch are stored as bifurcations of kind
``footfall_change`` (continuation/gaits.py, explorer/follow.py), checked against the
event-driven map on either side of the stored point."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.gaits.poincare import PoincareMap

WALK = "symmetric-single-double-stance"


@pytest.fixture(scope="module")
def walking_atlas(tmp_path_factory):
    path = tmp_path_factory.mktemp("ffc") / "walk.sqlite"
    atlas = explore(path, "biped", None, ExploreOptions(patterns=(WALK,), energy_max=2.0))
    yield atlas
    atlas.close()


def test_a_vanishing_flight_phase_is_a_stored_footfall_change(walking_atlas):
    """On 4-beat hopping turning into skipping the right leg's flight phase
    shrinks to nothing: the stored change names its lift-off and touch-down,
    and the event-driven map fires both at the branch point before the change
    and neither at the one after it."""
    # (the event-driven branches' changes: the timed stage's, of pattern
    # WALK+times, are checked in tests/test_timed_pairs.py)
    changes = [b for b in walking_atlas.bifurcations() if b["kind"] == "footfall_change" and b["pattern"] == WALK]
    assert changes, "no footfall change stored"
    pm = PoincareMap("biped", WALK)
    fam = GaitFamily(pm)
    for bif in changes:
        a, b = bif["detail"]["events"]
        assert a.split("_", 1)[1] == b.split("_", 1)[1]          # one leg's phase vanished
        assert abs(pm.energy(pm.vector(bif["state"])) - bif["energy"]) < 1e-9
        (branch,) = bif["branches"]
        pts = walking_atlas.points(branch)
        # the stored point lies between its neighbours on the branch
        i = min(range(len(pts)), key=lambda k: np.linalg.norm(
            pm.vector(pts[k]["state"]) - pm.vector(bif["state"])))
        names = [set(n.split("#")[0] for n in fam.event_times(pm.vector(pts[k]["state"])))
                 for k in (max(i - 1, 0), min(i + 1, len(pts) - 1))]
        assert ({a, b} <= names[0]) != ({a, b} <= names[1])
        # at the change the phase has (nearly) zero length
        t = fam.event_times(pm.vector(bif["state"]))
        if f"{a}#1" in t and f"{b}#1" in t:
            assert abs(t[f"{b}#1"] - t[f"{a}#1"]) < 1e-3


def test_footfall_change_tests_skip_coinciding_events():
    """On hopping in place both legs lift off and land together: the gaps of
    the coinciding pairs have no sign (nan), the lift-off → touch-down gaps do."""
    pm = PoincareMap("biped", WALK)
    fam = GaitFamily(pm)
    z = pm.vector({"yd": -1.0})
    tests = fam.footfall_change_tests(z)
    vals = {k: tf.fn(z) for k, tf in tests.items()}
    assert all(tf.kind == "footfall_change" for tf in tests.values())
    assert np.isnan(vals["footfall_change liftoff_l#1 liftoff_r#1"])
    assert np.isnan(vals["footfall_change touchdown_l#1 touchdown_r#1"])
    # the flight between lift-off and touch-down: a half swing period of 2 (ẏ0 = −1: t = 2)
    for a in ("liftoff_l#1", "liftoff_r#1"):
        for b in ("touchdown_l#1", "touchdown_r#1"):
            assert vals[f"footfall_change {a} {b}"] == pytest.approx(2.0, abs=1e-9)
