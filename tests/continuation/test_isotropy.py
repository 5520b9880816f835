"""Branch points with a null space of more than two dimensions (docs/models.md
M21): the new branches leave along the isotropy directions of the symmetries
that fix the point (the equivariant branching lemma), checked against problems
whose branches are known in closed form."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from gaitatlas.continuation import ContinuationProblem, isotropy_directions, newton_correct, null_space


def _lines(dirs):
    """The directions as sign-free, sorted tuples (for comparison)."""
    out = []
    for d in dirs:
        d = np.asarray(d, float)
        k = int(np.argmax(np.abs(d) > 1e-9))
        out.append(tuple(np.round(d * np.sign(d[k]), 9)))
    return sorted(out)


def _d4():
    """The seven non-identity elements of D4 acting on (x, y, lam) (lam fixed)."""
    mats = []
    for a, b, swap in itertools.product((1, -1), (1, -1), (False, True)):
        M = np.zeros((3, 3))
        M[2, 2] = 1.0
        if swap:
            M[0, 1], M[1, 0] = a, b
        else:
            M[0, 0], M[1, 1] = a, b
        if not np.allclose(M, np.eye(3)):
            mats.append(M)
    return mats


C = 3.0


def _d4_problem():
    """F(x, y, lam) = (lam x - x^3 - C x y^2, lam y - y^3 - C x^2 y): D4-equivariant;
    at (0, 0, 0) the trivial branch (0, 0, lam) meets four branches: the axes
    (y = 0, lam = x^2 and x = 0, lam = y^2) and the diagonals (x = +-y,
    lam = (1 + C) x^2). F' vanishes there: a 3-D null space."""
    def F(u):
        x, y, lam = u
        return np.array([lam * x - x ** 3 - C * x * y ** 2, lam * y - y ** 3 - C * x ** 2 * y])

    return ContinuationProblem(F, np.zeros(3))


def test_d4_double_branch_point_gives_the_axes_and_the_diagonals_each_on_its_known_branch():
    prob = _d4_problem()
    u0 = np.zeros(3)
    J = prob.jacobian(u0)
    N = null_space(J, 3)
    assert np.max(np.abs(J)) < 1e-9           # (the whole space is the null space; differences)
    dirs = isotropy_directions(N, np.array([0.0, 0.0, 1.0]), _d4())
    s = 1 / np.sqrt(2)
    assert _lines(dirs) == _lines([[1, 0, 0], [0, 1, 0], [s, s, 0], [s, -s, 0]])
    # each direction, corrected by Newton (pseudo-arclength 0.05 along it), lies on its branch
    for d in dirs:
        for sign in (1.0, -1.0):
            t = sign * d
            u, _ = newton_correct(prob, u0 + 0.05 * t, t, u0, 0.05, 1e-13, 30)
            x, y, lam = u
            if abs(d[0]) < 1e-9 or abs(d[1]) < 1e-9:      # an axis
                assert min(abs(x), abs(y)) < 1e-12 and abs(lam - max(x * x, y * y)) < 1e-12
            else:                                          # a diagonal
                assert abs(abs(x) - abs(y)) < 1e-12 and abs(lam - (1 + C) * x * x) < 1e-12
            assert np.linalg.norm(u[:2]) > 0.04            # not back on the trivial branch


def test_the_directions_of_a_double_branch_point_are_exact_images_of_each_other():
    """An axis's image under the swap is the other axis to the last bit (the
    tasks along them pair as mirror images, M16)."""
    prob = _d4_problem()
    N = null_space(prob.jacobian(np.zeros(3)), 3)
    rng = np.random.default_rng(1)
    Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]   # (any basis of the null space)
    dirs = isotropy_directions(N @ Q, np.array([0.0, 0.0, 1.0]), _d4())
    for S in _d4():
        for d in dirs:
            e = S @ d
            assert any(np.max(np.abs(e - sign * f)) <= 1e-15 for f in dirs for sign in (1, -1))


def test_s4_standard_representation_gives_one_leg_against_three_and_two_against_two():
    """Four identical units (legs) with S4 permuting them: the triple
    multiplier of the split modes (sum zero) has the maximal isotropy
    subgroups S3 (one against three: four lines) and D4 (two against two:
    three pairings), the equivariant branching lemma's seven lines."""
    m = 5                                  # four leg coordinates and the branch's own direction
    t = np.zeros(m)
    t[4] = 1.0
    K = np.linalg.qr(np.array([[1, -1, 0, 0, 0], [1, 1, -2, 0, 0], [1, 1, 1, -3, 0]], float).T)[0]
    N = np.column_stack([K, t])
    syms = []
    for p in itertools.permutations(range(4)):
        if p == (0, 1, 2, 3):
            continue
        S = np.zeros((m, m))
        S[4, 4] = 1.0
        for i, j in enumerate(p):
            S[j, i] = 1.0
        syms.append(S)
    dirs = isotropy_directions(N, t, syms)
    want = []
    for i in range(4):
        v = -np.ones(4)
        v[i] = 3.0
        want.append(np.append(v, 0) / np.linalg.norm(v))
    for v in ([1, 1, -1, -1], [1, -1, 1, -1], [1, -1, -1, 1]):
        want.append(np.append(v, 0) / 2.0)
    assert _lines(dirs) == _lines(want)
    assert all(abs(float(d @ t)) < 1e-12 for d in dirs)


def test_without_symmetries_the_basis_and_its_pairwise_sums_and_differences():
    t = np.array([0.0, 0.0, 1.0])
    N = np.eye(3)
    dirs = isotropy_directions(N, t)
    assert len(dirs) == 4 and all(abs(d @ t) < 1e-12 for d in dirs)
    # a tangent outside the null space is refused
    from gaitatlas.continuation import BranchSwitchError

    with pytest.raises(BranchSwitchError):
        isotropy_directions(N[:, :2], t)
