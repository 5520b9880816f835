"""The compiled physics of a pitching trunk on n passive spring legs
(docs/models.md §6, S1–S4), shared by ``quadruped_pairs`` (n = 2: one leg
per pair) and ``quadruped_swing`` (n = 4).

The trunk (mass 1, pitch inertia J, possibly infinite) carries legs
0 … n/2 − 1 at the hip, −l_b along its axis, and legs n/2 … n − 1 at the
shoulder, +l_b. Every leg is a massless linear spring of stiffness
``k_leg`` with a torsional spring in the limit of a vanishing foot mass
with ω_swing fixed, as the biped's legs (B1–B6), so the models are
conservative (but for the swing damping ζ, B9).

Every function takes the number of legs ``n`` (a model passes its constant
``N_LEGS``). The bodies a model's functions call once (the right-hand side,
the events and directions, touch-down, lift-off, the section's start and
end) are inlined in numba's IR (``inline="always"``), the small helpers
(joint, stance rate, arming, ...) compiled once each, as when each model
wrote them out: the models compile to the code they compiled to before, the
indices fold to constants, the engine inlines the same right-hand side and
the maps are the same to the last bit (a call of their own changed which
products LLVM fuses into multiply-adds, and so last digits), for the same
compile time. The layouts, of a model with n legs:

- continuous state (units: l0, sqrt(g l0), rad, rad per sqrt(l0/g)):
  x, y, φ, α_0 … α_{n−1}, ẋ, ẏ, φ̇, α̇_0 … α̇_{n−1} (:func:`velocity_slots`);
  α_i is measured from the trunk's downward normal (S1), ψ_i = α_i + φ;
- discrete state: the legs' phases (``PHASE + i``: UNARMED, ARMED, STANCE,
  HELD), then their foot positions (``PHASE + n + i``), then what the model
  declares (its holds), ending with the section's flags stop_rule, stop,
  arm_tol, passing;
- events (:func:`event_slots`): touch-down, lift-off, arm and compressed of
  every leg, ground at the hip and at the shoulder, apex, overswing of
  every leg.

What differs between the models is which legs are held and when they are
released; that stays in each model's ``handle``, which calls
:func:`touch_down`, :func:`lift_off` and :func:`plain_event` here.
"""

import numpy as np

from gaitatlas.hybrid.model import Parameter, model_function

X, Y, PHI = 0, 1, 2
ANG = 3                      # leg i's angle is y[ANG + i]
PHASE = 0                    # leg i's phase is z[PHASE + i], its foot x z[PHASE + n + i]
UNARMED, ARMED, STANCE, HELD = 0, 1, 2, 3

K_LEG, OMEGA, J_PITCH, L_B, ZETA = range(5)

FULL_COMPRESSION = 1
FELL = 2
SWUNG_OVER = 3
L_MIN = 1e-6  # leg length (l0) at which a leg counts as fully compressed


def parameters(k_leg: float, k_doc: str) -> tuple[Parameter, ...]:
    """The parameters, in the order ``K_LEG`` … ``ZETA``, with the default
    stiffness of one model leg ``k_leg`` and its doc."""
    return (
        Parameter("k_leg", k_leg, 0.0, float("inf"), unit="M g / l0", doc=k_doc),
        Parameter("omega_swing", float(np.sqrt(5.0)), 0.0, float("inf"),
                  unit="sqrt(g / l0)", doc="natural frequency of the swinging legs",
                  low_inclusive=True),
        Parameter("J", float("inf"), 0.0, float("inf"), unit="M l0^2",
                  doc="trunk pitch inertia (inf: the trunk does not pitch)",
                  high_inclusive=True, allow_infinite=True),
        Parameter("l_b", 0.5, 0.0, 1.0, unit="l0", doc="distance COM to hip and to shoulder",
                  high_inclusive=True),
        Parameter("zeta_swing", 0.0, unit="1", doc="swing damping ratio (B9)"),
    )


FAILURE_REASONS = {FULL_COMPRESSION: "leg fully compressed",
                   FELL: "fell (a hip or shoulder hit the ground)",
                   SWUNG_OVER: "a swing leg swung over its joint (|alpha| reached pi, S4)"}


