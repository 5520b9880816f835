"""Two-parameter continuation of gait bifurcations (continuation/codim2.py with
GaitParameterFamily): the biped's branch point and fold followed in
(E, omega_swing), checked against the closed form of the branch point and
against one-parameter continuations at fixed omega_swing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitatlas.continuation import ContinuationOptions, Palc, continuation
from gaitatlas.continuation.codim2 import follow_special_point
from gaitatlas.continuation.gaits import GaitFamily, GaitParameterFamily
from gaitatlas.gaits import PoincareMap

PATTERN = "asymmetric-double-stance"


def _family(omega=None):
    params = None if omega is None else {"omega_swing": float(omega)}
    return GaitFamily(PoincareMap("biped", PATTERN, params, rtol=1e-12, atol=1e-12), 1e-6)


def _branch_point_energy(omega):
    """The first branch point of hopping in place at omega by a one-parameter
    continuation of the in-place family (the GaitFamily problem of the atlas)."""
    fam = _family(omega)
    yd_bp = math.pi / (2 * omega)
    z0 = np.array([0.0, -(yd_bp - 0.15), 0.0, 0.0])
    br = continuation(fam.problem(z0, reference_signature=fam.signature(z0)), Palc(), ContinuationOptions(
        ds=-0.02, ds_max=0.05, newton_tol=5e-10, newton_max_iter=15, detect_folds=False,
        detect_events=False, limits={"energy": (1.0, 1 + 0.5 * (yd_bp + 0.1) ** 2)}))
    (sp,) = br.special("branch_point")
    return sp


def _folds(fam, z0):
    """The folds in energy next to z0 (one-parameter continuation both ways)."""
    out = []
    for ds in (0.004, -0.004):
        br = continuation(fam.problem(z0, reference_signature=fam.signature(z0)), Palc(), ContinuationOptions(
            ds=ds, ds_max=0.01, newton_tol=5e-10, newton_max_iter=15, max_points=8, detect_folds=("energy",),
            detect_branch_points=False, detect_events=False))
        out += br.special("fold", "energy")
    return out


def _opts(lo, hi, **kw):
    return ContinuationOptions(ds=0.03, ds_max=0.1, newton_tol=1e-9, newton_max_iter=12,
                               detect_folds=("omega_swing",), detect_branch_points=False,
                               limits={"omega_swing": (lo, hi)}, **kw)


def test_hopping_branch_point_in_omega_swing():
    """The first branch point of hopping in place: the flight lasts half a swing
    period, ẏ0 = −π/(2 ω), E = 1 + π²/(8 ω²) (docs/models.md §2, known facts);
    followed from ω = √5 to [2, 3] it stays on that curve, and one-parameter
    continuations at ω = 2 and 3 find it at the curve's energy."""
    w0 = math.sqrt(5.0)
    sp = _branch_point_energy(w0)
    fam = _family()
    gp = GaitParameterFamily(fam.pmap, "omega_swing", reference_signature=fam.signature(sp.u))
    curve = follow_special_point(gp.family, sp, w0, options=_opts(2.0, 3.0), beta_tol=1e-5)
    w, E = curve.params, curve.energy
    assert w.min() == pytest.approx(2.0, abs=1e-9) and w.max() == pytest.approx(3.0, abs=1e-9)
    assert np.max(np.abs(E - (1 + math.pi ** 2 / (8 * w ** 2)))) < 1e-6
    assert np.max(np.abs(curve.points[:, [0, 2, 3]])) < 1e-9   # in place, legs vertical
    ends = {round(r["params"]["omega_swing"], 6): r for r in curve.records if r["kind"] == "limit"}
    assert sorted(ends) == [2.0, 3.0]
    for omega, rec in ends.items():
        e1 = _branch_point_energy(omega).monitors["energy"]
        assert abs(e1 - rec["energy"]) < 1e-6
        assert set(rec["state"]) == {"xd", "yd", "alpha_l", "alpha_r"}


# a fold of a galloping branch of the default atlas (asymmetric double stance,
# E <= 1.8: it is branch 9's first fold; regression input, the checks below are
# independent of it)
FOLD_STATE = {"xd": 0.231329209, "yd": -1.195306170, "alpha_l": 0.820087788, "alpha_r": -0.954540843}


def test_galloping_fold_in_omega_swing_agrees_with_one_parameter_runs():
    fam = _family()
    (sp,) = _folds(fam, fam.pmap.vector(FOLD_STATE))
    assert sp.monitors["energy"] == pytest.approx(1.55233, abs=1e-5)
    gp = GaitParameterFamily(fam.pmap, "omega_swing", reference_signature=fam.signature(sp.u))
    curve = follow_special_point(gp.family, sp, math.sqrt(5.0), options=_opts(2.1, 2.4))
    assert curve.params.min() == pytest.approx(2.1, abs=1e-9) and curve.params.max() == pytest.approx(2.4, abs=1e-9)
    assert np.all(np.diff(curve.energy) * np.diff(curve.params) < 0)   # E falls as omega grows
    for i in (len(curve.params) // 4, (3 * len(curve.params)) // 4):
        w, z, e = curve.params[i], curve.points[i], curve.energy[i]
        folds = _folds(_family(w), z)
        assert folds, f"no fold near the curve's point at omega {w}"
        assert min(abs(f.monitors["energy"] - e) for f in folds) < 1e-6
