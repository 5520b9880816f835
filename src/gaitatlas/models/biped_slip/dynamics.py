"""Model ``biped_slip``: the bipedal spring-mass model with fixed angles of
attack (docs/models.md §3) — the baseline for the swing-leg ``biped``.

A point mass on two massless linear spring legs (stiffness ``k_leg``). A leg in
the air has no dynamics: it is held at its angle of attack (from the vertical,
foot in front) until it touches down: α_r = ``alpha0``, α_l = ``alpha0`` +
``dalpha_l`` (0 by default: both legs alike).

Continuous state y: x, y, ẋ, ẏ (units l0, sqrt(g l0)).

Discrete state z:
    phase_l, phase_r   0 swing, locked; 1 swing, ready; 2 stance
    foot_l, foot_r     foot x-positions of stance legs

Events:
- ``touchdown_i``: y − cos α_i crosses 0 downward for a ready leg; the foot is
  placed at x + sin α_i.
- ``liftoff_i``: l_i crosses 1 upward. The legs alternate: a leg that lifts off
  while the other is in stance (walking) is ready at once; a leg that lifts
  off into a flight is locked, and the other leg is made ready (running: the
  next touch-down is the other leg's). So in the symmetric gaits, where both
  legs share α0 and the touch-down height cos α0, the leg that just left the
  ground can never land again before the other one.
- ``apex``: ẏ crosses 0 downward in a flight (the running section).
- ``vertical_i``: x − foot_i crosses 0 upward for a stance leg: leg i is
  vertical (the walking section, mid-stance).
- ``compressed_i``, ``fall``: full leg compression, y reaching 0 (failures).
"""

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, Parameter, model_function

N_STATE = 4
N_DISC = 4
N_EVENTS = 9

X, Y, XD, YD = range(4)
PHASE, FOOT = 0, 2
LOCKED, READY, STANCE = 0, 1, 2
TOUCHDOWN_L, TOUCHDOWN_R, LIFTOFF_L, LIFTOFF_R = 0, 1, 2, 3
APEX, VERTICAL_L, VERTICAL_R, COMPRESSED, FALL = 4, 5, 6, 7, 8

FULL_COMPRESSION = 1
FELL = 2
L_MIN = 1e-6

K_LEG, ALPHA0, DALPHA_L = 0, 1, 2
LEG_NAMES = ("l", "r")

#: entries of z that are real functions of the continuous state at events
#: (the foot positions): sensitivity coordinates w = (y, zc) of the exact Jacobians
CONTINUOUS_DISC = (FOOT, FOOT + 1)

SPEC = ModelSpec(
    name="biped_slip",
    version="1",
    module=__name__,
    state_names=("x", "y", "xd", "yd"),
    discrete_names=("phase_l", "phase_r", "foot_l", "foot_r"),
    event_names=("touchdown_l", "touchdown_r", "liftoff_l", "liftoff_r", "apex",
                 "vertical_l", "vertical_r", "compressed", "fall"),
    parameters=(
        Parameter("k_leg", 20.0, 0.0, float("inf"), unit="M g / l0",
                  doc="leg spring stiffness"),
        Parameter("alpha0", 0.35, 0.0, float(np.pi / 2), unit="rad",
                  doc="angle of attack (from the vertical, foot in front)"),
        Parameter("dalpha_l", 0.0, -float(np.pi / 2), float(np.pi / 2), unit="rad",
                  doc="left leg's angle of attack minus alpha0 (0: symmetric legs)"),
    ),
    failure_reasons={FULL_COMPRESSION: "leg fully compressed", FELL: "fell (COM hit the ground)"},
    doc=__doc__,
)


@model_function
def angle_of_attack(i, p):
    return p[ALPHA0] + (p[DALPHA_L] if i == 0 else 0.0)


@model_function
def leg_length(i, y, z):
    dx = z[FOOT + i] - y[X]
    return np.sqrt(dx * dx + y[Y] * y[Y])


@model_function
def rhs(t, y, z, p, dydt):
    fx = 0.0
    fy = 0.0
    for i in range(2):
        if z[PHASE + i] == STANCE:
            dx = z[FOOT + i] - y[X]
            l = np.sqrt(dx * dx + y[Y] * y[Y])
            f = p[K_LEG] * (1.0 / l - 1.0)   # F / l
            fx -= f * dx
            fy += f * y[Y]
    dydt[X] = y[XD]
    dydt[Y] = y[YD]
    dydt[XD] = fx
    dydt[YD] = fy - 1.0


@model_function
def events(t, y, z, p, g):
    lmin = 2.0
    for i in range(2):
        if z[PHASE + i] == STANCE:
            l = leg_length(i, y, z)
            g[LIFTOFF_L + i] = l - 1.0
            g[TOUCHDOWN_L + i] = 0.0
            g[VERTICAL_L + i] = y[X] - z[FOOT + i]
            lmin = min(lmin, l)
        else:
            g[TOUCHDOWN_L + i] = y[Y] - np.cos(angle_of_attack(i, p))
            g[LIFTOFF_L + i] = 0.0
            g[VERTICAL_L + i] = 0.0
    g[APEX] = y[YD]
    g[COMPRESSED] = lmin - L_MIN
    g[FALL] = y[Y]


@model_function
def directions(z, p, d):
    flight = True
    for i in range(2):
        ph = z[PHASE + i]
        d[TOUCHDOWN_L + i] = -1 if ph == READY else 0
        d[LIFTOFF_L + i] = 1 if ph == STANCE else 0
        d[VERTICAL_L + i] = 1 if ph == STANCE else 0
        if ph == STANCE:
            flight = False
    d[APEX] = -1 if flight else 0
    d[COMPRESSED] = 0 if flight else -1
    d[FALL] = -1


@model_function
def handle(k, t, y, z, p):
    if k == TOUCHDOWN_L or k == TOUCHDOWN_R:
        i = k - TOUCHDOWN_L
        z[FOOT + i] = y[X] + np.sin(angle_of_attack(i, p))
        z[PHASE + i] = STANCE
    elif k == LIFTOFF_L or k == LIFTOFF_R:
        i = k - LIFTOFF_L
        o = 1 - i
        if z[PHASE + o] == STANCE:
            z[PHASE + i] = READY        # walking: the trailing leg swings forward
        else:
            z[PHASE + i] = LOCKED       # into a flight: the other leg lands next
            z[PHASE + o] = READY
    elif k == COMPRESSED:
        return FULL_COMPRESSION
    elif k == FALL:
        return FELL
    return 0


@model_function
def group_done(t, y, z, p):
    return 0


@model_function(fastmath=False)
def energy(y, z, p):
    """Total energy (M g l0): kinetic + gravitational + leg springs."""
    e = 0.5 * (y[XD] * y[XD] + y[YD] * y[YD]) + y[Y]
    for i in range(2):
        if z[PHASE + i] == STANCE:
            e += 0.5 * p[K_LEG] * (1.0 - leg_length(i, y, z)) ** 2
    return e


@model_function(fastmath=False)
def vertical_grf(y, z, p, out):
    """Vertical ground reaction force of each leg (M g): F_i cos α_i."""
    for i in range(2):
        out[i] = 0.0
        if z[PHASE + i] == STANCE:
            l = leg_length(i, y, z)
            out[i] = p[K_LEG] * (1.0 / l - 1.0) * y[Y]
