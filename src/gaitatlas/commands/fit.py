"""``gaitatlas fit``: fit a periodic gait of a model to measured vertical forces.

    gaitatlas fit biped_slip --data human-walking --gait walk --out fit-human
    gaitatlas fit quadruped_aoa --data horse.csv --gait trot --mass 500 --out fit-horse
    gaitatlas fit biped_slip --data my.csv --legs r --gait walk --free states,k_leg \\
        --leg-length 0.95 --out fit-mine

``--data`` is a CSV file (docs/data.md) or the name of a shipped data set
(``human-walking``: one foot of a person walking, mirrored half a stride for the other
foot). Writes ``DIR/fit.json`` (atomically), ``DIR/fit.png`` (measured mean ± sd vs model
per leg) and ``DIR/sensitivity.png`` (unless ``--no-sensitivity``). Bad data prints one
line ``error: <file>: <problem>`` and exits with 2; a fit that did not converge writes
its results and exits with 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._common import MODEL_HELP, CliError, check_model, parse_assignments, parse_names, run


def register(app: typer.Typer) -> None:
    app.command("fit")(fit)


def _load(data: str, legs: list[str] | None, single_leg: str | None, reference_leg,
          mirror: bool | None, mass: float | None, weight: float | None):
    from gaitatlas.fitting import (
        AveragingOptions,
        GrfDataError,
        available,
        load_builtin,
        load_grf_csv,
        stride_average,
    )
    from gaitatlas.fitting.recording import default_leg_names

    try:
        if data in available():
            rec = load_builtin(data)
            if legs:
                raise CliError("--legs cannot rename the legs of a shipped data set")
        else:
            path = Path(data)
            if not path.exists():
                raise CliError(f"--data {data}: no such file (or shipped data set; shipped: "
                               f"{', '.join(available())})")
            if path.is_dir():
                raise CliError(f"--data {data} is a directory, not a CSV file")
            rec = load_grf_csv(path, legs=legs)
            # one unnamed force column: the leg the model takes it for (Model.fit_single_leg)
            if not legs and rec.legs == tuple(default_leg_names(1)) and single_leg is not None:
                rec = load_grf_csv(path, legs=[single_leg])
        do_mirror = (len(rec.legs) == 1) if mirror is None else mirror
        opts = AveragingOptions(reference_leg=reference_leg, mirror_half_stride=do_mirror)
        return stride_average(rec, opts, mass=mass, weight=weight)
    except GrfDataError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"--data {data}: {exc.strerror or exc}") from None


def fit(
    model: str = typer.Argument(..., help=MODEL_HELP),
    data: str = typer.Option(..., "--data", "-d",
                             help="CSV file (time [s], one force column per leg) or a shipped "
                                  "data set: human-walking"),
    gait: Optional[str] = typer.Option(None, "--gait", help="named start of the model (its "
                                       "fitting starts, e.g. its named gaits: `gaitatlas "
                                       "named-gaits MODEL`); or a pattern name with --state"),
    pattern: Optional[str] = typer.Option(None, "--pattern", "-p", help="footfall pattern"),
    state: Optional[str] = typer.Option(None, "--state", "-s",
                                        help="start section state, e.g. xd=0.3,y=0.96,yd=0"),
    params: Optional[str] = typer.Option(None, "--param",
                                         help="start parameters, e.g. k_leg=20,alpha0=0.35"),
    free: Optional[str] = typer.Option(
        None, "--free", help="values to fit, comma-separated states and parameters ('states' = "
                             "all section states; default: all states and the gait's parameters)"),
    leg_length: Optional[float] = typer.Option(None, "--leg-length",
                                               help="leg length l0 [m] for seconds and m/s"),
    mass: Optional[float] = typer.Option(None, "--mass",
                                         help="body mass [kg]: body weight, and l0 by the horse "
                                              "rule if no --leg-length"),
    legs: Optional[str] = typer.Option(None, "--legs", help="names of the force columns: the "
                                                            "model's legs (`gaitatlas models`)"),
    reference_leg: Optional[str] = typer.Option(None, "--reference-leg",
                                                help="leg whose touch-downs start the strides"),
    mirror: Optional[bool] = typer.Option(None, "--mirror/--no-mirror",
                                          help="add the other leg of each pair half a stride "
                                               "later (default: only for one-leg data)"),
    match_stride_time: Optional[bool] = typer.Option(
        None, "--match-stride-time/--free-stride-time",
        help="constrain the model stride time to the measured one (default: when l0 is known)"),
    phase_offset: bool = typer.Option(False, "--phase-offset",
                                      help="also fit a shift of the stride start"),
    starts: int = typer.Option(0, "--starts", help="extra random starts"),
    seed: int = typer.Option(0, "--seed", help="seed of the random starts"),
    method: str = typer.Option("SLSQP", "--method", help="SLSQP, trust-constr or ipopt"),
    sensitivity: bool = typer.Option(True, "--sensitivity/--no-sensitivity",
                                     help="run the sensitivity study (sensitivity.png)"),
    delta: float = typer.Option(0.01, "--delta", help="sensitivity step (fraction)"),
    out: Path = typer.Option(..., "--out", "-o", help="output directory"),
) -> None:
    """Fit a periodic gait to measured vertical ground reaction forces (docs/fitting.md)."""

    def go():
        from gaitatlas.fitting.fit import METHODS, FitOptions, fit_gait
        from gaitatlas.fitting.report import fit_figure, sensitivity_figure, write_fit_json
        from gaitatlas.gaits.poincare import MapFailure, PoincareMap

        m = check_model(model, "section")
        if gait is None and pattern is None:
            raise CliError("give --gait NAME (or --pattern with --state)")
        if method.lower() not in [m.lower() for m in METHODS]:
            raise CliError(f"--method {method!r} must be one of {', '.join(METHODS)}")
        if starts < 0 or starts > 100:
            raise CliError(f"--starts {starts} must be between 0 and 100")
        if not (0 < delta < 0.5):
            raise CliError(f"--delta {delta:g} must be in (0, 0.5)")
        for name, v in (("--leg-length", leg_length), ("--mass", mass)):
            if v is not None and not (v > 0 and v < 1e6):
                raise CliError(f"{name} {v:g} must be a positive number")
        if out.exists() and not out.is_dir():
            raise CliError(f"--out {out} exists and is not a directory")
        st = parse_assignments(state, "--state")
        par = parse_assignments(params, "--param", allow_infinite=True)
        avg = _load(data, parse_names(legs), m.fit_single_leg, reference_leg, mirror, mass, None)
        free_names = parse_names(free)
        fs = fp = None
        if free_names is not None:
            from gaitatlas.fitting.fit import resolve_start

            pat, _, merged, *_ = resolve_start(model, gait, pattern, st, par)
            keys = PoincareMap(model, pat, merged).keys
            fs, fp = [], []
            for n in free_names:
                if n == "states":
                    fs += [k for k in keys if k not in fs]
                elif n in keys:
                    fs.append(n)
                else:
                    fp.append(n)
        try:
            opts = FitOptions(pattern=pattern, state=st or None, params=par or None,
                              free_states=fs, free_params=fp, starts=starts, seed=seed,
                              method=method, leg_length=leg_length, mass=mass,
                              match_stride_time=match_stride_time, phase_offset=phase_offset)
            res = fit_gait(model, avg, gait, opts)
        except MapFailure as exc:
            raise CliError(f"the model's map failed: {exc.outcome.reason}") from None
        out.mkdir(parents=True, exist_ok=True)
        sens = None
        if sensitivity:
            from gaitatlas.fitting.sensitivity import sensitivity as run_sensitivity

            sens = run_sensitivity(res, delta)
            sensitivity_figure(sens, out / "sensitivity.png")
        fit_figure(res, out / "fit.png")
        write_fit_json(res, out / "fit.json", sens)
        r2 = ", ".join(f"{k} {v:.4f}" for k, v in res.r2.items())
        typer.echo(f"{res.model} {res.gait} fitted to {avg.source} ({avg.n_strides} strides): "
                   f"{'converged' if res.converged else 'NOT converged: ' + res.message}")
        typer.echo(f"  cost {res.cost:.4g}, R² {r2} (mean {res.r2_mean:.4f})")
        typer.echo("  params " + ", ".join(f"{k}={res.params[k]:.5g}" for k in res.params))
        if res.stride_time_s is not None:
            typer.echo(f"  stride {res.stride_time_s:.3f} s (measured "
                       f"{res.measured_stride_time_s:.3f} s), speed {res.speed_m_s:.3f} m/s "
                       f"at l0 = {res.leg_length_m:.3f} m ({res.leg_length_source})")
        typer.echo(f"  wrote {out / 'fit.json'}, {out / 'fit.png'}"
                   + (f", {out / 'sensitivity.png'}" if sens else ""))
        if not res.converged:
            raise typer.Exit(1)

    run(go)
