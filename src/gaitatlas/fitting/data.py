"""Reading a vertical ground reaction force recording from a CSV file.

File format (see docs/data.md): one row per sample; one time column in seconds and one
vertical force column per leg, in newtons (``units="N"``) or body weights
(``units="bw"``). Delimiter: comma, semicolon, tab or whitespace (detected from the first
row unless given). An optional header row names the columns; it is detected
automatically (a first row with any non-numeric field is a header). Blank lines and lines
starting with ``#`` are ignored.

Every problem raises :class:`~gaitatlas.fitting.errors.GrfDataError` with one line naming
the file and the problem (and the line / column where it is).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from .errors import GrfDataError
from .recording import GrfRecording, default_leg_names, normalise_units, validate_signals

__all__ = ["load_grf_csv"]

_DELIMITERS = (",", ";", "\t")


def _detect_delimiter(line: str) -> str | None:
    for d in _DELIMITERS:
        if d in line:
            return d
    return None  # whitespace


def _split(line: str, delimiter: str | None) -> list[str]:
    if delimiter is None or delimiter.isspace():
        return line.split()
    return [x.strip() for x in line.split(delimiter)]


def _is_number(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def load_grf_csv(
    path: str | os.PathLike,
    legs: Sequence[str] | str | None = None,
    time_column: int | str = 0,
    units: str = "N",
    has_header: bool | None = None,
    delimiter: str | None = None,
) -> GrfRecording:
    """Load a vertical GRF recording from a CSV file → :class:`GrfRecording`.

    Parameters
    ----------
    path : file to read.
    legs : names of the force columns in file order (default: the header names, or
        ``leg1, leg2, ...`` without a header). Given names replace header names.
    time_column : index (0-based, negative counts from the end) or header name of the
        time column [s]; every other column is a force column.
    units : ``"N"`` (newtons) or ``"bw"`` (body weights) for the force columns.
    has_header : ``None`` detects a header (first row has a non-numeric field);
        ``True`` / ``False`` forces the decision.
    delimiter : ``","``, ``";"``, ``"\\t"`` or ``" "`` (whitespace); default: detected.

    Raises
    ------
    GrfDataError : empty file, fewer than two columns, ragged rows, non-numeric values,
        NaN / inf / empty values, non-increasing time, negative forces beyond the noise
        tolerance (see :mod:`gaitatlas.fitting.recording`).
    FileNotFoundError : no such file.
    """
    source = str(path)
    units = normalise_units(units)
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise GrfDataError(source, f"not a UTF-8 text file (byte {exc.start})") from None

    content = [
        (n, line.strip())
        for n, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not content:
        raise GrfDataError(source, "empty file (no data rows)")

    if delimiter is None:
        delimiter = _detect_delimiter(content[0][1])
    first_line, first = content[0][0], _split(content[0][1], delimiter)
    if has_header is None:
        has_header = not all(_is_number(x) for x in first)
    header: list[str] | None = None
    if has_header:
        header = [x.strip().strip('"').strip("'").strip() for x in first]
        content = content[1:]
    n_cols = len(first)
    if n_cols < 2:
        raise GrfDataError(
            source,
            f"only one column found (line {first_line}); "
            "need a time column and at least one force column",
        )
    if not content:
        raise GrfDataError(source, "no data rows (header only)")

    data = np.empty((len(content), n_cols))
    lines = np.empty(len(content), dtype=int)
    for r, (n, line) in enumerate(content):
        fields = _split(line, delimiter)
        if len(fields) != n_cols:
            raise GrfDataError(source, f"line {n} has {len(fields)} columns, expected {n_cols}")
        for c, x in enumerate(fields):
            if x == "":
                raise GrfDataError(source, f"empty (missing) value at line {n}, column {c + 1}")
            try:
                v = float(x)
            except ValueError:
                raise GrfDataError(source, f"non-numeric value {x!r} at line {n}, column {c + 1}") from None
            if not math.isfinite(v):
                raise GrfDataError(source, f"NaN/inf value {x!r} at line {n}, column {c + 1}")
            data[r, c] = v
        lines[r] = n

    # --- columns -----------------------------------------------------------------------
    if isinstance(time_column, str):
        if header is None:
            raise ValueError(f"{source}: time_column={time_column!r} is a name but the file has no header")
        if time_column not in header:
            raise GrfDataError(source, f"no column named {time_column!r}; header is {header}")
        t_idx = header.index(time_column)
    else:
        t_idx = int(time_column)
        if not -n_cols <= t_idx < n_cols:
            raise ValueError(f"{source}: time_column={time_column} out of range for {n_cols} columns")
        t_idx %= n_cols
    force_idx = [c for c in range(n_cols) if c != t_idx]

    if legs is None:
        names = tuple(header[c] for c in force_idx) if header is not None else default_leg_names(len(force_idx))
    else:
        names = (legs,) if isinstance(legs, str) else tuple(str(x) for x in legs)
        if len(names) != len(force_idx):
            raise GrfDataError(
                source, f"{len(force_idx)} force columns but {len(names)} leg names given {names}"
            )

    time = data[:, t_idx]
    forces = data[:, force_idx].T
    validate_signals(time, forces, names, source, lines=lines)
    return GrfRecording(time=time, forces=forces, legs=names, units=units, source=source)
