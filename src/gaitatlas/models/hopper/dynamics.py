"""Model ``hopper``: a one-legged spring-mass hopper with a passive swing leg.

The compiled functions the engine needs (docs/new-model.md P1–P7): a
point-mass trunk and one massless spring leg with a hip torsional spring, in
the limit of a vanishing foot mass with the swing frequency held fixed (as
the biped's legs, docs/models.md B1–B6), so the model is conservative.

Continuous state y (units: l0, sqrt(g l0), rad, rad per sqrt(l0/g)):
    x, y, ẋ, ẏ, α, α̇       (named x, y, xd, yd, alpha_leg, alphad_leg)
Discrete state z:
    phase_leg      0 swing (unarmed), 1 swing (armed), 2 stance
    foot_leg       foot x-position in stance
    stop_at_td     1: the first touch-down that starts a stance ends the run
                   (set by the Poincaré section, P8)
    touched        1 if the current event group holds such a touch-down

The leg is called ``leg``: the generic layers find a leg's quantities by the
names ``phase_<leg>``, ``foot_<leg>``, ``touchdown_<leg>``, ``liftoff_<leg>``,
``alpha_<leg>`` and ``alphad_<leg>``.
"""

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, Parameter, model_function

N_STATE = 6
N_DISC = 4
N_EVENTS = 5

# indices of the continuous state, the discrete state and the parameters
X, Y, XD, YD, ALPHA, ALPHAD = range(6)
PHASE, FOOT, STOP_AT_TD, TOUCHED = range(4)
K_LEG, OMEGA = 0, 1
# leg phases (the generic layers read 2 as "in stance")
UNARMED, ARMED, STANCE = 0, 1, 2
# events
TOUCHDOWN, LIFTOFF, ARM, COMPRESSED, FALL = range(5)
# model failure codes (> 0 end a run)
FULL_COMPRESSION, FELL = 1, 2
L_MIN = 1e-6  # leg length (l0) at which the leg counts as fully compressed

#: entries of z that are real functions of the continuous state at events
#: (the foot position): sensitivity coordinates w = (y, zc) of the exact Jacobians
CONTINUOUS_DISC = (FOOT,)

SPEC = ModelSpec(
    name="hopper",
    version="1",
    module=__name__,
    state_names=("x", "y", "xd", "yd", "alpha_leg", "alphad_leg"),
    discrete_names=("phase_leg", "foot_leg", "stop_at_td", "touched"),
    event_names=("touchdown_leg", "liftoff_leg", "arm_leg", "compressed_leg", "fall"),
    parameters=(
        Parameter("k_leg", 20.0, 0.0, float("inf"), unit="M g / l0",
                  doc="leg spring stiffness"),
        Parameter("omega_swing", float(np.sqrt(5.0)), 0.0, float("inf"),
                  unit="sqrt(g / l0)", doc="natural frequency of the swinging leg",
                  low_inclusive=True),
    ),
    failure_reasons={FULL_COMPRESSION: "leg fully compressed", FELL: "fell (COM hit the ground)"},
    doc=__doc__,
)


@model_function
def stance_geometry(y, z):
    """Foot offset s − x and leg length l of the stance leg (P1)."""
    dx = z[FOOT] - y[X]
    return dx, np.sqrt(dx * dx + y[Y] * y[Y])


@model_function
def stance_rate(y, z):
    """α̇ of the stance leg from the foot kinematics (P3): α = atan2(s − x, y)."""
    dx, l = stance_geometry(y, z)
    return (-y[XD] * y[Y] - dx * y[YD]) / (l * l)


