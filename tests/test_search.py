"""Random-restart gait search: what it returns is periodic, classified, distinct."""

import dataclasses

import numpy as np
import pytest

from gaitatlas.gaits.metrics import gait_metrics
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.gaits.search import random_gaits

RUNNING = {"xd": (0.1, 1.5), "yd": (-1.2, 0.0), "alpha_r": (0.0, 0.6), "alpha_l": (-0.6, 0.6),
           "alphad_l": (-2.0, 2.0)}


@pytest.fixture(scope="module")
def running_map():
    return PoincareMap("biped", "symmetric-single-stance", {})


def test_found_running_gaits_are_periodic_distinct_and_keep_a_flight_phase(running_map):
    found = random_gaits(running_map, RUNNING, 150, seed=3)
    assert len(found) >= 5
    zs = np.array([running_map.vector(g.state) for g in found])
    for g, z in zip(found, zs):
        # independent check: the map at the stored state returns it
        assert np.max(np.abs(running_map.image(z) - z)) <= 1e-9
        assert g.speed == pytest.approx(z[0], rel=0.1)
        assert g.gait_class == "running"
        # the swing leg's timing forces a flight phase (docs/atlas.md, "open")
        assert g.flight > 0.25
        assert g.flight + g.single + g.double == pytest.approx(1.0, abs=1e-9)
    d = np.linalg.norm(zs[:, None, :] - zs[None, :, :], axis=-1)
    assert np.all(d[np.triu_indices(len(zs), 1)] >= 1e-3)
    # states already known are not found again: the same guesses give nothing new
    assert random_gaits(running_map, RUNNING, 150, seed=3, known=zs) == []


@pytest.mark.parametrize("kwargs, message", [
    ({"ranges": {"xd": (0.1, 1.0)}, "guesses": 0}, "guesses must be an integer >= 1"),
    ({"ranges": {"xd": (1.0, 0.1)}, "guesses": 3}, "ranges['xd'] must be a pair"),
    ({"ranges": {"yd": (-1.0, 0.0)}, "guesses": 3}, "ranges must give 'xd'"),
    ({"ranges": {"xd": (0.1, 1.0), "foot": (0, 1)}, "guesses": 3}, "unknown state key 'foot'"),
    ({"ranges": {"xd": (0.1, 1.0)}, "guesses": 3, "distinct": 0.0}, "distinct must be"),
])
def test_bad_search_options_are_named(running_map, kwargs, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("(", r"\(")):
        random_gaits(running_map, **kwargs)


def test_a_fixed_point_that_takes_no_time_is_not_a_gait(monkeypatch):
    # found by the hopping-section search (seed 3): the right leg at rest
    # length at the section. Before docs/models.md M15 the engine let its
    # lift-off fire 1e-15 after the start by the guard's rounding, the foot
    # landed again at once and the map returned its start after 1e-14; under
    # M15 a guard on its surface counts as crossed: the stride is a real one
    pmap = PoincareMap("biped", "asymmetric-double-stance")
    z = np.array([0.3839190424188802, -0.3809715236099602, -0.10630309174212783, -0.7778862097788065])
    r = pmap(z)
    assert r.outcome.ok and r.time > 1.0 and np.max(np.abs(r.z - z)) > 1e-3
    # the metrics refuse a fixed point of the map that takes no time: the
    # same map result with its time set to 1e-14, the old engine's
    tiny = dataclasses.replace(r, z=z.copy(), time=1e-14)
    monkeypatch.setattr(PoincareMap, "__call__", lambda self, zz: tiny)
    with pytest.raises(MapFailure, match="takes no time"):
        gait_metrics(pmap, z)
    monkeypatch.undo()
    # and a recording step too small for the map's time limit is refused, not allocated
    with pytest.raises(ParameterError, match="dt_out=.* is too small"):
        pmap.trajectory(z, dt_out=1e-12)
