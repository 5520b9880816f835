"""Dimensional conversions: the ONE place where gaitatlas meets SI units.

Models work in normalised units (docs/models.md §0): body mass M = 1, rest leg length l0 = 1,
gravity g = 1. So lengths are in l0, times in sqrt(l0/g), velocities in sqrt(g l0),
forces in M g, energies in M g l0, inertias in M l0², frequencies in sqrt(g/l0).

:class:`Scale` holds the SI value of each unit for an animal of given leg length (and,
for forces/energies/inertias, mass); ``to_si`` / ``from_si`` convert. A horse's leg
length follows the allometric rule l0 = 0.135 m · (mass/kg)^0.37
(:func:`horse_leg_length`; a 660 kg horse has l0 ≈ 1.49 m).

Do not confuse the model time unit sqrt(l0/g) with the *normalised stride time* t/T in
[0, 1] used for averaged ground reaction forces (:mod:`gaitatlas.fitting`); the latter
needs no helper: t_s = (t/T) · T_s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "G",
    "Scale",
    "horse_leg_length",
    "stride_to_si",
    "stride_from_si",
]

#: Standard gravity used by gaitatlas for every conversion [m/s²].
G = 9.81

#: Allometric rule for horses: l0 = HORSE_L0_COEFF · (mass/kg)^HORSE_L0_EXPONENT [m].
HORSE_L0_COEFF = 0.135
HORSE_L0_EXPONENT = 0.37


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def horse_leg_length(mass_kg: float) -> float:
    """Rest leg length [m] of a horse of ``mass_kg`` kilograms: 0.135 m · mass^0.37."""
    return HORSE_L0_COEFF * _positive("mass_kg", mass_kg) ** HORSE_L0_EXPONENT


@dataclass(frozen=True)
class Scale:
    """SI value of each normalised unit for leg length ``leg_length`` [m].

    ``mass`` [kg] is needed only for force, energy and inertia units. ``g`` defaults to
    :data:`G` = 9.81 m/s².
    """

    leg_length: float
    mass: float | None = None
    g: float = G

    def __post_init__(self) -> None:
        object.__setattr__(self, "leg_length", _positive("leg_length", self.leg_length))
        object.__setattr__(self, "g", _positive("g", self.g))
        if self.mass is not None:
            object.__setattr__(self, "mass", _positive("mass", self.mass))

    @classmethod
    def horse(cls, mass_kg: float, g: float = G) -> "Scale":
        """Scale of a horse of ``mass_kg`` kg with l0 from :func:`horse_leg_length`."""
        return cls(leg_length=horse_leg_length(mass_kg), mass=float(mass_kg), g=g)

    def _need_mass(self, what: str) -> float:
        if self.mass is None:
            raise ValueError(f"Scale needs a mass to convert {what}")
        return self.mass

    # --- SI value of one normalised unit -------------------------------------------
    @property
    def length(self) -> float:
        """Metres per normalised length unit (l0)."""
        return self.leg_length

    @property
    def time(self) -> float:
        """Seconds per normalised time unit, sqrt(l0/g)."""
        return math.sqrt(self.leg_length / self.g)

    @property
    def speed(self) -> float:
        """Metres per second per normalised speed unit, sqrt(g l0)."""
        return math.sqrt(self.g * self.leg_length)

    @property
    def frequency(self) -> float:
        """Hertz (1/s) per normalised frequency unit, sqrt(g/l0)."""
        return 1.0 / self.time

    @property
    def acceleration(self) -> float:
        """m/s² per normalised acceleration unit (g)."""
        return self.g

    @property
    def force(self) -> float:
        """Newtons per normalised force unit (body weight M g)."""
        return self._need_mass("forces") * self.g

    @property
    def energy(self) -> float:
        """Joules per normalised energy unit, M g l0."""
        return self._need_mass("energies") * self.g * self.leg_length

    @property
    def inertia(self) -> float:
        """kg m² per normalised inertia unit, M l0²."""
        return self._need_mass("inertias") * self.leg_length**2

    # --- conversions -----------------------------------------------------------------
    _KINDS = ("length", "time", "speed", "frequency", "acceleration", "force", "energy", "inertia")

    def _unit(self, kind: str) -> float:
        if kind not in self._KINDS:
            raise ValueError(f"unknown quantity kind {kind!r}; use one of {self._KINDS}")
        return getattr(self, kind)

    def to_si(self, value, kind: str):
        """Normalised ``value`` (scalar or numpy array) of quantity ``kind`` → SI."""
        return value * self._unit(kind)

    def from_si(self, value, kind: str):
        """SI ``value`` of quantity ``kind`` → normalised."""
        return value / self._unit(kind)


def stride_to_si(stride_time: float, speed: float, leg_length: float, g: float = G) -> tuple[float, float]:
    """Normalised stride time and speed → (seconds, m/s) for leg length ``leg_length`` [m].

    t_s = t · sqrt(l0/g), v_si = v · sqrt(g l0).
    """
    s = Scale(leg_length, g=g)
    return stride_time * s.time, speed * s.speed


def stride_from_si(stride_time_s: float, speed_ms: float, leg_length: float, g: float = G) -> tuple[float, float]:
    """(seconds, m/s) → normalised stride time and speed; inverse of :func:`stride_to_si`."""
    s = Scale(leg_length, g=g)
    return stride_time_s / s.time, speed_ms / s.speed
