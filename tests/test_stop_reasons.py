"""`atlas summary` counts the branches' stop reasons by kind (atlas/store.py)."""

from __future__ import annotations

import pytest

from gaitatlas.atlas import Atlas
from gaitatlas.atlas.store import stop_reason_class, stop_reason_counts


@pytest.mark.parametrize("reason, kind", [
    ("Newton corrector failed at step 1.931e-07 (no convergence in 15 iterations)",
     "Newton corrector failed"),
    ("energy reached its upper limit 3", "energy reached its upper limit"),
    ("stalled: 10 steps in a row below 0.0001 ds_max", "stalled"),
    ("rejoins branch 22 (from here on it would run along it)", "rejoins branch"),
    ("periodicity residual 1.3e-09 > 1e-09 (the section's placement)", "periodicity residual"),
    ("footfall sequence broken (a missed or extra event): a -> b", "footfall sequence broken"),
    ("Newton corrector failed at step 1.8e-07 (…); goes on past a footfall change (liftoff_l, "
     "touchdown_r) as asymmetric-single-stance", "goes on past a footfall change"),
    # the explorer went on past the end: counted by how, not by the corrector's words (M26, M14)
    ("Newton corrector failed at step 1.6e-07 (…); the map does not fail within 0.05 past the last "
     "point (M24); the gait goes on past the end (…) as branch 43 (stored before) (M26, bifurcation 539)",
     "goes on past a nonsmooth end"),
    ("stalled: 10 steps in a row below 0.001 ds_max (…); there touchdown_l turns at zero (a landing "
     "graze 500): continued with event times as unknowns as branch 149",
     "continued with event times as unknowns"),
    ("", "unknown"),
])
def test_a_stop_reason_loses_its_numbers_and_details(reason, kind):
    assert stop_reason_class(reason) == kind


def test_counts_are_sorted_by_frequency():
    c = stop_reason_counts(["rejoins branch 3", "energy limit 3", "rejoins branch 7 (x)"])
    assert list(c.items()) == [("rejoins branch", 2), ("energy limit", 1)]


def test_summary_counts_every_branch_once(tmp_path):
    path = tmp_path / "a.sqlite"
    with Atlas.create(path, "biped", "1", {"k_leg": 20.0}, {}) as a:
        from gaitatlas.atlas import BranchRecord

        with a.transaction():
            for i, reason in enumerate(["energy limit 3", "rejoins branch 1", "rejoins branch 2"]):
                a.add_branch(BranchRecord("p", f"b{i}", ("xd",), reason), [])
        s = a.summary()
    assert s["stop_reasons"] == {"rejoins branch": 2, "energy limit": 1}
    assert sum(s["stop_reasons"].values()) == s["branches"]
