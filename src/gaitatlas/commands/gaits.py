"""Commands on single gaits of a model: ``find``, ``scan``, ``named-gaits`` and
``models`` (the registered models).

``gaitatlas find MODEL ...`` corrects a start to a periodic gait of any model
with a Poincaré section:

    gaitatlas find biped --pattern asymmetric-double-stance --guess xd=0.05,yd=-0.7 --fix xd
    gaitatlas find quadruped_aoa --gait trot --json
    gaitatlas find quadruped_aoa --gait walk --free-params j,d_COM,alpha_H --box 0.005
    gaitatlas find quadruped_aoa --pattern symmetric-3113 --guess xd=0.67,y=0.98,... \\
        --param k_F=21,t_swing=0.51
    gaitatlas find biped_slip --pattern walking --guess xd=0.3,y=0.96,yd=0

The start is a named gait of the model (``--gait``, from the model's
:meth:`~gaitatlas.models.base.Model.named_gaits`; ``--pattern``/``--guess``/
``--param`` override its parts) or a pattern and a guess. A model with named
gaits, or a request with ``--free-params``, gets the periodic gait nearest to
the start (:func:`gaitatlas.gaits.nearest.find_nearest`; named gaits free their
rounded parameters by default, ``--free-params none`` frees none; the guess
must give every section coordinate); otherwise, or with ``--fix`` (a state
key or ``energy``, the default), Newton's method with that family condition
(:func:`gaitatlas.gaits.find_gait`; coordinates the guess leaves out start at
0). ``--json`` prints the gait (:meth:`~gaitatlas.gaits.Gait.to_dict`) with
``gait``, ``section_map``, ``state_ranges`` (min and max of every continuous
state over the stride; angles in rad), ``velocity_variability`` (the standard
deviation of ẋ over the stride, :func:`gaitatlas.gaits.metrics.stride_excursions`)
and, for the nearest-gait search, ``nearest`` (what was freed and how much it
changed).
"""

from __future__ import annotations

from typing import Optional

import typer

from ._common import (
    MODEL_HELP, CliError, check_model, parse_assignments, parse_names, print_json, run,
)


def register(app: typer.Typer) -> None:
    app.command()(find)
    app.command()(scan)
    app.command("named-gaits")(named_gaits)
    app.command("models")(models)


#: ``--gait`` help; the names are the model's (``named-gaits MODEL``), asked of it when
#: the command runs (importing every model's named gaits here would double the start-up)
GAIT_HELP = "named starting point of the model (`gaitatlas named-gaits MODEL` lists them)"


