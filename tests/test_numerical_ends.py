"""A branch that ends in a numerical failure is told apart by the explorer
(docs/models.md M24, issue 13 item 4): the pattern's map probed past the last
point along the secant names the physical reason; a kink keeps the
corrector's words; a kink or broken footfall sequence is crossed by the
timed stage (event times as unknowns) where two events trade places."""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np
import pytest

from gaitatlas.atlas import TaskRecord
from gaitatlas.atlas.store import stop_reason_class
from gaitatlas.explorer.ends import (MAP_GOES_ON, PROBE_REACH, numerical_end, physical_end, probe_past_end,
                                     split_reason)
from gaitatlas.hybrid.status import MODEL_FAILURE, STOPPED, Outcome

PATTERN = "symmetric-double-stance"

#: points of the default atlas's branches (symmetric-double-stance, keys xd, yd,
#: alpha_l, alpha_r): a stretch before the end of backward skipping with one
#: swing oscillation that falls just past it (E 1.0401), of forward skipping that
#: reaches the kink of slow skipping → walking (E 0.98884, v 0.1602) and of slow
#: skipping where the footfall sequence breaks (E 1.1679, v 0.541; §2 Decision 17)
FALL = ([-0.5643668685674891, -0.6967921210158712, -0.8653544910069465, 0.8887559234458176],
        [-0.5643834979743559, -0.6967927174307509, -0.8653551162983388, 0.8887554837372207])
KINK = ([0.1702913531901921, -0.03462762793034327, -0.11556042588519849, 0.2600656613028574],
        [0.17028576237092563, -0.03462811083907645, -0.1155569280270562, 0.26005875793261785])
SLOW_SKIPPING = ([0.5030178176121864, -0.40044544280918465, -0.2404742447343489, 0.2826845526810096],
                 [0.5409756723046486, -0.33460012964950664, -0.258505825902577, 0.26478308591626015])


class _Wall:
    """A map that fails past s* along direction e from z1 (an analytic end)."""

    def __init__(self, z1, e, s_star, outcome):
        self.z1, self.e, self.s, self.bad = np.asarray(z1, float), np.asarray(e, float), s_star, outcome

    def __call__(self, z):
        s = float((np.asarray(z) - self.z1) @ self.e)
        return SimpleNamespace(outcome=self.bad if s > self.s else Outcome(STOPPED, ""))


@pytest.mark.parametrize("s_star", [3.7e-9, 2.345e-4, 0.0317])
def test_the_probe_finds_an_analytic_wall_to_its_tolerance(s_star):
    z0, z1 = np.array([0.0, 1.0, 2.0]), np.array([0.3, 1.4, 2.0])
    e = (z1 - z0) / 0.5
    fell = Outcome(MODEL_FAILURE, "fell (COM hit the ground)", 2, 0)
    d, out = probe_past_end(_Wall(z1, e, s_star, fell), z1, z0)
    assert d is not None and abs(d - s_star) <= 1.1e-12 and out is fell
    reason = physical_end(_Wall(z1, e, s_star, fell), [z0, z1], "stalled: 10 steps in a row")
    assert stop_reason_class(reason) == "fell" and "stalled: 10 steps" in reason
    assert float(re.search(r"ground, ([0-9.e+-]+) past the last point", reason).group(1)) == pytest.approx(s_star, rel=5e-3)


def test_a_map_that_does_not_fail_keeps_the_numerical_reason():
    z0, z1 = np.zeros(2), np.array([1e-3, 0.0])
    m = _Wall(z1, np.array([1.0, 0.0]), 1.01 * PROBE_REACH, Outcome(MODEL_FAILURE, "fell", 2, 0))
    assert probe_past_end(m, z1, z0) == (None, None)
    r = physical_end(m, [z0, z1], "Newton corrector failed at step 1e-07 (no convergence)")
    assert stop_reason_class(r) == "Newton corrector failed" and r.endswith(MAP_GOES_ON)
    assert numerical_end(r) and not numerical_end(r + "; goes on past a footfall change (a, b)")
    # other stop reasons are left as they are
    assert physical_end(m, [z0, z1], "energy reached its upper limit 3") == "energy reached its upper limit 3"


@pytest.mark.parametrize("reason, head, detail", [
    ("fell (COM hit the ground)", "fell", "COM hit the ground"),
    ("footfall sequence broken: the right leg is in the air at the left touch-down",
     "footfall sequence broken", "the right leg is in the air at the left touch-down"),
    ("a swing leg swung over the hip (|alpha| reached pi, B11)", "a swing leg swung over the hip",
     "|alpha| reached pi, B11"),
    ("leg fully compressed", "leg fully compressed", ""),
])
def test_a_failure_reason_splits_into_head_and_detail(reason, head, detail):
    assert split_reason(reason) == (head, detail)


def _explorer():
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions

    return BranchComputer("biped", None, ExploreOptions(patterns=(PATTERN,), energy_max=1.5, speed_max=1.0))


