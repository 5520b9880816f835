"""Shared pieces of the command line: errors, parsing, JSON output.

Bad input raises :class:`CliError` (or a ``ParameterError``); :func:`run`
turns either into one line ``error: ...`` on stderr and exit code 2.
"""

from __future__ import annotations

import json
import math

import typer

from gaitatlas.hybrid.model import ParameterError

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


def parse_names(text: str | None) -> list[str] | None:
    """Parse ``a,b,c`` into a list of names; ``none`` or empty gives [], absent None."""
    if text is None:
        return None
    text = text.strip()
    if text.lower() in ("", "none"):
        return []
    return [n.strip() for n in text.split(",") if n.strip()]


def check_model(model: str) -> None:
    if model not in MODELS_WITH_GAITS:
        raise CliError(f"unknown model {model!r} for this command; known: {', '.join(MODELS_WITH_GAITS)}")


def run(fn):
    try:
        return fn()
    except (CliError, ParameterError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)


def json_default(o):
    import numpy as np

    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o))


def print_json(obj) -> None:
    typer.echo(json.dumps(obj, indent=2, default=json_default))


