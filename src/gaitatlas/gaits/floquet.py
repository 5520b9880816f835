"""Floquet multipliers of a periodic gait (docs/models.md M7) and which are trivial."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FAMILY_TOL = 1e-5      # |μ - 1| below which a multiplier is the family's +1
SWING_ZERO_TOL = 1e-6  # |μ| below which a single-stance multiplier is the swing-leg 0


@dataclass(frozen=True)
class Multiplier:
    value: complex
    trivial: bool
    why: str = ""

    def as_pair(self) -> list[float]:
        return [float(self.value.real), float(self.value.imag)]


@dataclass(frozen=True)
class Floquet:
    """Eigenvalues of the monodromy matrix of the reduced map.

    ``multipliers`` are sorted by decreasing modulus. ``stable`` looks only at
    the non-trivial ones (all inside the unit circle up to ``1e-9``).
    ``fd_step`` is the relative finite-difference step used for ``monodromy``.
    """

    monodromy: np.ndarray
    multipliers: tuple[Multiplier, ...]
    fd_step: float
    half_stride: bool

    @property
    def values(self) -> np.ndarray:
        return np.array([m.value for m in self.multipliers])

    @property
    def nontrivial(self) -> np.ndarray:
        return np.array([m.value for m in self.multipliers if not m.trivial])

    @property
    def trivial(self) -> list[Multiplier]:
        return [m for m in self.multipliers if m.trivial]

    @property
    def stable(self) -> bool:
        nt = self.nontrivial
        return bool(nt.size == 0 or np.max(np.abs(nt)) < 1.0 + 1e-9)


def multipliers_and_stability(monodromy: np.ndarray, tol: float = 1e-6) -> tuple[np.ndarray, bool]:
    """Eigenvalues of ``monodromy`` sorted by decreasing modulus, and whether
    all of them but the one nearest +1 (the family direction) lie inside the
    unit circle up to ``tol`` (the stability stored in an atlas)."""
    mu = np.linalg.eigvals(monodromy)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    rest = np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))
    return mu, bool(rest.size == 0 or np.max(np.abs(rest)) < 1 + tol)


def classify_multipliers(
    monodromy: np.ndarray, *, single_stance: bool, fd_step: float, half_stride: bool,
    zero_reasons: tuple[str, ...] = (),
) -> Floquet:
    """Eigenvalues of ``monodromy`` with the trivial ones marked.

    Trivial multipliers:
    - one +1: the model is conservative, so periodic gaits form one-parameter
      families and the family direction is a neutral direction of the map;
    - for a single-stance section, one 0: the massless swing leg does not act
      on the trunk before it touches down, so its two section coordinates
      (α_l, α̇_l) reach the next section only through the touch-down instant,
      and the map loses a rank;
    - one 0 for each entry of ``zero_reasons`` (a model-specific rank loss,
      e.g. a quadruped's swing timer that acts only on the leg's phase),
      with that entry as its reason, if a multiplier of that size is left.
    """
    mu = np.linalg.eigvals(monodromy)
    order = np.argsort(-np.abs(mu), kind="stable")
    mu = mu[order]
    trivial = np.zeros(mu.size, bool)
    why = [""] * mu.size
    i1 = int(np.argmin(np.abs(mu - 1.0)))
    if abs(mu[i1] - 1.0) < FAMILY_TOL:
        trivial[i1] = True
        why[i1] = "family direction of a conservative system (energy is conserved)"
    if single_stance:
        cand = [i for i in range(mu.size) if not trivial[i]]
        if cand:
            i0 = min(cand, key=lambda i: abs(mu[i]))
            if abs(mu[i0]) < SWING_ZERO_TOL:
                trivial[i0] = True
                why[i0] = ("massless swing leg: its state at the section acts only "
                           "through the touch-down time")
    for reason in zero_reasons:
        cand = [i for i in range(mu.size) if not trivial[i]]
        if not cand:
            break
        i0 = min(cand, key=lambda i: abs(mu[i]))
        if abs(mu[i0]) < SWING_ZERO_TOL:
            trivial[i0] = True
            why[i0] = reason
    mults = tuple(Multiplier(complex(m), bool(t), w) for m, t, w in zip(mu, trivial, why))
    return Floquet(monodromy, mults, fd_step, half_stride)
