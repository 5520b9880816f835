"""Continuation layer on analytic problems (circle, pitchfork, transcritical, ...)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.stats import ortho_group

from gaitatlas.continuation import (
    BranchSwitchError,
    ContinuationError,
    ContinuationOptions,
    ContinuationProblem,
    ContinuationStop,
    EvaluationFailure,
    Palc,
    RedundantSystem,
    Seed,
    StopReason,
    TestFunction,
    bifurcation_directions,
    bordered_determinant,
    continuation,
    fd_jacobian,
    switch_branch,
    unit_tangent,
)

# ---------------------------------------------------------------- problems


def circle(start_angle=0.3, **kwargs):
    kwargs.setdefault("jacobian", lambda u: np.array([[2 * u[0], 2 * u[1]]]))
    return ContinuationProblem(
        lambda u: [u[0] ** 2 + u[1] ** 2 - 1.0],
        [np.cos(start_angle), np.sin(start_angle)],
        monitors={"x": 0, "y": 1},
        **kwargs,
    )


def pitchfork(**kwargs):
    """lambda x - x^3 with u = (x, lambda)."""
    return ContinuationProblem(lambda u: [u[1] * u[0] - u[0] ** 3], [0.0, -1.0], monitors={"lam": 1}, **kwargs)


def transcritical():
    return ContinuationProblem(lambda u: [u[1] * u[0] - u[0] ** 2], [0.0, -1.0], monitors={"lam": 1})


LAM_LIMITS = ContinuationOptions(limits={"lam": (-1.0, 1.0)})


# ---------------------------------------------------------------- circle


def test_circle_traced_fully_closed_loop_and_folds():
    branch = continuation(circle(), Palc(), ContinuationOptions())
    assert branch.stop_reason is StopReason.CLOSED_LOOP
    pts = branch.points
    np.testing.assert_allclose(pts[-1], pts[0], atol=0)
    np.testing.assert_allclose(pts[:, 0] ** 2 + pts[:, 1] ** 2, 1.0, atol=1e-10)
    # full turn: the unwrapped polar angle grows by 2 pi (counter-clockwise, t[-1] > 0 at start)
    angle = np.unwrap(np.arctan2(pts[:, 1], pts[:, 0]))
    assert angle[-1] - angle[0] == pytest.approx(2 * np.pi, abs=1e-12)
    assert np.all(np.diff(angle) > 0)
    assert branch.arclength[-1] == pytest.approx(2 * np.pi, rel=2e-3)  # pseudo-arclength <= true arclength

    folds_x = sorted(sp.u[0] for sp in branch.special("fold", "x"))
    folds_y = sorted(sp.u[1] for sp in branch.special("fold", "y"))
    assert folds_x == pytest.approx([-1.0, 1.0], abs=1e-12)
    for sp in branch.special("fold"):
        assert sp.refined
        expected = np.array([np.sign(sp.u[0]), 0.0]) if sp.name == "x" else np.array([0.0, np.sign(sp.u[1])])
        np.testing.assert_allclose(sp.u, expected, atol=1e-8)
        assert abs(sp.tangent @ expected) < 1e-8  # tangent is vertical / horizontal there
    assert folds_y == pytest.approx([-1.0, 1.0], abs=1e-12)
    assert branch.special("branch_point") == []
    # ordered by arclength and consistent with the index field
    s = [sp.s for sp in branch.special_points]
    assert s == sorted(s)
    for sp in branch.special_points:
        assert branch.arclength[sp.index] <= sp.s <= branch.arclength[sp.index + 1]


def test_circle_fd_jacobian_gives_same_folds():
    prob = ContinuationProblem(lambda u: [u[0] ** 2 + u[1] ** 2 - 1.0], [0.9, 0.2], monitors={"x": 0, "y": lambda u: u[1]})
    branch = continuation(prob, Palc(), ContinuationOptions(ds=0.05))
    assert branch.stop_reason is StopReason.CLOSED_LOOP
    ys = sorted(sp.u[1] for sp in branch.special("fold", "y"))  # callable monitor: FD directional derivative
    assert ys == pytest.approx([-1.0, 1.0], abs=1e-9)
    for sp in branch.special("fold", "y"):
        assert abs(sp.u[0]) < 1e-8


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), radius=st.floats(0.2, 3.0), centre=st.floats(-2.0, 2.0))
def test_rotated_circle_in_three_dimensions(seed, radius, centre):
    """A circle of any radius in a random plane of R^3 is closed with arclength 2 pi r."""
    rng = np.random.default_rng(seed)
    Q, A = ortho_group.rvs(3, random_state=rng), ortho_group.rvs(2, random_state=rng)

    def F(u):
        y = Q.T @ u
        return A @ [y[0] ** 2 + y[1] ** 2 - radius**2, y[2] - centre]

    prob = ContinuationProblem(F, Q @ [radius, 0.0, centre], monitors={"u0": 0})
    opts = ContinuationOptions(ds=0.01 * radius, ds_min=1e-6 * radius, ds_max=0.1 * radius)
    branch = continuation(prob, Palc(), opts)
    assert branch.stop_reason is StopReason.CLOSED_LOOP
    y = branch.points @ Q
    np.testing.assert_allclose(np.hypot(y[:, 0], y[:, 1]), radius, atol=1e-9)  # |F| <= 1e-10 -> 1e-10 / (2 r)
    np.testing.assert_allclose(y[:, 2], centre, atol=1e-9)
    chords = np.linalg.norm(np.diff(branch.points, axis=0), axis=1)
    assert np.sum(chords) == pytest.approx(2 * np.pi * radius, rel=1e-3)
    # u[0] = linear function on the circle: exactly one maximum and one minimum
    folds = branch.special("fold", "u0")
    assert len(folds) == 2 and all(sp.refined for sp in folds)
    amplitude = radius * np.hypot(Q[0, 0], Q[0, 1])
    assert sorted(sp.u[0] - Q[0, 2] * centre for sp in folds) == pytest.approx([-amplitude, amplitude], abs=1e-8)


def test_negative_ds_reverses_direction():
    fwd = continuation(circle(), Palc(), ContinuationOptions(max_points=5))
    bwd = continuation(circle(), Palc(), ContinuationOptions(ds=-0.01, max_points=5))
    assert fwd.points[1, 1] > fwd.points[0, 1]
    assert bwd.points[1, 1] < bwd.points[0, 1]
    np.testing.assert_allclose(fwd.tangents[0], -bwd.tangents[0], atol=1e-14)


def test_user_test_function_located():
    prob = circle(test_functions={"x_half": TestFunction(lambda u: u[0] - 0.5, "period_doubling")})
    branch = continuation(prob, Palc(), ContinuationOptions(ds=0.1, ds_max=0.25))
    found = branch.special("period_doubling")
    assert len(found) == 2 and all(sp.name == "x_half" and sp.refined for sp in found)
    for sp in found:
        assert abs(sp.u[0] - 0.5) < 1e-10
        assert abs(sp.u[0] ** 2 + sp.u[1] ** 2 - 1.0) < 1e-10
    assert sorted(sp.u[1] for sp in found) == pytest.approx([-np.sqrt(0.75), np.sqrt(0.75)], abs=1e-9)
    np.testing.assert_allclose(branch.test_values["x_half"], branch.points[:, 0] - 0.5)


def test_point_only_zero_located_without_trial_jacobians():
    """M23: a test function of the point alone is located with Newton's Jacobians only
    (and the located point's own): the same point, tangent and Jacobian as with a
    Jacobian at every trial point, at the analytic zero x = 0.5 of the circle."""
    from gaitatlas.continuation.detection import PointState, locate_zero, unit_tangent

    opts = ContinuationOptions()
    states = []
    for a in (0.9, 1.2):
        prob = circle()
        u = np.array([np.cos(a), np.sin(a)])
        J = prob.jacobian(u)
        states.append(PointState(u=u, t=unit_tangent(J, orient=np.array([-u[1], u[0]])), J=J))
    left, right = states
    out = {}
    for uses in (True, False):
        prob = circle()
        trials = []

        def g(u, t, J, trials=trials, uses=uses):
            assert (t is None and J is None) != uses
            trials.append(u.copy())
            return u[0] - 0.5

        loc = locate_zero(prob, opts, left, right, g, left.u[0] - 0.5, right.u[0] - 0.5, uses_jacobian=uses)
        out[uses] = (loc, len(trials), prob.n_jacobian)
    (with_j, n_with, jac_with), (without, n_without, jac_without) = out[True], out[False]
    assert with_j.refined and without.refined and n_with == n_without >= 3
    assert without.u[0] == pytest.approx(0.5, abs=1e-10) and without.u[1] == pytest.approx(np.sqrt(0.75), abs=1e-10)
    for a, b in ((with_j.u, without.u), (with_j.t, without.t), (with_j.J, without.J)):
        np.testing.assert_array_equal(a, b)
    assert with_j.sigma == without.sigma
    assert jac_with - jac_without == n_with - 1  # one Jacobian per trial point saved, but the located one's


def test_branch_point_tol_locates_branch_points_only_that_far():
    """M23: ``branch_point_tol`` stops a branch point's search at that pseudo-arclength
    (the explorer refines each one afterwards); the trivial branch x = 0 of
    x (lam^3 + lam - 0.3) has its branch point at the real root of the cubic, where the
    normalised bordered determinant jumps from -1 to 1 (Brent's search halves)."""
    lam_bp = float(np.real(next(r for r in np.roots([1.0, 0.0, 1.0, -0.3]) if abs(r.imag) < 1e-12)))
    found = {}
    for tol in (None, 1e-4):
        prob = ContinuationProblem(lambda u: [u[0] * (u[1] ** 3 + u[1] - 0.3)], [0.0, -1.0])
        branch = continuation(prob, Palc(), ContinuationOptions(ds=0.05, ds_max=0.05, branch_point_tol=tol,
                                                                 limits={1: (-1.0, 1.0)}))
        (bp,) = branch.special("branch_point")
        found[tol] = (bp.u[1] - lam_bp, prob.n_jacobian)
    assert abs(found[None][0]) < 1e-9 and 1e-9 < abs(found[1e-4][0]) < 1e-4
    assert found[None][1] - found[1e-4][1] >= 15        # 2**-17 = 1e-4 / 1.3e-9: that many halvings fewer


def test_max_points_and_monitor_limit():
    branch = continuation(circle(), Palc(), ContinuationOptions(max_points=7))
    assert len(branch) == 7 and branch.stop_reason is StopReason.MAX_POINTS

    prob = circle(start_angle=0.0)
    prob.monitors["energy"] = lambda u: u[0] + 2 * u[1]
    branch = continuation(prob, Palc(), ContinuationOptions(limits={"energy": (-0.5, 2.0)}))
    assert branch.stop_reason is StopReason.LIMIT and "upper" in branch.stop_message
    energy = branch.monitors["energy"]
    assert energy[-1] == pytest.approx(2.0, abs=1e-10)
    assert np.all(energy[:-1] < 2.0)
    # the crossing lies before the energy maximum sqrt(5) at angle atan(2)
    assert np.arctan2(branch.points[-1, 1], branch.points[-1, 0]) < np.arctan(2.0)

    branch = continuation(prob, Palc(), ContinuationOptions(ds=-0.01, limits={1: (-0.25, 1.0)}))
    assert branch.stop_reason is StopReason.LIMIT and "u[1]" in branch.stop_message
    assert branch.points[-1, 1] == pytest.approx(-0.25, abs=1e-12)


# ---------------------------------------------------------------- branch points and switching


def test_pitchfork_branch_point_and_switching_both_ways():
    prob = pitchfork()
    opts = ContinuationOptions(newton_tol=1e-12, limits={"lam": (-1.0, 1.0)})
    trivial = continuation(prob, Palc(), opts)
    assert trivial.stop_reason is StopReason.LIMIT
    np.testing.assert_allclose(trivial.points[:, 0], 0.0, atol=1e-12)
    (bp,) = trivial.special("branch_point")
    assert bp.refined
    np.testing.assert_allclose(bp.u, [0.0, 0.0], atol=1e-8)
    assert bp.null_space.shape == (2, 2)
    np.testing.assert_allclose(bp.null_space.T @ bp.null_space, np.eye(2), atol=1e-12)
    assert trivial.special("fold") == []

    d_old, d_new = bifurcation_directions(prob, bp.u, bp.tangent)
    np.testing.assert_allclose(np.abs(d_old), [0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(np.abs(d_new), [1.0, 0.0], atol=1e-6)

    seeds = switch_branch(prob, trivial, bp, amplitude=0.02)
    for seed in seeds:
        assert abs(d_new @ (seed.u - bp.u)) == pytest.approx(0.02, abs=1e-12)
        assert seed.tangent @ (seed.u - bp.u) > 0  # points away from the branch point
    sides = []
    for seed in seeds:
        assert isinstance(seed, Seed)
        branch = continuation(prob, Palc(), opts, start=seed)
        x, lam = branch.points.T
        assert np.max(np.abs(x**2 - lam)) < 1e-9
        assert branch.stop_reason is StopReason.LIMIT
        assert lam[-1] == pytest.approx(1.0, abs=1e-12)
        assert np.all(np.diff(lam) > 0)  # leaves the branch point
        sides.append(np.sign(x[-1]))
        assert np.all(np.sign(x) == sides[-1])
    assert sorted(sides) == [-1.0, 1.0]


def test_transcritical_switching_is_not_orthogonal():
    prob = transcritical()
    opts = ContinuationOptions(newton_tol=1e-12, limits={"lam": (-1.0, 1.0)})
    trivial = continuation(prob, Palc(), opts)
    (bp,) = trivial.special("branch_point")
    np.testing.assert_allclose(bp.u, [0.0, 0.0], atol=1e-8)
    ends = []
    for seed in switch_branch(prob, trivial, bp):
        assert abs(seed.tangent @ [0.0, 1.0]) == pytest.approx(1 / np.sqrt(2), abs=1e-3)
        branch = continuation(prob, Palc(), opts, start=seed)
        x, lam = branch.points.T
        assert np.max(np.abs(x - lam)) < 1e-9
        ends.append(lam[-1])
    assert sorted(ends) == pytest.approx([-1.0, 1.0], abs=1e-12)

    d_old, d_new = bifurcation_directions(prob, bp.u, bp.tangent)
    np.testing.assert_allclose(d_old, [0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(np.abs(d_new), [1 / np.sqrt(2), 1 / np.sqrt(2)], atol=1e-6)
    assert d_new[0] * d_new[1] > 0
    _, d_orth = bifurcation_directions(prob, bp.u, bp.tangent, method="orthogonal")
    assert abs(d_orth @ bp.tangent) < 1e-8


def test_switch_branch_rejects_non_branch_points():
    branch = continuation(circle(), Palc(), ContinuationOptions())
    fold = branch.special("fold")[0]
    with pytest.raises(ValueError, match="branch_point"):
        switch_branch(circle(), branch, fold)
    # a fold passed as if it were a branch point: the null space is 1-D, the ABE is degenerate
    fake = type(fold)(**{**fold.__dict__, "kind": "branch_point"})
    with pytest.raises(BranchSwitchError):
        switch_branch(circle(), branch, fake)


def _embedded_pitchfork(seed=3):
    """A pitchfork in R^4 under random orthogonal changes of unknowns and equations.

    z = (x, y1, y2, lam) = Q^T u;  g(z) = [lam x - x^3, y1 - x^2/2 - 0.2 lam, y2 + sin(lam) - x lam]
    """
    rng = np.random.default_rng(seed)
    Q = ortho_group.rvs(4, random_state=rng)
    A = ortho_group.rvs(3, random_state=rng)

    def g(z):
        x, y1, y2, lam = z
        return np.array([lam * x - x**3, y1 - 0.5 * x**2 - 0.2 * lam, y2 + np.sin(lam) - x * lam])

    F = lambda u: A @ g(Q.T @ u)
    lam0 = -0.6
    z0 = np.array([0.0, 0.2 * lam0, -np.sin(lam0), lam0])
    prob = ContinuationProblem(F, Q @ z0 + 1e-3, monitors={"lam": lambda u: (Q.T @ u)[3]})
    return prob, Q, g


def test_embedded_pitchfork_in_four_dimensions():
    prob, Q, g = _embedded_pitchfork()
    opts = ContinuationOptions(newton_tol=1e-12, limits={"lam": (-1.0, 0.6)})
    trivial = continuation(prob, Palc(), opts, start=(prob.u0, Q @ [0.0, 0.0, 0.0, 1.0]))
    assert trivial.stop_reason is StopReason.LIMIT
    assert trivial.monitors["lam"][-1] == pytest.approx(0.6, abs=1e-10)
    (bp,) = trivial.special("branch_point")
    np.testing.assert_allclose(bp.u, 0.0, atol=1e-8)
    J = fd_jacobian(prob.residual, bp.u)
    assert np.max(np.abs(J @ bp.null_space)) < 1e-7

    xs = []
    for seed in switch_branch(prob, trivial, bp):
        branch = continuation(prob, Palc(), opts, start=seed)
        z = branch.points @ Q  # rows are Q^T u
        assert np.max(np.abs(z[:, 0] ** 2 - z[:, 3])) < 1e-9
        assert np.max(np.abs(np.array([g(zi) for zi in z]))) < 1e-11
        assert branch.monitors["lam"][-1] == pytest.approx(0.6, abs=1e-10)
        xs.append(np.sign(z[-1, 0]))
    assert sorted(xs) == [-1.0, 1.0]


# ---------------------------------------------------------------- redundant (square) systems


@pytest.mark.parametrize("method", ["project", "drop"])
def test_redundant_duplicated_circle(method):
    # G: R^3 -> R^3 with the circle equation twice (left null vector (2, 0, -1)/sqrt 5)
    def G(u):
        c = u[0] ** 2 + u[1] ** 2 - 1.0
        return np.array([c, u[2] - u[0], 2.0 * c])

    prob = RedundantSystem(G, [1.0, 0.1, 0.9], method=method, monitors={"x": 0})
    branch = continuation(prob, Palc(), ContinuationOptions())
    assert branch.stop_reason is StopReason.CLOSED_LOOP
    full = np.array([G(u) for u in branch.points])
    assert np.max(np.abs(full)) < 1e-10
    assert len(branch.special("fold", "x")) == 2 and branch.special("branch_point") == []
    if method == "drop":
        assert prob.dropped == 0  # |psi_0| = 2/sqrt5 is the largest component


@pytest.mark.parametrize("method", ["project", "drop"])
def test_redundant_rotated_system_rechooses_reduction(method):
    """Rotated circle + line system whose redundant combination drifts along the branch."""
    rng = np.random.default_rng(7)
    R = ortho_group.rvs(3, random_state=rng)  # mixes the equations
    Qv = ortho_group.rvs(3, random_state=rng)  # mixes the unknowns

    def g(y):
        c = y[0] ** 2 + y[1] ** 2 - 1.0
        return np.array([c, y[2] - 0.5 * y[1], c * np.exp(2.0 * y[0])])

    G = lambda u: R @ g(Qv.T @ u)
    prob = RedundantSystem(G, Qv @ [1.0, 0.0, 0.0], method=method, monitors={"y0": lambda u: (Qv.T @ u)[0]})
    branch = continuation(prob, Palc(), ContinuationOptions())
    assert branch.stop_reason is StopReason.CLOSED_LOOP
    assert prob.n_updates >= 1  # the left null vector (e^{2 y0}, 0, -1) rotated by R drifts
    assert np.max(np.abs([G(u) for u in branch.points])) < 1e-10
    y = branch.points @ Qv
    np.testing.assert_allclose(y[:, 0] ** 2 + y[:, 1] ** 2, 1.0, atol=1e-10)
    # re-choosing the reduction keeps the sign of det([J; t^T]): no spurious branch points
    assert branch.special("branch_point") == []
    assert sorted(sp.monitors["y0"] for sp in branch.special("fold", "y0")) == pytest.approx([-1, 1], abs=1e-8)


@pytest.mark.parametrize("method", ["project", "drop"])
def test_redundant_rechoice_preserves_branch_point_test_sign(method):
    """Re-choosing the reduction must not flip det([P^T G'; t^T]) at the point (else: a fake branch point)."""
    updates = 0
    for seed in range(16):
        rng = np.random.default_rng(seed)
        R, Qv = ortho_group.rvs(3, random_state=rng), ortho_group.rvs(3, random_state=rng)

        def G(u):
            y = Qv.T @ u
            c = y[0] ** 2 + y[1] ** 2 - 1.0
            return R @ np.array([c, y[2] - 0.5 * y[1], c * np.exp(2.0 * y[0])])

        on_curve = lambda th: Qv @ [np.cos(th), np.sin(th), 0.5 * np.sin(th)]
        prob = RedundantSystem(G, on_curve(np.pi), method=method)
        u = on_curve(0.2)
        t = unit_tangent(prob.jacobian(u))
        before = bordered_determinant(prob.jacobian(u), t)
        # psi turned by ~75 degrees: "project" always re-chooses, "drop" when the largest entry moved
        updates += prob.update(u, t)
        after = bordered_determinant(prob.jacobian(u), t)
        assert np.sign(after) == np.sign(before) != 0
        assert np.max(np.abs(prob.residual(u))) < 1e-14
        assert np.linalg.svd(prob.jacobian(u), compute_uv=False)[-1] > 1e-2  # well-conditioned reduction
    assert updates == 16 if method == "project" else updates >= 4


@pytest.mark.parametrize("method", ["project", "drop"])
@pytest.mark.parametrize("seed", [11, 12])
def test_redundant_pitchfork_branch_point_survives_rechoice(method, seed):
    """Duplicated pitchfork with a drifting left null vector R (e^{3 lam}, -1)."""
    rng = np.random.default_rng(seed)
    R = ortho_group.rvs(2, random_state=rng)

    def G(u):
        f = u[1] * u[0] - u[0] ** 3
        return R @ np.array([f, np.exp(3.0 * u[1]) * f])

    prob = RedundantSystem(G, [0.0, -1.0], method=method, monitors={"lam": 1})
    opts = ContinuationOptions(newton_tol=1e-12, limits={"lam": (-1.0, 1.0)})
    trivial = continuation(prob, Palc(), opts)
    assert prob.n_updates >= 1
    (bp,) = trivial.special("branch_point")
    np.testing.assert_allclose(bp.u, [0.0, 0.0], atol=1e-8)
    for seed in switch_branch(prob, trivial, bp):
        branch = continuation(prob, Palc(), opts, start=seed)
        assert np.max(np.abs(branch.points[:, 0] ** 2 - branch.points[:, 1])) < 1e-9


def test_redundant_conservative_periodic_orbits():
    """Periodic orbits of x'' = -x - x^3: unknowns (x0, T), G = flow_T(x0, 0) - (x0, 0).

    Energy conservation makes one equation redundant (left null vector = energy
    gradient (x0 + x0^3, 0)); the continued period must match the exact one.
    """

    def flow(x0, T):
        sol = solve_ivp(lambda t, y: [y[1], -y[0] - y[0] ** 3], (0.0, T), [x0, 0.0], rtol=1e-12, atol=1e-12, method="DOP853")
        return sol.y[:, -1]

    G = lambda u: flow(u[0], u[1]) - np.array([u[0], 0.0])

    def exact_period(A):
        return 4.0 * quad(lambda th: 1.0 / np.sqrt(1.0 + 0.5 * A**2 * (1.0 + np.sin(th) ** 2)), 0.0, np.pi / 2, epsabs=1e-13)[0]

    prob = RedundantSystem(G, [0.5, 6.0], left_null=lambda u: [u[0] + u[0] ** 3, 0.0], monitors={"amplitude": 0, "period": 1})
    opts = ContinuationOptions(ds=0.1, ds_max=0.3, newton_tol=1e-9, max_points=40, limits={"amplitude": (0.3, 1.5)})
    branch = continuation(prob, Palc(), opts, start=(prob.u0, [1.0, -1.0]))
    assert branch.stop_reason is StopReason.LIMIT
    assert branch.points[-1, 0] == pytest.approx(1.5, abs=1e-9)
    for A, T in branch.points:
        assert T == pytest.approx(exact_period(A), abs=1e-7)
    assert np.all(np.diff(branch.monitors["period"]) < 0)  # hardening spring
    assert branch.special("fold", "period") == [] and branch.special("branch_point") == []


# ---------------------------------------------------------------- termination reasons


def test_point_check_stops_with_its_reason():
    prob = pitchfork(point_check=lambda u: "leg fully compressed" if u[1] > 0.5 else None)
    branch = continuation(prob, Palc(), ContinuationOptions(ds=0.05))
    assert branch.stop_reason is StopReason.POINT_CHECK
    assert branch.stop_message == "leg fully compressed" == branch.reason
    assert np.all(branch.points[:, 1] <= 0.5)
    assert branch.points[-1, 1] > 0.5 - 0.1 - 1e-12  # at most one ds_max before the boundary
    assert branch.stop_point[1] > 0.5
    assert len(branch.special("branch_point")) == 1  # detection still works before the stop


def test_continuation_stop_raised_by_F_ends_branch():
    def F(u):
        if u[1] > 0.3:
            raise ContinuationStop("footfall sequence broken")
        return [u[1] * u[0] - u[0] ** 3]

    branch = continuation(ContinuationProblem(F, [0.0, -1.0]), Palc(), ContinuationOptions())
    assert branch.stop_reason is StopReason.STOPPED
    assert branch.stop_message == "footfall sequence broken"
    assert branch.points[-1, 1] <= 0.3 and len(branch) > 5
    assert branch.stop_point[1] > 0.3


def test_continuation_stop_at_start_gives_empty_branch():
    def F(u):
        raise ContinuationStop("no gait here")

    branch = continuation(ContinuationProblem(F, [0.0, 0.0]), Palc(), ContinuationOptions())
    assert len(branch) == 0 and branch.points.shape == (0, 2)
    assert branch.stop_reason is StopReason.STOPPED and branch.stop_message == "no gait here"


def test_evaluation_failure_shrinks_step_until_minimum():
    def F(u):
        if u[1] > 0.5:
            raise EvaluationFailure("simulation did not reach touchdown")
        return [u[0] - 0.1 * u[1]]

    opts = ContinuationOptions(ds_min=1e-6)
    branch = continuation(ContinuationProblem(F, [0.0, 0.0]), Palc(), opts)
    assert branch.stop_reason is StopReason.MIN_STEP
    assert "touchdown" in branch.stop_message
    lam = branch.points[:, 1]
    # halved until within ~2 ds_min of the wall (minus the FD step of the Jacobian, 6e-6)
    assert lam[-1] <= 0.5 and 0.5 - lam[-1] < 1e-5
    assert branch.stats["newton_failures"] > 10


def test_newton_failure_at_minimum_step():
    # the zero set of y - sqrt(x) is the half parabola x = y^2, y >= 0; it ends at the
    # origin, beyond which F is NaN, so the corrector fails until the step is below ds_min
    def F(u):
        with np.errstate(invalid="ignore"):
            return [u[1] - np.sqrt(u[0])]

    def J(u):
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.array([[-0.5 / np.sqrt(u[0]), 1.0]])

    prob = ContinuationProblem(F, [1.0, 1.0], jacobian=J)
    branch = continuation(prob, Palc(), ContinuationOptions(ds=-0.05, ds_min=1e-6))
    assert branch.stop_reason is StopReason.MIN_STEP
    assert "Newton corrector failed" in branch.stop_message and "non-finite" in branch.stop_message
    x, y = branch.points.T
    np.testing.assert_allclose(y**2, x, atol=1e-10)
    assert y[-1] > 0 and np.linalg.norm(branch.points[-1]) < 1e-4


def test_start_slightly_outside_limits_is_tolerated():
    prob = pitchfork()
    inward = continuation(prob, Palc(), ContinuationOptions(limits={"lam": (-0.5, 0.5)}), start=([0.0, -0.5 - 1e-9], [0.0, 1.0]))
    assert inward.stop_reason is StopReason.LIMIT and inward.points[-1, 1] == pytest.approx(0.5, abs=1e-12)
    outward = continuation(prob, Palc(), ContinuationOptions(ds=-0.01, limits={"lam": (-0.5, 0.5)}), start=([0.0, -0.5 - 1e-9], [0.0, 1.0]))
    assert outward.stop_reason is StopReason.LIMIT and len(outward) == 1


def test_start_point_that_does_not_converge_raises():
    prob = ContinuationProblem(lambda u: [u[0] ** 2 + u[1] ** 2 + 1.0], [0.5, 0.5])
    with pytest.raises(ContinuationError, match="start point"):
        continuation(prob, Palc(), ContinuationOptions())


# ---------------------------------------------------------------- step adaptation


def test_fewer_points_where_the_curve_is_straight():
    eps = 0.05  # smoothed hinge: y = 0 for x << 0, y = x for x >> 0, radius ~ 2 eps at x = 0
    prob = ContinuationProblem(lambda u: [u[1] - 0.5 * (u[0] + np.sqrt(u[0] ** 2 + eps**2))], [-3.0, 0.0], monitors={"x": 0})
    opts = ContinuationOptions(ds=0.05, ds_max=0.2, limits={"x": (-3.0, 3.0)})
    branch = continuation(prob, Palc(), opts)
    assert branch.stop_reason is StopReason.LIMIT
    x, steps = branch.points[:, 0], branch.steps
    straight = steps[(x < -1.0) & (np.arange(len(x)) > 5)]
    curved = steps[np.abs(x) < 0.1]
    assert np.all(straight == pytest.approx(0.2))  # grown to ds_max on the straight part
    assert curved.size >= 4 and np.max(curved) <= 0.1 and np.min(curved) < 0.05  # smaller where it turns
    assert branch.stats["rejected_steps"] >= 1  # the tangent turned too much at ds_max
    # point density (points per unit x) much higher in the bend
    assert np.sum(np.abs(x) < 0.1) / 0.2 > 3 * np.sum(x < -1.0) / 2.0


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"max_points": -1}, r"max_points must be an integer >= 1"),
        ({"max_points": 2.5}, r"max_points"),
        ({"ds_min": 0.5, "ds_max": 0.1, "ds": 0.1}, r"ds_min must be <= ds_max"),
        ({"ds_min": -1.0}, r"ds_min must be a finite number > 0"),
        ({"ds": 0.0}, r"ds must be nonzero with ds_min <= \|ds\| <= ds_max"),
        ({"ds": 1.0}, r"ds must be .*\[1e-08, 0.1\]"),
        ({"newton_tol": 0.0}, r"newton_tol must be a finite number > 0"),
        ({"newton_max_iter": 0}, r"newton_max_iter must be an integer >= 1"),
        ({"refine_tol": -1e-10}, r"refine_tol must be a finite number > 0"),
        ({"branch_point_tol": 0.0}, r"branch_point_tol must be a finite number > 0"),
        ({"limits": {"x": (1.0, 0.0)}}, r"limits\['x'\] must be a pair \(lo, hi\) with lo < hi"),
        ({"limits": {"x": 3.0}}, r"limits\['x'\]"),
        ({"loop_tol": 0.0}, r"loop_tol must be a finite number > 0"),
    ],
)
def test_bad_options_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ContinuationOptions(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"grow": 0.5}, r"grow must be a finite number >= 1"),
        ({"shrink": 1.5}, r"shrink must be in the open interval \(0, 1\)"),
        ({"easy_iterations": -1}, r"easy_iterations must be an integer >= 0"),
        ({"max_angle": 0.0}, r"max_angle must be in \(0, pi\]"),
    ],
)
def test_bad_algorithm_parameters_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Palc(**kwargs)


