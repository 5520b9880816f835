"""Gait layer of the quadrupeds ``quadruped_aoa`` and ``quadruped_headed``
(docs/models.md Q4–Q6): section patterns, section failure reasons and the
trivial multipliers. The named gaits are in :mod:`.named`.

A quadruped pattern is named by its map and the leg phases at the section
(RF lift-off), in the order LH RH LF RF: ``symmetric-3113`` is the half-stride
map (to the LF lift-off, then relabelling LH↔RH, LF↔RF) of a gait that has LH
in swing, RH and LF ready to touch down when RF lifts off (a trot);
``asymmetric-3323`` is a full-stride map (to the next RF lift-off). RF is
always 3 (it has just lifted off). Aliases name the patterns of the named
gaits: ``trot``, ``pace``, ``walk``, ``tolt``, ``bound``, ``gallop``.

:func:`gait_layer` builds the layer of either quadruped from its trunk's
section coordinates and its section module (``quadruped_headed`` adds the
head's (θ, θ̇) and has its own section module, built on this model's).

Multipliers (Q5) are reported for the full stride, also for half-stride
patterns: the eigenvalues of J_half(P(z))·J_half(z). Trivial ones:

- +1, the energy family (the model is conservative);
- 0 along the flow: the section is the RF lift-off, after which the RF foot
  no longer acts, so a section state moved along its own trajectory (another
  "RF lift-off" of the same motion) reaches the same next section;
- 0 for every swing timer in the section state that only decides when its leg
  becomes ready (it expires before the touch-down condition, so a small change
  of it changes nothing in the motion);
- if the stride has a flight phase (all feet in the air), the map factors
  through the trunk's flight trajectories (5 trunk coordinates, minus the
  flow direction; 7 − 1 with the head), so its rank is at most 4 (6) and
  the remaining multipliers are 0.

The published multipliers (e.g. the trot's 4.06, 1, 0.56 ± 0.27i) are the
non-zero ones.
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np

from gaitatlas.gaits.patterns import GaitLayer, Pattern
from gaitatlas.hybrid.model import ParameterError

from . import section as _sec
from .dynamics import LEG_NAMES
from .named import ALIASES

#: the trunk's section coordinates of ``quadruped_aoa`` (before the legs')
BASE_KEYS = ("xd", "y", "yd", "phi", "phid")
SECTION_MODULE = "gaitatlas.models.quadruped_aoa.section"
PHASE_NAMES = {1: "ready", 2: "stance", 3: "swing"}

_NAME = re.compile(r"^(symmetric|asymmetric)-([123])([123])([123])3$")

SECTION_REASONS = {
    _sec.BELOW_GROUND: "state below the ground (a hip or shoulder at or below y = 0)",
    _sec.BAD_LENGTH: "wrong number of section coordinates",
    _sec.RF_TOO_HIGH: "the RF shoulder is higher than the rest leg length, so RF cannot lift off "
                      "there (the section is the RF lift-off, l_RF = 1)",
    _sec.STANCE_NOT_COMPRESSED: "a stance leg of the section state is not compressed "
                                "(its foot is at or beyond rest length)",
    _sec.TIMER_EXPIRED: "a swing timer of the section state is not below t_swing (that leg "
                        "would be ready, phase 1)",
    _sec.PHASE_MISMATCH_LH: "footfall sequence broken: LH is not in its section phase at the "
                            "end of the map",
    _sec.PHASE_MISMATCH_LH + 1: "footfall sequence broken: RH is not in its section phase at "
                                "the end of the map",
    _sec.PHASE_MISMATCH_LH + 2: "footfall sequence broken: LF is not in its section phase at "
                                "the end of the map",
    _sec.TERMINAL_NOT_SWING: "the terminal leg is not in swing at the end of the map",
    _sec.BAD_PHASE: "leg phases at the section must be 1 (ready), 2 (stance) or 3 (swing)",
    _sec.NOT_FINITE: "section state values must be finite numbers",
}


def make_pattern(model: str, name: str, base_keys: tuple[str, ...] = BASE_KEYS) -> Pattern | None:
    """The pattern of a name ``(a)symmetric-<phases LH RH LF RF>``, or None;
    ``base_keys``: the trunk's section coordinates of ``model``."""
    m = _NAME.match(name)
    if not m:
        return None
    half = m.group(1) == "symmetric"
    phases = tuple(int(m.group(i)) for i in (2, 3, 4))
    keys = list(base_keys)
    inert = []
    for leg, ph in zip(LEG_NAMES[:3], phases):
        if ph == 2:
            keys.append(f"pos_{leg}")
        elif ph == 3:
            keys.append(f"timer_{leg}")
            inert.append(f"timer_{leg}")
    desc = ", ".join(f"{leg} {PHASE_NAMES[ph]}" for leg, ph in zip(LEG_NAMES, phases + (3,)))
    doc = (f"section at the RF lift-off with {desc}; "
           + ("half stride to the LF lift-off, then relabelling left-right"
              if half else "full stride to the next RF lift-off"))
    return Pattern(name, 0, tuple(keys), half, doc, model=model,
                   cfg=(1.0 if half else 0.0,) + tuple(float(p) for p in phases),
                   swing_zero=False, full_stride_multipliers=True, inert_keys=tuple(inert),
                   flow_zero=FLOW_ZERO, section_touchdown_leg=None)


