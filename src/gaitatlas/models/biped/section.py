"""Poincaré sections of the ``biped`` (docs/models.md B7, B8, B10): right
touch-down, x = 0; or the apex of a flight, x = 0.

The reduced coordinates at the section are

- single-stance start (only r in stance):  zr = (ẋ, ẏ, α_r, α_l, α̇_l)
- double-stance start (l also in stance):  zr = (ẋ, ẏ, α_l, α_r)

with y = cos α_r, the right foot at sin α_r, α̇_r from stance kinematics (B4)
and, for a double-stance start, the left foot at s_l = y tan α_l.

``cfg`` = [pattern, arm_tolerance, placement_tolerance, passing]. Patterns (B8):

0 symmetric-single-stance   half stride to the next left touch-down, relabel;
                            the right leg is locked after its lift-off.
1 asymmetric-double-stance  full stride to the next right touch-down; the left
                            leg is in stance then, or about to land.
2 symmetric-double-stance   half stride to the next left touch-down, relabel;
                            the right leg is in stance then, or about to land.
3 symmetric-single-double-stance
                            half stride to the first left touch-down that
                            begins a double-stance phase (right in stance),
                            relabel; left touch-downs while the right leg is in
                            the air do not end it.
4 asymmetric-single-stance  full stride to the next right touch-down, which must
                            find the left leg in the air (galloping with two
                            flight phases); no relabelling, no leg locked.
5 apex                      the apex section (B10): starts at a flight apex
                            (ẏ = 0, both legs in the air) with
                            zr = (ẋ, y, α_l, α̇_l, α_r, α̇_r); full stride to the
                            first flight apex after both legs have touched
                            down (stop rule 4 of the dynamics); no relabelling,
                            no leg locked. A foot at or below the ground
                            (within ``arm_tolerance``) is unarmed (B6); the
                            passing rule does not apply (in flight the feet are
                            well above the ground). Hopping, galloping.
6 apex-alternating          the same section and end for running: the legs
                            alternate as in pattern 0. The right leg is locked
                            (phase 3) until the left one touches down, and each
                            leg after its lift-off until the other one touches
                            down; a release applies B6 and the passing rule
                            (``arming``) at that instant, as pattern 0's
                            section start does for its swing leg (stop rules 5,
                            6 of the dynamics).

A swing leg that starts with its foot at or below the ground is unarmed (B6);
"at" means within ``arm_tolerance`` (default 1e-6 l0). The tolerance makes the
map smooth at in-place orbits, where the swing foot is exactly at ground level
and a finite-difference perturbation of α_l would raise it by O(h²) and make it
touch down at once.

With ``passing`` = 1 (the default of :class:`~gaitatlas.gaits.PoincareMap`,
``arming="passing"``) a swing foot above the ground but moving down at the
section is unarmed too: it is on its way through the ground level (the leg has
no knee) and is armed when it next rises through it. docs/models.md B6 leaves this
case open; the literal reading (armed, so it lands at once) makes every
running branch that leaves running in place start with a touch-down at the
section, because there the swing foot sits O(ε²) above the ground and moves
down with the trunk. ``arming="b6"`` keeps the literal rule.

Double-stance sections place the other leg's foot at s = y tan α (B7): exact
when it is in stance, and first-order exact when it lands at nearly the same
instant (hopping, where the two legs land together). So at the end of a
double-stance map the other leg may be in stance (its angle from its foot) or
still in the air with its foot within ``placement_tolerance`` (default 1e-3
l0) of the ground (its swing angle); a foot higher than that breaks the
footfall sequence. The placement changes the leg's spring energy by
½ k (1 − l)², so the map is conservative only to that order: the explorer
checks the full periodicity residual of every point. For pattern 3 a left touch-down ends the map when the right
leg is in stance or its foot is within ``arm_tolerance`` of the ground.

In-place orbits (B8): for patterns 1–3 bouncing in place with vertical legs is
two-legged hopping in place (both legs land and lift off together), for
pattern 0 it is running in place (one leg in stance, the other passing through
the ground unarmed). For pattern 3 the half stride is one hop; the footfalls of
4-beat hopping and walking appear only off the in-place orbit, where the
right leg's lift-off separates from the left's.
"""

