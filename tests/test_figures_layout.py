"""What the demo's figures show whole: every bifurcation kind the store
holds has a style of its own (no "?: other" in a legend), no text runs off a
figure's edge, and the key frames and the animation contain every frame's
body and feet (a swing foot below the ground line, a long flight's apex)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.atlas import Atlas, AtlasError, BifurcationRecord
from gaitatlas.atlas.store import BIFURCATION_KINDS
from gaitatlas.gaits import find_gait
from gaitatlas.viz import gait_animation, gait_data, keyframes_figure
from gaitatlas.viz.atlas import BIFURCATION_STYLES, atlas_figure
from gaitatlas.viz.draw import outside_figure
from gaitatlas.viz.gait import animation_times
from gaitatlas.viz.report import PLOTLY_SYMBOLS_2D, PLOTLY_SYMBOLS_3D

RUN = "symmetric-single-stance"
# the animation is stepped by hand without saving it
pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")


def test_every_bifurcation_kind_the_store_holds_has_a_style_of_its_own():
    for styles in (BIFURCATION_STYLES, PLOTLY_SYMBOLS_2D, PLOTLY_SYMBOLS_3D):
        assert [k for k in BIFURCATION_KINDS if k not in styles] == []
        assert set(styles) == set(BIFURCATION_KINDS)        # none styled that the store cannot hold
    for i in (0, 1, 2):   # markers, short labels and names tell the kinds apart
        assert len({v[i] for v in BIFURCATION_STYLES.values()}) == len(BIFURCATION_KINDS)
    assert "?" not in {v[1] for v in BIFURCATION_STYLES.values()}
    for symbols in (PLOTLY_SYMBOLS_2D, PLOTLY_SYMBOLS_3D):
        assert len(set(symbols.values())) == len(BIFURCATION_KINDS)


def test_the_store_refuses_a_kind_it_does_not_list(tmp_path):
    with Atlas.create(tmp_path / "a.sqlite", "biped", "1", {}, {}) as a:
        with pytest.raises(AtlasError, match="'hopf' is not one of"):
            with a.transaction():
                a.add_bifurcation(BifurcationRecord("hopf", "p", {"xd": 0.0}, 1.0, 0.0))
        assert a.bifurcations() == []


@pytest.fixture(scope="module")
def every_kind(hopping_atlas_path, tmp_path_factory):
    """The session's small atlas with a bifurcation of every kind the store
    holds added on its first branch (at its points: drawn in both views)."""
    import shutil

    path = tmp_path_factory.mktemp("kinds") / "a.sqlite"
    shutil.copy(hopping_atlas_path, path)
    with Atlas.open(path, writable=True) as a:
        b = a.branches()[0]
        pts = a.points(b["id"])
        with a.transaction():
            for k, kind in enumerate(BIFURCATION_KINDS):
                p = pts[(k * 3) % len(pts)]
                bid = a.add_bifurcation(BifurcationRecord(kind, b["pattern"], p["state"], p["energy"], p["speed"],
                                                          branch_id=b["id"], point_idx=float(p["idx"])))
                a.connect(bid, b["id"], "on")
    return path


@pytest.mark.parametrize("view", ["3d", "speed-energy"])
def test_the_atlas_legend_names_every_kind_and_no_text_leaves_the_figure(every_kind, view):
    fig = atlas_figure(every_kind, view=view)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    for kind, (_, short, name) in BIFURCATION_STYLES.items():
        assert texts.count(f"{short}: {name}") == 1, kind
    assert not [t for t in texts if t.startswith("?")]
    # the longest names (the landing graze's) widen the figure instead of being cut
    assert [getattr(a, "get_text", lambda: "legend")() for a in outside_figure(fig)] == []
    w = fig.get_figwidth()
    assert w > (9.4 if view == "3d" else 9.2)
    legend = fig.legends[0].get_window_extent(fig.canvas.get_renderer())
    assert legend.x1 <= fig.bbox.width
    # (the check itself: at the size the figure had, and keeps when given one, the legend runs off its edge)
    fixed = atlas_figure(every_kind, view=view, figsize=(9.4, 6.6) if view == "3d" else (9.2, 5.8))
    assert fixed.legends[0] in outside_figure(fixed)


@pytest.fixture(scope="module")
def running_in_place():
    """Running in place at ẏ −1.5: flights to y 2.1, the swing foot 0.39 below the ground line."""
    g = find_gait("biped", RUN, {"yd": -1.5}, fix="energy")
    assert g.solution.converged, g.solution.reason
    return g


@pytest.mark.parametrize("n", [16, 40])   # 40: a long strip at a small scale (the disc is large in l0)
def test_the_key_frames_contain_every_frame_and_their_time_labels(running_in_place, n):
    fig = keyframes_figure(running_in_place, n)
    ax = fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    r = fig.canvas.get_renderer()
    fig.canvas.draw()
    inside = ax.get_window_extent(r)
    feet = []
    for line in ax.get_lines():
        gid = line.get_gid() or ""
        if gid.startswith(("foot_", "trunk_", "leg_")):
            x, y = map(np.asarray, line.get_data())
            assert np.all((x > x0) & (x < x1) & (y > y0) & (y < y1)), gid
            ext = line.get_window_extent(r)   # with the marker's size
            assert inside.x0 <= ext.x0 and ext.x1 <= inside.x1 and inside.y0 <= ext.y0 and ext.y1 <= inside.y1, gid
            if gid.startswith("foot_"):
                feet.append(float(y.min()))
    assert min(feet) < -0.3            # (the premise: a swing foot well below the ground line)
    labels = [t for t in ax.texts if (t.get_gid() or "").startswith("time_")]
    assert len(labels) == n and all(t.get_position()[1] < min(feet) for t in labels)
    assert outside_figure(fig) == []


def test_the_animation_limits_contain_every_frames_body_and_feet(running_in_place):
    anim = gait_animation(running_in_place, 30, strides=2)
    data = gait_data(running_in_place, strides=2)
    pts = data.pose(animation_times(data, 30, 2)).points()
    assert pts[..., 1].max() > 2.0 and pts[..., 1].min() < -0.3     # the premise
    ax = anim._fig.axes[0]
    for k in range(30):
        anim._func(k)
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        p = pts[k]
        assert np.all((p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1)), k
    # a model wider than the asked view: the view widens to it
    narrow = gait_animation(running_in_place, 5, strides=1, view_width=0.5)
    ax = narrow._fig.axes[0]
    for k in range(5):
        narrow._func(k)
        x0, x1 = ax.get_xlim()
        p = data.pose(animation_times(data, 5, 1)).points()[k]
        assert np.all((p[:, 0] > x0) & (p[:, 0] < x1)), k
