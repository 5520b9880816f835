"""A measured vertical ground reaction force recording and its validation.

A :class:`GrfRecording` is raw data: time in seconds and one vertical force signal per
leg, in newtons (``units="N"``) or in body weights (``units="bw"``). Every recording is
validated when it is built (from a CSV file or from arrays); bad data raises
:class:`~gaitatlas.fitting.errors.GrfDataError` with a one-line message naming the source
and the problem.

Validation rules
----------------
- at least one sample, at least one leg, all values finite (no NaN / inf);
- time strictly increasing;
- every leg has a positive peak force;
- no force below ``-NEGATIVE_TOLERANCE × peak`` of its leg (5 %): small negative values
  are offset / noise of a force plate in swing and are kept unchanged, anything more
  negative is a sign error, a wrong offset or a wrong column.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .errors import GrfDataError

__all__ = ["GrfRecording", "NEGATIVE_TOLERANCE", "UNITS"]

#: Forces below ``-NEGATIVE_TOLERANCE * peak`` (per leg) are rejected as bad data.
NEGATIVE_TOLERANCE = 0.05

#: Accepted force units: newtons or body weights.
UNITS = ("N", "bw")

ARRAY_SOURCE = "<array>"


def normalise_units(units: str) -> str:
    """``"N"``/``"n"`` → ``"N"``; ``"bw"``/``"BW"`` → ``"bw"``; anything else: ValueError."""
    u = str(units).strip()
    if u in ("N", "n"):
        return "N"
    if u.lower() == "bw":
        return "bw"
    raise ValueError(f"units must be 'N' (newtons) or 'bw' (body weights), got {units!r}")


def _where(i: int, time: np.ndarray, lines: Sequence[int] | None) -> str:
    loc = f"t = {time[i]:.6g} s"
    if lines is not None:
        loc = f"line {lines[i]}, {loc}"
    return loc


def _where_row(i: int, lines: Sequence[int] | None) -> str:
    return f"line {lines[i]}" if lines is not None else f"sample {i}"


def validate_signals(
    time: np.ndarray,
    forces: np.ndarray,
    legs: Sequence[str],
    source: str,
    lines: Sequence[int] | None = None,
) -> None:
    """Raise GrfDataError for the first problem found (see module docstring).

    ``lines`` optionally maps sample index → line number in the file, for messages.
    """
    if time.ndim != 1 or forces.ndim != 2 or forces.shape[1] != time.size:
        raise GrfDataError(
            source, f"time has shape {time.shape} and forces {forces.shape}; need (n,) and (n_legs, n)"
        )
    if time.size == 0:
        raise GrfDataError(source, "no data rows")
    if forces.shape[0] == 0:
        raise GrfDataError(source, "no force column (need time and at least one force)")
    if forces.shape[0] != len(legs):
        raise GrfDataError(source, f"{forces.shape[0]} force columns but {len(legs)} leg names {tuple(legs)}")
    if len(set(legs)) != len(legs):
        raise GrfDataError(source, f"duplicate leg names {tuple(legs)}")
    bad = ~np.isfinite(time)
    if bad.any():
        i = int(np.argmax(bad))
        raise GrfDataError(source, f"time is {time[i]} (NaN/inf) at {_where_row(i, lines)}")
    for k, leg in enumerate(legs):
        bad = ~np.isfinite(forces[k])
        if bad.any():
            i = int(np.argmax(bad))
            raise GrfDataError(
                source, f"force of leg {leg!r} is {forces[k, i]} (NaN/inf) at {_where(i, time, lines)}"
            )
    if time.size > 1:
        dt = np.diff(time)
        bad = dt <= 0
        if bad.any():
            i = int(np.argmax(bad)) + 1
            raise GrfDataError(
                source,
                f"time is not strictly increasing at {_where(i, time, lines)} "
                f"(previous sample t = {time[i - 1]:.6g} s)",
            )
    for k, leg in enumerate(legs):
        f = forces[k]
        peak = float(f.max())
        if not peak > 0:
            raise GrfDataError(source, f"leg {leg!r} has no positive force (max {peak:.6g})")
        limit = -NEGATIVE_TOLERANCE * peak
        bad = f < limit
        if bad.any():
            i = int(np.argmax(bad))
            raise GrfDataError(
                source,
                f"negative force {f[i]:.6g} of leg {leg!r} at {_where(i, time, lines)} is beyond the "
                f"noise tolerance ({limit:.6g} = -{NEGATIVE_TOLERANCE:.0%} of the peak {peak:.6g}); "
                "check the sign, the zero offset and the column order",
            )


@dataclass(frozen=True, eq=False)
class GrfRecording:
    """Raw vertical GRF: ``time`` [s] (n,), ``forces`` (n_legs, n) in ``units``.

    Fields
    ------
    time : ndarray (n,)         sample times in seconds, strictly increasing.
    forces : ndarray (n_legs, n) vertical force per leg, newtons or body weights.
    legs : tuple[str, ...]      leg names, one per row of ``forces``.
    units : "N" | "bw"          force units.
    source : str                file path (or ``"<array>"``), used in error messages.

    Arrays are copied and made read-only; construction validates (GrfDataError).
    """

    time: np.ndarray
    forces: np.ndarray
    legs: tuple[str, ...]
    units: str = "N"
    source: str = ARRAY_SOURCE

    def __post_init__(self) -> None:
        source = str(self.source)
        time = np.array(self.time, dtype=float)
        forces = np.array(self.forces, dtype=float)
        if forces.ndim == 1:
            forces = forces[None, :]
        legs = (self.legs,) if isinstance(self.legs, str) else tuple(str(x) for x in self.legs)
        units = normalise_units(self.units)
        validate_signals(time, forces, legs, source)
        time.setflags(write=False)
        forces.setflags(write=False)
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "forces", forces)
        object.__setattr__(self, "legs", legs)
        object.__setattr__(self, "units", units)
        object.__setattr__(self, "source", source)

    @classmethod
    def from_arrays(
        cls,
        time,
        forces,
        legs: Sequence[str] | str | None = None,
        units: str = "N",
        source: str = ARRAY_SOURCE,
    ) -> "GrfRecording":
        """Build from arrays; ``forces`` is (n,) for one leg or (n_legs, n).

        ``legs`` defaults to ``leg1, leg2, ...``.
        """
        f = np.asarray(forces, dtype=float)
        n_legs = 1 if f.ndim == 1 else f.shape[0]
        if legs is None:
            legs = default_leg_names(n_legs)
        return cls(time=time, forces=f, legs=legs, units=units, source=source)

    # --- access ----------------------------------------------------------------------
    def index(self, leg: str) -> int:
        """Row of ``leg`` in ``forces`` (ValueError naming the legs if unknown)."""
        try:
            return self.legs.index(leg)
        except ValueError:
            raise ValueError(f"{self.source}: no leg {leg!r}; legs are {self.legs}") from None

    def force(self, leg: str) -> np.ndarray:
        """Force signal of ``leg`` (read-only view)."""
        return self.forces[self.index(leg)]

    def peak(self, leg: str) -> float:
        """Maximum force of ``leg``."""
        return float(self.force(leg).max())

    @property
    def n_samples(self) -> int:
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Last minus first sample time [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def sample_rate(self) -> float:
        """Median sampling rate [Hz] (nan for a single sample)."""
        if self.time.size < 2:
            return float("nan")
        return float(1.0 / np.median(np.diff(self.time)))

    @property
    def total(self) -> np.ndarray:
        """Sum of all legs' forces (n,)."""
        return self.forces.sum(axis=0)


def default_leg_names(n: int) -> tuple[str, ...]:
    """``("leg1", ..., "legN")``: names for force columns without a header."""
    return tuple(f"leg{i + 1}" for i in range(n))
