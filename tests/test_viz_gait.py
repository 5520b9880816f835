"""Gait figures (gaitatlas.viz.gait) and ``gaitatlas show gait``: the drawn
content is checked against the gait itself (event log, metrics, states)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from conftest import assert_bad_result
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from PIL import Image
from scipy.signal import find_peaks
from typer.testing import CliRunner

from gaitatlas.gaits import find_gait
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import model_spec
from gaitatlas.viz import (
    GaitData, Pose, animate_gait, footfall_figure, gait_animation, gait_data, keyframe_times,
    keyframes_figure, leg_angle_figure, leg_colors, register_skeleton, save_figure,
    skeleton_for, spring_path,
)
from gaitatlas.viz.draw import PoseArtists, new_figure
from gaitatlas.viz.skeleton import SKELETONS

HOP = "asymmetric-double-stance"
RUN = "symmetric-single-stance"
GAITS = {
    "hopping in place": (HOP, {"yd": -1.0}, "energy"),
    "forward hopping": (HOP, {"xd": 0.4, "yd": -0.70, "alpha_l": 0.105, "alpha_r": 0.105}, "xd"),
    "running in place": (RUN, {"yd": -1.5}, "energy"),
    "forward running": (RUN, {"xd": 0.6, "yd": -1.016, "alpha_r": 0.208, "alpha_l": 0.201,
                              "alphad_l": -0.395}, "xd"),
}
TROT = "quadruped trot"       # quadruped_aoa, docs/models.md Q6 (periodic as printed)
TOL = 1e-9
# the camera test steps an animation by hand without saving it
pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")


def find_trot():
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.models.quadruped_aoa.named import NAMED_GAITS

    ng = NAMED_GAITS["trot"]
    keys = PoincareMap("quadruped_aoa", ng.pattern, ng.params).keys
    return find_gait("quadruped_aoa", ng.pattern, ng.guess(keys), params=ng.params)


@pytest.fixture(scope="module")
def gaits():
    out = {}
    for name, (pattern, guess, fix) in GAITS.items():
        g = find_gait("biped", pattern, guess, fix=fix)
        assert g.solution.converged, (name, g.solution.reason)
        out[name] = g
    out[TROT] = find_trot()
    assert out[TROT].solution.converged, out[TROT].solution.reason
    return out


@pytest.fixture(scope="module")
def data(gaits):
    """One stride of every gait, simulated once."""
    return {name: gait_data(g) for name, g in gaits.items()}


def event_log_stance(traj, leg, t_end):
    """Stance intervals of ``leg`` in [t0, t_end] straight from the event log."""
    ph = traj.discrete_names.index(f"phase_{leg}")
    start = traj.t[0] if traj.z[0, ph] == 2 else None
    out = []
    for e in traj.events:
        if e.t > t_end + TOL:
            break
        if e.name == f"touchdown_{leg}" and start is None:
            start = e.t
        elif e.name == f"liftoff_{leg}" and start is not None:
            out.append((start, e.t))
            start = None
    if start is not None and start < t_end - TOL:
        out.append((start, t_end))
    return out


def by_gid(ax_or_fig, prefix, kind="lines"):
    arts = []
    axes = ax_or_fig.axes if isinstance(ax_or_fig, Figure) else [ax_or_fig]
    for ax in axes:
        pool = ax.lines if kind == "lines" else ax.patches
        arts += [a for a in pool if (a.get_gid() or "").startswith(prefix)]
    return arts


def merged(intervals, tol=1e-9):
    out = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + tol:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


# --- (a) footfall diagram ---------------------------------------------------

@pytest.mark.parametrize("name", [*GAITS, TROT])
def test_footfall_bars_are_the_event_logs_stance_intervals(data, name):
    d = data[name]
    T, t0 = d.stride_time, d.t0
    fig = footfall_figure(d)
    for leg in d.legs:
        bars = [r for r in by_gid(fig, f"stance_{leg}", "patches") if isinstance(r, Rectangle)]
        assert bars, f"no stance bar for leg {leg}"
        drawn = merged([(r.get_x(), r.get_x() + r.get_width()) for r in bars])
        logged = [((a - t0) / T, (b - t0) / T)
                  for a, b in event_log_stance(d.trajectory, leg, t0 + T)]
        assert len(drawn) == len(logged)
        np.testing.assert_allclose(np.array(drawn), np.array(logged), atol=1e-9)
        # and the stance bars carry the leg's colour; the duty factor is their length
        assert all(to_rgba(r.get_facecolor()) == to_rgba(leg_colors(d.legs, d.spec.name)[leg]) for r in bars)
        assert sum(b - a for a, b in drawn) == pytest.approx(d.metrics.duty_factors[leg], abs=1e-9)


@pytest.mark.parametrize("name", [*GAITS, TROT])
def test_footfall_grf_curves_have_the_gaits_humps_and_carry_body_weight(data, name):
    d = data[name]
    fig = footfall_figure(d)
    stance = {leg: merged([(r.get_x(), r.get_x() + r.get_width())
                           for r in by_gid(fig, f"stance_{leg}", "patches")]) for leg in d.legs}
    for leg in d.legs:
        (line,) = by_gid(fig, f"grf_{leg}")
        x, f = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        assert x[0] == pytest.approx(0.0) and x[-1] == pytest.approx(1.0)
        peaks, _ = find_peaks(np.concatenate([[0.0], f, [0.0]]), prominence=0.01 * f.max())
        assert len(peaks) == d.metrics.humps[leg] >= 1
        # force only in stance (the bars), and positive well inside it
        inside = np.zeros(x.size, bool)
        for a, b in stance[leg]:
            inside |= (x > a + 1e-3) & (x < b - 1e-3)
            mid = (x > a + 0.1 * (b - a)) & (x < b - 0.1 * (b - a))
            assert np.all(f[mid] > 0)
        edge = np.zeros(x.size, bool)
        for a, b in stance[leg]:
            edge |= (x >= a - 1e-9) & (x <= b + 1e-9)
        assert np.all(np.abs(f[~edge]) <= 1e-8)     # (a touch-down at t = T: F = 0 + rounding)
    # the drawn total GRF averages to body weight over the stride (docs/models.md §1)
    (tot,) = by_gid(fig, "grf_total")
    x, f = np.asarray(tot.get_xdata()), np.asarray(tot.get_ydata())
    assert np.trapezoid(f, x) == pytest.approx(1.0, rel=2e-3)


def test_footfall_figure_from_a_trajectory_and_metrics_pair(gaits, data):
    g = gaits["forward running"]
    traj = g.simulate(1, 0.005)
    fig = footfall_figure((traj, g.metrics()))           # model inferred from the names
    (line,) = by_gid(fig, "grf_r")
    assert max(line.get_ydata()) == pytest.approx(
        max(by_gid(footfall_figure(data["forward running"]), "grf_r")[0].get_ydata()), rel=1e-3)


def test_footfall_bars_wrap_around_the_stride_start(gaits):
    """A stride window that starts inside a stance shows that stance at both ends."""
    from gaitatlas.hybrid.trajectory import Trajectory

    g = gaits["forward running"]
    T = g.metrics().stride_time
    tr = g.simulate(2, T / 800)
    a, b = 0.05 * T, 1.05 * T                          # r is in stance at 0.05 T
    k = (tr.t >= a) & (tr.t <= b)
    cut = Trajectory(tr.t[k], tr.y[k], tr.z[k], [e for e in tr.events if a <= e.t <= b],
                     tr.outcome, tr.state_names, tr.discrete_names)
    fig = footfall_figure(cut, model="biped")
    bars = sorted((r.get_x(), r.get_x() + r.get_width())
                  for r in by_gid(fig, "stance_r", "patches"))
    (right,) = [f for f in g.metrics().footfalls if f.leg == "r"]
    assert right.touchdown == pytest.approx(0.0, abs=1e-12)
    lo = right.liftoff
    np.testing.assert_allclose(bars, [(0.0, (lo - a) / T), ((T - a) / T, 1.0)], atol=2e-3)


# --- (b) key-frame strip ----------------------------------------------------

@pytest.mark.parametrize("name,n", [("forward running", 8), ("forward hopping", 5),
                                    ("running in place", 6)])
def test_keyframes_strip_has_n_frames_with_stance_feet_filled(data, name, n):
    d = data[name]
    T, t0 = d.stride_time, d.t0
    fig = keyframes_figure(d, n)
    (ax,) = fig.axes
    trunks = sorted(by_gid(ax, "trunk_"), key=lambda a: int(a.get_gid().split("_")[1]))
    assert len(trunks) == n
    com_x = [a.get_xdata()[0] for a in trunks]
    assert np.all(np.diff(com_x) > 0.3), "frames must run left to right without overlap"
    times = keyframe_times(d, n)
    np.testing.assert_allclose(times, t0 + np.arange(n) * T / n)
    colors = leg_colors(d.legs, d.spec.name)
    y, _ = d.sample(times)
    checked = 0
    for k, t in enumerate(times):
        com = np.array([trunks[k].get_xdata()[0], trunks[k].get_ydata()[0]])
        assert com[1] == pytest.approx(y[k, d.trajectory.state_names.index("y")], abs=1e-3)
        for leg in d.legs:
            ivs = event_log_stance(d.trajectory, leg, t0 + T)
            if any(abs(t - a) < 1e-6 or abs(t - b) < 1e-6 for a, b in ivs):
                continue                                   # on an event: either is right
            in_stance = any(a < t < b for a, b in ivs)
            (foot,) = by_gid(ax, f"foot_{leg}_{k}")
            (spring,) = by_gid(ax, f"leg_{leg}_{k}")
            face = to_rgba(foot.get_markerfacecolor())
            assert (face == to_rgba(colors[leg])) == in_stance
            assert (face == to_rgba("white")) == (not in_stance)
            fx, fy = foot.get_xdata()[0], foot.get_ydata()[0]
            # the spring runs from the COM to the foot
            sx, sy = np.asarray(spring.get_xdata()), np.asarray(spring.get_ydata())
            np.testing.assert_allclose([sx[0], sy[0], sx[-1], sy[-1]], [*com, fx, fy], atol=1e-12)
            length = np.hypot(fx - com[0], fy - com[1])
            if in_stance:
                assert fy == pytest.approx(0.0, abs=1e-12) and length < 1.0
            else:                       # swing foot at COM + (sin a, -cos a), length l0
                a = y[k, d.trajectory.state_names.index(f"alpha_{leg}")]
                np.testing.assert_allclose([fx - com[0], fy - com[1]],
                                           [np.sin(a), -np.cos(a)], atol=1e-3)
            checked += 1
    assert checked >= n


def test_quadruped_keyframes_hang_legs_from_hip_and_shoulder(data):
    d = data[TROT]
    T, t0 = d.stride_time, d.t0
    assert d.legs == ("LH", "RH", "LF", "RF")
    n = 6
    fig = keyframes_figure(d, n)
    (ax,) = fig.axes
    times = keyframe_times(d, n)
    colors = leg_colors(d.legs, d.spec.name)
    p = dict(zip(d.spec.parameter_names, d.p))
    alpha = {leg: p[f"alpha_{leg}"] for leg in d.legs}
    for k, t in enumerate(times):
        (trunk,) = by_gid(ax, f"trunk_{k}")
        hip, shoulder = np.column_stack([trunk.get_xdata(), trunk.get_ydata()])
        assert np.hypot(*(shoulder - hip)) == pytest.approx(p["l_a"])
        for leg in d.legs:
            (spring,) = by_gid(ax, f"leg_{leg}_{k}")
            (foot,) = by_gid(ax, f"foot_{leg}_{k}")
            joint = hip if leg.endswith("H") else shoulder
            np.testing.assert_allclose([spring.get_xdata()[0], spring.get_ydata()[0]], joint,
                                       atol=1e-12)
            ivs = event_log_stance(d.trajectory, leg, t0 + T)
            if any(abs(t - a) < 1e-6 or abs(t - b) < 1e-6 for a, b in ivs):
                continue
            in_stance = any(a < t < b for a, b in ivs)
            face = to_rgba(foot.get_markerfacecolor())
            assert (face == to_rgba(colors[leg])) == in_stance
            f = np.array([foot.get_xdata()[0], foot.get_ydata()[0]])
            if in_stance:
                assert f[1] == 0.0
            else:                      # held at its angle of attack, at rest length
                np.testing.assert_allclose(f - joint, [np.sin(alpha[leg]), -np.cos(alpha[leg])],
                                           atol=1e-12)


def test_spring_coils_widen_under_compression():
    def half_width(length):
        p = spring_path([0.0, 1.0], [0.0, 1.0 - length], 1.0, coils=6, width=0.09)
        return np.max(np.abs(p[:, 0])), len(p)

    w_rest, n_rest = half_width(1.0)
    w_comp, n_comp = half_width(0.7)
    assert w_rest == pytest.approx(0.09)
    assert w_comp > w_rest and n_comp == n_rest == 2 * 6 + 4
    assert half_width(1.3)[0] < w_rest


# --- (c) leg angles ---------------------------------------------------------

@pytest.mark.parametrize("name", ["forward running", "forward hopping"])
def test_leg_angles_stance_dotted_swing_solid_and_equal_to_the_states(gaits, name):
    g = gaits[name]
    d = gait_data(g, strides=2)
    T, t0 = d.stride_time, d.t0
    fig = leg_angle_figure(d, strides=2)
    tr = d.trajectory
    for leg in d.legs:
        ivs = [((a - t0) / T, (b - t0) / T) for a, b in event_log_stance(tr, leg, t0 + 2 * T)]
        st_lines = by_gid(fig, f"angle_{leg}_stance")
        sw_lines = by_gid(fig, f"angle_{leg}_swing")
        assert len(st_lines) == len(ivs) and sw_lines
        assert all(ln.get_linestyle() == ":" for ln in st_lines)
        assert all(ln.get_linestyle() == "-" for ln in sw_lines)
        for ln in st_lines:
            x = ln.get_xdata()
            assert any(a - 1e-9 <= x[0] and x[-1] <= b + 1e-9 for a, b in ivs)
        for ln in sw_lines:
            x = np.asarray(ln.get_xdata())
            assert not any(np.any((x > a + 1e-9) & (x < b - 1e-9)) for a, b in ivs)
        # the drawn curve is the model's leg angle, over the two strides
        xs = np.concatenate([ln.get_xdata() for ln in st_lines + sw_lines])
        ys = np.concatenate([ln.get_ydata() for ln in st_lines + sw_lines])
        assert xs.min() == pytest.approx(0.0) and xs.max() == pytest.approx(2.0)
        ref = np.interp(xs, (tr.t - t0) / T, tr.state(f"alpha_{leg}"))
        np.testing.assert_allclose(ys, ref, atol=1e-6)
        assert len(by_gid(fig, f"rate_{leg}_stance")) == len(st_lines)


# --- (d) animation ----------------------------------------------------------

def test_animation_gif_has_the_requested_frames_and_a_moving_camera(gaits, tmp_path):
    out = tmp_path / "hop.gif"
    animate_gait(gaits["forward hopping"], out, n_frames=7, strides=2, fps=10, dpi=30)
    with Image.open(out) as im:
        assert im.n_frames == 7
        assert im.info["duration"] == pytest.approx(100, abs=10)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hop.gif"], "temp files left"
    anim = gait_animation(gaits["forward hopping"], 7, strides=2)
    ax = anim._fig.axes[0]
    xlims = []
    for k in range(7):
        anim._func(k)
        xlims.append(ax.get_xlim()[0])
    assert np.all(np.diff(xlims) > 0), "the camera follows the forward-moving COM"


def test_animation_refuses_unknown_formats(gaits, tmp_path):
    with pytest.raises(ValueError, match="gif"):
        animate_gait(gaits["hopping in place"], tmp_path / "x.avi", n_frames=3)
    with pytest.raises(ValueError, match="strides"):
        gait_animation(gait_data(gaits["hopping in place"], strides=1), 5, strides=2)


# --- saving, skeletons ------------------------------------------------------

def test_save_is_atomic(data, tmp_path):
    out = tmp_path / "f.png"
    out.write_bytes(b"old")
    fig = footfall_figure(data["hopping in place"])

    def broken(*a, **k):
        raise RuntimeError("disk full")

    fig.savefig = broken
    with pytest.raises(RuntimeError):
        save_figure(fig, out)
    assert out.read_bytes() == b"old" and len(list(tmp_path.iterdir())) == 1
    save_figure(footfall_figure(data["hopping in place"]), out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_models_supply_skeletons(tmp_path):
    spec = model_spec("bouncing_ball")
    with pytest.raises(ParameterError, match="skeleton"):
        skeleton_for(spec)

    @register_skeleton("bouncing_ball")
    def two_leg_trunk(y, z, p):
        n = len(y)
        com = np.column_stack([np.zeros(n), np.ones(n)])
        hip, sh = com - [0.5, 0.0], com + [0.5, 0.0]
        return Pose(com=com, trunk=np.stack([hip, sh], axis=1),
                    joints={"H": hip, "F": sh},
                    feet={"H": hip - [0, 0.9], "F": sh - [0, 1.0]},
                    stance={"H": np.ones(n, bool), "F": np.zeros(n, bool)},
                    rest_length={"H": 1.0, "F": 1.0})

    try:
        assert skeleton_for("bouncing_ball") is skeleton_for(spec) is two_leg_trunk
        pose = skeleton_for(spec)(np.zeros((1, 2)), np.zeros((1, 1)), None)
        ax = new_figure().add_subplot()
        arts = PoseArtists(ax, pose, 0, tag="_0")
        (trunk,) = by_gid(ax, "trunk_0")
        assert list(trunk.get_xdata()) == [-0.5, 0.5] and trunk.get_linewidth() > 0
        (fh,) = by_gid(ax, "foot_H_0")
        (ff,) = by_gid(ax, "foot_F_0")
        assert to_rgba(ff.get_markerfacecolor()) == to_rgba("white")
        assert to_rgba(fh.get_markerfacecolor()) == to_rgba(arts.colors["H"])
    finally:
        SKELETONS.pop("bouncing_ball")


def test_leg_colours_come_from_the_model_declaration():
    from gaitatlas.models import get_model

    declared = get_model("biped").leg_colors
    assert leg_colors(("r", "l"), "biped") == {"r": declared["r"], "l": declared["l"]}
    # without a model (or for legs it does not declare): the palette in leg order
    assert leg_colors(("r", "l")) == {"r": declared["l"], "l": declared["r"]}
    assert leg_colors(("l", "X"), "biped")["X"] == leg_colors(("l", "X"))["X"]


def test_skeletons_come_from_the_model_declarations():
    from gaitatlas.models import get_model

    for name in ("biped", "biped_slip", "quadruped_aoa", "quadruped_headed"):
        m = get_model(name)
        assert m.has_skeleton() and skeleton_for(name) == m.skeleton
    assert not get_model("bouncing_ball").has_skeleton()
    # the headed quadruped draws the headless one's body plus its head and neck
    m = get_model("quadruped_headed")
    spec = m.spec
    y = np.zeros((1, len(spec.state_names)))
    y[0, spec.state_names.index("y")] = 1.0
    z = np.ones((1, len(spec.discrete_names)))
    pose = skeleton_for(m)(y, z, spec.params(None))
    assert set(pose.segments) == {"head"} and not any(pose.stance[leg][0] for leg in pose.legs)
    np.testing.assert_allclose(pose.segments["head"][0, 0], pose.trunk[0, 1])


def test_gait_data_needs_a_model_it_can_tell(gaits):
    traj = gaits["hopping in place"].simulate(1, 0.05)
    d = gait_data(traj)
    assert isinstance(d, GaitData) and d.spec.name == "biped" and d.legs == ("l", "r")
    with pytest.raises(TypeError):
        gait_data(42)


# --- the command line -------------------------------------------------------

def _cli(*args):
    from gaitatlas.cli import app

    return CliRunner().invoke(app, list(args))


HOP_ARGS = ("show", "gait", "biped", "--pattern", HOP, "--state",
            "xd=0.05,yd=-0.70,alpha_l=0.013,alpha_r=0.013", "--fix", "xd")


def test_cli_show_gait_animation_and_frames(tmp_path):
    gif = tmp_path / "a.gif"
    r = _cli(*HOP_ARGS, "--figure", "animation", "--out", str(gif), "--frames", "6",
             "--strides", "1", "--dpi", "30")
    assert r.exit_code == 0, r.stderr
    with Image.open(gif) as im:
        assert im.n_frames == 6
    png = tmp_path / "f.png"
    r = _cli(*HOP_ARGS, "--figure", "frames", "--frames", "4", "--out", str(png), "--dpi", "40")
    assert r.exit_code == 0, r.stderr
    with Image.open(png) as im:
        assert im.format == "PNG"
    for fig in ("footfall", "angles"):
        r = _cli(*HOP_ARGS, "--figure", fig, "--out", str(tmp_path / f"{fig}.svg"))
        assert r.exit_code == 0, r.stderr
        assert (tmp_path / f"{fig}.svg").read_text().lstrip().startswith("<?xml")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "a.gif", "angles.svg", "f.png", "footfall.svg"]


@pytest.mark.parametrize("extra,msg", [
    (("--figure", "bogus", "--out", "x.png"), "--figure"),
    (("--figure", "animation", "--out", "x.png"), ".gif"),
    (("--figure", "footfall", "--out", "x.gif"), ".png"),
    (("--figure", "footfall", "--out", "x.png", "--frames", "3"), "--frames"),
    (("--figure", "footfall", "--out", "x.png", "--strides", "2"), "--strides"),
    (("--figure", "frames", "--out", "x.png", "--frames", "0"), "--frames"),
    (("--figure", "frames", "--out", "nodir/x.png"), "does not exist"),
    (("--out", "x.png", "--param", "k_leg=-3"), "k_leg"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, extra, msg):
    monkeypatch.chdir(tmp_path)
    r = _cli(*HOP_ARGS, *extra)
    assert_bad_result(r, msg)
    assert list(tmp_path.iterdir()) == []


def test_cli_bad_state_and_pattern(tmp_path):
    out = str(tmp_path / "x.png")
    r = _cli("show", "gait", "biped", "-p", "nope", "-s", "yd=-1", "--out", out)
    assert_bad_result(r, "pattern", before={}, root=tmp_path)
    r = _cli("show", "gait", "biped", "-p", HOP, "-s", "yd=fast", "--out", out)
    assert_bad_result(r, "--state", before={}, root=tmp_path)
    r = _cli("show", "gait", "biped", "-p", HOP, "-s", "yd=-20", "--out", out)
    assert r.exit_code == 1 and "nothing written" in r.stderr
    assert list(tmp_path.iterdir()) == []
