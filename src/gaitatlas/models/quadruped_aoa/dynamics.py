"""Model ``quadruped_aoa``: quadruped with fixed angles of attack and swing timers
(docs/models.md §4, Q1–Q3).

A rigid trunk (mass 1, pitch inertia ``j``, hip-to-shoulder length ``l_a``)
on four massless spring legs LH, RH, LF, RF (left/right hind/fore). Left and
right legs of a pair sit at the same joint; only their timing differs. A leg in
the air is held at its own fixed angle of attack α_i (from the vertical,
positive with the foot in front of its joint) until it touches down.

Geometry (Q1): ``d_COM`` ∈ (0, 1) is measured from the hip, so the COM→hip
distance is l_H = l_a·d_COM and COM→shoulder l_F = l_a·(1 − d_COM); joint i is
at (x + d_i cos φ, y + d_i sin φ) with the signed lever d_i = −l_H (hind),
+l_F (fore).

Continuous state y (units l0, sqrt(g l0), rad, sqrt(l0/g)):
    x, y, ẋ, ẏ, φ, φ̇, τ_LH, τ_RH, τ_LF, τ_RF
The swing timers τ_i are continuous states (dτ_i/dt = 1 in swing, phase 3,
0 otherwise), so they are located by the integrator and carry over from stride
to stride (Q4).

Discrete state z:
    phase_LH … phase_RF   1 ready for touch-down, 2 stance, 3 swing (Q3)
    pos_LH … pos_RF       foot x-positions (meaningful for stance legs)

Events (Q3): ``touchdown_i`` (joint height − cos α_i crosses 0 downward, phase
1 → 2, foot at joint x + sin α_i), ``liftoff_i`` (l_i crosses 1 upward, phase
2 → 3, τ_i = 0), ``swingover_i`` (τ_i reaches ``t_swing``, phase 3 → 1),
``compressed_i`` (l_i reaches ~0: failure) and ``fall_hip``/``fall_shoulder``
(a joint reaches the ground: failure).

This file also holds the leg geometry shared with ``quadruped_headed``, whose
state and parameter vectors start with this model's.
"""

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, Parameter, model_function

N_STATE = 10
N_DISC = 8
N_EVENTS = 18

X, Y, XD, YD, PHI, PHID, TIMER = 0, 1, 2, 3, 4, 5, 6
PHASE, POS = 0, 4
LH, RH, LF, RF = 0, 1, 2, 3
READY, STANCE, SWING = 1, 2, 3

TOUCHDOWN, LIFTOFF, SWINGOVER, COMPRESSED = 0, 4, 8, 12
FALL_HIP, FALL_SHOULDER = 16, 17

FULL_COMPRESSION = 1
FELL = 2
L_MIN = 1e-6  # leg length (l0) at which a leg counts as fully compressed

L_A, J, K_F, K_H, ALPHA, D_COM, T_SWING = 0, 1, 2, 3, 4, 8, 9  # ALPHA + leg

LEG_NAMES = ("LH", "RH", "LF", "RF")


def _leg_names(prefix):
    return tuple(f"{prefix}_{leg}" for leg in LEG_NAMES)


