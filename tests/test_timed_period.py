"""A timed branch that approaches an orbit of infinite period ends there
(docs/models.md M14 item 6) instead of crawling through its point budget."""

from __future__ import annotations

import numpy as np

from gaitatlas.atlas import Atlas
from gaitatlas.gaits.timed import PERIOD_DIVERGES, _period_diverges


def _first_stop(energies, times):
    history = []
    for i, (e, t) in enumerate(zip(energies, times)):
        if not _period_diverges(history, float(e), float(t)).ok:
            return i
    return None


def test_a_homoclinic_approach_ends_the_branch_and_a_slowing_gait_does_not():
    """E − E* = exp(−λT) with T growing along the branch (a homoclinic
    approach, λ = 1): the test fires once T has doubled and E has settled;
    a branch whose stride time grows as fast but whose energy moves with it
    (T = 4 E) never fires, nor does a fixed stride time."""
    t = np.linspace(3.0, 20.0, 400)
    i = _first_stop(0.76 + np.exp(-t), t)
    assert i is not None and t[i] > 6.0
    assert abs(np.exp(-t[i])) < 1e-3      # the energy has settled to 1e-3 there
    e = np.linspace(1.0, 5.0, 400)
    assert _first_stop(e, 4.0 * e) is None
    assert _first_stop(np.full(400, 1.0), np.full(400, 3.0)) is None


def test_a_phase_that_diverges_ends_the_branch_where_the_stride_time_has_not_doubled():
    """M40: a homoclinic approach in the first phase (section → lift-off, τ from 0.5 to
    4.0, E − E* = exp(−5 τ)) behind a fixed flight of 4.2 (the stride time 4.7 → 8.2,
    never doubled): the stride time alone never fires; with the phases it fires once τ
    more than doubled and E settled, naming the lift-off; a phase that grows with the
    energy (τ = E) does not fire."""
    tau = np.linspace(0.5, 4.0, 200)
    energy = 3.0 + np.exp(-5.0 * tau)
    history: list = []
    assert all(_period_diverges(history, float(e), float(t + 4.2)).ok for e, t in zip(energy, tau))
    history, fired = [], None
    for i, (e, t) in enumerate(zip(energy, tau)):
        c = _period_diverges(history, float(e), float(t + 4.2), [t, t + 4.2], ["liftoff_l", "touchdown_r"])
        if not c.ok:
            fired = (i, c.reason)
            break
    assert fired is not None, "the phase test did not fire"
    i, reason = fired
    assert tau[i] > 1.0 and np.exp(-5.0 * tau[i]) < 1e-6 and tau[i] + 4.2 < 2 * 4.7
    assert PERIOD_DIVERGES in reason and "the phase that grew ends at liftoff_l" in reason
    history = []
    assert all(_period_diverges(history, float(t), float(t + 4.2), [t, t + 4.2], ["liftoff_l", "touchdown_r"]).ok
               for t in tau)


def test_skipping_in_place_below_its_graze_ends_at_an_orbit_of_infinite_period(default_atlas_path):
    """In the default biped atlas the two timed branches of skipping in place
    past its graze, and the two halves of skipping in place from the degenerate
    in-place point (docs/models.md M37, §2 Decision 25), end by this rule: the
    stride time more than tripled along each while the energy settled (the
    last 40 points within 1e-4); each pair at one energy."""
    with Atlas.open(default_atlas_path) as a:
        ends = [b for b in a.branches() if b["stop_reason"].find(PERIOD_DIVERGES) >= 0]
        assert len(ends) == 4 and all("skipping in place" in b["name"] for b in ends), \
            [(b["id"], b["name"]) for b in ends]
        last: dict = {}
        for b in ends:
            pts = a.points(b["id"])
            T = [p["stride_time"] for p in pts]
            E = [p["energy"] for p in pts]
            assert T[-1] > 3.0 * T[0], (T[0], T[-1])
            assert max(E[-40:]) - min(E[-40:]) < 1e-4
            last.setdefault(b["stop_reason"].startswith("from the degenerate point"), []).append(E[-1])
    graze, degenerate = last[False], last[True]
    assert len(graze) == len(degenerate) == 2
    assert abs(graze[0] - graze[1]) < 1e-9 and 0.76 < graze[0] < 0.77
    # (one the M16 image of the other since M40: the same energies; followed apart 2.4e-8 apart)
    assert degenerate[0] == degenerate[1] and 0.8455 < degenerate[0] < 0.8462
