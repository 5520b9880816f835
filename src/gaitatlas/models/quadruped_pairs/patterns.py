"""The gait layer of ``quadruped_pairs`` (docs/models.md S5): the apex section's
footfall patterns, the reasons its section (:mod:`.section`) gives, its options
and its trivial multipliers.

Every pattern is a full stride from a flight apex to the first flight apex
after both pairs have touched down:

- ``pronking``: both pairs free (they land as B6 lets them);
- ``bounding``: the hind pair leads (the fore pair is held until the hind
  pair lands, the hind pair after its lift-off until the fore pair lands);
- ``bounding-fore-first``: the fore pair leads.

The section coordinates are (ẋ, y, φ, φ̇, α_H, α̇_H, α_F, α̇_F); at J = inf the
trunk does not pitch and φ, φ̇ are left out (:func:`at_params`).

Trivial multipliers: +1 (the energy family) and one 0 per pair: at the apex
both pairs swing, and a massless swing leg's (α, α̇) reach the next apex only
through its touch-down (one number), so each pair costs the map one rank.
"""

from __future__ import annotations

import numpy as np

from gaitatlas.gaits.patterns import GaitLayer, Pattern
from gaitatlas.models._spring_trunk.declare import apex_patterns, section_options, section_reasons

from . import section as _sec
from .dynamics import LEG_NAMES, N_LEGS

_DOCS = {
    "pronking": "a full stride from a flight apex: both pairs land (B6), lift off, and the map "
                "ends at the next flight apex",
    "bounding": "a full stride from a flight apex with the hind pair leading: the fore pair is "
                "held until the hind pair lands, the hind pair after its lift-off until the "
                "fore pair lands; ends at the first flight apex after both have landed",
    "bounding-fore-first": "as bounding with the fore pair leading",
}
_CODES = {"pronking": _sec.PRONKING, "bounding": _sec.BOUNDING,
          "bounding-fore-first": _sec.BOUNDING_FORE_FIRST}


def _pattern(name: str, keys: tuple[str, ...]) -> Pattern:
    return Pattern(name, _CODES[name], keys, False, _DOCS[name], model="quadruped_pairs",
                   swing_zero=False, full_stride_multipliers=False)


#: the patterns at finite J and at J = inf, and the pattern of a parameter set
PATTERNS, RIGID_PATTERNS, at_params = apex_patterns(_pattern, _CODES, LEG_NAMES)
SECTION_REASONS = section_reasons(N_LEGS, "pair")


def section_config(pattern: Pattern, options: dict) -> np.ndarray:
    """[pattern code, arm tolerance, passing] (:mod:`.section`)."""
    return np.array([float(pattern.code), float(options["arm_tolerance"]),
                     1.0 if options["arming"] == "passing" else 0.0])


SWING_ZERO = ("massless swing leg ({pair}): its state at the apex acts only through its "
              "touch-down")


def zeros(pmap, z, J) -> tuple[str, ...]:
    """One structural zero per pair (both swing at the apex)."""
    return tuple(SWING_ZERO.format(pair=p) for p in ("hind pair", "fore pair"))


LAYER = GaitLayer("quadruped_pairs", "gaitatlas.models.quadruped_pairs.section", PATTERNS,
                  SECTION_REASONS, "pronking", config=section_config, options=section_options("quadruped_pairs"),
                  zeros=zeros, specialize=at_params)
