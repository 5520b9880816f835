"""The shipped human walking recording: real measured numbers."""

from __future__ import annotations

import hashlib
from importlib import resources

import numpy as np
import pytest
from scipy.signal import find_peaks

from gaitatlas.fitting import AveragingOptions, load_builtin, segment_strides, stride_average
from gaitatlas.fitting.datasets import available, builtin_path

SHA256 = "3bbd4796f4f2bb794b79479f6e8cff25ab2b5e04329efba23f34e315e25920ea"


@pytest.fixture(scope="module")
def rec():
    return load_builtin("human-walking")


@pytest.fixture(scope="module")
def avg(rec):
    return stride_average(rec, AveragingOptions(mirror_half_stride=True))


def _touchdowns_by_hand(t, f, thr):
    """Independent re-implementation: upward crossings, linearly interpolated."""
    i = np.flatnonzero((f[:-1] < thr) & (f[1:] >= thr))
    return t[i] + (thr - f[i]) / (f[i + 1] - f[i]) * (t[i + 1] - t[i])


def test_shipped_file_is_the_original_with_its_notice():
    data = builtin_path("human-walking").read_bytes()
    assert hashlib.sha256(data).hexdigest() == SHA256
    folder = resources.files("gaitatlas").joinpath("data")
    notice = folder.joinpath("NOTICE").read_text()
    assert "GaitAnalysisToolKit Authors" in notice and "Apache License, Version 2.0" in notice
    assert "Apache License" in folder.joinpath("LICENSE-Apache-2.0.txt").read_text()
    assert "human_walking_vgrf_one_foot.csv" in folder.joinpath("README.md").read_text()
    assert "human-walking" in available()


def test_unknown_builtin_names_the_choices():
    with pytest.raises(ValueError, match="human-walking"):
        load_builtin("horse-gallop")


def test_recording_as_described(rec):
    assert rec.legs == ("r",) and rec.units == "N"
    assert rec.n_samples == 5559
    assert rec.time[0] == pytest.approx(534.133513)
    assert rec.duration == pytest.approx(55.58, abs=0.01)
    assert rec.sample_rate == pytest.approx(100.0, rel=0.01)
    assert rec.peak("r") == pytest.approx(1039.51, abs=0.01)


def test_strides_45_of_1_20_s(rec):
    s = segment_strides(rec)
    assert s.thresholds["r"] == pytest.approx(0.05 * 1039.510986)
    assert s.n_strides == 45 and s.rejected == ()
    td = _touchdowns_by_hand(rec.time, rec.force("r"), s.thresholds["r"])
    np.testing.assert_allclose(s.touchdowns, td, atol=1e-9)
    assert s.durations.mean() == pytest.approx(np.diff(td).mean(), abs=1e-9)
    # incomplete strides discarded: nothing before the first / after the last touch-down
    assert s.start[0] > rec.time[0] + 0.4 and s.end[-1] < rec.time[-1]


def test_stride_time_and_duty_factor(avg):
    assert avg.n_strides == 45
    assert avg.stride_time_mean == pytest.approx(1.2007, abs=0.001)
    assert 0.01 < avg.stride_time_sd < 0.03
    assert avg.duty("r") == pytest.approx(0.624, abs=0.003)
    assert avg.duty("l") == avg.duty("r")
    assert avg.duty_factor_sd[0] < 0.01


def test_mean_curve_is_double_humped(avg):
    c = avg.curve("r")
    peaks, _ = find_peaks(c, prominence=0.05)
    assert len(peaks) == 2, peaks
    p1, p2 = peaks
    valley = p1 + int(np.argmin(c[p1 : p2 + 1]))
    assert 0.15 < avg.phase[p1] < 0.25 and 0.45 < avg.phase[p2] < 0.55
    assert 0.28 < avg.phase[valley] < 0.40
    assert min(c[p1], c[p2]) - c[valley] > 0.15  # body weights
    assert 1.0 < c[p1] < 1.1 and 1.0 < c[p2] < 1.1
    # swing: about zero from lift-off (0.62) to the next touch-down
    assert np.abs(c[(avg.phase > 0.66) & (avg.phase < 0.98)]).max() < 0.01


def test_mirrored_total_has_mean_one(rec, avg):
    assert avg.legs == ("r", "l") and avg.mirrored == ("l",)
    assert avg.units == "bw" and avg.body_weight_source == "stride mean of total force"
    assert np.trapezoid(avg.total, avg.phase) == pytest.approx(1.0, abs=1e-6)
    # the other foot is the same force half a stride later
    np.testing.assert_allclose(avg.curve("l")[50:], avg.curve("r")[:51], atol=1e-12)
    # double support: total force between the feet's humps stays near body weight
    assert 0.8 < avg.total.min() and avg.total.max() < 1.3
    # body weight = 2 x the raw time-average of the one foot over the complete strides
    s = segment_strides(rec)
    t, f = rec.time, rec.force("r")
    inside = (t >= s.start[0]) & (t <= s.end[-1])
    raw_mean = np.trapezoid(f[inside], t[inside]) / (t[inside][-1] - t[inside][0])
    assert avg.body_weight == pytest.approx(2 * raw_mean, rel=2e-3)
    assert avg.body_weight == pytest.approx(959.5, abs=0.5)


def test_one_foot_without_mirror_refuses_to_guess_body_weight(rec):
    with pytest.raises(ValueError, match="mirror_half_stride"):
        stride_average(rec)
    raw = stride_average(rec, AveragingOptions(normalise=False))
    assert raw.units == "N" and raw.body_weight is None
    assert raw.stride_mean() == pytest.approx(959.5 / 2, abs=0.5)
    given = stride_average(rec, mass=70.0)
    assert given.body_weight == pytest.approx(70 * 9.81)
    assert given.body_weight_source == "mass"
    np.testing.assert_allclose(given.mean * 686.7, raw.mean, rtol=1e-12)
