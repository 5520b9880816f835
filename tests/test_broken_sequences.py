"""The biped's broken footfall sequences of the default atlas (issue 13 item 4;
docs/models.md §2 Decision 19, M27): the two ends that M24's probe called
"footfall sequence broken", each against an independent check.

Skipping with two swing oscillations (B121/B124 of the default atlas, v
±1.3173, E 6.6975) ends where its corrector stalls: the branch runs within
the monodromy's difference step of the place where the two touch-downs
trade places, so the differences mix the map's two pieces; the gait goes on
(the timed continuation's gaits solve the scipy boundary-value problem with
the pattern's events, and the scipy reference path maps them onto
themselves) to where the touch-downs meet 0.06 past the end, and on past
it in ``symmetric-single-stance``. Bipedal galloping with two swing
oscillations (B97/B101, v ±1.4984, E 6.3929: both legs land and lift off
together, α_l = −α_r) ends where the right stance leg's length touches its
rest length in mid-stance (scipy: the length's peak is 1 at the end); past
it the leg lifts off and its landing would not load it, so no gait with
the flight is born: a physical end."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from conftest import biped_atlas_with

from gaitatlas.models.biped import bvp

pytestmark = pytest.mark.xdist_group("broken_sequences")

#: points of the default atlas (main d6643ed), section keys (xd, yd, alpha_l,
#: alpha_r): the last one at least 0.05 back from the end (KINK_BACK), and the
#: last two; B121, forward skipping with two swing oscillations
#: (symmetric-double-stance), and B97, backward bipedal galloping with two
#: swing oscillations (asymmetric-double-stance)
SKIPPING = ([1.479034806893279, -3.0613178617784014, -0.5625734012614501, 0.5673053765606405],
            [1.5336185618065705, -3.05946222107074, -0.5686937501805832, 0.5711340132434496],
            [1.5336196585613628, -3.059462184213501, -0.5686938739300385, 0.5711340913433822])
GALLOPING = ([-1.7566013096218798, -2.8099258925435473, -0.6252955621473081, 0.6252955620965439],
             [-1.809500884248817, -2.809925892462101, -0.6302080752732626, 0.6302080752570443],
             [-1.8095012477060857, -2.809925892462101, -0.6302081092754485, 0.6302081092592301])


@pytest.fixture(scope="module")
def explorer():
    from gaitatlas.explorer.driver import BranchComputer
    from gaitatlas.explorer.options import ExploreOptions

    return BranchComputer("biped", None, ExploreOptions(energy_max=8.0, speed_max=3.0))


@pytest.fixture(scope="module")
def skipping(explorer):
    from gaitatlas.explorer.timed import crossing_result

    return crossing_result(explorer, "symmetric-double-stance", np.array(SKIPPING), 300)


@pytest.fixture(scope="module")
def galloping(explorer):
    from gaitatlas.explorer.timed import crossing_result

    return crossing_result(explorer, "asymmetric-double-stance", np.array(GALLOPING), 300)


def test_the_skipping_end_is_the_correctors_and_the_gait_goes_on(skipping):
    from gaitatlas.explorer.ends import PROBE_REACH, probe_past_end
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.hybrid.reference import reference_poincare_map

    res = skipping
    assert res is not None and res.kind == "footfall_change" and res.held
    assert sorted(res.turned) == ["touchdown_l", "touchdown_r"]
    first = res.through.pieces[0][0]
    st = first.stride
    assert st.schedule.names == ("liftoff_l", "liftoff_r", "touchdown_r", "touchdown_l")
    end = np.array(SKIPPING[-1])
    pm = PoincareMap("biped", "symmetric-double-stance", rtol=1e-11, atol=1e-11)
    # M24's probe along the secant of the last two points: refused 6.5e-3 past the end ...
    d, out = probe_past_end(pm, end, np.array(SKIPPING[1]))
    assert d == pytest.approx(6.49e-3, abs=1e-4) and out.section_code
    # ... yet the stretch from the end to the change is gaits of the pattern's events:
    # the scipy boundary-value problem (nothing of the engine) and the scipy reference path
    assert np.linalg.norm(first.points[0][:4] - end) < 1e-3
    assert len(first.points) >= 4
    for u in first.points:
        r, drift = bvp.double_stance_half_stride(*u[:4], list(zip(st.schedule.names, u[4:])))
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    for u in first.points[1::2]:
        z, _, _, scode, _ = reference_poincare_map(pm, u[:4])
        assert scode == 0 and np.linalg.norm(z - u[:4]) < 1e-7
    # the change: the touch-downs at one instant, the legs at opposite angles, 0.06 past the end
    at = res.u0
    times = dict(zip(st.schedule.names, at[4:]))
    assert abs(times["touchdown_l"] - times["touchdown_r"]) < 1e-9
    assert abs(at[2] + at[3]) < 1e-8
    r, drift = bvp.double_stance_half_stride(*at[:4], list(zip(st.schedule.names, at[4:])))
    assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    past = np.linalg.norm(at[:4] - end)
    assert PROBE_REACH < past < 0.07
    # pins (this code): where
    assert st.speed(at) == pytest.approx(1.36813, abs=1e-4)
    assert st.energy(at) == pytest.approx(6.78199, abs=1e-4)


def test_past_the_skipping_change_the_gait_runs_in_single_stance(skipping):
    """Beyond the change the right leg's landing belongs to the next half
    stride (§2 Decision 17): ``symmetric-single-stance`` with touch-down l
    just after the section, lift-off l, lift-off r, touch-down l; its gaits
    solve the scipy half stride and conserve energy; it runs to the missed
    lift-off of Decision 17 (v 1.60, E 7.22)."""
    beyond = skipping.through.pieces[1][0]
    st = beyond.stride
    assert st.pmap.pattern.name == "symmetric-single-stance"
    assert st.schedule.names == ("touchdown_l", "liftoff_l", "liftoff_r", "touchdown_l")
    assert len(beyond.points) > 10
    for u in beyond.points[::5]:
        xd, yd, ar, al, ald = u[:5]
        r, drift = bvp.half_stride(xd, yd, al, ar, list(zip(st.schedule.names, u[5:])), ald=ald)
        assert np.max(np.abs(r)) < 1e-8 and drift < 1e-9
    v = [st.speed(u) for u in beyond.points]
    assert v[-1] > v[0]
    assert v[-1] == pytest.approx(1.6016, abs=1e-3)
    assert st.energy(beyond.points[-1]) == pytest.approx(7.2184, abs=1e-3)
    assert "event missed: liftoff_l" in beyond.stop_reason


def _peak_length(pm, z, leg: int):
    """(largest length of leg ``leg`` (0 left, 1 right), its time) over the
    double stance from section state z, integrated by scipy on bvp.rhs (the
    engine only places the feet)."""
    y, d = pm.full_state(z)
    feet = [float(d[2]), float(d[3])]
    sol = solve_ivp(bvp.rhs, (0.0, 1.1), np.array(y, float), method="DOP853", rtol=1e-12, atol=1e-12,
                    args=([True, True], feet), dense_output=True)

    def minus_length(t):
        s = sol.sol(t)
        return -np.hypot(feet[leg] - s[0], s[1])

    ts = np.linspace(0.05, 1.05, 201)
    t0 = ts[np.argmin([minus_length(t) for t in ts])]
    m = minimize_scalar(minus_length, bounds=(t0 - 0.01, t0 + 0.01), method="bounded",
                        options={"xatol": 1e-10})
    return -m.fun, m.x


def test_the_galloping_end_is_a_flight_that_is_not_born(galloping):
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.hybrid.reference import reference_poincare_map

    res = galloping
    assert res is not None and res.kind == "pair_not_born" and res.through is None
    assert res.turned == ["liftoff_r", "touchdown_r"]
    assert "the landing leg is not loaded" in res.what
    pm = PoincareMap("biped", "asymmetric-double-stance", rtol=1e-11, atol=1e-11)
    names = pm.spec.event_names
    end, prev = np.array(GALLOPING[-1]), np.array(GALLOPING[-2])
    # the scipy reference path: from the end both legs lift off together, then land together
    _, _, _, _, log = reference_poincare_map(pm, end)
    assert [names[k] for _, k in log] == ["liftoff_l", "liftoff_r", "touchdown_l", "touchdown_r"]
    t_lift = log[0][0]
    assert t_lift == pytest.approx(1.16677, abs=1e-4) and abs(log[1][0] - t_lift) < 1e-9
    # scipy: each stance leg's length peaks at its rest length at the end, in
    # mid-stance, the two at mirror times of the stance (t_r + t_l = the lift-off) ...
    (pr, tr), (pl, tl) = _peak_length(pm, end, 1), _peak_length(pm, end, 0)
    assert abs(pr - 1.0) < 1e-6 and abs(pl - 1.0) < 1e-6
    assert 0.30 < tr < 0.315 and tr + tl == pytest.approx(t_lift, abs=1e-5)
    # ... and well below it 0.05 back along the branch
    assert _peak_length(pm, np.array(GALLOPING[0]), 1)[0] < 1.0 - 1e-4
    # from just past the end (the M24 secant, 1e-6 on) the right leg lifts off
    # at t 0.308, in mid-stance, and the stride does not reach the section (the COM falls)
    e = (end - prev) / np.linalg.norm(end - prev)
    _, _, status, _, log = reference_poincare_map(pm, end + 1e-6 * e)
    t_lo, k_lo = log[0]
    assert names[k_lo] == "liftoff_r" and abs(t_lo - tr) < 2e-3
    assert names[log[-1][1]] == "fall"


@pytest.fixture(scope="module")
def stored(tmp_path_factory, skipping, galloping):
    """A small atlas holding the two ends' last points as event-driven
    branches, and what the timed stage stores past them (M27)."""
    from gaitatlas.explorer.timed import _store_graze

    ends = (("skipping", "symmetric-double-stance", SKIPPING,
             "footfall sequence broken: the right leg is in the air at the left touch-down, "
             "6.49e-03 past the last point (the pattern's map along the secant of the last "
             "two points, M24; stalled: 10 steps in a row)"),
            ("galloping", "asymmetric-double-stance", GALLOPING,
             "footfall sequence broken: the left leg is in the air at the right touch-down, "
             "4.80e-08 past the last point (the pattern's map along the secant of the last "
             "two points, M24; Newton corrector failed at step 1.4e-07)"))
    a, ex, ids = biped_atlas_with(tmp_path_factory.mktemp("broken") / "a.sqlite", ends,
                                  energy_max=8.0, speed_max=3.0)
    recs = {b.id: b for b in a.branch_records()}
    with a.transaction():
        _store_graze(ex, recs[ids["skipping"]], skipping, {})
        _store_graze(ex, recs[ids["galloping"]], galloping, {})
    yield a, ids
    a.close()


def test_the_stage_stores_the_skipping_crossing_and_the_galloping_reason(stored, skipping):
    from gaitatlas.atlas.store import stop_reason_class
    from gaitatlas.explorer.ends import numerical_end
    from gaitatlas.explorer.timed import UNBORN

    a, ids = stored
    br = {b["id"]: b for b in a.branches()}
    sk, ga = br[ids["skipping"]], br[ids["galloping"]]
    assert stop_reason_class(sk["stop_reason"]) == "goes on past a footfall change"
    assert "the corrector's end, not the gait's" in sk["stop_reason"] and not numerical_end(sk["stop_reason"])
    (bif,) = [f for f in a.bifurcations() if f["kind"] == "footfall_change"]
    stretch = bif["detail"]["held_by"]
    (beyond,) = [b for b in br if bif["id"] in br[b]["from"]]
    assert sorted(bif["branches"]) == sorted([sk["id"], stretch, beyond])
    assert sorted(bif["detail"]["events"]) == ["touchdown_l", "touchdown_r"]
    first = skipping.through.pieces[0][0].points
    assert bif["detail"]["past_end"] == pytest.approx(np.linalg.norm(skipping.u0[:4] - first[0][:4]))
    assert bif["energy"] == pytest.approx(6.78199, abs=1e-4)
    assert br[stretch]["pattern"] == "symmetric-double-stance+times"
    assert br[stretch]["points"] == len(skipping.through.pieces[0][0].points)
    assert br[beyond]["pattern"] == "symmetric-single-stance+times"
    # the galloping end: the physical reason first, the earlier one kept
    assert stop_reason_class(ga["stop_reason"]) == UNBORN
    assert "liftoff_r's guard touches zero" in ga["stop_reason"]
    assert ga["stop_reason"].endswith("Newton corrector failed at step 1.4e-07)")
