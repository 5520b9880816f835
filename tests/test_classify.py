"""Gait classes from footfalls, section state and GRF shape: the biped's rules
(models/biped/classes.py) on the generic helpers (gaits/classify.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.gaits import classify as generic
from gaitatlas.gaits.classify import mid_single_support_force, support_fractions
from gaitatlas.gaits.metrics import Footfall, GaitMetrics
from gaitatlas.models import get_model
from gaitatlas.models.biped.classes import classify, legs_split

SSDS = "symmetric-single-double-stance"


def metrics(feet, grf, humps, T=2.0, speed=0.3):
    phase = np.linspace(0.0, 1.0, grf["l"].size)
    return GaitMetrics(stride_time=T, stride_length=speed * T, speed=speed, energy=1.0,
                       footfalls=tuple(feet), duty_factors={}, phase=phase, vertical_grf=grf,
                       humps=humps, mean_vertical_grf=1.0, energy_drift=0.0)


def walk(peak, T=2.0, n=2001):
    """Two legs, one stance each of 0.6 T, overlapping by 0.1 T at each end
    (double support 0.2 T, single support 0.8 T); each leg's force is a bump
    whose value at its mid single support is ``peak``."""
    t = np.linspace(0.0, 1.0, n)

    def bump(t0):
        s = ((t - t0) % 1.0) / 0.6
        inside = s < 0.6 / 0.6
        return np.where(inside, peak * np.sin(np.pi * np.clip(s, 0, 1)) ** 2, 0.0)

    grf = {"r": bump(0.0), "l": bump(0.5)}
    feet = [Footfall("r", 0.0, 0.6 * T), Footfall("l", 0.5 * T, 0.1 * T)]
    return feet, grf


def test_support_fractions_of_overlapping_stances():
    feet = [Footfall("r", 0.0, 1.2), Footfall("l", 1.0, 0.2)]
    flight, single, double = support_fractions(feet, 2.0)
    assert flight == pytest.approx(0.0, abs=1e-9)
    assert double == pytest.approx(0.2, abs=1e-3)  # [0, 0.2) and [1.0, 1.2)
    assert single == pytest.approx(0.8, abs=1e-3)
    assert support_fractions([Footfall("r", 0.0, 0.5)], 2.0)[0] == pytest.approx(0.75, abs=1e-3)


def test_single_humped_walk_is_grounded_running_only_well_above_body_weight():
    feet, grf = walk(1.4)
    m = metrics(feet, grf, {"l": 1, "r": 1})
    assert mid_single_support_force(m) == pytest.approx(1.4 * np.sin(np.pi * 0.3 / 0.6) ** 2, rel=1e-2)
    assert classify(SSDS, m) == "grounded running"
    feet, grf = walk(1.1)
    assert classify(SSDS, metrics(feet, grf, {"l": 1, "r": 1})) == "level walking"
    assert classify(SSDS, metrics(feet, grf, {"l": 2, "r": 2})) == "double-humped walking"
    assert classify(SSDS, metrics(feet, grf, {"l": 3, "r": 3})) == "triple-humped walking"


@pytest.mark.parametrize("pattern", [SSDS, "symmetric-double-stance"])
def test_flight_with_one_contact_per_leg_is_running_and_two_contacts_skipping_or_4_beat(pattern):
    """M45: both half-stride double-stance sections (the same orbits, M41) by one rule."""
    T = 2.0
    grf = {"l": np.zeros(101), "r": np.zeros(101)}
    one = [Footfall("r", 0.0, 0.6), Footfall("l", 0.5, 1.1)]  # flight [1.1, 2.0)
    assert classify(pattern, metrics(one, grf, {"l": 1, "r": 1}, T)) == "running"
    # each leg twice; contacts shared (double support dominates): 4-beat hopping
    shared = [Footfall("r", 0.0, 0.5), Footfall("l", 0.05, 0.55),
              Footfall("r", 1.0, 1.5), Footfall("l", 1.05, 1.55)]
    assert support_fractions(shared, T)[2] == pytest.approx(0.45, abs=1e-2)   # double 0.9 of 2
    assert classify(pattern, metrics(shared, grf, {"l": 1, "r": 1}, T)) == "4-beat hopping"
    # step-hop: each leg twice in a row, single support dominates
    step_hop = [Footfall("r", 0.0, 0.5), Footfall("r", 0.6, 0.95), Footfall("l", 0.9, 1.4),
                Footfall("l", 1.5, 1.95)]
    assert classify(pattern, metrics(step_hop, grf, {"l": 1, "r": 1}, T)) == "skipping"


def test_legs_landing_together_split_are_galloping_or_skipping_in_place():
    T = 2.0
    grf = {"l": np.zeros(101), "r": np.zeros(101)}
    together = [Footfall("r", 0.0, 0.6), Footfall("l", 0.0, 0.6)]
    m = metrics(together, grf, {"l": 1, "r": 1}, T, speed=0.0)
    same = {"xd": 0.0, "yd": -1.2, "alpha_l": 0.0, "alpha_r": 0.0}
    split = {"xd": 0.0, "yd": -1.2, "alpha_l": 0.3, "alpha_r": -0.3}
    assert not legs_split(same) and legs_split(split)
    assert classify("asymmetric-double-stance", m, same) == "hopping in place"
    assert classify("asymmetric-double-stance", m, split) == "galloping in place"
    assert classify("symmetric-double-stance", m, split) == "skipping in place"
    assert classify("asymmetric-double-stance", m) == "hopping in place"  # no state: timing only


def test_a_walk_in_the_symmetric_double_stance_section_is_walking():
    feet, grf = walk(0.7)
    m = metrics(feet, grf, {"l": 2, "r": 2})
    assert classify("symmetric-double-stance", m) == "double-humped walking"
    assert classify(SSDS, m) == "double-humped walking"


def test_the_generic_classify_asks_the_model():
    feet, grf = walk(0.7)
    m = metrics(feet, grf, {"l": 3, "r": 3})
    assert generic.classify("biped", SSDS, m) == "triple-humped walking"
    assert generic.classify(get_model("biped"), "symmetric-single-stance", m) == "grounded running"
    # the same metrics, each model's own rules: for the tutorial hopper one leg
    # bouncing in place is hopping in place, for the biped one leg landing
    # without the other is not the legs moving together
    hop = metrics([Footfall("l", 0.0, 0.6)], {"l": np.zeros(101)}, {"l": 1}, speed=0.0)
    assert generic.classify("hopper", "hop", hop) == "hopping in place"
    assert generic.classify("biped", "asymmetric-double-stance", hop) == "galloping in place"