@model_function
def rhs(t, y, z, p, dydt):
    dydt[X] = y[XD]
    dydt[Y] = y[YD]
    if z[PHASE] == STANCE:                                   # P1
        dx, l = stance_geometry(y, z)
        f = p[K_LEG] * (1.0 / l - 1.0)                       # F / l
        xdd = -f * dx
        ydd = f * y[Y] - 1.0
        # the leg angle follows the foot: integrate its kinematic rate so
        # that a trajectory shows it (lift-off resets both exactly, P4)
        inv = 1.0 / (l * l)
        rate = (-y[XD] * y[Y] - dx * y[YD]) * inv
        drate = -xdd * y[Y] - dx * ydd
        dl2 = 2.0 * (y[Y] * y[YD] - dx * y[XD])
        dydt[ALPHA] = rate
        dydt[ALPHAD] = (drate - rate * dl2) * inv
    else:                                                    # P2
        xdd = 0.0
        ydd = -1.0
        dydt[ALPHA] = y[ALPHAD]
        dydt[ALPHAD] = -p[OMEGA] * p[OMEGA] * y[ALPHA]
    dydt[XD] = xdd
    dydt[YD] = ydd


@model_function
def events(t, y, z, p, g):
    if z[PHASE] == STANCE:
        dx, l = stance_geometry(y, z)
        g[TOUCHDOWN] = 0.0
        g[ARM] = 0.0
        g[LIFTOFF] = l - 1.0                                 # P4
        g[COMPRESSED] = l - L_MIN                            # P6
    else:
        h = y[Y] - np.cos(y[ALPHA])                          # foot height
        g[TOUCHDOWN] = h                                     # P3
        g[ARM] = h                                           # P5
        g[LIFTOFF] = 0.0
        g[COMPRESSED] = 0.0
    g[FALL] = y[Y]                                           # P6


@model_function
def directions(z, p, d):
    ph = z[PHASE]
    d[TOUCHDOWN] = -1 if ph == ARMED else 0
    d[LIFTOFF] = 1 if ph == STANCE else 0
    d[ARM] = 1 if ph == UNARMED else 0
    d[COMPRESSED] = -1 if ph == STANCE else 0
    d[FALL] = -1


@model_function
def handle(k, t, y, z, p):
    if k == TOUCHDOWN:                                       # P3
        dx = np.sin(y[ALPHA])
        if y[Y] * y[YD] - dx * y[XD] > 0.0:
            # the leg would lengthen from the first instant: a graze that
            # loads nothing; the foot passes and is armed again above ground
            z[PHASE] = UNARMED
            return 0
        z[FOOT] = y[X] + dx
        z[PHASE] = STANCE
        y[ALPHAD] = stance_rate(y, z)
        z[TOUCHED] = 1.0
    elif k == LIFTOFF:                                       # P4
        dx, l = stance_geometry(y, z)
        y[ALPHA] = np.arctan2(dx, y[Y])
        y[ALPHAD] = stance_rate(y, z)
        z[PHASE] = ARMED
    elif k == ARM:                                           # P5
        z[PHASE] = ARMED
    elif k == COMPRESSED:                                    # P6
        return FULL_COMPRESSION
    elif k == FALL:
        return FELL
    return 0


@model_function
def group_done(t, y, z, p):
    touched = z[TOUCHED] != 0.0
    z[TOUCHED] = 0.0
    if touched and z[STOP_AT_TD] != 0.0:
        return -1                                            # P8: the next section
    return 0


@model_function(fastmath=False)
def energy(y, z, p):
    """Total energy (M g l0): kinetic + gravitational + leg spring (P7)."""
    e = 0.5 * (y[XD] * y[XD] + y[YD] * y[YD]) + y[Y]
    if z[PHASE] == STANCE:
        dx, l = stance_geometry(y, z)
        e += 0.5 * p[K_LEG] * (1.0 - l) ** 2
    return e


@model_function(fastmath=False)
def vertical_grf(y, z, p, out):
    """Vertical ground reaction force of the leg (M g): F cos α (P7)."""
    out[0] = 0.0
    if z[PHASE] == STANCE:
        dx, l = stance_geometry(y, z)
        out[0] = p[K_LEG] * (1.0 - l) * y[Y] / l
