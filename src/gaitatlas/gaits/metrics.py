"""Gait metrics over one full stride: speed, timing, footfalls, GRF shape.

Units: time in sqrt(l0/g), length in l0, speed in sqrt(g l0), force in M g,
energy in M g l0 (docs/models.md §0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks

from gaitatlas.hybrid.compile import load_samplers
from gaitatlas.hybrid.status import Outcome

from .classify import periodic_runs
from .iterated import base_of, maps_per_period, period_of
from .poincare import MapFailure, PoincareMap
from .stride import stride_trajectory

HUMP_PROMINENCE = 0.01  # of the leg's peak vertical force


@dataclass(frozen=True)
class Footfall:
    """One stance interval of a leg within the stride, times in [0, T).

    ``liftoff < touchdown`` means the stance wraps around the stride's start.
    """

    leg: str
    touchdown: float
    liftoff: float

    def duration(self, stride_time: float) -> float:
        return (self.liftoff - self.touchdown) % stride_time or (
            stride_time if self.liftoff == self.touchdown else 0.0)


@dataclass(frozen=True)
class GaitMetrics:
    stride_time: float
    stride_length: float
    speed: float
    energy: float
    footfalls: tuple[Footfall, ...]
    duty_factors: dict[str, float]
    phase: np.ndarray                 # normalised stride time grid t/T
    vertical_grf: dict[str, np.ndarray]  # per leg on ``phase``
    humps: dict[str, int]
    mean_vertical_grf: float          # stride mean of the total vertical GRF (= 1)
    energy_drift: float               # max |E(t) - E(0)| / |E(0)| over the dense samples
    swing_reversals: dict[str, int] = None  # sign changes of α̇ in the leg's busiest swing phase


def _most_swing_reversals(rate: np.ndarray, swing: np.ndarray) -> int:
    """The largest number of sign changes of the angular rate within one swing
    phase of a stride (samples ``rate``, mask ``swing``). Counted per phase,
    not per stride, so that a gait whose stride holds two swing phases of a leg
    (hopping seen through a half-stride map) gets the same count as the same
    gait with one; a phase cut by the stride's end is joined to its start."""
    sgn = np.sign(rate)
    flips = sgn[1:] * sgn[:-1] < 0           # between samples i and i + 1
    counts = [int(np.count_nonzero(flips[r[:-1][np.diff(r) == 1]])) for r in periodic_runs(swing)]
    return max(counts, default=0)


def _legs(pmap: PoincareMap) -> tuple[str, ...]:
    return tuple(n[len("phase_"):] for n in pmap.spec.discrete_names if n.startswith("phase_"))


def _segments(t: np.ndarray) -> list[slice]:
    """Index ranges between repeated time samples (the event points).

    A dense sample that falls within rounding of an event time (1e-9 of the
    time scale) also ends a range: Simpson's rule across a spacing of 1e-14
    next to one of 1e-4 is wrong by 1e-4 of the impulse (seen on a gallop)."""
    cuts = np.flatnonzero(np.diff(t) <= 1e-9 * max(1.0, float(np.max(np.abs(t))))) + 1
    bounds = np.concatenate([[0], cuts, [t.size]])
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b - a >= 2]


def simpson(y: np.ndarray, x: np.ndarray) -> float:
    """Composite Simpson's rule of samples ``y`` at increasing ``x`` (at least
    two): scipy's ``scipy.integrate.simpson`` for 1-D samples (parabolas
    through pairs of unequal intervals; for an even number of samples the last
    interval by Cartwright's correction, two samples by the trapezoid), in a
    few numpy operations instead of scipy's general code (a test compares the
    two)."""
    n = y.size
    if n == 2:
        return float(0.5 * (x[1] - x[0]) * (y[1] + y[0]))
    h = np.diff(x)
    m = n if n % 2 else n - 1              # the samples the basic rule covers
    h0, h1 = h[0:m - 1:2], h[1:m - 1:2]
    hsum = h0 + h1
    h0divh1 = h0 / h1
    total = float(np.sum(hsum / 6.0 * (y[0:m - 2:2] * (2.0 - 1.0 / h0divh1)
                                       + y[1:m - 1:2] * (hsum * (hsum / (h0 * h1)))
                                       + y[2:m:2] * (2.0 - h0divh1))))
    if n % 2 == 0:
        a, b = h[-2], h[-1]
        alpha = (2 * b ** 2 + 3 * a * b) / (6 * (b + a))
        beta = (b ** 2 + 3.0 * a * b) / (6 * a)
        eta = b ** 3 / (6 * a * (a + b))
        total += float(alpha * y[-1] + beta * y[-2] - eta * y[-3])
    return total