import numpy as np

from gaitatlas.hybrid.model import model_function

from .dynamics import (
    AL, ALD, APEX_SEEN, AR, ARD, ARMED, CONTACT_TOL, FOOT, LOCK, PHASE, STANCE,
    LOCKED, STOP_APEX, STOP_APEX_RELEASE_B6, STOP_APEX_RELEASE_PASSING, STOP_LEFT_TD, STOP_LEFT_TD_RIGHT_STANCE, STOP_RIGHT_TD, STOP_RULE,
    TOUCHED, UNARMED, X, XD, Y, YD,
)

N_REDUCED = 6

SYMMETRIC_SINGLE_STANCE = 0
ASYMMETRIC_DOUBLE_STANCE = 1
SYMMETRIC_DOUBLE_STANCE = 2
SYMMETRIC_SINGLE_DOUBLE_STANCE = 3
ASYMMETRIC_SINGLE_STANCE = 4
APEX_STRIDE = 5
APEX_ALTERNATING = 6
N_APEX = 6

# section codes (> 0: the start or the end does not fit the section)
BELOW_GROUND = 1
RIGHT_NOT_IN_AIR = 2
LEFT_NOT_IN_STANCE = 3
RIGHT_NOT_IN_STANCE = 4
BAD_LEG_ANGLE = 5
BAD_LENGTH = 6
LEFT_NOT_IN_AIR = 7
STANCE_AT_APEX = 8
NOT_AN_APEX = 9


@model_function
def is_single_stance(pattern):
    return pattern == SYMMETRIC_SINGLE_STANCE or pattern == ASYMMETRIC_SINGLE_STANCE


@model_function
def section_stop(cfg):
    return -1, 1  # the biped's stop rule lives in its discrete state


@model_function
def apex_start(zr, cfg, y, z):
    """The apex section's start (patterns 5, 6, B10): a flight apex at x = 0."""
    if zr.shape[0] != N_APEX:
        return BAD_LENGTH
    for i in range(N_APEX):
        if not np.isfinite(zr[i]):
            return BAD_LEG_ANGLE
    if not zr[1] > 0.0:
        return BELOW_GROUND
    y[X] = 0.0
    y[Y] = zr[1]
    y[XD] = zr[0]
    y[YD] = 0.0
    y[AL] = zr[2]
    y[ALD] = zr[3]
    y[AR] = zr[4]
    y[ARD] = zr[5]
    z[:] = 0.0
    for i in range(2):
        z[PHASE + i] = ARMED if zr[1] - np.cos(y[AL + i]) > cfg[1] else UNARMED
    z[STOP_RULE] = STOP_APEX
    if int(cfg[0]) == APEX_ALTERNATING:
        z[PHASE + 1] = LOCKED
        z[LOCK] = z[LOCK + 1] = 1.0
        z[CONTACT_TOL] = cfg[1]
        passing = cfg.shape[0] > 3 and cfg[3] != 0.0
        z[STOP_RULE] = STOP_APEX_RELEASE_PASSING if passing else STOP_APEX_RELEASE_B6
    return 0