def _follow(ex, stretch):
    from gaitatlas.explorer.follow import compute_task

    a, b = (np.array(x) for x in stretch)
    t = (b - a) / np.linalg.norm(b - a)
    res = compute_task(ex, TaskRecord(1, PATTERN, None, list(a), list(t), "pending", None, "", 1))
    assert res.outcome == "branch" and len(res.points) >= 3
    return res


def _reference(pm, z):
    """(status, model code) of the stride from z by the scipy path (hybrid/reference.py)."""
    from gaitatlas.hybrid.reference import reference_integrate

    y, d = pm.full_state(z)
    stop_event, stop_count = pm.kernel.section_stop(pm.cfg)
    status, code, *_ = reference_integrate(pm.spec, y, d, pm.p, t_max=pm.t_max, rtol=1e-10, atol=1e-10,
                                           stop_event=stop_event, stop_count=stop_count,
                                           max_events=pm.max_events)
    return status, code


def test_a_branch_that_ends_at_a_fall_gets_the_fall_reason():
    """Followed from a stretch before its end, backward skipping ends in the
    corrector's stall; its stop reason names the fall first and keeps the
    stall's words, and the scipy path agrees: the stride from half the
    distance past the last point goes through, from 5 % beyond it the centre
    of mass hits the ground (the biped's FELL)."""
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.models.biped.dynamics import FELL

    ex = _explorer()
    res = _follow(ex, FALL)
    assert stop_reason_class(res.stop_reason) == "fell", res.stop_reason
    assert re.search(r"\((.*; )?(stalled|Newton corrector failed)", res.stop_reason)
    d = float(re.search(r"fell: COM hit the ground, ([0-9.e+-]+) past the last point", res.stop_reason).group(1))
    assert 1e-9 < d < PROBE_REACH
    pm = PoincareMap("biped", PATTERN)
    z1, z0 = res.points[-1], res.points[-2]
    e = (z1 - z0) / np.linalg.norm(z1 - z0)
    assert _reference(pm, z1 + 0.5 * d * e)[0] == STOPPED
    assert _reference(pm, z1 + 1.05 * d * e) == (MODEL_FAILURE, FELL)


def test_a_kink_end_keeps_the_corrector_words():
    """Forward slow skipping → walking ends where its events change within
    1e-6 of the last point (a kink): the map goes on past it, so the stop
    reason stays the corrector's (and says the map does not fail); the scipy
    path runs the strides PROBE_REACH and half of it past the last point."""
    from gaitatlas.gaits import PoincareMap

    ex = _explorer()
    res = _follow(ex, KINK)
    assert stop_reason_class(res.stop_reason) in ("Newton corrector failed", "stalled"), res.stop_reason
    assert MAP_GOES_ON in res.stop_reason and "the events change within" in res.stop_reason
    pm = PoincareMap("biped", PATTERN)
    z1, z0 = res.points[-1], res.points[-2]
    e = (z1 - z0) / np.linalg.norm(z1 - z0)
    for s in (0.5 * PROBE_REACH, PROBE_REACH):
        status, _ = _reference(pm, z1 + s * e)
        assert status == STOPPED


def test_slow_skipping_goes_on_past_its_broken_footfall_sequence():
    """The slow skipping branch with one swing oscillation ends where the
    footfall sequence breaks just past it; the timed stage's crossing
    (explorer/timed.crossing_result) locates where the right and left
    touch-downs trade places — their times equal there, within 5e-3 of the
    end in the section state and at the energy of the end — and goes on in
    symmetric-single-stance to the pulling leg at v 0.663, E 1.2147 (§2
    Decision 17, found by hand there)."""
    from gaitatlas.explorer.timed import crossing_result

    ex = _explorer()
    res = _follow(ex, SLOW_SKIPPING)
    assert stop_reason_class(res.stop_reason) == "footfall sequence broken", res.stop_reason
    cr = crossing_result(ex, PATTERN, res.points, 300)
    assert cr is not None and cr.kind == "footfall_change" and sorted(cr.turned) == ["touchdown_l", "touchdown_r"]
    first, beyond = cr.through.pieces[0][0], cr.through.pieces[1][0]
    st = first.stride
    names = list(st.schedule.names)
    times = cr.u0[st.dim:]
    assert abs(times[names.index("touchdown_l")] - times[names.index("touchdown_r")]) < 1e-9
    assert np.linalg.norm(cr.u0[:st.dim] - res.points[-1]) < 5e-3
    assert cr.start[1] == pytest.approx(ex.context(PATTERN).pmap.energy(res.points[-1]), abs=1e-4)
    assert beyond.stride.pmap.pattern.name == "symmetric-single-stance"
    assert beyond.stride.speed(beyond.points[-1]) == pytest.approx(0.663, abs=1e-3)
    assert beyond.stride.energy(beyond.points[-1]) == pytest.approx(1.2147, abs=1e-4)
    assert "pulling leg" in beyond.stop_reason
    # the gaits beyond are gaits: periodic to the explorer's tolerance
    assert all(r.residual <= 1e-9 for r in cr.through.records[1])
