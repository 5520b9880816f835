"""Poincaré sections of ``quadruped_swing`` (docs/models.md S5, S7): the
flight apex, and LH's touch-down (S7 Decisions 12, 16).

**The flight apex** (patterns with code < ``TOUCHDOWN_CODE``): ẏ crossing 0
downward with no leg in stance, at x = 0. Its reduced coordinates are

- finite J:  zr = (ẋ, y, φ, φ̇, α_LH, α̇_LH, α_RH, α̇_RH, α_LF, α̇_LF, α_RF, α̇_RF)
- J = inf:   zr = (ẋ, y, α_LH, α̇_LH, …, α_RF, α̇_RF)          (φ ≡ 0, φ̇ ≡ 0)

``cfg`` = [pattern, arm_tolerance, passing, g_LH, g_RH, g_LF, g_RF,
n_groups, half]: the legs' groups (S7, the dynamics' ``group_<leg>``), their
number, and 1 for a half-stride pattern. A leg of group 0 is free from the
start (B6: a foot above ``arm_tolerance`` is armed); a leg of group g > 0
is held until a leg of group g − 1 lands; a leg of group −1 is held for
the whole map. The map runs to the first flight apex after every leg of a
group ≥ 0 has touched down (loading touch-downs). A half-stride map (M6)
then relabels left ↔ right: the section state written for LH is the state
of RH, and so on, so that the held half of the legs becomes the free half
of the next map.

**LH's touch-down** (codes ≥ ``TOUCHDOWN_CODE``, S7 Decision 16): LH's foot
reaches the ground (its stance starts at t = 0), the COM at x = 0; a half
stride (M6) to RH's next loading touch-down (a graze, §2 Decision 3, goes
on), relabelled left ↔ right. The legs' groups (``cfg[9:13]``, the
dynamics' ``group_<leg>`` under stop rule 2) say which legs land in the
half stride, as the apex patterns' holds do: group 0, the fore leg of the
footfall sequence (LF for lateral, RF for diagonal; both fore legs where
the legs standing do not tell), is free (B6 with ``arm_tolerance``); RH,
group 1, is held (from the start if it swings, else after its lift-off)
until a leg of group 0 lands, and released then by B6 alone (mid-swing:
no passing rule); LH and the other fore leg, group −1, are held after
their lift-off to the map's end. So a kneeless swing leg whose foot passes
through the ground mid-swing (a hip below rest length: walks) does not
land there (as the biped's locked leg, §2 Decision 4). A pattern is the set of the other legs in
stance at the section (``cfg[4:7]`` = 1 for RH, LF, RF in stance), and the
map's end must find the relabelled set in stance (else the footfall
sequence changed: a section code), but for a leg that lifted off just
before, its foot within ``PLACEMENT`` of the ground, which is read standing
at its swing angle (the biped's placement, B7: exact where the lift-off is
at the section instant, so that the map goes on continuously across the
pattern's edge there; the energy then only to that order, as the biped's). The reduced coordinates are

- finite J:  zr = (ẋ, ẏ, α_LH, φ, φ̇, then per leg RH, LF, RF: α, α̇ in swing, α in stance)
- J = inf:   zr = (ẋ, ẏ, α_LH, then the legs)

with LH's hip at the ground's height cos ψ_LH (ψ = α + φ, so
y = cos ψ_LH + l_b sin φ), LH's foot at x_hip + sin ψ_LH, a stance leg's
foot at x_j + y_j tan ψ and the stance legs' α̇ from the foot kinematics
(S4). A "standing" leg longer than its rest length (y_j > cos ψ) is past
its lift-off: it swings from there with the lift-off's rate (B5), so that
the state, its energy and the map are continuous across the pattern's edge
where that lift-off crosses LH's touch-down (a reading there is the other
pattern's: such a state is no fixed point, since the map's end reads a
standing leg from its foot, shorter than rest length). The state is a function of these
coordinates, so the energy of the map is exact. ``section_end`` reads the
hind leg that touched down in the map (``down_<leg>``): RH at the map's own
end (relabelled), LH when a state of another map is re-read here (M10); a
state in which neither has landed and RH's swing foot is within
``PLACEMENT`` of the ground is read as at RH's touch-down (the re-reading
just before an event at the section instant, as the biped's placement, B7).
"""