def test_bad_problem_definitions_raise():
    with pytest.raises(ValueError, match="u0 must be a 1-D array with at least 2 entries"):
        ContinuationProblem(lambda u: [], [1.0])
    square = ContinuationProblem(lambda u: [u[0], u[1]], [0.0, 0.0])
    with pytest.raises(ValueError, match="m-1 = 1 values.*RedundantSystem"):
        continuation(square)
    with pytest.raises(ValueError, match="limits key 'energy' is neither a monitor"):
        continuation(circle(), Palc(), ContinuationOptions(limits={"energy": (0.0, 1.0)}))
    with pytest.raises(ValueError, match="detect_folds names"):
        continuation(circle(), Palc(), ContinuationOptions(detect_folds=("speed",)))
    with pytest.raises(ValueError, match="reserved"):
        ContinuationProblem(lambda u: [u[0]], [0.0, 0.0], test_functions={"branch_point": lambda u: u[0]})
    with pytest.raises(ValueError, match="method must be 'project' or 'drop'"):
        RedundantSystem(lambda u: u, [0.0, 0.0], method="svd")


def test_fd_jacobian_matches_analytic():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 4))
    f = lambda u: np.sin(A @ u) + u[:3] ** 3
    for _ in range(5):
        u = rng.normal(size=4)
        exact = np.cos(A @ u)[:, None] * A + np.hstack([np.diag(3 * u[:3] ** 2), np.zeros((3, 1))])
        np.testing.assert_allclose(fd_jacobian(f, u), exact, atol=1e-9)


