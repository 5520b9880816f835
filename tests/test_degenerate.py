"""M37 (§2 Decision 25): the degenerate-point stage starts the skipping family at the
biped's degenerate in-place branch point (E 1.24674, a flight of half a swing period).

Checked against what the stage does not use: the in-place point from the study's root
search (docs/results/skipping_hopping.py, ẏ0 = −π/(2ω)), the compiled event-driven
half-stride map (fixed points, its own footfall order) and the scipy oracle
``models/biped/bvp.py::half_stride`` (an independent integration of the schedule)."""

import json
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "results"))
import skipping_hopping as sh  # noqa: E402

pytestmark = pytest.mark.xdist_group("degenerate")

KEYS = ("xd", "yd", "alpha_l", "alpha_r")


@pytest.fixture(scope="module")
def atlas(tmp_path_factory):
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("degenerate") / "a.sqlite"
    explore(path, "biped", options=ExploreOptions(patterns=("symmetric-double-stance",), energy_max=4.0,
                                                  speed_max=4.0)).close()
    con = sqlite3.connect(path)
    con.row_factory = sqlite3.Row
    yield con
    con.close()


def _degenerate(con, energy=1.24674):
    rows = [r for r in con.execute("SELECT * FROM bifurcations WHERE kind='branch_point'")
            if json.loads(r["detail"] or "{}").get("degenerate")]
    # at E 1.24674 and 3.22066 (flights of 1/2 and 3/2 swing periods)
    assert sorted(round(r["energy"], 4) for r in rows) == [1.2467, 3.2207]
    return next(r for r in rows if abs(r["energy"] - energy) < 1e-4)


def _points(con, bid):
    return [(json.loads(r["state"]), json.loads(r["footfalls"] or "[]"), r["gait_class"], r["speed"], r["energy"])
            for r in con.execute("SELECT * FROM points WHERE branch_id=? ORDER BY idx", (bid,))]


def _skipping(con, bif):
    ids = json.loads(bif["detail"])["branches"]
    names = {b: con.execute("SELECT name FROM branches WHERE id=?", (b,)).fetchone()[0] for b in ids}
    # "hopping in place → skipping, forward, 1 swing osc.": the start reads as hopping in place
    out = [b for b in ids if "skipping, " in names[b]]
    assert len(out) == 2
    return out


def test_the_branch_point_is_the_degenerate_in_place_point(atlas):
    """Stored once, at the in-place point of the study's root search (1e-6), on the
    in-place branch, with the families it starts listed and connected."""
    bif = _degenerate(atlas)
    yd, c = sh.degenerate_bp({})
    s = json.loads(bif["state"])
    assert abs(s["yd"] - yd) < 1e-6 and abs(s["yd"] + np.pi / (2 * sh.DEFAULT_OMEGA)) < 1e-6
    assert max(abs(s["xd"]), abs(s["alpha_l"]), abs(s["alpha_r"])) < 1e-9
    conn = dict(atlas.execute("SELECT branch_id, role FROM connections WHERE bifurcation_id=?", (bif["id"],)).fetchall())
    listed = json.loads(bif["detail"])["branches"]
    assert all(conn[b] == "start" for b in listed)
    on = [b for b, r in conn.items() if r == "on"]
    assert len(on) >= 1
    name = atlas.execute("SELECT name FROM branches WHERE id=?", (on[0],)).fetchone()[0]
    assert name.startswith("hopping in place")


