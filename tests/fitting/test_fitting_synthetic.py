"""Synthetic half-sine GRF with a known answer: segmentation, averaging, normalisation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitatlas.fitting import (
    AveragingOptions,
    GrfRecording,
    average_strides,
    detect_contacts,
    mirror_half_stride,
    normalise_body_weight,
    segment_strides,
    stride_average,
)

from fitting_synthetic_grf import detected_duty, half_sine_grf, synthetic_recording


def _rec(**kw):
    t, f, legs = synthetic_recording(**kw)
    return GrfRecording.from_arrays(t, f, legs)


def test_clean_half_sine_exact_stride_and_duty():
    rec = _rec(period=0.8, duty=0.55, n_strides=12)
    s = segment_strides(rec)
    # t0 = 0.37 s lies in the first stance (0.37 < 0.44): that stride is incomplete
    assert s.touchdowns[0] == pytest.approx(0.8, abs=0.8 * 0.55 * 0.02)
    # touch-downs at 0.8, 1.6, ..., 9.6 s (record ends at 9.97 s): 12 -> 11 complete strides
    assert s.touchdowns.size == 12 and s.n_strides == 11
    np.testing.assert_allclose(s.durations, 0.8, atol=1e-6)
    np.testing.assert_allclose(s.duty_factors("r"), detected_duty(0.55, 0.05), atol=1e-4)


def test_noisy_jittered_two_legs_recover_stride_and_duty():
    rec = _rec(period=1.1, duty=0.65, n_strides=30, noise=8.0, jitter=0.3, legs=(("l", 0.5), ("r", 0.0)))
    avg = stride_average(rec, AveragingOptions(reference_leg="r"))
    assert avg.n_strides in (28, 29)
    assert avg.stride_time_mean == pytest.approx(1.1, rel=1e-3)
    assert avg.stride_time_sd < 5e-3
    want = detected_duty(0.65, 0.05)
    assert avg.duty("r") == pytest.approx(want, abs=0.005)
    assert avg.duty("l") == pytest.approx(want, abs=0.005)
    # body weight: two half sines of amplitude A and duty d -> 2 * A * d * 2/pi
    bw = 2 * 1000.0 * 0.65 * 2 / np.pi
    assert avg.body_weight == pytest.approx(bw, rel=5e-3)
    assert avg.stride_mean() == pytest.approx(1.0, abs=1e-9)
    # mean curve of the reference leg: the half sine, shifted by the threshold crossing
    s0 = 0.65 * np.arcsin(0.05) / np.pi
    expected = half_sine_grf(avg.phase + s0, 1.0, 0.65, 1000.0) / bw
    np.testing.assert_allclose(avg.curve("r"), expected, atol=0.02)
    # the sd reflects the noise (8 N): about 8 / bw in swing
    swing = (avg.phase > 0.7) & (avg.phase < 0.95)
    assert avg.sd[avg.index("r")][swing].mean() == pytest.approx(8.0 / bw, rel=0.3)


def test_mirror_equals_measuring_the_other_leg():
    both = stride_average(_rec(noise=2.0, legs=(("r", 0.0), ("l", 0.5))))
    one = stride_average(_rec(noise=2.0, legs=(("r", 0.0),)),
                         AveragingOptions(mirror_half_stride=True))
    assert one.legs == ("r", "l")
    np.testing.assert_allclose(one.mean, both.mean, atol=0.01)
    assert one.body_weight == pytest.approx(both.body_weight, rel=2e-3)
    np.testing.assert_allclose(one.duty_factor, both.duty_factor, atol=2e-3)


def test_four_legs_mirror_names_and_clash():
    rec = _rec(legs=(("LH", 0.0), ("LF", 0.25)))
    avg = mirror_half_stride(average_strides(rec, segment_strides(rec)))
    assert avg.legs == ("LH", "LF", "RH", "RF")
    with pytest.raises(ValueError, match="clash"):
        mirror_half_stride(avg)
    custom = mirror_half_stride(average_strides(rec, segment_strides(rec)), {"LH": "x", "LF": "y"})
    assert custom.legs[2:] == ("x", "y")


def test_mirror_names_from_the_caller_a_model_or_the_naming_rule():
    from gaitatlas.fitting import contralateral_name
    from gaitatlas.models.base import Model

    class Pairs(Model):
        name, dynamics = "pairs", "pairs.dynamics"
        contralateral = {"LH": "hind_2", "hind_2": "LH"}

    rec = _rec(legs=(("LH", 0.0), ("LF", 0.25)))
    avg = average_strides(rec, segment_strides(rec))
    # the model's declaration for the legs it names, the rule for the others
    assert mirror_half_stride(avg, model=Pairs()).legs[2:] == ("hind_2", "RF")
    assert mirror_half_stride(avg, model="quadruped_aoa").legs[2:] == ("RH", "RF")
    # the caller's names win
    assert mirror_half_stride(avg, {"LH": "x"}, model=Pairs()).legs[2:] == ("x", "RF")
    assert [contralateral_name(n) for n in ("l", "R", "left", "LF", "Rfoot", "hind", "L1")] == [
        "r", "L", "right", "RF", "Rfoot_mirror", "hind_mirror", "L1_mirror"]
    assert contralateral_name("hind", {"hind": "fore"}) == "fore"


def test_outlier_stride_is_rejected_with_reason():
    t, f, legs = synthetic_recording(period=1.0, duty=0.6, n_strides=15)
    # a 0.5 s pause (no contact) inserted at t = 7.9 s, in swing: that stride lasts 1.5 s
    late = t > 7.9
    t2 = np.concatenate([t[~late], t[late] + 0.5])
    s = segment_strides(GrfRecording.from_arrays(t2, f, legs))
    assert len(s.rejected) == 1
    r = s.rejected[0]
    assert r.end - r.start == pytest.approx(1.5, abs=1e-3) and "50%" in r.reason
    np.testing.assert_allclose(s.durations, 1.0, atol=1e-6)
    keep_all = segment_strides(GrfRecording.from_arrays(t2, f, legs), max_deviation=None)
    assert keep_all.n_strides == s.n_strides + 1


def test_threshold_in_newtons_and_per_leg():
    rec = _rec(duty=0.6)
    s = segment_strides(rec, threshold=200.0)
    np.testing.assert_allclose(s.duty_factors("r"), detected_duty(0.6, 0.2), atol=1e-4)
    s = segment_strides(rec, threshold={"r": 500.0})
    np.testing.assert_allclose(s.duty_factors("r"), detected_duty(0.6, 0.5), atol=1e-4)
    with pytest.raises(ValueError, match="positive"):
        segment_strides(rec, threshold=0.0)


def test_debouncing_spikes_and_chatter():
    t = np.arange(0, 10, 0.001)
    f = half_sine_grf(t, 1.0, 0.6, 1000.0)
    f[(t > 0.8) & (t < 0.803)] = 300.0  # 3 ms spike in swing
    i = np.searchsorted(t, 2.0)
    f[i + 20 : i + 23] = 0.0  # 3 ms dropout 20 ms after a touch-down (chatter)
    iv, real = detect_contacts(t, f, 50.0, min_phase=0.02)
    assert iv.shape == (10, 2) and real.all()
    np.testing.assert_allclose(np.diff(iv[:, 0]), 1.0, atol=1e-3)
    iv_raw, _ = detect_contacts(t, f, 50.0, min_phase=0.0)
    assert iv_raw.shape[0] == 12  # the spike and the split stance count without debouncing


def test_contact_at_start_is_not_a_touchdown():
    t = np.arange(0.0, 3.0, 0.001)
    f = half_sine_grf(t, 1.0, 0.6, 1000.0, offset=-0.2)  # in stance at t = 0
    iv, real = detect_contacts(t, f, 50.0)
    assert not real[0] and iv[0, 0] == 0.0 and real[1:].all()


def test_normalise_by_weight_and_refusals():
    rec = _rec(legs=(("r", 0.0), ("l", 0.5)))
    avg = average_strides(rec, segment_strides(rec))
    w = normalise_body_weight(avg, weight=500.0)
    np.testing.assert_allclose(w.mean * 500.0, avg.mean)
    assert w.body_weight_source == "weight"
    with pytest.raises(ValueError, match="not both"):
        normalise_body_weight(avg, mass=50.0, weight=500.0)
    with pytest.raises(ValueError, match="already"):
        normalise_body_weight(w, mass=50.0)
    assert normalise_body_weight(w) is w
    with pytest.raises(ValueError):
        normalise_body_weight(avg, mass=-1.0)


def test_bw_recording_is_not_rescaled():
    t, f, legs = synthetic_recording(amplitude=1.2, legs=(("r", 0.0), ("l", 0.5)))
    avg = stride_average(GrfRecording.from_arrays(t, f, legs, units="bw"))
    assert avg.units == "bw" and avg.body_weight is None
    assert avg.curve("r").max() == pytest.approx(1.2, abs=0.01)


def test_n_points_grid():
    rec = _rec()
    avg = stride_average(rec, AveragingOptions(n_points=51, mirror_half_stride=True))
    assert avg.mean.shape == (2, 51) and avg.per_stride.shape == (avg.n_strides, 2, 51)
    np.testing.assert_allclose(avg.phase, np.linspace(0, 1, 51))
    with pytest.raises(ValueError, match="n_points"):
        AveragingOptions(n_points=2)


@settings(max_examples=25, deadline=None)
@given(
    period=st.floats(0.3, 2.0),
    duty=st.floats(0.3, 0.8),
    noise=st.floats(0.0, 8.0),
    seed=st.integers(0, 2**16),
)
def test_property_recovers_period_and_duty(period, duty, noise, seed):
    rec = _rec(period=period, duty=duty, n_strides=12, rate=500.0, noise=noise, jitter=0.2, seed=seed)
    s = segment_strides(rec)
    assert s.n_strides >= 10 and s.rejected == ()
    assert s.durations.mean() == pytest.approx(period, rel=2e-3)
    assert s.duty_factors("r").mean() == pytest.approx(detected_duty(duty, 0.05), abs=0.01)


def test_average_fields_are_consistent():
    t, f, legs = synthetic_recording(n_strides=10, noise=5.0, jitter=0.3, legs=(("r", 0.0), ("l", 0.5)))
    # stride-to-stride variation: stretch time by a slow ramp (strides 1.00 ... 1.05 s)
    t = t[0] + np.cumsum(np.r_[0.0, np.diff(t)] * np.linspace(1.0, 1.05, t.size))
    avg = stride_average(GrfRecording.from_arrays(t, f, legs), AveragingOptions(normalise=False))
    assert avg.n_strides == avg.stride_times.size == avg.per_stride.shape[0]
    assert avg.stride_time_mean == pytest.approx(avg.stride_times.mean())
    assert avg.stride_time_sd == pytest.approx(np.std(avg.stride_times, ddof=1)) and avg.stride_time_sd > 1e-3
    np.testing.assert_allclose(avg.mean, avg.per_stride.mean(axis=0))
    np.testing.assert_allclose(avg.sd, avg.per_stride.std(axis=0, ddof=1))
    np.testing.assert_allclose(avg.total_sd, avg.per_stride.sum(axis=1).std(axis=0, ddof=1))
    # phase 0 and 1 are touch-downs of the reference leg: the force there is its threshold
    s = segment_strides(GrfRecording.from_arrays(t, f, legs))
    np.testing.assert_allclose(avg.per_stride[:, 0, [0, -1]], s.thresholds["r"], atol=1e-9)
