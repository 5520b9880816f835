"""The tutorial model ``hopper`` (docs/new-model.md): a plug-in added inside its
own package only, checked as the tutorial checks it, then explored, drawn and
reported through the generic layers.

- the tutorial's code blocks are the package's real files;
- the compiled stride map agrees with the ``solve_ivp`` oracle and conserves
  energy; the stride mean of the vertical GRF is one body weight;
- hopping in place has branch points where the flight time 2|ẏ0| is an odd
  multiple of half the swing period, ẏ0 = −nπ/(2ω) (P9), and the forward
  hops that leave the first one keep that ẏ0 exactly;
- a small atlas explores, a gait of it draws and the report writes.
"""

from __future__ import annotations

import json
import math
import re
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from gaitatlas.gaits.gait import Gait, find_gait
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.gaits.scan import scan_in_place
from gaitatlas.hybrid.reference import reference_poincare_map
from gaitatlas.models import get_model, model_names

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "new-model.md"
OMEGA = math.sqrt(5.0)
#: the first branch point of hopping in place: the flight lasts half a swing period
YD_HALF_SWING = -math.pi / (2 * OMEGA)


def tutorial_blocks() -> list[tuple[str, str, str]]:
    """(tag, path, code) of every fenced code block of the tutorial whose first
    line is ``# file: PATH`` (a part of the file; the parts together are the
    whole file) or ``# from: PATH`` (an excerpt)."""
    text = TUTORIAL.read_text(encoding="utf-8")
    out = []
    for body in re.findall(r"^```[a-z]*\n(.*?)^```", text, re.S | re.M):
        first, _, rest = body.partition("\n")
        m = re.fullmatch(r"# (file|from): (\S+)", first.strip())
        if m:
            out.append((m.group(1), m.group(2), rest))
    return out


def untagged_blocks(lang: str) -> list[str]:
    """The tutorial's fenced ``lang`` blocks that are no file of the package
    (the test below runs or reads each of them)."""
    text = TUTORIAL.read_text(encoding="utf-8")
    return [b for b in re.findall(rf"^```{lang}\n(.*?)^```", text, re.S | re.M)
            if not re.match(r"# (file|from): ", b)]


def test_tutorial_code_is_the_package_code():
    blocks = tutorial_blocks()
    files = {}
    for tag, path, code in blocks:
        source = (ROOT / path).read_text(encoding="utf-8")
        assert code in source, f"a block of {path} in docs/new-model.md differs from the file"
        if tag == "file":
            files.setdefault(path, []).append(code)
    # every file of the package is shown in full, in order, but the generated
    # Jacobians (their generator is shown)
    package = sorted(str(p.relative_to(ROOT)) for p in
                     (ROOT / "src/gaitatlas/models/hopper").glob("*.py")
                     if p.name != "jacobians.py")
    assert sorted(files) == package
    for path, parts in files.items():
        assert "".join(parts) == (ROOT / path).read_text(encoding="utf-8"), path


def test_the_model_is_registered_from_its_package():
    model = get_model("hopper")
    assert "hopper" in model_names()
    assert model.spec.name == "hopper" and model.legs == ("leg",)
    assert model.spec.parameter_names == ("k_leg", "omega_swing")
    assert model.spec.params()[1] == pytest.approx(OMEGA)
    assert model.gait_layer().get(None).keys == ("xd", "yd", "alpha_leg")


@pytest.fixture(scope="module")
def hop():
    return PoincareMap("hopper", "hop")


def test_stride_map_agrees_with_the_scipy_oracle_and_conserves_energy(hop):
    for z in ([0.0, -1.0, 0.0], [0.3, -1.0, 0.1], [-0.2, -2.0, -0.15], [0.5, -0.6, 0.3]):
        z = np.array(z)
        r = hop(z)
        assert r.outcome.ok, r.outcome.reason
        z_ref, t_ref, status, scode, log = reference_poincare_map(hop, z)
        names = [hop.spec.event_names[k] for _, k in log]
        assert names == ["liftoff_leg", "touchdown_leg"]
        np.testing.assert_allclose(r.z, z_ref, rtol=0, atol=1e-8)
        assert r.time == pytest.approx(t_ref, abs=1e-8)
        # the energy at the next touch-down is the energy at this one
        assert hop.energy(r.z) == pytest.approx(hop.energy(z), abs=1e-8)


