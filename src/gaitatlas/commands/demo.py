"""``gaitatlas demo``: the main job on the local defaults.

Explores the biped gait atlas, writes the interactive report and a few
figures, and prints where they are:

- ``OUT/atlas.sqlite``   the atlas (default exploration, MODELS.md §2)
- ``OUT/atlas.html``     the interactive atlas page (opens from disk)
- ``OUT/figures/*.png``  the bifurcation diagram and, for one running,
  hopping, skipping, galloping, double- and triple-humped walking gait of
  the atlas and the SLIP walk, the footfall/GRF figure and a key-frame strip
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import typer

from ._common import CliError, run

# (figure name, gait class on the atlas, preferred pattern)
ATLAS_GAITS = (
    ("running", "running", "symmetric-single-stance"),
    ("hopping", "hopping", "asymmetric-double-stance"),
    ("skipping", "skipping", "symmetric-double-stance"),
    ("galloping", "bipedal galloping (leaping)", "asymmetric-double-stance"),
    ("walking", "double-humped walking", "symmetric-single-double-stance"),
    ("walking-triple", "triple-humped walking", "symmetric-single-double-stance"),
)




def register(app: typer.Typer) -> None:
    app.command()(demo)


def _pick_point(atlas, gait_class: str, pattern: str):
    """The middle one of the forward-moving points of that class on the
    branch with most of them."""
    best, best_pts = None, []
    for b in atlas.branches():
        if b["pattern"] != pattern or gait_class not in b["gait_classes"]:
            continue
        pts = [p for p in atlas.points(b["id"]) if p["gait_class"] == gait_class and p["speed"] > 0.05]
        if len(pts) > len(best_pts):
            best, best_pts = b, pts
    if best is None:
        return None
    return best, best_pts[len(best_pts) // 2]


def demo(
    out: Path = typer.Option(Path("out"), "--out", "-o", help="output folder"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
):
    """Explore the biped atlas with defaults; write the atlas, its report page and figures."""

    def go():
        from gaitatlas.continuation.explorer import ExploreOptions, explore
        from gaitatlas.gaits import PoincareMap, find_gait
        from gaitatlas.gaits.gait import Gait
        from gaitatlas.gaits.slip import NAMED_GAITS as SLIP_GAITS
        from gaitatlas.viz import footfall_figure, keyframes_figure, save_figure
        from gaitatlas.viz.atlas import atlas_figure

        if out.exists() and not out.is_dir():
            raise CliError(f"--out {out} exists and is not a folder")
        figs = out / "figures"
        figs.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        # on an empty kernel cache, compile the kernels of the atlas and the
        # SLIP walk on both cores (no-op when cached; gaitatlas.hybrid.warmup)
        from gaitatlas.hybrid.warmup import compile_ahead

        compile_ahead(("biped", "biped_slip"))

        # 1. the atlas, written beside and renamed into place
        final = out / "atlas.sqlite"
        tmp = out / "atlas.sqlite.partial"
        for p in (tmp, Path(f"{tmp}-wal"), Path(f"{tmp}-shm")):
            if p.exists():
                p.unlink()

        def progress(p):
            if not quiet:
                typer.echo(f"  [{p.elapsed:5.1f} s] branches {p.branches_done}, queued {p.queued}, "
                           f"points {p.points}", err=True)

        atlas = explore(tmp, "biped", options=ExploreOptions(), progress=progress)
        s = atlas.summary()
        atlas.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        atlas.close()
        for p in (Path(f"{tmp}-wal"), Path(f"{tmp}-shm")):
            if p.exists():
                p.unlink()
        os.replace(tmp, final)
        for p in (Path(f"{final}-wal"), Path(f"{final}-shm")):
            if p.exists():
                p.unlink()
        typer.echo(f"atlas: {final} ({s['branches']} branches, {s['points']} points, "
                   f"{s['bifurcations']} bifurcations, {time.perf_counter() - t0:.1f} s)")

        # 2. the interactive page
        from gaitatlas.viz.report import write_report

        rep = write_report(final, out)
        html = rep["path"]
        typer.echo(f"report: {html} ({rep['bytes'] / 1e6:.1f} MB, {rep['animated']} animated points)")

        # 3. figures
        written = []
        for view, name in (("3d", "atlas-3d.png"), ("speed-energy", "atlas-speed-energy.png")):
            save_figure(atlas_figure(final, view=view), figs / name)
            written.append(figs / name)
        from gaitatlas.atlas import Atlas

        with Atlas.open(final) as a:
            params = a.meta()["params"]
            for fname, cls, pattern in ATLAS_GAITS:
                picked = _pick_point(a, cls, pattern)
                if picked is None:
                    typer.echo(f"  (no {cls} branch in this atlas)", err=True)
                    continue
                _, point = picked
                pmap = PoincareMap("biped", pattern, params)
                g = Gait("biped", params, pattern, pmap.vector(point["state"]))
                for kind, fn in (("footfall", footfall_figure), ("frames", keyframes_figure)):
                    path = figs / f"{fname}-{kind}.png"
                    save_figure(fn(g), path)
                    written.append(path)
        # the classic SLIP walk for comparison with the swing-leg biped's walks
        pattern, state, sparams = SLIP_GAITS["walk"]
        walks = [("walking-slip", find_gait("biped_slip", pattern, state, fix="xd", params=sparams))]
        for fname, walk in walks:
            for kind, fn in (("footfall", footfall_figure), ("frames", keyframes_figure)):
                path = figs / f"{fname}-{kind}.png"
                save_figure(fn(walk), path)
                written.append(path)
        typer.echo(f"figures: {figs}/ ({len(written)} files)")
        for p in written:
            typer.echo(f"  {p}")
        typer.echo(f"done in {time.perf_counter() - t0:.1f} s; open {html} in a browser")

    run(go)

