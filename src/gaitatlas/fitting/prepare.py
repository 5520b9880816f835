"""One call from a recording to the normalised mean stride used by the fits.

``stride_average(recording, ...)`` = :func:`~gaitatlas.fitting.segmentation.segment_strides`
→ :func:`~gaitatlas.fitting.averaging.average_strides`
→ optionally :func:`~gaitatlas.fitting.averaging.mirror_half_stride`
→ optionally :func:`~gaitatlas.fitting.normalisation.normalise_body_weight`.
"""

from __future__ import annotations

from typing import Mapping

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

__all__ = ["stride_average"]


def stride_average(
    recording: GrfRecording,
    *,
    reference_leg: str | None = None,
    threshold: float | Mapping[str, float] | None = None,
    threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION,
    max_deviation: float | None = DEFAULT_MAX_DEVIATION,
    min_phase: float = DEFAULT_MIN_PHASE,
    n_points: int = DEFAULT_N_POINTS,
    mirror_half_stride: bool = False,
    mirror_names: Mapping[str, str] | None = None,
    model=None,
    mass: float | None = None,
    weight: float | None = None,
    normalise: bool = True,
) -> StrideAverage:
    """Segment, average, (mirror,) and normalise ``recording`` → :class:`StrideAverage`.

    Segmentation options as :func:`segment_strides`; ``n_points`` as
    :func:`average_strides`; ``mirror_half_stride=True`` adds the contralateral leg of
    each measured leg half a stride later (names: ``mirror_names``, else the
    ``contralateral`` legs of ``model`` if given, else l↔r etc.,
    :func:`~gaitatlas.fitting.averaging.mirror_half_stride`);
    ``normalise=True`` divides by body weight from ``weight`` [N], ``mass`` [kg] or, if
    neither is given, the stride mean of the total force (after mirroring). With
    ``normalise=False`` the forces stay in the recording's units.
    """
    strides = segment_strides(
        recording,
        reference_leg,
        threshold=threshold,
        threshold_fraction=threshold_fraction,
        max_deviation=max_deviation,
        min_phase=min_phase,
    )
    avg = average_strides(recording, strides, n_points=n_points)
    if mirror_half_stride:
        avg = _mirror(avg, mirror_names, model=model)
    if normalise:
        avg = normalise_body_weight(avg, mass=mass, weight=weight)
    elif mass is not None or weight is not None:
        raise ValueError("mass/weight given but normalise=False")
    return avg
