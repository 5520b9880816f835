"""quadruped_pairs at finite J (docs/models.md §6 Decisions 5, 7, 8):
bounding in place pitches, the J = inf mirror images part, and the atlas
commands' JSON (event times, folds, J = inf as "inf")."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import assert_bad_result, snapshot

from gaitatlas.gaits import PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models import get_model

MODEL = "quadruped_pairs"
# the figure tests step animations by hand without saving them
pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")


@pytest.mark.parametrize("y0", [1.02, 1.06])
def test_bounding_in_place_at_finite_J_pitches_is_periodic_and_stays_in_place(y0):
    """The family member at J = 2 solves all eight periodicity equations of a
    fresh map (only four symmetric unknowns were solved for), its stride
    length is 0 (not imposed: time-reversal symmetry), the trunk pitches, and
    energy is conserved over the stride to 1e-10."""
    from gaitatlas.models.quadruped_pairs.families import bounding_in_place

    st = bounding_in_place(y0, {"J": 2.0})
    pm = PoincareMap(MODEL, "bounding", {"J": 2.0}, rtol=1e-12, atol=1e-12)
    z = pm.vector(st)
    r = pm(z)
    assert r.outcome.ok
    assert np.max(np.abs(r.z - z)) < 1e-10
    assert abs(r.length) < 1e-9   # imposed (the ninth equation); not by the scan below
    assert st["y"] == y0 and abs(st["phid"]) > 0.1 and abs(st["alpha_H"]) > 1e-3
    tr = pm.trajectory(z, dt_out=0.002)
    mod = pm.model_module
    e = [mod.energy(tr.y[i], tr.z[i], pm.p) for i in range(tr.t.size)]
    assert np.ptp(e) < 1e-10
    names = [ev.name for ev in tr.events]
    assert names.index("touchdown_H") < names.index("liftoff_H") < names.index("touchdown_F")
    m = __import__("gaitatlas").Gait(MODEL, pm.params, "bounding", z).metrics()
    assert get_model(MODEL).classify("bounding", m, st) == "bounding in place"
    assert get_model(MODEL).in_place_side(st) == 0.0


def test_bounding_in_place_tends_to_the_rigid_one_as_J_grows():
    """At J = 1e4 the pitching family member is within 1e-3 of the J = inf one
    (legs vertical, at rest); at J = inf the family is the one-coordinate one."""
    from gaitatlas.models.quadruped_pairs.families import bounding_in_place

    st = bounding_in_place(1.02, {"J": 1e4})
    assert max(abs(v) for k, v in st.items() if k != "y") < 1e-3
    assert bounding_in_place(1.02, {"J": math.inf}) is None


def test_where_bounding_in_place_is_not_reached_explore_is_refused(tmp_path):
    """At J = 1 continuation in 1/J from J = inf at y0 = 1.02 does not reach
    bounding in place (it leaves the two-flight footfalls near J = 1.25):
    one ParameterError, no file."""
    from gaitatlas.explorer import ExploreOptions, explore

    with pytest.raises(ParameterError, match="not reached from J = inf"):
        explore(tmp_path / "j1.sqlite", MODEL, {"J": 1.0}, ExploreOptions(patterns=("bounding",)))
    assert not (tmp_path / "j1.sqlite").exists()


def test_with_the_default_patterns_bounding_is_left_out_where_it_is_not_reached(tmp_path):
    """At J = 1 with the model's default patterns (pronking, bounding) the
    atlas is grown from pronking alone, and its summary says why bounding is
    not in it (the refusal above); asked for alone, bounding is refused."""
    from gaitatlas.explorer import ExploreOptions, explore

    opts = ExploreOptions(energy_max=1.1, max_branches=1, in_place_points=8, scheduled=False)
    with explore(tmp_path / "j1.sqlite", MODEL, {"J": 1.0}, options=opts) as a:
        s = a.summary()
        assert [b["name"] for b in a.branches()] == ["pronking in place (pronking)"]
    assert s["patterns"] == ["pronking"]
    assert list(s["patterns_skipped"]) == ["bounding"]
    assert "not reached from J = inf" in s["patterns_skipped"]["bounding"]
    with explore(tmp_path / "j2.sqlite", MODEL, {"J": 2.0}, options=opts) as a:
        assert a.summary()["patterns_skipped"] == {}
    # a study asking for the defaults keeps the J = 1 atlas on --resume (it is the atlas it asked for)
    from gaitatlas.studies.runner import complete_atlas_summary

    asked = opts.for_model(get_model(MODEL)).as_dict()
    p1 = get_model(MODEL).spec.params_dict(get_model(MODEL).spec.params({"J": 1.0}))
    assert complete_atlas_summary(tmp_path / "j1.sqlite", MODEL, p1, asked) == s
    assert complete_atlas_summary(tmp_path / "j1.sqlite", MODEL, p1, {**asked, "energy_max": 1.2}) is None


def _mirror(pm, z):
    """The J = inf mirror image (fore–aft reflection with time reversal, no
    relabelling): α → −α, α̇ → α̇ (φ → −φ, φ̇ → φ̇)."""
    d = pm.as_dict(z)
    out = dict(d)
    for k in ("alpha_H", "alpha_F", "phi"):
        if k in d:
            out[k] = -d[k]
    return pm.vector(out)


def test_gathered_and_extended_bounds_are_mirror_images_only_at_J_inf():
    """At J = inf the mirror image of a bound with gathered suspension is a
    gait (1e-9) with extended suspension; at J = 4 the gathered bound (found
    from the J = inf one) has a mirror image that is no gait (residual > 1e-3):
    the two branches part."""
    from gaitatlas.gaits.periodic import find_periodic

    model = get_model(MODEL)
    guess = {"xd": 0.6718, "y": 1.4318, "alpha_H": 0.8773, "alphad_H": 0.2058,
             "alpha_F": -0.8773, "alphad_F": 0.2058}
    rigid = PoincareMap(MODEL, "pronking", {"J": math.inf}, rtol=1e-12, atol=1e-12)
    g = find_periodic(rigid, guess, fix="xd", tol=1e-11)
    assert g.converged
    zm = _mirror(rigid, g.z)
    assert np.max(np.abs(rigid.image(zm) - zm)) < 1e-9
    from gaitatlas import Gait

    assert model.classify("pronking", Gait(MODEL, rigid.params, "pronking", zm).metrics(),
                          rigid.as_dict(zm)) == "bounding with extended suspension"
    z = g.z
    pm = None
    for J in (100.0, 20.0, 8.0, 4.0):
        pm = PoincareMap(MODEL, "pronking", {"J": J}, rtol=1e-12, atol=1e-12)
        st = {**rigid.as_dict(z), "phi": 0.0, "phid": 0.0} if z.size == 6 else pm.as_dict(z)
        gj = find_periodic(pm, st, fix="xd", tol=1e-11)
        assert gj.converged, (J, gj.reason)
        z = gj.z
    assert model.classify("pronking", Gait(MODEL, pm.params, "pronking", z).metrics(),
                          pm.as_dict(z)) == "bounding with gathered suspension"
    zm = _mirror(pm, z)
    r = pm(zm)
    assert not r.outcome.ok or np.max(np.abs(r.z - zm)) > 0.5   # measured 1.52 (J = 100: 0.039)


@pytest.fixture(scope="module")
def small_rigid_atlas(tmp_path_factory):
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("pairs") / "inf.sqlite"
    opts = ExploreOptions(patterns=("pronking",), energy_max=1.3, speed_max=1.0, max_points=200,
                          max_points_per_branch=10, max_branches=4, scan_points=60, in_place_points=8,
                          scheduled=False)
    explore(path, MODEL, {"J": math.inf}, options=opts).close()
    return path


def _cli(*args):
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    res = CliRunner().invoke(app, list(args))
    assert res.exit_code == 0, res.output
    return res.output


def test_json_output_is_strict_json_with_J_inf_as_a_string(small_rigid_atlas):
    out = _cli("atlas", "summary", str(small_rigid_atlas), "--json")
    s = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert s["params"]["J"] == "inf"


def test_bifurcations_json_has_event_times_of_the_model(small_rigid_atlas):
    """The first branch point of pronking in place (y0 = 1 + π²/40): the event
    times against the vertical spring–mass hop by hand (both pairs, 2 k_leg):
    touch-down after the fall from y0, stance (π + 2 atan(1/(ω v)))/ω."""
    out = _cli("atlas", "bifurcations", str(small_rigid_atlas), "--json")
    bifs = json.loads(out, parse_constant=lambda c: pytest.fail(c))
    b = min((b for b in bifs if b["kind"] == "branch_point"),
            key=lambda b: abs(b["state"]["y"] - (1 + math.pi ** 2 / 40)))
    assert set(b) >= {"kind", "state", "energy", "event_times", "branches"}
    assert list(b["state"]) == ["xd", "y", "alpha_H", "alphad_H", "alpha_F", "alphad_F"]
    t = b["event_times"]
    assert set(t) == {"t_Htd", "t_Hlo", "t_Ftd", "t_Flo", "t_apex"}
    y0 = b["state"]["y"]
    v = math.sqrt(2 * (y0 - 1))
    w = math.sqrt(2 * 20.0)
    ts = (math.pi + 2 * math.atan(1 / (w * v))) / w
    assert abs(t["t_Htd"] - v) < 1e-8 and abs(t["t_Ftd"] - v) < 1e-8
    assert abs(t["t_Hlo"] - (v + ts)) < 1e-8 and abs(t["t_Flo"] - (v + ts)) < 1e-8
    assert abs(t["t_apex"] - (2 * v + ts)) < 1e-8
    table = _cli("atlas", "bifurcations", str(small_rigid_atlas), "--table", "--kind", "branch_point")
    head, *rows = table.strip().splitlines()
    assert head.split()[-5:] == ["t_Htd", "t_Ftd", "t_Hlo", "t_Flo", "t_apex"]
    row = next(r for r in rows if r.split()[0] == str(b["id"]))
    assert abs(float(row.split()[-1]) - (2 * v + ts)) < 1e-6


def test_branches_json_has_folds_and_stop_reasons(pairs_atlas_path):
    """`atlas branches --json` of an atlas with folds (conftest.pairs_atlas_path:
    the bounds with gathered / extended suspension turn at E 1.5082): every
    branch has the keys, every fold is ``{energy, speed, state}`` with the
    J = inf apex keys, its energy is the apex state's y + xd²/2 (no spring
    energy in flight) and a turning point of the branch (its stored points on
    both sides lie on one side of it in energy)."""
    from gaitatlas.atlas.store import Atlas

    bs = json.loads(_cli("atlas", "branches", str(pairs_atlas_path), "--json"))
    assert bs[0]["name"] == "pronking in place (pronking)"
    folds = 0
    with Atlas.open(pairs_atlas_path) as a:
        stored = a.branches()
        for b, rec in zip(bs, stored):
            assert {"name", "gait_classes", "speed_range", "energy_range", "folds", "stop_reason"} <= set(b)
            assert b["stop_reason"] == rec["stop_reason"] and b["stop_reason"]
            if not b["folds"]:
                continue
            pts = a.points(rec["id"])
            e = np.array([p["energy"] for p in pts])
            for f in b["folds"]:
                folds += 1
                assert set(f) == {"energy", "speed", "state"}
                s = f["state"]
                assert list(s) == ["xd", "y", "alpha_H", "alphad_H", "alpha_F", "alphad_F"]
                assert f["energy"] == pytest.approx(s["y"] + 0.5 * s["xd"] ** 2, abs=1e-12)
                # energy_range holds the located folds, which lie beyond the stored points' energies
                assert b["energy_range"][0] <= f["energy"] <= b["energy_range"][1]
                # the stored points nearest the fold in state, before and after it, are both above
                # (or both below) it in energy
                X = np.array([[p["state"][k] for k in s] for p in pts])
                k = int(np.argmin(np.linalg.norm(X - np.array(list(s.values())), axis=1)))
                nb = [e[i] - f["energy"] for i in (k - 1, k, k + 1) if 0 <= i < len(e)]
                assert all(d >= -1e-9 for d in nb) or all(d <= 1e-9 for d in nb), (f, nb)
    assert folds >= 2, "the atlas of this test must hold folds"


@pytest.fixture(scope="module")
def small_j2_atlas(tmp_path_factory):
    """Bounding in place at J = 2 alone (the arclength task of its pitching family)."""
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("pairs") / "j2.sqlite"
    opts = ExploreOptions(patterns=("bounding",), energy_max=1.3, speed_max=1.0, max_points=200,
                          max_points_per_branch=30, max_branches=1, scheduled=False)
    explore(path, MODEL, {"J": 2.0}, options=opts).close()
    return path


def test_the_j2_atlas_starts_from_pitching_bounding_in_place(small_j2_atlas):
    from gaitatlas.atlas.store import Atlas

    with Atlas.open(small_j2_atlas) as a:
        b = a.branches()[0]
        pts = a.points(b["id"])
    assert b["name"] == "bounding in place"
    assert pts[0]["state"]["y"] == pytest.approx(1.02, abs=1e-12)
    assert all(abs(p["speed"]) < 1e-9 for p in pts)
    assert all(abs(p["state"]["phid"]) > 0.1 for p in pts)
    # E = y + ½ ẋ² + ½ J φ̇² at the apex (no spring energy in flight)
    for p in pts:
        s = p["state"]
        assert p["energy"] == pytest.approx(s["y"] + 0.5 * s["xd"] ** 2 + s["phid"] ** 2, abs=1e-12)


def test_bifurcations_json_at_finite_J_has_the_pitch_keys(small_j2_atlas):
    """Issue 14: at a finite J a bifurcation's apex state has the keys
    ``xd, y, phi, phid, alpha_H, alphad_H, alpha_F, alphad_F`` (at J = inf
    without ``phi, phid``: test_bifurcations_json_has_event_times_of_the_model)
    and the event times of the bound in its order (hind stance, flight, fore
    stance, flight to the apex); its energy is the apex's y + ẋ²/2 + J φ̇²/2."""
    bifs = json.loads(_cli("atlas", "bifurcations", str(small_j2_atlas), "--json"))
    assert bifs
    for b in bifs:
        assert set(b) >= {"kind", "state", "energy", "event_times", "branches"}
        s = b["state"]
        assert list(s) == ["xd", "y", "phi", "phid", "alpha_H", "alphad_H", "alpha_F", "alphad_F"]
        assert b["energy"] == pytest.approx(s["y"] + 0.5 * s["xd"] ** 2 + 0.5 * 2.0 * s["phid"] ** 2, abs=1e-12)
        t = b["event_times"]
        assert 0 < t["t_Htd"] < t["t_Hlo"] < t["t_Ftd"] < t["t_Flo"] < t["t_apex"], t

