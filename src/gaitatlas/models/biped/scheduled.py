"""Symmetric biped gaits with the touch-down time as an unknown (scheduled touch-down).

The event-driven Poincaré maps (``gaits.poincare``) let a swing leg land at the
first downward ground crossing of its foot after it was armed (docs/models.md B4,
B6). The literature on this model (Gan et al. 2018) writes a gait instead as a
boundary-value problem whose event times are unknowns: the swing foot may pass
through the ground anywhere (the leg has no knee) and lands where the gait
says, at any ground crossing. The two descriptions share most gaits, but a
branch of the second one continues where the first one breaks at a graze, and
some gaits exist only in the second: the branch of grounded running whose
flight phase vanishes at low speed is one (docs/atlas.md).

:class:`ScheduledStride` is that formulation for the half-stride-symmetric
gaits with one contact per leg and stride: running (a flight phase in each
half stride) and grounded running / walking (a double-support phase instead).
Unknowns (units: √(g l0), rad, rad per √(l0/g), √(l0/g))::

    u = (ẋ, ẏ, α_r, α_l, α̇_l, τ, σ)

at the right touch-down (x = 0, y = cos α_r, the right foot at sin α_r):
τ is the time of the next left touch-down (the half stride) and σ the signed
double-support time: the right leg lifts off at τ + σ, so σ < 0 is a flight of
length −σ before the left touch-down and σ > 0 a double support of length σ
after it. By the half-stride symmetry the left leg, for σ > 0, is in stance at
the start (its foot at y tan α_l, docs/models.md B7) and lifts off at σ; α̇_l is then
the stance-kinematic value, fixed by its own periodicity equation. Lift-offs
are the engine's events (B5); the left touch-down is placed at τ (B4 handler)
and the foot height there is an equation. The residual (7 equations, one of
them redundant by energy conservation, M5)::

    G(u) = (P(u) − (ẋ, ẏ, α_r, α_l, α̇_l),  y(τ) − cos α_l(τ),  σ − σ_measured)

with P the relabelled state at τ (M6) and σ_measured the right lift-off time
minus τ (integrated on past τ with both legs in stance when it lifts off later).
σ = 0 is where the flight phase vanishes; G is continuous there.

A solution is a physical gait only where each landing leg is loaded, i.e.
the leg would shorten at its touch-down (y ẏ < ẋ sin α); :meth:`check` names
the first violation. A landing whose foot rises through the ground level (it
passed below it in swing) is allowed, as in the boundary-value formulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from gaitatlas.continuation.problem import EvaluationFailure
from gaitatlas.models.biped.classes import walking_class
from gaitatlas.gaits.metrics import stance_humps
from gaitatlas.hybrid.compile import load_kernel
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import check_tolerances
from gaitatlas.hybrid.status import ENGINE_REASONS, MODEL_FAILURE, STOPPED, T_MAX
from gaitatlas.models import biped as B

#: the pattern name of scheduled-touch-down branches in an atlas
SCHEDULED_PATTERN = "symmetric-scheduled-touchdown"
NOT_LOADED = "the landing leg is not loaded at touch-down (it would lengthen at once)"
KEYS = ("xd", "yd", "alpha_r", "alpha_l", "alphad_l", "t_touchdown", "double_support")
#: the longest stance after the half stride searched for the right lift-off (√(l0/g))
POST_STANCE_MAX = 5.0


@dataclass(frozen=True)
class ScheduledPoint:
    """Metrics of one solution (units: docs/models.md §0)."""

    state: dict
    energy: float
    speed: float
    stride_time: float
    stride_length: float
    flight: float            # fraction of the stride with no leg on the ground
    double: float            # fraction with both legs on the ground
    force_mid_single: float  # vertical GRF (M g) in the middle of single support
    humps: int               # humps of one leg's vertical GRF
    swing_oscillations: int  # half the reversals of a swing leg's α̇, rounded up
    gait_class: str
    footfalls: list
    ground_passes: int       # ground-level crossings of a swing foot inside its swing
    landing_foot_rate: float  # d/dt of the landing foot's height just before touch-down (> 0: from below)
    loading_margin: float     # ẋ sin α_r − y ẏ at touch-down (> 0: the landing leg is loaded)


class ScheduledStride:
    """The scheduled-touch-down half stride of the ``biped`` (module docstring).

    ``params``: ``k_leg``, ``omega_swing`` (defaults of docs/models.md §2);
    ``rtol``/``atol``: the DOP853 engine's tolerances.
    """

    keys = KEYS

    def __init__(self, params: Mapping[str, float] | None = None, *, rtol: float = 1e-11,
                 atol: float = 1e-11):
        check_tolerances(rtol, atol)
        self.p = B.SPEC.params(params)
        self.k = float(self.p[B.K_LEG])
        self.rtol, self.atol = float(rtol), float(atol)
        # the engine of the model's dynamics module, the one its Poincaré maps
        # run (the package re-exports it, but under the package's name a
        # second copy of the whole engine would be compiled)
        self.kernel = load_kernel(B.SPEC.module, None)
        cap = 64
        self._ev = (np.empty(cap), np.empty(cap, np.int64), np.empty((cap, B.N_STATE)),
                    np.empty((cap, B.N_DISC)))

    # -- integration ----------------------------------------------------------
    def _run(self, y, z, t0, t1, stop=-1, dt_out=np.inf, n_out=4):
        out_t = np.empty(n_out)
        out_y = np.empty((n_out, B.N_STATE))
        out_z = np.empty((n_out, B.N_DISC))
        ev_t, ev_k, ev_y, ev_z = self._ev
        st, code, t, n, n_rec, *_ = self.kernel.integrate(
            float(t0), y, z, self.p, float(t1), self.rtol, self.atol, np.inf, stop, 1,
            ev_t, ev_k, ev_y, ev_z, dt_out, out_t, out_y, out_z)
        events = [(float(ev_t[i]), int(ev_k[i])) for i in range(n)]
        return st, code, t, events, (out_t[:n_rec], out_y[:n_rec], out_z[:n_rec])

    @staticmethod
    def _rate(i, y, z):
        dx = z[B.FOOT + i] - y[B.X]
        return (-y[B.XD] * y[B.Y] - dx * y[B.YD]) / (dx * dx + y[B.Y] ** 2)

    def start(self, u) -> tuple[np.ndarray, np.ndarray]:
        """Engine state (y, z) at the right touch-down; both legs may not land by event."""
        xd, yd, ar, al, ald, tau, sig = (float(v) for v in u)
        y = np.zeros(B.N_STATE)
        z = np.zeros(B.N_DISC)
        y[B.Y], y[B.XD], y[B.YD] = np.cos(ar), xd, yd
        y[B.AL], y[B.AR], y[B.ALD] = al, ar, ald
        z[B.LOCK] = z[B.LOCK + 1] = 1.0          # a lifted leg lands only at its scheduled time
        z[B.PHASE + 1] = B.STANCE
        z[B.FOOT + 1] = np.sin(ar)
        y[B.ARD] = self._rate(1, y, z)
        # the left leg is in stance when the right one lifts off after the half
        # stride (σ > 0) and its leg is compressed; at rest length it lifts off now
        if sig > 0 and y[B.Y] < np.cos(al):
            z[B.PHASE] = B.STANCE
            z[B.FOOT] = y[B.Y] * np.tan(al)
            y[B.ALD] = self._rate(0, y, z)
        else:
            z[B.PHASE] = B.LOCKED
        return y, z

    def _land_left(self, y, z):
        z[B.PHASE] = B.STANCE
        z[B.FOOT] = y[B.X] + np.sin(y[B.AL])
        y[B.ALD] = self._rate(0, y, z)

    def _to_touchdown(self, u, dt_out=np.inf, n_out=4):
        """Engine state (y, z) at the left touch-down time τ, just before the
        landing, the events on the way and the samples every ``dt_out``."""
        tau = float(u[5])
        if not (tau > 0 and np.isfinite(tau)):
            raise EvaluationFailure(f"t_touchdown={tau:g} must be > 0")
        y, z = self.start(u)
        st, code, t, events, samples = self._run(y, z, 0.0, tau, dt_out=dt_out, n_out=n_out)
        if st != T_MAX:
            raise EvaluationFailure(self._reason(st, code))
        if z[B.PHASE] == B.STANCE:
            raise EvaluationFailure("the left leg is still in stance at its touch-down time")
        return y, z, events, samples

    def _half_stride(self, u):
        """The state at τ (before the landing) and the measured σ: the right
        lift-off time minus τ, integrated on past τ with both legs in stance
        when the right leg lifts off later."""
        tau = float(u[5])
        end, zend, events, _ = self._to_touchdown(u)
        if zend[B.PHASE + 1] == B.STANCE:
            y2, z2 = end.copy(), zend.copy()
            self._land_left(y2, z2)
            dx = z2[B.FOOT + 1] - y2[B.X]
            if (abs(np.hypot(dx, y2[B.Y]) - 1.0) <= max(1e-12, 2.0 * self.atol)
                    and y2[B.Y] * y2[B.YD] - dx * y2[B.XD] > 0.0):
                # the right leg at rest length and lengthening at τ: it lifts off
                # there (σ = 0); a run from τ would count its stop event, on its
                # surface at the start, as crossed (docs/models.md M15)
                return end, 0.0
            st2, code2, t2, _, _ = self._run(y2, z2, tau, tau + POST_STANCE_MAX, stop=B.LIFTOFF_R)
            if st2 != STOPPED:
                raise EvaluationFailure(self._reason(st2, code2) + " (after the left touch-down)")
            sigma = t2 - tau
        else:
            sigma = [te for te, k in events if k == B.LIFTOFF_R][0] - tau
        return end, sigma

    @staticmethod
    def _reason(st, code):
        return B.SPEC.failure_reason(code) if st == MODEL_FAILURE else ENGINE_REASONS[st]

    # -- the equations --------------------------------------------------------
    def residual(self, u) -> np.ndarray:
        """G(u), 7 numbers (see the module docstring); raises
        :class:`~gaitatlas.continuation.EvaluationFailure` where the stride
        cannot be integrated (a fall, full compression, ...)."""
        u = np.asarray(u, float)
        end, sigma = self._half_stride(u)
        return np.array([
            end[B.XD] - u[0], end[B.YD] - u[1], end[B.AL] - u[2], end[B.AR] - u[3],
            end[B.ARD] - u[4], end[B.Y] - np.cos(end[B.AL]), u[6] - sigma])

    def energy(self, u) -> float:
        """Total energy (M g l0) at the right touch-down (docs/models.md §1)."""
        xd, yd, ar, al = (float(v) for v in u[:4])
        e = 0.5 * (xd * xd + yd * yd) + np.cos(ar)
        y, z = self.start(u)
        if z[B.PHASE] == B.STANCE:
            e += 0.5 * self.k * (1.0 - np.cos(ar) / np.cos(al)) ** 2
        return float(e)

    def loading_margin(self, u) -> float:
        """ẋ sin α_r − y ẏ at the right touch-down: minus half the rate of
        change of l² of the landing leg (√(g l0) l0). Positive: the leg shortens
        from the first instant, so the landing loads it (B4). By the half-stride
        symmetry the left touch-down has the same value."""
        xd, yd, ar = (float(v) for v in u[:3])
        return float(xd * np.sin(ar) - np.cos(ar) * yd)

    @staticmethod
    def _foot_rate(end) -> float:
        """d/dt of the left foot's height y − cos α_l in the state ``end`` at τ."""
        return float(end[B.YD] + np.sin(end[B.AL]) * end[B.ALD])

    def landing_foot_rate(self, u) -> float:
        """d/dt of the landing foot's height just before touch-down (√(g l0)):
        < 0 the foot comes down onto the ground (docs/models.md B4), > 0 it rises
        through the ground level after passing below it, 0 a graze."""
        return self._foot_rate(self._to_touchdown(np.asarray(u, float))[0])

    def check(self, u) -> str | None:
        """None for a physical gait, else why not: each touch-down must load its
        leg (the leg shortens from the first instant)."""
        if not self.loading_margin(u) > 0.0:
            return NOT_LOADED
        return None

    def as_dict(self, u) -> dict:
        return {k: float(v) for k, v in zip(KEYS, u)}

    # -- metrics --------------------------------------------------------------
    def metrics(self, u, samples: int = 400) -> ScheduledPoint:
        """Footfalls, support fractions, vertical GRF shape and gait class of
        the full stride (two half strides) of the solution ``u``."""
        u = np.asarray(u, float)
        tau, sig = float(u[5]), float(u[6])
        y, _, _, (t, ys, zs) = self._to_touchdown(u, dt_out=tau / samples, n_out=samples + 64)
        x_end = float(y[B.X])
        T = 2.0 * tau
        grf_r = np.array([self._vertical(i=1, y=yy, z=zz) for yy, zz in zip(ys, zs)])
        grf_l = np.array([self._vertical(i=0, y=yy, z=zz) for yy, zz in zip(ys, zs)])
        total = grf_r + grf_l
        single = (grf_r > 0) ^ (grf_l > 0)
        if single.any():
            idx = np.flatnonzero(single)
            mid = idx[len(idx) // 2]
            f_mid = float(total[mid])
        else:
            f_mid = float("nan")
        # one leg's force over its whole stance: the right leg from 0 to τ + σ;
        # for σ > 0 its part after τ is the left leg's part before σ (symmetry)
        if sig > 0:
            leg = np.concatenate([grf_r[t < tau], grf_l[(t > 0) & (t <= sig)]])
        else:
            leg = grf_r[t <= tau + sig]
        humps = stance_humps(leg, float(leg.max()) if leg.size else 0.0)
        lo_r = (tau + sig) % T
        feet = [{"leg": "r", "touchdown": 0.0, "liftoff": lo_r},
                {"leg": "l", "touchdown": tau, "liftoff": (tau + tau + sig) % T}]
        flight = max(-sig, 0.0) / tau
        double = max(sig, 0.0) / tau
        gait = "running" if sig < 0 else walking_class(humps, f_mid)
        # one swing: the right leg's after its lift-off in this half stride,
        # then (relabelled) the left leg's: its ground-level crossings and the
        # reversals of its angular velocity
        heights, rates = [], []
        for i in (1, 0):
            swing = zs[:, B.PHASE + i] != B.STANCE
            heights.append(ys[swing, B.Y] - np.cos(ys[swing, B.AL + i]))
            rates.append(ys[swing, B.ALD + i][1:-1])
        h = np.concatenate(heights)
        h = h[np.abs(h) > 1e-7]
        passes = int(np.count_nonzero(np.diff(np.sign(h)) != 0))
        w = np.concatenate(rates)
        w = w[np.abs(w) > 1e-9]
        reversals = int(np.count_nonzero(np.diff(np.sign(w)) != 0))
        return ScheduledPoint(
            state=self.as_dict(u), energy=self.energy(u), speed=x_end / tau, stride_time=T,
            stride_length=2.0 * x_end, flight=flight, double=double, force_mid_single=f_mid,
            humps=humps, swing_oscillations=int(np.ceil(reversals / 2)), gait_class=gait,
            footfalls=feet, ground_passes=passes,
            landing_foot_rate=self._foot_rate(y), loading_margin=self.loading_margin(u))

    def _vertical(self, i, y, z):
        if z[B.PHASE + i] != B.STANCE:
            return 0.0
        dx = z[B.FOOT + i] - y[B.X]
        l = np.hypot(dx, y[B.Y])
        return max(self.k * (1.0 - l) * y[B.Y] / l, 0.0)

    def from_section(self, pattern: str, point: Mapping) -> np.ndarray:
        """``u`` of an atlas point (``Atlas.points``) of the single-stance or
        the single/double-stance pattern with one contact per leg."""
        s, T = point["state"], float(point["stride_time"]) / 2.0
        right = [f for f in point["footfalls"] if f["leg"] == "r"]
        if len(right) != 1:
            raise ParameterError("from_section: the gait must have one contact per leg and stride")
        sig = float(right[0]["liftoff"]) - T
        if pattern == "symmetric-single-stance":
            ald = s["alphad_l"]
        elif pattern == "symmetric-single-double-stance":
            y0 = np.cos(s["alpha_r"])
            sl = y0 * np.tan(s["alpha_l"])
            ald = (-s["xd"] * y0 - sl * s["yd"]) / (sl * sl + y0 * y0)
        else:
            raise ParameterError(f"from_section: pattern {pattern!r} is not symmetric with one contact per leg")
        return np.array([s["xd"], s["yd"], s["alpha_r"], s["alpha_l"], ald, T, sig])


def monodromy(stride: ScheduledStride, u, step: float = 1e-6) -> np.ndarray:
    """Jacobian (5 × 5) of the physical half-stride map z ↦ P(z) at the gait
    ``u``, z = (ẋ, ẏ, α_r, α_l, α̇_l): the left touch-down time of each
    perturbed start is the root of the foot height near τ (Newton), the start's
    contact configuration is that of ``u``. Its eigenvalues are the Floquet
    multipliers of the half stride (one is +1, the family; for σ > 0 one is 0:
    α̇_l of a stance leg is not free)."""
    u = np.asarray(u, float)

    def image(z):
        tau = float(u[5])
        for _ in range(20):
            end = stride._to_touchdown(np.concatenate([z, [tau, u[6]]]))[0]
            h = end[B.Y] - np.cos(end[B.AL])
            dh = stride._foot_rate(end)
            if abs(h) < 1e-13 or dh == 0:
                break
            tau -= h / dh
        else:
            end = stride._to_touchdown(np.concatenate([z, [tau, u[6]]]))[0]
        return np.array([end[B.XD], end[B.YD], end[B.AL], end[B.AR], end[B.ARD]])

    z0 = u[:5]
    cols = []
    for j in range(5):
        dz = np.zeros(5)
        dz[j] = step * max(1.0, abs(z0[j]))
        cols.append((image(z0 + dz) - image(z0 - dz)) / (2 * dz[j]))
    return np.column_stack(cols)


def simulate(stride: ScheduledStride, u, strides: int = 1, dt_out: float = 0.01):
    """A :class:`~gaitatlas.hybrid.trajectory.Trajectory` of ``strides`` full
    strides of the gait ``u`` (each leg landing at its scheduled time, the
    lift-offs the engine's events), samples every ``dt_out`` (√(l0/g)) plus the
    states just before and after every event; ``outcome.ok`` when all strides
    were integrated."""
    from gaitatlas.hybrid.status import Outcome
    from gaitatlas.hybrid.trajectory import Event, Trajectory

    if not (isinstance(strides, int) and strides >= 1):
        raise ParameterError(f"strides={strides!r} must be an integer >= 1")
    if not (dt_out > 0 and np.isfinite(dt_out)):
        raise ParameterError(f"dt_out={dt_out!r} must be > 0")
    u = np.asarray(u, float)
    tau = float(u[5])
    y, z = stride.start(u)
    ts, ys, zs, events = [np.array([0.0])], [y[None].copy()], [z[None].copy()], []
    n_cap = int(np.ceil(tau / dt_out)) + 70
    t = 0.0
    ok, reason = True, "reached the terminal event"
    for half in range(2 * strides):
        landing = half % 2 == 0  # 0: the left leg lands at the end of this half, 1: the right
        st, code, t_end, evs, (tt, yy, zz) = stride._run(y, z, t, t + tau, dt_out=dt_out, n_out=n_cap)
        ts.append(tt)
        ys.append(yy)
        zs.append(zz)
        ev_t, ev_k, ev_y, ev_z = stride._ev
        events += [Event(float(ev_t[i]), int(ev_k[i]), B.SPEC.event_names[int(ev_k[i])], ev_y[i].copy(),
                         ev_z[i].copy()) for i in range(len(evs))]
        if st != T_MAX:
            ok, reason = False, stride._reason(st, code)
            break
        t = t + tau
        i = 0 if landing else 1
        ts.append(np.array([t]))
        ys.append(y[None].copy())
        zs.append(z[None].copy())
        z[B.PHASE + i] = B.STANCE
        z[B.FOOT + i] = y[B.X] + np.sin(y[B.AL + i])
        y[B.ALD + i] = stride._rate(i, y, z)
        events.append(Event(t, B.TOUCHDOWN_L + i, B.SPEC.event_names[B.TOUCHDOWN_L + i], y.copy(), z.copy()))
        ts.append(np.array([t]))
        ys.append(y[None].copy())
        zs.append(z[None].copy())
    outcome = Outcome(STOPPED if ok else T_MAX, reason)
    return Trajectory(t=np.concatenate(ts), y=np.concatenate(ys), z=np.concatenate(zs), events=events,
                      outcome=outcome, state_names=B.SPEC.state_names, discrete_names=B.SPEC.discrete_names)


class ScheduledGait:
    """A stored scheduled-touch-down gait, with the ``simulate``/``pmap``
    interface the figures use (:func:`gaitatlas.viz.atlas.point_gait`)."""

    def __init__(self, params: Mapping[str, float] | None, state: Mapping[str, float]):
        self.stride = ScheduledStride(params)
        self.u = np.array([float(state[k]) for k in KEYS])
        self.pmap = _Spec(B.SPEC, self.stride.p)

    def simulate(self, strides: int = 1, dt_out: float = 0.01):
        return simulate(self.stride, self.u, strides, dt_out)


@dataclass(frozen=True)
class _Spec:
    spec: object
    p: np.ndarray