def velocity_slots(n):
    """Indices of ẋ, ẏ, φ̇ and of leg 0's rate α̇_0 in the state of n legs."""
    xd = ANG + n
    return xd, xd + 1, xd + 2, xd + 3


def event_slots(n):
    """Indices of the first touch-down, lift-off, arm and compressed event,
    of ground at the hip, at the shoulder, of the apex and of the first
    overswing event of n legs (leg i's are those + i)."""
    return 0, n, 2 * n, 3 * n, 4 * n, 4 * n + 1, 4 * n + 2, 4 * n + 3


slots = model_function(velocity_slots, inline="always")


@model_function
def offset(i, n, p):
    """Signed distance of leg i's joint from the COM along the trunk (S1):
    −l_b for the hind legs (i < n/2), +l_b for the fore legs."""
    return -p[L_B] if 2 * i < n else p[L_B]


@model_function
def trunk_axis(y):
    """cos φ, sin φ (exactly 1, 0 for φ = 0: a rigid trunk costs no trigonometry)."""
    if y[PHI] == 0.0:
        return 1.0, 0.0
    return np.cos(y[PHI]), np.sin(y[PHI])


@model_function
def joint_at(i, n, y, p, c, s):
    """Position and velocity of leg i's joint (S1) for cos φ = c, sin φ = s."""
    lb = offset(i, n, p)
    xd, yd, phid, rate = slots(n)
    return (y[X] + lb * c, y[Y] + lb * s, y[xd] - lb * s * y[phid], y[yd] + lb * c * y[phid])


@model_function
def joint(i, n, y, p):
    """Position and velocity of leg i's joint (S1): x_j, y_j, ẋ_j, ẏ_j."""
    c, s = trunk_axis(y)
    return joint_at(i, n, y, p, c, s)


@model_function
def stance_geometry(i, n, y, z, p):
    """Foot offset u = s − x_j, joint height y_j and leg length l of stance leg i (S2)."""
    xj, yj, xjd, yjd = joint(i, n, y, p)
    u = z[PHASE + n + i] - xj
    return u, yj, np.sqrt(u * u + yj * yj)


@model_function
def stance_rate(i, n, y, z, p):
    """α̇ of stance leg i from the foot kinematics (S4): ψ̇ − φ̇."""
    xd, yd, phid, rate = slots(n)
    xj, yj, xjd, yjd = joint(i, n, y, p)
    u = z[PHASE + n + i] - xj
    return (-xjd * yj - u * yjd) / (u * u + yj * yj) - y[phid]


@model_function
def inverse_inertia(p):
    """1/J (0 exactly for J = inf: φ̈ ≡ 0)."""
    return 1.0 / p[J_PITCH]


@model_function(inline="always")
def any_stance(n, z):
    """True if a leg is in stance."""
    for i in range(n):
        if z[PHASE + i] == STANCE:
            return True
    return False