@pytest.mark.parametrize("view", ["energy-y", "energy-xd", "energy-alpha_F"])
def test_atlas_figure_draws_a_second_atlas_faded_underneath(small_j2_atlas, small_rigid_atlas, view):
    """The literature's diagrams (apex height y0, forward speed xd0 and front
    leg angle alpha_F against energy: the model's atlas views) at J = 2 with
    the J = inf branches faded under it: the faded collections hold exactly
    the J = inf points' (energy, key), the J = 2 ones the J = 2 points',
    opaque."""
    import matplotlib

    matplotlib.use("Agg")
    from gaitatlas.atlas.store import Atlas
    from gaitatlas.viz.atlas import UNDER_ALPHA, atlas_figure

    key = view.split("-", 1)[1]
    assert view in get_model(MODEL).atlas_views
    fig = atlas_figure(small_j2_atlas, view, under=small_rigid_atlas, compression=False)
    ax = fig.axes[0]
    colls = {c.get_gid(): c for c in ax.collections if c.get_gid()}
    for path, prefix, alpha in ((small_rigid_atlas, "under_branch_", UNDER_ALPHA), (small_j2_atlas, "branch_", None)):
        with Atlas.open(path) as a:
            for b in a.branches():
                c = colls[f"{prefix}{b['id']}"]
                assert c.get_alpha() == alpha
                pts = a.points(b["id"])
                ends = np.array([seg[0] for seg in c.get_segments()[::2]] + [c.get_segments()[-1][-1]])
                want = np.array([[p["energy"], p["state"][key]] for p in pts])
                np.testing.assert_allclose(ends, want, atol=1e-12)


