"""``gaitatlas fit``: the shipped human data end to end, bad data, bad options."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import assert_bad_result, load_script, snapshot
from typer.testing import CliRunner

from gaitatlas.cli import app

runner = CliRunner()


def _invoke(*args):
    return runner.invoke(app, ["fit", *map(str, args)])


def test_fit_human_walking_writes_json_and_figures(tmp_path):
    out = tmp_path / "human"
    r = _invoke("biped_slip", "--data", "human-walking", "--gait", "walk", "--out", out)
    assert r.exit_code == 0, r.output
    d = json.loads((out / "fit.json").read_text())
    for key in ("model", "gait", "converged", "cost", "r2", "r2_mean", "state", "params",
                "stride_time_s", "speed_m_s"):
        assert key in d
    assert d["model"] == "biped_slip" and d["gait"] == "walk" and d["converged"] is True
    assert set(d["r2"]) == {"l", "r"}
    assert d["r2_mean"] == pytest.approx(0.9851, abs=5e-4)
    assert d["stride_time_s"] == pytest.approx(1.2007, abs=1e-3)
    assert d["speed_m_s"] == pytest.approx(0.883, abs=0.005)
    assert set(d["state"]) == {"xd", "y", "yd"} and d["params"]["k_leg"] > 0
    assert [e["name"] for e in d["sensitivity"]["entries"]] == ["xd", "y", "yd", "k_leg",
                                                                "alpha0"]
    for name in ("fit.png", "sensitivity.png"):
        png = (out / name).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    # written atomically: nothing but the three files is left behind
    assert sorted(p.name for p in out.iterdir()) == ["fit.json", "fit.png", "sensitivity.png"]
    assert "R² l 0.985" in r.output and "wrote" in r.output


def test_fit_csv_file_with_free_values_and_no_sensitivity(tmp_path):
    # the shipped recording, written as a headerless one-column CSV: it becomes leg r
    from gaitatlas.fitting import load_builtin

    rec = load_builtin("human-walking")
    f = tmp_path / "walk.csv"
    np.savetxt(f, np.column_stack([rec.time, rec.force("r")]), delimiter=",", fmt="%.6f")
    out = tmp_path / "o"
    r = _invoke("biped_slip", "--data", f, "--gait", "walk", "--free", "states,alpha0",
                "--leg-length", "0.95", "--no-sensitivity", "--out", out)
    assert r.exit_code == 0, r.output
    d = json.loads((out / "fit.json").read_text())
    assert d["free_states"] == ["xd", "y", "yd"] and d["free_params"] == ["alpha0"]
    assert d["params"]["k_leg"] == 20.0                    # held at the named gait's value
    assert d["leg_length_m"] == 0.95 and d["leg_length_source"] == "given"
    assert d["r2_mean"] > 0.98
    assert not (out / "sensitivity.png").exists()


BAD = {
    "empty": ("", "empty file"),
    "one-column": ("0.0\n0.01\n0.02\n", "only one column"),
    "nan": ("0.0,1.0\n0.01,nan\n0.02,3.0\n", "NaN"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_data_is_one_line_and_exit_2(tmp_path, case):
    text, words = BAD[case]
    f = tmp_path / f"{case}.csv"
    f.write_text(text)
    before = snapshot(tmp_path)
    r = _invoke("biped_slip", "--data", f, "--gait", "walk", "--out", tmp_path / "o")
    line = assert_bad_result(r, words, before=before, root=tmp_path)
    assert str(f) in line


def _walk_like(tmp_path, name, force):
    t = np.arange(0.0, 10.0, 0.01)
    f = tmp_path / name
    np.savetxt(f, np.column_stack([t, force(t)]), delimiter=",", fmt="%.5f")
    return f


def test_no_stride_and_negative_forces(tmp_path):
    one = _walk_like(tmp_path, "one.csv", lambda t: np.where((t > 2) & (t < 2.7), 800.0, 0.0))
    r = _invoke("biped_slip", "--data", one, "--gait", "walk", "--out", tmp_path / "o")
    assert_bad_result(r, "no complete stride")

    def neg(t):
        f = np.where((t % 1.2) < 0.75, 800 * np.sin(np.pi * (t % 1.2) / 0.75), 0.0)
        f[500] = -300.0
        return f

    bad = _walk_like(tmp_path, "neg.csv", neg)
    before = snapshot(tmp_path)
    r = _invoke("biped_slip", "--data", bad, "--gait", "walk", "--out", tmp_path / "o")
    assert_bad_result(r, "negative force", before=before, root=tmp_path)


@pytest.mark.parametrize("args, words", [
    (["nosuchmodel", "--data", "human-walking", "--gait", "walk"], "unknown model"),
    (["biped_slip", "--data", "nosuch.csv", "--gait", "walk"], "no such file"),
    (["biped_slip", "--data", "human-walking", "--gait", "gallop"], "unknown gait"),
    (["biped_slip", "--data", "human-walking"], "--gait"),
    (["biped_slip", "--data", "human-walking", "--gait", "walk", "--method", "bfgs"],
     "--method"),
    (["biped_slip", "--data", "human-walking", "--gait", "walk", "--free", "k_H"],
     "free parameter 'k_H'"),
    (["biped_slip", "--data", "human-walking", "--gait", "walk", "--leg-length", "-1"],
     "--leg-length"),
])
def test_bad_options_exit_2(tmp_path, args, words):
    before = snapshot(tmp_path)
    r = runner.invoke(app, ["fit", *args, "--out", str(tmp_path / "o")])
    assert_bad_result(r, words, before=before, root=tmp_path)


def test_fit_quadruped_csv_with_mass(tmp_path):
    """A synthetic horse trot written as a CSV with a header, fitted from a start 5 % off."""
    ex = load_script("examples/horse_trot_recovery.py", "horse_trot_recovery")
    rec = ex.synthetic_recording(ex.true_gait(), seed=3)
    f = tmp_path / "horse.csv"
    np.savetxt(f, np.column_stack([rec.time, rec.forces.T]), delimiter=",",
               header="time,LH,RH,LF,RF", comments="", fmt="%.4f")
    out = tmp_path / "horse"
    r = _invoke("quadruped_aoa", "--data", f, "--gait", "trot", "--mass", "500",
                "--param", "k_H=19,k_F=22", "--phase-offset", "--no-sensitivity", "--out", out)
    assert r.exit_code == 0, r.output
    d = json.loads((out / "fit.json").read_text())
    assert d["converged"] and set(d["r2"]) == {"LH", "RH", "LF", "RF"} and d["r2_mean"] > 0.9999
    assert d["leg_length_m"] == pytest.approx(0.135 * 500 ** 0.37)
    assert "horse rule" in d["leg_length_source"]
    assert d["params"]["k_H"] == pytest.approx(20.0, rel=0.01)
    assert d["params"]["k_F"] == pytest.approx(21.0, rel=0.01)
    assert d["params"]["alpha_LH"] == d["params"]["alpha_RH"]     # tied in a symmetric gait
