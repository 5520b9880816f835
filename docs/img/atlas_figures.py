"""Make the pictures of docs/atlas-views.md: bifurcation diagrams of the default
biped atlas and a screenshot of its report page.

    python docs/img/atlas_figures.py [ATLAS]

ATLAS defaults to out/biped-atlas.sqlite, explored first if it does not exist
(`gaitatlas explore biped`, defaults: energy <= 3; about 15-30 s). The
screenshot needs Debian's Chromium at /usr/bin/chromium and Playwright.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from gaitatlas.viz import save_figure
from gaitatlas.viz.atlas import atlas_figure, load_atlas
from gaitatlas.viz.report import write_report

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def main(argv):
    path = Path(argv[1]) if len(argv) > 1 else ROOT / "out" / "biped-atlas.sqlite"
    if not path.exists():
        from gaitatlas.explorer import explore

        path.parent.mkdir(parents=True, exist_ok=True)
        explore(path, "biped").close()
    data = load_atlas(path)
    save_figure(atlas_figure(data, "3d", labels=("branch_point",)), HERE / "atlas-3d.png", dpi=90)
    save_figure(atlas_figure(data, "speed-energy", labels=("branch_point",)),
                HERE / "atlas-speed-energy.png", dpi=90)
    save_figure(atlas_figure(data, "xd-yd", labels=False), HERE / "atlas-xd-yd.png", dpi=90)
    save_figure(atlas_figure(data, "energy-max_compression", labels=False),
                HERE / "atlas-energy-compression.png", dpi=90)
    save_figure(atlas_figure(data, "3d", patterns=["asymmetric-double-stance"]),
                HERE / "atlas-3d-hopping.png", dpi=90)

    with tempfile.TemporaryDirectory() as tmp:
        res = write_report(data, tmp)
        print(f"report: {res['bytes'] / 1e6:.1f} MB, {res['points']} points, "
              f"{res['animated']} animated")
        screenshot(res["path"], HERE / "atlas-report.png", fragment="#branch=15&point=12")


def screenshot(page_path: Path, out: Path, fragment: str = "") -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path="/usr/bin/chromium", args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--no-first-run"])
        page = b.new_page(viewport={"width": 1500, "height": 1080})
        page.goto(page_path.resolve().as_uri() + fragment)
        page.wait_for_selector("body[data-ready='1']", timeout=60_000)
        page.wait_for_timeout(1200)
        page.screenshot(path=str(out), full_page=True)
        b.close()


if __name__ == "__main__":
    main(sys.argv)
