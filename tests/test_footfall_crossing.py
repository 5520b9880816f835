"""The biped's full-stride single-stance pattern and going on across
footfall changes (docs/models.md B8, M10)."""

import numpy as np
import pytest

from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.poincare import PoincareMap

#: a guess near forward running (ẋ ≈ 1.06, one swing oscillation): Newton
#: corrects it; nothing below depends on its digits
RUNNING_GUESS = np.array([1.0571, -0.3453, 0.3602, -0.3974, 0.7823])


@pytest.fixture(scope="module")
def maps():
    return (PoincareMap("biped", "symmetric-single-stance", {}),
            PoincareMap("biped", "asymmetric-single-stance", {}))


def test_full_stride_single_stance_map_is_two_relabelled_half_strides(maps):
    # an independent check of the new pattern: off any gait, its map equals
    # the running pattern's half-stride map applied twice (each half stride
    # relabels l <-> r, so two of them are one stride in the original labels)
    half, full = maps
    sol = find_periodic(half, RUNNING_GUESS)
    assert sol.converged
    rng = np.random.default_rng(3)
    for _ in range(4):
        z = sol.z + 1e-3 * rng.standard_normal(5)
        twice = half(half(z).z)
        once = full(z)
        np.testing.assert_allclose(once.z, twice.z, atol=1e-9)
        assert once.time == pytest.approx(half(z).time + twice.time, abs=1e-9)
        assert once.length == pytest.approx(half(z).length + twice.length, abs=1e-9)


def test_running_is_a_gait_of_the_full_stride_pattern_with_squared_multipliers(maps):
    half, full = maps
    z = find_periodic(half, RUNNING_GUESS).z
    assert np.max(np.abs(full(z).z - z)) < 1e-9
    mu_half = np.linalg.eigvals(half.jacobian(z, method="exact")[0])
    mu_full = np.linalg.eigvals(full.jacobian(z, method="exact")[0])
    # J_full = J_half(P z) J_half(z) with relabelling: at the symmetric gait
    # the full-stride multipliers are the squares of the half-stride ones
    for m in mu_half ** 2:
        assert np.min(np.abs(mu_full - m)) < 1e-6


def test_full_stride_single_stance_refuses_a_left_leg_in_stance_at_the_right_touchdown(maps):
    # the left foot, behind and armed, lands early in the right stance and
    # is still on the ground when the right leg lands again
    _, full = maps
    out = full(np.array([0.3, -0.5, 0.2, -0.2, 0.0])).outcome
    assert not out.ok
    assert "the left leg is in stance at the right touch-down" in out.reason


def test_flight_phases_and_half_stride_shift_from_footfalls():
    from gaitatlas.gaits.classify import flight_phases, half_stride_shifted
    from gaitatlas.gaits.metrics import Footfall

    T = 2.0
    running = [Footfall("r", 0.0, 0.6), Footfall("l", 1.0, 1.6)]
    assert flight_phases(running, T) == 2 and half_stride_shifted(running, T)
    two_flight_gallop = [Footfall("r", 0.0, 0.5), Footfall("l", 0.9, 1.3)]
    assert flight_phases(two_flight_gallop, T) == 2 and not half_stride_shifted(two_flight_gallop, T)
    leaping = [Footfall("r", 0.0, 0.5), Footfall("l", 1.6, 0.2)]   # wraps round the start
    assert flight_phases(leaping, T) == 1
    walking = [Footfall("r", 0.0, 1.2), Footfall("l", 1.0, 0.2)]
    assert flight_phases(walking, T) == 0


# -- galloping whose double stance vanishes (docs/models.md M10) -----------------
#: guesses on forward bipedal galloping (asymmetric-double-stance, ẋ ≈ 3.1)
#: close to where the left leg's lift-off reaches the right touch-down;
#: Newton corrects them at the energies given
GALLOP_GUESSES = ((6.0757, [3.27756743, 5.837e-04, -0.78643194, 0.78924707]),
                  (6.0925, [3.28275056, 1.890e-04, -0.78857113, 0.78945701]),
                  (6.0988, [3.28469391, 3.522e-05, -0.78937293, 0.78953625]))


def _left_liftoff_gap(pmap, z):
    """Time from the right touch-down (the section) to the left lift-off
    that ends the left stance overlapping it: after the section on the
    galloping with double stance (> 0), before it with two flights (< 0)."""
    tr = pmap.trajectory(z, dt_out=0.0)
    lo = [e.t for e in tr.events if e.name == "liftoff_l"]
    T = tr.events[-1].t
    return lo[0] if pmap.pattern.name == "asymmetric-double-stance" else lo[-1] - T


