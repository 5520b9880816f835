"""The horse gaits of the fitting study (docs/models.md Q7) with and without the head:
the numbers of docs/quadruped.md ("Horse gaits") and its figures.

For each of ``quadruped_aoa`` and ``quadruped_headed`` and each gait ``horse-walk``,
``horse-tolt``, ``horse-trot`` this runs what ``gaitatlas find MODEL --gait NAME
--json`` runs and prints the residual, speed, stride time, non-zero multipliers,
footfalls, the ranges of φ (and θ) and the variability of ẋ; for the headed gaits
also the neck's range and its phase against the trunk
(:func:`gaitatlas.models.quadruped_headed.horse.head_trunk_motion`).

Run:  python examples/horse_gaits.py [--out docs/img]
(figures: horse-head-trunk.png, horse-headed-<gait>-footfall.png,
horse-headed-walk-frames.png)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from typer.testing import CliRunner

GAITS = ("horse-walk", "horse-tolt", "horse-trot")


def find(model: str, name: str) -> dict:
    """The find command's JSON for a named gait."""
    from gaitatlas.cli import app

    res = CliRunner().invoke(app, ["find", model, "--gait", name, "--json"])
    if res.exit_code != 0:
        raise SystemExit(f"find {model} --gait {name} exited {res.exit_code}: {res.output}")
    return json.loads(res.output)


def gait_of(out: dict):
    """A :class:`~gaitatlas.gaits.Gait` at the find command's state and parameters."""
    from gaitatlas.gaits.gait import Gait
    from gaitatlas.gaits.poincare import PoincareMap

    pm = PoincareMap(out["model"], out["pattern"], out["params"])
    g = Gait(out["model"], pm.params, pm.pattern.name, pm.vector(out["state"]), pm.spec.version)
    g.__dict__["pmap"] = pm
    return g


def summary(out: dict) -> str:
    T = out["stride_time"]
    mu = sorted((complex(*m) for m in out["multipliers"]), key=abs, reverse=True)
    mu = ", ".join(f"{m.real:.4g}" + (f"{m.imag:+.3g}i" if abs(m.imag) > 1e-9 else "")
                   for m in mu if abs(m) > 1e-3)
    feet = ", ".join(f"{f['leg']} {f['touchdown'] / T:.3f}"
                     for f in sorted(out["footfalls"], key=lambda f: f["touchdown"]))
    r = out["state_ranges"]
    rng = f"phi [{r['phi'][0]:+.4f}, {r['phi'][1]:+.4f}]"
    if "theta" in r:
        rng += f", theta [{r['theta'][0]:.4f}, {r['theta'][1]:.4f}]"
    return (f"residual {out['residual']:.1e}, speed {out['speed']:.4f}, T {T:.4f}, "
            f"multipliers {mu}\n    footfalls {feet}; {rng}; sd(xd) "
            f"{out['velocity_variability']:.4f}; humps {sorted(set(out['grf_humps'].values()))}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="write the figures here")
    args = ap.parse_args(argv)
    from gaitatlas.models.quadruped_headed.horse import head_trunk_figure, head_trunk_motion

    headed = {}
    for model in ("quadruped_aoa", "quadruped_headed"):
        for name in GAITS:
            out = find(model, name)
            print(f"{model} {name}: {summary(out)}")
            if model == "quadruped_headed":
                headed[name] = gait_of(out)
                m = head_trunk_motion(headed[name])
                print(f"    neck range {m.neck_range:.4f} rad, trunk range {m.trunk_range:.4f}, "
                      f"head pitch range {m.head_pitch_range:.4f}; neck lag "
                      f"{m.neck_lag_deg:+.1f} deg at harmonic {m.harmonic}, "
                      f"r(phi, theta) {m.correlation:+.3f}")
    if args.out:
        from gaitatlas.viz import footfall_figure, keyframes_figure, save_figure

        args.out.mkdir(parents=True, exist_ok=True)
        save_figure(head_trunk_figure({n[6:]: g for n, g in headed.items()}, dpi=80),
                    args.out / "horse-head-trunk.png")
        for name, g in headed.items():
            save_figure(footfall_figure(g), args.out / f"horse-headed-{name[6:]}-footfall.png",
                        dpi=70)
        save_figure(keyframes_figure(headed["horse-walk"], 6),
                    args.out / "horse-headed-walk-frames.png", dpi=70)


if __name__ == "__main__":
    main()
