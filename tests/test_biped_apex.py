"""The biped's apex section (docs/models.md B10): patterns ``apex`` and
``apex-alternating``, z = (ẋ, y, α_l, α̇_l, α_r, α̇_r) at a flight apex.

A gait is one orbit whatever section reads it, so a gait found on the
touch-down section (B7), read again at the apex of one of its flights, must be
a fixed point of the apex map, and its multipliers over a full stride must be
the same, up to the trivial ones (+1 and the massless swing legs' zeros): for a
half-stride-symmetric running gait the squares of its half-stride multipliers,
for a full-stride hopping gait its multipliers. The apex state is computed
here from the touch-down map's lift-off event and the flight's closed form
time (ẏ falls at rate 1: the apex is ẏ_lo after the lift-off)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.gait import find_gait
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import simulate
from gaitatlas.hybrid.status import T_MAX
from gaitatlas.models import biped as B
from gaitatlas.models import get_model

pytestmark = pytest.mark.xdist_group("biped")

RUN = "symmetric-single-stance"
RUN_Z = np.array([0.9409372919, -0.3319767181, 0.3345536499, -0.3762148401, 0.6782155427])
HOP = "asymmetric-double-stance"
HOP_Z = np.array([1.1497378982, -0.7024814732, 0.2707956644, 0.2707956645])
APEX_KEYS = ("xd", "y", "alpha_l", "alphad_l", "alpha_r", "alphad_r")


def apex_state(pm, z):
    """The section state of the flight apex after the last lift-off of the map from z."""
    tr = pm.trajectory(z, dt_out=0)
    assert tr.outcome.ok, tr.outcome.reason
    lo = [e for e in tr.events if e.name.startswith("liftoff")][-1]
    assert lo.z[B.PHASE] != B.STANCE and lo.z[B.PHASE + 1] != B.STANCE and lo.y[B.YD] > 0
    d = np.zeros(B.N_DISC)
    d[B.PHASE] = d[B.PHASE + 1] = B.ARMED
    fl = simulate("biped", lo.y, d, pm.params, t_max=float(lo.y[B.YD]), dt_out=0,
                  rtol=pm.rtol, atol=pm.atol)
    assert fl.outcome.status == T_MAX and not fl.events   # no touch-down before the apex
    y = fl.y[-1]
    assert abs(y[B.YD]) <= 1e-14
    return np.array([y[B.XD], y[B.Y], y[B.AL], y[B.ALD], y[B.AR], y[B.ARD]])


def nontrivial(mu, n_zero):
    """The multipliers without the one nearest +1 and the ``n_zero`` smallest."""
    mu = list(mu)
    mu.pop(int(np.argmin(np.abs(np.array(mu) - 1.0))))
    for _ in range(n_zero):
        mu.pop(int(np.argmin(np.abs(np.array(mu)))))
    return np.sort_complex(np.array(mu))


def _match(a, b):
    """Max distance between two multiplier sets (a greedy pairing)."""
    b = list(b)
    worst = 0.0
    for x in a:
        j = int(np.argmin([abs(x - y) for y in b]))
        worst = max(worst, abs(x - b.pop(j)))
    return worst


@pytest.fixture(scope="module", params=[0.0, 0.1], ids=["zeta0", "zeta0.1"])
def running(request):
    pm0 = PoincareMap("biped", RUN)
    g = find_gait("biped", RUN, dict(zip(pm0.keys, RUN_Z)), fix="energy",
                  params={"zeta_swing": request.param}, tol=1e-12)
    return g


def test_apex_patterns_are_declared_with_their_keys():
    for name in ("apex", "apex-alternating"):
        pm = PoincareMap("biped", name)
        assert pm.keys == APEX_KEYS and not pm.pattern.half_stride
        assert pm.pattern.section_touchdown_leg is None
    with pytest.raises(ParameterError, match="below the ground"):
        PoincareMap("biped", "apex").full_state(np.array([0.5, -0.1, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ParameterError, match="number of section coordinates"):
        PoincareMap("biped", "apex").full_state(np.zeros(5))


def test_running_gait_read_at_its_apex_is_a_fixed_point_with_the_same_multipliers(running):
    g = running
    pm = g.pmap
    za = apex_state(pm, g.z)
    pa = PoincareMap("biped", "apex-alternating", pm.params)
    res = float(np.max(np.abs(pa.image(za) - za)))
    assert abs(pa.energy(za) - pm.energy(g.z)) <= 1e-10     # integration error only
    Jh, _ = pm.jacobian(g.z, method="exact")
    Ja, _ = pa.jacobian(za, method="exact")
    mh = nontrivial(np.linalg.eigvals(Jh), 1) ** 2          # two half strides
    ma = nontrivial(np.linalg.eigvals(Ja), 2)
    err = _match(ma, mh)
    print(f"zeta={pm.params['zeta_swing']}: apex {dict(zip(APEX_KEYS, np.round(za, 8)))}, "
          f"|P_apex(z) - z| = {res:.1e}; full-stride multipliers touch-down {np.round(mh, 8)}, "
          f"apex {np.round(ma, 8)}, max difference {err:.1e}")
    assert res <= 1e-8
    assert err <= 1e-7
    # the apex map's trivial multipliers: +1 and two zeros, found as such
    ga = find_gait("biped", "apex-alternating", dict(zip(APEX_KEYS, za)), fix="energy",
                   params=pm.params, tol=1e-11)
    assert np.max(np.abs(ga.z - za)) <= 1e-8
    fl = ga.floquet()
    assert len(fl.trivial) == 3, [t.why for t in fl.trivial]
    m = ga.metrics()
    assert get_model("biped").classify("apex-alternating", m, ga.state) == "running"
    assert m.speed == pytest.approx(g.metrics().speed, abs=1e-8)


def test_apex_map_exact_jacobian_matches_finite_differences(running):
    pm = running.pmap
    za = apex_state(pm, running.z)
    pa = PoincareMap("biped", "apex-alternating", pm.params)
    Je, _ = pa.jacobian(za, method="exact")
    Jf, _ = pa.jacobian(za, step=1e-6, method="fd")
    err = float(np.max(np.abs(Je - Jf)))
    print(f"apex-alternating zeta={pm.params['zeta_swing']}: |J_exact - J_fd| = {err:.1e}")
    assert err <= 1e-6 * max(1.0, float(np.max(np.abs(Je))))


def test_hopping_gait_read_at_its_apex_is_a_fixed_point_of_the_free_apex_map():
    g = find_gait("biped", HOP, dict(zip(PoincareMap("biped", HOP).keys, HOP_Z)), fix="xd", tol=1e-12)
    pm = g.pmap
    za = apex_state(pm, g.z)
    pa = PoincareMap("biped", "apex", pm.params)
    res = float(np.max(np.abs(pa.image(za) - za)))
    Jt, _ = pm.jacobian(g.z, method="exact")
    Ja, _ = pa.jacobian(za, method="exact")
    mt = nontrivial(np.linalg.eigvals(Jt), 0)
    ma = nontrivial(np.linalg.eigvals(Ja), 2)
    err = _match(ma, mt)
    print(f"hopping: |P_apex(z) - z| = {res:.1e}; multipliers touch-down {np.round(mt, 8)}, "
          f"apex {np.round(ma, 8)}, max difference {err:.1e}")
    assert res <= 1e-8
    assert err <= 1e-7
    gh = find_gait("biped", "apex", dict(zip(APEX_KEYS, za)), fix="energy", tol=1e-11)
    assert np.max(np.abs(gh.z - za)) <= 1e-8
    assert get_model("biped").classify("apex", gh.metrics(), gh.state) == "hopping"


def _bifurcation_energies(path, pattern, energy_max):
    from gaitatlas import ExploreOptions, explore

    atlas = explore(path, "biped", options=ExploreOptions(patterns=(pattern,), energy_max=energy_max,
                                                          max_branches=1))
    try:
        return sorted(float(b["energy"]) for b in atlas.bifurcations()), atlas.branches()[0]
    finally:
        atlas.close()


def test_the_apex_families_start_from_the_in_place_orbits_with_the_known_bifurcations(tmp_path):
    """Hopping in place on ``apex`` (E = y at the apex) has its first branch
    point where the flight lasts half a swing period, E = 1 + π²/40 (docs/models.md
    §2, known facts); running in place on ``apex-alternating`` has the same
    bifurcation energies as on the touch-down section."""
    hop, first = _bifurcation_energies(tmp_path / "hop.sqlite", "apex", 1.3)
    assert first["pattern"] == "apex"
    bp = [e for e in hop if abs(e - 1.2467) < 1e-3]
    print("apex hopping in place: bifurcations at E =", hop)
    assert bp and abs(bp[0] - (1 + np.pi ** 2 / 40)) <= 1e-6
    run_apex, _ = _bifurcation_energies(tmp_path / "ra.sqlite", "apex-alternating", 1.6)
    run_td, _ = _bifurcation_energies(tmp_path / "rt.sqlite", RUN, 1.6)
    print("running in place: apex", np.round(run_apex, 7), "touch-down", np.round(run_td, 7))
    assert len(run_apex) == len(run_td) >= 5
    assert np.max(np.abs(np.array(run_apex) - np.array(run_td))) <= 1e-5
