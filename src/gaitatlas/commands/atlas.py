"""Commands on gait atlases: ``explore`` and ``atlas summary|branches|bifurcations|points|gait-graph``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._common import MODEL_HELP, CliError, check_figure_out, check_model, parse_assignments, print_json, run
from ._explore_options import ExploreArgs, explore_options, flag

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")

atlas_app = typer.Typer(no_args_is_help=True, help="Read a gait atlas (SQLite file).")


def register(app: typer.Typer) -> None:
    app.command()(explore)
    app.add_typer(atlas_app, name="atlas")


@explore_options
def explore(
    model: str = typer.Argument(..., help=MODEL_HELP),
    out: Path = typer.Option(..., "--out", "-o", help="atlas file to write (SQLite)"),
    resume: bool = typer.Option(False, "--resume",
                                help="continue an interrupted exploration of OUT, or one its budget stopped "
                                     "with a larger --max-branches or --max-points; the other options keep "
                                     "their stored values (docs/models.md M29)"),
    params: Optional[str] = typer.Option(None, "--param", help="model parameters, e.g. k_leg=20"),
    workers: Optional[int] = typer.Option(None, "--workers", "-j",
                                          help="processes computing branches (default: all cores); "
                                               "the atlas is the same for any number"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
    profile: Optional[Path] = typer.Option(None, "--profile", metavar="FILE",
                                           help="write the run's timeline to FILE (JSON lines: each stage's "
                                                "wall and CPU, each worker job's times; docs/models.md M42)"),
    explore_args: ExploreArgs = None,
):
    """Grow a gait atlas from the model's in-place motions: follow every branch, switch at every bifurcation."""

    def go():
        import sqlite3

        m = check_model(model, "families")
        from gaitatlas.atlas.store import RESUMABLE_OPTIONS, AtlasError
        from gaitatlas.explorer import ResumeRefused
        from gaitatlas.explorer import explore as run_explore

        opts = explore_args.options(m)
        from gaitatlas.explorer.workers import default_workers

        n_workers = default_workers() if workers is None else workers
        if n_workers < 1:
            raise CliError(f"--workers {n_workers} must be >= 1")
        if resume and not out.exists():
            raise CliError(f"--resume: {out} does not exist")
        progress = None
        live = None
        from rich.console import Console

        con = Console(stderr=True)
        if not quiet and con.is_terminal:  # a log file gets no progress display, only the result
            from rich.live import Live

            live = Live(console=con, refresh_per_second=4, transient=False)
            live.start()

            def progress(p):
                live.update(f"branches done {p.branches_done}  queued {p.queued}  points {p.points}  "
                            f"elapsed {p.elapsed:.1f} s  {p.message[:80]}")
        try:
            atlas = run_explore(out, model, parse_assignments(params, "--param", allow_infinite=True), opts,
                                resume=resume, progress=progress, workers=n_workers,
                                changes=explore_args.resume_changes() if resume else None, profile=profile)
        except ResumeRefused as exc:   # (docs/models.md M29)
            what = ", ".join(f"{flag(k)} ({old!r} stored, {new!r} asked)" for k, old, new in exc.refused)
            budgets = " and ".join(flag(k) for k in RESUMABLE_OPTIONS)
            raise CliError(f"--resume cannot change {what}: the branches stored in {out} were followed with "
                           f"the stored value; only {budgets} change on resume (explore afresh into another "
                           "--out for the others)") from None
        except AtlasError as exc:
            raise CliError(str(exc)) from None
        except sqlite3.OperationalError as exc:  # e.g. the disk filled up while writing
            raise CliError(f"{out}: {exc}; every branch stored before is kept, continue with --resume "
                           "once the cause is removed") from None
        finally:
            if live is not None:
                live.stop()
        s = atlas.summary()
        atlas.close()
        typer.echo(f"{out}: {s['branches']} branches, {s['points']} points, "
                   f"{s['bifurcations']} bifurcations ({ended(s)})")

    run(go)


def ended(s: dict) -> str:
    """How an exploration ended, from its atlas's summary ``s``: ``complete``,
    or the budget that stopped it with tasks left and how to go on (M29)."""
    if s["status"] == "complete" or not s.get("budget_reached"):
        return s["status"]
    opt = "--" + s["budget_reached"].replace("_", "-")
    return (f"{s['status']}: stopped at {opt} {s['limits'][s['budget_reached']]} with {s['tasks_pending']} "
            f"tasks pending; go on with --resume {opt} N")


