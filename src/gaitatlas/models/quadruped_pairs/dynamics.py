"""Model ``quadruped_pairs``: a pitching trunk with two passive swing-leg pairs
(docs/models.md §6, S1–S4).

A rigid trunk of mass 1 and pitch inertia J carries the hip (H) at −l_b and
the shoulder (F) at +l_b along its axis. Each joint carries one model leg (a
leg pair moving in unison): a massless linear spring of stiffness ``k_leg``
with a torsional spring in the limit of a vanishing foot mass with
ω_swing fixed, as the biped's legs (B1–B6), so the model is conservative. J
may be infinite (``J=inf``): then 1/J = 0, φ̈ = 0 exactly and the section
drops φ, φ̇ (the trunk does not pitch).

Continuous state y (units: l0, sqrt(g l0), rad, rad per sqrt(l0/g)):
    x, y, φ, α_H, α_F, ẋ, ẏ, φ̇, α̇_H, α̇_F
α_i is measured from the trunk's downward normal (S1); ψ_i = α_i + φ is the
absolute angle. In stance a leg's angle and rate follow the foot kinematics;
they are integrated with their kinematic rates so a trajectory shows them,
and lift-off snaps them to the kinematic values exactly.

Discrete state z:
    phase_H, phase_F   0 swing (unarmed), 1 swing (armed), 2 stance,
                       3 swing, held (may neither touch down nor be armed
                       until the other pair touches down, which releases it)
    foot_H, foot_F     foot x-positions of stance legs
    lock_H, lock_F     1: the leg is held (phase 3) after its next lift-off
    down_H, down_F     1 once the leg has touched down (loading) in this map
    stop_rule          1: a flight apex after both pairs have touched down
                       ends the run (set by the section, S5)
    stop               set by the apex handler; read by group_done
    arm_tol            a released foot within this height (l0) is unarmed
    passing            1: a released foot moving down is unarmed (§2
                       Decision 2, the passing rule)

Events: touchdown_H/F (foot height crossing 0 downward, armed legs), liftoff_H/F
(l crossing 1 upward), arm_H/F (foot height crossing 0 upward, unarmed legs),
compressed_H/F (l < 1e-6: "leg fully compressed"), ground_H/F (a joint
crossing y = 0 downward: "fell"), apex (ẏ crossing 0 downward).

Releasing a held leg (the other pair's loading touch-down) applies B6 at that
instant: the leg is armed if its foot is above ``arm_tol`` and (with the
passing rule) not moving down; otherwise unarmed, and armed when its foot
next rises through the ground.
"""

from gaitatlas.hybrid.model import ModelSpec, model_function
from gaitatlas.models._spring_trunk import dynamics as trunk
from gaitatlas.models._spring_trunk.dynamics import (  # noqa: F401
    ANG, ARMED, FELL, FULL_COMPRESSION, HELD, J_PITCH, K_LEG, L_B, L_MIN, OMEGA, PHASE, PHI,
    STANCE, SWUNG_OVER, UNARMED, X, Y, ZETA, event_slots, velocity_slots,
)

N_LEGS = 2
N_STATE = 10
N_DISC = 12
N_EVENTS = 13

AH, AF = ANG, ANG + 1
XD, YD, PHID, RATE = velocity_slots(N_LEGS)
AHD, AFD = RATE, RATE + 1
FOOT, LOCK, DOWN = 2, 4, 6
#: the discrete entries that are real functions of the state at events (the stance
#: feet's x-positions, set at touch-down): sensitivity coordinates of the exact
#: derivatives (docs/models.md M9, ``jacobians.py``)
CONTINUOUS_DISC = tuple(FOOT + i for i in range(N_LEGS))
STOP_RULE, STOP, ARM_TOL, PASSING = range(8, 12)   # the section's flags, in the shared order

TOUCHDOWN_H, LIFTOFF_H, ARM_H, COMPRESSED_H, GROUND_H, GROUND_F, APEX, OVERSWING_H = \
    event_slots(N_LEGS)
TOUCHDOWN_F, LIFTOFF_F, ARM_F = TOUCHDOWN_H + 1, LIFTOFF_H + 1, ARM_H + 1
COMPRESSED_F, OVERSWING_F = COMPRESSED_H + 1, OVERSWING_H + 1

SPEC = ModelSpec(
    name="quadruped_pairs",
    version="1",
    module=__name__,
    state_names=("x", "y", "phi", "alpha_H", "alpha_F", "xd", "yd", "phid", "alphad_H", "alphad_F"),
    discrete_names=("phase_H", "phase_F", "foot_H", "foot_F", "lock_H", "lock_F", "down_H", "down_F",
                    "stop_rule", "stop", "arm_tol", "passing"),
    event_names=("touchdown_H", "touchdown_F", "liftoff_H", "liftoff_F", "arm_H", "arm_F",
                 "compressed_H", "compressed_F", "ground_H", "ground_F", "apex",
                 "overswing_H", "overswing_F"),
    parameters=trunk.parameters(20.0, "stiffness of one model leg (a leg pair)"),
    failure_reasons=trunk.FAILURE_REASONS,
    doc=__doc__,
)
LEG_NAMES = ("H", "F")


@model_function
def rhs(t, y, z, p, dydt):
    trunk.rhs(N_LEGS, y, z, p, dydt)                             # S2, S3


@model_function
def events(t, y, z, p, g):
    trunk.events(N_LEGS, y, z, p, g)                             # S4


@model_function
def directions(z, p, d):
    trunk.directions(N_LEGS, z, z[STOP_RULE] != 0.0, d)


@model_function
def handle(k, t, y, z, p):
    if k < LIFTOFF_H:                                            # S4 (B4)
        i = k - TOUCHDOWN_H
        j = 1 - i
        if trunk.touch_down(i, N_LEGS, y, z, p, DOWN) and z[PHASE + j] == HELD:
            # the other pair is released (B6 from now on)
            z[PHASE + j] = trunk.arming(j, N_LEGS, y, p, z[ARM_TOL], z[PASSING] != 0.0)
    elif k < ARM_H:                                              # S4 (B5)
        i = k - LIFTOFF_H
        trunk.lift_off(i, N_LEGS, y, z, p)
        if z[LOCK + i] != 0.0:
            z[PHASE + i] = HELD
            z[LOCK + i] = 0.0
        else:
            z[PHASE + i] = ARMED
    elif k == APEX:                                              # S5
        if (z[STOP_RULE] != 0.0 and z[PHASE] != STANCE and z[PHASE + 1] != STANCE
                and z[DOWN] != 0.0 and z[DOWN + 1] != 0.0):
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
    gravitational + leg springs (docs/models.md S4)."""
    return trunk.energy(N_LEGS, y, z, p)


@model_function
def vertical_grf(y, z, p, out):
    """Vertical ground reaction force of each pair (M g): F_i cos ψ_i."""
    trunk.vertical_grf(N_LEGS, y, z, p, out)