def quadruped_parameters(defaults=None):
    """The parameters of §4 (API names), shared with ``quadruped_headed``."""
    d = {"l_a": 1.0, "j": 0.6, "k_F": 21.0, "k_H": 20.0, "alpha": 0.2, "d_COM": 0.5,
         "t_swing": 0.51}
    d.update(defaults or {})
    half_pi = float(np.pi / 2)
    alphas = tuple(
        Parameter(f"alpha_{leg}", d["alpha"], -half_pi, half_pi, unit="rad",
                  doc=f"angle of attack of leg {leg} (from the vertical, foot in front > 0)")
        for leg in LEG_NAMES)
    return (
        Parameter("l_a", d["l_a"], 0.0, 10.0, unit="l0", doc="hip-to-shoulder length",
                  high_inclusive=True),
        Parameter("j", d["j"], 0.0, float("inf"), unit="M l0^2",
                  doc="pitch inertia of the trunk about its COM"),
        Parameter("k_F", d["k_F"], 0.0, float("inf"), unit="M g / l0",
                  doc="stiffness of each fore leg"),
        Parameter("k_H", d["k_H"], 0.0, float("inf"), unit="M g / l0",
                  doc="stiffness of each hind leg"),
    ) + alphas + (
        Parameter("d_COM", d["d_COM"], 0.0, 1.0, unit="l_a",
                  doc="COM position measured from the hip, as a fraction of l_a (Q1)"),
        Parameter("t_swing", d["t_swing"], 0.0, float("inf"), unit="sqrt(l0/g)",
                  doc="swing time: a leg may touch down this long after its lift-off"),
    )


def quadruped_event_names():
    return (_leg_names("touchdown") + _leg_names("liftoff") + _leg_names("swingover")
            + _leg_names("compressed") + ("fall_hip", "fall_shoulder"))


#: entries of z that are real functions of the continuous state at events
#: (the foot positions): sensitivity coordinates w = (y, zc) of the exact Jacobians
CONTINUOUS_DISC = tuple(POS + i for i in range(4))

SPEC = ModelSpec(
    name="quadruped_aoa",
    version="1",
    module=__name__,
    state_names=("x", "y", "xd", "yd", "phi", "phid") + _leg_names("timer"),
    discrete_names=_leg_names("phase") + _leg_names("pos"),
    event_names=quadruped_event_names(),
    parameters=quadruped_parameters(),
    failure_reasons={FULL_COMPRESSION: "leg fully compressed",
                     FELL: "fell (a hip or shoulder hit the ground)"},
    doc=__doc__,
)


# --- geometry (shared with quadruped_headed) --------------------------------

@model_function
def lever(i, p):
    """Signed distance of leg i's joint from the COM along the trunk (Q1)."""
    if i < 2:
        return -p[L_A] * p[D_COM]
    return p[L_A] * (1.0 - p[D_COM])


@model_function
def stiffness(i, p):
    return p[K_H] if i < 2 else p[K_F]


@model_function
def joint(i, y, p):
    """Position (x_j, y_j) of leg i's hip or shoulder."""
    d = lever(i, p)
    return y[X] + d * np.cos(y[PHI]), y[Y] + d * np.sin(y[PHI])


@model_function
def stance_geometry(i, y, z, p):
    """Foot offset pos − x_j, joint height y_j and leg length l of leg i."""
    xj, yj = joint(i, y, p)
    dx = z[POS + i] - xj
    return dx, yj, np.sqrt(dx * dx + yj * yj)


@model_function
def leg_loads(y, z, p):
    """(F_x, F_y, τ): total leg force on the trunk and its pitch torque (Q2)."""
    c = np.cos(y[PHI])
    s = np.sin(y[PHI])
    fx = 0.0
    fy = 0.0
    tq = 0.0
    for i in range(4):
        if z[PHASE + i] == STANCE:
            d = lever(i, p)
            dx = z[POS + i] - (y[X] + d * c)
            yj = y[Y] + d * s
            l = np.sqrt(dx * dx + yj * yj)
            fl = stiffness(i, p) * (1.0 / l - 1.0)   # F / l
            fx -= fl * dx                            # -F sin γ
            fy += fl * yj                            # F cos γ
            tq += fl * d * (c * yj + s * dx)         # F d cos(φ − γ)
    return fx, fy, tq


@model_function
def timer_rates(z, dydt):
    for i in range(4):
        dydt[TIMER + i] = 1.0 if z[PHASE + i] == SWING else 0.0


