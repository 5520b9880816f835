"""``gaitatlas demo`` (the job behind ``make demo``) writes what it promises."""

from __future__ import annotations

import subprocess
import sys

from gaitatlas.atlas import Atlas


def test_demo_writes_atlas_report_and_figures(tmp_path):
    # (the biped's default limits, M20, make the demo's atlas the full range:
    # minutes on one core; the suite's demo is the session-13 default, E ≤ 3)
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", "demo", "--out", str(out), "-q",
                        "--energy-max", "3", "--speed-max", "3", "--max-branches", "150"],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    with Atlas.open(out / "atlas.sqlite") as a:
        s = a.summary()
        classes = set(s["gait_classes"])
    assert s["status"] == "complete" and s["branches"] >= 40
    assert {"running", "hopping", "skipping", "bipedal galloping (leaping)"} <= classes
    html = (out / "atlas.html").read_text()
    assert (out / "atlas.html").stat().st_size < 20e6 and "<html" in html.lower()
    pngs = sorted(f.name for f in (out / "figures").glob("*.png"))
    for name in ("atlas-3d", "running-footfall", "hopping-frames", "skipping-footfall",
                 "galloping-footfall", "walking-footfall", "walking-triple-footfall",
                 "walking-slip-footfall"):
        assert f"{name}.png" in pngs
    assert str(out / "atlas.html") in p.stdout
    assert not (out / "atlas.sqlite.partial").exists()


def test_demo_draws_what_the_default_model_declares(tmp_path, monkeypatch):
    """The demo names no model: with another default model (the tutorial's
    hopper, whose atlas is small) it explores that model and draws its
    declared views, its demo gaits and the other models' gaits it names."""
    from typer.testing import CliRunner

    import gaitatlas.models as models
    from gaitatlas.cli import app
    from gaitatlas.models.base import DemoExtra

    hopper = type(models.get_model("hopper"))
    monkeypatch.setattr(models, "DEFAULT_MODEL", "hopper")
    monkeypatch.setattr(hopper, "atlas_views", ("speed-energy", "xd-yd"))
    monkeypatch.setattr(hopper, "demo_extras", (DemoExtra("slip-walk", "biped_slip", "walk", "xd"),))
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["demo", "--out", str(out), "-q"])
    assert r.exit_code == 0, r.output
    with Atlas.open(out / "atlas.sqlite") as a:
        assert a.meta()["model"] == "hopper"
    pngs = {f.stem for f in (out / "figures").glob("*.png")}
    assert pngs == {"atlas-3d", "atlas-speed-energy", "atlas-xd-yd", "hopping-footfall",
                    "hopping-frames", "slip-walk-footfall", "slip-walk-frames"}
    assert (out / "atlas.html").stat().st_size > 0