FLOW_ZERO = ("section at a lift-off: the RF foot no longer acts, so section states on one "
             "trajectory of the flow lead to the same next section (null vector: the flow)")


def section_flow(pmap, z) -> np.ndarray:
    """d/dt of the section coordinates along the flow at z (pos − x: −ẋ;
    timers: 1)."""
    y, d = pmap.full_state(z)
    f = np.zeros(y.size)
    pmap.model_module.rhs(0.0, y, d, pmap.p, f)
    names = pmap.spec.state_names
    xd = y[names.index("xd")]
    out = []
    for k in pmap.keys:
        if k.startswith("pos_"):
            out.append(-xd)
        elif k.startswith("timer_"):
            out.append(1.0)
        else:
            out.append(f[names.index(k)])
    return np.array(out)


FLIGHT_ZERO = ("the stride has a flight phase (all feet in the air): the motion after it is "
               "fixed by the trunk's state on its flight trajectory, so the map's rank is at "
               "most the number of trunk coordinates minus one")


def has_flight(pmap, z) -> bool:
    """Whether one map application from z has an interval with no leg in stance."""
    tr = pmap.trajectory(z, dt_out=0.0)
    names = pmap.spec.discrete_names
    cols = [names.index(f"phase_{leg}") for leg in LEG_NAMES]
    y, d = pmap.full_state(z)
    states = [d] + [e.z for e in tr.events]
    return any(all(st[c] != 2.0 for c in cols) for st in states)


def trivial_zeros(pmap, z, J, base_keys: tuple[str, ...] = BASE_KEYS) -> tuple[str, ...]:
    """Reasons of the structural zero multipliers (see the module doc);
    ``base_keys``: the trunk's section coordinates."""
    from gaitatlas.gaits.gait import structural_zeros

    reasons = list(structural_zeros(pmap, z, J))
    n = len(pmap.keys)
    if has_flight(pmap, z):
        rank_bound = len(base_keys) - 1
        reasons += [FLIGHT_ZERO] * max(0, n - rank_bound - len(reasons))
    return tuple(reasons)


SYMMETRY_TOL = 1e-12
PAIR_GROUPS = {"alpha_H": ("alpha_LH", "alpha_RH"), "alpha_F": ("alpha_LF", "alpha_RF")}


def param_groups(pattern: Pattern) -> dict[str, tuple[str, ...]]:
    """Parameters freed together: the angles of attack of a leg pair
    (``alpha_H``, ``alpha_F``); in a symmetric gait a left leg's angle is
    always tied to its right twin (freeing ``alpha_LH`` frees the pair)."""
    groups = dict(PAIR_GROUPS)
    if pattern.half_stride:
        for pair in PAIR_GROUPS.values():
            for name in pair:
                groups[name] = pair
    return groups


def check_params(pattern: Pattern, params) -> None:
    """A symmetric (half-stride, relabelled) map is the model's motion only
    if the model is left-right symmetric: α_LH = α_RH and α_LF = α_RF."""
    if not pattern.half_stride:
        return
    for group, (a, b) in PAIR_GROUPS.items():
        if abs(params[a] - params[b]) > SYMMETRY_TOL:
            raise ParameterError(
                f"pattern {pattern.name} is a symmetric (relabelled half-stride) gait, which "
                f"needs a left-right symmetric model, but {a}={params[a]:g} != {b}={params[b]:g}")


@lru_cache(maxsize=None)
def gait_layer(model: str = "quadruped_aoa", base_keys: tuple[str, ...] = BASE_KEYS,
               section_module: str = SECTION_MODULE) -> GaitLayer:
    """The gait layer of a quadruped: ``model``'s name, its trunk's section
    coordinates ``base_keys`` and its section module (one layer per model)."""
    return GaitLayer(
        model, section_module,
        patterns={},
        reasons=SECTION_REASONS,
        default_pattern="symmetric-3113",
        resolve=lambda name: make_pattern(model, name, base_keys),
        aliases=ALIASES,
        flow=section_flow,
        param_groups=param_groups,
        check=check_params,
        zeros=lambda pmap, z, J: trivial_zeros(pmap, z, J, base_keys),
    )
