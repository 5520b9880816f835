"""Records made as a branch is followed (explorer/follow.py,
``records_as_followed``): the continuation ends at the first invalid point
(once the branch has FOLLOW_PAST_INVALID points, or at its second point when
its first is invalid), and what is stored of the branch (the records up to
the first invalid one, which the stored branch is cut at) is what following
it to its end gave. On the unit circle, whose points are known exactly."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitatlas.continuation import ContinuationOptions, ContinuationProblem, Palc, StopReason, continuation
from gaitatlas.explorer.follow import FOLLOW_PAST_INVALID, records_as_followed, valid_record
from gaitatlas.explorer.options import MAX_RESIDUAL

OPTS = ContinuationOptions(ds=0.05, ds_max=0.05, max_points=60, detect_loop=False)


def circle():
    return ContinuationProblem(lambda u: [u[0] ** 2 + u[1] ** 2 - 1.0], [1.0, 0.0], monitors={"y": 1},
                               jacobian=lambda u: np.array([[2 * u[0], 2 * u[1]]]))


class Explorer:
    """A stand-in explorer: a point's "record" is invalid (too many swing
    oscillations) where its angle on the circle exceeds ``bad_from``."""

    def __init__(self, bad_from: float):
        self.opt = SimpleNamespace(max_swing_oscillations=3)
        self.bad_from = bad_from
        self.calls = 0

    def record(self, ctx, u):
        self.calls += 1
        angle = float(np.arctan2(u[1], u[0]))
        return SimpleNamespace(residual=abs(u @ u - 1.0), swing_oscillations=5 if angle > self.bad_from else 0,
                               angle=angle)


def cut(records, points, opt):
    """The records the explorer keeps: up to the first invalid one (the cut)."""
    out = []
    for u in points:
        r = records[np.asarray(u, float).tobytes()]
        if not valid_record(r, opt):
            break
        out.append(r)
    return out


@pytest.mark.parametrize("bad_from", [0.52, 0.12, 0.9, -1.0])
def test_branch_ends_at_first_invalid_point_with_the_same_kept_records(bad_from):
    full = continuation(circle(), Palc(), OPTS)
    assert full.stop_reason is StopReason.MAX_POINTS and len(full.points) == 60
    ex = Explorer(bad_from)
    prob = circle()
    records = records_as_followed(ex, None, prob)
    short = continuation(prob, Palc(), OPTS)
    del prob.update
    n = len(short.points)
    angles = np.arctan2(full.points[:, 1], full.points[:, 0])
    first_bad = int(np.argmax(angles > bad_from))
    assert short.stop_reason is StopReason.STOPPED
    # the same points, bitwise, as far as it went
    assert np.array_equal(short.points, full.points[:n])
    expected = 2 if first_bad == 0 else max(first_bad + 1, FOLLOW_PAST_INVALID)
    assert n == expected
    assert ex.calls == n          # one record per accepted point, none made twice
    kept_short = cut(records, short.points, ex.opt)
    assert len(kept_short) == first_bad
    assert all(abs(r.angle - a) < 1e-15 for r, a in zip(kept_short, angles[:first_bad]))
    assert all(abs(np.hypot(*u) - 1.0) < 1e-9 for u in short.points)


def test_valid_record_thresholds():
    opt = SimpleNamespace(max_swing_oscillations=3)
    assert valid_record(None, opt)      # a point that cannot be evaluated is skipped, not a cut
    assert valid_record(SimpleNamespace(residual=MAX_RESIDUAL, swing_oscillations=3), opt)
    assert not valid_record(SimpleNamespace(residual=2 * MAX_RESIDUAL, swing_oscillations=0), opt)
    assert not valid_record(SimpleNamespace(residual=0.0, swing_oscillations=4), opt)
    assert not valid_record(SimpleNamespace(residual=float("nan"), swing_oscillations=0), opt)