def test_arming_graze_and_failures_agree_with_the_oracle():
    """P3–P6 off the section: an unarmed leg below the ground is armed when its
    foot rises through it, lands, lifts off, passes the ground as a graze (the
    trunk moves away from the foot) and, unarmed below the ground, lets the
    trunk fall; a second start hops twice. Both integrators see the same
    events at the same times and end in the same state; energy is conserved."""
    from gaitatlas.hybrid.reference import reference_integrate
    from gaitatlas.hybrid.simulate import simulate

    model = get_model("hopper")
    spec, p = model.spec, model.spec.params()
    runs = {(0.0, 0.9, 0.3, 1.0, 0.0, 0.5): ["arm", "touchdown", "liftoff", "touchdown", "fall"],
            (0.0, 0.95, 0.2, 0.8, -0.1, 0.3): ["arm", "touchdown", "liftoff", "touchdown", "liftoff"]}
    for y0, expected in runs.items():
        z0 = [0.0, 0.0, 0.0, 0.0]          # unarmed, no section stop
        tr = simulate(spec, y0, z0, p, t_max=5.0, dt_out=0.01, section=model.gait_layer().section_module)
        assert [e.name.replace("_leg", "") for e in tr.events] == expected
        status, code, t, y, z, log = reference_integrate(spec, y0, z0, p, t_max=5.0)
        assert [spec.event_names[k] for _, k in log] == [e.name for e in tr.events]
        np.testing.assert_allclose([t for t, _ in log], [e.t for e in tr.events], atol=1e-8)
        np.testing.assert_allclose(y, tr.y[-1], atol=1e-8)
        energy = [model.module.energy(tr.y[i], tr.z[i], p) for i in range(tr.t.size)]
        assert np.ptp(energy) < 1e-8
        phases = [e.z[spec.discrete_names.index("phase_leg")] for e in tr.events]
        # arming arms, a touch-down that loads starts a stance, a lift-off arms
        assert phases[:3] == [1.0, 2.0, 1.0]
        if expected[-1] == "fall":
            assert phases[3] == 0.0 and tr.outcome.reason == "fell (COM hit the ground)"
        else:
            assert phases[3] == 2.0
    # hopping in place beyond ẏ0 = −√(k − 2) compresses the leg fully
    r = PoincareMap("hopper", "hop")(np.array([0.0, -4.3, 0.0]))
    assert r.outcome.reason == "leg fully compressed"


def test_in_place_hop_and_its_checks(hop):
    g = Gait("hopper", hop.params, "hop", np.array([0.0, -1.0, 0.0]))
    m = g.metrics()
    # flight 2|ẏ0| = 2 plus the stance of a vertical spring-mass: it oscillates
    # at √k about y = 1 − 1/k and lands 1/k above that with speed 1
    w, u = math.sqrt(20.0), 1 / 20.0
    stance = (math.pi + 2 * math.asin(u / math.hypot(u, 1 / w))) / w
    assert m.stride_time == pytest.approx(2.0 + stance, abs=1e-9)
    assert m.footfalls[0].liftoff == pytest.approx(stance, abs=1e-9)
    assert m.energy == pytest.approx(1.5, abs=1e-12)
    assert m.energy_drift < 1e-8
    assert m.mean_vertical_grf == pytest.approx(1.0, abs=1e-6)
    assert [f.leg for f in m.footfalls] == ["leg"] and m.footfalls[0].touchdown == 0.0
    assert get_model("hopper").classify("hop", m) == "hopping in place"


