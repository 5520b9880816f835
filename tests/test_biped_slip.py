"""``biped_slip`` (docs/models.md §3): self-stable running at the apex section,
walking with double-humped forces at the mid-stance section, conservation
laws, the relabelled half stride, the reference integrator, bad input.

Two kinds of number (issue 18, item 6): *independent checks* — the mean
vertical force of a periodic stride is one body weight, the energy family's
multiplier is 1, the symmetric running stride lands and lifts off at the same
height, the relabelled half stride and the reference integrator agree — and
*regression pins*, marked so: the gaits' section states, speeds, duty factors
and the non-trivial multipliers (0.704, 1.463, 1.309) were measured from this
code (docs/models.md §3, Decision 4, "measured"), not taken from a
publication; they catch a change, they do not show it right."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from gaitatlas.cli import app
from gaitatlas.gaits import find_gait
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.models import biped_slip as s

pytestmark = pytest.mark.xdist_group("biped_slip")


@pytest.fixture(scope="module")
def run():
    g = find_gait("biped_slip", "running", {"xd": 1.79, "y": 1.0}, fix="y",
                  params={"alpha0": 0.5})
    assert g.solution.converged
    return g


@pytest.fixture(scope="module")
def walk():
    g = find_gait("biped_slip", "walking", {"xd": 0.3, "y": 0.96, "yd": 0.0},
                  params={"alpha0": 0.35})
    assert g.solution.converged
    return g


def test_running_is_self_stable_at_large_angle_of_attack(run):
    assert run.z == pytest.approx([1.79383, 1.0], abs=1e-5)          # regression pin
    fl = run.floquet()
    mu = sorted(abs(m.value) for m in fl.multipliers)
    assert mu[1] == pytest.approx(1.0, abs=1e-6)     # the energy family
    assert mu[0] == pytest.approx(0.704, abs=0.005)  # self-stable (regression pin)
    assert fl.stable


def test_running_unstable_at_small_angle_of_attack():
    g = find_gait("biped_slip", "running", {"xd": 1.0, "y": 1.0}, fix="y",
                  params={"alpha0": 0.35})
    assert g.z[0] == pytest.approx(1.01055, abs=1e-4)                 # regression pin
    mu = sorted(abs(m.value) for m in g.floquet().multipliers)
    assert mu[1] == pytest.approx(1.463, abs=0.005)                  # regression pin
    assert not g.floquet().stable


def test_running_metrics(run):
    m = run.metrics()
    assert m.mean_vertical_grf == pytest.approx(1.0, abs=1e-6)
    assert set(m.humps.values()) == {1}
    assert all(d < 0.5 for d in m.duty_factors.values())   # flight phases
    assert m.duty_factors["l"] == pytest.approx(m.duty_factors["r"], abs=1e-9)
    # symmetric: touch-down and lift-off at the same height (cos alpha0)
    r = run.pmap(run.z)
    assert r.z == pytest.approx(run.z, abs=1e-9)


def test_walking_has_double_humped_forces(walk):
    assert walk.state["yd"] == pytest.approx(0.0, abs=1e-8)  # symmetric about mid-stance
    assert walk.z[:2] == pytest.approx([0.30149, 0.95743], abs=1e-4)  # regression pin
    m = walk.metrics()
    assert m.speed == pytest.approx(0.3271, abs=1e-3)                 # regression pin
    assert m.humps == {"l": 2, "r": 2}
    assert m.duty_factors["r"] == pytest.approx(0.662, abs=0.002)   # double support (regression pin)
    assert m.mean_vertical_grf == pytest.approx(1.0, abs=1e-6)
    feet = {f.leg: f for f in m.footfalls}
    assert len(m.footfalls) == 2   # one (wrapped) stance per leg
    assert feet["r"].liftoff < feet["r"].touchdown   # the stance spans the section
    mu = sorted(abs(mu.value) for mu in walk.floquet().multipliers)
    assert mu[0] == pytest.approx(1.0, abs=1e-6)
    assert mu[1] == pytest.approx(1.309, abs=0.005)                  # regression pin


def test_half_stride_relabelling_equals_full_stride(walk, run):
    for g, full in ((walk, "walking-full"), (run, "running-full")):
        pf = PoincareMap("biped_slip", full, g.params)
        r = pf(g.z)
        assert r.outcome.ok
        assert r.z == pytest.approx(g.z, abs=1e-9)
        assert r.time == pytest.approx(2 * g.pmap(g.z).time, abs=1e-9)


def test_energy_conserved(walk):
    tight = PoincareMap("biped_slip", "walking", walk.params, rtol=1e-12, atol=1e-12)
    tr = tight.trajectory(walk.z, dt_out=0.002)
    e = np.array([s.energy(tr.y[i], tr.z[i], tight.p) for i in range(tr.t.size)])
    assert np.max(np.abs(e - e[0])) <= 1e-10


@pytest.mark.parametrize("which", ["run", "walk"])
def test_reference_integrator_agrees(request, which):
    g = request.getfixturevalue(which)
    out, t, status, scode, log = reference_poincare_map(g.pmap, g.z)
    r = g.pmap(g.z)
    assert status == 0 and scode == 0
    assert out == pytest.approx(r.z, abs=1e-8)
    assert t == pytest.approx(r.time, abs=1e-8)


def test_asymmetric_legs(walk):
    with pytest.raises(ParameterError, match="dalpha_l"):
        PoincareMap("biped_slip", "walking", {"alpha0": 0.35, "dalpha_l": 0.01})
    pf = PoincareMap("biped_slip", "walking-full", {"alpha0": 0.35, "dalpha_l": 0.002})
    r = pf(walk.z)
    assert r.outcome.ok and np.max(np.abs(r.z - walk.z)) > 1e-4


def test_bad_input():
    with pytest.raises(ParameterError, match="unknown pattern"):
        PoincareMap("biped_slip", "hopping")
    with pytest.raises(ParameterError, match="alpha0"):
        PoincareMap("biped_slip", "running", {"alpha0": 2.0})
    pm = PoincareMap("biped_slip", "walking")
    assert "compressed" in pm([0.3, 1.2, 0.0]).outcome.reason
    assert "below the ground" in PoincareMap("biped_slip", "running")([1.0, -0.1]).outcome.reason
    with pytest.raises(ParameterError, match="needs 2"):
        PoincareMap("biped_slip", "running")(np.zeros(3))
    # an apex too low to touch down at alpha0: the ready leg never lands
    r = PoincareMap("biped_slip", "running", {"alpha0": 0.5})([1.0, 0.8])
    assert not r.outcome.ok and "fell" in r.outcome.reason


def test_cli_find_named_walk():
    res = CliRunner().invoke(app, ["find", "biped_slip", "--gait", "walk", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["pattern"] == "walking" and out["grf_humps"] == {"l": 2, "r": 2}
    assert out["params"]["alpha0"] == 0.35
