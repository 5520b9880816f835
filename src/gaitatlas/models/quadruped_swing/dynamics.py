"""Model ``quadruped_swing``: a pitching trunk with four passive swing legs
LH, RH, LF, RF (docs/models.md §6, S1–S4, S7).

The trunk (mass 1, pitch inertia J) carries the hip at −l_b and the shoulder
at +l_b along its axis; LH and RH hang from the hip, LF and RF from the
shoulder (the model is planar: left and right legs of a pair share their
joint and differ only in timing). Every leg is a massless linear spring of
stiffness ``k_leg`` (one leg: 10 by default, so that two legs moving in
unison are one leg of ``quadruped_pairs``, k_leg 20) with a torsional spring
in the m → 0 limit of the biped's legs (B1–B6). J may be infinite
(``J=inf``): then 1/J = 0, φ̈ = 0 exactly and the section drops φ, φ̇.

Continuous state y (units: l0, sqrt(g l0), rad, rad per sqrt(l0/g)):
    x, y, φ, α_LH, α_RH, α_LF, α_RF, ẋ, ẏ, φ̇, α̇_LH, α̇_RH, α̇_LF, α̇_RF
α_i is measured from the trunk's downward normal (S1), ψ_i = α_i + φ. In
stance a leg's angle and rate follow the foot kinematics (integrated with
their kinematic rates; lift-off snaps them to the kinematic values).

Discrete state z:
    phase_<leg>   0 swing (unarmed), 1 swing (armed), 2 stance, 3 swing,
                  held (may neither land nor be armed until released)
    foot_<leg>    foot x-position of a stance leg
    down_<leg>    1 once the leg has touched down (loading) in this map
    group_<leg>   the leg's place in the pattern's footfall order (S7):
                  0, 1, ... (a leg of group g > 0 is held from the start
                  until a leg of group g − 1 lands; a leg of a group before
                  the last is held after its lift-off until a leg of the
                  next group lands), or −1: held for the whole map (the
                  other half of a half-stride pattern)
    n_groups      the number of groups ≥ 0
    stop_rule     1: a flight apex after every leg of a group ≥ 0 has
                  touched down ends the run (set by the section, S5);
                  2: RH's first loading touch-down ends it, a graze (§2
                  Decision 3) does not (LH's touch-down section, S7
                  Decision 16), and a leg of a group other than 0 is held
                  after its lift-off (released as above: group 1 when a
                  leg of group 0 lands, group −1 never); 0: nothing does
                  (free runs)
    stop          set by the apex handler; read by group_done
    arm_tol       a released foot within this height (l0) is unarmed
    passing       1: a released foot moving down is unarmed (§2 Decision 2)

Events: touchdown_<leg> (foot height crossing 0 downward, armed legs),
liftoff_<leg> (l crossing 1 upward), arm_<leg> (foot height crossing 0
upward, unarmed legs), compressed_<leg> (l < 1e-6: "leg fully compressed"),
ground_H/F (the hip or shoulder crossing y = 0 downward: "fell"), apex (ẏ
crossing 0 downward), overswing_<leg> (a swing leg's |α| reaching π: "a
swing leg swung over its joint", S4 as B11).

With one group ({all legs}) and unison pairs this is exactly
``quadruped_pairs``'s ``pronking``; with the groups (hind, fore) its
``bounding`` (the pairs model's holds are this rule for two groups).
"""

from gaitatlas.hybrid.model import ModelSpec, model_function
from gaitatlas.models._spring_trunk import dynamics as trunk
from gaitatlas.models._spring_trunk.dynamics import (  # noqa: F401
    ANG, ARMED, FELL, FULL_COMPRESSION, HELD, J_PITCH, K_LEG, L_B, L_MIN, OMEGA, PHASE, PHI,
    STANCE, SWUNG_OVER, UNARMED, X, Y, ZETA, event_slots, velocity_slots,
)

N_LEGS = 4
N_STATE = 14
N_DISC = 21
N_EVENTS = 23

XD, YD, PHID, RATE = velocity_slots(N_LEGS)   # leg i's rate is y[RATE + i]
FOOT, DOWN, GROUP = 4, 8, 12
#: the discrete entries that are real functions of the state at events (the stance
#: feet's x-positions, set at touch-down): sensitivity coordinates of the exact
#: derivatives (docs/models.md M9, ``jacobians.py``)
CONTINUOUS_DISC = tuple(FOOT + i for i in range(N_LEGS))
N_GROUPS = 16
STOP_RULE, STOP, ARM_TOL, PASSING = range(17, 21)  # the section's flags, in the shared order
HOLD_ALL = -1
#: the section's stop rules (``stop_rule``): the first flight apex after every leg of a
#: group >= 0 has landed (S5), or RH's first loading touch-down (S7 Decision 16)
APEX_RULE, TOUCHDOWN_RULE = 1.0, 2.0

