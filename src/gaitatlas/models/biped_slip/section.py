"""Poincaré sections of ``biped_slip`` (docs/models.md §3). ``cfg = [pattern]``.

Running: the **apex** of a flight (ẏ crossing 0 downward), x = 0, the right
leg ready to land next and the left locked. ẏ = 0 is fixed by the section, so

    zr = (ẋ, y).

Walking: **mid-stance**, the right (stance) leg vertical (x crossing foot_r
upward, x = foot_r = 0) while the left leg swings, ready to land:

    zr = (ẋ, y, ẏ).

Why mid-stance and not touch-down: at mid-stance the state has no leg angle
(the stance foot is under the COM) and in a single support (one leg on the
ground), so the section coordinates are the plain COM state; a symmetric
walk has ẏ = 0 there (time reversal about mid-stance), which makes it easy to
guess; and unlike touch-down it is crossed once per step also by walks whose
double-support phase is very short or vanishes. (Touch-down would fix y =
cos α0 and leave (ẋ, ẏ); apex heights in walking come in pairs on double-humped
forces, so apex is no walking section.)

Patterns (codes):

0 running           half stride to the next apex (after the right stance),
                    then relabel l↔r; the left leg must be ready then.
1 running-full      full stride: to the second apex (right stance, left stance).
2 walking           half stride to the next mid-stance of the left leg, relabel;
                    the right leg must be in swing then.
3 walking-full      full stride to the next mid-stance of the right leg; the
                    left leg must be in swing then.

Energy is conserved, so each map has one multiplier +1 (the family); the
running map is 2-dimensional (the classic one-dimensional apex return map on
an energy level), the walking map 3-dimensional.
"""

import numpy as np

from gaitatlas.hybrid.model import model_function
from gaitatlas.models.biped_slip import (
    APEX, FOOT, LOCKED, PHASE, READY, STANCE, VERTICAL_L, VERTICAL_R, X, XD, Y, YD,
)

N_REDUCED = 3

RUNNING, RUNNING_FULL, WALKING, WALKING_FULL = 0, 1, 2, 3

BELOW_GROUND = 1
BAD_LENGTH = 2
NOT_COMPRESSED = 3
READY_LEG_IN_STANCE = 4
SWING_LEG_IN_STANCE = 5
NOT_FINITE = 6


@model_function
def section_stop(cfg):
    pattern = int(cfg[0])
    if pattern == RUNNING:
        return APEX, 1
    if pattern == RUNNING_FULL:
        return APEX, 2
    if pattern == WALKING:
        return VERTICAL_L, 1
    return VERTICAL_R, 1


@model_function
def section_start(zr, p, cfg, y, z):
    pattern = int(cfg[0])
    running = pattern == RUNNING or pattern == RUNNING_FULL
    n = 2 if running else 3
    if zr.shape[0] != n:
        return BAD_LENGTH
    for k in range(n):
        if not np.isfinite(zr[k]):
            return NOT_FINITE
    y[:] = 0.0
    z[:] = 0.0
    y[XD] = zr[0]
    y[Y] = zr[1]
    if not (y[Y] > 0.0):
        return BELOW_GROUND
    if running:
        z[PHASE + 1] = READY
        z[PHASE] = LOCKED
    else:
        if not (y[Y] < 1.0):
            return NOT_COMPRESSED
        y[YD] = zr[2]
        z[PHASE + 1] = STANCE
        z[FOOT + 1] = 0.0
        z[PHASE] = READY
    return 0


@model_function
def section_end(y, z, p, cfg, zr_out):
    """State at the terminal event, relabelled l↔r for half strides."""
    pattern = int(cfg[0])
    stride = y[X]
    zr_out[0] = y[XD]
    zr_out[1] = y[Y]
    if pattern == RUNNING or pattern == RUNNING_FULL:
        ready = 0 if pattern == RUNNING else 1
        if z[PHASE + ready] != READY:
            return READY_LEG_IN_STANCE, stride
        return 0, stride
    zr_out[2] = y[YD]
    swing = 1 if pattern == WALKING else 0
    if z[PHASE + swing] == STANCE:
        return SWING_LEG_IN_STANCE, stride
    return 0, stride