def _open(path: Path):
    from gaitatlas.atlas.store import Atlas, AtlasError

    try:
        return Atlas.open(path)
    except AtlasError as exc:
        raise CliError(str(exc)) from None


@atlas_app.command("summary")
def summary(file: Path = typer.Argument(..., help="atlas file"),
            as_json: bool = typer.Option(False, "--json")):
    """Counts of branches, points, bifurcations and gait classes."""

    def go():
        with _open(file) as a:
            s = a.summary()
        if as_json:
            print_json(s)
        else:
            for k, v in s.items():
                typer.echo(f"{k}: {v}")

    run(go)


@atlas_app.command("branches")
def branches(file: Path = typer.Argument(..., help="atlas file"),
             as_json: bool = typer.Option(False, "--json")):
    """Every branch with its gait classes, speed and energy ranges and connections."""

    def go():
        with _open(file) as a:
            bs = a.branches()
        if as_json:
            print_json(bs)
        else:
            for b in bs:
                typer.echo(f"{b['id']:4d} {b['pattern']:32s} {b['name']:45s} {b['points']:4d} pts  "
                           f"speed {b['speed_range'][0]:+.3f}..{b['speed_range'][1]:+.3f}  "
                           f"energy {b['energy_range'][0]:.3f}..{b['energy_range'][1]:.3f}  "
                           f"from {b['from']} to {b['to']}")

    run(go)


def _event_times(a, bs):
    """Each bifurcation's event times (:class:`gaitatlas.atlas.events.EventTimes`)."""
    from gaitatlas.atlas.events import EventTimes

    m = a.meta()
    ev = EventTimes(m["model"], m.get("params") or {})
    return [ev(b["pattern"], b["state"]) for b in bs]


def bifurcation_table(bs, times) -> list[str]:
    """The lines of the table of bifurcation points: id, kind, energy, speed,
    branches, the section state and the event times (one column per key)."""
    skeys: list[str] = []
    tkeys: list[str] = []
    for b, t in zip(bs, times):
        skeys += [k for k in b["state"] if k not in skeys]
        tkeys += [k for k in t if k not in tkeys]
    head = (f"{'id':>4} {'kind':16s} {'E':>9} {'speed':>9} {'branches':14s} "
            + " ".join(f"{k:>10s}" for k in skeys + tkeys))
    lines = [head]
    for b, t in zip(bs, times):
        cells = [f"{b['state'][k]:+10.6f}" if k in b["state"] else f"{'':>10}" for k in skeys]
        cells += [f"{t[k]:10.6f}" if k in t else f"{'-':>10}" for k in tkeys]
        brs = ",".join(str(x) for x in b["branches"])
        lines.append(f"{b['id']:4d} {b['kind']:16s} {b['energy']:9.6f} {b['speed']:+9.6f} {brs:14s} "
                     + " ".join(cells))
    return lines


#: the keys of a bifurcation's detail that say why no branch leaves it (docs/models.md M35)
WHY_KEYS = ("no_branch", "not_a_branch_point")


@atlas_app.command("bifurcations")
def bifurcations(file: Path = typer.Argument(..., help="atlas file"),
                 as_json: bool = typer.Option(False, "--json", help="as JSON, with each point's event times"),
                 table: bool = typer.Option(False, "--table",
                                            help="a table: state and event times of every bifurcation point"),
                 kind: Optional[str] = typer.Option(None, "--kind",
                                                    help="only these kinds (comma-separated, e.g. branch_point,fold)")):
    """Every bifurcation point: kind, location, connected branches (event
    times of the stride from the section with --json and --table)."""

    def go():
        if as_json and table:
            raise CliError("--json and --table exclude each other")
        with _open(file) as a:
            bs = a.bifurcations()
            if kind is not None:
                kinds = {k.strip() for k in kind.split(",") if k.strip()}
                bs = [b for b in bs if b["kind"] in kinds]
            times = _event_times(a, bs) if (as_json or table) else None
        if as_json:
            print_json([{**{k: b[k] for k in ("id", "kind", "pattern", "period", "branches", "state", "energy",
                                              "speed", "eigenvectors", "multipliers", "singular_value",
                                              "extra_multiplier", "detail")}, "event_times": t}
                        for b, t in zip(bs, times)])
        elif table:
            for line in bifurcation_table(bs, times):
                typer.echo(line)
        else:
            for b in bs:
                st = ", ".join(f"{k}={v:+.4f}" for k, v in b["state"].items())
                extra = "" if b["extra_multiplier"] is None else f"  |mu-{'(-1)' if b['kind'] == 'period_doubling' else '1'}|={b['extra_multiplier']:.1e}"
                why = next((f"  [{k.replace('_', ' ')}: {b['detail'][k]}]" for k in WHY_KEYS
                            if isinstance(b.get("detail"), dict) and k in b["detail"]), "")
                typer.echo(f"{b['id']:4d} {b['kind']:16s} branches {b['branches']}  E={b['energy']:.4f} "
                           f"v={b['speed']:+.4f}{extra}  ({st}){why}")

    run(go)


