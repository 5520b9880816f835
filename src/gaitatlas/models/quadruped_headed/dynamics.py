"""Model ``quadruped_headed``: ``quadruped_aoa`` plus a head-neck segment
(docs/models.md §5, H1).

A second rigid body (mass ``m_head`` = m2, inertia ``j_head`` = j2 about its own
COM, COM at distance ``l_head`` = l2 from the shoulder) is hinged at the
shoulder with a torsional spring ``k_head`` and rest angle ``theta_rest``
relative to the trunk. The main body has mass m1 = 1 − m2 and pitch inertia
``j`` = j1; (x, y) is the **main body's** COM, ``d_COM`` its position from the
hip. Head COM = shoulder + l2 (cos(φ + θ), sin(φ + θ)). Legs, phases, timers
and events are exactly those of ``quadruped_aoa`` (Q1–Q3).

Equations of motion (Euler–Lagrange, generalised coordinates q = (x, y, φ, θ)):

    M(q) q̈ + h(q, q̇) = τ,     τ = Σ J_iᵀ F_i + (0, 0, 0, k_head (θ_rest − θ))

with, for c = cos φ, s = sin φ, c₊ = cos(φ + θ), s₊ = sin(φ + θ), l_F the
COM→shoulder distance:

    M = [[1, 0, B_xφ, B_xθ], [0, 1, B_yφ, B_yθ], [B_xφ, B_yφ, C_φφ, C_φθ],
         [B_xθ, B_yθ, C_φθ, C_θθ]]
    B_xφ = −m2 (l_F s + l2 s₊),  B_xθ = −m2 l2 s₊
    B_yφ =  m2 (l_F c + l2 c₊),  B_yθ =  m2 l2 c₊
    C_φφ = j1 + j2 + m2 (l_F² + l2² + 2 l_F l2 cos θ)
    C_φθ = j2 + m2 (l2² + l_F l2 cos θ),   C_θθ = j2 + m2 l2²
    h = m2 J₂ᵀ (J̇₂ q̇) + ∂V_g/∂q,   ∂V_g/∂q = (0, 1, m2 (l_F c + l2 c₊), m2 l2 c₊)

where J₂ = ∂p₂/∂q is the head COM's Jacobian and J̇₂ q̇ =
(−l_F c φ̇² − l2 c₊ (φ̇ + θ̇)², −l_F s φ̇² − l2 s₊ (φ̇ + θ̇)²) its velocity-product
acceleration. (The source prints cos θ in the gravity term of the φ row; it is
cos φ, as here.) The leg forces act on the main body only, so their generalised
force is that of the headless model: (F_x, F_y, Σ F_i d_i cos(φ − γ_i), 0).
M q̈ = τ − h is solved by eliminating the unit (x, y) block (a 2×2 Schur
complement), without allocation. The mass matrix is tested against an
independent sympy derivation; the total energy (kinetic of both bodies +
gravity + neck spring + leg springs) is conserved.

Continuous state y: x, y, ẋ, ẏ, φ, φ̇, τ_LH, τ_RH, τ_LF, τ_RF, θ, θ̇ (the first
ten as in ``quadruped_aoa``). Discrete state z and events: as ``quadruped_aoa``.
"""

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, Parameter, model_function
from gaitatlas.models.quadruped_aoa.dynamics import (
    CONTINUOUS_DISC, D_COM, FELL, FULL_COMPRESSION, J, L_A, PHI, PHID, X, XD, Y, YD,
    leg_directions, leg_events, leg_handle, leg_loads, leg_vertical_grf,
    quadruped_event_names, quadruped_parameters, spring_energy, timer_rates,
)
from gaitatlas.models.quadruped_aoa.dynamics import SPEC as _AOA

N_STATE = 12
N_DISC = 8
N_EVENTS = 18

THETA, THETAD = 10, 11
M_HEAD, J_HEAD, L_HEAD, K_HEAD, THETA_REST = 10, 11, 12, 13, 14

