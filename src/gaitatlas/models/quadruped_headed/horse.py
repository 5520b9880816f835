"""Head and trunk over a stride of ``quadruped_headed`` (docs/models.md §5, Q7):
the neck angle θ (relative to the trunk), the trunk pitch φ and the head's
pitch φ + θ sampled over one full stride, their ranges, and the phase of the
neck against the trunk at the step frequency; a figure of the three angles for
several gaits. Angles in rad, time as a fraction t/T of the stride.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from gaitatlas.gaits.stride import stride_trajectory


@dataclass(frozen=True)
class HeadTrunkMotion:
    """Samples (uniform in t/T, ``phase``) and summary of one stride.

    ``harmonic``: the harmonic of the stride frequency compared (2 for a
    symmetric gait, whose trunk and neck repeat every half stride; else 1);
    ``neck_lag_deg``: arg ĉ_θ − arg ĉ_φ of their Fourier coefficients at that
    harmonic, in (−180°, 180°] (±180°: out of phase, 0: in phase);
    ``correlation``: Pearson's r of φ(t) and θ(t) over the stride.
    """

    phase: np.ndarray
    phi: np.ndarray
    theta: np.ndarray
    stride_time: float
    harmonic: int
    neck_lag_deg: float
    correlation: float

    @property
    def head_pitch(self) -> np.ndarray:
        return self.phi + self.theta

    @staticmethod
    def _range(v) -> float:
        return float(np.max(v) - np.min(v))

    @property
    def neck_range(self) -> float:
        return self._range(self.theta)

    @property
    def trunk_range(self) -> float:
        return self._range(self.phi)

    @property
    def head_pitch_range(self) -> float:
        return self._range(self.head_pitch)

    def as_dict(self) -> dict:
        return {"neck_range": self.neck_range, "trunk_range": self.trunk_range,
                "head_pitch_range": self.head_pitch_range, "harmonic": self.harmonic,
                "neck_lag_deg": self.neck_lag_deg, "correlation": self.correlation}


def _coefficient(v: np.ndarray, phase: np.ndarray, k: int) -> complex:
    """The Fourier coefficient of the periodic samples ``v`` at harmonic k
    (uniform samples over [0, 1), the last point left out)."""
    return complex(np.mean((v - v.mean()) * np.exp(-2j * np.pi * k * phase)))


def head_trunk_motion(gait, samples: int = 2000) -> HeadTrunkMotion:
    """:class:`HeadTrunkMotion` of a periodic ``gait`` of ``quadruped_headed``."""
    pmap = gait.pmap
    half = pmap.pattern.half_stride
    T_est = pmap(gait.z).time * (2 if half else 1)
    traj = stride_trajectory(pmap, gait.z, 1, dt_out=T_est / (4 * samples))
    t = traj.t - traj.t[0]
    T = float(t[-1])
    keep = np.concatenate([np.diff(t) > 0, [True]])
    phase = np.arange(samples) / samples
    phi = np.interp(phase * T, t[keep], traj.state("phi")[keep])
    theta = np.interp(phase * T, t[keep], traj.state("theta")[keep])
    k = 2 if half else 1
    lag = np.angle(_coefficient(theta, phase, k) / _coefficient(phi, phase, k), deg=True)
    r = float(np.corrcoef(phi, theta)[0, 1])
    return HeadTrunkMotion(phase, phi, theta, T, k, float(lag), r)


def head_trunk_figure(gaits: Mapping[str, object], *, dpi: float = 100):
    """The trunk pitch φ, the neck angle θ − mean and the head pitch φ + θ −
    mean over one stride, one column per gait (``{label: gait}``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(gaits)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.2), dpi=dpi, sharey=True, squeeze=False)
    for ax, (label, g) in zip(axes[0], gaits.items()):
        m = head_trunk_motion(g)
        ax.plot(m.phase, m.phi, label=r"trunk $\varphi$")
        ax.plot(m.phase, m.theta - m.theta.mean(),
                label=rf"neck $\theta - {m.theta.mean():.2f}$")
        ax.plot(m.phase, m.head_pitch - m.head_pitch.mean(), "--",
                label=rf"head $\varphi + \theta - {m.head_pitch.mean():.2f}$")
        ax.set_title(f"{label}: neck range {m.neck_range:.3f} rad,\nlag {m.neck_lag_deg:+.0f}° "
                     f"(harmonic {m.harmonic})", fontsize=9)
        ax.set_xlabel("t / T")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("angle [rad]")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    return fig


__all__ = ["HeadTrunkMotion", "head_trunk_motion", "head_trunk_figure"]
