"""The compiled hybrid integrator: DOP853 with dense output and event location.

This file is a *template* in two halves. :mod:`gaitatlas.hybrid.compile`
copies the engine half (up to the ``SECTION HALF`` marker) once per model,
replacing the block between the ``MODEL IMPORTS`` markers by imports of that
model's compiled functions, so that LLVM can inline the model into the
integrator and cache the result on disk; and the section half (the Poincaré
maps) once per (model, section) pair, its ``SECTION IMPORTS`` naming the
section module, into a module that imports the engine module's names. So
every section of a model, and ``integrate`` without one, uses one compiled
engine. The engine itself knows
nothing about legs or gaits: a model supplies

- ``rhs(t, y, z, p, dydt)``         continuous flow (docs/models.md M1),
- ``events(t, y, z, p, g)``         all event functions at once (M2),
- ``directions(z, p, d)``           firing direction of each event in the
                                    discrete state z: +1 upward, -1 downward,
                                    0 inactive,
- ``handle(k, t, y, z, p)``         the handler of event k (M3); changes z and
                                    may reset y; returns 0, or a model failure
                                    code > 0 that ends the run,
- ``group_done(t, y, z, p)``        called after each group of simultaneous
                                    events: 0 to go on, -1 to stop (a terminal
                                    event of the model's own rule), > 0 a
                                    model failure code,

and constants ``N_STATE``, ``N_DISC``, ``N_EVENTS``. A section module supplies
``section_start``, ``section_end`` and ``section_stop`` for Poincaré maps (M4).

Numerics (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–II.6):

- DOP853 steps with the 5th/3rd-order combined error estimate and the
  7th-order continuous extension (three extra stages per step);
- after every accepted step each active event function is sampled on the dense
  output at ``N_SAMPLES`` interior points; a directional sign change between
  two samples, or a sampled extremum that reaches the surface (refined by a
  golden-section search on the interpolant), brackets a crossing, so a
  crossing and re-crossing inside one step is not stepped over;
- the root is located on the interpolant by the Anderson-Björck
  (Illinois-type) regula falsi to
  ``ROOT_TOL`` in time, then one RK step is taken from the start of the step to
  the root, so the state at the event has full step accuracy; no extra steps are
  spent searching;
- functions that allocate nothing (all but the allocating entries
  ``integrate``, ``poincare_map`` and ``map_jacobian``) are compiled without
  numba's reference counting (``_nrt=False``): an array argument or view
  otherwise costs two atomic operations, which made the model's right-hand
  side 3–7× slower and the ~30 workspace views of a map ~7 % of its time;
  the engine and the model's rhs and events (inlined into it) fuse
  multiply-adds (``fastmath={"contract"}``, no reassociation);
- all events whose roots lie within ``SIMULTANEOUS_TOL`` of the earliest root
  fire together, handlers applied in event order;
- a fired event that stays active keeps its pre-crossing sign clamped to 0, so
  it cannot fire twice on the same crossing; an event switched on beyond its
  surface (on the firing side) fires only after it has come back and crossed;
- a start on an event's surface (docs/models.md M15): an event moving in its
  firing direction there fires at t0 if it is not the stop event and its
  handler changes the state; every other one on its surface counts as
  crossed (its guard clamped to 0, whatever the sign of its rounding);
- an event switched on at its surface by a group, or on it at the start
  (M19, a leg that has just landed: its lift-off guard): moving in its
  firing direction at any rate (a central difference > 0) it fires at once;
  otherwise its guard starts at 0, not crossed, and in its first step its
  first crossing is found however shallow the dip before it.
"""

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dc

from gaitatlas.hybrid.status import (  # engine status codes
    BAD_START,
    CHATTER,
    MAX_EVENTS,
    MAX_IMMEDIATE,
    MAX_STEPS_REACHED,
    MODEL_FAILURE,
    NON_FINITE,
    STEP_TOO_SMALL,
    STOPPED,
    T_MAX,
)

# numba fast-math flags of the engine: fused multiply-adds only (no
# reassociation, no finite-math or other assumptions). A fused a*b+c rounds
# once instead of twice and shortens the RK stages' dependency chains.
CONTRACT = {"contract"}

# --- BEGIN MODEL IMPORTS ---
from gaitatlas.hybrid.no_model import (  # noqa: F401
    N_DISC,
    N_EVENTS,
    N_STATE,
    directions,
    events,
    group_done,
    handle,
    rhs,
)
# --- END MODEL IMPORTS ---


def _inline(fn):
    """The model function ``fn`` compiled for the engine: with the engine's
    flags (``CONTRACT``) and marked for LLVM to inline it wherever the engine
    calls it (``forceinline``: LLVM does not inline a model's right-hand
    side on its own, too large for its threshold at 13 call sites, and a call
    passes each array as a struct of ~7 machine words). numba compiles the
    copy once and LLVM inlines the optimised code at every call site
    (inlining numba's IR instead, ``inline="always"``, makes numba type and
    lower the model's code once per call site; the engine has 6 such
    right-hand sides and 11 event functions outside the RK step). Inlining
    changes no arithmetic. The copy is not cached on its own (its code is
    part of every cached engine function that calls it)."""
    return njit(forceinline=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)(
        getattr(fn, "py_func", fn))


# the engine's copies of the model's rhs and events; every call in the
# engine goes through them, so each function rounds the same way at every call
_rhs_inl = _inline(rhs)
_events_inl = _inline(events)
# in the RK step (12 calls, the largest part of an engine's compile time) the
# right-hand side is inlined in numba's IR, as before: with the LLVM-inlined
# copy the RK step compiled on its own rounded differently from its copies
# inside the kernels that call it (each kernel's machine code holds its own
# copies of its callees), so a map's last digits depended on which of them
# the process had loaded first (tests/test_compile_order.py)
_rhs_ir = njit(inline="always", error_model="numpy", _nrt=False, fastmath=CONTRACT)(
    getattr(rhs, "py_func", rhs))

N_STAGES = 12
A = np.ascontiguousarray(_dc.A[:N_STAGES, :N_STAGES])
B = np.ascontiguousarray(_dc.B)
C = np.ascontiguousarray(_dc.C[:N_STAGES])
E3 = np.ascontiguousarray(_dc.E3)
E5 = np.ascontiguousarray(_dc.E5)
D = np.ascontiguousarray(_dc.D)
A_EXTRA = np.ascontiguousarray(_dc.A[N_STAGES + 1:])
C_EXTRA = np.ascontiguousarray(_dc.C[N_STAGES + 1:])

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
N_SAMPLES = 3
ROOT_TOL = 4e-16          # relative, in time
SIMULTANEOUS_TOL = 1e-12  # relative to max(1, |t|)
SURFACE_TOL = 1e-12       # |g| below which an event function is on its surface
# the time step of the central difference that gives the rate of a guard on
# its surface (docs/models.md M19): rounding of the guard (~2e-16 of its
# terms) makes it ~1e-10 wrong, the third derivative ~2e-13 |g'''|
RATE_STEP = 1e-6
MAX_STEPS = 1_000_000



