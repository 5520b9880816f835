"""Stride segmentation of a GRF recording by a force threshold.

Rules (documented in docs/data.md, pinned by tests):

- **Contact** of a leg: the force is at or above the leg's threshold. The threshold is
  ``threshold`` (in the recording's force units: N or body weights) if given, else
  ``threshold_fraction`` (default 5 %) of that leg's peak force. Crossing times are
  linearly interpolated between samples.
- **Debouncing**: gaps between contacts shorter than ``min_phase`` seconds (default
  0.02 s) are closed, then contacts shorter than ``min_phase`` are dropped (noise spikes
  in swing). ``min_phase=0`` switches this off.
- **Touch-down** of the reference leg = the start of a contact, i.e. an upward crossing
  of its threshold (a contact already under way at the first sample has no touch-down).
- **Stride** = from one touch-down of the reference leg to the next. The samples before
  the first and after the last touch-down (incomplete strides) are discarded.
- **Outliers**: a stride whose duration deviates from the median duration of all complete
  strides by more than ``max_deviation`` (default 0.2, i.e. 20 %) is rejected (turns,
  stumbles, missed or doubled detections). ``max_deviation=None`` keeps all.
- No complete stride (fewer than two touch-downs) or every stride rejected is a
  :class:`~gaitatlas.fitting.errors.GrfDataError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .errors import GrfDataError
from .recording import GrfRecording

__all__ = [
    "Strides",
    "RejectedStride",
    "segment_strides",
    "detect_contacts",
    "DEFAULT_THRESHOLD_FRACTION",
    "DEFAULT_MAX_DEVIATION",
    "DEFAULT_MIN_PHASE",
]

DEFAULT_THRESHOLD_FRACTION = 0.05
DEFAULT_MAX_DEVIATION = 0.2
DEFAULT_MIN_PHASE = 0.02  # s


@dataclass(frozen=True)
class RejectedStride:
    """A complete stride left out of the average: start/end [s] and why."""

    start: float
    end: float
    reason: str


@dataclass(frozen=True, eq=False)
class Strides:
    """Result of :func:`segment_strides`.

    Fields
    ------
    source : str                       the recording's source (file path).
    reference_leg : str                leg whose touch-downs delimit strides.
    thresholds : dict[str, float]      contact threshold per leg (recording units).
    contacts : dict[str, ndarray]      (k, 2) contact intervals [on, off] in s per leg,
                                       after debouncing; a contact under way at the first
                                       / last sample starts / ends at that sample.
    touchdowns : ndarray               all touch-down times of the reference leg [s].
    start, end : ndarray               kept strides: start and end times [s].
    rejected : tuple[RejectedStride]   complete strides left out, with the reason.
    median_duration : float            median duration of all complete strides [s].
    max_deviation : float | None       the outlier rule used.
    """

    source: str
    reference_leg: str
    thresholds: dict
    contacts: dict
    touchdowns: np.ndarray
    start: np.ndarray
    end: np.ndarray
    rejected: tuple
    median_duration: float
    max_deviation: float | None

    @property
    def n_strides(self) -> int:
        """Number of kept strides."""
        return int(self.start.size)

    @property
    def durations(self) -> np.ndarray:
        """Durations of the kept strides [s]."""
        return self.end - self.start

    def contact_time(self, leg: str) -> np.ndarray:
        """Time [s] ``leg`` spends in contact within each kept stride."""
        c = self.contacts[leg]
        if c.size == 0:
            return np.zeros(self.n_strides)
        on, off = c[:, 0], c[:, 1]
        overlap = np.minimum(off[None, :], self.end[:, None]) - np.maximum(on[None, :], self.start[:, None])
        return np.clip(overlap, 0.0, None).sum(axis=1)

    def duty_factors(self, leg: str) -> np.ndarray:
        """Fraction of each kept stride that ``leg`` is in contact (contact time / T)."""
        return self.contact_time(leg) / self.durations


def detect_contacts(time: np.ndarray, force: np.ndarray, threshold: float, min_phase: float = DEFAULT_MIN_PHASE):
    """Contact intervals of one force signal → ``(intervals (k, 2), starts_are_touchdowns (k,))``.

    See the module docstring for the rules. The boolean array is False for a contact
    already under way at the first sample (its start is not a touch-down).
    """
    time = np.asarray(time, dtype=float)
    force = np.asarray(force, dtype=float)
    above = force >= threshold
    i = np.flatnonzero(above[1:] != above[:-1])  # transition between sample i and i + 1
    f0, f1 = force[i], force[i + 1]
    tc = time[i] + (threshold - f0) / (f1 - f0) * (time[i + 1] - time[i])
    rising = above[i + 1]
    ons = list(tc[rising])
    offs = list(tc[~rising])
    real = [True] * len(ons)
    if above[0]:
        ons.insert(0, float(time[0]))
        real.insert(0, False)
    if above[-1]:
        offs.append(float(time[-1]))
    intervals = [[a, b] for a, b in zip(ons, offs)]
    if min_phase > 0 and intervals:
        merged, merged_real = [intervals[0]], [real[0]]
        for (a, b), r in zip(intervals[1:], real[1:]):
            if a - merged[-1][1] < min_phase:
                merged[-1][1] = b
            else:
                merged.append([a, b])
                merged_real.append(r)
        keep = [(b - a) >= min_phase for a, b in merged]
        intervals = [iv for iv, k in zip(merged, keep) if k]
        real = [r for r, k in zip(merged_real, keep) if k]
    return np.array(intervals, dtype=float).reshape(-1, 2), np.array(real, dtype=bool)


def _thresholds(rec: GrfRecording, threshold, threshold_fraction: float) -> dict:
    if not 0 < threshold_fraction < 1:
        raise ValueError(f"threshold_fraction must be in (0, 1), got {threshold_fraction}")
    out = {}
    for leg in rec.legs:
        if threshold is None:
            thr = threshold_fraction * rec.peak(leg)
        elif isinstance(threshold, Mapping):
            thr = threshold[leg] if leg in threshold else threshold_fraction * rec.peak(leg)
        else:
            thr = threshold
        thr = float(thr)
        if not thr > 0:
            raise ValueError(f"contact threshold must be positive, got {thr} for leg {leg!r}")
        out[leg] = thr
    return out


def segment_strides(
    recording: GrfRecording,
    reference_leg: str | None = None,
    *,
    threshold: float | Mapping[str, float] | None = None,
    threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION,
    max_deviation: float | None = DEFAULT_MAX_DEVIATION,
    min_phase: float = DEFAULT_MIN_PHASE,
) -> Strides:
    """Split ``recording`` into strides at touch-downs of ``reference_leg``.

    Parameters
    ----------
    reference_leg : leg whose touch-downs start strides (default: the first leg).
    threshold : contact threshold in the recording's force units (N or body weights);
        one value for all legs or a mapping leg → value. Default: ``threshold_fraction``
        of each leg's peak.
    threshold_fraction : used where no threshold is given (default 0.05).
    max_deviation : reject strides whose duration differs from the median by more than
        this fraction (default 0.2); None keeps every complete stride.
    min_phase : debouncing time [s] (default 0.02); 0 disables.

    Raises GrfDataError when no complete stride is found or all are rejected.
    """
    rec = recording
    ref = rec.legs[0] if reference_leg is None else reference_leg
    rec.index(ref)  # ValueError for an unknown leg
    if max_deviation is not None and not max_deviation > 0:
        raise ValueError(f"max_deviation must be positive or None, got {max_deviation}")
    if min_phase < 0:
        raise ValueError(f"min_phase must be >= 0, got {min_phase}")
    thresholds = _thresholds(rec, threshold, threshold_fraction)
    contacts, touchdowns = {}, None
    for leg in rec.legs:
        intervals, real = detect_contacts(rec.time, rec.force(leg), thresholds[leg], min_phase)
        contacts[leg] = intervals
        if leg == ref:
            touchdowns = intervals[real, 0]
    unit = rec.units
    if touchdowns.size < 2:
        raise GrfDataError(
            rec.source,
            f"no complete stride found: leg {ref!r} has {touchdowns.size} touch-down(s) (upward crossings of "
            f"the threshold {thresholds[ref]:.4g} {unit}, peak {rec.peak(ref):.4g} {unit}) in "
            f"{rec.duration:.4g} s; need two. Check the threshold, the reference leg and the recording length",
        )
    starts, ends = touchdowns[:-1], touchdowns[1:]
    dur = ends - starts
    median = float(np.median(dur))
    if max_deviation is None:
        keep = np.ones(dur.size, dtype=bool)
    else:
        keep = np.abs(dur - median) <= max_deviation * median
    rejected = tuple(
        RejectedStride(
            float(a), float(b), f"duration {b - a:.4g} s deviates {abs(b - a - median) / median:.0%} from the median {median:.4g} s"
        )
        for a, b, k in zip(starts, ends, keep)
        if not k
    )
    if not keep.any():
        raise GrfDataError(
            rec.source,
            f"no usable stride: all {dur.size} complete strides of leg {ref!r} deviate more than "
            f"{max_deviation:.0%} from the median duration {median:.4g} s",
        )
    for v in contacts.values():
        v.setflags(write=False)
    return Strides(
        source=rec.source,
        reference_leg=ref,
        thresholds=thresholds,
        contacts=contacts,
        touchdowns=touchdowns,
        start=starts[keep],
        end=ends[keep],
        rejected=rejected,
        median_duration=median,
        max_deviation=max_deviation,
    )