import numpy as np

from gaitatlas.hybrid.model import model_function
from gaitatlas.models._spring_trunk.dynamics import foot_height, joint, stance_rate
from gaitatlas.models._spring_trunk.section import (  # noqa: F401
    BAD_LENGTH, BELOW_GROUND, NOT_FINITE, STANCE_AT_END, _wrap, apex_end, apex_start, free_phase,
)

from .dynamics import (
    ANG, ARM_TOL, DOWN, FOOT, GROUP, HELD, J_PITCH, L_B, N_GROUPS, N_LEGS, PASSING, PHASE, PHI, PHID,
    RATE, STANCE, STOP_RULE, TOUCHDOWN_RULE, X, XD, Y, YD,
)

N_REDUCED = 12
#: the first pattern code on LH's touch-down section
TOUCHDOWN_CODE = 8

#: a re-read state whose RH foot is this close (l0) to the ground is read at RH's touch-down
PLACEMENT = 1e-3

# the touch-down section's codes (after the apex section's 1-4)
BAD_ANGLE = 5          # a stance leg's |ψ| ≥ π/2
NOT_AT_TOUCHDOWN = 7   # no hind leg's touch-down (or both) in the map read
FOOTFALLS_CHANGED = 8  # another set of legs in stance at the end than the pattern's
SWING_HIP_BELOW = 9    # a joint at or below the ground


@model_function
def section_stop(cfg):
    """The handlers and group_done end the map: at the apex (the apex
    patterns), or at RH's first loading touch-down (the touch-down
    patterns: the stop rule ``TOUCHDOWN_RULE``; a graze goes on)."""
    return -1, 1


@model_function
def touchdown_start(zr, p, cfg, y, z):
    """The state at LH's touch-down (see the module) into y, z; 0 or a
    section code."""
    rigid = not np.isfinite(p[J_PITCH])
    m = 3 if rigid else 5
    for i in range(1, N_LEGS):
        m += 1 if cfg[3 + i] != 0.0 else 2
    if zr.shape[0] != m:
        return BAD_LENGTH
    for i in range(m):
        if not np.isfinite(zr[i]):
            return NOT_FINITE
    y[:] = 0.0
    z[:] = 0.0
    phi = 0.0
    o = 3
    if not rigid:
        phi = zr[3]
        y[PHI] = phi
        y[PHID] = zr[4]
        o = 5
    psi = zr[2] + phi
    if not abs(psi) < 0.5 * np.pi:
        return BAD_ANGLE
    y[XD] = zr[0]
    y[YD] = zr[1]
    y[X] = 0.0
    y[Y] = np.cos(psi) + p[L_B] * np.sin(phi)
    y[ANG] = zr[2]
    xj, yj, xjd, yjd = joint(0, N_LEGS, y, p)
    z[FOOT] = xj + np.sin(psi)
    z[PHASE] = STANCE
    for i in range(1, N_LEGS):
        y[ANG + i] = zr[o]
        if cfg[3 + i] != 0.0:
            o += 1
        else:
            y[RATE + i] = zr[o + 1]
            o += 2
    for i in range(N_LEGS):
        xj, yj, xjd, yjd = joint(i, N_LEGS, y, p)
        if not yj > 0.0:
            return SWING_HIP_BELOW
        if i == 0:
            continue
        if cfg[3 + i] != 0.0:
            ps = y[ANG + i] + phi
            if not abs(ps) < 0.5 * np.pi:
                return BAD_ANGLE
            z[FOOT + i] = xj + yj * np.tan(ps)
            z[PHASE + i] = STANCE
            if yj > np.cos(ps):
                # longer than its rest length: past its lift-off (the edge of the
                # pattern, where that lift-off crosses LH's touch-down), it swings
                # from there with the lift-off's rate (B5): the state, its energy
                # and the map go on continuously across the edge
                y[RATE + i] = stance_rate(i, N_LEGS, y, z, p)
                z[PHASE + i] = HELD if cfg[9 + i] != 0.0 else free_phase(i, N_LEGS, y, p, cfg[1])
        elif cfg[9 + i] != 0.0:
            z[PHASE + i] = HELD        # RH swinging: held until a leg of group 0 lands
        else:
            z[PHASE + i] = free_phase(i, N_LEGS, y, p, cfg[1])
    for i in range(N_LEGS):
        if z[PHASE + i] == STANCE:
            y[RATE + i] = stance_rate(i, N_LEGS, y, z, p)
    for i in range(N_LEGS):
        z[GROUP + i] = cfg[9 + i]
    z[N_GROUPS] = 2.0
    z[STOP_RULE] = TOUCHDOWN_RULE
    z[ARM_TOL] = cfg[1]
    z[PASSING] = 0.0               # RH's release is mid-swing: B6 with the tolerance alone
    return 0


