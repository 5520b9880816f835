"""gaitatlas.units: the one dimensional-conversion helper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitatlas.units import G, Scale, horse_leg_length, stride_from_si, stride_to_si


def test_horse_660_kg_leg_length():
    assert horse_leg_length(660.0) == pytest.approx(1.49, abs=0.005)
    assert horse_leg_length(660.0) == pytest.approx(0.135 * 660**0.37, rel=1e-12)
    assert horse_leg_length(1.0) == pytest.approx(0.135)
    s = Scale.horse(660.0)
    assert s.leg_length == horse_leg_length(660.0) and s.mass == 660.0 and s.g == 9.81


def test_known_values_for_a_1_m_leg():
    s = Scale(1.0, mass=10.0)
    assert s.time == pytest.approx(1 / math.sqrt(9.81))  # 0.3193 s
    assert s.speed == pytest.approx(math.sqrt(9.81))  # 3.132 m/s
    assert s.frequency * s.time == pytest.approx(1.0)
    assert s.force == pytest.approx(98.1) and s.energy == pytest.approx(98.1)
    assert s.inertia == pytest.approx(10.0) and s.acceleration == G


def test_horse_stride_in_seconds():
    l0 = horse_leg_length(660.0)
    t_s, v = stride_to_si(3.0, 0.5, l0)
    assert t_s == pytest.approx(3.0 * math.sqrt(l0 / 9.81)) and t_s == pytest.approx(1.1697, abs=1e-3)
    assert v == pytest.approx(0.5 * math.sqrt(9.81 * l0)) and v == pytest.approx(1.9120, abs=1e-3)


@given(
    t=st.floats(0.01, 100.0),
    v=st.floats(-10.0, 10.0),
    l0=st.floats(0.01, 5.0),
)
def test_round_trip(t, v, l0):
    back = stride_from_si(*stride_to_si(t, v, l0), l0)
    assert back[0] == pytest.approx(t, rel=1e-12) and back[1] == pytest.approx(v, rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("kind", Scale._KINDS)
def test_scale_round_trip_all_kinds(kind):
    s = Scale.horse(500.0)
    x = np.array([0.1, 1.0, 3.7])
    np.testing.assert_allclose(s.from_si(s.to_si(x, kind), kind), x, rtol=1e-14)
    assert s.to_si(1.0, kind) != 1.0


def test_errors():
    with pytest.raises(ValueError, match="needs a mass"):
        Scale(1.0).force
    with pytest.raises(ValueError, match="unknown quantity"):
        Scale(1.0).to_si(1.0, "volume")
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError):
            Scale(bad)
        with pytest.raises(ValueError):
            horse_leg_length(bad)
