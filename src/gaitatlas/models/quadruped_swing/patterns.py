"""The gait layer of ``quadruped_swing`` (docs/models.md S5, S7): the apex
section's and LH's touch-down section's footfall patterns, the reasons its
sections (:mod:`.section`) give, its options and its trivial multipliers.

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

LH's touch-down section (S7 Decisions 12, 16) holds the gaits without a
flight too, the walks: half strides from LH's touch-down to RH's,
relabelled, every leg free; one pattern per set of the other legs in stance
at the section, named ``touchdown-`` and those legs (``touchdown-none``: LH
lands alone):

- ``touchdown-RH-RF``: lateral-sequence walks (LH, LF, RH, RF), RH and RF
  standing as LH lands;
- ``touchdown-RH-LF``: diagonal-sequence walks (LH, RF, RH, LF);
- ``touchdown-RH-LF-RF``: the slow walks (fore duty factor above ¾);
- ``touchdown-none``, ``touchdown-RF``, ``touchdown-LF``, ``touchdown-RH``,
  ``touchdown-LF-RF``: gaits with flights (trots, paces, running walks)
  read on this section, and the walks' neighbours where a lift-off crosses
  LH's touch-down (M10).

Its coordinates: (ẋ, ẏ, α_LH, φ, φ̇, then per leg RH, LF, RF its α and,
in swing, α̇); at J = inf without φ, φ̇. Trivial multipliers: +1 and one 0
per leg swinging at the start that lands in the map.
"""

from __future__ import annotations

import numpy as np

from gaitatlas.gaits.patterns import GaitLayer, Pattern
from gaitatlas.models._spring_trunk.declare import apex_patterns, rigid, section_options, section_reasons

from . import section as _sec
from .dynamics import LEG_NAMES, N_LEGS
from .section import TOUCHDOWN_CODE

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

#: the fore legs free in a touch-down pattern's half stride (group 0; S7 Decision 16): the
#: fore leg of the footfall sequence where the legs standing at LH's touch-down tell it
_SEQUENCE_FORE = {"touchdown-RH-RF": ("LF",), "touchdown-RH-LF": ("RF",), "touchdown-RF": ("LF",),
                  "touchdown-LF": ("RF",)}

#: LH's touch-down section (S7 Decision 16): name → (the legs RH, LF, RF in stance at
#: LH's touch-down, doc); the pattern code is TOUCHDOWN_CODE + a bit per stance leg
_TOUCHDOWN = {
    "touchdown-RH-RF": (("RH", "RF"), "lateral-sequence walks: RH and RF stand as LH lands; "
                        "half a stride to RH's touch-down, which must find LH and LF standing"),
    "touchdown-RH-LF": (("RH", "LF"), "diagonal-sequence walks: RH and LF stand as LH lands; "
                        "half a stride to RH's touch-down, which must find LH and RF standing"),
    "touchdown-RH-LF-RF": (("RH", "LF", "RF"), "the slow walks: three legs stand as LH lands"),
    "touchdown-none": ((), "LH lands alone (after a flight): trots, paces, running walks"),
    "touchdown-RF": (("RF",), "RF stands as LH lands: running walks, lateral sequence"),
    "touchdown-LF": (("LF",), "LF stands as LH lands: running walks, diagonal sequence"),
    "touchdown-RH": (("RH",), "RH stands as LH lands: the hind stances overlap, the fore legs swing"),
    "touchdown-LF-RF": (("LF", "RF"), "both fore legs stand as LH lands"),
}
TOUCHDOWN_LEGS = {name: row[0] for name, row in _TOUCHDOWN.items()}
_OTHER_LEGS = ("RH", "LF", "RF")


def _pattern(name: str, keys: tuple[str, ...]) -> Pattern:
    code, groups, half, doc = _TABLE[name]
    n_groups = len({g for g in groups if g >= 0})
    cfg = (float(code), 0.0, 0.0) + tuple(float(g) for g in groups) + (float(n_groups), 1.0 if half else 0.0)
    # a half stride's branch ending as its flight vanishes goes on on LH's touch-down (S7 D16)
    return Pattern(name, code, keys, half, doc, model="quadruped_swing", cfg=cfg,
                   swing_zero=False, full_stride_multipliers=False,
                   rereads=tuple(_TOUCHDOWN) if half else ())