def test_galloping_goes_on_with_two_flight_phases_where_its_double_stance_vanishes():
    from gaitatlas.explorer.crossing import cross_footfall_change
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions

    ex = BranchComputer("biped", {}, ExploreOptions())
    gallop = ex.context("asymmetric-double-stance").pmap
    pts = []
    for e, guess in GALLOP_GUESSES:
        sol = find_periodic(gallop, np.array(guess), energy=e, tol=1e-11)
        assert sol.converged
        pts.append(sol.z)
    log = []
    cr = cross_footfall_change(ex, "asymmetric-double-stance", np.array(pts), log)
    assert cr is not None, log
    assert cr.pattern == "asymmetric-single-stance"
    assert cr.events == ["liftoff_l", "touchdown_r"]   # across the section event
    two_flights = ex.context(cr.pattern)
    q = two_flights.pmap
    assert np.max(np.abs(q(cr.seed).z - cr.seed)) < 1e-9
    assert two_flights.family.signature(cr.seed) == ("liftoff_r", "touchdown_l", "liftoff_l", "touchdown_r")
    # independent of the leap: the gap of the left lift-off to the section
    # event, extrapolated linearly from each side, vanishes at one energy
    e_p = [gallop.energy(z) for z in pts[-2:]]
    g_p = [_left_liftoff_gap(gallop, z) for z in pts[-2:]]
    beyond = find_periodic(q, cr.seed + 0.5 * cr.leap * cr.tangent, energy=q.energy(cr.seed) + 0.01,
                           tol=1e-11)
    assert beyond.converged
    e_q = [q.energy(cr.seed), q.energy(beyond.z)]
    g_q = [_left_liftoff_gap(q, cr.seed), _left_liftoff_gap(q, beyond.z)]
    assert g_p[-1] > 0 > g_q[0] > g_q[1]
    # the gait beyond solves the literature's boundary-value problem, all event
    # times unknowns, integrated by scipy (an oracle independent of the engine)
    from gaitatlas.models.biped import bvp

    for z in (cr.seed, beyond.z):
        ev = {e.name: e.t for e in q.trajectory(z, dt_out=0.0).events}
        u = np.array([*z, ev["touchdown_l"], ev["liftoff_l"], ev["liftoff_r"], ev["touchdown_r"]])
        assert np.max(np.abs(bvp.residual(u))) < 1e-8
        assert bvp.energy(u) == pytest.approx(q.energy(z), abs=1e-12)
    zero_p = e_p[1] - g_p[1] * (e_p[1] - e_p[0]) / (g_p[1] - g_p[0])
    zero_q = e_q[0] - g_q[0] * (e_q[1] - e_q[0]) / (g_q[1] - g_q[0])
    assert zero_p == pytest.approx(zero_q, abs=2e-3)
    assert e_p[1] < zero_p < e_q[0]


# -- the option, in the explorer and on the command line ---------------------------
def _crossings(cross: bool, path):
    from gaitatlas.explorer import ExploreOptions, explore

    a = explore(path, "biped", options=ExploreOptions(patterns=("symmetric-double-stance",), energy_max=1.2,
                                                      cross_footfall_changes=cross))
    try:
        # the event-driven crossings (M10), not the timed stage's (pattern "+times", M14)
        return [b for b in a.bifurcations() if b["kind"] == "footfall_change" and "to_pattern" in (b["detail"] or {})
                and not b["pattern"].endswith("+times")]
    finally:
        a.close()


def test_skipping_in_place_is_handed_over_only_with_crossing_on(tmp_path):
    """Skipping in place (symmetric-double-stance) ends where its right leg's
    second landing vanishes (E 0.913): with crossing on, the explorer stores
    the change towards the walking pattern; with it off, nothing of the kind."""
    on = _crossings(True, tmp_path / "on.sqlite")
    assert on and {b["detail"]["to_pattern"] for b in on} == {"symmetric-single-double-stance"}
    assert all(b["detail"]["events"] == ["touchdown_r"] and abs(b["energy"] - 0.9133) < 1e-3 for b in on)
    assert _crossings(False, tmp_path / "off.sqlite") == []


@pytest.mark.parametrize("args, needle", [(["--max-period", "0"], "--max-period"),
                                          (["--cross", "--no-cross", "--max-period", "-1"], "--max-period"),
                                          (["--corrector", "broyden"], "--corrector")])
def test_bad_explore_options_are_one_line(tmp_path, args, needle):
    import subprocess
    import sys

    from conftest import assert_bad_input, snapshot

    before = snapshot(tmp_path)
    p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", "explore", "biped", "--out",
                        str(tmp_path / "x.sqlite"), *args], capture_output=True, text=True, timeout=120)
    assert_bad_input(p.returncode, p.stderr, needle, before=before, root=tmp_path)
