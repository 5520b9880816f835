"""Normalising stride-averaged forces by body weight (M g = 1).

Body weight W [N] is, in order of preference:

1. ``weight`` given in newtons;
2. ``mass`` given in kg: W = mass · g with g = :data:`gaitatlas.units.G` (9.81 m/s²);
3. estimated: for a periodic gait the stride mean of the TOTAL vertical force equals body
   weight (the vertical momentum returns to its start value each stride), so
   W = stride mean of the sum of all legs' mean forces. This needs every leg that carries
   weight; with one leg of a symmetric biped measured, mirror it first
   (:func:`~gaitatlas.fitting.averaging.mirror_half_stride`), which makes
   W = 2 × the stride mean of the measured foot.
"""

from __future__ import annotations

import math

from .. import units as _units
from .averaging import StrideAverage

__all__ = ["normalise_body_weight", "ESTIMATED"]

ESTIMATED = "stride mean of total force"


def _positive(name: str, v: float) -> float:
    v = float(v)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    return v


def normalise_body_weight(
    avg: StrideAverage,
    mass: float | None = None,
    weight: float | None = None,
    g: float = _units.G,
) -> StrideAverage:
    """Return ``avg`` in body weights (``units="bw"``); see the module docstring.

    ``mass`` [kg] or ``weight`` [N] (not both); neither: estimate from the total force.
    An average already in "bw" is returned unchanged (giving mass/weight is then an
    error). Estimating from a single, unmirrored leg raises ValueError: one foot's stride
    mean is not body weight.
    """
    if mass is not None and weight is not None:
        raise ValueError("give mass or weight, not both")
    if avg.units == "bw":
        if mass is not None or weight is not None:
            raise ValueError(f"{avg.source}: forces are already in body weights; do not give mass/weight")
        return avg
    if weight is not None:
        w, how = _positive("weight", weight), "weight"
    elif mass is not None:
        w, how = _positive("mass", mass) * _positive("g", g), "mass"
    else:
        if len(avg.legs) == 1:
            raise ValueError(
                f"{avg.source}: only leg {avg.legs[0]!r} is present, so its stride mean is not body weight; "
                "use mirror_half_stride=True for one foot of a symmetric two-legged gait, or give mass or weight"
            )
        w, how = avg.stride_mean(), ESTIMATED
        if not w > 0:
            raise ValueError(f"{avg.source}: stride mean of the total force is {w}, cannot normalise")
    return avg.replace(
        mean=avg.mean / w,
        sd=avg.sd / w,
        per_stride=avg.per_stride / w,
        units="bw",
        body_weight=w,
        body_weight_source=how,
    )
