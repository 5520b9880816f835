"""Gait finding for the models beyond the ``biped``: the quadrupeds
(``quadruped_aoa``, ``quadruped_headed``) and ``biped_slip``.

``gaitatlas find MODEL ...`` (in :mod:`gaitatlas.commands.gaits`) routes every
model other than the biped to :func:`find_model_gait`:

    gaitatlas find quadruped_aoa --gait trot --json
    gaitatlas find quadruped_aoa --gait walk --free-params j,d_COM,alpha_H --box 0.005
    gaitatlas find quadruped_aoa --pattern symmetric-3113 --guess xd=0.67,y=0.98,... \\
        --param k_F=21,t_swing=0.51
    gaitatlas find biped_slip --pattern walking --guess xd=0.3,y=0.96,yd=0

The result is the periodic gait nearest to the given states and parameters
(:func:`gaitatlas.gaits.nearest.find_nearest`), printed as the biped's
``find`` prints (``--json``: the same keys, with ``params``) plus ``gait``,
``section_map`` and ``nearest`` (what was freed and how much it changed).
Named gaits free their rounded parameters by default (MODELS.md Q6);
``--free-params none`` frees none. ``--fix`` (a state key or ``energy``)
instead runs the biped's Newton solver with that family condition.

This module's own command, ``gaitatlas named-gaits MODEL``, lists the named
starting points.
"""

from __future__ import annotations

import typer

from ._common import CliError, parse_assignments, parse_names, print_json, run

#: models whose ``find`` is answered here
MODELS = ("quadruped_aoa", "quadruped_headed", "biped_slip")


def register(app: typer.Typer) -> None:
    app.command("named-gaits")(named_gaits)


def _named(model: str) -> dict:
    if model in ("quadruped_aoa", "quadruped_headed"):
        from gaitatlas.gaits.quadruped import NAMED_GAITS

        return NAMED_GAITS
    if model == "biped_slip":
        from gaitatlas.gaits.slip import NAMED_GAITS

        return NAMED_GAITS
    return {}


def resolve_start(model: str, gait: str | None, pattern: str | None, guess: dict,
                  params: dict, free_params: list[str] | None):
    """(pattern, guess, params, free parameters, unknown states) of a request."""
    from gaitatlas.gaits.poincare import PoincareMap

    named = _named(model)
    unknown: tuple[str, ...] = ()
    if gait is not None:
        if gait not in named:
            known = ", ".join(named) or "none"
            raise CliError(f"unknown gait {gait!r} for model {model}; known: {known}")
        start = named[gait]
        if model == "biped_slip":
            pat, state, named_params = start
            full_guess = dict(state)
            full_params = dict(named_params)
            full_params.update(params)
            default_free: tuple[str, ...] = ()
        else:
            pat = start.pattern
            full_params = dict(start.params)
            full_params.update(params)
            keys = PoincareMap(model, pattern or pat, full_params).keys
            full_guess = start.guess(keys)
            unknown = tuple(start.timers)
            default_free = start.free_params
        if pattern is not None and pattern != pat:
            pat = pattern
        full_guess.update(guess)
        free = list(default_free) if free_params is None else free_params
        return pat, full_guess, full_params, free, unknown
    if pattern is None:
        raise CliError("give --gait NAME or --pattern (with --guess)")
    if not guess:
        raise CliError("--guess is needed with --pattern (the section state)")
    return pattern, dict(guess), dict(params), (free_params or []), unknown


def find_model_gait(model: str, *, gait: str | None, pattern: str | None, guess: str | None,
                    params: str | None, free_params: str | None, box: float,
                    fix: str | None, tol: float, as_json: bool, printer) -> None:
    """The ``find`` command for the models of :data:`MODELS` (see the module doc)."""
    from gaitatlas.gaits.nearest import find_nearest
    from gaitatlas.gaits.poincare import MapFailure, PoincareMap

    if model not in MODELS:
        raise CliError(f"unknown model {model!r} for this command; known: biped, "
                       f"{', '.join(MODELS)}")
    if not (tol > 0):
        raise CliError(f"--tol {tol:g} must be > 0")
    if not (box > 0 and box < 1):
        raise CliError(f"--box {box:g} must be in (0, 1)")
    pat, g, p, free, unknown = resolve_start(
        model, gait, pattern, parse_assignments(guess, "--guess"),
        parse_assignments(params, "--param"), parse_names(free_params))
    pmap = PoincareMap(model, pat, p)
    missing = [k for k in pmap.keys if k not in g]
    if missing:
        raise CliError(f"--guess lacks {', '.join(missing)} (pattern {pmap.pattern.name} needs "
                       f"{', '.join(pmap.keys)})")
    extra = sorted(set(g) - set(pmap.keys))
    if extra:
        raise CliError(f"--guess has {', '.join(extra)}, which pattern {pmap.pattern.name} "
                       f"does not use (it needs {', '.join(pmap.keys)})")
    nearest = None
    if fix is not None:
        if free:
            raise CliError("--fix runs Newton on the states only; it cannot be combined with "
                           "--free-params")
        from gaitatlas.gaits.gait import Gait
        from gaitatlas.gaits.periodic import find_periodic

        sol = find_periodic(pmap, g, fix=fix, tol=tol)
        result = Gait(pmap.spec.name, pmap.params, pmap.pattern.name, sol.z, pmap.spec.version,
                      sol)
        result.__dict__["pmap"] = pmap
    else:
        try:
            result, info = find_nearest(model, pat, g, p, free_params=free, box=box,
                                        unknown_states=unknown, tol=tol, pmap=pmap)
        except MapFailure as exc:
            raise CliError(f"the map is undefined at the start: {exc.outcome.reason}") from None
        nearest = info.as_dict()
    out = result.to_dict()
    out["gait"] = gait
    out["section_map"] = "half-stride" if pmap.pattern.half_stride else "full-stride"
    if nearest is not None:
        out["nearest"] = nearest
    if as_json:
        print_json(out)
    else:
        printer(out)
        if nearest is not None and nearest["free_params"]:
            changes = ", ".join(f"{k} {v:+.6f}" for k, v in nearest["param_change"].items())
            typer.echo(f"freed within ±{box:g}: {changes}")
    if not out.get("converged"):
        raise typer.Exit(1)


def named_gaits(
    model: str = typer.Argument(..., help="quadruped_aoa, quadruped_headed or biped_slip"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
):
    """List the named starting points of a model (MODELS.md Q6 for the quadrupeds)."""

    def go():
        if model not in MODELS:
            raise CliError(f"unknown model {model!r} for this command; known: {', '.join(MODELS)}")
        named = _named(model)
        out = {}
        for name, g in named.items():
            if model == "biped_slip":
                out[name] = {"pattern": g[0], "state": g[1], "params": g[2]}
            else:
                out[name] = {"pattern": g.pattern, "state": g.state, "pos": list(g.pos),
                             "timers": g.timers, "params": g.params,
                             "free_params": list(g.free_params), "footfalls": list(g.footfalls),
                             "doc": g.doc}
        if as_json:
            print_json(out)
        else:
            for name, d in out.items():
                typer.echo(f"{name}: pattern {d['pattern']}  " +
                           ", ".join(f"{k}={v:g}" for k, v in d["state"].items()))

    run(go)


__all__ = ["find_model_gait", "named_gaits", "register", "MODELS"]