@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _rk_step(t, y, f, h, z, p, K, y_new, f_new, ytmp, kbuf):
    """One DOP853 step from (t, y) with derivative f: stages in K, result in
    y_new, derivative there in f_new. The stage sums are written out with
    the tableau's non-zero coefficients (generated from scipy's
    ``dop853_coefficients``, checked against them in the tests), so the
    compiler sees straight-line vector loops; stages go through the
    buffer kbuf because a row view of K would cost a reference count.

    The stages are one loop with a single call of the right-hand side
    (inlined in numba's IR): numba types and lowers the model's code once
    here instead of once per stage, the largest part of an engine's compile
    time before (docs/engine.md, "Cold start"); the arithmetic of every
    stage is the same as written out stage by stage."""
    for i in range(N_STATE):
        K[0, i] = f[i]
    for s in range(1, N_STAGES + 1):
        src = ytmp
        dst = kbuf
        c = 1.0
        if s == 1:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.05260015195876773 * K[0, i])
            c = 0.05260015195876773
        elif s == 2:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.0197250569845379 * K[0, i] +
                                       0.0591751709536137 * K[1, i])
            c = 0.0789002279381516
        elif s == 3:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.02958758547680685 * K[0, i] +
                                       0.08876275643042054 * K[2, i])
            c = 0.1183503419072274
        elif s == 4:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.2413651341592667 * K[0, i] +
                                       -0.8845494793282861 * K[2, i] +
                                       0.924834003261792 * K[3, i])
            c = 0.2816496580927726
        elif s == 5:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.037037037037037035 * K[0, i] +
                                       0.17082860872947386 * K[3, i] +
                                       0.12546768756682242 * K[4, i])
            c = 0.3333333333333333
        elif s == 6:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.037109375 * K[0, i] +
                                       0.17025221101954405 * K[3, i] +
                                       0.06021653898045596 * K[4, i] +
                                       -0.017578125 * K[5, i])
            c = 0.25
        elif s == 7:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.03709200011850479 * K[0, i] +
                                       0.17038392571223998 * K[3, i] +
                                       0.10726203044637328 * K[4, i] +
                                       -0.015319437748624402 * K[5, i] +
                                       0.008273789163814023 * K[6, i])
            c = 0.3076923076923077
        elif s == 8:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.6241109587160757 * K[0, i] +
                                       -3.3608926294469414 * K[3, i] +
                                       -0.868219346841726 * K[4, i] +
                                       27.59209969944671 * K[5, i] +
                                       20.154067550477894 * K[6, i] +
                                       -43.48988418106996 * K[7, i])
            c = 0.6512820512820513
        elif s == 9:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (0.47766253643826434 * K[0, i] +
                                       -2.4881146199716677 * K[3, i] +
                                       -0.590290826836843 * K[4, i] +
                                       21.230051448181193 * K[5, i] +
                                       15.279233632882423 * K[6, i] +
                                       -33.28821096898486 * K[7, i] +
                                       -0.020331201708508627 * K[8, i])
            c = 0.6
        elif s == 10:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (-0.9371424300859873 * K[0, i] +
                                       5.186372428844064 * K[3, i] +
                                       1.0914373489967295 * K[4, i] +
                                       -8.149787010746927 * K[5, i] +
                                       -18.52006565999696 * K[6, i] +
                                       22.739487099350505 * K[7, i] +
                                       2.4936055526796523 * K[8, i] +
                                       -3.0467644718982196 * K[9, i])
            c = 0.8571428571428571
        elif s == 11:
            for i in range(N_STATE):
                ytmp[i] = y[i] + h * (2.273310147516538 * K[0, i] +
                                       -10.53449546673725 * K[3, i] +
                                       -2.0008720582248625 * K[4, i] +
                                       -17.9589318631188 * K[5, i] +
                                       27.94888452941996 * K[6, i] +
                                       -2.8589982771350235 * K[7, i] +
                                       -8.87285693353063 * K[8, i] +
                                       12.360567175794303 * K[9, i] +
                                       0.6433927460157636 * K[10, i])
            c = 1.0
        else:
            for i in range(N_STATE):
                y_new[i] = y[i] + h * (0.054293734116568765 * K[0, i] +
                                       4.450312892752409 * K[5, i] +
                                       1.8915178993145003 * K[6, i] +
                                       -5.801203960010585 * K[7, i] +
                                       0.3111643669578199 * K[8, i] +
                                       -0.1521609496625161 * K[9, i] +
                                       0.20136540080403034 * K[10, i] +
                                       0.04471061572777259 * K[11, i])
            src = y_new
            dst = f_new
        _rhs_ir(t + c * h, src, z, p, dst)
        for i in range(N_STATE):
            K[s, i] = dst[i]


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _error_norm(y, y_new, h, K, rtol, atol):
    """DOP853's combined 5th/3rd-order error norm (Hairer's ``err``)."""
    e5 = 0.0
    e3 = 0.0
    for i in range(N_STATE):
        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        a5 = (0.01312004499419488 * K[0, i] +
              -1.2251564463762044 * K[5, i] +
              -0.4957589496572502 * K[6, i] +
              1.6643771824549864 * K[7, i] +
              -0.35032884874997366 * K[8, i] +
              0.3341791187130175 * K[9, i] +
              0.08192320648511571 * K[10, i] +
              -0.022355307863886294 * K[11, i]) / sc
        a3 = (-0.18980075407240762 * K[0, i] +
              4.450312892752409 * K[5, i] +
              1.8915178993145003 * K[6, i] +
              -5.801203960010585 * K[7, i] +
              -0.4226823213237919 * K[8, i] +
              -0.1521609496625161 * K[9, i] +
              0.20136540080403034 * K[10, i] +
              0.02265179219836082 * K[11, i]) / sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * N_STATE)


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _inv_eighth_root(x):
    """x ** (-1/8) by three square roots (several times faster than pow)."""
    return 1.0 / np.sqrt(np.sqrt(np.sqrt(x)))


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _dense_coefficients(t, y, y_new, f, f_new, h, z, p, K, F, ytmp, kbuf):
    """Coefficients F (7 x n) of the 7th-order continuous extension: three
    more stages, then F[3:] = h D K. Written out with the non-zero
    coefficients of scipy's ``dop853_coefficients`` (A and C rows 13-15,
    D; checked against them in the tests), each sum in stage order."""
    n = N_STATE
    for i in range(n):
        ytmp[i] = (y[i] +
                   (h * 0.056167502283047954) * K[0, i] +
                   (h * 0.25350021021662483) * K[6, i] +
                   (h * -0.2462390374708025) * K[7, i] +
                   (h * -0.12419142326381637) * K[8, i] +
                   (h * 0.15329179827876568) * K[9, i] +
                   (h * 0.00820105229563469) * K[10, i] +
                   (h * 0.007567897660545699) * K[11, i] +
                   (h * -0.008298) * K[12, i])
    _rhs_inl(t + 0.1 * h, ytmp, z, p, kbuf)
    for i in range(n):
        K[13, i] = kbuf[i]
    for i in range(n):
        ytmp[i] = (y[i] +
                   (h * 0.03183464816350214) * K[0, i] +
                   (h * 0.028300909672366776) * K[5, i] +
                   (h * 0.053541988307438566) * K[6, i] +
                   (h * -0.05492374857139099) * K[7, i] +
                   (h * -0.00010834732869724932) * K[10, i] +
                   (h * 0.0003825710908356584) * K[11, i] +
                   (h * -0.00034046500868740456) * K[12, i] +
                   (h * 0.1413124436746325) * K[13, i])
    _rhs_inl(t + 0.2 * h, ytmp, z, p, kbuf)
    for i in range(n):
        K[14, i] = kbuf[i]
    for i in range(n):
        ytmp[i] = (y[i] +
                   (h * -0.42889630158379194) * K[0, i] +
                   (h * -4.697621415361164) * K[5, i] +
                   (h * 7.683421196062599) * K[6, i] +
                   (h * 4.06898981839711) * K[7, i] +
                   (h * 0.3567271874552811) * K[8, i] +
                   (h * -0.0013990241651590145) * K[12, i] +
                   (h * 2.9475147891527724) * K[13, i] +
                   (h * -9.15095847217987) * K[14, i])
    _rhs_inl(t + 0.7777777777777778 * h, ytmp, z, p, kbuf)
    for i in range(n):
        K[15, i] = kbuf[i]
    for i in range(n):
        dy = y_new[i] - y[i]
        F[0, i] = dy
        F[1, i] = h * f[i] - dy
        F[2, i] = 2.0 * dy - h * (f_new[i] + f[i])
    for i in range(n):
        F[3, i] = (0.0 +
                      (h * -8.428938276109013) * K[0, i] +
                      (h * 0.5667149535193777) * K[5, i] +
                      (h * -3.0689499459498917) * K[6, i] +
                      (h * 2.38466765651207) * K[7, i] +
                      (h * 2.117034582445028) * K[8, i] +
                      (h * -0.871391583777973) * K[9, i] +
                      (h * 2.2404374302607883) * K[10, i] +
                      (h * 0.6315787787694688) * K[11, i] +
                      (h * -0.08899033645133331) * K[12, i] +
                      (h * 18.148505520854727) * K[13, i] +
                      (h * -9.194632392478356) * K[14, i] +
                      (h * -4.436036387594894) * K[15, i])
        F[4, i] = (0.0 +
                      (h * 10.427508642579134) * K[0, i] +
                      (h * 242.28349177525817) * K[5, i] +
                      (h * 165.20045171727028) * K[6, i] +
                      (h * -374.5467547226902) * K[7, i] +
                      (h * -22.113666853125306) * K[8, i] +
                      (h * 7.733432668472264) * K[9, i] +
                      (h * -30.674084731089398) * K[10, i] +
                      (h * -9.332130526430229) * K[11, i] +
                      (h * 15.697238121770845) * K[12, i] +
                      (h * -31.139403219565178) * K[13, i] +
                      (h * -9.35292435884448) * K[14, i] +
                      (h * 35.81684148639408) * K[15, i])
        F[5, i] = (0.0 +
                      (h * 19.985053242002433) * K[0, i] +
                      (h * -387.0373087493518) * K[5, i] +
                      (h * -189.17813819516758) * K[6, i] +
                      (h * 527.8081592054236) * K[7, i] +
                      (h * -11.57390253995963) * K[8, i] +
                      (h * 6.8812326946963) * K[9, i] +
                      (h * -1.0006050966910838) * K[10, i] +
                      (h * 0.7777137798053443) * K[11, i] +
                      (h * -2.778205752353508) * K[12, i] +
                      (h * -60.19669523126412) * K[13, i] +
                      (h * 84.32040550667716) * K[14, i] +
                      (h * 11.99229113618279) * K[15, i])
        F[6, i] = (0.0 +
                      (h * -25.69393346270375) * K[0, i] +
                      (h * -154.18974869023643) * K[5, i] +
                      (h * -231.5293791760455) * K[6, i] +
                      (h * 357.6391179106141) * K[7, i] +
                      (h * 93.40532418362432) * K[8, i] +
                      (h * -37.45832313645163) * K[9, i] +
                      (h * 104.0996495089623) * K[10, i] +
                      (h * 29.8402934266605) * K[11, i] +
                      (h * -43.53345659001114) * K[12, i] +
                      (h * 96.32455395918828) * K[13, i] +
                      (h * -39.17726167561544) * K[14, i] +
                      (h * -149.72683625798564) * K[15, i])


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _hermite_coefficients(y, y_new, f, f_new, h, F):
    """The cubic Hermite interpolant in the continuous extension's form
    (rows 0-2 of F; evaluate it with :func:`_hermite_eval`)."""
    n = N_STATE
    for i in range(n):
        dy = y_new[i] - y[i]
        F[0, i] = dy
        F[1, i] = h * f[i] - dy
        F[2, i] = 2.0 * dy - h * (f_new[i] + f[i])


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _hermite_eval(F, y_old, theta, out):
    """:func:`_dense_eval` of the Hermite rows alone: the same operations in
    the same order as :func:`_dense_eval` with rows 3-6 zero."""
    n = N_STATE
    for i in range(n):
        out[i] = ((F[2, i] * theta + F[1, i]) * (1.0 - theta) + F[0, i]) * theta + y_old[i]


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _near_surface(G, dirs):
    """True if any active event's screened samples come within a margin of
    its surface or cross it. The margin is twice the samples' largest
    departure from the chord (the curvature the cubic resolves, which bounds
    the higher-order terms it omits by a wide factor) plus 1e-9."""
    m = G.shape[0]
    for k in range(G.shape[1]):
        d = dirs[k]
        if d == 0:
            continue
        s0 = d * G[0, k]
        s1 = d * G[m - 1, k]
        curv = 0.0
        smax = max(s0, s1)
        for j in range(1, m - 1):
            sj = d * G[j, k]
            chord = s0 + (s1 - s0) * (j / (m - 1.0))
            curv = max(curv, abs(sj - chord))
            smax = max(smax, sj)
        if smax >= -(2.0 * curv + 1e-9):
            return True
    return False


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _dense_eval(F, y_old, theta, out):
    """Evaluate the continuous extension at theta in [0, 1] of the step."""
    n = N_STATE
    for i in range(n):
        acc = 0.0
        for r in range(6, -1, -1):
            acc += F[r, i]
            if (6 - r) % 2 == 0:
                acc *= theta
            else:
                acc *= 1.0 - theta
        out[i] = acc + y_old[i]


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _signed_event(k, theta, F, y_old, t, h, z, p, ybuf, gbuf, d):
    _dense_eval(F, y_old, theta, ybuf)
    _events_inl(t + theta * h, ybuf, z, p, gbuf)
    return d * gbuf[k]


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _locate_root(k, a, sa, b, sb, F, y_old, t, h, z, p, ybuf, gbuf, d):
    """Regula falsi with the Anderson-Björck modification (the Illinois
    method's halving where the factor is not positive) for s(theta) = d*g_k
    on [a, b], s(a) < 0 <= s(b); 10-20 % fewer evaluations than Illinois.

    Returns theta on the crossed side (s >= 0) within ROOT_TOL in time.
    """
    tol = ROOT_TOL * max(1.0, abs(t)) / abs(h)
    side = 0
    for _ in range(200):
        if b - a <= tol:
            break
        c = (a * sb - b * sa) / (sb - sa)
        if not (c > a and c < b):
            c = 0.5 * (a + b)
        sc = _signed_event(k, c, F, y_old, t, h, z, p, ybuf, gbuf, d)
        if sc >= 0.0:
            if side == 1:
                # the same end moved twice: scale the other end's value by
                # Anderson & Björck's factor (Illinois' 1/2 where it fails)
                m = 1.0 - sc / sb
                sa *= m if m > 0.0 else 0.5
            b = c
            sb = sc
            side = 1
            if sc == 0.0:
                break
        else:
            if side == -1:
                m = 1.0 - sc / sa
                sb *= m if m > 0.0 else 0.5
            a = c
            sa = sc
            side = -1
    return b


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _golden_max(k, a, b, F, y_old, t, h, z, p, ybuf, gbuf, d, target):
    """Maximise s(theta) on [a, b] by golden-section search, stopping early
    once s >= target; returns (theta, s)."""
    gr = 0.6180339887498949
    c = b - gr * (b - a)
    e = a + gr * (b - a)
    sc = _signed_event(k, c, F, y_old, t, h, z, p, ybuf, gbuf, d)
    se = _signed_event(k, e, F, y_old, t, h, z, p, ybuf, gbuf, d)
    for _ in range(60):
        if sc >= target:
            return c, sc
        if se >= target:
            return e, se
        if b - a < 1e-12:
            break
        # the bracketed maximum lies far below the target compared with how
        # much s still varies inside the bracket: it cannot reach it
        if max(sc, se) - target < -1e3 * abs(sc - se):
            break
        if sc > se:
            b = e
            e = c
            se = sc
            c = b - gr * (b - a)
            sc = _signed_event(k, c, F, y_old, t, h, z, p, ybuf, gbuf, d)
        else:
            a = c
            c = e
            sc = se
            e = a + gr * (b - a)
            se = _signed_event(k, e, F, y_old, t, h, z, p, ybuf, gbuf, d)
    if sc > se:
        return c, sc
    return e, se


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _step_to_root(k, t, y, f, h0, h, z, p, K, F, y_new, f_new, ytmp, kbuf,
                  ybuf, gbuf, d, g_tol):
    """Step from (t, y) to the root of event k and polish it on the step map.

    The interpolant's root h0 starts a secant iteration on
    φ(h) = d·g_k(RK step of size h): the located event then satisfies its
    condition to the step's accuracy, not just the interpolant's; it is
    skipped when the stepped state already meets |g_k| <= g_tol (the
    absolute tolerance). Returns the step size taken; y_new holds the state.
    """
    if h0 <= 0.0:
        for i in range(y.shape[0]):
            y_new[i] = y[i]
        return 0.0
    _rk_step(t, y, f, h0, z, p, K, y_new, f_new, ytmp, kbuf)
    _events_inl(t + h0, y_new, z, p, gbuf)
    phi0 = d * gbuf[k]
    scale = 1e-14 * (1.0 + abs(gbuf[k]))
    if abs(phi0) <= g_tol:
        return h0
    # slope of φ from the interpolant around the root
    th = h0 / h
    dth = 1e-6
    sp = _signed_event(k, min(th + dth, 1.0), F, y, t, h, z, p, ybuf, gbuf, d)
    sm = _signed_event(k, max(th - dth, 0.0), F, y, t, h, z, p, ybuf, gbuf, d)
    slope = (sp - sm) / ((min(th + dth, 1.0) - max(th - dth, 0.0)) * h)
    if slope == 0.0 or not np.isfinite(slope):
        return h0
    h1 = h0 - phi0 / slope
    if not (h1 > 0.0 and h1 <= h * (1.0 + 1e-12)) or abs(h1 - h0) > 1e-6 * h:
        # the interpolant's root is already the better estimate (y_new,
        # f_new and K still hold the step to it: the slope samples use
        # ybuf and gbuf only)
        return h0
    _rk_step(t, y, f, h1, z, p, K, y_new, f_new, ytmp, kbuf)
    _events_inl(t + h1, y_new, z, p, gbuf)
    phi1 = d * gbuf[k]
    if abs(phi1) > abs(phi0) + scale:
        _rk_step(t, y, f, h0, z, p, K, y_new, f_new, ytmp, kbuf)
        return h0
    return h1


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _edge_signed(slot, theta, k, F, y_old, t, h, z, p, ybuf, gx, gx_ok, d):
    """d * g_k at theta: events there are evaluated once per step for all k
    (slot 0 near the start, 1 near the end; gx_ok marks valid slots)."""
    if gx_ok[slot] == 0:
        _dense_eval(F, y_old, theta, ybuf)
        _events_inl(t + theta * h, ybuf, z, p, gx[slot])
        gx_ok[slot] = 1
    return d * gx[slot, k]


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _find_crossing(k, G, F, y_old, t, h, z, p, ybuf, gbuf, d, surface_tol, gx,
                   gx_ok, fresh):
    """First crossing of event k (direction d) inside the step, as theta in
    (0, 1], or -1. G holds the event values at the samples theta_j =
    j / (N_SAMPLES + 1), j = 0 … N_SAMPLES + 1, on the 7th-order extension.

    A crossing is bracketed by a directional sign change between samples, or
    by a maximum of s = d·g where the samples show one: at an interior
    sample above its neighbours, at the step end with s falling there, at
    the step start with s rising there (taken in time order, so that the
    earliest crossing is found even where a later sign change follows), or
    (for an event armed beyond its surface) a dip back to the pre-crossing
    side between two samples beyond it, or (for a function starting on its surface) a dip to the
    pre-crossing side before the first sample (|g| <= surface_tol at the
    start: events are located to the absolute tolerance). Maxima are found
    by a golden-section search on the interpolant. The edge samples for
    the extremum checks are shared by all events of the step (gx, gx_ok).

    ``fresh`` (docs/models.md M19): the event was switched on at its
    surface, not moving in its firing direction (a leg that has just landed:
    its lift-off guard), and this is its first step; its guard sits at 0
    (not yet crossed). Its first crossing fires it however shallow the dip
    before it: a dip to any value below 0 (not only below the surface
    tolerance) brackets the root with the first sample; with no dip seen at
    all and the guard beyond its surface at the first sample, it crossed at
    once (a dip within rounding) and fires at the lowest point found.
    """
    m = N_SAMPLES + 1
    # an event armed beyond its surface (switched on with s > 0: a leg made
    # ready with its foot already below the ground) fires once it has come
    # back and crossed again; in a long step that return may lie between two
    # samples that are both beyond the surface: around each minimum of s that
    # the leading run of samples with s >= 0 shows (a sample below its
    # neighbours, or an edge sample with s falling into the step / rising out
    # of it, or an edge interval within the margin below), search for a dip
    # to the pre-crossing side (a monotone s far from its surface, e.g. an
    # apex event armed all through a ballistic descent, costs no search)
    eps = 1e-4 / m
    if d * G[0, k] > surface_tol:
        # an edge interval whose samples come within a margin of the surface
        # (twice the samples' largest departure from the step's chord plus
        # 1e-9, the margin of _near_surface) is searched whatever its edge
        # slope says: s may rise for a moment at the step's start, then dip
        # back and cross again before the first sample (a leg armed below the
        # ground in a long flight step; missed at h >= 3.8 before)
        s_first = d * G[0, k]
        s_last = d * G[m, k]
        curv = 0.0
        for j in range(1, m):
            chord = s_first + (s_last - s_first) * (j / float(m))
            curv = max(curv, abs(d * G[j, k] - chord))
        margin = 2.0 * curv + 1e-9
        for j in range(m + 1):
            sj = d * G[j, k]
            if sj < 0.0:
                break
            lo = -1.0
            hi = -1.0
            if 0 < j < m:
                if d * G[j + 1, k] < 0.0:
                    break
                if sj < d * G[j - 1, k] and sj <= d * G[j + 1, k]:
                    lo = (j - 1) / float(m)
                    hi = (j + 1) / float(m)
            elif j == 0:
                if min(sj, d * G[1, k]) <= margin or (
                        d * G[1, k] >= sj and _edge_signed(
                            np.int64(0), eps, k, F, y_old, t, h, z, p, ybuf,
                            gx, gx_ok, d) < sj):
                    lo = 0.0
                    hi = 1.0 / m
            elif min(sj, d * G[m - 1, k]) <= margin or (
                    d * G[m - 1, k] >= sj and _edge_signed(
                        np.int64(1), 1.0 - eps, k, F, y_old, t, h, z, p, ybuf,
                        gx, gx_ok, d) < sj):
                lo = (m - 1) / float(m)
                hi = 1.0
            if lo >= 0.0:
                th_m, s_m = _golden_max(k, lo, hi, F, y_old, t, h, z, p, ybuf,
                                        gbuf, -d, 10.0 * surface_tol)
                if -s_m < -surface_tol:
                    s_hi = _signed_event(k, hi, F, y_old, t, h, z, p, ybuf,
                                         gbuf, d)
                    if s_hi >= 0.0:
                        return _locate_root(k, th_m, -s_m, hi, s_hi, F, y_old,
                                            t, h, z, p, ybuf, gbuf, d)
    # in time order: a sign change between two samples, or a maximum of s
    # below the surface (a sample above both neighbours, or an edge sample
    # with s rising into the step / falling out of it) whose bracket holds a
    # crossing undone inside the step; the earliest one counts (a later
    # sign change must not hide an earlier undone crossing: a trunk in a
    # long ballistic step, a foot dipping below the ground and rising again
    # before the samples show a later crossing of the same guard)
    for j in range(m + 1):
        sj = d * G[j, k]
        if sj < 0.0:
            lo = -1.0
            hi = -1.0
            if 0 < j < m:
                if sj > d * G[j - 1, k] and sj >= d * G[j + 1, k]:
                    lo = (j - 1) / float(m)
                    hi = (j + 1) / float(m)
            elif j == m:
                # slots as np.int64: one compiled _edge_signed, not one per literal
                if d * G[m - 1, k] <= sj and _edge_signed(
                        np.int64(1), 1.0 - eps, k, F, y_old, t, h, z, p, ybuf,
                        gx, gx_ok, d) > sj:
                    lo = (m - 1) / float(m)
                    hi = 1.0
            elif d * G[1, k] <= sj and _edge_signed(
                    np.int64(0), eps, k, F, y_old, t, h, z, p, ybuf, gx,
                    gx_ok, d) > sj:
                lo = 0.0
                hi = 1.0 / m
            if lo >= 0.0:
                th_m, s_m = _golden_max(k, lo, hi, F, y_old, t, h, z, p, ybuf,
                                        gbuf, d, 0.0)
                if s_m >= 0.0:
                    s_lo = _signed_event(k, lo, F, y_old, t, h, z, p, ybuf,
                                         gbuf, d)
                    if s_lo >= 0.0:
                        return lo
                    return _locate_root(k, lo, s_lo, th_m, s_m, F, y_old, t,
                                        h, z, p, ybuf, gbuf, d)
        if j == m:
            break
        sa = sj
        sb = d * G[j + 1, k]
        a = j / float(m)
        b = (j + 1) / float(m)
        if sa < 0.0 and sb >= 0.0:
            return _locate_root(k, a, sa, b, sb, F, y_old, t, h, z, p, ybuf,
                                gbuf, d)
        if j == 0 and sb >= 0.0 and abs(sa) <= surface_tol:
            th_m, s_m = _golden_max(k, a, b, F, y_old, t, h, z, p, ybuf, gbuf,
                                    -d, 10.0 * surface_tol)
            if -s_m < (0.0 if fresh else -surface_tol):
                return _locate_root(k, th_m, -s_m, b, sb, F, y_old, t, h, z,
                                    p, ybuf, gbuf, d)
            if fresh and sb > surface_tol:
                return th_m
    return -1.0


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _fire(fired, t, y, z, p, ev_t, ev_k, ev_y, ev_z, n_events, stop_event,
          stop_count, stops):
    """Apply the handlers of the events marked in ``fired`` (in index
    order), log them, then the model's group_done.

    Returns (model code, n_events, stops, stop_hit).
    """
    cap_ev = ev_t.shape[0]
    stop_hit = False
    for k in range(N_EVENTS):
        if not fired[k]:
            continue
        code = handle(k, t, y, z, p)
        if n_events < cap_ev:
            ev_t[n_events] = t
            ev_k[n_events] = k
            for i in range(N_STATE):
                ev_y[n_events, i] = y[i]
            for i in range(z.shape[0]):
                ev_z[n_events, i] = z[i]
        n_events += 1
        if code != 0:
            return code, n_events, stops, stop_hit
        if k == stop_event:
            stops += 1
            if stops >= stop_count:
                stop_hit = True
    code = group_done(t, y, z, p)
    if code > 0:
        return code, n_events, stops, stop_hit
    if code < 0:
        stop_hit = True
    return 0, n_events, stops, stop_hit


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _fire_immediately(t, y, z, p, f, dirs, was_active, g, fired, fresh, ybuf,
                      gbuf, gbuf2, surface_tol):
    """Mark in ``fired`` the newly active events that sit on their surface
    and move in their firing direction, and in ``fresh`` the other newly
    active events on their surface (docs/models.md M15, M19); True if any
    is fired.

    The rate is the central difference d*(g(y + s f) - g(y - s f)) / (2 s)
    along the new vector field f, s = RATE_STEP, and an event moves in its
    firing direction when it is > 0, whatever its size (M19: a leg that
    lands lengthening has left the ground at once). Before, a forward
    difference over 1e-7 had to exceed 1e-3 (a margin over that difference's
    own error, 5e-8 |g''|), and an event slower than that fired or not by
    the sign of its guard's rounding."""
    cand = False
    for k in range(N_EVENTS):
        fired[k] = False
        if dirs[k] != 0 and not was_active[k] and abs(g[k]) <= surface_tol:
            cand = True
    if not cand:
        return False
    dt = RATE_STEP
    for i in range(N_STATE):
        ybuf[i] = y[i] + dt * f[i]
    _events_inl(t + dt, ybuf, z, p, gbuf)
    for i in range(N_STATE):
        ybuf[i] = y[i] - dt * f[i]
    _events_inl(t - dt, ybuf, z, p, gbuf2)
    anyf = False
    for k in range(N_EVENTS):
        if dirs[k] != 0 and not was_active[k] and abs(g[k]) <= surface_tol:
            if dirs[k] * (gbuf[k] - gbuf2[k]) > 0.0:
                fired[k] = True
                fresh[k] = 0
                anyf = True
            else:
                fresh[k] = 1
    return anyf


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _initial_step(t, y, f, z, p, rtol, atol, t_max, y1, f1):
    n = y.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, t_max - t)
    for i in range(n):
        y1[i] = y[i] + h0 * f[i]
    _rhs_inl(t + h0, y1, z, p, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(y[i]) * rtol
        d2 += ((f1[i] - f[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, t_max - t)


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _record_dense(F, y_old, t, h, t_from, t_to, dt_out, next_out, z,
                  out_t, out_y, out_z, n_out):
    """Record samples at multiples of dt_out in (t_from, t_to] of this step."""
    cap = out_t.shape[0]
    while next_out <= t_to and n_out < cap:
        if next_out > t_from:
            theta = (next_out - t) / h
            _dense_eval(F, y_old, theta, out_y[n_out])
            out_t[n_out] = next_out
            for i in range(z.shape[0]):
                out_z[n_out, i] = z[i]
            n_out += 1
        next_out += dt_out
    return next_out, n_out


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _record_point(t, y, z, out_t, out_y, out_z, n_out):
    if n_out < out_t.shape[0]:
        out_t[n_out] = t
        for i in range(y.shape[0]):
            out_y[n_out, i] = y[i]
        for i in range(z.shape[0]):
            out_z[n_out, i] = z[i]
        n_out += 1
    return n_out


# one float and one int workspace per run instead of ~20 small allocations
WORK_SIZE = (N_STAGES + 4 + 7 + 7) * N_STATE + (N_SAMPLES + 8) * N_EVENTS + N_STATE + 2 * N_DISC
IWORK_SIZE = 4 * N_EVENTS + 2


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def integrate(t0, y, z, p, t_max, rtol, atol, h_max, stop_event, stop_count,
              ev_t, ev_k, ev_y, ev_z, dt_out, out_t, out_y, out_z):
    """Integrate the hybrid system from (t0, y, z); y and z are updated in place.

    Stops at the ``stop_count``-th firing of event ``stop_event`` (-1: never),
    at ``t_max``, when the event log (capacity ``len(ev_t)``) is full, or on a
    failure. Trajectory samples every ``dt_out`` (0: none) plus the states just
    before and after every event go to ``out_*`` (capacity ``len(out_t)``);
    ``dt_out < 0`` records the state after every accepted step instead (the
    integrator's own, full-accuracy points).

    Returns (status, model_code, t, n_events, n_out, n_steps, n_rhs).
    """
    work = np.empty(WORK_SIZE)
    iwork = np.zeros(IWORK_SIZE, np.int64)
    return _integrate(t0, y, z, p, t_max, rtol, atol, h_max, stop_event,
                      stop_count, ev_t, ev_k, ev_y, ev_z, dt_out, out_t, out_y,
                      out_z, work, iwork)


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _integrate(t0, y, z, p, t_max, rtol, atol, h_max, stop_event, stop_count,
               ev_t, ev_k, ev_y, ev_z, dt_out, out_t, out_y, out_z, work,
               iwork):
    """:func:`integrate` with its buffers carved from ``work``/``iwork``."""
    n = N_STATE
    ne = N_EVENTS
    o = 0
    K = work[o:o + (N_STAGES + 4) * n].reshape((N_STAGES + 4, n))
    o += (N_STAGES + 4) * n
    F = work[o:o + 7 * n].reshape((7, n))
    o += 7 * n
    f = work[o:o + n]
    f_new = work[o + n:o + 2 * n]
    y_new = work[o + 2 * n:o + 3 * n]
    y_old = work[o + 3 * n:o + 4 * n]
    ybuf = work[o + 4 * n:o + 5 * n]
    ytmp = work[o + 5 * n:o + 6 * n]
    kbuf = work[o + 6 * n:o + 7 * n]
    o += 7 * n
    g_prev = work[o:o + ne]
    g_new = work[o + ne:o + 2 * ne]
    gbuf = work[o + 2 * ne:o + 3 * ne]
    roots = work[o + 3 * ne:o + 4 * ne]
    o += 4 * ne
    G = work[o:o + (N_SAMPLES + 2) * ne].reshape((N_SAMPLES + 2, ne))
    o += (N_SAMPLES + 2) * ne
    gx = work[o:o + 2 * ne].reshape((2, ne))
    o += 2 * ne
    zbuf = work[o:o + N_DISC]
    dirs = iwork[0:ne]
    fired = iwork[ne:2 * ne]
    was_active = iwork[2 * ne:3 * ne]
    gx_ok = iwork[3 * ne:3 * ne + 2]
    fresh = iwork[3 * ne + 2:4 * ne + 2]
    for k in range(ne):
        dirs[k] = 0
        fired[k] = 0
        was_active[k] = 0
        fresh[k] = 0
    cap_ev = ev_t.shape[0]
    surface_tol = max(SURFACE_TOL, 2.0 * atol)
    recording = dt_out != 0.0
    every_step = dt_out < 0.0

    t = t0
    # counters passed to helpers start as np.int64, not a literal 0: numba
    # would compile each helper for the literal type first, then again for
    # int64 once the loop's updates are typed (a compiled variant never run)
    n_events = np.int64(0)
    n_out = np.int64(0)
    n_steps = 0
    n_rhs = 0
    stops = np.int64(0)
    next_out = t0
    directions(z, p, dirs)
    _rhs_inl(t, y, z, p, f)
    _events_inl(t, y, z, p, g_prev)
    n_rhs += 1
    if recording:
        n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
        next_out = t0 + dt_out if dt_out > 0.0 else np.inf
    if t_max <= t:
        return T_MAX, 0, t, n_events, n_out, n_steps, n_rhs
    h = _initial_step(t, y, f, z, p, rtol, atol, t_max, ytmp, kbuf)
    n_rhs += 1
    h = min(h, h_max)
    h_next = h
    rejected = False
    # a start on a guard's surface (docs/models.md M15): an active event with
    # |g| <= surface_tol that moves in its firing direction (the follow-up
    # rule's test) crosses at t0: it fires there, as one group, if its
    # handler changes the state (y or z, or reports a failure); the run's
    # stop event (a stride map starts at its section, after the section's
    # group) and a marker (a handler that changes nothing) count as crossed,
    # as does every other event on its surface, whatever the sign of its
    # rounding error
    for k in range(ne):
        was_active[k] = 0
    if stop_event >= 0:
        was_active[stop_event] = 1
    fire_now = _fire_immediately(t, y, z, p, f, dirs, was_active, g_prev,
                                 fired, fresh, ybuf, gbuf, roots, surface_tol)
    if fire_now:
        fire_now = False
        for k in range(ne):
            if not fired[k]:
                continue
            for i in range(n):
                ybuf[i] = y[i]
            for i in range(z.shape[0]):
                zbuf[i] = z[i]
            changes = handle(k, t, ybuf, zbuf, p) != 0
            for i in range(n):
                if ybuf[i] != y[i]:
                    changes = True
            for i in range(z.shape[0]):
                if zbuf[i] != z[i]:
                    changes = True
            if changes:
                fire_now = True
            else:
                fired[k] = 0
    for k in range(ne):
        if (dirs[k] != 0 and not fired[k]
                and abs(g_prev[k]) <= surface_tol):
            # (a fresh one, M19, not crossed yet: _find_crossing knows it)
            g_prev[k] = 0.0
    while True:
        if fire_now:
            # --- fire the group at t, and its follow-up groups ------------
            fire_now = False
            pending = False
            for rep in range(MAX_IMMEDIATE + 1):
                code, n_events, stops, stop_hit = _fire(
                    fired, t, y, z, p, ev_t, ev_k, ev_y, ev_z, n_events,
                    stop_event, stop_count, stops)
                if recording:
                    n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
                if code > 0:
                    return (MODEL_FAILURE, code, t, min(n_events, cap_ev),
                            n_out, n_steps, n_rhs)
                if stop_hit:
                    return (STOPPED, 0, t, min(n_events, cap_ev), n_out,
                            n_steps, n_rhs)
                if n_events >= cap_ev:
                    return MAX_EVENTS, 0, t, cap_ev, n_out, n_steps, n_rhs
                for k in range(ne):
                    # fired events count as active: only events the group
                    # switched on are candidates for firing at once
                    was_active[k] = 1 if (dirs[k] != 0 or fired[k] != 0) else 0
                directions(z, p, dirs)
                _rhs_inl(t, y, z, p, f)
                n_rhs += 1
                _events_inl(t, y, z, p, g_prev)
                for k in range(ne):
                    # a fired event still armed in the same direction must
                    # not fire again on the crossing it just made
                    if fired[k] and dirs[k] != 0 and dirs[k] * g_prev[k] < 0.0:
                        g_prev[k] = 0.0
                # an event that the group switched on exactly on its surface
                # and that moves in its firing direction at once fires now
                # (e.g. a touch-down whose leg lengthens from the start lifts
                # off again)
                pending = _fire_immediately(t, y, z, p, f, dirs, was_active,
                                            g_prev, fired, fresh, ybuf, gbuf,
                                            roots, surface_tol)
                if not pending:
                    break
            if pending:
                # MAX_IMMEDIATE follow-up groups and one more is due: the
                # events chatter at this instant (status.CHATTER)
                return (CHATTER, 0, t, min(n_events, cap_ev), n_out, n_steps,
                        n_rhs)
            for k in range(ne):
                # an event the groups switched on at its surface, not moving
                # in its firing direction (M19), has not crossed yet: its
                # guard starts at 0 whatever the sign of its rounding, and its
                # first crossing is searched however shallow its dip
                if fresh[k] and dirs[k] != 0:
                    g_prev[k] = 0.0
            h = h_next
        if n_steps >= MAX_STEPS:
            return MAX_STEPS_REACHED, 0, t, n_events, n_out, n_steps, n_rhs
        if t >= t_max:
            return T_MAX, 0, t, n_events, n_out, n_steps, n_rhs
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if t_max - t <= min_step:
            # within rounding of the limit (e.g. an event just before it)
            return T_MAX, 0, t, n_events, n_out, n_steps, n_rhs
        h = min(h, h_max)
        if t + h > t_max:
            h = t_max - t
        if h < min_step:
            return STEP_TOO_SMALL, 0, t, n_events, n_out, n_steps, n_rhs
        _rk_step(t, y, f, h, z, p, K, y_new, f_new, ytmp, kbuf)
        n_rhs += N_STAGES
        err = _error_norm(y, y_new, h, K, rtol, atol)
        if not np.isfinite(err):
            # (written so that a NaN step, from a non-finite state, also ends
            # the run: every comparison with NaN is false, and rejected steps
            # are not counted, so the loop would never end)
            if not (h > min_step * 2):
                return NON_FINITE, 0, t, n_events, n_out, n_steps, n_rhs
            h *= MIN_FACTOR
            rejected = True
            continue
        if err > 1.0:
            h *= max(MIN_FACTOR, SAFETY * _inv_eighth_root(err))
            rejected = True
            continue
        if err == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * _inv_eighth_root(err))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        h_next = h * factor
        n_steps += 1
        t_new = t + h

        # --- event detection on the dense output -------------------------
        _events_inl(t_new, y_new, z, p, g_new)
        for i in range(n):
            y_old[i] = y[i]
        for k in range(ne):
            G[0, k] = g_prev[k]
            G[N_SAMPLES + 1, k] = g_new[k]
        # screen on the cubic Hermite interpolant (free: y, f at both ends);
        # the 7th-order extension is built only where an event function comes
        # near its surface, or for dense recording
        _hermite_coefficients(y, y_new, f, f_new, h, F)
        for j in range(1, N_SAMPLES + 1):
            _hermite_eval(F, y_old, j / (N_SAMPLES + 1.0), ybuf)
            _events_inl(t + h * j / (N_SAMPLES + 1.0), ybuf, z, p, gbuf)
            for k in range(ne):
                G[j, k] = gbuf[k]
        need_dense = recording and not every_step
        if not need_dense:
            need_dense = _near_surface(G, dirs)
        if need_dense:
            _dense_coefficients(t, y, y_new, f, f_new, h, z, p, K, F, ytmp,
                                kbuf)
            n_rhs += 3
            for j in range(1, N_SAMPLES + 1):
                _dense_eval(F, y_old, j / (N_SAMPLES + 1.0), ybuf)
                _events_inl(t + h * j / (N_SAMPLES + 1.0), ybuf, z, p, gbuf)
                for k in range(ne):
                    G[j, k] = gbuf[k]
        t_star = np.inf
        any_root = False
        gx_ok[0] = 0
        gx_ok[1] = 0
        for k in range(ne):
            roots[k] = np.inf
            d = dirs[k]
            if d == 0 or not need_dense:
                continue
            dd = float(d)
            th = _find_crossing(k, G, F, y_old, t, h, z, p, ybuf, gbuf, dd,
                                surface_tol, gx, gx_ok, fresh[k])
            if th >= 0.0:
                roots[k] = t + th * h
            if roots[k] < t_star:
                t_star = roots[k]
                any_root = True

        for k in range(ne):
            # an event is fresh for its first accepted step only (M19)
            fresh[k] = 0
        if not any_root:
            if recording and not every_step:
                next_out, n_out = _record_dense(F, y_old, t, h, t, t_new,
                                                dt_out, next_out, z,
                                                out_t, out_y, out_z, n_out)
            t = t_new
            for i in range(n):
                y[i] = y_new[i]
                f[i] = f_new[i]
            for k in range(ne):
                g_prev[k] = g_new[k]
            for i in range(n):
                if not np.isfinite(y[i]):
                    return NON_FINITE, 0, t, n_events, n_out, n_steps, n_rhs
            if every_step:
                n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
            h = h_next
            continue

        # --- fire the events at t_star ------------------------------------
        tol_sim = SIMULTANEOUS_TOL * max(1.0, abs(t_star))
        k_first = np.int64(0)
        for k in range(ne):
            fired[k] = roots[k] <= t_star + tol_sim
            if roots[k] == t_star:
                k_first = k
        h_star = _step_to_root(k_first, t, y_old, f, t_star - t, h, z, p, K, F,
                               y_new, f_new, ytmp, kbuf, ybuf, gbuf,
                               float(dirs[k_first]), atol)
        n_rhs += N_STAGES
        for i in range(n):
            y[i] = y_new[i]
        if recording and not every_step:
            # the dense samples before the event's polished time (not at it:
            # there the event's own stepped state is recorded, the
            # interpolant's may be 1e-8 off a fast guard's surface; nor after
            # it, from the pre-event flow, as up to the interpolant's root)
            next_out, n_out = _record_dense(F, y_old, t, h, t,
                                            np.nextafter(t + h_star, -np.inf),
                                            dt_out, next_out, z, out_t, out_y,
                                            out_z, n_out)
        t = t + h_star
        t_star = t
        # an event whose interpolated root lies just after t_star but whose
        # function has already crossed in the accurate stepped state fires
        # with the group (the two differ by the interpolant's error) — if it
        # started the step before its surface: one that sat beyond it all
        # along (a leg armed with its foot already below the ground) has not
        # crossed, whatever root it has later in the step
        _events_inl(t, y, z, p, gbuf)
        for k in range(ne):
            if (not fired[k] and roots[k] < np.inf and dirs[k] * G[0, k] < 0.0
                    and dirs[k] * gbuf[k] >= 0.0):
                fired[k] = True
        if recording:
            n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
        fire_now = True


# --- SECTION HALF ---
# The engine of one model ends here: compile.py writes the part above once per
# model, so all sections of a model (and ``integrate`` without a section) share
# its compiled code. The part below, the Poincaré maps, is written once per
# (model, section) pair into a module that imports the engine module's names.
# --- BEGIN SECTION IMPORTS ---
from gaitatlas.hybrid.no_section import (  # noqa: E402, F401
    N_REDUCED,
    section_end,
    section_start,
    section_stop,
)
# --- END SECTION IMPORTS ---


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, zr_out, info,
                 ev_t, ev_k, ev_y, ev_z):
    """The section-to-section map P(zr) (docs/models.md M4) of the section module.

    ``zr`` are the reduced section coordinates, ``cfg`` the section's
    configuration. On return ``zr_out`` holds P(zr) and ``info`` holds
    [engine status, model code, section code, stride time, n_events, n_steps,
    n_rhs, stride length]. Returns the engine status, or BAD_START when the
    section rejected the start, and sets ``info[2]`` to a section code > 0
    when the end did not match the section.
    """
    work = np.empty(WORK_SIZE)
    iwork = np.zeros(IWORK_SIZE, np.int64)
    return _poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, zr_out,
                         info, ev_t, ev_k, ev_y, ev_z, work, iwork)


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, zr_out, info,
                  ev_t, ev_k, ev_y, ev_z, work, iwork):
    base = WORK_SIZE - N_STATE - N_DISC
    y = work[base:base + N_STATE]
    z = work[base + N_STATE:base + N_STATE + N_DISC]
    info[:] = 0.0
    code = section_start(zr, p, cfg, y, z)
    if code != 0:
        info[0] = BAD_START
        info[2] = code
        return BAD_START
    stop_event, stop_count = section_stop(cfg)
    # as int64 (a section may return constants): the map and ``integrate``
    # then share one compiled ``_integrate``
    stop_event = np.int64(stop_event)
    stop_count = np.int64(stop_count)
    out_t = work[0:0]
    out_y = work[0:0].reshape((0, N_STATE))
    out_z = work[0:0].reshape((0, N_DISC))
    cap = min(max_events, ev_t.shape[0])
    status, mcode, t, n_ev, n_out, n_steps, n_rhs = _integrate(
        0.0, y, z, p, t_max, rtol, atol, np.inf, stop_event, stop_count,
        ev_t[:cap], ev_k[:cap], ev_y[:cap], ev_z[:cap], 0.0, out_t, out_y,
        out_z, work, iwork)
    info[0] = status
    info[1] = mcode
    info[3] = t
    info[4] = n_ev
    info[5] = n_steps
    info[6] = n_rhs
    if status != STOPPED:
        return status
    scode, stride = section_end(y, z, p, cfg, zr_out)
    info[2] = scode
    info[7] = stride
    return status