TOUCHDOWN, LIFTOFF, ARM, COMPRESSED, GROUND_H, GROUND_F, APEX, OVERSWING = event_slots(N_LEGS)

LEG_NAMES = ("LH", "RH", "LF", "RF")


def _per_leg(prefix):
    return tuple(f"{prefix}_{leg}" for leg in LEG_NAMES)


SPEC = ModelSpec(
    name="quadruped_swing",
    version="1",
    module=__name__,
    state_names=("x", "y", "phi") + _per_leg("alpha") + ("xd", "yd", "phid") + _per_leg("alphad"),
    discrete_names=_per_leg("phase") + _per_leg("foot") + _per_leg("down") + _per_leg("group")
    + ("n_groups", "stop_rule", "stop", "arm_tol", "passing"),
    event_names=_per_leg("touchdown") + _per_leg("liftoff") + _per_leg("arm") + _per_leg("compressed")
    + ("ground_H", "ground_F", "apex") + _per_leg("overswing"),
    parameters=trunk.parameters(
        10.0, "stiffness of one leg (two legs in unison: a quadruped_pairs pair of 2 k_leg)"),
    failure_reasons=trunk.FAILURE_REASONS,
    doc=__doc__,
)


@model_function
def rhs(t, y, z, p, dydt):
    trunk.rhs(N_LEGS, y, z, p, dydt)                             # S2, S3


@model_function
def events(t, y, z, p, g):
    trunk.events(N_LEGS, y, z, p, g)                             # S4


@model_function
def directions(z, p, d):
    trunk.directions(N_LEGS, z, z[STOP_RULE] == APEX_RULE, d)


@model_function
def handle(k, t, y, z, p):
    if k < LIFTOFF:                                              # touch-down, S4 (B4)
        i = k - TOUCHDOWN
        g = z[GROUP + i]
        loaded = trunk.touch_down(i, N_LEGS, y, z, p, DOWN)
        if loaded and i == 1 and z[STOP_RULE] == TOUCHDOWN_RULE:
            z[STOP] = 1.0                                        # S7 D16: RH's loading touch-down
        if loaded and g >= 0.0:
            # S7: release the held legs of the next group (not yet down) and
            # of the group before (held after their lift-off), B6 from now on
            for j in range(N_LEGS):
                gj = z[GROUP + j]
                if z[PHASE + j] == HELD and gj >= 0.0 and (gj == g + 1.0 or gj == g - 1.0):
                    z[PHASE + j] = trunk.arming(j, N_LEGS, y, p, z[ARM_TOL], z[PASSING] != 0.0)
    elif k < ARM:                                                # lift-off, S4 (B5)
        i = k - LIFTOFF
        trunk.lift_off(i, N_LEGS, y, z, p)
        g = z[GROUP + i]
        if (z[STOP_RULE] == APEX_RULE and (g < 0.0 or g < z[N_GROUPS] - 1.0)) \
                or (z[STOP_RULE] == TOUCHDOWN_RULE and g != 0.0):
            z[PHASE + i] = HELD
        else:
            z[PHASE + i] = ARMED
    elif k == APEX:                                              # S5
        if z[STOP_RULE] == APEX_RULE and not trunk.any_stance(N_LEGS, z):
            done = True
            for i in range(N_LEGS):
                if z[GROUP + i] >= 0.0 and z[DOWN + i] == 0.0:
                    done = False
            if done:
                z[STOP] = 1.0
    else:                                                        # B6, failures
        return trunk.plain_event(k, N_LEGS, z)
    return 0


@model_function
def group_done(t, y, z, p):
    return trunk.stop_requested(z, STOP)


@model_function
def energy(y, z, p):
    """Total energy (M g l0): kinetic (with ½ J φ̇², none for J = inf) +
    gravitational + leg springs (S4)."""
    return trunk.energy(N_LEGS, y, z, p)


@model_function
def vertical_grf(y, z, p, out):
    """Vertical ground reaction force of each leg (M g): F_i cos ψ_i."""
    trunk.vertical_grf(N_LEGS, y, z, p, out)