@model_function(inline="always")
def rhs(n, y, z, p, dydt):
    """The equations of motion (S2, S3) into ``dydt``. Inlined in numba's IR
    into the model's ``rhs``, which the engine inlines into its RK step: the
    engine runs the same code as if the model had written it out."""
    xd, yd, phid, rate = slots(n)
    k = p[K_LEG]
    c, s = trunk_axis(y)
    fx = 0.0
    fy = 0.0
    tau = 0.0
    for i in range(n):
        if z[PHASE + i] == STANCE:                               # S2
            lb = offset(i, n, p)
            xj, yj, xjd, yjd = joint_at(i, n, y, p, c, s)
            u = z[PHASE + n + i] - xj
            l = np.sqrt(u * u + yj * yj)
            f = k * (1.0 - l) / l                                # F / l
            fx -= f * u
            fy += f * yj
            tau += lb * f * (yj * c + u * s)                     # l_b F cos(ψ − φ)
    xdd = fx
    ydd = fy - 1.0
    phidd = tau * inverse_inertia(p)
    dydt[X] = y[xd]
    dydt[Y] = y[yd]
    dydt[PHI] = y[phid]
    dydt[xd] = xdd
    dydt[yd] = ydd
    dydt[phid] = phidd
    w = p[OMEGA]
    w2 = w * w
    pd2 = y[phid] * y[phid]
    flight = not any_stance(n, z)
    for i in range(n):
        lb = offset(i, n, p)
        # acceleration of the joint: the second derivative of S1's joint position
        ax = xdd - lb * (phidd * s + pd2 * c)
        ay = ydd + lb * (phidd * c - pd2 * s)
        if z[PHASE + i] == STANCE:
            xj, yj, xjd, yjd = joint_at(i, n, y, p, c, s)
            u = z[PHASE + n + i] - xj
            l2 = u * u + yj * yj
            num = -xjd * yj - u * yjd
            psid = num / l2
            dnum = -ax * yj - u * ay
            dl2 = 2.0 * (yj * yjd - u * xjd)
            psidd = (dnum - psid * dl2) / l2
            dydt[ANG + i] = psid - y[phid]
            dydt[rate + i] = psidd - phidd
        elif flight:
            # S3 in flight: a = (−l_b φ̇² cos φ, −1 − l_b φ̇² sin φ), φ̈ = 0, so the
            # joint's pull is l_b φ̇² cos(ψ − φ) = l_b φ̇² cos α (nothing for a trunk
            # that does not turn)
            a = y[ANG + i]
            ad = y[rate + i]
            psidd = -w2 * a - 2.0 * p[ZETA] * w * ad
            if pd2 != 0.0:
                psidd += lb * pd2 * np.cos(a)
            dydt[ANG + i] = ad
            dydt[rate + i] = psidd
        else:                                                    # S3
            a = y[ANG + i]
            ad = y[rate + i]
            psi = a + y[PHI]
            psidd = -(np.cos(psi) * ax + np.sin(psi) * (1.0 + ay)) - w2 * a - 2.0 * p[ZETA] * w * ad
            dydt[ANG + i] = ad
            dydt[rate + i] = psidd - phidd


@model_function
def foot_height(i, n, y, p):
    """Height of swing leg i's foot (rest length): y_j − cos ψ_i (S4)."""
    xj, yj, xjd, yjd = joint(i, n, y, p)
    return yj - np.cos(y[ANG + i] + y[PHI])


@model_function(inline="always")
def events(n, y, z, p, g):
    """The event functions (S4) into ``g`` (inlined as :func:`rhs`)."""
    xd, yd, phid, rate = slots(n)
    touchdown, liftoff, arm, compressed = 0, n, 2 * n, 3 * n
    ground, apex, overswing = 4 * n, 4 * n + 2, 4 * n + 3
    c, s = trunk_axis(y)
    for i in range(n):
        xj, yj, xjd, yjd = joint_at(i, n, y, p, c, s)
        if z[PHASE + i] == STANCE:
            u = z[PHASE + n + i] - xj
            l = np.sqrt(u * u + yj * yj)
            g[liftoff + i] = l - 1.0
            g[compressed + i] = l - L_MIN
            g[touchdown + i] = 0.0
            g[arm + i] = 0.0
            g[overswing + i] = 1.0
        else:
            h = yj - np.cos(y[ANG + i] + y[PHI])
            g[touchdown + i] = h
            g[arm + i] = h
            g[liftoff + i] = 0.0
            g[compressed + i] = 0.0
            g[overswing + i] = np.pi * np.pi - y[ANG + i] * y[ANG + i]   # S4 (B11)
        if i == 0:
            g[ground] = yj                                       # the hip
        elif 2 * i == n:
            g[ground + 1] = yj                                   # the shoulder
    g[apex] = y[yd]


@model_function(inline="always")
def directions(n, z, apex_ends, d):
    """The event directions (S4) into ``d``; the apex is watched when
    ``apex_ends`` (the section's stop rule)."""
    touchdown, liftoff, arm, compressed = 0, n, 2 * n, 3 * n
    ground, apex, overswing = 4 * n, 4 * n + 2, 4 * n + 3
    for i in range(n):
        ph = z[PHASE + i]
        d[touchdown + i] = -1 if ph == ARMED else 0
        d[arm + i] = 1 if ph == UNARMED else 0
        d[liftoff + i] = 1 if ph == STANCE else 0
        d[compressed + i] = -1 if ph == STANCE else 0
        d[overswing + i] = 0 if ph == STANCE else -1
    d[ground] = -1
    d[ground + 1] = -1
    d[apex] = -1 if apex_ends else 0