def packed_layout(n_cfg, cap):
    """Offsets of the buffers of :func:`poincare_map_packed`: a dict of
    name -> (array, start, shape) with array "f" (the float buffer) or "i"
    (the int buffer), and the two buffers' sizes under "sizes"."""
    lay = {}
    o = 3  # rtol, atol, t_max
    for name, shape in (("cfg", (n_cfg,)), ("info", (8,)), ("ev_t", (cap,)),
                        ("ev_y", (cap, N_STATE)), ("ev_z", (cap, N_DISC)),
                        ("work", (WORK_SIZE,))):
        lay[name] = ("f", o, shape)
        o += int(np.prod(shape))
    oi = 3  # n_cfg, cap, max_events
    for name, shape in (("ev_k", (cap,)), ("iwork", (IWORK_SIZE,))):
        lay[name] = ("i", oi, shape)
        oi += int(np.prod(shape))
    lay["sizes"] = (o, oi)
    return lay


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def poincare_map_packed(zr, p, zr_out, buf, ibuf):
    """:func:`poincare_map` with its setup in two buffers laid out by
    :func:`packed_layout` (five arguments instead of thirteen: the call from
    Python costs ~0.4 us less, and the workspace is not allocated per call).

    ``buf`` = [rtol, atol, t_max, cfg, info, ev_t, ev_y, ev_z, work] and
    ``ibuf`` = [n_cfg, cap, max_events, ev_k, iwork], where cap is the
    event log's capacity. Returns what :func:`poincare_map` returns.
    """
    nc = ibuf[0]
    cap = ibuf[1]
    o = 3
    cfg = buf[o:o + nc]
    o += nc
    info = buf[o:o + 8]
    o += 8
    ev_t = buf[o:o + cap]
    o += cap
    ev_y = buf[o:o + cap * N_STATE].reshape((cap, N_STATE))
    o += cap * N_STATE
    ev_z = buf[o:o + cap * N_DISC].reshape((cap, N_DISC))
    o += cap * N_DISC
    work = buf[o:o + WORK_SIZE]
    ev_k = ibuf[3:3 + cap]
    iwork = ibuf[3 + cap:3 + cap + IWORK_SIZE]
    return _poincare_map(zr, p, cfg, buf[0], buf[1], buf[2], ibuf[2], zr_out,
                         info, ev_t, ev_k, ev_y, ev_z, work, iwork)


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def map_jacobian(zr, p, cfg, rtol, atol, t_max, max_events, step, jac,
                 center, info):
    """Central finite-difference Jacobian of P at zr with relative step ``step``.

    jac[:, j] = (P(zr + h_j e_j) - P(zr - h_j e_j)) / (2 h_j) with
    h_j = step * max(1, |zr_j|). ``center`` receives P(zr). Returns 0, or the
    engine/section status of the first failed evaluation.
    """
    m = zr.shape[0]
    ev_t = np.empty(max_events)
    ev_k = np.empty(max_events, np.int64)
    ev_y = np.empty((max_events, N_STATE))
    ev_z = np.empty((max_events, N_DISC))
    plus = np.empty(m)
    minus = np.empty(m)
    zp = zr.copy()
    work = np.empty(WORK_SIZE)
    iwork = np.zeros(IWORK_SIZE, np.int64)
    st = _poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, center, info,
                       ev_t, ev_k, ev_y, ev_z, work, iwork)
    if st != STOPPED or info[2] != 0:
        return 1
    for j in range(m):
        hj = step * max(1.0, abs(zr[j]))
        zp[j] = zr[j] + hj
        st = _poincare_map(zp, p, cfg, rtol, atol, t_max, max_events, plus,
                           info, ev_t, ev_k, ev_y, ev_z, work, iwork)
        if st != STOPPED or info[2] != 0:
            return 2 + 2 * j
        zp[j] = zr[j] - hj
        st = _poincare_map(zp, p, cfg, rtol, atol, t_max, max_events, minus,
                           info, ev_t, ev_k, ev_y, ev_z, work, iwork)
        if st != STOPPED or info[2] != 0:
            return 3 + 2 * j
        zp[j] = zr[j]
        for i in range(m):
            jac[i, j] = (plus[i] - minus[i]) / (2.0 * hj)
    # leave info describing the central evaluation
    _poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, center, info,
                  ev_t, ev_k, ev_y, ev_z, work, iwork)
    return 0


