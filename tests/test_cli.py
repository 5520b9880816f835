"""The command line: machine-readable output and one-line errors."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest
from conftest import assert_bad_input, assert_bad_result, snapshot

EXE = [sys.executable, "-m", "gaitatlas.cli"]
HOP_YD = -math.pi / (2 * math.sqrt(5))


def gaitatlas(*args, check=None):
    env = dict(os.environ)
    proc = subprocess.run(EXE + list(args), capture_output=True, text=True, env=env, timeout=600)
    if check is not None:
        assert proc.returncode == check, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    return proc


def test_find_forward_hopping_json_keeps_the_bifurcation_speed():
    p = gaitatlas("find", "biped", "--pattern", "asymmetric-double-stance", "--guess",
                  "xd=0.05,yd=-0.70,alpha_l=0.013,alpha_r=0.013", "--fix", "xd", "--json", check=0)
    out = json.loads(p.stdout)
    assert out["converged"] is True
    assert out["residual"] <= 1e-9
    assert abs(out["state"]["yd"] - HOP_YD) < 1e-6
    assert out["state"]["xd"] == pytest.approx(0.05)
    assert out["speed"] > 0.0
    assert set(out["state"]) == {"xd", "yd", "alpha_l", "alpha_r"}
    assert all(len(m) == 2 for m in out["multipliers"]) and len(out["multipliers"]) == 4
    # the family's +1 is marked trivial and explained
    assert any(abs(t["value"][0] - 1) < 1e-4 and "conservative" in t["why"]
               for t in out["trivial_multipliers"])
    legs = sorted(f["leg"] for f in out["footfalls"])
    assert legs == ["l", "r"]
    assert out["stride_time"] > 0 and out["energy"] > 1.0


def test_scan_json_reports_the_published_hopping_facts():
    p = gaitatlas("scan", "biped", "--pattern", "asymmetric-double-stance", "--points", "200",
                  "--json", check=0)
    out = json.loads(p.stdout)
    assert out["pattern"] == "asymmetric-double-stance"
    assert out["end"]["yd0"] == pytest.approx(-math.sqrt(2 * 20 - 2), abs=1e-4)
    assert "compressed" in out["end"]["reason"]
    plus = [c for c in out["crossings"] if c["multiplier"] == 1]
    assert plus[0]["yd0"] == pytest.approx(HOP_YD, abs=1e-6)
    v = plus[0]["eigenvector"]
    assert (v["xd"], v["alpha_l"], v["alpha_r"]) == pytest.approx((0.94, 0.25, 0.25), abs=0.01)


@pytest.mark.parametrize("args, needle", [
    (["find", "biped", "--pattern", "symmetric-single-stance", "--guess", "yd=-1", "--param", "k_leg=-3"],
     "k_leg"),
    (["find", "biped", "--pattern", "galloping", "--guess", "yd=-1"], "unknown pattern"),
    (["find", "biped", "--pattern", "symmetric-single-stance", "--guess", "yd=-1,foo=1"], "foo"),
    (["find", "biped", "--pattern", "symmetric-single-stance", "--guess", "yd=-1,alpha_r=2"],
     "below the ground"),
    (["find", "biped", "--pattern", "symmetric-single-stance", "--guess", "yd=abc"], "not a number"),
    (["scan", "biped", "--pattern", "symmetric-single-stance", "--points", "3"], "--points"),
    (["find", "nosuchmodel", "--pattern", "x", "--guess", "yd=-1"], "unknown model"),
])
def test_bad_input_gets_one_clear_line_and_exit_2(args, needle, tmp_path):
    before = snapshot(tmp_path)
    p = subprocess.run(EXE + list(args), capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert_bad_input(p.returncode, p.stderr, needle, before=before, root=tmp_path)


def test_a_failing_gait_is_a_result_with_a_reason_not_a_crash():
    # far past full compression: the map fails, find reports why (exit 1)
    p = gaitatlas("find", "biped", "--pattern", "symmetric-single-stance", "--guess", "yd=-9",
                  "--json", check=1)
    out = json.loads(p.stdout)
    assert out["converged"] is False
    assert "fully compressed" in out["reason"]
    assert "Traceback" not in p.stderr


# --- the model lists come from the registry (in-process: no start-up per call) ------

def _invoke(*args):
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    return CliRunner().invoke(app, list(args))


def test_models_command_lists_the_registry_with_parameters():
    from gaitatlas.models import get_model, model_names

    res = _invoke("models", "--json")
    assert res.exit_code == 0, res.output
    out = {d["name"]: d for d in json.loads(res.output)}
    assert list(out) == list(model_names())
    assert "bouncing_ball" not in out          # engine-test models stay hidden
    k_leg = next(p for p in out["biped"]["parameters"] if p["name"] == "k_leg")
    assert (k_leg["default"], k_leg["range"]) == (20.0, "(0, inf)")
    assert out["biped"]["legs"] == ["l", "r"]
    assert out["quadruped_aoa"]["named_gaits"] == list(get_model("quadruped_aoa").named_gaits())
    assert "trot" in out["quadruped_aoa"]["named_gaits"] and out["biped"]["named_gaits"] == []
    text = _invoke("models")
    assert text.exit_code == 0 and get_model("biped").summary in text.output


def test_named_gaits_works_for_every_model():
    res = _invoke("named-gaits", "biped")
    assert res.exit_code == 0 and "no named gaits" in res.output
    res = _invoke("named-gaits", "quadruped_aoa", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["trot"]["pattern"] == "symmetric-3113"
    assert out["trot"]["state"]["pos_LH"] == -0.7088 and out["trot"]["state"]["xd"] == 0.6742
    assert out["gallop"]["unknown_states"] == ["timer_LH", "timer_RH"]
    res = _invoke("named-gaits", "biped_slip", "--json")
    assert json.loads(res.output)["walk"]["params"] == {"k_leg": 20.0, "alpha0": 0.35}


def test_commands_ask_the_model_what_it_has():
    from gaitatlas.models import model_names

    res = _invoke("find", "nosuchmodel", "--pattern", "x", "--guess", "yd=-1")
    assert_bad_result(res, ", ".join(model_names()))
    # biped_slip has a section but no in-place family to grow an atlas from
    res = _invoke("explore", "biped_slip", "--out", "never-written.sqlite")
    line = assert_bad_result(res, "in-place starting family")
    assert "biped" in line and not os.path.exists("never-written.sqlite")
    res = _invoke("find", "biped", "--gait", "walk")
    assert_bad_result(res, "unknown gait 'walk' for model biped; known: none")
    help_text = _invoke("find", "--help").output
    assert all(name in help_text for name in model_names())
