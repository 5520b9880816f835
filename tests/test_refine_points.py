"""M23: the refinements' branch points (explorer.refine.points_along): each
pseudo-arclength corrected once, by Newton's method from between its corrected
neighbours (at least one iteration), onto the analytic circle."""

from __future__ import annotations

import numpy as np

from gaitatlas.continuation import ContinuationProblem, newton_correct
from gaitatlas.explorer.refine import points_along


def circle():
    return ContinuationProblem(lambda u: [u[0] ** 2 + u[1] ** 2 - 1.0], [1.0, 0.0],
                               jacobian=lambda u: np.array([[2 * u[0], 2 * u[1]]]))


def on_circle(sg):
    """The circle's point at pseudo-arclength sg from (1, 0) along t = (0, 1)."""
    return np.array([np.sqrt(1.0 - sg ** 2), sg])


U0, T = np.array([1.0, 0.0]), np.array([0.0, 1.0])


def test_points_along_start_between_their_neighbours():
    prob = circle()
    point = points_along(prob, U0, T, tol=1e-10)
    for sg in (-0.3, 0.3, 0.09, 0.1, 0.11):
        np.testing.assert_allclose(point(sg), on_circle(sg), atol=1e-10)
    # from U0 + sg T (5e-3 off the circle at 0.1001) Newton takes three iterations;
    # from between 0.1 and 0.11 (5e-7 off) one, and Newton's quadratic step
    # leaves the point far inside the tolerance
    for sg in (0.1001, 0.10005):
        before = prob.n_jacobian
        u = point(sg)
        assert prob.n_jacobian - before == 1
        np.testing.assert_allclose(u, on_circle(sg), atol=1e-13)
    assert point(0.1001) is point(0.1001)    # each corrected once
    n = prob.n_jacobian
    point(0.1)
    assert prob.n_jacobian == n
    far = circle()
    newton_correct(far, U0 + 0.1001 * T, T, U0, 0.1001, 1e-10, 30)
    assert far.n_jacobian == 3


def test_newton_min_iter_polishes_a_guess_within_the_tolerance():
    sg = 0.2
    guess = on_circle(sg) * (1.0 + 1e-11)          # residual 2e-11, within 1e-10
    for min_iter, iterations in ((0, 0), (1, 1)):
        prob = circle()
        u, it = newton_correct(prob, guess, T, U0, sg, 1e-10, 30, min_iter=min_iter)
        assert it == iterations == prob.n_jacobian
    assert abs(u @ u - 1.0) < 1e-15