def _point_rows(a, branch: int | None) -> list[dict]:
    """The stored points (of one branch, or of all with their ``branch`` id),
    each with its ``footfalls`` per leg as fractions of the stride (the stored
    times as ``footfall_times``) and its ``duty_factors``
    (:mod:`gaitatlas.gaits.hildebrand`)."""
    from gaitatlas.atlas.store import AtlasError
    from gaitatlas.gaits.hildebrand import duty_factors, footfall_fractions
    from gaitatlas.models import get_model, model_names

    model = a.meta().get("model")
    declared = tuple(get_model(model).legs) if model in model_names() else ()
    if branch is not None and not -2 ** 63 <= branch < 2 ** 63:   # beyond SQLite's integers
        raise CliError(f"no branch with id {branch} in {a.path}")
    try:
        ids = [branch] if branch is not None else [b["id"] for b in a.branches()]
        rows = []
        for bid in ids:
            for p in a.points(bid):
                legs = declared or tuple(dict.fromkeys(f["leg"] for f in p["footfalls"]))
                T = p["stride_time"]
                rows.append({"branch": bid, **p, "footfall_times": p["footfalls"],
                             "footfalls": footfall_fractions(p["footfalls"], T, legs),
                             "duty_factors": duty_factors(p["footfalls"], T, legs)})
        return rows
    except AtlasError as exc:
        raise CliError(str(exc)) from None


@atlas_app.command("points")
def points(file: Path = typer.Argument(..., help="atlas file"),
           branch: Optional[int] = typer.Option(None, "--branch", "-b", help="branch id (default: every branch)"),
           as_json: bool = typer.Option(False, "--json",
                                        help="as JSON, with per leg footfalls (fractions of the stride) "
                                             "and duty factors")):
    """The solution points of one branch (or of all): speed, energy, gait class, footfalls."""

    def go():
        with _open(file) as a:
            with a.snapshot():
                pts = _point_rows(a, branch)
        if as_json:
            print_json(pts)
        else:
            for p in pts:
                duty = " ".join(f"{leg} {d:.3f}" for leg, d in p["duty_factors"].items())
                typer.echo(f"{p['branch']:4d} {p['idx']:4d} v={p['speed']:+.4f} E={p['energy']:.4f} "
                           f"{p['gait_class']}  duty {duty}")

    run(go)


@atlas_app.command("gait-graph")
def gait_graph(file: Path = typer.Argument(..., help="atlas file (of a model with hind and fore legs)"),
               as_json: bool = typer.Option(False, "--json", help="the points as JSON"),
               out: Optional[Path] = typer.Option(None, "--out", "-o",
                                                  help="draw the gait graph to this file (png, pdf, svg)")):
    """Hildebrand's gait graph: every gait as (hind duty factor, fore-footfall
    lag behind the hind footfall as a fraction of the stride), symmetric and
    asymmetric gaits apart (docs/models.md M13)."""

    def go():
        from gaitatlas.viz.atlas import load_atlas
        from gaitatlas.viz.gaitgraph import GaitGraphError, gait_graph_points

        if not as_json and out is None:
            raise CliError("say what to write: --json, --out FIG.png, or both")
        if out is not None:
            check_figure_out(out, FIGURE_SUFFIXES, "the gait graph")
        from gaitatlas.atlas.store import AtlasError

        try:
            with _open(file) as a:
                data = load_atlas(a)
            pts = gait_graph_points(data)
        except (GaitGraphError, AtlasError) as exc:
            raise CliError(str(exc)) from None
        if out is not None:
            from gaitatlas.viz.draw import save_figure
            from gaitatlas.viz.gaitgraph import gait_graph_figure

            save_figure(gait_graph_figure(data, points=pts), out)
        if as_json:
            print_json(pts)
        else:
            typer.echo(f"{out}: {len(pts)} gaits ({sum(p['symmetric'] for p in pts)} symmetric)")

    run(go)