def test_show_atlas_under_refuses_another_model(small_j2_atlas, tmp_path):
    from typer.testing import CliRunner

    from gaitatlas.cli import app

    before = snapshot(tmp_path)
    res = CliRunner().invoke(app, ["show", "atlas", str(small_j2_atlas), "--view", "energy-y", "--under",
                                   str(tmp_path / "missing.sqlite"), "--out", str(tmp_path / "f.png")])
    assert assert_bad_result(res, before=before, root=tmp_path).startswith("error: --under")


def test_report_page_data_draws_the_pitching_trunk(small_j2_atlas):
    """The interactive page's data of the J = 2 atlas: the branch named
    bounding in place, and its animation frames' trunk from hip to shoulder,
    of length 2 l_b = 1, tilted (hip and shoulder at different heights)."""
    from gaitatlas.viz.report import anim_frames, render_report, report_data

    d = report_data(small_j2_atlas, every=10, frames=8)
    assert d["meta"]["params"]["J"] == 2.0
    b = d["branches"][0]
    assert b["name"] == "bounding in place"
    tilt = 0.0
    for a in d["anims"].values():
        for hx, hy, sx, sy in anim_frames(a, 8)["trunk"]:
            assert math.hypot(sx - hx, sy - hy) == pytest.approx(1.0, abs=2e-3)
            tilt = max(tilt, abs(sy - hy))
    assert tilt > 0.02
    assert "bounding in place" in render_report(d)


