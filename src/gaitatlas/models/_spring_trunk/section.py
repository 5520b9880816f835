"""The flight-apex section of a trunk on n spring legs (docs/models.md S5),
compiled; shared by ``quadruped_pairs`` and ``quadruped_swing``, whose
section modules add the pattern (which legs are free, held, in which
groups).

The section is the apex of a flight, ẏ crossing 0 downward with no leg in
stance, at x = 0. Its reduced coordinates are

- finite J:  zr = (ẋ, y, φ, φ̇, α_0, α̇_0, …, α_{n−1}, α̇_{n−1})
- J = inf:   zr = (ẋ, y, α_0, α̇_0, …)            (φ ≡ 0, φ̇ ≡ 0)

(n legs in the order of the model's state).
"""

import numpy as np

from gaitatlas.hybrid.model import model_function

from .dynamics import ANG, ARMED, J_PITCH, PHASE, PHI, STANCE, UNARMED, X, Y, foot_height, joint, slots

# section codes (> 0: the start or the end does not fit the section)
BELOW_GROUND = 1
BAD_LENGTH = 2
NOT_FINITE = 3
STANCE_AT_END = 4


@model_function
def section_stop(cfg):
    return -1, 1  # the apex handler and group_done end the map


@model_function(inline="always")
def apex_start(zr, p, cfg, n, flags, y, z):
    """The state of n legs at the apex zr (x = 0, ẏ = 0) into y; z zeroed but
    for the section's flags from index ``flags`` (stop_rule = 1, stop,
    arm_tol = cfg[1], passing = cfg[2]); returns 0, or the section code of a
    start that does not fit."""
    xd, yd, phid, rate = slots(n)
    rigid = not np.isfinite(p[J_PITCH])
    m = zr.shape[0]
    if (rigid and m != 2 + 2 * n) or (not rigid and m != 4 + 2 * n):
        return BAD_LENGTH
    for i in range(m):
        if not np.isfinite(zr[i]):
            return NOT_FINITE
    y[:] = 0.0
    y[X] = 0.0
    y[xd] = zr[0]
    y[Y] = zr[1]
    y[yd] = 0.0
    o = 2
    if not rigid:
        y[PHI] = zr[2]
        y[phid] = zr[3]
        o = 4
    for i in range(n):
        y[ANG + i] = zr[o + 2 * i]
        y[rate + i] = zr[o + 2 * i + 1]
    z[:] = 0.0
    for i in range(n):
        xj, yj, xjd, yjd = joint(i, n, y, p)
        if not yj > 0.0:
            return BELOW_GROUND
    z[flags] = 1.0
    z[flags + 2] = cfg[1]
    z[flags + 3] = cfg[2]
    return 0


@model_function(inline="always")
def free_phase(i, n, y, p, tol):
    """B6 at the start for a free leg: a foot at or below the ground (within
    the tolerance ``tol``) is unarmed."""
    return ARMED if foot_height(i, n, y, p) > tol else UNARMED


@model_function
def _wrap(a):
    """Angle in (-π, π] (a swing leg may have swung round)."""
    return a - 2.0 * np.pi * np.floor((a + np.pi) / (2.0 * np.pi)) if abs(a) > np.pi else a


@model_function(inline="always")
def apex_end(y, z, p, n, swap, zr_out):
    """Pack the state of n legs at the terminal apex into zr_out, the legs
    relabelled left ↔ right (leg i's coordinates from leg i ^ 1) if ``swap``;
    returns (section code, stride length)."""
    xd, yd, phid, rate = slots(n)
    stride = y[X]
    for i in range(n):
        if z[PHASE + i] == STANCE:
            return STANCE_AT_END, stride
    zr_out[0] = y[xd]
    zr_out[1] = y[Y]
    o = 2
    if np.isfinite(p[J_PITCH]):
        zr_out[2] = _wrap(y[PHI])
        zr_out[3] = y[phid]
        o = 4
    for i in range(n):
        src = (i ^ 1) if swap else i
        zr_out[o + 2 * i] = _wrap(y[ANG + src])
        zr_out[o + 2 * i + 1] = y[rate + src]
    return 0, stride
