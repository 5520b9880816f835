"""What the gait figures draw: a trajectory, its metrics, the model and its parameters.

Every figure function accepts a :class:`~gaitatlas.gaits.gait.Gait`, a
:class:`GaitData`, a ``(trajectory, metrics)`` pair or a bare trajectory;
:func:`gait_data` turns any of them into a :class:`GaitData`. For a pair or a
trajectory the model is inferred from the trajectory's state and discrete
names (pass ``model=`` to choose, and ``params=`` for non-default parameters).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, ParameterError
from gaitatlas.hybrid.simulate import model_spec
from gaitatlas.hybrid.trajectory import Trajectory

from .skeleton import Pose, legs_of, skeleton_for

SAMPLES_PER_STRIDE = 600


@dataclass
class GaitData:
    """A trajectory that starts at a stride's start (t0), the stride time T,
    the gait's metrics (or None), the model spec and its parameter vector.
    ``label`` names the gait in titles."""

    trajectory: Trajectory
    metrics: object | None
    spec: ModelSpec
    p: np.ndarray
    stride_time: float
    label: str = ""

    @property
    def t0(self) -> float:
        return float(self.trajectory.t[0])

    @property
    def legs(self) -> tuple[str, ...]:
        return legs_of(self.spec)

    @property
    def strides(self) -> float:
        """Number of strides the trajectory covers."""
        return (self.trajectory.t_end - self.t0) / self.stride_time

    @property
    def module(self):
        return importlib.import_module(self.spec.module)

    def sample(self, times) -> tuple[np.ndarray, np.ndarray]:
        """States (y, z) at ``times`` (see :func:`sample_states`)."""
        return sample_states(self.trajectory, times)

    def pose(self, times=None) -> Pose:
        """The skeleton at ``times`` (default: every trajectory sample)."""
        if times is None:
            y, z = self.trajectory.y, self.trajectory.z
        else:
            y, z = self.sample(times)
        return skeleton_for(self.spec)(y, z, self.p)


def infer_model(traj: Trajectory) -> ModelSpec:
    from gaitatlas.models import models

    for m in models(all=True):
        spec = m.spec
        if spec.state_names == traj.state_names and spec.discrete_names == traj.discrete_names:
            return spec
    raise ParameterError("cannot tell the model of this trajectory; pass model=")


def gait_data(source, *, model: str | ModelSpec | None = None,
              params: Mapping[str, float] | None = None, strides: int = 1,
              samples_per_stride: int = SAMPLES_PER_STRIDE) -> GaitData:
    """A :class:`GaitData` from a Gait (simulated for ``strides`` strides at
    ``samples_per_stride``), a GaitData (returned as is), a (trajectory,
    metrics) pair or a trajectory (then one stride = the whole trajectory)."""
    if isinstance(source, GaitData):
        return source
    if hasattr(source, "simulate") and hasattr(source, "metrics"):
        gait = source
        if strides < 1:
            raise ParameterError(f"strides={strides} must be >= 1")
        m = gait.metrics()
        traj = gait.simulate(strides, m.stride_time / samples_per_stride)
        if not traj.outcome.ok:
            from gaitatlas.gaits.poincare import MapFailure

            raise MapFailure(traj.outcome)
        pm = gait.pmap
        return GaitData(traj, m, pm.spec, pm.p, m.stride_time,
                        label=f"{pm.spec.name} {pm.pattern.name}")
    if isinstance(source, tuple):
        traj, metrics = source
    elif isinstance(source, Trajectory):
        traj, metrics = source, None
    else:
        raise TypeError(f"cannot draw a {type(source).__name__}; pass a Gait, GaitData, "
                        "(trajectory, metrics) or a trajectory")
    spec = model_spec(model) if model is not None else infer_model(traj)
    p = spec.params(params)
    T = float(metrics.stride_time) if metrics is not None else traj.t_end - float(traj.t[0])
    if not T > 0:
        raise ParameterError("the trajectory covers no time")
    return GaitData(traj, metrics, spec, p, T, label=spec.name)


def sample_states(traj: Trajectory, times) -> tuple[np.ndarray, np.ndarray]:
    """Continuous states linearly interpolated at ``times``, discrete states
    as they are at each time (after any event at exactly that time).

    Samples with equal times (the two sides of an event) are never
    interpolated across. Times outside the trajectory are clipped to it.
    """
    t = traj.t
    times = np.clip(np.atleast_1d(np.asarray(times, float)), t[0], t[-1])
    i = np.searchsorted(t, times, side="right") - 1
    i = np.clip(i, 0, t.size - 1)
    j = np.minimum(i + 1, t.size - 1)
    dt = t[j] - t[i]
    w = np.where(dt > 0, (times - t[i]) / np.where(dt > 0, dt, 1.0), 0.0)
    y = traj.y[i] + w[:, None] * (traj.y[j] - traj.y[i])
    return y, traj.z[i].copy()


def smooth_segments(t: np.ndarray) -> list[slice]:
    """Index ranges between repeated time samples (the event points)."""
    cuts = np.flatnonzero(np.diff(t) <= 0.0) + 1
    bounds = np.concatenate([[0], cuts, [t.size]])
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def vertical_grf(data: GaitData) -> np.ndarray:
    """Per-leg vertical GRF (n, legs) at every trajectory sample, from the
    model's ``vertical_grf(y, z, p, out)``."""
    fn = getattr(data.module, "vertical_grf", None)
    if fn is None:
        raise ParameterError(f"model {data.spec.name} has no vertical_grf")
    tr = data.trajectory
    out = np.zeros((tr.t.size, len(data.legs)))
    buf = np.zeros(len(data.legs))
    for k in range(tr.t.size):
        fn(tr.y[k], tr.z[k], data.p, buf)
        out[k] = buf
    return out


def leg_angles(data: GaitData) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each leg's angle and angular rate at every trajectory sample.

    From the states ``alpha_<leg>`` and ``alphad_<leg>`` when the model has
    them (the model's own leg angle, docs/models.md §0); otherwise the absolute
    angle of the skeleton's leg (foot relative to joint) and its time
    derivative on each smooth piece.
    """
    tr = data.trajectory
    names = tr.state_names
    out = {}
    pose = None
    for leg in data.legs:
        if f"alpha_{leg}" in names and f"alphad_{leg}" in names:
            out[leg] = (tr.state(f"alpha_{leg}").copy(), tr.state(f"alphad_{leg}").copy())
            continue
        if pose is None:
            pose = data.pose()
        d = pose.feet[leg] - pose.joints[leg]
        a = np.arctan2(d[:, 0], -d[:, 1])
        rate = np.zeros_like(a)
        for s in smooth_segments(tr.t):
            if s.stop - s.start >= 2:
                rate[s] = np.gradient(a[s], tr.t[s])
        out[leg] = (a, rate)
    return out
