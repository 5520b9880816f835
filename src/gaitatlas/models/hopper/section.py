"""Poincaré section of the ``hopper`` (docs/new-model.md P8): touch-down, x = 0.

At a touch-down the foot is on the ground, so the trunk height is y = cos α,
the foot lies at x + sin α and α̇ is the stance-kinematic rate (P3): the
free coordinates are zr = (ẋ, ẏ, α). The map runs one full stride (stance,
lift-off, flight) to the next touch-down that starts a stance; a graze does
not end it. ``cfg`` = [pattern code] (the hopper has one pattern, ``hop``).
"""

import numpy as np

from gaitatlas.hybrid.model import model_function

from .dynamics import ALPHA, ALPHAD, FOOT, PHASE, STANCE, STOP_AT_TD, X, XD, Y, YD

N_REDUCED = 3

# section codes (> 0: the start or the end does not fit the section)
BELOW_GROUND = 1
BAD_LENGTH = 2


@model_function
def section_stop(cfg):
    return -1, 1  # no stop event: group_done ends the map at the touch-down


@model_function
def section_start(zr, p, cfg, y, z):
    if zr.shape[0] != N_REDUCED:
        return BAD_LENGTH
    xd, yd, a = zr[0], zr[1], zr[2]
    if not (abs(a) < 0.5 * np.pi) or not np.isfinite(xd) or not np.isfinite(yd):
        return BELOW_GROUND
    yy = np.cos(a)
    s = np.sin(a)
    y[X] = 0.0
    y[Y] = yy
    y[XD] = xd
    y[YD] = yd
    y[ALPHA] = a
    y[ALPHAD] = -xd * yy - s * yd          # stance kinematics at l = 1 (P3)
    z[:] = 0.0
    z[PHASE] = STANCE
    z[FOOT] = s
    z[STOP_AT_TD] = 1.0
    return 0


@model_function
def section_end(y, z, p, cfg, zr_out):
    """The state at the terminal touch-down; returns (section code, stride length)."""
    zr_out[0] = y[XD]
    zr_out[1] = y[YD]
    a = y[ALPHA]
    if abs(a) > np.pi:  # a swing leg may have swung round
        a -= 2.0 * np.pi * np.floor((a + np.pi) / (2.0 * np.pi))
    zr_out[2] = a
    return 0, y[X]
