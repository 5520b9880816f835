"""The fast paths of the gait metrics (gaits/metrics.py) against the slow,
independent ones: the compiled sampling loop against the model's functions
called one sample at a time, the numpy Simpson rule against scipy's, and a
record's metrics on a half-stride gait (relabelled second map) against the
trajectory built without the shortcut."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson as scipy_simpson

from gaitatlas.gaits.metrics import _segments, energy_and_grf, gait_metrics, simpson
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.stride import stride_trajectory


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 17, 250, 251])
def test_simpson_is_scipys(n):
    rng = np.random.default_rng(n)
    x = np.cumsum(rng.uniform(0.01, 1.0, n))
    y = np.sin(3 * x) + rng.normal(0, 0.1, n)
    ref = float(scipy_simpson(y, x=x))
    assert simpson(y, x) == pytest.approx(ref, rel=1e-14, abs=1e-15)


def test_simpson_exact_on_parabolas_unequal_steps():
    """Simpson's rule on unequal intervals integrates a parabola exactly."""
    x = np.array([0.0, 0.1, 0.35, 0.4, 0.9, 1.0, 1.3])
    y = 2 * x ** 2 - x + 0.5
    exact = 2 * 1.3 ** 3 / 3 - 1.3 ** 2 / 2 + 0.5 * 1.3
    assert simpson(y, x) == pytest.approx(exact, rel=1e-13)


@pytest.mark.parametrize("pattern,yd", [("asymmetric-double-stance", -1.0), ("symmetric-single-stance", -1.5)])
def test_sampling_loop_equals_model_functions(pattern, yd):
    """energy_and_grf (one compiled loop) gives bitwise the values of the
    model's energy and vertical_grf called sample by sample, and the
    metrics' mean vertical force over the stride is body weight (an
    independent check of the impulse)."""
    import importlib

    pm = PoincareMap("biped", pattern)
    z = pm.vector({"yd": yd})
    r = pm(z)
    maps = 2 if pm.pattern.half_stride else 1
    traj = stride_trajectory(pm, z, dt_out=r.time * maps / 240, maps=maps)   # as the metrics sample it
    E, G = energy_and_grf(pm, traj.y, traj.z)
    mod = importlib.import_module(pm.spec.module)
    buf = np.zeros(G.shape[1])
    for k in range(traj.t.size):
        mod.vertical_grf(traj.y[k], traj.z[k], pm.p, buf)
        assert np.array_equal(G[k], buf)
        assert E[k] == mod.energy(traj.y[k], traj.z[k], pm.p)
    m = gait_metrics(pm, z, samples_per_stride=240)
    assert abs(m.mean_vertical_grf - 1.0) <= 1e-5   # Simpson at 240 samples a stride: 2e-6
    T = traj.t_end
    scipy_impulse = sum(scipy_simpson(G[s].sum(axis=1), x=traj.t[s]) for s in _segments(traj.t))
    assert m.mean_vertical_grf == pytest.approx(scipy_impulse / T, rel=1e-13)


def test_first_map_shortcut_keeps_the_half_stride_trajectory():
    """Passing the first map's result (``first=``) and leaving the first
    map's trajectory unrelabelled gives the same full stride as evaluating
    it again (a half-stride pattern: the second map relabelled)."""
    pm = PoincareMap("biped", "symmetric-double-stance")
    z = pm.vector({"yd": -1.0})
    a = stride_trajectory(pm, z, dt_out=0.01)
    b = stride_trajectory(pm, z, dt_out=0.01, first=pm(z))
    assert np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y) and np.array_equal(a.z, b.z)
    assert [(e.t, e.name) for e in a.events] == [(e.t, e.name) for e in b.events]
    assert a.t_end > 0 and len(a.events) >= 2