def test_branch_that_only_creeps_on_ends_as_stalled():
    """A Jacobian twice too steep in x makes every correction slow (never
    'easy'), so a step that starts tiny never grows: the branch ends after
    STALL_STEPS steps instead of spending its point budget of 500; with the
    true Jacobian the same start traces the whole circle."""
    from gaitatlas.continuation.driver import STALL_STEPS

    opts = ContinuationOptions(ds=1e-6, ds_min=1e-8, ds_max=0.5, max_points=500, newton_max_iter=60,
                               newton_tol=1e-13)
    bad = circle(jacobian=lambda u: np.array([[4 * u[0], 2 * u[1]]]))
    branch = continuation(bad, Palc(), opts)
    assert branch.stop_reason is StopReason.MIN_STEP
    assert branch.stop_message.startswith("stalled")
    assert len(branch.points) == STALL_STEPS
    np.testing.assert_allclose(np.linalg.norm(branch.points, axis=1), 1.0, atol=1e-12)
    good = continuation(circle(), Palc(), opts)
    assert good.stop_reason is StopReason.CLOSED_LOOP


# ---------------------------------------------------------------- the chord corrector


def test_chord_corrector_traces_the_circle_with_one_jacobian_per_point():
    """The chord corrector (the last point's Jacobian kept) gives the same
    curve as Newton's method to the corrector's tolerance (the points lie on
    the analytic circle; the folds at the analytic (±1, 0), (0, ±1)) and
    evaluates the Jacobian only at accepted points (plus the start's and
    the few steps where it falls back to Newton)."""
    tol = 1e-10
    runs = {}
    for corrector in ("newton", "chord"):
        prob = circle()
        br = continuation(prob, Palc(), ContinuationOptions(corrector=corrector, newton_tol=tol))
        runs[corrector] = (br, prob.n_jacobian)
        assert br.stop_reason is StopReason.CLOSED_LOOP
        np.testing.assert_allclose(br.points[:, 0] ** 2 + br.points[:, 1] ** 2, 1.0, atol=tol)
        for sp in br.special("fold"):
            expected = np.array([np.sign(sp.u[0]), 0.0]) if sp.name == "x" else np.array([0.0, np.sign(sp.u[1])])
            # |x^2 + y^2 - 1| <= tol puts a fold within tol / 2 of the analytic point (plus the location's tolerance)
            np.testing.assert_allclose(sp.u, expected, atol=tol / 2 + 1e-9)
    (bn, jn), (bc, jc) = runs["newton"], runs["chord"]
    assert len(bc.special("fold")) == len(bn.special("fold")) == 4
    assert abs(len(bc.points) - len(bn.points)) <= 0.2 * len(bn.points)
    # Newton: one Jacobian per iteration and one per accepted point; the chord: about one per point
    assert jc < 0.7 * jn
    assert jc <= 1.3 * (len(bc.points) + 4 * 10)  # the folds' located points each need one too


