"""One call from a recording to the normalised mean stride used by the fits.

``stride_average(recording, AveragingOptions(...))``
= :func:`~gaitatlas.fitting.segmentation.segment_strides`
→ :func:`~gaitatlas.fitting.averaging.average_strides`
→ optionally :func:`~gaitatlas.fitting.averaging.mirror_half_stride`
→ optionally :func:`~gaitatlas.fitting.normalisation.normalise_body_weight`.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from gaitatlas.hybrid.model import ParameterError

from .averaging import DEFAULT_N_POINTS, StrideAverage, average_strides
from .averaging import mirror_half_stride as _mirror
from .normalisation import normalise_body_weight
from .recording import GrfRecording
from .segmentation import (
    DEFAULT_MAX_DEVIATION,
    DEFAULT_MIN_PHASE,
    DEFAULT_THRESHOLD_FRACTION,
    segment_strides,
)

__all__ = ["AveragingOptions", "stride_average"]


def _number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass(frozen=True)
class AveragingOptions:
    """How :func:`stride_average` turns a recording into a mean stride (validated on
    construction).

    Segmentation (as :func:`~gaitatlas.fitting.segmentation.segment_strides`):
    ``reference_leg`` (whose touch-downs start strides; None: the first leg),
    ``threshold`` (contact threshold in the recording's force units, one value or
    {leg: value}; None: ``threshold_fraction`` of each leg's peak), ``max_deviation``
    (reject strides whose duration differs from the median by more than this fraction;
    None keeps every complete stride), ``min_phase`` (debouncing time [s]; 0 disables).
    Averaging: ``n_points`` of normalised stride time
    (:func:`~gaitatlas.fitting.averaging.average_strides`).
    ``mirror_half_stride=True`` adds the contralateral leg of each measured leg half a
    stride later (names: ``mirror_names``, else the ``contralateral`` legs of the model
    given to :func:`stride_average`, else l↔r etc.,
    :func:`~gaitatlas.fitting.averaging.mirror_half_stride`).
    ``normalise=True`` divides the forces by body weight (:func:`stride_average`); with
    ``normalise=False`` they stay in the recording's units.
    """

    reference_leg: str | None = None
    threshold: float | Mapping[str, float] | None = None
    threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION
    max_deviation: float | None = DEFAULT_MAX_DEVIATION
    min_phase: float = DEFAULT_MIN_PHASE
    n_points: int = DEFAULT_N_POINTS
    mirror_half_stride: bool = False
    mirror_names: Mapping[str, str] | None = None
    normalise: bool = True

    def __post_init__(self):
        if self.reference_leg is not None and not isinstance(self.reference_leg, str):
            raise ParameterError(f"reference_leg={self.reference_leg!r} must be a leg name")
        if isinstance(self.threshold, Mapping):
            object.__setattr__(self, "threshold", MappingProxyType(dict(self.threshold)))
            for leg, thr in self.threshold.items():
                if not (_number(thr) and thr > 0):
                    raise ParameterError(f"contact threshold must be positive, got {thr} "
                                         f"for leg {leg!r}")
        elif self.threshold is not None and not (_number(self.threshold)
                                                 and self.threshold > 0):
            raise ParameterError(f"contact threshold must be positive, got {self.threshold}")
        if not (_number(self.threshold_fraction) and 0 < self.threshold_fraction < 1):
            raise ParameterError(f"threshold_fraction must be in (0, 1), got "
                                 f"{self.threshold_fraction}")
        if self.max_deviation is not None and not (_number(self.max_deviation)
                                                   and self.max_deviation > 0):
            raise ParameterError(f"max_deviation must be positive or None, got "
                                 f"{self.max_deviation}")
        if not (_number(self.min_phase) and self.min_phase >= 0):
            raise ParameterError(f"min_phase must be >= 0, got {self.min_phase}")
        if not (_number(self.n_points) and int(self.n_points) == self.n_points
                and self.n_points >= 3):
            raise ParameterError(f"n_points must be an integer >= 3, got {self.n_points}")
        if self.mirror_half_stride not in (True, False):
            raise ParameterError(f"mirror_half_stride={self.mirror_half_stride!r} must be "
                                 "True or False")
        if self.mirror_names is not None:
            if not isinstance(self.mirror_names, Mapping):
                raise ParameterError(f"mirror_names must be a mapping {{leg: mirrored leg}}, "
                                     f"got {self.mirror_names!r}")
            object.__setattr__(self, "mirror_names", MappingProxyType(dict(self.mirror_names)))
        if self.normalise not in (True, False):
            raise ParameterError(f"normalise={self.normalise!r} must be True or False")


def stride_average(
    recording: GrfRecording,
    options: AveragingOptions = AveragingOptions(),
    *,
    model=None,
    mass: float | None = None,
    weight: float | None = None,
) -> StrideAverage:
    """Segment, average, (mirror,) and normalise ``recording`` → :class:`StrideAverage`.

    ``options`` (:class:`AveragingOptions`): segmentation, grid, mirroring and whether
    to normalise. ``model``: the model (name or object) whose ``contralateral`` legs
    name the mirrored legs when ``options.mirror_names`` is not given. With
    ``options.normalise`` the forces are divided by body weight from ``weight`` [N],
    ``mass`` [kg] or, if neither is given, the stride mean of the total force (after
    mirroring).
    """
    o = options
    strides = segment_strides(
        recording,
        o.reference_leg,
        threshold=o.threshold,
        threshold_fraction=o.threshold_fraction,
        max_deviation=o.max_deviation,
        min_phase=o.min_phase,
    )
    avg = average_strides(recording, strides, n_points=o.n_points)
    if o.mirror_half_stride:
        avg = _mirror(avg, o.mirror_names, model=model)
    if o.normalise:
        avg = normalise_body_weight(avg, mass=mass, weight=weight)
    elif mass is not None or weight is not None:
        raise ValueError("mass/weight given but normalise=False")
    return avg