SPEC = ModelSpec(
    name="quadruped_headed",
    version="1",
    module=__name__,
    state_names=_AOA.state_names + ("theta", "thetad"),
    discrete_names=_AOA.discrete_names,
    event_names=quadruped_event_names(),
    parameters=tuple(
        Parameter(q.name, q.default, q.low, q.high, q.unit,
                  "pitch inertia of the main body about its COM (j1)", q.low_inclusive,
                  q.high_inclusive) if q.name == "j" else
        Parameter(q.name, q.default, q.low, q.high, q.unit,
                  "main body's COM position from the hip, as a fraction of l_a",
                  q.low_inclusive, q.high_inclusive) if q.name == "d_COM" else q
        for q in quadruped_parameters()
    ) + (
        Parameter("m_head", 0.1, 0.0, 1.0, unit="M", doc="head-neck mass m2 (main body 1 - m2)",
                  low_inclusive=True),
        Parameter("j_head", 0.01, 0.0, float("inf"), unit="M l0^2",
                  doc="head-neck inertia j2 about its own COM"),
        Parameter("l_head", 0.4, 0.0, 10.0, unit="l0",
                  doc="distance of the head-neck COM from the shoulder", low_inclusive=True),
        Parameter("k_head", 5.0, 0.0, float("inf"), unit="M g l0 / rad",
                  doc="torsional neck spring", low_inclusive=True),
        Parameter("theta_rest", 0.5, -float(np.pi), float(np.pi), unit="rad",
                  doc="rest angle of the neck relative to the trunk (0: along the trunk, "
                      "forward)"),
    ),
    failure_reasons={FULL_COMPRESSION: "leg fully compressed",
                     FELL: "fell (a hip or shoulder hit the ground)"},
    doc=__doc__,
)


@model_function
def mass_blocks(y, p):
    """(B_xφ, B_xθ, B_yφ, B_yθ, C_φφ, C_φθ, C_θθ) of M(q) (H1)."""
    m2 = p[M_HEAD]
    l2 = p[L_HEAD]
    lf = p[L_A] * (1.0 - p[D_COM])
    phi = y[PHI]
    th = y[THETA]
    s = np.sin(phi)
    c = np.cos(phi)
    sp = np.sin(phi + th)
    cp = np.cos(phi + th)
    ct = np.cos(th)
    j2 = p[J_HEAD]
    return (-m2 * (lf * s + l2 * sp), -m2 * l2 * sp, m2 * (lf * c + l2 * cp), m2 * l2 * cp,
            p[J] + j2 + m2 * (lf * lf + l2 * l2 + 2.0 * lf * l2 * ct),
            j2 + m2 * (l2 * l2 + lf * l2 * ct), j2 + m2 * l2 * l2)


@model_function
def bias_forces(y, p):
    """h(q, q̇) = m2 J₂ᵀ J̇₂ q̇ + ∂V_g/∂q, rows (x, y, φ, θ) (H1)."""
    m2 = p[M_HEAD]
    l2 = p[L_HEAD]
    lf = p[L_A] * (1.0 - p[D_COM])
    phi = y[PHI]
    s = np.sin(phi)
    c = np.cos(phi)
    sp = np.sin(phi + y[THETA])
    cp = np.cos(phi + y[THETA])
    w = y[PHID]
    W = y[PHID] + y[THETAD]
    ax = -lf * c * w * w - l2 * cp * W * W
    ay = -lf * s * w * w - l2 * sp * W * W
    hx = m2 * ax
    hy = m2 * ay + 1.0                                   # gravity on m1 + m2 = 1
    hphi = m2 * ((-lf * s - l2 * sp) * ax + (lf * c + l2 * cp) * ay) + m2 * (lf * c + l2 * cp)
    htheta = m2 * (-l2 * sp * ax + l2 * cp * ay) + m2 * l2 * cp
    return hx, hy, hphi, htheta


