"""Poincaré section of ``quadruped_swing`` (docs/models.md S5, S7): the flight apex.

The section is the apex of a flight, ẏ crossing 0 downward with no leg in
stance, at x = 0. Its reduced coordinates are

- finite J:  zr = (ẋ, y, φ, φ̇, α_LH, α̇_LH, α_RH, α̇_RH, α_LF, α̇_LF, α_RF, α̇_RF)
- J = inf:   zr = (ẋ, y, α_LH, α̇_LH, …, α_RF, α̇_RF)          (φ ≡ 0, φ̇ ≡ 0)

``cfg`` = [pattern, arm_tolerance, passing, g_LH, g_RH, g_LF, g_RF,
n_groups, half]: the legs' groups (S7, the dynamics' ``group_<leg>``), their
number, and 1 for a half-stride pattern. A leg of group 0 is free from the
start (B6: a foot above ``arm_tolerance`` is armed); a leg of group g > 0
is held until a leg of group g − 1 lands; a leg of group −1 is held for the
whole map. The map runs to the first flight apex after every leg of a group
≥ 0 has touched down (loading touch-downs). A half-stride map (M6) then
relabels left ↔ right: the section state written for LH is the state of
RH, and so on, so that the held half of the legs becomes the free half of
the next map.
"""

from gaitatlas.hybrid.model import model_function
from gaitatlas.models._spring_trunk.section import (  # noqa: F401
    BAD_LENGTH, BELOW_GROUND, NOT_FINITE, STANCE_AT_END, apex_end, apex_start, free_phase,
    section_stop,
)

from .dynamics import GROUP, HELD, N_GROUPS, N_LEGS, PHASE, STOP_RULE

N_REDUCED = 12


@model_function
def section_start(zr, p, cfg, y, z):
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
    a half-stride pattern: LH <-> RH, LF <-> RF); returns (section code,
    stride length)."""
    return apex_end(y, z, p, N_LEGS, cfg[8] != 0.0, zr_out)