def test_chord_corrector_falls_back_to_newton_where_it_converges_slowly():
    """Where the kept Jacobian is poor (here: a deliberately wrong one) the
    chord gives up after its first slow iteration and Newton's method starts
    over from the guess: the result is the Newton result exactly."""
    from gaitatlas.continuation import newton_correct

    prob = circle()
    u0 = np.array([np.cos(0.3), np.sin(0.3)])
    t = np.array([-np.sin(0.3), np.cos(0.3)])
    h = 0.2
    newton = newton_correct(prob, u0 + h * t, t, u0, h, 1e-12, 10)
    wrong = np.array([[1.0, -3.0]])   # neither the value nor the direction of ∇F at u0
    n0 = prob.n_residual
    chord = newton_correct(prob, u0 + h * t, t, u0, h, 1e-12, 10, jacobian=wrong)
    np.testing.assert_array_equal(chord[0], newton[0])
    assert chord[1] == newton[1]
    assert prob.n_residual - n0 > newton[1] + 1  # the chord's own attempt came first
    # with the right Jacobian at u0 the chord converges on its own: residuals only
    j0 = prob.n_jacobian
    u, it = newton_correct(prob, u0 + h * t, t, u0, h, 1e-12, 10, jacobian=prob.jacobian(u0))
    assert prob.n_jacobian == j0 + 1  # only the one evaluated for the call
    assert abs(u @ u - 1.0) <= 1e-12 and abs(t @ (u - u0) - h) <= 1e-12
    np.testing.assert_allclose(u, newton[0], atol=1e-11)


def test_bad_corrector_raises():
    with pytest.raises(ValueError, match="corrector must be 'chord' or 'newton'"):
        ContinuationOptions(corrector="broyden")
