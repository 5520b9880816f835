"""Write docs/results/biped-atlas.md from an atlas made by ``gaitatlas demo``.

Run: ``.venv/bin/python docs/results/biped_atlas.py out/atlas.sqlite > docs/results/biped-atlas.md``;
``--title``, ``--made-by`` and ``--figures`` describe another atlas (docs/results/galloping-loop.md).
"""

from __future__ import annotations

import argparse
import datetime
from collections import Counter

from gaitatlas.atlas import Atlas


DEFAULT_MADE_BY = ("`gaitatlas explore biped` (the default exploration: all four footfall patterns, the "
                   "biped's default limits — the full range, docs/models.md M20)")


def main(path: str, title: str = "The default biped atlas", made_by: str = DEFAULT_MADE_BY,
         figures: str = "docs/img/demo/") -> None:
    with Atlas.open(path) as a:
        s = a.summary()
        branches = a.branches()
        bifs = a.bifurcations()
        stops = dict(a.conn.execute("SELECT id, stop_reason FROM branches"))
    print(f"# {title} (k_leg = 20, ω_swing = √5), {datetime.date.today()}\n")
    print(f"Made by {made_by}")
    print(f"and listed by `docs/results/biped_atlas.py {path}` (the same data as")
    print(f"`gaitatlas atlas branches|bifurcations {path}`, in compact form). Speeds in")
    print("√(g l0), energies in M g l0. For a branch point |μ−1| is the distance of the extra")
    print("multiplier from +1 and σ₂ the second singular value of J − I (monodromy by central")
    print("differences, step 1e-6, of maps at rtol = atol = 1e-12); for a period doubling |μ+1|.")
    print(f"Figures: `{figures}`.\n" if figures else "")
    print(f"{s['branches']} branches, {s['points']} points, {s['bifurcations']} bifurcations "
          f"{dict(sorted(s['bifurcations_by_kind'].items()))}; points per gait class "
          f"{dict(sorted(s['gait_classes'].items()))}.\n")
    print("## Branches\n")
    print("```")
    for b in branches:
        print(f"B{b['id']} {b['pattern']} | {b['name']} | {b['points']} pts | "
              f"v {b['speed_range'][0]:+.3f}..{b['speed_range'][1]:+.3f} | "
              f"E {b['energy_range'][0]:.3f}..{b['energy_range'][1]:.3f} | from {b['from']} | "
              f"end: {stops[b['id']][:110]}")
    print("```\n")
    print("## Branch points, period doublings, folds, non-smooth points\n")
    print("```")
    kinds = Counter()
    for f in bifs:
        kinds[f["kind"]] += 1
        st = ", ".join(f"{k}={v:+.4f}" for k, v in f["state"].items())
        extra = ""
        if f["extra_multiplier"] is not None:
            sym = "|μ+1|" if f["kind"] == "period_doubling" else "|μ−1|"
            extra = f" {sym}={f['extra_multiplier']:.1e}"
        if f["kind"] in ("branch_point", "nonsmooth") and f["singular_value"] is not None:
            extra += f" σ₂={f['singular_value']:.1e}"
        print(f"F{f['id']} {f['kind']} {f['pattern']} branches {f['branches']} "
              f"E={f['energy']:.4f} v={f['speed']:+.4f}{extra} ({st})")
    print("```")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas", nargs="?", default="out/atlas.sqlite")
    ap.add_argument("--title", default="The default biped atlas")
    ap.add_argument("--made-by", default=DEFAULT_MADE_BY)
    ap.add_argument("--figures", default="docs/img/demo/", help="where its figures are ('' for none)")
    args = ap.parse_args()
    main(args.atlas, args.title, args.made_by, args.figures)
