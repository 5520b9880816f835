"""Parameter recovery with the head and neck (docs/fitting.md, "Parameter recovery
with a head"): the headed horse trot of docs/models.md Q7 (``quadruped_headed``,
named gait ``horse-trot``) writes its four per-limb vertical forces for 30 strides
of a 500 kg horse with Gaussian noise of 1 % of each limb's peak force; the
recording goes through the data layer like a measurement, and the trot is fitted
from a start 5 % off (k_H −5 %, k_F +5 %, α_H −5 %, α_F +5 %), all eight section
states (with the neck's θ, θ̇), the four parameters and the phase offset free.
The recovered values must lie within three of the standard deviations the
sensitivity study predicts for that noise."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.fitting import AveragingOptions, GrfRecording, stride_average
from gaitatlas.fitting.cost import model_legs, model_stride
from gaitatlas.fitting.fit import FIT_STARTS, FitOptions, fit_gait
from gaitatlas.fitting.sensitivity import sensitivity
from gaitatlas.gaits.nearest import NearestOptions, find_nearest
from gaitatlas.units import G, Scale

pytestmark = pytest.mark.xdist_group("quadruped_headed")
MODEL, GAIT = "quadruped_headed", "horse-trot"
FREE = ("k_H", "k_F", "alpha_H", "alpha_F")
PERTURBATION = {"k_H": -0.05, "k_F": +0.05, "alpha_LH": -0.05, "alpha_RH": -0.05,
                "alpha_LF": +0.05, "alpha_RF": +0.05}


def synthetic_recording(gait, mass=500.0, n_strides=30, rate=500.0, noise=0.01, seed=2):
    """Per-limb vertical forces [N] of ``gait`` with noise of ``noise`` × each
    limb's peak force (the hind limbs carry less than the fore limbs)."""
    scale = Scale.horse(mass)
    t, g, T, _ = model_stride(gait.pmap, gait.z)
    keep = np.concatenate([np.diff(t) > 0, [True]])
    ts = np.arange(0.0, n_strides * T * scale.time, 1.0 / rate)
    tm = (ts / scale.time) % T
    f = np.stack([np.interp(tm, t[keep], g[keep, i]) for i in range(g.shape[1])]) * mass * G
    rng = np.random.default_rng(seed)
    f = f + rng.normal(0.0, 1.0, f.shape) * (noise * f.max(axis=1, keepdims=True))
    return GrfRecording.from_arrays(ts, f, model_legs(gait.pmap), units="N",
                                    source="<synthetic headed trot>")


def test_headed_trot_recovery_within_the_predicted_tolerance():
    st = FIT_STARTS[MODEL][GAIT]
    gait, _ = find_nearest(MODEL, st.pattern, st.state, st.params, NearestOptions())
    assert gait.solution.converged
    assert gait.pmap.keys == ("xd", "y", "yd", "phi", "phid", "theta", "thetad", "timer_LH")
    data = stride_average(synthetic_recording(gait), AveragingOptions(reference_leg="LH"),
                          mass=500.0)
    assert data.n_strides == 29 and data.legs == ("LH", "RH", "LF", "RF")
    start = {k: v * (1 + PERTURBATION.get(k, 0.0)) for k, v in st.params.items()}
    fit = fit_gait(MODEL, data, GAIT, FitOptions(params=start, free_params=FREE, mass=500.0,
                                                phase_offset=True))
    assert fit.converged and fit.r2_mean > 0.9999
    assert fit.periodicity_residual <= 1e-8
    assert set(fit.free_states) == set(gait.pmap.keys)
    # the head's parameters were not fitted: they stay the printed ones
    for k in ("m_head", "l_head", "j_head", "k_head", "theta_rest"):
        assert fit.params[k] == st.params[k]
    names = ["xd", "theta", "k_H", "k_F", "alpha_H", "alpha_F"]
    sens = sensitivity(fit, names=names)
    truth = {"xd": gait.state["xd"], "theta": gait.state["theta"],
             "k_H": gait.params["k_H"], "k_F": gait.params["k_F"],
             "alpha_H": gait.params["alpha_LH"], "alpha_F": gait.params["alpha_LF"]}
    got = {"xd": fit.state["xd"], "theta": fit.state["theta"],
           "k_H": fit.params["k_H"], "k_F": fit.params["k_F"],
           "alpha_H": fit.params["alpha_LH"], "alpha_F": fit.params["alpha_LF"]}
    for name in names:
        e = sens.entry(name)
        assert np.isfinite(e.sigma) and e.sigma > 0
        assert abs(got[name] - truth[name]) <= 3 * e.sigma, (name, got[name], truth[name],
                                                             e.sigma)
    # the start was 5 % off: every parameter is now within 1.5 % of the truth
    for name in FREE:
        assert abs(got[name] / truth[name] - 1) < 0.015, name


def test_fit_command_takes_the_headed_model(tmp_path):
    """``gaitatlas fit quadruped_headed`` on a four-leg CSV recording (the synthetic
    headed trot, forces in N): converged, R² per leg, the neck in the state."""
    import json

    from typer.testing import CliRunner

    from gaitatlas.cli import app

    st = FIT_STARTS[MODEL][GAIT]
    gait, _ = find_nearest(MODEL, st.pattern, st.state, st.params, NearestOptions())
    rec = synthetic_recording(gait, n_strides=12)
    csv = tmp_path / "trot.csv"
    rows = ["time," + ",".join(rec.legs)]
    rows += [f"{rec.time[i]:.4f}," + ",".join(f"{v:.2f}" for v in rec.forces[:, i])
             for i in range(rec.time.size)]
    csv.write_text("\n".join(rows) + "\n")
    res = CliRunner().invoke(app, ["fit", MODEL, "--data", str(csv), "--gait", GAIT,
                                   "--mass", "500", "--reference-leg", "LH",
                                   "--no-sensitivity", "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    out = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert out["converged"] and out["model"] == MODEL
    assert set(out["r2"]) == {"LH", "RH", "LF", "RF"} and out["r2_mean"] > 0.999
    assert {"theta", "thetad"} <= set(out["state"])
