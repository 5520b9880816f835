"""Poincaré section of ``quadruped_aoa`` (docs/models.md Q4, Q5): lift-off of the
right fore leg (RF), x = 0.

A gait's section is fixed by the leg phases at the RF lift-off, which are part
of the gait's definition: ``cfg = [half_stride, phase_LH, phase_RH, phase_LF]``
(RF is in swing, phase 3, with its timer at 0). The reduced coordinates are

    zr = (ẋ, y, ẏ, φ, φ̇)  followed, for LH, RH, LF in that order, by
         pos_i  − x   for a leg in stance (phase 2),
         timer_i      for a leg in swing (phase 3),
         nothing      for a leg ready to touch down (phase 1).

The RF foot position is fixed by the section (l_RF = 1, foot behind the
shoulder; it does not act on the motion), so the RF shoulder must be at most
at rest length above the ground. Foot positions of legs in the air do not act
on the motion either; they are set to where the leg would land (phase 1) or
where it lifted off (phase 3, at rest length behind its joint).

``half_stride = 0``: the map ends at the next RF lift-off (asymmetric gaits:
bound, gallop). ``half_stride = 1``: it ends at the next LF lift-off and the
legs are relabelled left↔right (LH↔RH, LF↔RF; symmetric gaits: walk, trot,
pace, tölt) (M6). At the end the phases of LH, RH, LF (after relabelling)
must be those of ``cfg``, else the footfall sequence is broken and the end is
rejected with a section code. Foot positions are taken relative to the COM
at the end, so the stride (or half stride) length is subtracted (Q4).

The helpers ``start_legs`` / ``end_legs`` are shared with the section of
``quadruped_headed``, whose reduced coordinates add (θ, θ̇) after φ̇.
"""

import numpy as np

from gaitatlas.hybrid.model import model_function
from gaitatlas.models.quadruped_aoa import (
    ALPHA, LF, LH, LIFTOFF, PHASE, PHI, PHID, POS, READY, RF, RH, STANCE, SWING,
    T_SWING, TIMER, X, XD, Y, YD, joint,
)

N_REDUCED = 8
N_BASE = 5

# section codes (> 0: the start or the end does not fit the section)
BELOW_GROUND = 1
BAD_LENGTH = 2
RF_TOO_HIGH = 3
STANCE_NOT_COMPRESSED = 4
TIMER_EXPIRED = 5
PHASE_MISMATCH_LH = 6   # + leg index (LH, RH, LF)
TERMINAL_NOT_SWING = 9
BAD_PHASE = 10
NOT_FINITE = 11


@model_function
def n_leg_keys(cfg):
    n = 0
    for i in range(3):
        ph = cfg[1 + i]
        if ph == STANCE or ph == SWING:
            n += 1
    return n


@model_function
def section_stop(cfg):
    if cfg[0] != 0.0:
        return LIFTOFF + LF, 1
    return LIFTOFF + RF, 1


@model_function
def start_legs(zr, k0, p, cfg, y, z):
    """Fill the legs' discrete state and timers from zr[k0:] (see module doc)."""
    for k in range(zr.shape[0]):
        if not np.isfinite(zr[k]):
            return NOT_FINITE
    for i in range(4):
        xj, yj = joint(i, y, p)
        if not (yj > 0.0):
            return BELOW_GROUND
    xf, yf = joint(RF, y, p)
    if not (yf < 1.0):
        return RF_TOO_HIGH
    z[PHASE + RF] = SWING
    y[TIMER + RF] = 0.0
    z[POS + RF] = xf - np.sqrt(1.0 - yf * yf)
    k = k0
    for i in range(3):
        ph = cfg[1 + i]
        xj, yj = joint(i, y, p)
        if ph == STANCE:
            z[PHASE + i] = STANCE
            z[POS + i] = zr[k]
            k += 1
            dx = z[POS + i] - xj
            if not (dx * dx + yj * yj < 1.0):
                return STANCE_NOT_COMPRESSED
            y[TIMER + i] = 0.0
        elif ph == SWING:
            z[PHASE + i] = SWING
            y[TIMER + i] = zr[k]
            k += 1
            if not (y[TIMER + i] < p[T_SWING]):
                return TIMER_EXPIRED
            z[POS + i] = xj - np.sqrt(max(0.0, 1.0 - yj * yj))
        elif ph == READY:
            z[PHASE + i] = READY
            y[TIMER + i] = p[T_SWING]
            z[POS + i] = xj + np.sin(p[ALPHA + i])
        else:
            return BAD_PHASE
    return 0


@model_function
def end_legs(y, z, p, cfg, zr_out, k0):
    """Pack the legs' part of the state at the terminal lift-off, relabelled
    for half strides; returns (section code, stride length)."""
    half = cfg[0] != 0.0
    stride = y[X]
    term = LF if half else RF
    if z[PHASE + term] != SWING:
        return TERMINAL_NOT_SWING, stride
    k = k0
    for i in range(3):
        src = i
        if half:
            src = i + 1 if i % 2 == 0 else i - 1     # LH<->RH, LF<->RF
        ph = cfg[1 + i]
        if z[PHASE + src] != ph:
            return PHASE_MISMATCH_LH + i, stride
        if ph == STANCE:
            zr_out[k] = z[POS + src] - stride
            k += 1
        elif ph == SWING:
            zr_out[k] = y[TIMER + src]
            k += 1
    return 0, stride


@model_function
def section_start(zr, p, cfg, y, z):
    if zr.shape[0] != N_BASE + n_leg_keys(cfg):
        return BAD_LENGTH
    y[:] = 0.0
    z[:] = 0.0
    y[X] = 0.0
    y[XD] = zr[0]
    y[Y] = zr[1]
    y[YD] = zr[2]
    y[PHI] = zr[3]
    y[PHID] = zr[4]
    return start_legs(zr, N_BASE, p, cfg, y, z)


@model_function
def section_end(y, z, p, cfg, zr_out):
    zr_out[0] = y[XD]
    zr_out[1] = y[Y]
    zr_out[2] = y[YD]
    zr_out[3] = y[PHI]
    zr_out[4] = y[PHID]
    return end_legs(y, z, p, cfg, zr_out, N_BASE)