@model_function
def leg_events(y, z, p, g):
    for i in range(4):
        ph = z[PHASE + i]
        if ph == STANCE:
            dx, yj, l = stance_geometry(i, y, z, p)
            g[LIFTOFF + i] = l - 1.0
            g[COMPRESSED + i] = l - L_MIN
            g[TOUCHDOWN + i] = 0.0
        else:
            xj, yj = joint(i, y, p)
            g[TOUCHDOWN + i] = yj - np.cos(p[ALPHA + i])
            g[LIFTOFF + i] = 0.0
            g[COMPRESSED + i] = 0.0
        g[SWINGOVER + i] = y[TIMER + i] - p[T_SWING]
    xh, yh = joint(LH, y, p)
    xf, yf = joint(LF, y, p)
    g[FALL_HIP] = yh
    g[FALL_SHOULDER] = yf


@model_function
def leg_directions(z, p, d):
    for i in range(4):
        ph = z[PHASE + i]
        d[TOUCHDOWN + i] = -1 if ph == READY else 0
        d[LIFTOFF + i] = 1 if ph == STANCE else 0
        d[COMPRESSED + i] = -1 if ph == STANCE else 0
        d[SWINGOVER + i] = 1 if ph == SWING else 0
    d[FALL_HIP] = -1
    d[FALL_SHOULDER] = -1


@model_function
def leg_handle(k, t, y, z, p):
    if k < LIFTOFF:                                   # touch-down, phase 1 -> 2
        i = k - TOUCHDOWN
        xj, yj = joint(i, y, p)
        z[POS + i] = xj + np.sin(p[ALPHA + i])
        z[PHASE + i] = STANCE
    elif k < SWINGOVER:                               # lift-off, phase 2 -> 3
        i = k - LIFTOFF
        z[PHASE + i] = SWING
        y[TIMER + i] = 0.0
    elif k < COMPRESSED:                              # swing over, phase 3 -> 1
        z[PHASE + k - SWINGOVER] = READY
    elif k < FALL_HIP:
        return FULL_COMPRESSION
    else:
        return FELL
    return 0


@model_function(fastmath=False)
def spring_energy(y, z, p):
    e = 0.0
    for i in range(4):
        if z[PHASE + i] == STANCE:
            dx, yj, l = stance_geometry(i, y, z, p)
            e += 0.5 * stiffness(i, p) * (1.0 - l) ** 2
    return e


@model_function(fastmath=False)
def leg_vertical_grf(y, z, p, out):
    """Vertical ground reaction force of each leg (M g): F_i cos γ_i."""
    for i in range(4):
        out[i] = 0.0
        if z[PHASE + i] == STANCE:
            dx, yj, l = stance_geometry(i, y, z, p)
            out[i] = stiffness(i, p) * (1.0 / l - 1.0) * yj


# --- the model interface ------------------------------------------------------

@model_function
def rhs(t, y, z, p, dydt):
    fx, fy, tq = leg_loads(y, z, p)
    dydt[X] = y[XD]
    dydt[Y] = y[YD]
    dydt[XD] = fx                      # Q2
    dydt[YD] = fy - 1.0
    dydt[PHI] = y[PHID]
    dydt[PHID] = tq / p[J]
    timer_rates(z, dydt)


@model_function
def events(t, y, z, p, g):
    leg_events(y, z, p, g)


@model_function
def directions(z, p, d):
    leg_directions(z, p, d)


@model_function
def handle(k, t, y, z, p):
    return leg_handle(k, t, y, z, p)


@model_function
def group_done(t, y, z, p):
    return 0


@model_function(fastmath=False)
def energy(y, z, p):
    """Total energy (M g l0): kinetic + gravitational + leg springs (docs/models.md §1)."""
    return (0.5 * (y[XD] * y[XD] + y[YD] * y[YD]) + 0.5 * p[J] * y[PHID] * y[PHID]
            + y[Y] + spring_energy(y, z, p))


@model_function(fastmath=False)
def vertical_grf(y, z, p, out):
    leg_vertical_grf(y, z, p, out)
