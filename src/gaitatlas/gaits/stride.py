"""Full strides from (half-)stride maps: relabelling legs and chaining maps (M6).

Relabelling works by the models' naming convention: every state, discrete
state and event named ``*_<leg>`` swaps with its twin ``*_<other>``, where
``other`` is the leg's mirror image (the model's ``contralateral``: for the
biped ``l`` ↔ ``r``), and ``x`` and the foot positions ``foot_*`` / ``pos_*``
shift by the distance already covered.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from gaitatlas.hybrid.trajectory import Event, Trajectory
from gaitatlas.models import get_model

from .poincare import PoincareMap


def _swap_index(names: tuple[str, ...], mirror: Mapping[str, str]) -> np.ndarray:
    """The index of each name's twin under relabelling: ``*_<leg>`` ↔
    ``*_<mirror[leg]>`` (itself for names of no leg)."""
    idx = np.arange(len(names))
    for i, n in enumerate(names):
        for leg, other in mirror.items():
            suffix = "_" + leg
            twin = n[:-len(suffix)] + "_" + other
            if n.endswith(suffix) and twin in names:
                j = names.index(twin)
                idx[i], idx[j] = j, i
    return idx


def _shift_columns(names: tuple[str, ...]) -> list[int]:
    return [i for i, n in enumerate(names)
            if n == "x" or n.startswith("foot_") or n.startswith("pos_")]


def relabel(traj: Trajectory, dt: float, dx: float, event_names: tuple[str, ...],
            swap: Mapping[str, str] | None = None) -> Trajectory:
    """The trajectory shifted by ``dt`` in time and ``dx`` in x, with each leg
    swapped for its mirror image ``swap[leg]`` (a model's ``contralateral``;
    None or empty: no swap)."""
    swap = swap or {}
    si = _swap_index(traj.state_names, swap)
    di = _swap_index(traj.discrete_names, swap)
    ei = _swap_index(event_names, swap)
    xs = _shift_columns(traj.state_names)
    fs = _shift_columns(traj.discrete_names)
    y = traj.y[:, si].copy()
    z = traj.z[:, di].copy()
    y[:, xs] += dx
    z[:, fs] += dx
    evs = []
    for e in traj.events:
        ey = e.y[si].copy()
        ez = e.z[di].copy()
        ey[xs] += dx
        ez[fs] += dx
        k = int(ei[e.index])
        evs.append(Event(e.t + dt, k, event_names[k], ey, ez))
    return Trajectory(traj.t + dt, y, z, evs, traj.outcome, traj.state_names,
                      traj.discrete_names, traj.n_steps, traj.n_rhs)


def concatenate(parts: list[Trajectory]) -> Trajectory:
    if len(parts) == 1:
        return parts[0]
    t = np.concatenate([p.t for p in parts])
    y = np.concatenate([p.y for p in parts])
    z = np.concatenate([p.z for p in parts])
    evs = [e for p in parts for e in p.events]
    last = parts[-1]
    return Trajectory(t, y, z, evs, last.outcome, last.state_names, last.discrete_names,
                      sum(p.n_steps for p in parts), sum(p.n_rhs for p in parts))


def stride_trajectory(pmap: PoincareMap, z, strides: int = 1, dt_out: float = 0.005, *,
                      maps: int | None = None, first=None) -> Trajectory:
    """``strides`` full strides from section state z, as one trajectory.

    A half-stride pattern chains two maps per stride, the second relabelled.
    ``maps`` (instead of ``strides``): that many applications of the map
    (a gait of period n, :mod:`gaitatlas.gaits.iterated`). Ends early (with
    the failing map's outcome) if a map fails. ``first``: the map's result
    ``pmap(z)`` if the caller has it already (it is not evaluated again).
    """
    z = np.asarray(z, float)
    maps_per_stride = 2 if pmap.pattern.half_stride else 1
    mirror = get_model(pmap.spec.name).contralateral
    parts: list[Trajectory] = []
    t0 = 0.0
    x0 = 0.0
    mirrored = False
    for i in range(strides * maps_per_stride if maps is None else int(maps)):
        tr = pmap.trajectory(z, dt_out)
        r = first if i == 0 and first is not None else pmap(z)
        if i > 0:   # (the first map's is its own trajectory: no shift, no swap)
            tr = relabel(tr, t0, x0, pmap.spec.event_names, swap=mirror if mirrored else None)
        parts.append(tr)
        if not r.outcome.ok:
            tr.outcome = r.outcome
            break
        t0 += r.time
        x0 += r.length
        z = r.z
        if pmap.pattern.half_stride:
            mirrored = not mirrored
    return concatenate(parts)


__all__ = ["stride_trajectory", "relabel", "concatenate"]