def test_scan_crossings_use_the_monodromies_of_their_root_search(monkeypatch):
    """M23: every monodromy of an in-place scan is one value of the key's (the grid,
    the halvings, Brent's trials): a located crossing's eigenvector comes from the
    block its last trial computed, and equals the one of a fresh monodromy there."""
    from gaitatlas.gaits import scan as scan_module

    keys = []
    block = scan_module._odd_block

    def counted(pmap, yd0, step, key="yd"):
        keys.append(float(yd0))
        return block(pmap, yd0, step, key)

    monkeypatch.setattr(scan_module, "_odd_block", counted)
    scan = scan_in_place("hopper", "hop", points=60)
    assert len(scan.crossings) >= 4 and len(keys) == len(set(keys))
    pmap = PoincareMap("hopper", "hop", rtol=1e-12, atol=1e-12)
    for c in scan.crossings:
        assert c.yd0 in keys
        w, V = np.linalg.eig(block(pmap, c.yd0, scan.fd_step, scan.key))
        j = int(np.argmin(np.abs(w - c.multiplier)))
        assert w[j] == c.eigenvalue
        v = np.real(V[:, j]) / np.linalg.norm(np.real(V[:, j]))
        v = v if v[np.argmax(np.abs(v))] > 0 else -v
        assert list(c.eigenvector.values()) == pytest.approx(v, abs=1e-14)


def test_branch_points_of_hopping_in_place_are_odd_half_swing_periods():
    scan = scan_in_place("hopper", "hop", points=200)
    # one spring takes all the energy 1 + ẏ0²/2 at full compression: ½ k = 1 + ẏ0²/2
    assert scan.end_yd0 == pytest.approx(-math.sqrt(20.0 - 2.0), abs=1e-4)
    assert "compressed" in scan.end_reason
    plus = [c.yd0 for c in scan.crossings if c.multiplier == 1]
    minus = [c.yd0 for c in scan.crossings if c.multiplier == -1]
    # n = 1, 3, 5 fit before full compression; at each a +1 and a −1 cross together
    for n in (1, 3, 5):
        yd_n = n * YD_HALF_SWING
        assert min(abs(y - yd_n) for y in plus) < 2e-5 * n, n
        assert min(abs(y - yd_n) for y in minus) < 2e-5 * n, n
    assert min(abs(y - YD_HALF_SWING) for y in plus) < 1e-6
    # even multiples are no branch points
    for n in (2, 4, 6):
        assert min(abs(y - n * YD_HALF_SWING) for y in plus) > 1e-2, n
    # the forward hop leaving n = 1 has ẋ and α of one sign
    first = min(scan.crossings, key=lambda c: abs(c.yd0 - YD_HALF_SWING) + (c.multiplier != 1))
    assert first.eigenvector["xd"] > 0.9 and first.eigenvector["alpha_leg"] > 0.3


def test_forward_hopping_keeps_the_half_swing_touchdown_speed():
    # P9: with the flight an odd number of half swing periods the leg lands at
    # minus its lift-off angle, so the stance is symmetric and ẏ0 stays
    g = find_gait("hopper", "hop", {"xd": 0.1, "yd": YD_HALF_SWING, "alpha_leg": 0.04},
                  fix="xd")
    assert g.solution.converged
    assert g.state["xd"] == 0.1
    assert g.state["yd"] == pytest.approx(YD_HALF_SWING, abs=1e-7)
    m = g.metrics()
    assert m.speed > 0.05 and m.mean_vertical_grf == pytest.approx(1.0, abs=1e-6)
    assert get_model("hopper").classify("hop", m) == "hopping"


def test_the_named_gait_is_a_self_stable_forward_hop():
    from gaitatlas.gaits.classify import swing_oscillations

    named = get_model("hopper").named_gaits()["stable-hop"]
    g = find_gait("hopper", named.pattern, named.guess(("xd", "yd", "alpha_leg")))
    assert g.solution.converged
    fl = g.floquet()
    assert [mu.why for mu in fl.trivial] == [
        "family direction of a conservative system (energy is conserved)"]
    # a complex pair inside the unit circle: a passive, self-stable hop
    assert fl.stable and np.abs(fl.nontrivial) == pytest.approx([0.573, 0.573], abs=2e-3)
    m = g.metrics()
    assert m.speed == pytest.approx(0.525, abs=1e-3)
    # the leg swings back and forward again: one oscillation per flight
    assert swing_oscillations(m.swing_reversals) == 1


