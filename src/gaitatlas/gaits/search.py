"""Random-restart search for periodic gaits of one footfall pattern.

Continuation finds the gaits that are connected to bouncing in place; a family
that no bifurcation reaches needs another way in. :func:`random_gaits`
Newton-corrects random section states (the speed ``xd`` held at its guess, as
:func:`gaitatlas.gaits.find_periodic` does with ``fix="xd"``), keeps every
distinct converged gait and classifies it (the model's ``classify``, through
:func:`gaitatlas.gaits.classify.classify`) with its support fractions and the
vertical GRF at mid single support. ``docs/results/gait_search.py`` runs it for
a wall-time budget and summarises the classes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .classify import classify, mid_single_support_force, support_fractions
from .metrics import gait_metrics
from .periodic import find_periodic
from .poincare import MapFailure, PoincareMap


@dataclass(frozen=True)
class FoundGait:
    """One periodic gait found by :func:`random_gaits`. Speed in √(g l0),
    energy in M g l0, fractions of the stride, force in M g."""

    state: dict
    gait_class: str
    speed: float
    energy: float
    flight: float
    single: float
    double: float
    force_mid_single: float


def _check_ranges(pmap: PoincareMap, ranges: Mapping[str, tuple[float, float]]) -> dict:
    out = {}
    for key, bounds in dict(ranges).items():
        if key not in pmap.keys:
            raise ValueError(f"ranges: unknown state key {key!r} (allowed: {', '.join(pmap.keys)})")
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise ValueError(f"ranges[{key!r}] must be a pair (lo, hi) with lo <= hi, got {bounds!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"ranges[{key!r}] must be a pair (lo, hi) with lo <= hi, got {bounds!r}")
        out[key] = (lo, hi)
    if "xd" not in out:
        raise ValueError("ranges must give 'xd' (the speed is held at its guess)")
    return out


def random_gaits(
    pmap: PoincareMap,
    ranges: Mapping[str, tuple[float, float]],
    guesses: int,
    *,
    seed: int | Sequence[int] = 0,
    distinct: float = 1e-3,
    known: Sequence[np.ndarray] = (),
    tol: float = 1e-9,
    samples_per_stride: int = 1500,
) -> list[FoundGait]:
    """Distinct periodic gaits Newton reaches from ``guesses`` random states.

    ``ranges`` maps section-state keys to uniform ``(lo, hi)`` ranges (keys not
    given start at 0); ``xd`` is required and held fixed. Two gaits whose
    section states are closer than ``distinct`` (Euclidean) count once;
    ``known`` section states (e.g. from earlier calls) count as found already.
    ``seed`` seeds :func:`numpy.random.default_rng` (an int or a sequence of ints).
    Guesses that fall, break the footfall pattern or do not converge to
    ``tol`` are skipped.
    """
    if isinstance(guesses, bool) or not isinstance(guesses, (int, np.integer)) or guesses < 1:
        raise ValueError(f"guesses must be an integer >= 1, got {guesses!r}")
    if not (isinstance(distinct, (int, float)) and distinct > 0 and math.isfinite(distinct)):
        raise ValueError(f"distinct must be a finite number > 0, got {distinct!r}")
    ranges = _check_ranges(pmap, ranges)
    rng = np.random.default_rng(seed)
    seen = [np.asarray(s, float) for s in known]
    found: list[FoundGait] = []
    for _ in range(int(guesses)):
        guess = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in ranges.items()}
        try:
            sol = find_periodic(pmap, guess, fix="xd", tol=tol)
        except (MapFailure, ValueError, np.linalg.LinAlgError):
            continue
        if not sol.converged:
            continue
        z = np.asarray(sol.z, float)
        if any(np.linalg.norm(z - s) < distinct for s in seen):
            continue
        seen.append(z)
        try:
            m = gait_metrics(pmap, z, samples_per_stride=samples_per_stride)
        except MapFailure:
            continue
        state = pmap.as_dict(z)
        flight, single, double = support_fractions(m.footfalls, m.stride_time)
        gait_class = classify(pmap.spec.name, pmap.pattern.name, m, state)
        found.append(FoundGait(state, gait_class, m.speed, m.energy,
                               flight, single, double, mid_single_support_force(m)))
    return found
