"""Branches of ``quadruped_swing`` that were followed twice, now stored as
images (docs/models.md S7 Decision 19, M16): the running walks leaving the
forward trot's split of its diagonal legs (S7 Decision 7) at J = inf.

- The split is a branch point the relabelling LH <-> RF, RH <-> LF (S7
  Decision 14) fixes only to the continuation's accuracy (2e-11), its null
  vector only to the finite differences' (5e-3): the two sides' seeds were
  not images to MIRROR_TOL and both were followed. ``symmetric_start`` makes
  them exact images; the image stored from one side is the branch followed
  from the other.
- The pacing branch LF <-> RF maps the lateral running walk onto ends, like
  it, at a footfall change past which it goes on on LH's touch-down section
  (S7 Decision 16); its image was followed again because the crossing's
  image into another pattern was not looked for. Its crossing, mapped, is
  the followed branch's.

The branch point is a stored point of the default exploration (``gaitatlas
explore quadruped_swing``, session 15; a regression pin of this code); the
checks compare the explorer's image with the branch it follows from the
same seed, independently of the atlas.
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.atlas import TaskRecord
from gaitatlas.explorer import ExploreOptions
from gaitatlas.explorer.driver import BranchComputer
from gaitatlas.explorer.follow import (MIRROR_TOL, compute_task, mirror_partner, mirror_result, own_symmetries,
                                       section_symmetries, symmetric_start)

#: the forward trot's branch point at E 1.48566 (S7 Decision 7) and the new branch's direction there
SPLIT = {"xd": 0.9875937949443063, "y": 0.997993178583331, "alpha_LH": 0.5011484855263941,
         "alphad_LH": -0.0652611032605096, "alpha_RH": -0.501148485523896, "alphad_RH": -0.06526110328421664,
         "alpha_LF": -0.5011484855263272, "alphad_LF": -0.06526110326063904, "alpha_RF": 0.5011484855239696,
         "alphad_RF": -0.06526110328408756}
DIRECTION = [0.0023212394783582776, -8.384817802065087e-05, 0.05210153317762709, 0.49755581415779015,
             0.0502602702154977, -0.49718689446728465, -0.05212424631542961, 0.4975584142163669,
             -0.05023755642665347, -0.4971842911594758]
DIAGONALS = {"LH": "RF", "RF": "LH", "RH": "LF", "LF": "RH"}


def _task(tid, pattern, seed, tangent):
    return TaskRecord(tid, pattern, 1, [float(x) for x in seed], [float(x) for x in tangent], "pending", None, "")


@pytest.fixture(scope="module")
def split():
    """(explorer, the relabelling S, the symmetrized start u, d, task A = u + a d,
    its computed branch)."""
    ex = BranchComputer("quadruped_swing", {}, ExploreOptions())
    u = ex.context("trotting").pmap.vector(SPLIT)
    S = next(s for s in own_symmetries(ex, "trotting") if s.legs == DIAGONALS)
    u2, d2 = symmetric_start(ex, "trotting", u, np.array(DIRECTION))
    a = ex.opt.seed_amplitude
    A = _task(1, "trotting", u2 + a * d2, d2)
    return ex, S, u, u2, d2, A, compute_task(ex, A)


def _same_branch(image, followed):
    """The image and the branch followed from the same seed: the same points
    (to 1e-9), classes, special points and crossing."""
    assert image.outcome == followed.outcome == "branch"
    assert len(image.points) == len(followed.points) >= 20
    assert np.max(np.abs(image.points - followed.points)) < 1e-9
    assert [r.gait_class for r in image.records] == [r.gait_class for r in followed.records]
    assert max(r.residual for r in image.records) < 1e-9
    assert [(s.kind, s.index) for s in image.specials] == [(s.kind, s.index) for s in followed.specials]
    assert (image.crossing is None) == (followed.crossing is None)
    if followed.crossing is not None:
        assert image.crossing.pattern == followed.crossing.pattern
        assert np.max(np.abs(image.crossing.seed - followed.crossing.seed)) < 1e-9
        assert sorted(image.crossing.events) == sorted(followed.crossing.events)


def test_the_trots_split_starts_its_two_sides_as_exact_images(split):
    ex, S, u, u2, d2, A, _ = split
    d = np.array(DIRECTION)
    # as located: symmetric to the continuation's and the differences' accuracy only
    assert 0 < np.max(np.abs(S(u) - u)) < 1e-10
    assert 1e-3 < np.max(np.abs(S(d) + d)) < 1e-2
    # made exact, moved by no more than that
    assert np.array_equal(S(u2), u2) and np.max(np.abs(S(d2) + d2)) <= 1e-15
    assert np.max(np.abs(u2 - u)) < 1e-10 and np.max(np.abs(d2 - d)) < 5e-3
    a = ex.opt.seed_amplitude
    B = _task(2, "trotting", u2 - a * d2, -d2)
    found = mirror_partner(ex, B, [A])
    assert found is not None and found[0].id == A.id and found[1].legs == DIAGONALS
    # before: the two sides' seeds were not images to the pairing tolerance
    B0 = _task(2, "trotting", u - a * d, -d)
    A0 = _task(1, "trotting", u + a * d, d)
    assert np.max(np.abs(S(B0.seed) - np.array(A0.seed))) > 100 * MIRROR_TOL
    assert mirror_partner(ex, B0, [A0]) is None


def test_a_start_no_symmetry_fixes_is_left_as_it_is(split):
    ex, S, u, *_ = split
    d = np.array(DIRECTION)
    moved = u + 0.01 * np.eye(len(u))[2]      # α_LH off the diagonal pair's
    u3, d3 = symmetric_start(ex, "trotting", moved, d)
    assert u3 is moved and d3 is d


@pytest.mark.slow
def test_the_image_of_one_side_is_the_branch_followed_from_the_other(split):
    """The lateral running walk's relabelled image (LH <-> RF, RH <-> LF: the
    diagonal running walk) is the branch followed from the other side's
    seed; its footfall change (onto LH's touch-down section, which the
    relabelling does not map: it moves LH's part) looked for afresh past its
    points is the followed branch's."""
    ex, S, u, u2, d2, A, res_a = split
    a = ex.opt.seed_amplitude
    B = _task(2, "trotting", u2 - a * d2, -d2)
    assert res_a.crossing is not None and res_a.crossing.pattern == "touchdown-RF"
    image = mirror_result(ex, B, A, res_a, S)
    assert "(the image of task 1's branch)" in image.stop_reason
    assert {r.gait_class for r in image.records} == {"running walk, diagonal sequence"}
    _same_branch(image, compute_task(ex, B))


@pytest.mark.slow
def test_the_pacing_image_and_its_crossing_are_the_followed_ones(split):
    """LF <-> RF maps the lateral running walk of trotting onto the diagonal
    one of pacing (S7 Decision 6); the crossing past its end onto
    touchdown-RF maps onto touchdown-LF (S7 Decision 16)."""
    ex, S, u, u2, d2, A, res_a = split
    F = next(s for s in section_symmetries(ex, "pacing") if s.pattern == "trotting")
    P = _task(3, "pacing", F.inverse()(A.seed), F.inverse()(A.tangent))
    found = mirror_partner(ex, P, [A])
    assert found is not None and found[0].id == A.id
    image = mirror_result(ex, P, A, res_a, F)
    assert "(the image of task 1's branch)" in image.stop_reason
    assert image.crossing is not None and image.crossing.pattern == "touchdown-LF"
    _same_branch(image, compute_task(ex, P))
