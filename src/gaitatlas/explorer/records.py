"""The atlas record of one periodic gait of a footfall pattern: its metrics,
Floquet multipliers, stability, footfalls and gait class (asked of the model)."""

from __future__ import annotations

import numpy as np

from gaitatlas.atlas import PointRecord
from gaitatlas.continuation import EvaluationFailure
from gaitatlas.gaits.classify import swing_oscillations
from gaitatlas.gaits.floquet import multipliers_and_stability
from gaitatlas.gaits.iterated import period_of
from gaitatlas.gaits.metrics import gait_metrics
from gaitatlas.gaits.poincare import MapFailure


def point_record(model, pmap, fam, z: np.ndarray, residual: float | None = None) -> PointRecord | None:
    """The record of the gait at section state ``z`` of ``pmap`` (``fam``: its
    :class:`~gaitatlas.continuation.gaits.GaitFamily`; ``model``: the
    :class:`~gaitatlas.models.base.Model` that classifies it), with the
    periodicity residual (computed if not given); None if it cannot be
    evaluated. For a gait of period n (``pmap`` the n-fold map) the metrics
    cover the whole period (:func:`~gaitatlas.gaits.metrics.gait_metrics`)
    and the multipliers are those of the n-fold map."""
    try:
        m = gait_metrics(pmap, z, samples_per_stride=240)
        J = fam.monodromy(z)
    except (MapFailure, EvaluationFailure):  # a failing point is skipped
        return None
    # the trivial +1 (family) and, for single stance, 0 are neutral
    mu, stable = multipliers_and_stability(J)
    if residual is None:
        residual = float(np.max(np.abs(fam.G(z))))
    return PointRecord(
        state=pmap.as_dict(z), energy=m.energy, speed=m.speed, stride_time=m.stride_time,
        stride_length=m.stride_length, residual=residual,
        multipliers=[[float(x.real), float(x.imag)] for x in mu], stable=stable,
        footfalls=[{"leg": f.leg, "touchdown": f.touchdown, "liftoff": f.liftoff} for f in m.footfalls],
        gait_class=model.classify(pmap.pattern.name, m, pmap.as_dict(z)),
        swing_oscillations=swing_oscillations(m.swing_reversals), humps=m.humps,
        signature=" ".join(fam.signature(z)), period=period_of(pmap),
    )
