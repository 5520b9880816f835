"""The compiled engine against the scipy ``solve_ivp`` oracle.

``gaitatlas.hybrid.reference`` integrates the same model functions with
scipy's DOP853 and restarts at every event; it shares no integration or event
code with the compiled engine, so agreement to ~1e-9 on the final state of a
stride checks both the integrator and the event handling.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.reference import reference_integrate, reference_poincare_map
from gaitatlas.hybrid.simulate import model_spec, simulate
from gaitatlas.hybrid.status import STOPPED, T_MAX

ALL = ("symmetric-single-stance", "asymmetric-double-stance", "symmetric-double-stance",
       "symmetric-single-double-stance")
N_STATES = 10


@pytest.fixture(scope="module")
def maps():
    return {p: PoincareMap("biped", p) for p in ALL}


def random_states(m, seed):
    """In-place states (ẏ0 in [-2.5, -0.5]) with perturbations of 0.02; for the
    single-stance start the left foot is kept below the ground."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(N_STATES):
        z = m.vector({"yd": rng.uniform(-2.5, -0.5)}) + rng.uniform(-0.02, 0.02, m.dim)
        if m.pattern.single_stance:
            z[3] = rng.uniform(-0.9, 0.9) * z[2]
        out.append(z)
    return out


@pytest.mark.parametrize("pattern", ALL)
def test_compiled_map_agrees_with_scipy_oracle(maps, pattern):
    m = maps[pattern]
    names = m.spec.event_names
    agreed = 0
    worst = worst_t = 0.0
    for z in random_states(m, seed=1000 + ALL.index(pattern)):
        r = m(z)
        tr = m.trajectory(z, dt_out=0.5)  # for the event sequence
        z_ref, t_ref, status_ref, scode_ref, log = reference_poincare_map(m, z)
        # both fail or both succeed, for the same reason
        assert r.outcome.status == status_ref, (z, r.outcome.reason)
        assert r.outcome.section_code == scode_ref, (z, r.outcome.reason)
        assert [e.name for e in tr.events] == [names[k] for _, k in log]
        assert r.n_events == len(log)
        if not r.outcome.ok:
            continue
        agreed += 1
        worst = max(worst, float(np.max(np.abs(r.z - z_ref))))
        worst_t = max(worst_t, abs(r.time - t_ref))
        ev_t = np.array([e.t for e in tr.events])
        assert np.max(np.abs(ev_t - [t for t, _ in log])) <= 1e-9
    print(f"{pattern}: {agreed}/{N_STATES} strides agree; max |dz| {worst:.2e}, "
          f"max |dT| {worst_t:.2e}")
    assert agreed >= 6
    assert worst <= 1e-9
    assert worst_t <= 1e-9


# regression: lengthening touch-downs are grazes in both paths (they used to end
# differently, 29 vs 4 events, for z = [-0.0901, -2.3637, -0.2516, -0.2020])


@pytest.mark.parametrize("pattern", ALL)
def test_failed_states_fail_alike_in_both_paths(maps, pattern):
    m = maps[pattern]
    rng = np.random.default_rng(77 + ALL.index(pattern))
    states = [m.vector({"yd": -10.0})]                       # leg fully compressed
    for _ in range(12):                                      # far from in place
        z = m.vector({"yd": rng.uniform(-2.5, -0.5)}) + rng.uniform(-0.3, 0.3, m.dim)
        states.append(z)
    n_failed = 0
    for z in states:
        r = m(z)
        _, _, status_ref, scode_ref, log = reference_poincare_map(m, z)
        assert (r.outcome.status, r.outcome.section_code) == (status_ref, scode_ref), z
        assert r.n_events == len(log)
        n_failed += not r.outcome.ok
    assert n_failed >= 1


def test_oracle_and_engine_agree_on_the_bouncing_ball():
    spec = model_spec("bouncing_ball")
    p = spec.params({"e": 0.9})
    status, _, t, y, z, log = reference_integrate(spec, [1.0, 0.0], [0.0], p, t_max=12.0)
    tr = simulate(spec, [1.0, 0.0], [0.0], p, t_max=12.0, dt_out=0)
    assert status == T_MAX == tr.outcome.status
    assert [k for _, k in log] == [e.index for e in tr.events]
    ref_t = np.array([tt for tt, _ in log])
    assert np.max(np.abs(ref_t - [e.t for e in tr.events])) <= 1e-12
    assert np.max(np.abs(y - tr.y[-1])) <= 1e-10
    # the oracle itself against the closed form: first impact at √2
    assert abs(ref_t[0] - math.sqrt(2.0)) <= 1e-12


def test_oracle_and_engine_agree_on_a_biped_bound():
    spec = model_spec("biped")
    p = spec.params()
    # a forward bound: both legs land and lift off (all touch-downs compress
    # their leg, see test_biped's tension test for the other case)
    y0 = [0.0, 1.05, 0.6, -0.3, 0.25, 0.3, -0.4, -0.6]
    z0 = np.zeros(9)
    z0[:2] = 1.0  # both legs armed
    stop = spec.event_index("touchdown_r")
    status, _, t, y, z, log = reference_integrate(spec, y0, z0, p, t_max=20.0,
                                                  stop_event=stop, stop_count=2)
    tr = simulate(spec, y0, z0, p, t_max=20.0, dt_out=0, stop_event="touchdown_r",
                  stop_count=2)
    assert status == STOPPED and tr.outcome.ok
    assert [k for _, k in log] == [e.index for e in tr.events]
    assert len(log) == 6
    assert abs(t - tr.t_end) <= 1e-9
    err = float(np.max(np.abs(y - tr.y[-1])))
    print(f"biped bound, two right touch-downs: max state difference {err:.2e}")
    assert err <= 1e-9


@pytest.mark.parametrize("yd", [-0.02, -0.3])
def test_near_in_place_running_agrees_with_oracle(maps, yd):
    # regression: at 1ae9b10 the engine lost the left leg's arm event at the
    # right lift-off (unpolished lift-off state) and reported 'fell'
    m = maps["symmetric-single-stance"]
    z = m.vector({"yd": yd, "xd": 1e-6})
    z_ref, _, status_ref, _, _ = reference_poincare_map(m, z)
    assert status_ref == STOPPED and z_ref is not None
    r = m(z)
    assert r.outcome.ok, r.outcome.reason
    assert np.max(np.abs(r.z - z_ref)) <= 1e-9
