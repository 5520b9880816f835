"""Two-parameter continuation (continuation/codim2.py) on problems with known
codimension-one curves and codimension-two points (independent checks: the
curves and points in closed form)."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from gaitatlas.continuation import ContinuationOptions, Palc, continuation
from gaitatlas.continuation.codim2 import (
    Codim2Problem,
    ParameterFamily,
    bordered_test,
    follow_codim2,
    follow_special_point,
    read_critical,
    write_critical,
)


def _opts(param, lo, hi, **kw):
    return ContinuationOptions(ds=0.02, ds_max=0.05, detect_folds=(param,), detect_branch_points=False,
                               limits={param: (lo, hi)}, **kw)


def _kinds(curve):
    return sorted(r["kind"] for r in curve.records)


# -- fold: the cusp normal form x^3 - a x + b --------------------------------------
@pytest.fixture
def cusp():
    return ParameterFamily(
        lambda u, a: [u[0] ** 3 - a * u[0] + u[1]], energy=lambda u, a: u[1], param="a",
        jacobian=lambda u, a: (np.array([[3 * u[0] ** 2 - a, 1.0]]), np.array([-u[0]])),
        energy_gradient=lambda u, a: np.array([0.0, 1.0]),
    )


def test_fold_curve_of_the_cusp_normal_form(cusp):
    """The folds in b of x^3 - a x + b = 0 lie on 4 a^3 = 27 b^2 (x^2 = a/3, b = 2 x^3);
    the curve passes the cusp at a = b = 0, where the pair of folds dies."""
    br = continuation(cusp.problem(1.0, [-1.5, 1.875]), Palc(),
                      ContinuationOptions(ds=-0.05, limits={"energy": (-3, 3)}, detect_branch_points=False))
    folds = br.special("fold", "energy")
    assert len(folds) == 2
    assert abs(folds[0].u[1] + 2 / (3 * math.sqrt(3))) < 1e-9
    curve = follow_special_point(cusp, folds[0], 1.0, options=_opts("a", -0.5, 2.0))
    a, b, x = curve.params, curve.energy, curve.points[:, 0]
    assert len(a) > 20 and a.min() < 1e-3 and a.max() > 2.0 - 1e-9
    assert np.max(np.abs(4 * a ** 3 - 27 * b ** 2)) < 1e-8
    assert np.max(np.abs(3 * x ** 2 - a)) < 1e-8
    cusps = [r for r in curve.records if r["kind"] == "cusp"]
    assert len(cusps) == 1
    assert abs(cusps[0]["params"]["a"]) < 1e-9 and abs(cusps[0]["energy"]) < 1e-9
    assert abs(cusps[0]["state"]["u[0]"]) < 1e-6
    # both ends leave the range at a = 2, on either fold (b = -/+ 2 (2/3)^1.5)
    limits = sorted(r["energy"] for r in curve.records if r["kind"] == "limit")
    assert np.allclose(limits, [-2 * (2 / 3) ** 1.5, 2 * (2 / 3) ** 1.5], atol=1e-8)
    assert all(r["params"]["a"] == pytest.approx(2.0, abs=1e-9) for r in curve.records if r["kind"] == "limit")


def test_fold_from_finite_difference_jacobians():
    """Without user derivatives (central differences of F and E) the same curve."""
    fam = ParameterFamily(lambda u, a: [u[0] ** 3 - a * u[0] + u[1]], energy=lambda u, a: u[1], param="a")
    x = 1.0 / math.sqrt(3.0)
    curve = follow_codim2(fam, "fold", [x + 1e-3, 2 * x ** 3], 1.0, options=_opts("a", 0.5, 1.5))
    a, b = curve.params, curve.energy
    assert np.max(np.abs(4 * a ** 3 - 27 * b ** 2)) < 1e-7
    assert _kinds(curve) == ["limit", "limit"]


# -- branch points: symmetric pitchforks ------------------------------------------
def test_branch_points_merge_on_a_circle():
    """F = x (lambda^2 + p - 1) - x^3 (odd in x): pitchforks of x = 0 at
    lambda = +-sqrt(1 - p), merging at p = 1, lambda = 0."""
    fam = ParameterFamily(lambda u, p: [u[0] * (u[1] ** 2 + p - 1) - u[0] ** 3], energy=lambda u, p: u[1],
                          param="p")
    br = continuation(fam.problem(0.0, [0.0, -2.0]), Palc(), ContinuationOptions(ds=0.05, limits={"energy": (-3, 3)}))
    bps = br.special("branch_point")
    assert len(bps) == 2
    curve = follow_special_point(fam, bps[0], 0.0, options=_opts("p", -1.0, 2.0))
    lam, p = curve.energy, curve.params
    assert np.max(np.abs(lam ** 2 + p - 1)) < 1e-8
    assert np.max(np.abs(curve.points[:, 0])) < 1e-10 and np.max(np.abs(curve.beta)) < 1e-10
    merges = [r for r in curve.records if r["kind"] == "branch_points_merge"]
    assert len(merges) == 1
    assert merges[0]["params"]["p"] == pytest.approx(1.0, abs=1e-9)
    assert abs(merges[0]["energy"]) < 1e-8
    # the curve returns to p = -1 on the other branch point
    assert sorted(r["energy"] for r in curve.records if r["kind"] == "limit") == pytest.approx(
        [-math.sqrt(2), math.sqrt(2)], abs=1e-8)


def test_branch_point_meets_a_fold_and_two_merge():
    """F = (x (lambda - y) - x^3, lambda + y^2 - p), E = lambda: the parent x = 0
    has a fold in lambda at y = 0 and pitchforks where lambda = y, i.e. on the
    curve p = y + y^2. It meets the fold at p = 0 and turns in p at y = -1/2
    (two branch points merge at p = -1/4)."""
    def F(u, p):
        x, y, lam = u
        return [x * (lam - y) - x ** 3, lam + y * y - p]

    fam = ParameterFamily(F, energy=lambda u, p: u[2], param="p")
    br = continuation(fam.problem(1.0, [0.0, -2.0, -3.0]), Palc(),
                      ContinuationOptions(ds=0.05, limits={"energy": (-5, 3)}))
    bps = br.special("branch_point")
    assert len(bps) == 2
    curve = follow_special_point(fam, bps[0], 1.0, options=_opts("p", -1.0, 2.0))
    y = curve.points[:, 1]
    assert np.max(np.abs(curve.params - y - y * y)) < 1e-9
    assert np.max(np.abs(curve.energy - y)) < 1e-9
    got = {r["kind"]: r for r in curve.records if r["kind"] != "limit"}
    assert set(got) == {"fold_branch_point", "branch_points_merge"}
    assert abs(got["fold_branch_point"]["params"]["p"]) < 1e-9
    assert abs(got["fold_branch_point"]["energy"]) < 1e-9
    assert got["branch_points_merge"]["params"]["p"] == pytest.approx(-0.25, abs=1e-9)
    assert got["branch_points_merge"]["energy"] == pytest.approx(-0.5, abs=1e-8)


def test_imperfection_ends_a_branch_point_curve():
    """x (lambda^2 - 1) - x^3 + eps: the symmetry breaks for eps != 0, the
    pitchfork exists only at eps = 0; the augmented system's beta = -eps
    leaves beta_tol at once and the curve ends there with the reason."""
    fam = ParameterFamily(lambda u, e: [u[0] * (u[1] ** 2 - 1) - u[0] ** 3 + e], energy=lambda u, e: u[1],
                          param="eps")
    br = continuation(fam.problem(0.0, [0.0, -2.0]), Palc(), ContinuationOptions(ds=0.05, limits={"energy": (-3, 3)}))
    sp = br.special("branch_point")[0]
    curve = follow_special_point(fam, sp, 0.0, options=_opts("eps", -1.0, 1.0))
    assert len(curve.params) == 1 and abs(curve.params[0]) < 1e-12
    assert all(s.startswith("no longer a branch point") for s in curve.stop)
    # the augmented system itself (beta free): beta = -eps along its curve
    prob = Codim2Problem(fam, "branch_point", sp.u, 0.0, tangent=sp.tangent, null_space=sp.null_space,
                         beta_tol=10.0)
    b2 = continuation(prob, Palc(), ContinuationOptions(ds=0.02, detect_branch_points=False, detect_folds=False,
                                                        limits={"eps": (-0.5, 0.5)}))
    beta, eps = b2.points[:, 2], b2.points[:, 3]
    assert eps.max() > 0.49 and np.max(np.abs(beta + eps)) < 1e-9


# -- period doubling: the Henon map --------------------------------------------------
def _henon():
    def F(u, b):
        x, y, a = u
        return [1 - a * x * x + y - x, b * x - y]

    return ParameterFamily(F, energy=lambda u, b: u[2], param="b",
                           map_jacobian=lambda u, b: np.array([[-2 * u[2] * u[0], 1.0], [b, 0.0]]))


def test_period_doubling_curve_of_the_henon_map():
    """(x, y) -> (1 - a x^2 + y, b x): its fixed point doubles its period at
    a = 3 (1 - b)^2 / 4."""
    fam = _henon()
    a0, b0 = 0.1, 0.3
    x0 = (-(1 - b0) + math.sqrt((1 - b0) ** 2 + 4 * a0)) / (2 * a0)
    br = continuation(fam.problem(b0, [x0, b0 * x0, a0]), Palc(),
                      ContinuationOptions(ds=0.05, limits={"energy": (0.0, 1.5)}))
    sp = br.special("period_doubling")[0]
    assert sp.u[2] == pytest.approx(3 * (1 - b0) ** 2 / 4, abs=1e-9)
    curve = follow_special_point(fam, sp, b0, options=_opts("b", -0.5, 0.6))
    assert np.max(np.abs(curve.energy - 3 * (1 - curve.params) ** 2 / 4)) < 1e-9
    assert curve.params.min() == pytest.approx(-0.5, abs=1e-9) and curve.params.max() == pytest.approx(0.6, abs=1e-9)
    # the multiplier -1 along the curve
    for u, b in zip(curve.points[::7], curve.params[::7]):
        mu = np.linalg.eigvals(fam.map_jacobian(u, b))
        assert np.min(np.abs(mu + 1)) < 1e-8
    assert _kinds(curve) == ["limit", "limit"]


# -- the pieces ---------------------------------------------------------------------
def test_bordered_test_vanishes_exactly_where_the_matrix_is_singular():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    U, s, Vt = np.linalg.svd(A)
    b, d = U[:, -1], Vt[-1]
    for smin in (1e-1, 1e-4, 0.0):
        As = U @ np.diag([*s[:-1], smin]) @ Vt
        assert abs(bordered_test(As, b, d) + smin) < 1e-12


def _smooth_family():
    """A smooth family on R^3 (no symmetry, not at a singular point): F: R^3 x R -> R^2, an energy,
    and a map P(u; p) of R^3 whose Jacobian is the map_jacobian."""
    def F(u, p):
        x, y, z = u
        return [np.sin(x) + p * y ** 2 - z, x * y + np.cos(p * z) - 0.3 * x ** 3]

    def P(u, p):
        x, y, z = u
        return np.array([np.cos(y) + p * x * z, x ** 2 - p * np.sin(z), y * z + 0.5 * x])

    def DP(u, p, h=1e-6):
        return np.column_stack([(P(u + h * e, p) - P(u - h * e, p)) / (2 * h) for e in np.eye(3)])

    return ParameterFamily(F, energy=lambda u, p: u[0] ** 2 + np.exp(0.3 * u[1]) + u[1] * u[2] + p * u[2] ** 2,
                           map_jacobian=DP, param="p", g_step=1e-4)


@pytest.mark.parametrize("kind", ["fold", "branch_point", "period_doubling"])
def test_directional_gradient_of_the_test_function_is_the_coordinate_one(kind):
    """The test function's row of the augmented Jacobian from one difference of A along v
    (g_x = -w^T A_x v, symmetric second derivatives: the default) equals the central
    differences of g itself in each coordinate and in p (independent check), at a point
    away from the curve, for each kind."""
    fam = _smooth_family()
    u0, p0 = np.array([0.4, -0.7, 1.1]), 0.8
    rows = {}
    for gradient in ("directional", "coordinates"):
        prob = Codim2Problem(fam, kind, u0, p0, gradient=gradient)
        U = prob.u0 + 0.01 * np.arange(1, prob.dim + 1)    # off the borders' point, so g != 0 there
        rows[gradient] = prob.jacobian(U)[prob.n - 1]
        assert abs(prob.g(U[:prob.n], U[prob.ip])) > 1e-3
    d, c = rows["directional"], rows["coordinates"]
    assert np.max(np.abs(d)) > 1e-2
    assert np.max(np.abs(d - c)) < 1e-5 * np.max(np.abs(c))


def test_write_critical_is_atomic_and_round_trips(tmp_path):
    recs = [{"params": {"J": float("inf")}, "kind": "cusp", "energy": 1.5, "state": {"y": np.float64(2.0)}}]
    path = write_critical(tmp_path / "out" / "critical.json", recs)
    assert json.loads(path.read_text())[0]["params"]["J"] == "inf"
    assert read_critical(path)[0]["params"]["J"] == math.inf
    assert os.listdir(path.parent) == ["critical.json"]  # no temporary left
    with pytest.raises(ValueError, match="lacks state"):
        write_critical(path, [{"params": {}, "kind": "cusp", "energy": 1.0}])
    assert read_critical(path)[0]["kind"] == "cusp"  # the old file is untouched


def test_bad_input():
    fam = _henon()
    with pytest.raises(ValueError, match="kind"):
        follow_codim2(fam, "hopf", [0.0, 0.0, 0.0], 0.3)
    with pytest.raises(ValueError, match="map_jacobian"):
        follow_codim2(ParameterFamily(lambda u, p: [u[0]], energy=lambda u, p: u[1]), "period_doubling",
                      [0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="param"):
        ParameterFamily(lambda u, p: [u[0]], energy=lambda u, p: u[1], param="energy")
