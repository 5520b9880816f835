"""Synthetic GRF with a known answer, shared by the fitting tests (not a test module)."""

from __future__ import annotations

import numpy as np


def half_sine_grf(
    t: np.ndarray, period: float, duty: float, amplitude: float = 1000.0, offset: float = 0.0
) -> np.ndarray:
    """Periodic half-sine: A sin(pi tau / (d T)) for tau = (t - offset T) mod T < d T, else 0."""
    tau = np.mod(t - offset * period, period)
    stance = tau < duty * period
    return np.where(stance, amplitude * np.sin(np.pi * tau / (duty * period)), 0.0)


def detected_duty(duty: float, threshold_fraction: float) -> float:
    """Duty factor a threshold at ``threshold_fraction`` of the peak sees on a half sine."""
    return duty * (1.0 - 2.0 * np.arcsin(threshold_fraction) / np.pi)


def synthetic_recording(
    period=1.0,
    duty=0.6,
    n_strides=20,
    rate=1000.0,
    amplitude=1000.0,
    noise=0.0,
    jitter=0.0,
    legs=(("r", 0.0),),
    t0=0.37,
    seed=0,
):
    """Time and forces (n_legs, n) of half-sine legs at the given phase offsets."""
    rng = np.random.default_rng(seed)
    n = int(n_strides * period * rate)
    dt = 1.0 / rate
    t = t0 + np.arange(n) * dt
    if jitter:
        t = t + rng.uniform(-jitter, jitter, n) * dt
    forces = np.stack([half_sine_grf(t, period, duty, amplitude, off) for _, off in legs])
    if noise:
        forces = forces + rng.normal(0.0, noise, forces.shape)
    return t, forces, tuple(name for name, _ in legs)
