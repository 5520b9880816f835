"""``gaitatlas demo`` (the job behind ``make demo``) writes what it promises."""

from __future__ import annotations

import subprocess
import sys

from gaitatlas.atlas import Atlas


def test_demo_writes_atlas_report_and_figures(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", "demo", "--out", str(out), "-q"],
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