def test_the_skipping_family_starts_there_and_its_gaits_are_gaits(atlas):
    """Both halves (forward, backward: mirror images) start at the point (1e-6), part
    the legs and move; their gaits are fixed points of the event-driven half-stride map
    (1e-9) with the timed schedule's footfalls where the map is smooth, and of the scipy
    oracle (1e-8) all along."""
    from gaitatlas.models.biped.bvp import half_stride

    bif = _degenerate(atlas)
    s0 = json.loads(bif["state"])
    z0 = np.array([s0[k] for k in KEYS])
    pm = sh.pmap(sh.HALF, {})
    from gaitatlas.gaits.shooting import EventSchedule

    for bid in _skipping(atlas, bif):
        P = _points(atlas, bid)
        z = np.array([[p[0][k] for k in KEYS] for p in P])
        assert np.max(np.abs(z[0] - z0)) < 1e-6
        assert abs(z[-1, 2] - z[-1, 3]) > 0.3 and abs(P[-1][3]) > 1.0
        checked = 0
        for st, ff, cls, v, e in P[5::max(1, len(P) // 10)]:
            times = {k[2:]: x for k, x in st.items() if k.startswith("t_")}
            ev = sorted(times.items(), key=lambda kv: kv[1])
            res, drift = half_stride(st["xd"], st["yd"], st["alpha_l"], st["alpha_r"], ev)
            assert np.max(np.abs(res)) < 1e-8 and drift < 1e-8
            if abs(v) < 2.2:
                zz = np.array([st[k] for k in KEYS])
                r = pm(zz)
                assert r.outcome.ok and np.max(np.abs(r.z - zz)) < 1e-9
                sched = EventSchedule.from_map(pm, zz)
                assert sched.names == tuple(n for n, _ in ev)
                checked += 1
        assert checked >= 3


def test_its_footfalls_read_as_skipping(atlas):
    """Past its first point (hopping in place, the start) the family reads as
    4-beat hopping, then skipping (M45: the legs land almost together near the
    in-place point, double support at least single support; from 68 points on
    single support dominates — symmetric-double-stance called all of it skipping
    before): in each half stride the right leg lands before the left one, which ends it
    — relabelled (B8), the next flight's first landing is the other leg's: the lead
    alternates."""
    bif = _degenerate(atlas)
    for bid in _skipping(atlas, bif):
        P = _points(atlas, bid)
        assert P[0][2] == "hopping in place"
        classes = [p[2] for p in P[1:]]
        k = classes.index("skipping")
        assert k > 0 and set(classes[:k]) == {"4-beat hopping"} and set(classes[k:]) == {"skipping"}
        # the boundary from the stored footfalls, counted apart from gaits.classify
        for st, ff, cls, v, e in P[1:]:
            T = atlas.execute("SELECT stride_time FROM points WHERE branch_id=? AND energy=?", (bid, e)).fetchone()[0]
            t = (np.arange(20000) + 0.5) * T / 20000
            n = sum(((t - f["touchdown"]) % T) < ((f["liftoff"] - f["touchdown"]) % T) for f in ff)
            double, single = np.mean(n == 2), np.mean(n == 1)
            if abs(double - single) > 1e-3:
                assert cls == ("4-beat hopping" if double > single else "skipping"), (double, single)
        for st, ff, cls, v, e in P[3:]:
            assert st["t_touchdown_r"] < st["t_touchdown_l"]
            assert st["t_liftoff_l"] < st["t_liftoff_r"]


def test_its_ends_the_left_lift_off_crossing_the_section(atlas):
    """Followed on from the fixture's last point (its energy limit) the family ends at
    v ±3.7394, E 8.1109 where the left lift-off reaches the section (the half stride's
    start) and crosses it backwards (:func:`~gaitatlas.gaits.timed.follow_through`,
    the existing crossing): beyond, the left leg is in the air at the section; the
    two halves end as mirror images."""
    from gaitatlas.gaits.shooting import EventSchedule
    from gaitatlas.gaits.timed import TimedStride, follow_through

    bif = _degenerate(atlas)
    pm = sh.pmap(sh.HALF, {})
    kinds = tuple(pm.spec.event_names.index(n) for n in sh.SKIP_ORDER)
    seen = []
    for bid in _skipping(atlas, bif):
        P = _points(atlas, bid)
        u = lambda s: np.array([s[k] for k in KEYS] + [s["t_" + n] for n in sh.SKIP_ORDER])  # noqa: E731
        u1, u0 = u(P[-1][0]), u(P[-2][0])
        st = TimedStride(pm, EventSchedule(kinds, sh.SKIP_ORDER, u1[4:]))
        pieces = follow_through(st, u1, u1 - u0, energy_max=9.0, speed_max=5.0, max_points=400, ds_max=0.02,
                                max_crossings=1)
        br, cr = pieces[0]
        assert cr is not None and "liftoff_l" in cr.events and cr.at is not None
        end = cr.at                                             # the located crossing
        assert end[4] == pytest.approx(0.0, abs=1e-9)           # t_liftoff_l at the section
        assert br.points[-1][4] > 0                             # the last point before it
        assert abs(st.speed(end)) == pytest.approx(3.7394, abs=2e-3)
        assert st.energy(end) == pytest.approx(8.1109, abs=2e-3)
        seen.append(np.sign(st.speed(end)))
    assert sorted(seen) == [-1.0, 1.0]


def _halves(con, energy, word):
    bif = _degenerate(con, energy)
    ids = json.loads(bif["detail"])["branches"]
    rows = [con.execute("SELECT * FROM branches WHERE id=?", (b,)).fetchone() for b in ids]
    return [r for r in rows if word in r["name"]]


def _saddle(alpha):
    """The double-stance equilibrium below the rest position: the body at rest at x 0
    between feet at ±sin α, its weight borne by the two legs' vertical forces,
    2 k (1/L − 1) y = 1 (the lower root: a saddle); (its height, its energy)."""
    from scipy.optimize import brentq

    from gaitatlas.models.biped.bvp import K

    d = np.sin(alpha)
    y = brentq(lambda y: 2 * K * (1 / np.hypot(d, y) - 1) * y - 1, 1e-6, 0.3)
    return y, y + K * (1 - np.hypot(d, y)) ** 2


def test_two_oscillation_skipping_in_place_ends_at_the_double_stance_saddle(atlas):
    """§2 Decision 27 (M40): the two halves of skipping in place with two swing oscillations
    (from the point at E 3.22066) end as an orbit of infinite period — the double stance
    before the lift-offs lengthens without bound while the energy settles on that of the
    saddle equilibrium of double stance, the body at rest on two splayed legs at y ≈ 0.04
    (checked here from the equilibrium's equation, and along the last gait with the scipy
    oracle: it passes the saddle at rest)."""
    from scipy.integrate import solve_ivp

    from gaitatlas.gaits.timed import PERIOD_DIVERGES
    from gaitatlas.models.biped.bvp import rhs, stance_rate

    halves = _halves(atlas, 3.22066, "skipping in place")
    assert len(halves) == 2
    for br in halves:
        reason = br["stop_reason"]
        assert PERIOD_DIVERGES in reason and "the phase that grew ends at liftoff_" in reason, reason
        P = _points(atlas, br["id"])
        s0, s = P[0][0], P[-1][0]
        assert s["t_liftoff_l"] > 2 * s0["t_liftoff_l"]               # the phase more than doubled
        assert s["t_touchdown_l"] - s["t_liftoff_l"] == pytest.approx(
            s0["t_touchdown_l"] - s0["t_liftoff_l"], abs=1e-3)          # the flight did not
        E = [p[4] for p in P]
        assert max(E[-40:]) - min(E[-40:]) < 1e-5
        e_end = float(reason.split("E → ")[1].split(",")[0])
        assert e_end == pytest.approx(E[-1], abs=1e-7)
        assert abs(s["xd"]) < 1e-9 and abs(s["alpha_l"] + s["alpha_r"]) < 1e-9
        _, e_star = _saddle(abs(s["alpha_r"]))
        assert 0 < e_star - e_end < 5e-5            # just below the saddle's energy
        # the last gait's and the first's double stance, integrated apart from the engine:
        # the last one comes down to 1.2e-3 above the saddle and lingers there (1.1 of its
        # 3.03), the first one stays far above it
        for state, near in ((s, True), (s0, False)):
            y0 = np.cos(state["alpha_r"])
            feet = [y0 * np.tan(state["alpha_l"]), np.sin(state["alpha_r"])]
            q = np.array([0.0, y0, state["xd"], state["yd"], state["alpha_l"], state["alpha_r"], 0.0, 0.0])
            q[6], q[7] = stance_rate(q, feet[0]), stance_rate(q, feet[1])
            sol = solve_ivp(rhs, (0.0, state["t_liftoff_l"]), q, method="DOP853", rtol=1e-11, atol=1e-11,
                            args=([True, True], feet), dense_output=True)
            t = np.linspace(0.0, state["t_liftoff_l"], 4001)
            Y = sol.sol(t)[1]
            assert np.hypot(feet[1] - sol.y[0, -1], sol.y[1, -1]) == pytest.approx(1.0, abs=1e-7)  # lifts off
            if near:
                y_star, _ = _saddle(abs(state["alpha_r"]))
                assert 0 < Y.min() - y_star < 2e-3
                assert np.ptp(t[Y < y_star + 0.01]) > 1.0
            else:
                assert Y.min() > 0.2


def test_mirror_halves_are_stored_as_images_and_solve_the_equations(atlas):
    """M40: of each pair of mirror halves from a degenerate point one is followed and the
    other stored as its M16 image (x → −x: ẋ and the legs' angles change sign, the event
    times stay): as many points, point by point S z (1e-12), and each point a gait — the
    timed equations of its own schedule (1e-9) and the scipy oracle (1e-8)."""
    from gaitatlas.gaits.shooting import EventSchedule
    from gaitatlas.gaits.timed import TimedStride
    from gaitatlas.models.biped.bvp import half_stride

    pm = sh.pmap(sh.HALF, {})
    S = np.array([-1.0, 1.0, -1.0, -1.0])
    images = [r for r in atlas.execute("SELECT * FROM branches") if "(the mirror image of branch " in r["stop_reason"]]
    assert len(images) == 6, [r["name"] for r in images]   # skipping in place, hopping, skipping at each point
    for img in images:
        of = int(img["stop_reason"].split("(the mirror image of branch ")[1].split(")")[0])
        A, B = _points(atlas, of), _points(atlas, img["id"])
        assert len(A) == len(B) > 20
        for a, b in zip(A, B):
            za, zb = np.array([a[0][k] for k in KEYS]), np.array([b[0][k] for k in KEYS])
            assert np.max(np.abs(S * za - zb)) < 1e-12
            assert all(a[0][k] == b[0][k] for k in a[0] if k.startswith("t_"))
        for st, *_ in B[1::max(1, len(B) // 8)]:
            ev = sorted(((k[2:], x) for k, x in st.items() if k.startswith("t_")), key=lambda kv: kv[1])
            names = tuple(n for n, _ in ev)
            kinds = tuple(pm.spec.event_names.index(n) for n in names)
            ts = TimedStride(pm, EventSchedule(kinds, names, np.array([x for _, x in ev])))
            u = np.array([st[k] for k in KEYS] + [x for _, x in ev])
            assert np.max(np.abs(ts.residual(u))) < 1e-9
            res, drift = half_stride(st["xd"], st["yd"], st["alpha_l"], st["alpha_r"], ev)
            assert np.max(np.abs(res)) < 1e-8 and drift < 1e-8
