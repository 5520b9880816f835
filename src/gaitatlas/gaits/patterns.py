"""Footfall patterns and their section layouts, per model.

The biped's patterns (MODELS.md B7, B8) are built in (``PATTERNS``); other
models register a :class:`GaitLayer` (their section module, patterns and
section failure reasons) from their own module in :mod:`gaitatlas.gaits`,
imported on first use (``LAYER_MODULES``). :func:`gait_layer` returns a
model's layer, :func:`get_pattern` one of its patterns.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from gaitatlas.hybrid.model import ParameterError

from .sections import biped as _sec


@dataclass(frozen=True)
class Pattern:
    """A footfall pattern: which section start, which map, which keys.

    ``keys`` are the reduced section coordinates in order; ``half_stride``
    says the map is a half stride followed by relabelling left↔right (M6).

    Fields for models other than the biped (defaults keep the biped's
    behaviour): ``model``; ``cfg``, the section module's configuration;
    ``swing_zero``, whether the map carries the massless-swing-leg multiplier
    0 (default: the biped's single-stance start); ``full_stride_multipliers``,
    report the multipliers of two half strides (eigenvalues of
    J(P(z))·J(z)) rather than those of the half-stride map; ``inert_keys``,
    coordinates (swing timers) that may act only on a leg's phase, not on the
    motion — a zero column of the monodromy matrix for such a key is a
    trivial multiplier 0; ``flow_zero``, if not empty, the reason why the
    map is constant along the flow through the section (the layer's
    ``flow`` gives that direction; a section at a lift-off whose leg no
    longer acts), a trivial multiplier 0 when J·f = 0 is confirmed;
    ``section_touchdown_leg``, the leg whose touch-down is the section (its
    stance starts at t = 0), or None.
    """

    name: str
    code: int
    keys: tuple[str, ...]
    half_stride: bool
    doc: str
    model: str = "biped"
    cfg: tuple[float, ...] = ()
    swing_zero: bool | None = None
    full_stride_multipliers: bool = False
    inert_keys: tuple[str, ...] = ()
    flow_zero: str = ""
    section_touchdown_leg: str | None = "r"

    @property
    def single_stance(self) -> bool:
        if self.swing_zero is not None:
            return self.swing_zero
        return len(self.keys) == 5


_SINGLE = ("xd", "yd", "alpha_r", "alpha_l", "alphad_l")
_DOUBLE = ("xd", "yd", "alpha_l", "alpha_r")

PATTERNS: dict[str, Pattern] = {
    p.name: p
    for p in (
        Pattern("symmetric-single-stance", _sec.SYMMETRIC_SINGLE_STANCE, _SINGLE, True,
                "running family: r touches down alone; half stride to the next left "
                "touch-down; the right leg may not touch down again after its lift-off"),
        Pattern("asymmetric-double-stance", _sec.ASYMMETRIC_DOUBLE_STANCE, _DOUBLE, False,
                "hopping, galloping: r touches down with l in stance; full stride to the "
                "next right touch-down, which must find l in stance"),
        Pattern("symmetric-double-stance", _sec.SYMMETRIC_DOUBLE_STANCE, _DOUBLE, True,
                "hopping, skipping: r touches down with l in stance; half stride to the "
                "next left touch-down, which must find r in stance"),
        Pattern("symmetric-single-double-stance", _sec.SYMMETRIC_SINGLE_DOUBLE_STANCE,
                _DOUBLE, True,
                "4-beat hopping, walking: half stride to the first left touch-down that "
                "begins a double-stance phase (r in stance); left touch-downs while r is "
                "in the air do not end it"),
    )
}

SECTION_REASONS = {
    _sec.BELOW_GROUND: "state below the ground (|alpha_r| must be < pi/2 so that y = cos(alpha_r) > 0)",
    _sec.RIGHT_NOT_IN_AIR: "footfall sequence broken: the right leg is in stance at the left touch-down",
    _sec.LEFT_NOT_IN_STANCE: "footfall sequence broken: the left leg is in the air at the right touch-down",
    _sec.RIGHT_NOT_IN_STANCE: "footfall sequence broken: the right leg is in the air at the left touch-down",
    _sec.BAD_LEG_ANGLE: "leg angle out of range (|alpha_l| must be < pi/2 in stance, finite in swing)",
    _sec.BAD_LENGTH: "wrong number of section coordinates",
}


@dataclass(frozen=True)
class GaitLayer:
    """What the gait layer needs to know about one model's sections.

    ``patterns`` are the named patterns; ``resolve`` (optional) builds a
    pattern from any other name the model accepts (e.g. a phase code);
    ``config(pattern, options)`` gives the section configuration array
    (default: ``pattern.cfg``; the biped's is built by
    :class:`~gaitatlas.gaits.poincare.PoincareMap` from its tolerances);
    ``reasons`` maps section codes to messages; ``flow(pmap, z)`` (optional)
    the time derivative of the section coordinates along the flow at z;
    ``param_groups(pattern)`` (optional) parameters that move together when
    freed (by group name); ``check(pattern, params)`` (optional) raises a
    ParameterError for parameters the pattern's map does not fit (e.g. a
    left-right relabelled half stride of a model that is not symmetric);
    ``zeros(pmap, z, J)`` (optional) the reasons of the structural zero
    multipliers of the monodromy matrix J at z (default:
    :func:`gaitatlas.gaits.gait.structural_zeros`).
    """

    model: str
    section_module: str
    patterns: Mapping[str, Pattern]
    reasons: Mapping[int, str]
    default_pattern: str
    resolve: Callable[[str], Pattern | None] | None = None
    config: Callable[[Pattern, dict], np.ndarray] | None = None
    aliases: Mapping[str, str] = field(default_factory=dict)
    flow: Callable | None = None
    param_groups: Callable[[Pattern], Mapping[str, tuple[str, ...]]] | None = None
    check: Callable[[Pattern, Mapping[str, float]], None] | None = None
    zeros: Callable | None = None

    def get(self, name: str | Pattern | None) -> Pattern:
        if name is None:
            name = self.default_pattern
        if isinstance(name, Pattern):
            if name.model != self.model:
                raise ParameterError(
                    f"pattern {name.name!r} belongs to model {name.model}, not {self.model}")
            return name
        key = self.aliases.get(name, name)
        if key in self.patterns:
            return self.patterns[key]
        pat = self.resolve(key) if self.resolve is not None else None
        if pat is None:
            known = ", ".join(list(self.patterns) + list(self.aliases))
            where = "" if self.model == "biped" else f" for model {self.model}"
            raise ParameterError(f"unknown pattern {name!r}{where}; known: {known}")
        return pat

    def cfg(self, pattern: Pattern, options: dict) -> np.ndarray:
        if self.config is not None:
            return np.asarray(self.config(pattern, options), float)
        return np.array(pattern.cfg, float)


def _biped_config(pattern: Pattern, options: dict) -> np.ndarray:
    """[pattern code, arm tolerance, placement tolerance, passing] (sections/biped.py)."""
    return np.array([float(pattern.code), float(options["arm_tolerance"]),
                     float(options["placement_tolerance"]),
                     1.0 if options.get("arming", "passing") == "passing" else 0.0])


_LAYERS: dict[str, GaitLayer] = {
    "biped": GaitLayer("biped", "gaitatlas.gaits.sections.biped", PATTERNS, SECTION_REASONS,
                       "symmetric-single-stance", config=_biped_config),
}

def register_layer(layer: GaitLayer) -> GaitLayer:
    """Make ``layer`` the gait layer of its model (called by the model's gait module)."""
    _LAYERS[layer.model] = layer
    return layer


def gait_layer(model: str) -> GaitLayer:
    """The gait layer (sections and patterns) of a model, asked of the model."""
    from gaitatlas.models import get_model

    layer = get_model(model).gait_layer()
    if layer is None:
        raise ParameterError(f"model {model} has no Poincaré section")
    return layer


def get_pattern(name: str | Pattern, model: str = "biped") -> Pattern:
    """A footfall pattern of ``model`` (default the biped) by name."""
    if isinstance(name, Pattern) and model == "biped":
        model = name.model
    return gait_layer(model).get(name)
