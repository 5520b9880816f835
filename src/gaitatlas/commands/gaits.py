"""Commands on single gaits of a model: ``find`` and ``scan``."""

from __future__ import annotations

from typing import Optional

import typer

from ._common import CliError, check_model, parse_assignments, print_json, run


def register(app: typer.Typer) -> None:
    app.command()(find)
    app.command()(scan)


def find(
    model: str = typer.Argument(..., help="model name, e.g. biped, quadruped_aoa, biped_slip"),
    pattern: Optional[str] = typer.Option(None, "--pattern", "-p", help="footfall pattern"),
    guess: Optional[str] = typer.Option(None, "--guess", "-g", help="section state, e.g. xd=0.05,yd=-0.7"),
    fix: Optional[str] = typer.Option(None, "--fix", help="family condition: energy or a state key held at its guess (biped default: energy)"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters, e.g. k_leg=20,omega_swing=2.236"),
    tol: float = typer.Option(1e-9, "--tol", help="periodicity residual tolerance (max norm)"),
    gait: Optional[str] = typer.Option(None, "--gait", help="named starting point (quadrupeds: trot, pace, walk, bound, gallop; biped_slip: run, walk)"),
    free_params: Optional[str] = typer.Option(None, "--free-params", help="parameters freed within --box to land on the nearest periodic gait, e.g. j,d_COM ('none': none; non-biped models)"),
    box: float = typer.Option(0.005, "--box", help="half-width of the box of the free parameters"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """Newton-correct a guess to a periodic gait and report its multipliers and metrics.

    For models other than the biped (quadruped_aoa, quadruped_headed,
    biped_slip) the gait nearest to the guess is found, optionally with free
    parameters (see ``gaitatlas.commands.quadruped``).
    """

    def go():
        if model != "biped":
            from .quadruped import find_model_gait

            return find_model_gait(model, gait=gait, pattern=pattern, guess=guess,
                                   params=params, free_params=free_params, box=box, fix=fix,
                                   tol=tol, as_json=as_json, printer=_print_gait)
        check_model(model)
        from gaitatlas.gaits import find_gait

        if pattern is None or guess is None:
            raise CliError("the biped needs --pattern and --guess")
        if gait is not None or free_params is not None:
            raise CliError("--gait and --free-params are for the quadrupeds and biped_slip")
        if not (tol > 0):
            raise CliError(f"--tol {tol:g} must be > 0")
        g = find_gait(model, pattern, parse_assignments(guess, "--guess"), fix=fix or "energy",
                      params=parse_assignments(params, "--param"), tol=tol)
        out = g.to_dict()
        if as_json:
            print_json(out)
        else:
            _print_gait(out)
        if not out.get("converged"):
            raise typer.Exit(1)

    run(go)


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


def scan(
    model: str = typer.Argument(..., help="model name, e.g. biped"),
    pattern: str = typer.Option(..., "--pattern", "-p", help="footfall pattern"),
    points: int = typer.Option(400, "--points", "-n", help="grid points along the in-place family"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """Locate every ẏ0 on bouncing in place where a Floquet multiplier crosses +1 or -1."""

    def go():
        check_model(model)
        from gaitatlas.gaits import scan_in_place

        if points < 10:
            raise CliError(f"--points {points} must be >= 10")
        res = scan_in_place(model, pattern, parse_assignments(params, "--param"), points=points)
        out = res.as_dict()
        if as_json:
            print_json(out)
        else:
            typer.echo(f"{res.pattern}: in-place family ends at yd0 = {res.end_yd0:.6f} ({res.end_reason})")
            for c in res.crossings:
                vec = ", ".join(f"{k}={v:+.3f}" for k, v in c.eigenvector.items())
                typer.echo(f"  yd0 = {c.yd0:+.6f}  multiplier {c.multiplier:+d}  eigenvector ({vec})")

    run(go)




