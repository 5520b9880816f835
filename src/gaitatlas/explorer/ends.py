"""Why a branch that ends in a numerical failure ends (docs/models.md M24).

Where the continuation's corrector fails or stalls at a branch's end, the
pattern's own map is probed past the last point, along the secant of the
last two points: where it first fails (doubling from 1e-7, then bisection
to 1e-12 in arc length, section units) and with which of the model's
failure reasons (a fall, a swing leg over the hip, a broken footfall
sequence: a footfall change past which the pattern's map does not exist).
That reason becomes the head of the stop reason, the continuation's words
kept in it. Where the map does not fail within :data:`PROBE_REACH` the end
is the corrector's (the branch lies at a kink, two events trading places)
and the stop reason keeps its numerical head. Nothing here knows a model.
"""

from __future__ import annotations

import re

import numpy as np

#: the heads of the continuation's numerical stop reasons (the corrector failed, the steps stalled)
NUMERICAL = ("Newton corrector failed", "stalled")
#: how far past the last point the map is probed (section units)
PROBE_REACH = 0.05
#: the first probe's distance past the last point (doubled until the map fails or PROBE_REACH)
PROBE_FIRST = 1e-7
#: the bisection stops at this width (section units)
PROBE_TOL = 1e-12
#: the words a probed end adds to its stop reason (M24)
PROBED = "the pattern's map along the secant of the last two points, M24"
#: the words a probed end whose map does not fail adds to its stop reason
MAP_GOES_ON = f"the map does not fail within {PROBE_REACH:g} past the last point (M24)"


def probe_past_end(pmap, z1, z0, reach: float = PROBE_REACH):
    """(distance past ``z1`` along the unit secant z1 − z0 at which ``pmap``
    first fails, the failing run's :class:`~gaitatlas.hybrid.status.Outcome`),
    or (None, None) where it does not fail within ``reach`` (or z1 = z0).
    ``pmap``: anything called on a section state that returns a result with
    an ``outcome`` (a :class:`~gaitatlas.gaits.PoincareMap` or its n-fold
    iterate). An outcome with a ``section_code`` is the pattern's section
    refusing the stride (a broken footfall sequence), one without a model's
    failure or the engine's (a fall, a swing leg over the hip)."""
    z1, z0 = np.asarray(z1, float), np.asarray(z0, float)
    d = z1 - z0
    n = float(np.linalg.norm(d))
    if not n > 0:
        return None, None
    d = d / n

    def fails(s):
        r = pmap(z1 + s * d)
        return None if r.outcome.ok else r.outcome

    # each distance is mapped once: ``failed`` is the outcome at ``hi``
    lo, hi = 0.0, min(PROBE_FIRST, reach)
    failed = fails(hi)
    while hi < reach and failed is None:
        lo, hi = hi, 2 * hi
        if hi < reach:
            failed = fails(hi)
    if failed is None:
        hi = reach
        failed = fails(hi)
        if failed is None:
            return None, None
    for _ in range(80):
        if hi - lo < PROBE_TOL:
            break
        m = 0.5 * (lo + hi)
        at_m = fails(m)
        if at_m is not None:
            hi, failed = m, at_m
        else:
            lo = m
    return hi, failed


def split_reason(reason: str) -> tuple[str, str]:
    """A model's failure reason as (head, detail): "fell (COM hit the ground)"
    → ("fell", "COM hit the ground"), "footfall sequence broken: the right leg …"
    → ("footfall sequence broken", "the right leg …"), "leg fully compressed" →
    ("leg fully compressed", "")."""
    m = re.match(r"\s*([^(:]*?)\s*([(:])\s*(.*?)\s*$", reason or "")
    if m is None:
        return (reason or "").strip(), ""
    head, sep, rest = m.groups()
    if sep == "(" and rest.endswith(")"):
        rest = rest[:-1]
    return head, rest


def is_numerical(reason: str) -> bool:
    """Whether ``reason`` is the continuation's numerical end (its head one of NUMERICAL)."""
    return any((reason or "").lstrip().startswith(n) for n in NUMERICAL)


def physical_end(pmap, points, reason: str) -> str:
    """The stop reason of a branch (its points ``points``, rows of section
    states) that ended in the continuation's numerical failure ``reason``
    (docs/models.md M24): where the pattern's map fails past the last point
    (:func:`probe_past_end`) its reason first, e.g. "fell: COM hit the
    ground, 2.4e-06 past the last point (the pattern's map along the secant
    …; Newton corrector failed at step …)"; else ``reason`` with "the map does
    not fail within 0.05 past the last point" added. ``reason`` as it is for
    other stop reasons or fewer than two points."""
    if not is_numerical(reason) or len(points) < 2:
        return reason
    dist, outcome = probe_past_end(pmap, points[-1], points[-2])
    if dist is None:
        return f"{reason}; {MAP_GOES_ON}"
    head, detail = split_reason(outcome.reason or "the map fails")
    detail = f"{detail}, " if detail else ""
    return f"{head}: {detail}{dist:.2e} past the last point ({PROBED}; {reason})"


def probed_end(reason: str) -> bool:
    """Whether ``reason`` is a numerical end that M24 told apart (the map fails past it)."""
    return PROBED in (reason or "")


def numerical_end(reason: str) -> bool:
    """Whether ``reason`` ends a branch in a numerical failure, told apart
    (:func:`physical_end`) or not, that nothing went on past (no footfall
    change crossed, no timed continuation)."""
    r = reason or ""
    return ((is_numerical(r) or probed_end(r)) and "continued with event times" not in r
            and "goes on past" not in r)