# --- multiple shooting: fixed-mode flows between given event times ---------
@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _flow(t0, t1, y, z, p, rtol, atol, fr, n_fr, replay, work):
    """Integrate the flow of the fixed discrete state z from t0 to t1 (no
    event search); y is updated in place and the last step lands on t1.

    With ``replay`` False the steps are chosen by the error control and the
    end of each accepted step is written to ``fr`` as a fraction of
    [t0, t1] (``n_fr`` of them fit); with ``replay`` True the fractions in
    ``fr[:n_fr]`` are stepped to instead. Replaying the step sequence of a
    central evaluation makes the flow a smooth function of (t0, t1, y, p),
    so that finite differences of it are not spoilt by a step sequence that
    changes with the perturbation.

    Returns (status, number of steps); status 0, or an engine status.
    """
    n = N_STATE
    K = work[0:(N_STAGES + 4) * n].reshape((N_STAGES + 4, n))
    o = (N_STAGES + 4) * n
    f = work[o:o + n]
    f_new = work[o + n:o + 2 * n]
    y_new = work[o + 2 * n:o + 3 * n]
    ytmp = work[o + 3 * n:o + 4 * n]
    kbuf = work[o + 4 * n:o + 5 * n]
    span = t1 - t0
    if span == 0.0:
        return 0, 0
    _rhs_inl(t0, y, z, p, f)
    if (span < 0.0 or span <= 1e-9 * max(1.0, abs(t0))) and not replay:
        # an interval of negative length (two event times in the opposite
        # order to the schedule's, while Newton iterates): the smooth
        # extension of the schedule's equations integrates it backwards, in
        # equal steps of at most 0.02 (recorded for the replay); a tiny
        # interval (coinciding events) is one step
        n_back = max(1, min(int(np.ceil(-span / 0.02)), fr.shape[0]))
        t = t0
        for j in range(n_back):
            t_next = t1 if j == n_back - 1 else t0 + (j + 1.0) / n_back * span
            _rk_step(t, y, f, t_next - t, z, p, K, y_new, f_new, ytmp, kbuf)
            for i in range(n):
                y[i] = y_new[i]
                f[i] = f_new[i]
            fr[j] = (j + 1.0) / n_back
            t = t_next
        for i in range(n):
            if not np.isfinite(y[i]):
                return NON_FINITE, n_back
        return 0, n_back
    if replay:
        if n_fr == 0:
            # an interval of zero length in the recorded pass: one step
            _rk_step(t0, y, f, span, z, p, K, y_new, f_new, ytmp, kbuf)
            for i in range(n):
                y[i] = y_new[i]
            return 0, 1
        t = t0
        for j in range(n_fr):
            t_next = t1 if j == n_fr - 1 else t0 + fr[j] * span
            _rk_step(t, y, f, t_next - t, z, p, K, y_new, f_new, ytmp, kbuf)
            for i in range(n):
                y[i] = y_new[i]
                f[i] = f_new[i]
            t = t_next
        for i in range(n):
            if not np.isfinite(y[i]):
                return NON_FINITE, n_fr
        return 0, n_fr
    # a non-finite state (e.g. after a backward interval of a far-off Newton
    # iterate) gives a NaN step, which no comparison below stops: the rejected
    # steps are not counted, so the loop would never end
    for i in range(n):
        if not (np.isfinite(y[i]) and np.isfinite(f[i])):
            return NON_FINITE, 0
    h = _initial_step(t0, y, f, z, p, rtol, atol, t1, ytmp, kbuf)
    t = t0
    n_steps = 0
    rejected = False
    while True:
        if n_steps >= fr.shape[0] or n_steps >= MAX_STEPS:
            return MAX_STEPS_REACHED, n_steps
        if not np.isfinite(h):
            return NON_FINITE, n_steps
        last = t + h >= t1 or t1 - (t + h) <= 1e-12 * span
        if last:
            h = t1 - t
        if h <= 0.0 or h < 10.0 * abs(np.nextafter(t, np.inf) - t):
            return STEP_TOO_SMALL, n_steps
        _rk_step(t, y, f, h, z, p, K, y_new, f_new, ytmp, kbuf)
        err = _error_norm(y, y_new, h, K, rtol, atol)
        if not np.isfinite(err):
            h *= MIN_FACTOR
            rejected = True
            continue
        if err > 1.0:
            h *= max(MIN_FACTOR, SAFETY * _inv_eighth_root(err))
            rejected = True
            continue
        factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * _inv_eighth_root(err))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        for i in range(n):
            y[i] = y_new[i]
            f[i] = f_new[i]
        t = t1 if last else t + h
        fr[n_steps] = (t - t0) / span
        n_steps += 1
        if last:
            return 0, n_steps
        h *= factor


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def shoot(zr, p, cfg, times, kinds, rtol, atol, replay, fr, fr_n, zr_out,
          guards, ev_y, ev_z, info):
    """One multiple-shooting pass (docs/models.md S5, every model): from the
    section state ``zr`` integrate in fixed modes to each of the event
    ``times`` in the order given (an interval of negative length is
    integrated backwards: the smooth extension of one event order's
    equations), where ``guards[i]`` receives event ``kinds[i]``'s
    function just before its handler is applied; after the last event the
    section packs ``zr_out``. ``ev_y``/``ev_z`` receive the state after
    each event.

    ``fr`` (fractions of each interval's steps, see :func:`_flow`) and
    ``fr_n`` (their count per interval, one more interval than events: the
    last is unused) are written by an adaptive pass and read by a
    ``replay`` pass. ``info`` = [status, model code, section code, end time,
    index of the failing interval, steps, 0, stride length]. Returns the
    engine status (STOPPED when the pass reached the section).
    """
    work = np.empty(WORK_SIZE)
    gbuf = np.empty(N_EVENTS)
    y = np.empty(N_STATE)
    z = np.empty(N_DISC)
    info[:] = 0.0
    code = section_start(zr, p, cfg, y, z)
    if code != 0:
        info[0] = BAD_START
        info[2] = code
        return BAD_START
    m = times.shape[0]
    per = fr.shape[0] // (m + 1)
    t = 0.0
    n_steps = 0
    for i in range(m):
        seg = fr[i * per:(i + 1) * per]
        st, ns = _flow(t, times[i], y, z, p, rtol, atol, seg, fr_n[i], replay, work)
        n_steps += ns
        if not replay:
            fr_n[i] = ns
        if st != 0:
            info[0] = st
            info[4] = i
            return st
        t = times[i]
        _events_inl(t, y, z, p, gbuf)
        k = kinds[i]
        guards[i] = gbuf[k]
        code = handle(k, t, y, z, p)
        if code == 0:
            gd = group_done(t, y, z, p)
            code = gd if gd > 0 else 0
        for j in range(N_STATE):
            ev_y[i, j] = y[j]
        for j in range(N_DISC):
            ev_z[i, j] = z[j]
        if code != 0:
            info[0] = MODEL_FAILURE
            info[1] = code
            info[4] = i
            return MODEL_FAILURE
    scode, stride = section_end(y, z, p, cfg, zr_out)
    info[0] = STOPPED
    info[2] = scode
    info[3] = t
    info[5] = n_steps
    info[7] = stride
    return STOPPED
