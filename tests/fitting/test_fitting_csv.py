"""CSV format: headers, delimiters, columns, leg names, units."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.fitting import GrfRecording, load_grf_csv

from fitting_synthetic_grf import synthetic_recording


@pytest.fixture
def signals():
    return synthetic_recording(period=1.0, n_strides=4, rate=200.0, legs=(("LH", 0.0), ("RF", 0.5)))


def _write(path, t, f, header=None, delimiter=",", order=("t", 0, 1)):
    cols = {"t": t, 0: f[0], 1: f[1]}
    with open(path, "w") as fh:
        if header:
            fh.write(delimiter.join(header) + "\n")
        fh.write("# a comment line\n\n")
        for row in zip(*(cols[c] for c in order)):
            fh.write(delimiter.join(f"{v:.6f}" for v in row) + "\n")
    return path


@pytest.mark.parametrize("delimiter", [",", ";", "\t", " "])
def test_header_names_become_legs(tmp_path, signals, delimiter):
    t, f, _ = signals
    p = _write(tmp_path / "h.csv", t, f, header=["time_s", "LH", "RF"], delimiter=delimiter)
    rec = load_grf_csv(p)
    assert rec.legs == ("LH", "RF") and rec.units == "N" and rec.source == str(p)
    np.testing.assert_allclose(rec.time, t, atol=1e-6)
    np.testing.assert_allclose(rec.force("RF"), f[1], atol=1e-6)


def test_quoted_header_and_bom(tmp_path, signals):
    t, f, _ = signals
    p = _write(tmp_path / "q.csv", t, f, header=['"time"', '"a"', '"b"'])
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    assert load_grf_csv(p).legs == ("a", "b")


def test_no_header_default_and_given_names(tmp_path, signals):
    t, f, _ = signals
    p = _write(tmp_path / "n.csv", t, f)
    assert load_grf_csv(p).legs == ("leg1", "leg2")
    assert load_grf_csv(p, legs=["LH", "RF"]).legs == ("LH", "RF")


def test_time_column_by_index_and_name(tmp_path, signals):
    t, f, _ = signals
    p = _write(tmp_path / "c.csv", t, f, header=["LH", "RF", "time"], order=(0, 1, "t"))
    for tc in (2, -1, "time"):
        rec = load_grf_csv(p, time_column=tc)
        assert rec.legs == ("LH", "RF")
        np.testing.assert_allclose(rec.time, t, atol=1e-6)
    with pytest.raises(ValueError, match="no column named"):
        load_grf_csv(p, time_column="t")
    with pytest.raises(ValueError, match="out of range"):
        load_grf_csv(p, time_column=3)


def test_forced_header_decision(tmp_path, signals):
    t, f, _ = signals
    p = _write(tmp_path / "f.csv", t, f)
    rec = load_grf_csv(p, has_header=True)  # first data row used as names
    assert rec.n_samples == t.size - 1


def test_units_bw_and_bad_units(tmp_path, signals):
    t, f, _ = signals
    p = _write(tmp_path / "u.csv", t, f / 1000.0)
    assert load_grf_csv(p, units="BW").units == "bw"
    with pytest.raises(ValueError, match="units must be"):
        load_grf_csv(p, units="kg")


def test_recording_is_read_only(tmp_path, signals):
    t, f, legs = signals
    rec = GrfRecording.from_arrays(t, f, legs)
    with pytest.raises(ValueError):
        rec.forces[0, 0] = 1.0
    with pytest.raises(ValueError, match="no leg 'x'"):
        rec.force("x")
    np.testing.assert_allclose(rec.total, f.sum(axis=0))
