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

import numpy as np

from gaitatlas.hybrid.model import model_function

from .dynamics import (
    AFD, AF, AH, AHD, ARM_TOL, ARMED, HELD, J_PITCH, LOCK, PASSING, PHASE, PHI, PHID,
    STANCE, STOP_RULE, UNARMED, X, XD, Y, YD, foot_height, joint,
)

N_REDUCED = 8

PRONKING = 0
BOUNDING = 1
BOUNDING_FORE_FIRST = 2

# section codes (> 0: the start or the end does not fit the section)
BELOW_GROUND = 1
BAD_LENGTH = 2
NOT_FINITE = 3
STANCE_AT_END = 4


@model_function
def section_stop(cfg):
    return -1, 1  # the apex handler and group_done end the map


@model_function
def section_start(zr, p, cfg, y, z):
    pattern = int(cfg[0])
    rigid = not np.isfinite(p[J_PITCH])
    n = zr.shape[0]
    if (rigid and n != 6) or (not rigid and n != 8):
        return BAD_LENGTH
    for i in range(n):
        if not np.isfinite(zr[i]):
            return NOT_FINITE
    y[:] = 0.0
    y[X] = 0.0
    y[XD] = zr[0]
    y[Y] = zr[1]
    y[YD] = 0.0
    o = 2
    if not rigid:
        y[PHI] = zr[2]
        y[PHID] = zr[3]
        o = 4
    y[AH] = zr[o]
    y[AHD] = zr[o + 1]
    y[AF] = zr[o + 2]
    y[AFD] = zr[o + 3]
    z[:] = 0.0
    for i in range(2):
        xj, yj, xjd, yjd = joint(i, y, p)
        if not yj > 0.0:
            return BELOW_GROUND
        # B6 at the start: a foot at or below the ground (within the tolerance) is unarmed
        z[PHASE + i] = ARMED if foot_height(i, y, p) > cfg[1] else UNARMED
    z[ARM_TOL] = cfg[1]
    z[PASSING] = cfg[2]
    z[STOP_RULE] = 1.0
    if pattern == BOUNDING:
        z[PHASE + 1] = HELD
        z[LOCK + 0] = 1.0
    elif pattern == BOUNDING_FORE_FIRST:
        z[PHASE + 0] = HELD
        z[LOCK + 1] = 1.0
    return 0


@model_function
def _wrap(a):
    """Angle in (-π, π] (a swing leg may have swung round)."""
    return a - 2.0 * np.pi * np.floor((a + np.pi) / (2.0 * np.pi)) if abs(a) > np.pi else a


@model_function
def section_end(y, z, p, cfg, zr_out):
    """Pack the state at the terminal apex; returns (section code, stride length)."""
    stride = y[X]
    if z[PHASE] == STANCE or z[PHASE + 1] == STANCE:
        return STANCE_AT_END, stride
    zr_out[0] = y[XD]
    zr_out[1] = y[Y]
    o = 2
    if np.isfinite(p[J_PITCH]):
        zr_out[2] = _wrap(y[PHI])
        zr_out[3] = y[PHID]
        o = 4
    zr_out[o] = _wrap(y[AH])
    zr_out[o + 1] = y[AHD]
    zr_out[o + 2] = _wrap(y[AF])
    zr_out[o + 3] = y[AFD]
    return 0, stride