@pytest.fixture(scope="module")
def atlas_path(tmp_path_factory):
    from gaitatlas.explorer import ExploreOptions, explore

    path = tmp_path_factory.mktemp("hopper") / "hopper.sqlite"
    opts = ExploreOptions(patterns=("hop",), energy_max=2.0, speed_max=1.0, max_points=160,
                          max_points_per_branch=40, max_branches=6, scan_points=60,
                          in_place_points=10, scheduled=False)
    atlas = explore(path, "hopper", options=opts)
    atlas.close()
    return path


def test_explored_atlas(atlas_path):
    from gaitatlas.atlas import Atlas

    atlas = Atlas.open(atlas_path)
    try:
        assert atlas.meta()["model"] == "hopper"
        branches = atlas.branches()
        assert branches[0]["name"].startswith("hopping in place")
        bifs = [json.loads(r[0]) for r in atlas.conn.execute(
            "SELECT state FROM bifurcations WHERE kind='branch_point'")]
        # E ≤ 2 holds the branch points at ẏ0 = −π/(2ω) and ≈ −1.004
        assert any(abs(b["yd"] - YD_HALF_SWING) < 1e-6 for b in bifs)
        forward = [b for b in branches[1:] if b["points"] >= 3]
        assert forward, branches
        # each branch point starts a forward hop and its mirror image, named by
        # the model's classes and the swing oscillations (none in place)
        names = [b["name"] for b in branches]
        assert names[0] == "hopping in place (hop)"
        assert "hopping, forward, 1 swing osc." in names
        assert "hopping, backward, 1 swing osc." in names
        # the branches that leave ẏ0 = −π/(2ω) keep it (P9)
        kept = 0
        for b in forward:
            pts = atlas.points(b["id"])
            yd = np.array([p["state"]["yd"] for p in pts])
            if abs(yd[0] - YD_HALF_SWING) < 1e-3:
                np.testing.assert_allclose(yd, YD_HALF_SWING, atol=1e-6)
                assert any(abs(p["speed"]) > 1e-3 for p in pts)
                kept += 1
        assert kept >= 1
        assert {p["gait_class"] for b in forward for p in atlas.points(b["id"])} <= {
            "hopping", "hopping in place"}
    finally:
        atlas.close()


