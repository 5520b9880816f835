"""Poincaré section of ``quadruped_pairs`` (docs/models.md S5): the flight apex.

The section is the apex of a flight, ẏ crossing 0 downward with no pair in
stance, at x = 0. Its reduced coordinates are

- finite J:  zr = (ẋ, y, φ, φ̇, α_H, α̇_H, α_F, α̇_F)
- J = inf:   zr = (ẋ, y, α_H, α̇_H, α_F, α̇_F)      (φ ≡ 0, φ̇ ≡ 0)

The map runs to the first flight apex after both pairs have touched down
(loading touch-downs): one full stride of pronking (both pairs land, lift off,
one flight) and of bounding (hind stance, fore stance, each followed by a
flight or not).

``cfg`` = [pattern, arm_tolerance, passing]. Patterns:

0 pronking   both pairs are free from the start (B6: a foot above
             ``arm_tolerance`` is armed).
1 bounding   the hind pair leads: the fore pair is held (phase 3: it can
             neither land nor be armed) until the hind pair touches down, and
             the hind pair is held after its lift-off until the fore pair
             touches down. A release applies B6 and the passing rule (§2
             Decision 2) at that instant.
2 bounding-fore-first
             the same with the roles of the pairs exchanged.

The holds are what makes bounding in place a different orbit from pronking in
place: with vertical legs both feet are at the same height, so without them
both pairs would land together. Near bounding in place the held pair's foot is
O(ε²) above the ground when it is released, moving down with the trunk: the
passing rule lets it pass the ground, as the biped's swing foot near running
in place.
"""

from gaitatlas.hybrid.model import model_function
from gaitatlas.models._spring_trunk.section import (  # noqa: F401
    BAD_LENGTH, BELOW_GROUND, NOT_FINITE, STANCE_AT_END, apex_end, apex_start, free_phase,
    section_stop,
)

from .dynamics import HELD, LOCK, N_LEGS, PHASE, STOP_RULE

N_REDUCED = 8

PRONKING = 0
BOUNDING = 1
BOUNDING_FORE_FIRST = 2


@model_function
def section_start(zr, p, cfg, y, z):
    code = apex_start(zr, p, cfg, N_LEGS, STOP_RULE, y, z)
    if code != 0:
        return code
    for i in range(N_LEGS):
        z[PHASE + i] = free_phase(i, N_LEGS, y, p, cfg[1])
    pattern = int(cfg[0])
    if pattern == BOUNDING:
        z[PHASE + 1] = HELD
        z[LOCK + 0] = 1.0
    elif pattern == BOUNDING_FORE_FIRST:
        z[PHASE + 0] = HELD
        z[LOCK + 1] = 1.0
    return 0


@model_function
def section_end(y, z, p, cfg, zr_out):
    """Pack the state at the terminal apex; returns (section code, stride length)."""
    return apex_end(y, z, p, N_LEGS, False, zr_out)
