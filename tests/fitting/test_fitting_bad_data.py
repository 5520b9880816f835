"""Every kind of bad data gives one GrfDataError naming the file and the problem."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from gaitatlas.fitting import (
    AveragingOptions,
    GrfDataError,
    GrfRecording,
    load_grf_csv,
    segment_strides,
    stride_average,
)

from fitting_synthetic_grf import synthetic_recording

MIRROR = AveragingOptions(mirror_half_stride=True)


def _good_rows(n_strides=5, period=1.0, rate=100.0):
    t, f, _ = synthetic_recording(period=period, n_strides=n_strides, rate=rate)
    return [f"{a:.5f},{b:.4f}" for a, b in zip(t, f[0])]


def _write(tmp_path, text, name="rec.csv"):
    p = tmp_path / name
    p.write_text(text) if isinstance(text, str) else p.write_bytes(text)
    return p


def _error(path, **kw):
    with pytest.raises(GrfDataError) as info:
        stride_average(load_grf_csv(path, **kw), MIRROR)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(str(path) + ": ")
    assert isinstance(info.value, ValueError)
    return msg


def test_good_file_loads(tmp_path):
    avg = stride_average(load_grf_csv(_write(tmp_path, "\n".join(_good_rows()))), MIRROR)
    assert avg.n_strides == 4


@pytest.mark.parametrize(
    "text, words",
    [
        ("", ["empty file"]),
        ("\n\n# only a comment\n   \n", ["empty file"]),
        ("time,force\n", ["no data rows", "header only"]),
        ("0.0\n0.01\n0.02\n", ["only one column"]),
        ("0.0,1\n0.01,abc\n", ["non-numeric", "'abc'", "line 2", "column 2"]),
        ("0.0,1\n0.01,nan\n", ["NaN", "line 2", "column 2"]),
        ("0.0,1\n0.01,inf\n", ["NaN/inf", "line 2"]),
        ("0.0,1\n0.01,\n", ["empty (missing) value", "line 2", "column 2"]),
        ("0.0,1\n0.01,2,3\n", ["line 2 has 3 columns, expected 2"]),
        ("0.0,1\n0.01,2\n0.01,3\n", ["not strictly increasing", "line 3"]),
        ("0.0,1\n0.02,2\n0.01,3\n", ["not strictly increasing", "line 3", "t = 0.01"]),
        ("0.0,100\n0.01,-20\n", ["negative force -20", "line 2", "-5% of the peak 100"]),
        ("0.0,0\n0.01,-1\n", ["no positive force"]),
    ],
)
def test_bad_csv(tmp_path, text, words):
    msg = _error(_write(tmp_path, text))
    for w in words:
        assert w in msg, (w, msg)


def test_not_text(tmp_path):
    assert "not a UTF-8 text file" in _error(_write(tmp_path, b"\xff\xfe\x00\x81garbage"))


def test_small_negative_noise_is_accepted(tmp_path):
    rows = _good_rows()
    rows[3] = rows[3].split(",")[0] + ",-49.0"  # -4.9 % of the 1000 N peak
    avg = stride_average(load_grf_csv(_write(tmp_path, "\n".join(rows))), MIRROR)
    assert avg.n_strides == 4
    rows[3] = rows[3].split(",")[0] + ",-51.0"  # -5.1 %
    assert "negative force -51" in _error(_write(tmp_path, "\n".join(rows)))


def test_no_complete_stride(tmp_path):
    rows = _good_rows(n_strides=1)  # from t = 0.37 s for 1 s: one touch-down only
    msg = _error(_write(tmp_path, "\n".join(rows)))
    assert "no complete stride" in msg and "1 touch-down" in msg and "'leg1'" in msg


def test_threshold_above_peak_finds_no_stride(tmp_path):
    p = _write(tmp_path, "\n".join(_good_rows()))
    with pytest.raises(GrfDataError, match="no complete stride.*0 touch-down"):
        segment_strides(load_grf_csv(p), threshold=2000.0)


def test_all_strides_rejected():
    t = np.arange(0.0, 4.0, 0.001)
    f = np.zeros_like(t)
    for a, b in [(0.5, 0.9), (1.5, 1.9), (3.5, 3.9)]:  # strides of 1.0 s and 2.0 s
        m = (t > a) & (t < b)
        f[m] = 1000 * np.sin(np.pi * (t[m] - a) / (b - a))
    with pytest.raises(GrfDataError, match="no usable stride: all 2 complete strides"):
        segment_strides(GrfRecording.from_arrays(t, f, source="two.csv"))


def test_wrong_number_of_leg_names(tmp_path):
    p = _write(tmp_path, "\n".join(_good_rows()))
    with pytest.raises(GrfDataError, match="1 force columns but 2 leg names"):
        load_grf_csv(p, legs=["l", "r"])


def test_arrays_are_validated_too():
    t = np.linspace(0, 1, 11)
    f = np.ones(11)
    f[4] = np.nan
    with pytest.raises(GrfDataError, match=r"^<array>: force of leg 'leg1' is nan"):
        GrfRecording.from_arrays(t, f)
    with pytest.raises(GrfDataError, match="not strictly increasing"):
        GrfRecording.from_arrays(t[::-1], np.ones(11))
    with pytest.raises(GrfDataError, match="no data rows"):
        GrfRecording.from_arrays([], np.zeros((1, 0)))
    with pytest.raises(GrfDataError, match="duplicate leg names"):
        GrfRecording.from_arrays(t, np.ones((2, 11)), legs=["r", "r"])


def test_error_pickles():
    e = GrfDataError("a.csv", "bad\nthing")
    assert str(e) == "a.csv: bad thing"
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e) and e2.source == "a.csv"
