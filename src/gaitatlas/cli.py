"""The ``gaitatlas`` command line (typer).

Bad input prints one line ``error: ...`` on stderr and exits with code 2; a
run that did not converge still prints its result (with the reason) and exits
with code 1.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Optional

import typer

from gaitatlas.hybrid.model import ParameterError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Find, map and explain the passive gaits of legged systems.")

MODELS_WITH_GAITS = ("biped",)


class CliError(Exception):
    """Bad input from the command line: one line, exit code 2."""


def parse_assignments(text: str | None, what: str) -> dict[str, float]:
    """Parse ``a=1,b=-2.5`` into a dict of floats."""
    out: dict[str, float] = {}
    if not text:
        return out
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "=" not in part:
            raise CliError(f"{what}: expected key=value, got {part!r}")
        k, v = part.split("=", 1)
        k = k.strip()
        try:
            val = float(v)
        except ValueError:
            raise CliError(f"{what}: {k}={v!r} is not a number") from None
        if not math.isfinite(val):
            raise CliError(f"{what}: {k}={v!r} is not a finite number")
        if k in out:
            raise CliError(f"{what}: {k} given twice")
        out[k] = val
    return out


def _check_model(model: str) -> None:
    if model not in MODELS_WITH_GAITS:
        raise CliError(f"unknown model {model!r} for this command; known: {', '.join(MODELS_WITH_GAITS)}")


def _run(fn):
    try:
        return fn()
    except (CliError, ParameterError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)


def _json_default(o):
    import numpy as np

    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o))


def _print_json(obj) -> None:
    typer.echo(json.dumps(obj, indent=2, default=_json_default))


@app.command()
def find(
    model: str = typer.Argument(..., help="model name, e.g. biped"),
    pattern: str = typer.Option(..., "--pattern", "-p", help="footfall pattern"),
    guess: str = typer.Option(..., "--guess", "-g", help="section state, e.g. xd=0.05,yd=-0.7"),
    fix: str = typer.Option("energy", "--fix", help="family condition: energy or a state key held at its guess"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters, e.g. k_leg=20,omega_swing=2.236"),
    tol: float = typer.Option(1e-9, "--tol", help="periodicity residual tolerance (max norm)"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """Newton-correct a guess to a periodic gait and report its multipliers and metrics."""

    def go():
        _check_model(model)
        from gaitatlas.gaits import find_gait

        if not (tol > 0):
            raise CliError(f"--tol {tol:g} must be > 0")
        g = find_gait(model, pattern, parse_assignments(guess, "--guess"), fix=fix,
                      params=parse_assignments(params, "--param"), tol=tol)
        out = g.to_dict()
        if as_json:
            _print_json(out)
        else:
            _print_gait(out)
        if not out.get("converged"):
            raise typer.Exit(1)

    _run(go)


def _print_gait(out: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    status = "[green]converged[/]" if out.get("converged") else f"[red]{out.get('reason')}[/]"
    con.print(f"{out['model']} {out['pattern']}: {status}  residual {out['residual']:.2e}")
    t = Table("quantity", "value")
    for k, v in out["state"].items():
        t.add_row(k, f"{v:+.8f}")
    for k in ("speed", "stride_time", "stride_length", "energy"):
        if k in out:
            t.add_row(k, f"{out[k]:.8f}")
    con.print(t)
    if "multipliers" in out:
        mu = ", ".join(f"{re:+.5f}{im:+.5f}i" for re, im in out["multipliers"])
        con.print(f"multipliers ({out['map']} map): {mu}")
        for tm in out["trivial_multipliers"]:
            con.print(f"  trivial {tm['value'][0]:+.2e}: {tm['why']}")
        for f in out["footfalls"]:
            con.print(f"  leg {f['leg']}: touch-down {f['touchdown']:.4f}, lift-off {f['liftoff']:.4f}")


@app.command()
def scan(
    model: str = typer.Argument(..., help="model name, e.g. biped"),
    pattern: str = typer.Option(..., "--pattern", "-p", help="footfall pattern"),
    points: int = typer.Option(400, "--points", "-n", help="grid points along the in-place family"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """Locate every ẏ0 on bouncing in place where a Floquet multiplier crosses +1 or -1."""

    def go():
        _check_model(model)
        from gaitatlas.gaits import scan_in_place

        if points < 10:
            raise CliError(f"--points {points} must be >= 10")
        res = scan_in_place(model, pattern, parse_assignments(params, "--param"), points=points)
        out = res.as_dict()
        if as_json:
            _print_json(out)
        else:
            typer.echo(f"{res.pattern}: in-place family ends at yd0 = {res.end_yd0:.6f} ({res.end_reason})")
            for c in res.crossings:
                vec = ", ".join(f"{k}={v:+.3f}" for k, v in c.eigenvector.items())
                typer.echo(f"  yd0 = {c.yd0:+.6f}  multiplier {c.multiplier:+d}  eigenvector ({vec})")

    _run(go)


DEMO_GAITS = (
    ("hopping in place", "asymmetric-double-stance", {"yd": -1.0}, "energy"),
    ("forward hopping", "asymmetric-double-stance",
     {"xd": 0.05, "yd": -0.70, "alpha_l": 0.013, "alpha_r": 0.013}, "xd"),
    ("running in place", "symmetric-single-stance", {"yd": -1.5}, "energy"),
)


@app.command()
def demo():
    """Find a few biped gaits and print them (the main job on local defaults)."""

    def go():
        from gaitatlas.gaits import find_gait

        for name, pattern, guess, fix in DEMO_GAITS:
            g = find_gait("biped", pattern, guess, fix=fix)
            out = g.to_dict()
            typer.echo(f"\n== {name} ==")
            _print_gait(out)

    _run(go)


def main() -> None:  # pragma: no cover - entry point
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":  # pragma: no cover
    main()