def energy_and_grf(pmap: PoincareMap, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The model's energy (M g l0) and each leg's vertical GRF (M g; the
    model's ``vertical_grf``) at the rows of full states ``y``, discrete
    states ``z``: one compiled loop over the samples
    (:func:`gaitatlas.hybrid.compile.load_samplers`), bitwise the values of
    the model's functions called one sample at a time."""
    legs = _legs(pmap)
    y = np.ascontiguousarray(y, dtype=float)
    z = np.ascontiguousarray(z, dtype=float)
    energies = np.zeros(y.shape[0])
    grf = np.zeros((y.shape[0], len(legs)))
    load_samplers(pmap.spec.module).sample_energy_grf(y, z, pmap.p, energies, grf)
    return energies, grf


#: the value of a leg's discrete ``phase_<leg>`` in stance (every model's phase coding)
STANCE_CODE = 2.0


def _footfalls(legs, traj, T) -> list[Footfall]:
    """Every stance of each leg over the stride ``traj`` (period ``T``), read
    from the leg's discrete phase (docs/models.md M30): a stance starts wherever
    ``phase_<leg>`` becomes stance and ends wherever it leaves stance, whatever
    changed it — the leg's own touch-down or lift-off, another leg's touch-down
    that places it (within the contact tolerance, B7), the state a
    (half-)stride map starts from. The phase is read off the recorded rows,
    which hold the discrete state on both sides of every event and at each
    map's start; a touch-down that leaves the phase as it was (a graze) starts
    nothing. The stride is a cycle (its end's state is its start's): a stance
    still on at the end goes on into the start (``liftoff < touchdown``), and
    one that starts at the end (the section's touch-down) starts at 0. Each
    leg's stances in the order of their touch-downs."""
    tol = 1e-12 * max(1.0, T)
    t = np.append(traj.t, T)
    out = []
    for leg in legs:
        col = traj.discrete_names.index(f"phase_{leg}")
        on = traj.z[:, col] == STANCE_CODE
        on = np.append(on, on[0])                # the cycle: the start again at T
        change = np.flatnonzero(on[1:] != on[:-1]) + 1
        if change.size == 0:
            if on[0]:
                out.append(Footfall(leg, 0.0, 0.0))  # in stance all stride (Footfall.duration: T)
            continue
        trans = [(float(t[i]), bool(on[i])) for i in change]   # (time, a stance starts)
        if not trans[0][1]:   # in stance at the start: its lift-off closes the last stance
            trans = trans[1:] + trans[:1]
        mine = []
        for (td, _), (lo, _) in zip(trans[0::2], trans[1::2]):
            td = 0.0 if td >= T - tol else td
            if td != lo:      # (a touch-down and a lift-off at one instant: no stance)
                mine.append(Footfall(leg, td, lo))
        out += sorted(mine, key=lambda f: f.touchdown)
    return out


def stance_humps(seg: np.ndarray, peak: float) -> int:
    """Local maxima of one stance's vertical GRF samples ``seg`` whose
    prominence exceeds HUMP_PROMINENCE of ``peak`` (the leg's peak force)."""
    if seg.size < 3 or peak <= 0:
        return 0
    pk, _ = find_peaks(np.concatenate([[0.0], seg, [0.0]]), prominence=HUMP_PROMINENCE * peak)
    return len(pk)


def _count_humps(t, g, stances) -> int:
    """Most humps (:func:`stance_humps`) of the vertical GRF in any one stance of the leg."""
    peak = float(g.max()) if g.size else 0.0
    best = 0
    for f in stances:
        if f.liftoff > f.touchdown:
            sel = (t >= f.touchdown) & (t <= f.liftoff)
            seg = g[sel]
        else:  # wraps around the stride start: [td, T) then [0, lo]
            seg = np.concatenate([g[t >= f.touchdown], g[t <= f.liftoff]])
        best = max(best, stance_humps(seg, peak))
    return best


#: strides shorter than this (√(l0/g)) are degenerate fixed points, not gaits
MIN_STRIDE_TIME = 1e-6


def _strides(pmap: PoincareMap, n_maps: int) -> float:
    """The number of full strides of ``n_maps`` applications of the one-map ``pmap``."""
    return n_maps / (2 if pmap.pattern.half_stride else 1)


def gait_metrics(pmap: PoincareMap, z, n_grf: int = 101, samples_per_stride: int = 8000) -> GaitMetrics:
    """Metrics of the (periodic) gait through section state z over one full stride.

    For a gait of period n (``pmap`` an :class:`~gaitatlas.gaits.iterated.IteratedMap`)
    the "stride" is its whole period, :func:`~gaitatlas.gaits.iterated.maps_per_period`
    maps: stride time and length are summed over it, the speed is their
    ratio and the footfalls (every stance of each leg) are times in [0, T)
    of that period, T = ``stride_time``."""
    z = np.asarray(z, float)
    r = pmap(z)
    if not r.outcome.ok:
        raise MapFailure(r.outcome)
    n_maps = maps_per_period(pmap)
    T_est = r.time * n_maps / period_of(pmap)
    base = base_of(pmap)
    if not T_est > MIN_STRIDE_TIME:
        # a fixed point of the map that takes no time (e.g. a leg lifting off and
        # landing again at once) is not a gait
        raise MapFailure(Outcome(r.outcome.status, f"the stride takes no time ({T_est:.1e}): not a gait",
                                 r.outcome.model_code, r.outcome.section_code))
    traj = stride_trajectory(base, z, dt_out=T_est / (samples_per_stride * _strides(base, n_maps)),
                              maps=n_maps, first=r if base is pmap else None)
    pmap = base
    if not traj.outcome.ok:
        raise MapFailure(traj.outcome)
    T = traj.t_end
    L = float(traj.state("x")[-1])
    legs = _legs(pmap)
    energies, grf = energy_and_grf(pmap, traj.y, traj.z)
    # Simpson's rule on each smooth piece between events
    total = grf.sum(axis=1)
    impulse = sum(simpson(total[s], traj.t[s]) for s in _segments(traj.t))
    feet = _footfalls(legs, traj, T)
    duty = {leg: sum(f.duration(T) for f in feet if f.leg == leg) / T for leg in legs}
    phase = np.linspace(0.0, 1.0, n_grf)
    # for duplicate times (events) np.interp uses the later sample; use the
    # mean of the two one-sided values only at exact event phases
    tn = traj.t / T
    curves = {leg: np.interp(phase, tn, grf[:, i]) for i, leg in enumerate(legs)}
    humps = {leg: _count_humps(traj.t, grf[:, i], [f for f in feet if f.leg == leg])
             for i, leg in enumerate(legs)}
    e0 = energies[0]
    reversals = {}
    for leg in legs:
        if f"alphad_{leg}" not in traj.state_names:
            continue
        reversals[leg] = _most_swing_reversals(traj.state(f"alphad_{leg}"),
                                               traj.discrete(f"phase_{leg}") != 2.0)
    return GaitMetrics(
        stride_time=T, stride_length=L, speed=L / T, energy=float(e0),
        footfalls=tuple(feet), duty_factors=duty, phase=phase, vertical_grf=curves,
        humps=humps, mean_vertical_grf=float(impulse / T),
        energy_drift=float(np.max(np.abs(energies - e0)) / abs(e0)),
        swing_reversals=reversals,
    )


@dataclass(frozen=True)
class StrideExcursions:
    """How far each continuous state moves over one full stride.

    ``state_ranges``: {state: (min, max)} over the dense samples of the stride
    and the states on both sides of every event (angles in rad, lengths in l0,
    velocities in sqrt(g l0), swing timers in sqrt(l0/g); ``x`` runs from 0 to
    the stride length). ``velocity_variability``: the standard deviation of ẋ
    over the stride, weighted by time, sqrt((1/T) ∫ (ẋ − v̄)² dt) with v̄ =
    (1/T) ∫ ẋ dt (trapezoid rule on each piece between events; sqrt(g l0));
    None for a model without a state ``xd``.
    """

    state_ranges: dict[str, tuple[float, float]]
    velocity_variability: float | None
    mean_forward_velocity: float | None

    def as_dict(self) -> dict:
        return {"state_ranges": {k: [lo, hi] for k, (lo, hi) in self.state_ranges.items()},
                "velocity_variability": self.velocity_variability}


def stride_excursions(pmap: PoincareMap, z, samples_per_stride: int = 8000) -> StrideExcursions:
    """:class:`StrideExcursions` of the (periodic) gait through section state z."""
    z = np.asarray(z, float)
    r = pmap(z)
    if not r.outcome.ok:
        raise MapFailure(r.outcome)
    n_maps = maps_per_period(pmap)
    T_est = r.time * n_maps / period_of(pmap)
    pmap = base_of(pmap)
    if not T_est > MIN_STRIDE_TIME:
        raise MapFailure(Outcome(r.outcome.status, f"the stride takes no time ({T_est:.1e}): "
                                 "not a gait", r.outcome.model_code, r.outcome.section_code))
    traj = stride_trajectory(pmap, z, dt_out=T_est / (samples_per_stride * _strides(pmap, n_maps)),
                              maps=n_maps)
    if not traj.outcome.ok:
        raise MapFailure(traj.outcome)
    ys = [traj.y] + [np.array([e.y]) for e in traj.events]
    allv = np.concatenate(ys)
    ranges = {n: (float(np.min(allv[:, i])), float(np.max(allv[:, i])))
              for i, n in enumerate(traj.state_names)}
    sd = mean = None
    if "xd" in traj.state_names:
        v = traj.state("xd")
        t = traj.t
        T = float(t[-1] - t[0])
        segs = _segments(t)
        mean = sum(np.trapezoid(v[s], t[s]) for s in segs) / T
        var = sum(np.trapezoid((v[s] - mean) ** 2, t[s]) for s in segs) / T
        sd, mean = float(np.sqrt(max(var, 0.0))), float(mean)
    return StrideExcursions(ranges, sd, mean)
