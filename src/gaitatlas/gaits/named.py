"""Named gaits: starting points of periodic gaits that a model declares.

A model's :meth:`~gaitatlas.models.base.Model.named_gaits` returns them by
name (``gaitatlas named-gaits MODEL`` lists them, ``gaitatlas find MODEL
--gait NAME`` starts from one). A named gait is a footfall pattern, a section
state and the model's parameters, usually rounded as published, so that the
exact gait is found by the nearest-gait search
(:func:`gaitatlas.gaits.nearest.find_nearest`) with ``free_params`` freed
within a small box and ``unknown_states`` (section coordinates the source does
not give, e.g. swing timers) left free.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping


@dataclass(frozen=True)
class NamedGait:
    """A named starting point of a periodic gait.

    ``state`` holds section coordinates by key; it may hold more keys than one
    pattern uses (e.g. the foot positions of every leg, of which a pattern
    uses those of its stance legs), so the same gait can start another
    pattern; ``params`` the model parameters (the others at their defaults);
    ``free_params`` the parameters freed by default in the nearest-gait
    search; ``unknown_states`` the section coordinates that are guesses
    rather than data (scaled as unknowns there); ``footfalls`` the expected
    footfall sequence (legs, ``+`` for legs landing together), for docs and
    tests.
    """

    name: str
    pattern: str
    state: Mapping[str, float]
    params: Mapping[str, float] = field(default_factory=dict)
    free_params: tuple[str, ...] = ()
    unknown_states: tuple[str, ...] = ()
    footfalls: tuple[str, ...] = ()
    doc: str = ""

    def guess(self, keys: tuple[str, ...]) -> dict[str, float]:
        """The section state in a pattern's ``keys`` (keys the gait does not give: 0)."""
        return {k: float(self.state.get(k, 0.0)) for k in keys}

    def as_dict(self) -> dict:
        """Plain data (``gaitatlas named-gaits --json``)."""
        return {"pattern": self.pattern, "state": dict(self.state), "params": dict(self.params),
                "free_params": list(self.free_params),
                "unknown_states": list(self.unknown_states),
                "footfalls": list(self.footfalls), "doc": self.doc}


__all__ = ["NamedGait"]
