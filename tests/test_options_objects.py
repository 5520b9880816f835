"""The option objects of the fits, the nearest-gait search and the stride averaging:
frozen, validated on construction with messages that name the option and its range,
and taken by the functions in place of their former keyword arguments."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitatlas.fitting import AveragingOptions, GrfRecording, stride_average
from gaitatlas.fitting.fit import FitOptions
from gaitatlas.gaits.nearest import NearestOptions
from gaitatlas.hybrid.model import ParameterError


@pytest.mark.parametrize("cls, kw, message", [
    (NearestOptions, {"box": -1}, "box must be a positive number, got -1"),
    (NearestOptions, {"box": {"k_leg": 0.0}}, "box for k_leg must be a positive number"),
    (NearestOptions, {"state_scale": 0.0}, "state_scale must be positive"),
    (NearestOptions, {"redundancy": "qr"}, "redundancy='qr' must be 'energy', 'svd' or 'none'"),
    (NearestOptions, {"tol": 0.0}, "tol must be > 0"),
    (NearestOptions, {"max_iter": 0}, "max_iter must be an integer >= 1"),
    (NearestOptions, {"fd_step": 0.5}, r"fd_step must be in \(1e-12, 0.1\)"),
    (NearestOptions, {"free_params": "k_leg"}, "free_params must be a sequence of names"),
    (FitOptions, {"method": "newton"}, "method 'newton' must be one of SLSQP, trust-constr"),
    (FitOptions, {"align": "peak"}, "align='peak' must be 'threshold' or 'touchdown'"),
    (FitOptions, {"n_samples": 50}, "n_samples=50 must be an integer >= 100"),
    (FitOptions, {"maxiter": 0}, "maxiter=0 must be an integer >= 1"),
    (FitOptions, {"leg_length": -0.9}, "leg length -0.9 must be a positive number"),
    (FitOptions, {"mass": 0.0}, "mass 0.0 must be a positive number"),
    (FitOptions, {"starts": -2}, "starts=-2 must be an integer >= 0"),
    (FitOptions, {"bounds": {"k_leg": (30.0, 10.0)}}, "bounds for k_leg: lower 30 must be below"),
    (FitOptions, {"redundancy": "all"}, "redundancy='all' must be"),
    (FitOptions, {"phase_offset": "yes"}, "phase_offset='yes' must be True or False"),
    (AveragingOptions, {"n_points": 2}, "n_points must be an integer >= 3, got 2"),
    (AveragingOptions, {"threshold_fraction": 1.0}, r"threshold_fraction must be in \(0, 1\)"),
    (AveragingOptions, {"max_deviation": 0.0}, "max_deviation must be positive or None"),
    (AveragingOptions, {"min_phase": -0.01}, "min_phase must be >= 0"),
    (AveragingOptions, {"threshold": {"r": -5.0}}, "contact threshold must be positive, got -5.0 "
                                                   "for leg 'r'"),
])
def test_bad_values_are_refused_when_the_options_are_built(cls, kw, message):
    with pytest.raises(ParameterError, match=message):
        cls(**kw)


def test_options_are_frozen_and_copy_their_mappings():
    box = {"k_leg": 0.01}
    o = NearestOptions(free_params=["k_leg"], box=box)
    box["k_leg"] = -1.0                         # the caller's dict changes later: no effect
    assert o.box["k_leg"] == 0.01 and o.free_params == ("k_leg",)
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.tol = 1.0
    with pytest.raises(TypeError):
        o.box["k_leg"] = 2.0
    f = FitOptions(params={"k_leg": 20.0}, starts=[{"k_leg": 21.0}])
    assert f.starts[0]["k_leg"] == 21.0 and isinstance(f.starts, tuple)
    assert dataclasses.replace(f, seed=3).seed == 3 and f.seed == 0


def test_stride_average_takes_its_options_and_the_subject_separately():
    # two legs, 10 strides of 1 s, half-sine forces of 500 N, duty factor 0.6
    t = np.arange(0.0, 10.0, 0.002)
    tau = np.stack([(t - off) % 1.0 for off in (0.0, 0.5)])
    f = np.where(tau < 0.6, 500.0 * np.sin(np.pi * tau / 0.6), 0.0)
    rec = GrfRecording.from_arrays(t, f, ("r", "l"))
    avg = stride_average(rec, AveragingOptions(reference_leg="r", n_points=51), mass=60.0)
    assert avg.mean.shape == (2, 51) and avg.body_weight == pytest.approx(60.0 * 9.81)
    raw = stride_average(rec, AveragingOptions(normalise=False))
    assert raw.units == "N" and raw.mean.shape == (2, 101)
    with pytest.raises(ValueError, match="normalise=False"):
        stride_average(rec, AveragingOptions(normalise=False), mass=60.0)