@model_function
def touchdown_end(y, z, p, cfg, zr_out):
    """Pack the state at a hind leg's touch-down: RH's at the map's end
    (relabelled left ↔ right), or LH's in a state read from another map;
    returns (section code, stride length)."""
    stride = y[X]
    rh, lh = z[DOWN + 1] != 0.0, z[DOWN] != 0.0
    if rh == lh:
        if rh or z[PHASE + 1] == STANCE or abs(foot_height(1, N_LEGS, y, p)) > PLACEMENT:
            return NOT_AT_TOUCHDOWN, stride
        # a state of this map just before an event at RH's touch-down, RH's foot
        # within PLACEMENT of the ground (M10's re-reading): read as at the touch-down
        s = 1
    else:
        s = 1 if rh else 0
        if z[PHASE + s] != STANCE:
            return NOT_AT_TOUCHDOWN, stride
    for k in range(1, N_LEGS):
        src = k ^ s
        if (z[PHASE + src] == STANCE) != (cfg[3 + k] != 0.0):
            # a leg the pattern has standing may have lifted off just before, its
            # foot within PLACEMENT of the ground (B7's placement): read standing
            if z[PHASE + src] == STANCE or abs(foot_height(src, N_LEGS, y, p)) > PLACEMENT:
                return FOOTFALLS_CHANGED, stride
    phi = 0.0
    zr_out[0] = y[XD]
    zr_out[1] = y[YD]
    o = 3
    if np.isfinite(p[J_PITCH]):
        phi = _wrap(y[PHI])
        zr_out[3] = phi
        zr_out[4] = y[PHID]
        o = 5
    for k in range(N_LEGS):
        src = k ^ s
        if z[PHASE + src] == STANCE:
            xj, yj, xjd, yjd = joint(src, N_LEGS, y, p)
            a = np.arctan2(z[FOOT + src] - xj, yj) - y[PHI]
        else:
            a = _wrap(y[ANG + src])
        if k == 0:
            zr_out[2] = a
            continue
        zr_out[o] = a
        o += 1
        if cfg[3 + k] == 0.0:
            zr_out[o] = y[RATE + src]
            o += 1
    return 0, stride


@model_function
def section_start(zr, p, cfg, y, z):
    if cfg[0] >= TOUCHDOWN_CODE:
        return touchdown_start(zr, p, cfg, y, z)
    code = apex_start(zr, p, cfg, N_LEGS, STOP_RULE, y, z)
    if code != 0:
        return code
    z[N_GROUPS] = cfg[7]
    for i in range(N_LEGS):
        g = cfg[3 + i]
        z[GROUP + i] = g
        z[PHASE + i] = free_phase(i, N_LEGS, y, p, cfg[1]) if g == 0.0 else HELD
    return 0


@model_function
def section_end(y, z, p, cfg, zr_out):
    """Pack the state at the terminal apex (legs relabelled left ↔ right for
    a half-stride pattern: LH <-> RH, LF <-> RF), or at the terminal (or a
    re-read) hind touch-down; returns (section code, stride length)."""
    if cfg[0] >= TOUCHDOWN_CODE:
        return touchdown_end(y, z, p, cfg, zr_out)
    return apex_end(y, z, p, N_LEGS, cfg[8] != 0.0, zr_out)