@model_function
def section_start(zr, p, cfg, y, z):
    pattern = int(cfg[0])
    if pattern == APEX_STRIDE or pattern == APEX_ALTERNATING:
        return apex_start(zr, cfg, y, z)
    single = is_single_stance(pattern)
    if single:
        if zr.shape[0] != 5:
            return BAD_LENGTH
        xd, yd, ar, al, ald = zr[0], zr[1], zr[2], zr[3], zr[4]
    else:
        if zr.shape[0] != 4:
            return BAD_LENGTH
        xd, yd, al, ar = zr[0], zr[1], zr[2], zr[3]
        ald = 0.0
    if not (abs(ar) < 0.5 * np.pi) or not np.isfinite(xd) or not np.isfinite(yd):
        return BELOW_GROUND
    if not np.isfinite(al) or not np.isfinite(ald):
        return BAD_LEG_ANGLE
    yy = np.cos(ar)
    sr = np.sin(ar)
    y[X] = 0.0
    y[Y] = yy
    y[XD] = xd
    y[YD] = yd
    y[AR] = ar
    y[ARD] = -xd * yy - sr * yd
    y[AL] = al
    z[:] = 0.0
    z[PHASE + 1] = STANCE
    z[FOOT + 1] = sr
    if single:
        y[ALD] = ald
        height = yy - np.cos(al)
        rate = yd + np.sin(al) * ald
        passing = cfg.shape[0] > 3 and cfg[3] != 0.0 and rate < 0.0
        z[PHASE] = UNARMED if (height <= cfg[1] or passing) else ARMED
        if pattern == SYMMETRIC_SINGLE_STANCE:
            z[LOCK + 1] = 1.0
            z[STOP_RULE] = STOP_LEFT_TD
        else:
            z[STOP_RULE] = STOP_RIGHT_TD
    else:
        if not (abs(al) < 0.5 * np.pi):
            return BAD_LEG_ANGLE
        sl = yy * np.tan(al)
        z[PHASE] = STANCE
        z[FOOT] = sl
        y[ALD] = (-xd * yy - sl * yd) / (sl * sl + yy * yy)
        if pattern == ASYMMETRIC_DOUBLE_STANCE:
            z[STOP_RULE] = STOP_RIGHT_TD
        elif pattern == SYMMETRIC_DOUBLE_STANCE:
            z[STOP_RULE] = STOP_LEFT_TD
        else:
            z[STOP_RULE] = STOP_LEFT_TD_RIGHT_STANCE
            z[CONTACT_TOL] = cfg[1]
    z[TOUCHED] = 0.0
    return 0


@model_function
def _wrap(a):
    """Angle in (-π, π] (a swing leg may have swung round)."""
    return a - 2.0 * np.pi * np.floor((a + np.pi) / (2.0 * np.pi)) if abs(a) > np.pi else a


@model_function
def section_end(y, z, p, cfg, zr_out):
    """Pack the state at the terminal touch-down (relabelled for half strides),
    or at the terminal apex (pattern 5).

    Returns (section code, stride length); the stride length is x at the end
    (half the stride for the symmetric patterns).
    """
    pattern = int(cfg[0])
    stride = y[X]
    if pattern == APEX_STRIDE or pattern == APEX_ALTERNATING:
        if z[PHASE] == STANCE or z[PHASE + 1] == STANCE:
            return STANCE_AT_APEX, stride
        if not int(z[TOUCHED]) & APEX_SEEN:
            return NOT_AN_APEX, stride
        zr_out[0] = y[XD]
        zr_out[1] = y[Y]
        zr_out[2] = _wrap(y[AL])
        zr_out[3] = y[ALD]
        zr_out[4] = _wrap(y[AR])
        zr_out[5] = y[ARD]
        return 0, stride
    zr_out[0] = y[XD]
    zr_out[1] = y[YD]
    if pattern == SYMMETRIC_SINGLE_STANCE:
        if z[PHASE + 1] == STANCE:
            return RIGHT_NOT_IN_AIR, stride
        zr_out[2] = _wrap(y[AL])
        zr_out[3] = _wrap(y[AR])
        zr_out[4] = y[ARD]
        return 0, stride
    if pattern == ASYMMETRIC_SINGLE_STANCE:
        if z[PHASE] == STANCE:
            return LEFT_NOT_IN_AIR, stride
        zr_out[2] = _wrap(y[AR])
        zr_out[3] = _wrap(y[AL])
        zr_out[4] = y[ALD]
        return 0, stride
    if pattern == ASYMMETRIC_DOUBLE_STANCE:
        other, code = 0, LEFT_NOT_IN_STANCE
    else:
        other, code = 1, RIGHT_NOT_IN_STANCE
    if z[PHASE + other] == STANCE:
        other_angle = np.arctan2(z[FOOT + other] - y[X], y[Y])
    elif y[Y] - np.cos(y[AL + other]) <= cfg[2]:
        other_angle = _wrap(y[AL + other])
    else:
        return code, stride
    if other == 0:
        zr_out[2] = other_angle
        zr_out[3] = _wrap(y[AR])
    else:
        zr_out[2] = other_angle
        zr_out[3] = _wrap(y[AL])
    return 0, stride