@model_function
def arming(i, n, y, p, tol, passing):
    """B6 for swing leg i at this instant: ARMED if its foot is above ``tol``
    and (with ``passing``) not moving down, else UNARMED."""
    xd, yd, phid, rate = slots(n)
    xj, yj, xjd, yjd = joint(i, n, y, p)
    psi = y[ANG + i] + y[PHI]
    h = yj - np.cos(psi)
    hd = yjd + np.sin(psi) * (y[rate + i] + y[phid])
    if h <= tol or (passing and hd < 0.0):
        return UNARMED
    return ARMED


@model_function(inline="always")
def touch_down(i, n, y, z, p, down):
    """Leg i's touch-down (S4, B4): the foot is placed and the leg loads,
    ``z[down + i]`` set to 1; returns True. A graze (the leg would lengthen
    from the first instant) loads nothing (§2 Decision 3): the leg is
    unarmed, armed again above the ground; returns False."""
    xd, yd, phid, rate = slots(n)
    xj, yj, xjd, yjd = joint(i, n, y, p)
    dx = np.sin(y[ANG + i] + y[PHI])
    if yj * yjd - dx * xjd > 0.0:
        z[PHASE + i] = UNARMED
        return False
    z[PHASE + n + i] = xj + dx
    z[PHASE + i] = STANCE
    y[rate + i] = stance_rate(i, n, y, z, p)
    z[down + i] = 1.0
    return True


@model_function(inline="always")
def lift_off(i, n, y, z, p):
    """Leg i's lift-off (S4, B5): its angle and rate snap to the foot
    kinematics' (the model then sets its phase)."""
    xd, yd, phid, rate = slots(n)
    u, yj, l = stance_geometry(i, n, y, z, p)
    y[rate + i] = stance_rate(i, n, y, z, p)
    y[ANG + i] = np.arctan2(u, yj) - y[PHI]


@model_function(inline="always")
def plain_event(k, n, z):
    """Event k other than touch-down, lift-off and the apex: an unarmed
    leg's foot rising through the ground arms it (B6, returns 0); a leg
    fully compressed, a joint at the ground, a swing leg over its joint
    (S4, B11) end the run (the failure code)."""
    if k < 3 * n:
        z[PHASE + k - 2 * n] = ARMED
        return 0
    if k < 4 * n:
        return FULL_COMPRESSION
    if k < 4 * n + 2:
        return FELL
    return SWUNG_OVER


@model_function(inline="always")
def stop_requested(z, stop):
    """The model's ``group_done``: −1 (end the run) once the apex handler
    has set ``z[stop]`` (which it clears), else 0."""
    if z[stop] != 0.0:
        z[stop] = 0.0
        return -1
    return 0


@model_function(inline="always")
def energy(n, y, z, p):
    """Total energy (M g l0): kinetic (with ½ J φ̇², none for J = inf) +
    gravitational + leg springs (S4)."""
    xd, yd, phid, rate = slots(n)
    e = 0.5 * (y[xd] * y[xd] + y[yd] * y[yd]) + y[Y]
    if np.isfinite(p[J_PITCH]):
        e += 0.5 * p[J_PITCH] * y[phid] * y[phid]
    for i in range(n):
        if z[PHASE + i] == STANCE:
            u, yj, l = stance_geometry(i, n, y, z, p)
            e += 0.5 * p[K_LEG] * (1.0 - l) ** 2
    return e


@model_function(inline="always")
def vertical_grf(n, y, z, p, out):
    """Vertical ground reaction force of each leg (M g): F_i cos ψ_i."""
    for i in range(n):
        out[i] = 0.0
        if z[PHASE + i] == STANCE:
            u, yj, l = stance_geometry(i, n, y, z, p)
            out[i] = p[K_LEG] * (1.0 - l) * yj / l
