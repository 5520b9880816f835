"""Footfall patterns and their section layouts, per model.

A model's :class:`GaitLayer` (its section module, patterns, section failure
reasons and options) is declared in the model's package and returned by its
``gait_layer()`` (docs/models.md B7, B8 for the biped's). :func:`gait_layer`
asks a model for its layer, :func:`get_pattern` for one of its patterns.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models import default_model


@dataclass(frozen=True)
class Pattern:
    """A footfall pattern: which section start, which map, which keys.

    ``keys`` are the reduced section coordinates in order; ``half_stride``
    says the map is a half stride followed by relabelling left↔right (M6).

    ``model`` is the model whose gait layer holds the pattern; ``cfg``, the
    section module's configuration (unless the layer builds it);
    ``swing_zero``, whether the map carries the massless-swing-leg multiplier
    0 (the biped's single-stance start); ``full_stride_multipliers``,
    report the multipliers of two half strides (eigenvalues of
    J(P(z))·J(z)) rather than those of the half-stride map; ``inert_keys``,
    coordinates (swing timers) that may act only on a leg's phase, not on the
    motion — a zero column of the monodromy matrix for such a key is a
    trivial multiplier 0; ``flow_zero``, if not empty, the reason why the
    map is constant along the flow through the section (the layer's
    ``flow`` gives that direction; a section at a lift-off whose leg no
    longer acts), a trivial multiplier 0 when J·f = 0 is confirmed;
    ``section_touchdown_leg``, the leg whose touch-down is the section (its
    stance starts at t = 0), or None; ``lands_at_section``, a leg that may
    still be in the air, about to land, at the map's terminal event because the
    section places it there (a double-stance section): its touch-down counts
    as part of the terminal group of events, or None; ``rereads``, patterns
    of another section (with a ``section_touchdown_leg``) in which a gait of
    this one goes on where its branch ends because the section's own event
    vanishes (a flight apex as the flight vanishes, M10): the explorer's
    footfall-change crossing re-reads the branch's end there, from the state
    at that leg's touch-down in the map.
    """

    name: str
    code: int
    keys: tuple[str, ...]
    half_stride: bool
    doc: str
    model: str = ""
    cfg: tuple[float, ...] = ()
    swing_zero: bool = False
    full_stride_multipliers: bool = False
    inert_keys: tuple[str, ...] = ()
    flow_zero: str = ""
    section_touchdown_leg: str | None = None
    lands_at_section: str | None = None
    rereads: tuple[str, ...] = ()

    @property
    def single_stance(self) -> bool:
        """Whether the map has the swing leg's trivial multiplier 0 (``swing_zero``)."""
        return self.swing_zero


@dataclass(frozen=True)
class GaitLayer:
    """What the gait layer needs to know about one model's sections.

    ``patterns`` are the named patterns; ``resolve`` (optional) builds a
    pattern from any other name the model accepts (e.g. a phase code);
    ``config(pattern, options)`` gives the section configuration array
    (default: ``pattern.cfg``; ``options`` are the map's section options);
    ``options(options)`` (optional) checks the section options a
    :class:`~gaitatlas.gaits.poincare.PoincareMap` was given (the biped's
    tolerances and arming rule; raises a ParameterError) and returns them
    with the layer's defaults filled in;
    ``reasons`` maps section codes to messages; ``flow(pmap, z)`` (optional)
    the time derivative of the section coordinates along the flow at z;
    ``param_groups(pattern)`` (optional) parameters that move together when
    freed (by group name); ``check(pattern, params)`` (optional) raises a
    ParameterError for parameters the pattern's map does not fit (e.g. a
    left-right relabelled half stride of a model that is not symmetric);
    ``zeros(pmap, z, J)`` (optional) the reasons of the structural zero
    multipliers of the monodromy matrix J at z (default:
    :func:`gaitatlas.gaits.gait.structural_zeros`);
    ``specialize(pattern, params)`` (optional) the pattern at given
    parameters, for a model whose section coordinates depend on them (e.g.
    pitch coordinates that an infinite inertia removes); a
    :class:`~gaitatlas.gaits.PoincareMap` uses it once its parameters are known.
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
    options: Callable[[dict], dict] | None = None
    specialize: Callable[[Pattern, Mapping[str, float]], Pattern] | None = None

    def at_params(self, pattern: Pattern, params: Mapping[str, float]) -> Pattern:
        """``pattern`` as it is at ``params`` (see ``specialize``)."""
        return pattern if self.specialize is None else self.specialize(pattern, params)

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
            where = "" if self.model == default_model() else f" for model {self.model}"
            raise ParameterError(f"unknown pattern {name!r}{where}; known: {known}")
        return pat

    def section_options(self, options: dict) -> dict:
        """The section options checked, with the layer's defaults (see ``options``)."""
        return dict(options) if self.options is None else self.options(dict(options))

    def cfg(self, pattern: Pattern, options: dict) -> np.ndarray:
        if self.config is not None:
            return np.asarray(self.config(pattern, options), float)
        return np.array(pattern.cfg, float)


def gait_layer(model: str) -> GaitLayer:
    """The gait layer (sections and patterns) of a model, asked of the model."""
    from gaitatlas.models import get_model

    layer = get_model(model).gait_layer()
    if layer is None:
        raise ParameterError(f"model {model} has no Poincaré section")
    return layer


def get_pattern(name: str | Pattern, model: str | None = None) -> Pattern:
    """A footfall pattern of ``model`` by name (``model`` None: a
    :class:`Pattern`'s own model, else the default model)."""
    if model is None:
        model = name.model if isinstance(name, Pattern) else default_model()
    return gait_layer(model).get(name)
