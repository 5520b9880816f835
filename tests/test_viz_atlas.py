"""Bifurcation diagrams of an atlas (gaitatlas.viz.atlas, ``gaitatlas show atlas``),
checked by content against the stored atlas: one drawn line per branch, one
marker per bifurcation, colours from the gait classes, line widths from the
stored stability flags, coordinates from the stored states."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from conftest import assert_bad_result, snapshot
from matplotlib.colors import to_rgba
from typer.testing import CliRunner

from gaitatlas.atlas import Atlas, AtlasError
from gaitatlas.models import get_model
from gaitatlas.viz.atlas import (
    BIFURCATION_STYLES, EXTRA_COLORS, GAIT_CLASS_COLORS, STABLE_WIDTH, UNSTABLE_WIDTH,
    atlas_figure, class_color, class_colors, compression_isolines, in_place_compression,
    in_place_yd, load_atlas, parse_view, point_compression, segment_styles,
)

HOP = "asymmetric-double-stance"
# one worker builds the module's atlas (make test: -n 2 --dist loadgroup)
pytestmark = pytest.mark.xdist_group("viz_atlas")


@pytest.fixture(scope="module")
def atlas_path(hopping_atlas_path):
    return hopping_atlas_path  # conftest: HOP up to E 2.0, at most 10 branches


@pytest.fixture(scope="module")
def data(atlas_path):
    return load_atlas(atlas_path)


def _by_gid(fig, prefix):
    out = {}
    for ax in fig.axes:
        for art in [*ax.collections, *ax.lines, *ax.texts]:
            gid = art.get_gid()
            if gid and gid.startswith(prefix):
                out[gid] = art
    return out


def test_loaded_data_matches_the_store(atlas_path, data):
    with Atlas.open(atlas_path) as a:
        assert [b["id"] for b in data.branches] == [b["id"] for b in a.branches()]
        for b in data.branches:
            assert b["points"] == a.points(b["id"])
        assert len(data.bifurcations) == len(a.bifurcations())
    # every bifurcation knows where it sits on a branch it is connected to
    for f in data.bifurcations:
        assert f["branch_id"] in [b["id"] for b in data.branches]
        assert 0 <= f["point_idx"] <= len(data.branch(f["branch_id"])["points"]) - 1
    # the test atlas has what the checks below need: several classes, both stabilities
    flags = {p["stable"] for b in data.branches for p in b["points"]}
    assert flags == {True, False}
    assert len(data.gait_classes) >= 3


@pytest.mark.parametrize("view", ["3d", "speed-energy", "xd-yd"])
def test_one_line_per_branch_coloured_by_class_thick_where_stable(data, view):
    fig = atlas_figure(data, view)
    lines = _by_gid(fig, "branch_")
    assert sorted(lines) == sorted(f"branch_{b['id']}" for b in data.branches)
    colors = class_colors(data.gait_classes, data.model)
    for b in data.branches:
        coll = lines[f"branch_{b['id']}"]
        styles = segment_styles(b["points"])
        assert len(styles) == 2 * (len(b["points"]) - 1)
        got_c = coll.get_colors()
        got_w = coll.get_linewidths()
        assert len(got_c) == len(got_w) == len(styles)
        for k, (cls, stable, owner) in enumerate(styles):
            p = b["points"][owner]
            assert (cls, stable) == (p["gait_class"], p["stable"])
            np.testing.assert_allclose(got_c[k], to_rgba(colors[cls]))
            assert got_w[k] == (STABLE_WIDTH if p["stable"] else UNSTABLE_WIDTH)
        # the number of thick half segments is twice the stable points minus the ends
        n_stable = sum(p["stable"] for p in b["points"])
        ends = sum(p["stable"] for p in (b["points"][0], b["points"][-1]))
        assert int(np.sum(np.asarray(got_w) == STABLE_WIDTH)) == 2 * n_stable - ends


def test_branch_segments_pass_through_the_stored_states(data):
    fig = atlas_figure(data, "xd-yd")
    lines = _by_gid(fig, "branch_")
    for b in data.branches:
        segs = lines[f"branch_{b['id']}"].get_segments()
        starts = np.array([s[0] for s in segs[0::2]])
        want = np.array([[p["state"]["xd"], p["state"]["yd"]] for p in b["points"][:-1]])
        np.testing.assert_allclose(starts, want)
        last = b["points"][-1]["state"]
        np.testing.assert_allclose(segs[-1][1], [last["xd"], last["yd"]])


@pytest.mark.parametrize("view", ["3d", "speed-energy"])
def test_one_marker_per_bifurcation_labelled_with_kind_and_id(data, view):
    fig = atlas_figure(data, view)
    markers = _by_gid(fig, "bifurcations_")
    kinds = {f["kind"] for f in data.bifurcations}
    assert set(markers) == {f"bifurcations_{k}" for k in kinds}
    total = sum(len(m.get_offsets()) for m in markers.values())
    assert total == len(data.bifurcations)
    for k in kinds:
        assert len(markers[f"bifurcations_{k}"].get_offsets()) == sum(
            f["kind"] == k for f in data.bifurcations)
    labels = _by_gid(fig, "bif_label_")
    assert len(labels) == len(data.bifurcations)
    for f in data.bifurcations:
        short = BIFURCATION_STYLES[f["kind"]][1]
        assert labels[f"bif_label_{f['id']}"].get_text().strip() == f"{short}{f['id']}"
    if view == "speed-energy":
        for k in kinds:
            want = [[f["speed"], f["energy"]] for f in data.bifurcations if f["kind"] == k]
            np.testing.assert_allclose(markers[f"bifurcations_{k}"].get_offsets(), want)


def test_no_labels_and_filters(data):
    fig = atlas_figure(data, "speed-energy", labels=False)
    assert not _by_gid(fig, "bif_label_")
    fig = atlas_figure(data, "speed-energy", labels=["branch_point"])
    assert sorted(_by_gid(fig, "bif_label_")) == sorted(
        f"bif_label_{f['id']}" for f in data.bifurcations if f["kind"] == "branch_point")
    inplace = [b["id"] for b in data.branches if not b["from"]]   # the scanned in-place branch
    assert inplace
    fig = atlas_figure(data, "speed-energy", branches=inplace)
    assert sorted(_by_gid(fig, "branch_")) == [f"branch_{i}" for i in inplace]
    fig = atlas_figure(data, "3d", classes=["bipedal galloping (leaping)"])
    want = [b["id"] for b in data.branches
            if any(p["gait_class"] == "bipedal galloping (leaping)" for p in b["points"])]
    assert sorted(_by_gid(fig, "branch_")) == sorted(f"branch_{i}" for i in want)
    fig = atlas_figure(data, "3d", patterns=["symmetric-single-stance"])
    assert not _by_gid(fig, "branch_") and not _by_gid(fig, "bifurcations_")


def test_palette_is_fixed_and_covers_the_classifier():
    import inspect

    from gaitatlas.models.biped import classes as classify

    src = (inspect.getsource(classify.classify) + inspect.getsource(classify.walking_class)
           + inspect.getsource(classify.flight_class))
    import re

    names = set(re.findall(r'"([a-z0-9][a-z0-9 ()\-]+)"', src)) - set(
        get_model("biped").gait_layer().patterns) - {"unclassified"}
    declared = get_model("biped").gait_classes
    # the model declares a colour for exactly the classes its classifier names
    assert names and names == set(declared), names ^ set(declared)
    biped = [declared[n] for n in names]
    assert len(set(biped)) == len(biped), "two biped classes share a colour"
    # unknown classes get stable colours independent of order
    assert class_colors(["zz", "aa", "running"], "biped") == class_colors(["running", "aa", "zz"], "biped")
    assert class_colors(["running"], "biped")["running"] == declared["running"]
    assert class_color("running", "biped") == declared["running"]
    # generic code keeps only the generic classes; without the model a class is unknown
    assert set(GAIT_CLASS_COLORS) == {"unclassified"}
    assert class_colors(["running"])["running"] == EXTRA_COLORS[0]
    assert class_colors(["unclassified"], "quadruped_aoa") == {"unclassified": GAIT_CLASS_COLORS["unclassified"]}


def test_in_place_compression_closed_form_against_trajectories(data):
    k = data.params["k_leg"]
    # docs/models.md §2: in-place branches end at full compression
    assert in_place_yd(1.0, k, 1) == pytest.approx(-np.sqrt(k - 2), rel=1e-12)
    assert in_place_yd(1.0, k, 2) == pytest.approx(-np.sqrt(2 * k - 2), rel=1e-12)
    assert in_place_compression(in_place_yd(0.37, k, 2), k, 2) == pytest.approx(0.37)
    # the in-place hopping branch (both legs): drawn isolines are exact there
    b = data.branches[0]
    assert all(abs(p["speed"]) < 1e-9 for p in b["points"])
    for p in b["points"][::11]:
        got = point_compression(data, b, p)
        assert got == pytest.approx(in_place_compression(p["state"]["yd"], k, 2), abs=1e-6)
    iso = compression_isolines(data)
    assert {line["legs"] for line in iso} == {2}   # this atlas hops in place on both legs
    fig = atlas_figure(data, "xd-yd")
    drawn = _by_gid(fig, "compression_2_")
    lines = {g: a for g, a in drawn.items() if not g.startswith("compression_label")}
    assert len(lines) == len(iso)
    for line in iso:
        art = _by_gid(fig, f"compression_{line['legs']}_{line['level']:.1f}")[
            f"compression_{line['legs']}_{line['level']:.1f}"]
        np.testing.assert_allclose(art.get_ydata(), [line["yd"]] * 2)
    assert not _by_gid(atlas_figure(data, "xd-yd", compression=False), "compression_")


def test_views_parse_and_reject(data):
    assert parse_view("3d", data) == get_model("biped").default_view_3d == ("yd", "xd", "alpha_r")
    with pytest.raises(ValueError, match="atlas"):
        parse_view("3d")
    assert parse_view("speed-energy", data) == ("speed", "energy")
    assert parse_view("alpha_l-alpha_r-energy", data) == ("alpha_l", "alpha_r", "energy")
    for bad in ("speed", "a-b-c-d", "xd-xd", "xd-nothing", "-yd"):
        with pytest.raises(ValueError):
            parse_view(bad, data)
    fig = atlas_figure(data, "energy-max_compression")
    assert len(_by_gid(fig, "branch_")) == len(data.branches)
    # axis labels: the model's own keys from its declaration, the generic ones from viz
    fig = atlas_figure(data, "alpha_r-energy", compression=False)
    ax = fig.axes[0]
    assert ax.get_xlabel() == get_model("biped").key_labels["alpha_r"] == r"$\alpha_r$"
    assert ax.get_ylabel() == "energy E [M g l0]"


def test_bad_files(tmp_path):
    with pytest.raises(AtlasError, match="does not exist"):
        load_atlas(tmp_path / "missing.sqlite")
    junk = tmp_path / "junk.sqlite"
    junk.write_text("not a database")
    with pytest.raises(AtlasError):
        load_atlas(junk)


# --- CLI -----------------------------------------------------------------------

def _app():
    from gaitatlas.cli import app

    return app


def test_cli_show_atlas_writes_the_figure(atlas_path, tmp_path):
    out = tmp_path / "atlas.png"
    r = CliRunner().invoke(_app(), ["show", "atlas", str(atlas_path), "--view", "speed-energy",
                                    "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert out.stat().st_size > 10_000
    assert "wrote" in r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["atlas.png"]  # no temp file left
    r = CliRunner().invoke(_app(), ["show", "atlas", str(atlas_path), "--out", str(tmp_path / "a.svg"),
                                    "--no-labels", "--no-compression", "--pattern", HOP])
    assert r.exit_code == 0, r.output
    # show gait is still there
    r = CliRunner().invoke(_app(), ["show", "gait", "--help"])
    assert r.exit_code == 0


@pytest.mark.parametrize("args, msg", [
    (["{missing}", "--out", "{out}/a.png"], "does not exist"),
    (["{junk}", "--out", "{out}/a.png"], "not a gaitatlas atlas"),
    (["{atlas}", "--view", "xd-foo", "--out", "{out}/a.png"], "unknown key"),
    (["{atlas}", "--out", "{out}/a.gif"], ".png"),
    (["{atlas}", "--out", "{out}/nodir/a.png"], "does not exist"),
    (["{atlas}", "--pattern", "symmetric-single-stance", "--out", "{out}/a.png"], "not in this atlas"),
])
def test_cli_show_atlas_bad_input(atlas_path, tmp_path, args, msg):
    junk = tmp_path / "junk.sqlite"
    junk.write_text("x")
    fill = dict(missing=tmp_path / "missing.sqlite", junk=junk, atlas=atlas_path, out=tmp_path)
    before = snapshot(tmp_path)
    r = CliRunner().invoke(_app(), ["show", "atlas", *[a.format(**fill) for a in args]])
    assert_bad_result(r, msg, before=before, root=tmp_path)
