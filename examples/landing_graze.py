"""Past a landing graze with the generic event-time mechanism (docs/models.md M14).

An event-driven branch of a stored atlas that ends where its landing becomes
tangential (the landing foot's height rate → 0: beyond it B4, which fires
only on a downward crossing, lands the foot elsewhere and the map jumps) is
continued on the shooting equations with the event times as unknowns from
its last points: past the graze the landing foot rises through the ground,
which the timed feasibility rule admits where the model says the landing is
physical (the biped: it loads its leg, §2 Decision 12).

Run:  python examples/landing_graze.py ATLAS BRANCH [--energy-max 3]
(e.g. a default biped atlas and its branch "running, forward, 2 swing osc."
that ends at the landing graze; the scheduled stage's continuation of it is
the branch "…, past a landing graze").
"""

from __future__ import annotations

import argparse

import numpy as np


def past_the_graze(path, branch: int, energy_max: float = 3.0):
    """The timed branch from the last points of ``branch`` of the atlas ``path``."""
    from gaitatlas.atlas import Atlas
    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.gaits.shooting import EventSchedule
    from gaitatlas.gaits.timed import TimedStride, follow_timed

    with Atlas.open(path) as atlas:
        rec = next(b for b in atlas.branch_records() if b.id == branch)
        pts = atlas.points(branch)
        params = atlas.meta().get("params")
    pmap = PoincareMap(atlas_model(path), rec.pattern, params, rtol=1e-12, atol=1e-12)
    zn, zb = pmap.vector(pts[-1]["state"]), pmap.vector(pts[-3]["state"])
    sn, sb = EventSchedule.from_map(pmap, zn), EventSchedule.from_map(pmap, zb)
    if sn.kinds != sb.kinds:
        raise SystemExit("the last points fire different events")
    stride = TimedStride(pmap, sn)
    un, ub = np.concatenate([zn, sn.times]), np.concatenate([zb, sb.times])
    return stride, follow_timed(stride, un, un - ub, energy_max=energy_max, max_points=300)


def atlas_model(path) -> str:
    from gaitatlas.atlas import Atlas

    with Atlas.open(path) as atlas:
        return atlas.meta()["model"]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    ap.add_argument("branch", type=int)
    ap.add_argument("--energy-max", type=float, default=3.0)
    args = ap.parse_args(argv)
    stride, br = past_the_graze(args.atlas, args.branch, args.energy_max)
    v = [stride.speed(u) for u in br.points]
    e = [stride.energy(u) for u in br.points]
    print(f"{stride.pmap.pattern.name} ({' '.join(stride.schedule.names)}): {len(br.points)} points, "
          f"v {v[0]:.5f} … {v[-1]:.5f}, E {e[0]:.5f} … {e[-1]:.5f}; ends: {br.stop_reason}")
    if len(br.points) > 1:
        c = stride.check(br.points[1])
        print(f"first point past the graze: events against their direction "
              f"{[n for n, a in zip(stride.schedule.names, c.against) if a]}; event-driven map: "
              f"{stride.problem.check(br.points[1]).reason}")


if __name__ == "__main__":
    main()