def test_keyframes_and_animation_draw_the_trunk_at_its_pitch():
    """Issue 14's figures at J = 2: the key-frame strip and the animation of
    bounding in place (which pitches) draw the trunk from hip to shoulder,
    2 l_b long, at the trajectory's pitch angle phi at each frame's time
    (1e-9), and the pitch they show is not small (max |phi| > 0.05)."""
    import matplotlib

    matplotlib.use("Agg")
    from gaitatlas import Gait
    from gaitatlas.models.quadruped_pairs.families import bounding_in_place
    from gaitatlas.viz import gait_animation, gait_data, keyframe_times, keyframes_figure

    pm = PoincareMap(MODEL, "bounding", {"J": 2.0}, rtol=1e-12, atol=1e-12)
    d = gait_data(Gait(MODEL, pm.params, "bounding", pm.vector(bounding_in_place(1.06, {"J": 2.0}))))
    iphi = d.trajectory.state_names.index("phi")

    def trunk_angle(line):
        (hx, sx), (hy, sy) = line.get_xdata(), line.get_ydata()
        assert math.hypot(sx - hx, sy - hy) == pytest.approx(1.0, abs=1e-12)   # 2 l_b, l_b = 0.5
        return math.atan2(sy - hy, sx - hx)

    n = 8
    fig = keyframes_figure(d, n)
    (ax,) = fig.axes
    times = keyframe_times(d, n)
    y, _ = d.sample(times)
    drawn = [trunk_angle(next(a for a in ax.lines if a.get_gid() == f"trunk_{k}")) for k in range(n)]
    np.testing.assert_allclose(drawn, y[:, iphi], atol=1e-9)
    assert np.max(np.abs(y[:, iphi])) > 0.05
    anim = gait_animation(d, 6, strides=1)
    (trunk,) = [a for a in anim._fig.axes[0].lines if (a.get_gid() or "").startswith("trunk")]
    ya, _ = d.sample(anim.gaitatlas_times)
    for k in range(6):
        anim._func(k)
        assert trunk_angle(trunk) == pytest.approx(ya[k, iphi], abs=1e-9)
