"""The gait layer of ``quadruped_swing`` (docs/models.md S5, S7): the apex
section's footfall patterns, the reasons its section (:mod:`.section`)
gives, its options and its trivial multipliers.

Every pattern starts at a flight apex. A pattern puts the legs in groups
(S7): group 0 is free from the start, a later group is held until a leg of
the group before it lands, a leg of a group before the last is held after
its lift-off until a leg of the next group lands, and group −1 is held for
the whole map. The map ends at the first flight apex after every leg of a
group ≥ 0 has landed.

Asymmetric gaits are full strides:

- ``pronking``: one group, all four legs free (pronking; with the pairs
  split, the in-place pronks with extended and gathered suspension);
- ``bounding``: (LH, RH) then (LF, RF): bounds, and — the legs of a pair
  being free within their group — half-bounds and gallops, transverse and
  rotary;
- ``bounding-fore-first``: the fore pair leads (not explored by default).

Symmetric gaits are half strides with left and right relabelled (M6): the
map runs with one half of the legs free and the other half held to the
first flight apex after the free half has landed, and the section state is
written with LH ↔ RH, LF ↔ RF swapped, so that the next map is the same map:

- ``trotting``: LH and RF free, RH and LF held: trots, and the 4-beat gaits
  with flights (running walks) splitting from them, in both sequences;
- ``pacing``: LH and LF free, RH and RF held: paces and their 4-beat gaits.

The section coordinates are (ẋ, y, φ, φ̇, α_LH, α̇_LH, α_RH, α̇_RH, α_LF,
α̇_LF, α_RF, α̇_RF); at J = inf without φ, φ̇ (:func:`at_params`).

Trivial multipliers: +1 (the energy family) and one 0 per leg that is
swinging at the start and lands in the map (its (α, α̇) reach the next apex
only through its touch-down): four for the full strides, two for the half
strides (the held legs' swing carries over to the next map).
"""

from __future__ import annotations

import numpy as np

from gaitatlas.gaits.patterns import GaitLayer, Pattern
from gaitatlas.models._spring_trunk.declare import apex_patterns, section_options, section_reasons

from .dynamics import LEG_NAMES, N_LEGS

#: name → (code, groups of LH, RH, LF, RF, half stride, doc)
_TABLE = {
    "pronking": (0, (0, 0, 0, 0), False,
                 "a full stride from a flight apex: all four legs free (B6); ends at the next "
                 "flight apex after all have landed"),
    "bounding": (1, (0, 0, 1, 1), False,
                 "a full stride from a flight apex with the hind legs leading: the fore legs are "
                 "held until a hind leg lands, the hind legs after their lift-off until a fore leg "
                 "lands; within a pair the legs are free (bounds, half-bounds, gallops); ends at "
                 "the first flight apex after all four have landed"),
    "bounding-fore-first": (2, (1, 1, 0, 0), False, "as bounding with the fore legs leading"),
    "trotting": (3, (0, -1, -1, 0), True,
                 "a half stride from a flight apex: LH and RF free, RH and LF held; ends at the "
                 "first flight apex after LH and RF have landed, left and right relabelled "
                 "(trots and the 4-beat gaits splitting from them)"),
    "pacing": (4, (0, -1, 0, -1), True,
               "a half stride from a flight apex: LH and LF free, RH and RF held; ends at the "
               "first flight apex after LH and LF have landed, left and right relabelled "
               "(paces and their 4-beat gaits)"),
}
GROUPS = {name: row[1] for name, row in _TABLE.items()}


def _pattern(name: str, keys: tuple[str, ...]) -> Pattern:
    code, groups, half, doc = _TABLE[name]
    n_groups = len({g for g in groups if g >= 0})
    cfg = (float(code), 0.0, 0.0) + tuple(float(g) for g in groups) + (float(n_groups), 1.0 if half else 0.0)
    return Pattern(name, code, keys, half, doc, model="quadruped_swing", cfg=cfg,
                   swing_zero=False, full_stride_multipliers=False)


#: the patterns at finite J and at J = inf, and the pattern of a parameter set
PATTERNS, RIGID_PATTERNS, at_params = apex_patterns(_pattern, _TABLE, LEG_NAMES)
SECTION_REASONS = section_reasons(N_LEGS, "leg")


def section_config(pattern: Pattern, options: dict) -> np.ndarray:
    """[pattern code, arm tolerance, passing, groups of LH, RH, LF, RF, number
    of groups, half stride] (:mod:`.section`)."""
    cfg = np.array(pattern.cfg, float)
    cfg[1] = float(options["arm_tolerance"])
    cfg[2] = 1.0 if options["arming"] == "passing" else 0.0
    return cfg


SWING_ZERO = ("massless swing leg ({leg}): its state at the apex acts only through its "
              "touch-down")


def zeros(pmap, z, J) -> tuple[str, ...]:
    """One structural zero per leg that starts free or is released and lands
    in the map (group ≥ 0)."""
    groups = GROUPS[pmap.pattern.name]
    return tuple(SWING_ZERO.format(leg=leg) for leg, g in zip(LEG_NAMES, groups) if g >= 0)


LAYER = GaitLayer("quadruped_swing", "gaitatlas.models.quadruped_swing.section", PATTERNS,
                  SECTION_REASONS, "pronking", config=section_config, options=section_options("quadruped_swing"),
                  zeros=zeros, specialize=at_params)
