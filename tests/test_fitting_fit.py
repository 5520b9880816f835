"""Fitting gaits to vertical forces: cost, fits to the shipped human walking data,
parameter recovery on a synthetic horse trot, sensitivity (docs/fitting.md).

The numbers asserted here were measured with this package (see docs/fitting.md).
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from conftest import load_script
from gaitatlas.fitting import AveragingOptions, GrfRecording, load_builtin, stride_average
from gaitatlas.fitting.cost import GrfCost, model_legs, model_stride, r_squared, stride_cost
from gaitatlas.fitting.fit import FIT_STARTS, FitOptions, fit_gait
from gaitatlas.fitting.sensitivity import sensitivity
from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.nearest import find_nearest
from gaitatlas.hybrid.model import ParameterError

ROOT = Path(__file__).resolve().parents[1]


def _example(name):
    return load_script(f"examples/{name}.py", name)


@pytest.fixture(scope="module")
def human():
    return stride_average(load_builtin("human-walking"), AveragingOptions(mirror_half_stride=True))


@pytest.fixture(scope="module")
def slip_walk():
    st = FIT_STARTS["biped_slip"]["walk"]
    gait, _ = find_nearest("biped_slip", st.pattern, st.state, st.params)
    assert gait.solution.converged
    return gait


# --- the cost --------------------------------------------------------------------------
def test_cost_and_r2_on_known_curves():
    phase = np.linspace(0, 1, 101)
    data = np.vstack([np.sin(np.pi * phase) ** 2, 1 - phase])
    assert stride_cost(data, data, phase) == 0.0
    assert np.allclose(r_squared(data, data, phase), 1.0)
    mean = np.trapezoid(data, phase, axis=1)
    flat = np.repeat(mean[:, None], phase.size, axis=1)
    assert np.allclose(r_squared(flat, data, phase), 0.0, atol=1e-12)
    # a constant offset of 0.1 on both legs: cost 2 * 0.1^2
    assert stride_cost(data + 0.1, data, phase) == pytest.approx(0.02, rel=1e-12)


def test_model_stride_carries_body_weight_and_is_symmetric(slip_walk, human):
    gc = GrfCost(slip_walk.pmap, human)
    c = gc.curves(slip_walk.z)
    total = np.trapezoid(c.forces.sum(axis=0), c.phase)
    assert total == pytest.approx(1.0, abs=2e-3)          # M g on average (docs/models.md §1)
    # left = right half a stride later (the half-stride relabelling)
    shifted = np.interp((c.phase - 0.5) % 1.0, c.phase, c.curve("r"))
    assert np.max(np.abs(shifted - c.curve("l"))) < 0.02
    # aligned: the model's right leg crosses the data's touch-down threshold at t/T = 0
    assert c.curve("r")[0] == pytest.approx(human.curve("r")[0], abs=1e-6)
    assert gc.threshold == pytest.approx(0.0542, abs=1e-4)


def test_cost_rejects_unnormalised_data_and_unknown_legs(slip_walk):
    from gaitatlas.fitting import GrfDataError

    raw = stride_average(load_builtin("human-walking"),
                         AveragingOptions(mirror_half_stride=True, normalise=False))
    with pytest.raises(GrfDataError, match="not normalised"):
        GrfCost(slip_walk.pmap, raw)
    one = stride_average(load_builtin("human-walking"),
                         AveragingOptions(mirror_half_stride=True, mirror_names={"r": "left"}))
    with pytest.raises(GrfDataError, match="left"):
        GrfCost(slip_walk.pmap, one)


def _self_data(gait, n_strides=12, rate=400.0):
    """Noise-free per-leg forces of ``gait`` through the data layer (in body weights)."""
    t, g, T, _ = model_stride(gait.pmap, gait.z)
    keep = np.concatenate([np.diff(t) > 0, [True]])
    ts = np.arange(0.0, n_strides * T, 1.0 / rate)
    f = np.stack([np.interp(ts % T, t[keep], g[keep, i]) for i in range(g.shape[1])])
    rec = GrfRecording.from_arrays(ts, f, model_legs(gait.pmap), units="bw", source="<self>")
    return stride_average(rec, AveragingOptions(reference_leg="r", min_phase=0.0))


def test_self_fit_recovers_the_walk_from_a_perturbed_start(slip_walk):
    data = _self_data(slip_walk)
    res = fit_gait("biped_slip", data, "walk",
                   FitOptions(params={"k_leg": 21.0, "alpha0": 0.36}, match_stride_time=False))
    # The optimum of noise-free data is at the noise floor of the map (cost ~1e-11,
    # periodicity ~1e-11 at rtol = 1e-10). SLSQP reports success only once the
    # constraint violation is below its ftol (1e-12), i.e. below that floor, so whether
    # it stops early or at its iteration limit is a matter of rounding; res.converged
    # is not what this test is about. Recovery is: a periodic walk, checked again here
    # on a fresh map, that reproduces the data and has the generating parameters.
    assert res.periodicity_residual < 1e-8
    pm = PoincareMap("biped_slip", res.pattern, res.params)
    z = pm.vector(res.state)
    assert np.max(np.abs(pm.image(z) - z)) < 1e-8
    assert res.cost < 1e-9
    assert res.r2_mean > 0.99999
    assert res.params["k_leg"] == pytest.approx(20.0, abs=2e-3)
    assert res.params["alpha0"] == pytest.approx(0.35, abs=1e-4)
    assert res.state["xd"] == pytest.approx(slip_walk.state["xd"], abs=1e-4)


def test_cost_at_explicit_parameters_leaves_the_map(slip_walk, human):
    """GrfCost.cost(z, p=p) is the cost of the map at p, and the map keeps its own p."""
    pm = slip_walk.pmap
    p0 = pm.p.copy()
    p = p0.copy()
    p[pm.spec.parameter_names.index("k_leg")] = 21.0
    c = GrfCost(pm, human).cost(slip_walk.z, p=p)
    fresh = PoincareMap("biped_slip", pm.pattern.name, pm.spec.params_dict(p))
    assert c == GrfCost(fresh, human).cost(slip_walk.z)
    assert c != GrfCost(pm, human).cost(slip_walk.z)
    assert np.array_equal(pm.p, p0)


def test_fit_starts_are_the_models(human):
    """FIT_STARTS[model] is the model's fit_starts(); the named-gait starts carry the
    named gait's pattern, state in its pattern's keys and parameters."""
    from gaitatlas.models import get_model
    from gaitatlas.models.biped.fitting import WALK

    assert FIT_STARTS["biped"] == {"walk": WALK}
    assert WALK.free_params == ("k_leg", "omega_swing")
    quad = get_model("quadruped_aoa")
    trot, named = FIT_STARTS["quadruped_aoa"]["trot"], quad.named_gaits()["trot"]
    keys = PoincareMap("quadruped_aoa", named.pattern, named.params).keys
    assert (trot.pattern, trot.state, trot.params) == (named.pattern, named.guess(keys),
                                                        dict(named.params))
    assert trot.free_params == ("k_H", "k_F", "alpha_H", "alpha_F")
    assert set(FIT_STARTS["biped_slip"]) == {"run", "walk"}
    assert FIT_STARTS["biped_slip"]["walk"].state == {"xd": 0.3, "y": 0.96, "yd": 0.0}
    with pytest.raises(ParameterError, match="unknown model"):
        FIT_STARTS["no_such_model"]


# --- the shipped human walking data ---------------------------------------------------
def test_biped_slip_walk_fits_human_walking(human):
    res = fit_gait("biped_slip", human, "walk")
    # measured: R² 0.9851 per leg, k_leg 17.83, alpha0 0.3947 rad, 0.883 m/s at l0 0.9 m
    assert res.converged and res.match_stride_time
    assert res.r2["r"] > 0.984 and res.r2["l"] > 0.984
    assert res.r2_mean == pytest.approx(0.9851, abs=5e-4)
    assert res.stride_time_s == pytest.approx(human.stride_time_mean, rel=1e-6)
    assert res.leg_length_m == 0.9 and "human" in res.leg_length_source
    assert res.params["k_leg"] == pytest.approx(17.83, abs=0.05)
    assert res.params["alpha0"] == pytest.approx(0.3947, abs=1e-3)
    assert res.speed_m_s == pytest.approx(0.883, abs=0.005)
    assert res.state["yd"] == pytest.approx(0.0, abs=1e-6)     # symmetric walk
    assert res.fit_time_s < 30
    d = res.to_dict()
    assert set(d) >= {"model", "gait", "converged", "cost", "r2", "r2_mean", "state", "params",
                      "stride_time_s", "speed_m_s"}
    assert d["param_units"]["k_leg"] == "M g / l0"


def test_free_stride_time_and_phase_offset_variants(human):
    free = fit_gait("biped_slip", human, "walk", FitOptions(match_stride_time=False))
    # the force shape alone prefers a slow, soft gait: R² 0.9955, stride 2.37 s at 0.9 m
    assert free.converged and free.r2_mean == pytest.approx(0.9955, abs=5e-4)
    assert free.params["k_leg"] == pytest.approx(4.38, abs=0.05)
    assert free.leg_length_from_stride_time_m == pytest.approx(0.231, abs=0.005)
    shifted = fit_gait("biped_slip", human, "walk", FitOptions(phase_offset=True))
    # a free start shift of -0.0178 strides: R² 0.9938, k_leg 25.3
    assert shifted.converged and shifted.r2_mean == pytest.approx(0.9938, abs=5e-4)
    assert shifted.phase_offset == pytest.approx(-0.0178, abs=1e-3)
    assert shifted.params["k_leg"] == pytest.approx(25.33, abs=0.1)


def test_trust_constr_agrees_with_slsqp(human):
    a = fit_gait("biped_slip", human, "walk")
    b = fit_gait("biped_slip", human, "walk", FitOptions(method="trust-constr"))
    assert b.converged
    assert b.cost == pytest.approx(a.cost, rel=1e-6)
    assert b.params["k_leg"] == pytest.approx(a.params["k_leg"], rel=1e-5)


def test_swing_leg_biped_walks_and_fits_the_human_data(human):
    """With grazing touch-downs passing (a foot whose leg would lengthen at once does
    not land), the swing-leg biped walks: one stance per leg and stride, double-humped."""
    res = fit_gait("biped", human, "walk", FitOptions(maxiter=40))
    assert res.converged
    assert res.r2_mean > 0.98                      # measured 0.9851
    contact = res.curves.curve("r")[:-1] > 0.02   # periodic: drop the repeated end point
    n_stances = int(np.count_nonzero(contact & ~np.roll(contact, 1)))
    assert n_stances == 1


# --- sensitivity and parameter recovery -------------------------------------------------
def test_sensitivity_on_human_walk(human):
    res = fit_gait("biped_slip", human, "walk")
    s = sensitivity(res)
    assert [e.name for e in s.entries] == ["xd", "y", "yd", "k_leg", "alpha0"]
    for e in s.entries:
        assert e.increase_plus > 0 and e.increase_minus > 0
        # yd = 0 at mid-stance is the walk's time-reversal symmetry; periodic walks with
        # yd fixed at ±0.001 exist (found with periodicity residuals below 1e-12) but
        # far off the optimum, and whether SLSQP reaches both within maxiter or stalls
        # on one side depends on rounding: yd's flag is not asserted, its increase is
        if e.name != "yd":
            assert e.converged
    # the mid-stance height and vertical speed are the best determined; k_leg the least
    inc = {e.name: e.increase for e in s.entries}
    assert inc["yd"] > inc["y"] > inc["xd"] > inc["alpha0"] > inc["k_leg"]
    assert s.entry("k_leg").sigma / s.entry("k_leg").value < 0.01


def test_trot_recovery_within_the_predicted_tolerance():
    ex = _example("horse_trot_recovery")
    gait, data, fit = ex.run()                     # 1 % noise, 30 strides, 500 kg horse
    assert data.n_strides == 29 and data.legs == ("LH", "RH", "LF", "RF")
    assert fit.converged and fit.r2_mean > 0.9999
    names = ["xd", "k_H", "k_F", "alpha_H", "alpha_F"]
    sens = sensitivity(fit, names=names)
    truth = {"xd": gait.state["xd"], "k_H": gait.params["k_H"], "k_F": gait.params["k_F"],
             "alpha_H": gait.params["alpha_LH"], "alpha_F": gait.params["alpha_LF"]}
    got = {"xd": fit.state["xd"], "k_H": fit.params["k_H"], "k_F": fit.params["k_F"],
           "alpha_H": fit.params["alpha_LH"], "alpha_F": fit.params["alpha_LF"]}
    for name in names:
        e = sens.entry(name)
        assert np.isfinite(e.sigma) and e.sigma > 0
        assert abs(got[name] - truth[name]) <= 3 * e.sigma, (name, got[name], truth[name], e.sigma)
    # the predicted 1-sigma tolerances (measured): k 0.5 %, alpha 0.75 %, speed 0.8 %
    assert sens.entry("k_H").sigma / 20.0 == pytest.approx(0.0055, rel=0.3)
    assert sens.entry("alpha_H").sigma / 0.2 == pytest.approx(0.0075, rel=0.3)
    # the start was 5 % off: the fit moved every parameter to within 1 % of the truth
    for name in ("k_H", "k_F", "alpha_H", "alpha_F"):
        assert abs(got[name] / truth[name] - 1) < 0.01


# --- bad requests -----------------------------------------------------------------------
def test_bad_requests(human):
    with pytest.raises(ParameterError, match="unknown gait"):
        fit_gait("biped_slip", human, "gallop")
    with pytest.raises(ParameterError, match="free parameter 'k_H'"):
        fit_gait("biped_slip", human, "walk", FitOptions(free_params=["k_H"]))
    with pytest.raises(ParameterError, match="method"):
        FitOptions(method="newton")
    with pytest.raises(ParameterError, match="nothing to fit"):
        fit_gait("biped_slip", human, "walk", FitOptions(free_states=[], free_params=[]))
    if importlib.util.find_spec("cyipopt") is None:
        with pytest.raises(ParameterError, match="cyipopt"):
            fit_gait("biped_slip", human, "walk", FitOptions(method="ipopt"))


def test_dimensional_rules(human):
    from gaitatlas.fitting.fit import resolve_leg_length

    assert resolve_leg_length(None, None, human) == (0.9, "typical human leg length (0.9 m)")
    assert resolve_leg_length(1.0, None, human)[0] == 1.0
    other = human.replace(source="<horse>")
    l0, src = resolve_leg_length(None, 660.0, other)
    assert l0 == pytest.approx(0.135 * 660 ** 0.37) and "horse" in src
    assert math.isclose(l0, 1.49, abs_tol=0.01)
    assert resolve_leg_length(None, None, other)[0] is None


def test_docs_python_examples_run(capsys):
    import re

    text = (ROOT / "docs" / "fitting.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    ns: dict = {}
    for code in blocks:
        if code.lstrip().startswith("fit_gait(model"):   # the signature, not an example
            continue
        exec(compile(code, "fitting.md", "exec"), ns)
    out = capsys.readouterr().out
    assert "True 0.9851" in out and "stride 1.201 s, speed 0.883 m/s" in out
    # the printed sensitivity lines of the page are the ones the code prints
    for line in ("k_leg    17.82668  cost +5.22e-06 / +5.29e-06  sigma 3.7e-02",
                 "alpha0    0.39467  cost +2.37e-05 / +2.29e-05  sigma 3.9e-04"):
        assert line in out and line in text
