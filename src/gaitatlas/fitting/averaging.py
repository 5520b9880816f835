"""Stride averages on normalised stride time, and the half-stride mirror of a leg.

Each kept stride [t_k, t_k + T_k] is resampled (linear interpolation of the raw samples)
onto the grid ``phase = t/T`` = ``linspace(0, 1, n_points)`` (default 101 points, both
ends included, so phase 0 and 1 are the touch-downs that start and end the stride), then
averaged over strides: mean and standard deviation (ddof = 1; 0 for a single stride) per
leg and grid point.

Stride means (∫₀¹ F d(t/T), the time average of a force over a stride) use the trapezoid
rule on this grid (:func:`stride_mean`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .recording import GrfRecording
from .segmentation import Strides

__all__ = ["StrideAverage", "average_strides", "mirror_half_stride", "stride_mean", "contralateral_name"]

DEFAULT_N_POINTS = 101

#: the other side of a side word in data column names
_SIDES = {"l": "r", "r": "l", "L": "R", "R": "L", "left": "right", "right": "left"}


def contralateral_name(leg: str, names: Mapping[str, str] | None = None) -> str:
    """Name of the other leg of a pair.

    ``names`` (e.g. a model's :attr:`~gaitatlas.models.base.Model.contralateral`)
    decides where it names ``leg``. Otherwise the column naming conventions of
    GRF data: a side word is swapped (``l``↔``r``, ``L``↔``R``, ``left``↔``right``),
    as is a side letter that opens an upper-case label (``L``/``R`` followed by
    capitals, such as a limb's code: the left hind limb's ``LH`` ↔ ``RH``);
    anything else gets ``leg + "_mirror"``.
    """
    if names and leg in names:
        return names[leg]
    if leg in _SIDES:
        return _SIDES[leg]
    if len(leg) > 1 and leg[0] in "LR" and leg[1:].isalpha() and leg[1:].isupper():
        return _SIDES[leg[0]] + leg[1:]
    return f"{leg}_mirror"


def stride_mean(values: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Stride mean ∫₀¹ values d(phase) by the trapezoid rule along the last axis."""
    values = np.asarray(values, dtype=float)
    phase = np.asarray(phase, dtype=float)
    return np.trapezoid(values, phase, axis=-1) / (phase[-1] - phase[0])


def _sd(x: np.ndarray, axis: int = 0) -> np.ndarray:
    n = x.shape[axis]
    return x.std(axis=axis, ddof=1) if n > 1 else np.zeros(np.delete(x.shape, axis))


@dataclass(frozen=True, eq=False)
class StrideAverage:
    """Mean stride of a GRF recording on normalised stride time.

    Fields
    ------
    phase : ndarray (N,)                  normalised stride time t/T, 0 … 1.
    legs : tuple[str, ...]                leg names (rows of ``mean``/``sd``).
    mean, sd : ndarray (n_legs, N)        mean and sd over strides of each leg's force.
    per_stride : ndarray (n_strides, n_legs, N)   every resampled stride.
    stride_times : ndarray (n_strides,)   stride durations [s].
    stride_time_mean, stride_time_sd : float   [s] (sd with ddof = 1; 0 for one stride).
    duty_factor, duty_factor_sd : ndarray (n_legs,)  contact fraction of the stride.
    n_strides : int                       strides averaged.
    units : "N" | "bw"                    force units of mean/sd/per_stride.
    body_weight : float | None            newtons divided by to get "bw" (None if the
                                          forces were never in N, or not normalised).
    body_weight_source : str | None       "weight", "mass" or "stride mean of total force".
    mirrored : tuple[str, ...]            legs built by :func:`mirror_half_stride`.
    reference_leg : str                   leg whose touch-downs start each stride.
    source : str                          the recording's source (file path).
    """

    phase: np.ndarray
    legs: tuple
    mean: np.ndarray
    sd: np.ndarray
    per_stride: np.ndarray
    stride_times: np.ndarray
    stride_time_mean: float
    stride_time_sd: float
    duty_factor: np.ndarray
    duty_factor_sd: np.ndarray
    n_strides: int
    units: str
    reference_leg: str
    source: str
    body_weight: float | None = None
    body_weight_source: str | None = None
    mirrored: tuple = ()

    def __post_init__(self) -> None:
        for name in ("phase", "mean", "sd", "per_stride", "stride_times", "duty_factor", "duty_factor_sd"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "legs", tuple(self.legs))
        object.__setattr__(self, "mirrored", tuple(self.mirrored))

    def replace(self, **changes) -> "StrideAverage":
        """A copy with some fields changed (dataclasses.replace)."""
        return dataclasses.replace(self, **changes)

    def index(self, leg: str) -> int:
        try:
            return self.legs.index(leg)
        except ValueError:
            raise ValueError(f"{self.source}: no leg {leg!r}; legs are {self.legs}") from None

    def curve(self, leg: str) -> np.ndarray:
        """Mean force curve of ``leg`` (N,)."""
        return self.mean[self.index(leg)]

    def duty(self, leg: str) -> float:
        """Mean duty factor of ``leg``."""
        return float(self.duty_factor[self.index(leg)])

    @property
    def n_points(self) -> int:
        return int(self.phase.size)

    @property
    def total(self) -> np.ndarray:
        """Mean total vertical force (sum over legs) (N,)."""
        return self.mean.sum(axis=0)

    @property
    def total_sd(self) -> np.ndarray:
        """Standard deviation over strides of the total vertical force (N,)."""
        return _sd(self.per_stride.sum(axis=1))

    def stride_mean(self, leg: str | None = None) -> float:
        """Stride mean of ``leg``'s mean force, or of the total force if ``leg`` is None.

        For a periodic gait the stride mean of the total force is body weight (1 in "bw").
        """
        values = self.total if leg is None else self.curve(leg)
        return float(stride_mean(values, self.phase))


def average_strides(recording: GrfRecording, strides: Strides, n_points: int = DEFAULT_N_POINTS) -> StrideAverage:
    """Resample every kept stride onto ``n_points`` of normalised stride time and average."""
    if int(n_points) != n_points or n_points < 3:
        raise ValueError(f"n_points must be an integer >= 3, got {n_points}")
    if strides.source != recording.source:
        raise ValueError(f"strides of {strides.source!r} do not belong to recording {recording.source!r}")
    phase = np.linspace(0.0, 1.0, int(n_points))
    T = strides.durations
    times = strides.start[:, None] + phase[None, :] * T[:, None]  # (n_strides, N)
    per = np.stack([np.interp(times, recording.time, f) for f in recording.forces], axis=1)
    # per: (n_strides, n_legs, N)
    duty = np.stack([strides.duty_factors(leg) for leg in recording.legs])  # (n_legs, n_strides)
    return StrideAverage(
        phase=phase,
        legs=recording.legs,
        mean=per.mean(axis=0),
        sd=_sd(per),
        per_stride=per,
        stride_times=T,
        stride_time_mean=float(T.mean()),
        stride_time_sd=float(T.std(ddof=1)) if T.size > 1 else 0.0,
        duty_factor=duty.mean(axis=1),
        duty_factor_sd=_sd(duty, axis=1),
        n_strides=int(T.size),
        units=recording.units,
        reference_leg=strides.reference_leg,
        source=recording.source,
    )


def _shift_half(values: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """values(phase) → values((phase − ½) mod 1), periodic linear interpolation, last axis."""
    x = (phase - 0.5) % 1.0
    flat = values.reshape(-1, values.shape[-1])
    out = np.stack([np.interp(x, phase[:-1], row[:-1], period=1.0) for row in flat])
    return out.reshape(values.shape)


def mirror_half_stride(avg: StrideAverage, names: Mapping[str, str] | None = None, *,
                       model=None) -> StrideAverage:
    """Add the contralateral leg of every leg: the same force half a stride later.

    For a symmetric gait (left and right legs do the same half a stride apart) with one
    leg of each pair measured. ``names`` maps measured leg → new name; legs it does not
    name get the ``contralateral`` leg of ``model`` (a model name or
    :class:`~gaitatlas.models.base.Model`, if given and it names the leg), else the name
    :func:`contralateral_name` gives. The new legs get the same duty factors; the
    result has ``mirrored`` set to the new names. Already normalised averages stay
    normalised; mirror *before* estimating body weight from the total force.
    """
    names = dict(names or {})
    if model is not None:
        from gaitatlas.models import get_model

        names = {**get_model(model).contralateral, **names}
    new = tuple(contralateral_name(leg, names) for leg in avg.legs)
    clash = set(new) & set(avg.legs) or (len(set(new)) != len(new))
    if clash:
        raise ValueError(f"mirrored leg names {new} clash with the legs {avg.legs}; pass names=")
    return avg.replace(
        legs=avg.legs + new,
        mean=np.concatenate([avg.mean, _shift_half(avg.mean, avg.phase)]),
        sd=np.concatenate([avg.sd, _shift_half(avg.sd, avg.phase)]),
        per_stride=np.concatenate([avg.per_stride, _shift_half(avg.per_stride, avg.phase)], axis=1),
        duty_factor=np.concatenate([avg.duty_factor, avg.duty_factor]),
        duty_factor_sd=np.concatenate([avg.duty_factor_sd, avg.duty_factor_sd]),
        mirrored=avg.mirrored + new,
    )