@model_function
def accelerations(y, z, p):
    """(ẍ, ÿ, φ̈, θ̈) from M q̈ = τ − h."""
    bxp, bxt, byp, byt, cpp, cpt, ctt = mass_blocks(y, p)
    hx, hy, hp, ht = bias_forces(y, p)
    fx, fy, tq = leg_loads(y, z, p)
    ra_x = fx - hx
    ra_y = fy - hy
    rb_p = tq - hp
    rb_t = p[K_HEAD] * (p[THETA_REST] - y[THETA]) - ht
    # Schur complement S = C - Bᵀ B, right side r_b - Bᵀ r_a
    s11 = cpp - (bxp * bxp + byp * byp)
    s12 = cpt - (bxp * bxt + byp * byt)
    s22 = ctt - (bxt * bxt + byt * byt)
    g1 = rb_p - (bxp * ra_x + byp * ra_y)
    g2 = rb_t - (bxt * ra_x + byt * ra_y)
    det = s11 * s22 - s12 * s12
    phidd = (s22 * g1 - s12 * g2) / det
    thetadd = (s11 * g2 - s12 * g1) / det
    xdd = ra_x - bxp * phidd - bxt * thetadd
    ydd = ra_y - byp * phidd - byt * thetadd
    return xdd, ydd, phidd, thetadd


@model_function
def rhs(t, y, z, p, dydt):
    xdd, ydd, phidd, thetadd = accelerations(y, z, p)
    dydt[X] = y[XD]
    dydt[Y] = y[YD]
    dydt[XD] = xdd
    dydt[YD] = ydd
    dydt[PHI] = y[PHID]
    dydt[PHID] = phidd
    timer_rates(z, dydt)
    dydt[THETA] = y[THETAD]
    dydt[THETAD] = thetadd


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
def head_position(y, p):
    """Head-neck COM (x2, y2)."""
    lf = p[L_A] * (1.0 - p[D_COM])
    a = y[PHI] + y[THETA]
    return (y[X] + lf * np.cos(y[PHI]) + p[L_HEAD] * np.cos(a),
            y[Y] + lf * np.sin(y[PHI]) + p[L_HEAD] * np.sin(a))


@model_function(fastmath=False)
def energy(y, z, p):
    """Total energy (M g l0): both bodies' kinetic and gravitational energy,
    the neck spring and the leg springs."""
    m2 = p[M_HEAD]
    m1 = 1.0 - m2
    lf = p[L_A] * (1.0 - p[D_COM])
    l2 = p[L_HEAD]
    phi = y[PHI]
    a = phi + y[THETA]
    w = y[PHID]
    W = y[PHID] + y[THETAD]
    vx2 = y[XD] - lf * np.sin(phi) * w - l2 * np.sin(a) * W
    vy2 = y[YD] + lf * np.cos(phi) * w + l2 * np.cos(a) * W
    x2, y2 = head_position(y, p)
    dth = y[THETA] - p[THETA_REST]
    return (0.5 * m1 * (y[XD] * y[XD] + y[YD] * y[YD]) + 0.5 * p[J] * w * w
            + 0.5 * m2 * (vx2 * vx2 + vy2 * vy2) + 0.5 * p[J_HEAD] * W * W
            + m1 * y[Y] + m2 * y2 + 0.5 * p[K_HEAD] * dth * dth + spring_energy(y, z, p))


@model_function(fastmath=False)
def vertical_grf(y, z, p, out):
    leg_vertical_grf(y, z, p, out)


def mass_matrix(y, p) -> np.ndarray:
    """M(q) as a 4×4 array (rows and columns x, y, φ, θ), for tests and docs."""
    bxp, bxt, byp, byt, cpp, cpt, ctt = mass_blocks(np.asarray(y, float), np.asarray(p, float))
    return np.array([[1.0, 0.0, bxp, bxt], [0.0, 1.0, byp, byt],
                     [bxp, byp, cpp, cpt], [bxt, byt, cpt, ctt]])