def test_draw_a_gait_of_the_atlas(atlas_path, tmp_path):
    from gaitatlas.atlas import Atlas
    from gaitatlas.viz import footfall_figure, keyframes_figure, save_figure

    atlas = Atlas.open(atlas_path)
    try:
        b = next(b for b in atlas.branches()[1:] if b["points"] >= 3)
        point = atlas.points(b["id"])[-1]
    finally:
        atlas.close()
    model = get_model("hopper")
    pmap = PoincareMap("hopper", "hop")
    gait = Gait("hopper", pmap.params, "hop", pmap.vector(point["state"]))
    assert model.has_skeleton()
    for name, fig in (("footfall", footfall_figure(gait)), ("keyframes", keyframes_figure(gait, 6))):
        out = save_figure(fig, tmp_path / f"{name}.png")
        assert out.stat().st_size > 5000
    trajectory = gait.simulate(1, 0.01)
    pose = model.skeleton(trajectory.y, trajectory.z, pmap.p)
    stance = pose.stance["leg"]
    assert stance.any() and not stance.all()
    # a stance foot is on the ground; a swing foot hangs one leg length from the COM
    np.testing.assert_allclose(pose.feet["leg"][stance, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(pose.leg_length("leg")[~stance], 1.0, atol=1e-12)


def test_report_of_the_atlas(atlas_path, tmp_path):
    from gaitatlas.viz.report import report_data, write_report

    model = get_model("hopper")
    payload = report_data(atlas_path, every=10, frames=6)
    # every point regenerates its stride; the page takes legs, colours, the
    # 3-D view and the class colours from the declaration
    assert payload["meta"]["model"] == "hopper" and payload["meta"]["failed"] == 0
    assert payload["legs"] == ["leg"] and payload["legColors"] == dict(model.leg_colors)
    assert payload["keys3d"] == list(model.default_view_3d)
    assert {c["name"]: c["color"] for c in payload["classes"]} == dict(model.gait_classes)
    assert payload["anims"]
    write_report(atlas_path, tmp_path / "report", every=10, frames=6)
    html = (tmp_path / "report" / "atlas.html").read_text(encoding="utf-8")
    assert "hopping in place" in html and "hopper" in html


def test_the_public_api_drives_the_hopper(tmp_path):
    import gaitatlas as ga

    gait, _ = ga.find_named_gait("hopper", "stable-hop")
    assert gait.floquet().stable
    atlas = ga.explore(tmp_path / "hopper.sqlite", "hopper", options=ga.ExploreOptions(energy_max=1.6))
    names = [b["name"] for b in atlas.branches()]
    atlas.close()
    assert names[0] == "hopping in place (hop)" and "hopping, forward, 1 swing osc." in names
    with ga.open_atlas(tmp_path / "hopper.sqlite") as atlas:
        ga.draw_gait(gait, tmp_path / "hop.png", ga.GaitFigure("keyframes", frames=6))
        ga.draw_atlas(atlas, tmp_path / "atlas.png", ga.AtlasView("speed-energy"))
        ga.write_report(atlas, tmp_path / "report", ga.ReportOptions(every=10, frames=6))
    assert all((tmp_path / f).stat().st_size > 0 for f in ("hop.png", "atlas.png", "report/atlas.html"))


def test_a_model_in_another_package_registers_through_its_entry_point(tmp_path, monkeypatch):
    """The tutorial's last section: the same files in another package, renamed
    and announced under the entry-point group ``gaitatlas.models``."""
    import gaitatlas.models as registry

    pkg = tmp_path / "my_hoppers" / "hopper"
    pkg.mkdir(parents=True)
    (pkg.parent / "__init__.py").write_text("")
    for f in (ROOT / "src/gaitatlas/models/hopper").glob("*.py"):
        text = f.read_text(encoding="utf-8")
        for old, new in (('name="hopper"', 'name="hopper2"'), ('name = "hopper"', 'name = "hopper2"'),
                         ('"gaitatlas.models.hopper.dynamics"', '"my_hoppers.hopper.dynamics"')):
            text = text.replace(old, new)
        (pkg / f.name).write_text(text, encoding="utf-8")
    # the entry point as the tutorial's pyproject.toml declares it, installed
    declared = tomllib.loads(untagged_blocks("toml")[0])["project"]["entry-points"]
    assert list(declared) == [registry.ENTRY_POINT_GROUP]
    dist = tmp_path / "my_hoppers-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-hoppers\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        f"[{registry.ENTRY_POINT_GROUP}]\n"
        + "".join(f"{k} = {v}\n" for k, v in declared[registry.ENTRY_POINT_GROUP].items()))
    monkeypatch.syspath_prepend(str(tmp_path))
    # a fresh look at the entry points, restored afterwards
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_discovered", False)
    assert "hopper2" in registry.model_names() and "hopper" in registry.model_names()
    m = registry.get_model("hopper2")
    assert m.name == m.spec.name == "hopper2"
    assert m.spec.module == "my_hoppers.hopper.dynamics"
    assert m.gait_layer().section_module == "my_hoppers.hopper.section"
    assert m.gait_layer().get("hop").model == "hopper2"
    # without packaging: the tutorial's run-time registration, as written
    monkeypatch.setattr(registry, "_REGISTRY", {k: v for k, v in registry._REGISTRY.items()
                                                if k != "hopper2"})
    monkeypatch.setattr(registry, "_discovered", True)
    exec(compile(untagged_blocks("python")[0], "docs/new-model.md", "exec"), {})
    assert registry.get_model("hopper2") is sys.modules["my_hoppers.hopper"].MODEL