def find(
    model: str = typer.Argument(..., help=MODEL_HELP),
    pattern: Optional[str] = typer.Option(None, "--pattern", "-p", help="footfall pattern"),
    guess: Optional[str] = typer.Option(None, "--guess", "-g", help="section state, e.g. xd=0.05,yd=-0.7"),
    fix: Optional[str] = typer.Option(None, "--fix", help="Newton with this family condition: energy or a state key held at its guess (default energy for models without named gaits)"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters, e.g. k_leg=20,omega_swing=2.236"),
    tol: float = typer.Option(1e-9, "--tol", help="periodicity residual tolerance (max norm)"),
    gait: Optional[str] = typer.Option(None, "--gait", help=GAIT_HELP),
    free_params: Optional[str] = typer.Option(None, "--free-params", help="parameters freed within --box to land on the nearest periodic gait, e.g. j,d_COM ('none': none)"),
    box: float = typer.Option(0.005, "--box", help="half-width of the box of the free parameters"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """Correct a start to a periodic gait and report its multipliers and metrics.

    Models with named gaits (and requests with --free-params) get the gait
    nearest to the start, the others Newton's method with --fix.
    """

    def go():
        m = check_model(model, "section")
        if not (tol > 0):
            raise CliError(f"--tol {tol:g} must be > 0")
        if not (box > 0 and box < 1):
            raise CliError(f"--box {box:g} must be in (0, 1)")
        pat, g, p, free, unknown = _start(m, gait, pattern, parse_assignments(guess, "--guess"),
                                          parse_assignments(params, "--param", allow_infinite=True),
                                          parse_names(free_params))
        if fix is not None and free:
            raise CliError("--fix runs Newton on the states only; it cannot be combined with "
                           "--free-params")
        from gaitatlas.gaits.poincare import PoincareMap

        pmap = PoincareMap(m.name, pat, p)
        extra = sorted(set(g) - set(pmap.keys))
        if extra:
            raise CliError(f"--guess has {', '.join(extra)}, which pattern {pmap.pattern.name} "
                           f"does not use (it needs {', '.join(pmap.keys)})")
        nearest = None
        if fix is None and (m.named_gaits() or free):
            result, nearest = _nearest(m.name, pmap, pat, g, p, free, unknown, box, tol)
        else:
            from gaitatlas.gaits import find_gait

            result = find_gait(m.name, pat, g, fix=fix or "energy", params=p, tol=tol)
        out = result.to_dict()
        if "speed" in out:   # the gait's stride evaluated: its excursions too
            from gaitatlas.gaits.metrics import stride_excursions

            out.update(stride_excursions(result.pmap, result.z).as_dict())
        out["gait"] = gait
        out["section_map"] = "half-stride" if pmap.pattern.half_stride else "full-stride"
        if nearest is not None:
            out["nearest"] = nearest
        if as_json:
            print_json(out)
        else:
            _print_gait(out)
            if nearest is not None and nearest["free_params"]:
                changes = ", ".join(f"{k} {v:+.6f}" for k, v in nearest["param_change"].items())
                typer.echo(f"freed within ±{box:g}: {changes}")
        if not out.get("converged"):
            raise typer.Exit(1)

    run(go)


def _start(m, gait: str | None, pattern: str | None, guess: dict, params: dict,
           free_params: list[str] | None):
    """(pattern, guess, params, free parameters, unknown states) of a request:
    the named gait ``gait`` of model ``m`` with the given parts overriding its
    own, or the pattern and guess given."""
    named = m.named_gaits()
    if gait is not None:
        if gait not in named:
            raise CliError(f"unknown gait {gait!r} for model {m.name}; known: "
                           f"{', '.join(named) or 'none'}")
        from gaitatlas.gaits.poincare import PoincareMap

        start = named[gait]
        pat = pattern or start.pattern
        full_params = {**start.params, **params}
        full_guess = start.guess(PoincareMap(m.name, pat, full_params).keys)
        full_guess.update(guess)
        free = list(start.free_params) if free_params is None else free_params
        return pat, full_guess, full_params, free, tuple(start.unknown_states)
    if pattern is None:
        named_hint = f" or --gait NAME ({', '.join(named)})" if named else ""
        raise CliError(f"give --pattern with --guess{named_hint}")
    if not guess:
        raise CliError("--guess is needed with --pattern (the section state)")
    return pattern, dict(guess), dict(params), (free_params or []), ()


def _nearest(model: str, pmap, pattern: str, guess: dict, params: dict, free: list[str],
             unknown: tuple[str, ...], box: float, tol: float):
    """The periodic gait nearest to ``guess`` and what changed (as a dict)."""
    from gaitatlas.gaits.nearest import NearestOptions, find_nearest
    from gaitatlas.gaits.poincare import MapFailure

    missing = [k for k in pmap.keys if k not in guess]
    if missing:
        raise CliError(f"--guess lacks {', '.join(missing)} (pattern {pmap.pattern.name} needs "
                       f"{', '.join(pmap.keys)})")
    try:
        opts = NearestOptions(free_params=free, box=box, unknown_states=unknown, tol=tol)
        result, info = find_nearest(model, pattern, guess, params, opts, pmap=pmap)
    except MapFailure as exc:
        raise CliError(f"the map is undefined at the start: {exc.outcome.reason}") from None
    return result, info.as_dict()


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
    model: str = typer.Argument(..., help=MODEL_HELP),
    pattern: str = typer.Option(..., "--pattern", "-p", help="footfall pattern"),
    points: int = typer.Option(400, "--points", "-n", help="grid points along the in-place family"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """Locate every ẏ0 on bouncing in place where a Floquet multiplier crosses +1 or -1."""

    def go():
        m = check_model(model, "families")
        from gaitatlas.gaits import scan_in_place

        if points < 10:
            raise CliError(f"--points {points} must be >= 10")
        res = scan_in_place(m.name, pattern, parse_assignments(params, "--param", allow_infinite=True), points=points)
        out = res.as_dict()
        if as_json:
            print_json(out)
        else:
            at = f"{res.key}0"
            typer.echo(f"{res.pattern}: in-place family ends at {at} = {res.end_yd0:.6f} ({res.end_reason})")
            for c in res.crossings:
                vec = ", ".join(f"{k}={v:+.3f}" for k, v in c.eigenvector.items())
                typer.echo(f"  {at} = {c.yd0:+.6f}  multiplier {c.multiplier:+d}  eigenvector ({vec})")

    run(go)


def named_gaits(
    model: str = typer.Argument(..., help=MODEL_HELP),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """List the named starting points of a model (``find MODEL --gait NAME``)."""

    def go():
        m = check_model(model)
        out = {name: g.as_dict() for name, g in m.named_gaits().items()}
        if as_json:
            print_json(out)
        elif not out:
            typer.echo(f"model {m.name} has no named gaits; start `find` from --pattern and "
                       f"--guess")
        else:
            for name, d in out.items():
                typer.echo(f"{name}: pattern {d['pattern']}  " +
                           ", ".join(f"{k}={v:g}" for k, v in d["state"].items()))

    run(go)


def models(as_json: bool = typer.Option(False, "--json", help="machine-readable output")):
    """List the registered models: summary, parameters (default, unit, range), named gaits."""

    def go():
        from gaitatlas.models import models as registered

        out = []
        for m in registered():
            spec = m.spec
            out.append({
                "name": m.name,
                "summary": m.summary,
                "doc_section": m.doc_section,
                "legs": list(m.legs),
                "parameters": [{"name": p.name, "default": p.default, "unit": p.unit,
                                "range": p.range_text(), "doc": p.doc} for p in spec.parameters],
                "named_gaits": list(m.named_gaits()),
            })
        if as_json:
            print_json(out)
            return
        for d in out:
            where = f" (docs/models.md {d['doc_section']})" if d["doc_section"] else ""
            typer.echo(f"{d['name']}: {d['summary']}{where}")
            for p in d["parameters"]:
                unit = "" if p["unit"] == "1" else f" {p['unit']}"
                typer.echo(f"  {p['name']} = {p['default']:g}{unit}  in {p['range']}"
                           + (f"  {p['doc']}" if p["doc"] else ""))
            if d["named_gaits"]:
                typer.echo(f"  named gaits: {', '.join(d['named_gaits'])}")

    run(go)
