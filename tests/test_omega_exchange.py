"""Where grounded running's low-speed end changes hands, ω_swing ≈ 4.4002 (docs/results/omega-swing/
README.md, "Is walking's branch the merge?"; docs/models.md §2 Decision 16).

On stored states of ``docs/results/omega-swing/exchange-point.json`` (``exchange_point.py``), no
continuation: grounded running's branch point near E 1.036, v 0.363 solves the scipy boundary-value
problem of ``models/biped/bvp.py`` (independent of the compiled engine) and that problem's
finite-difference Jacobian has a two-dimensional near-kernel there (a branch point: one direction is
the branch itself, one residual being redundant by energy), while a gait of the same branch away from
it has a one-dimensional kernel; the bisection's bracket and the arms' ends are regression pins.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gaitatlas.models.biped import bvp

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "omega-swing" / "exchange-point.json"
NAMES = ("liftoff_l", "touchdown_l")


@pytest.fixture(scope="module")
def ref():
    return json.loads(RESULTS.read_text())


def _oracle(u, omega):
    w2 = bvp.W2
    bvp.W2 = omega ** 2
    try:
        r, drift = bvp.half_stride(*u[:4], list(zip(NAMES, u[4:])))
    finally:
        bvp.W2 = w2
    return np.asarray(r, float), drift


def _singular_values(u, omega, h=1e-6):
    u = np.asarray(u, float)
    J = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        J[:, j] = (_oracle(u + e, omega)[0] - _oracle(u - e, omega)[0]) / (2 * h)
    return np.linalg.svd(J, compute_uv=False)


def test_grounded_runnings_branch_point_solves_the_oracle_with_a_two_dimensional_kernel(ref):
    for row in ref["neck"]:
        if row["omega"] not in (4.39, 4.45):
            continue
        u = np.array(row["state"])
        r, drift = _oracle(u, row["omega"])
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
        s = _singular_values(u, row["omega"])
        assert s[-1] < 1e-5                          # the branch's own direction (energy redundancy)
        assert s[-2] < 3e-3 * s[-3]                  # and a second one: a branch point (measured σ₂ ≤ 5e-5)
    # at ω 4.5 the same neck has none: a one-dimensional kernel (measured σ₂ 3.5e-3 at the least)
    (row,) = [r for r in ref["neck"] if r["omega"] == 4.5]
    u = np.array(row["state"])
    assert np.max(np.abs(_oracle(u, 4.5)[0])) < 1e-8
    s = _singular_values(u, 4.5)
    assert s[-1] < 1e-5 and s[-2] > 1e-3


def test_the_exchange_is_bracketed_and_the_arms_end_at_the_graze_and_at_the_mid_stance_lift_off(ref):
    lo, hi = ref["bracket"]
    assert 4.400 <= lo < hi <= 4.405 and hi - lo <= 1e-4
    checks = {(r["omega"], r["ds_max"]): r for r in ref["step_check"]}
    assert checks[(4.4002, 0.001)]["end"] == "graze"                    # regression pins (this code)
    assert checks[(4.4002, 0.001)]["speed"] == pytest.approx(0.36423, abs=2e-5)
    assert checks[(4.4003125, 0.001)]["end"] == "flight"
    # ω 4.39: from the branch point one arm reaches the graze (v 0.36423), the other a mid-stance lift-off
    ends = sorted(a["speed"] for a in ref["arms"]["4.39"]["arms"] if a["converged"])
    assert ends == pytest.approx([0.36067, 0.36423], abs=2e-4)
    assert any("liftoff_r at t 0.8" in a["stop"] for a in ref["arms"]["4.39"]["arms"])
    # the step check: between graze and flight the continuation crossed over towards walking
    assert checks[(4.40025, 0.001)]["end"] == "open" and checks[(4.40025, 0.001)]["speed"] < 0.2


def test_the_gap_between_the_two_branches_closes_like_a_square_root_at_the_crossing(ref):
    """The stored closest points solve the oracle; the gap follows c √|ω − ω*| on both sides (the two
    halves of a hyperbola: a transversal crossing at ω*), and ω* from either side agrees; the record in
    critical.json is that point."""
    rows = {r["omega"]: r for r in ref["gap"] + ref["gap_fine"]}
    for w in (4.399, 4.4002, 4.40025, 4.4003):
        for key in ("walking_side", "grounded_running"):
            r, drift = _oracle(np.array(rows[w][key]), w)
            assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
        a, b = np.array(rows[w]["walking_side"]), np.array(rows[w]["grounded_running"])
        assert np.max(np.abs(a - b)) == pytest.approx(rows[w]["gap"], rel=1e-12)
    c = ref["crossing"]
    w_star = c["omega"]
    assert abs(c["roots"]["below"]["omega"] - c["roots"]["above"]["omega"]) < 2e-5
    assert 4.4002 < w_star < 4.4003125                      # inside the continuation's own bracket
    # the square-root law over the coarse ω too (fitted on the fine ones only): to 5 %
    k = np.median([rows[w]["gap"] / np.sqrt(abs(w - w_star)) for w in (4.4, 4.4001, 4.4004, 4.4006)])
    for w in (4.39, 4.395, 4.399, 4.402, 4.405, 4.41):
        assert rows[w]["gap"] == pytest.approx(k * np.sqrt(abs(w - w_star)), rel=0.05)
    crit = json.loads((RESULTS.parent / "critical.json").read_text())
    (rec,) = [r for r in crit if r["kind"] == "walking_grounded_running_crossing"]
    assert rec["params"]["omega_swing"] == pytest.approx(w_star, abs=1e-9)
    assert rec["energy"] == pytest.approx(c["nearest"]["energy"], abs=1e-3)
    u = np.array([rec["state"][k] for k in ("xd", "yd", "alpha_l", "alpha_r", "t_liftoff_l", "t_touchdown_l")])
    assert np.max(np.abs(_oracle(u, rec["params"]["omega_swing"])[0])) < 1e-3   # a midpoint: to the gap
