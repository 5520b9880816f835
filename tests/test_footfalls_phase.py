"""Footfalls read from the legs' discrete phase (docs/models.md M30, §2 Decision 18).

A stance starts wherever a leg's ``phase_<leg>`` becomes stance — its own
touch-down, or another leg's touch-down that places it within the contact
tolerance (B7), or a map's start — and ends wherever the phase leaves stance.
The biped's legs-together forward hopping of the default atlas (d6643ed) was
read as skipping before: at the half stride's end the left foot lands and the
right one is placed (no ``touchdown_r``), and the reading that started a
stance only at a leg's own touch-down joined the right leg's two contacts
into one. The points below are that atlas's: B45 (``symmetric-double-stance``,
point 101) and B59 (``symmetric-single-double-stance``, point 76), both stored
as "skipping" with α_l − α_r ≤ 1.5e-11.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitatlas.gaits.iterated import IteratedMap
from gaitatlas.gaits.metrics import Footfall, _footfalls, energy_and_grf, gait_metrics
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.stride import stride_trajectory
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.models import get_model

PARAMS = {"k_leg": 20.0, "omega_swing": 2.23606797749979, "zeta_swing": 0.0}
HOPPING = {
    "symmetric-double-stance": {"xd": 6.039892023434388, "yd": -2.1298371049675677,
                                "alpha_l": 1.2105986665518629, "alpha_r": 1.2105986664867738},
    "symmetric-single-double-stance": {"xd": 5.415737474498999, "yd": -2.326269601406023,
                                       "alpha_l": 0.9682248087220617, "alpha_r": 0.9682248087367914},
}


def _stances(feet, leg):
    return sorted((f.touchdown, f.liftoff) for f in feet if f.leg == leg)


@pytest.fixture(scope="module", params=list(HOPPING))
def hopping(request):
    pm = PoincareMap("biped", request.param, PARAMS)
    z = pm.vector({k: v for k, v in HOPPING[request.param].items() if k in pm.keys})
    return request.param, pm, z, gait_metrics(pm, z, samples_per_stride=240)


def _together(a, b, T, tol=1e-9):
    """Whether stances a and b (touch-down, lift-off) match on the stride's cycle."""
    def d(x, y):
        r = (x - y) % T
        return min(r, T - r)
    return d(a[0], b[0]) <= tol and d(a[1], b[1]) <= tol


def test_the_placed_leg_lands_with_the_other(hopping):
    pattern, pm, z, m = hopping
    T = m.stride_time
    left, right = _stances(m.footfalls, "l"), _stances(m.footfalls, "r")
    assert len(left) == len(right) == 2          # two hops over the full stride (two half strides)
    for a in left:
        assert sum(_together(a, b, T) for b in right) == 1
    starts = sorted(f.touchdown % (T - 1e-9) for f in m.footfalls)   # (a start 2e-11 before T is at 0)
    assert starts[0] == pytest.approx(0.0, abs=1e-9) and starts[-1] == pytest.approx(0.5 * T, rel=1e-9)
    assert m.duty_factors["l"] == pytest.approx(m.duty_factors["r"], abs=1e-9)
    assert 0.05 < m.duty_factors["l"] < 0.2
    assert get_model("biped").classify(pattern, m, pm.as_dict(z)) == "hopping"


def test_a_leg_is_in_stance_exactly_where_its_force_is_positive(hopping):
    """The footfalls against the dense samples of the stride: every sample inside
    a stance (1e-6 from its ends) has a positive vertical GRF, every sample
    outside all stances none. The old reading's right stance (0, lift-off of
    the second hop) held the flight phase."""
    _, pm, z, m = hopping
    T = m.stride_time
    traj = stride_trajectory(pm, z, dt_out=T / 4000)
    _, grf = energy_and_grf(pm, traj.y, traj.z)
    t = np.where(traj.t >= T - 1e-12 * T, traj.t - T, traj.t)   # the stride's end is its start
    for i, leg in enumerate(("l", "r")):
        inside = np.zeros(t.size, bool)
        near = np.zeros(t.size, bool)
        for td, lo in _stances(m.footfalls, leg):
            if lo > td:
                inside |= (t > td + 1e-6) & (t < lo - 1e-6)
                near |= (t >= td - 1e-6) & (t <= lo + 1e-6)
            else:    # over the stride's end
                inside |= (t > td + 1e-6) | (t < lo - 1e-6)
                near |= (t >= td - 1e-6) | (t <= lo + 1e-6)
        assert inside.sum() > 100
        assert np.all(grf[inside, i] > 0.0)
        assert np.all(grf[~near, i] == 0.0)
        assert np.count_nonzero(~near) > 0.5 * t.size   # most of the stride is flight