def touchdown_keys(stance, rigid: bool) -> tuple[str, ...]:
    """The touch-down section's coordinates with the legs ``stance`` standing."""
    legs = tuple(k for leg in _OTHER_LEGS
                 for k in ((f"alpha_{leg}",) if leg in stance else (f"alpha_{leg}", f"alphad_{leg}")))
    return ("xd", "yd", "alpha_LH") + (() if rigid else ("phi", "phid")) + legs


def _touchdown_pattern(name: str, rigid: bool) -> Pattern:
    stance, doc = _TOUCHDOWN[name]
    code = TOUCHDOWN_CODE + sum(1 << i for i, leg in enumerate(_OTHER_LEGS) if leg in stance)
    fore = _SEQUENCE_FORE.get(name, ("LF", "RF"))
    groups = (-1.0, 1.0) + tuple(0.0 if leg in fore else -1.0 for leg in ("LF", "RF"))
    cfg = (float(code), 0.0, 0.0, 1.0) + tuple(1.0 if leg in stance else 0.0 for leg in _OTHER_LEGS) \
        + (2.0, 1.0) + groups
    return Pattern(name, code, touchdown_keys(stance, rigid), True, doc, model="quadruped_swing", cfg=cfg,
                   swing_zero=False, full_stride_multipliers=False, section_touchdown_leg="LH")


#: the patterns at finite J and at J = inf, and the pattern of a parameter set
APEX_PATTERNS, RIGID_APEX_PATTERNS, _apex_at_params = apex_patterns(_pattern, _TABLE, LEG_NAMES)
PATTERNS = {**APEX_PATTERNS, **{n: _touchdown_pattern(n, False) for n in _TOUCHDOWN}}
RIGID_PATTERNS = {**RIGID_APEX_PATTERNS, **{n: _touchdown_pattern(n, True) for n in _TOUCHDOWN}}


def at_params(pattern: Pattern, params) -> Pattern:
    """The pattern with the coordinates of ``params`` (without φ, φ̇ at J = inf)."""
    return (RIGID_PATTERNS if rigid(params) else PATTERNS)[pattern.name]


SECTION_REASONS = {
    **section_reasons(N_LEGS, "leg"),
    _sec.BAD_ANGLE: "a leg standing at LH's touch-down has |alpha + phi| >= pi/2",
    _sec.NOT_AT_TOUCHDOWN: "the map does not end at a hind leg's loading touch-down",
    _sec.FOOTFALLS_CHANGED: "footfall sequence changed: other legs stand at RH's touch-down than "
                            "the pattern's at LH's",
    _sec.SWING_HIP_BELOW: "state below the ground (a hip or shoulder at or below y = 0)",
}


def section_config(pattern: Pattern, options: dict) -> np.ndarray:
    """[pattern code, arm tolerance, passing, groups of LH, RH, LF, RF, number
    of groups, half stride] (:mod:`.section`); on the touch-down section
    [code, arm tolerance, passing, 1 and the stance flags of RH, LF, RF, 2, 1,
    groups of LH, RH, LF, RF]."""
    cfg = np.array(pattern.cfg, float)
    cfg[1] = float(options["arm_tolerance"])
    cfg[2] = 1.0 if options["arming"] == "passing" else 0.0
    return cfg


SWING_ZERO = ("massless swing leg ({leg}): its state at the apex acts only through its "
              "touch-down")


def zeros(pmap, z, J) -> tuple[str, ...]:
    """One structural zero per leg that starts free or is released and lands
    in the map (group ≥ 0); on the touch-down section per leg swinging at the
    start that lands in the map."""
    name = pmap.pattern.name
    if name in TOUCHDOWN_LEGS:
        tr = pmap.trajectory(z, dt_out=1e3)
        events = {e.name for e in tr.events} if tr.outcome.ok else set()
        return tuple(SWING_ZERO.format(leg=leg) for leg in _OTHER_LEGS
                     if leg not in TOUCHDOWN_LEGS[name] and f"touchdown_{leg}" in events)
    groups = GROUPS[name]
    return tuple(SWING_ZERO.format(leg=leg) for leg, g in zip(LEG_NAMES, groups) if g >= 0)


LAYER = GaitLayer("quadruped_swing", "gaitatlas.models.quadruped_swing.section", PATTERNS,
                  SECTION_REASONS, "pronking", config=section_config, options=section_options("quadruped_swing"),
                  zeros=zeros, specialize=at_params)