def test_two_strides_through_the_fourfold_map_repeat_the_footfalls(hopping):
    """The same gait read as one of period 4 of the half-stride map (four half
    strides, two strides, maps chained and relabelled;
    :class:`~gaitatlas.gaits.iterated.IteratedMap`):
    each leg's stances are the one-stride ones and those shifted by a stride
    (1e-5), the legs' together (1e-9), the class the same."""
    pattern, pm, z, m = hopping
    m2 = gait_metrics(IteratedMap(pm, 4), z, samples_per_stride=240)
    T1, T2 = m.stride_time, m2.stride_time
    assert T2 == pytest.approx(2 * T1, rel=1e-6)     # (the stored point's residual ~1e-8, grown over 4 maps)
    got = {leg: _stances(m2.footfalls, leg) for leg in ("l", "r")}
    for leg in ("l", "r"):
        want = [((td + k * T1) % T2, (lo + (k + (lo < td)) * T1) % T2)   # (a stance over the end: to lo + T1)
                for td, lo in _stances(m.footfalls, leg) for k in (0, 1)]
        assert len(got[leg]) == 4
        for a in want:
            assert sum(_together(a, b, T2, 1e-5) for b in got[leg]) == 1
    for a in got["l"]:
        assert sum(_together(a, b, T2) for b in got["r"]) == 1
    assert get_model("biped").classify(pattern, m2, pm.as_dict(z)) == "hopping"


def test_the_oracle_lands_both_feet_where_the_reading_starts_both_stances():
    """The scipy path (nothing of the compiled engine) over the half stride of
    the ``symmetric-double-stance`` point fires both lift-offs together and
    both touch-downs together (its simultaneity tolerance 1e-9), where the
    engine fires ``touchdown_l`` alone and places the right leg: the reading
    starts and ends both legs' stances at the oracle's event times (1e-9),
    and the oracle's section state is the engine's."""
    pm = PoincareMap("biped", "symmetric-double-stance", PARAMS)
    z = pm.vector(HOPPING["symmetric-double-stance"])
    out, t, status, code, log = reference_poincare_map(pm, z)
    times = {pm.spec.event_names[k]: tt for tt, k in log}
    assert sorted(times) == ["liftoff_l", "liftoff_r", "touchdown_l", "touchdown_r"]
    assert out is not None and np.max(np.abs(out - pm(z).z)) < 1e-7
    m = gait_metrics(pm, z, samples_per_stride=240)
    for leg in ("l", "r"):
        first, second = _stances(m.footfalls, leg)
        assert first[0] == 0.0 and first[1] == pytest.approx(times[f"liftoff_{leg}"], abs=1e-9)
        assert second[0] == pytest.approx(times[f"touchdown_{leg}"], abs=1e-9)
    engine = [e.name for e in pm.trajectory(z, 0.0).events]
    assert engine.count("touchdown_l") == 1 and "touchdown_r" not in engine


def _traj(t, phases):
    """A fake recorded stride: times ``t`` and each leg's phase per row (2 stance)."""
    legs = list(phases)
    z = np.array([[phases[leg][i] for leg in legs] for i in range(len(t))], float)
    return SimpleNamespace(t=np.array(t, float), z=z, discrete_names=tuple(f"phase_{leg}" for leg in legs))


def test_reading_rules_on_a_recorded_stride():
    """Rows at each event before and after it, T = 4: leg a lands at the
    section (t = T; in stance at 0), lifts off at 1; leg b is placed at 2 by a's
    (hypothetical) second touch-down and lifts off at 3 — no touch-down event of
    its own is needed; leg c is in stance over the stride's end (lands at 3.5,
    lifts off at 0.5: it wraps); leg d never leaves stance; leg e never lands."""
    t = [0.0, 0.5, 0.5, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 3.5, 3.5, 4.0, 4.0]
    a = [2, 2, 2, 2, 1, 1, 2, 2, 1, 1, 1, 1, 2]
    b = [1, 1, 1, 1, 1, 1, 2, 2, 1, 1, 1, 1, 1]
    c = [2, 2, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2]
    feet = _footfalls(("a", "b", "c", "d", "e"),
                      _traj(t, {"a": a, "b": b, "c": c, "d": [2] * 13, "e": [1] * 13}), 4.0)
    assert [(f.leg, f.touchdown, f.liftoff) for f in feet] == [
        ("a", 0.0, 1.0), ("a", 2.0, 3.0), ("b", 2.0, 3.0), ("c", 3.5, 0.5), ("d", 0.0, 0.0)]
    assert feet[3].duration(4.0) == 1.0 and feet[4].duration(4.0) == 4.0
    # the last row before the section's touch-down only: the cycle closes it all the same
    feet = _footfalls(("a",), _traj(t[:-1], {"a": a[:-1]}), 4.0)
    assert [(f.touchdown, f.liftoff) for f in feet] == [(0.0, 1.0), (2.0, 3.0)]


def test_a_touchdown_that_leaves_the_phase_is_a_graze():
    """A row pair at an event (t = 1) with the phase unchanged starts nothing,
    and a touch-down and lift-off at one instant make no stance."""
    t = [0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0, 4.0]
    leg = [2, 2, 2, 2, 1, 1, 1, 1, 2]
    other = [1, 1, 1, 1, 2, 1, 1, 1, 1]      # on and off at t = 2
    feet = _footfalls(("x", "y"), _traj(t, {"x": leg, "y": other}), 4.0)
    assert feet == [Footfall("x", 0.0, 2.0)]
