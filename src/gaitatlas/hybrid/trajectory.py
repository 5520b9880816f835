"""Trajectory: the recorded output of one hybrid run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .status import Outcome


@dataclass(frozen=True)
class Event:
    """One fired event: time, index, name, and the state just after its handler."""

    t: float
    index: int
    name: str
    y: np.ndarray
    z: np.ndarray


@dataclass
class Trajectory:
    """Samples (t, y, z) of a run, with the states just before and after each
    event included (so a velocity reset appears as two samples at one time),
    the event log and the outcome. Units as the model's state (docs/models.md §0).
    """

    t: np.ndarray
    y: np.ndarray
    z: np.ndarray
    events: list[Event]
    outcome: Outcome
    state_names: tuple[str, ...]
    discrete_names: tuple[str, ...]
    n_steps: int = 0
    n_rhs: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def t_end(self) -> float:
        return float(self.t[-1]) if len(self.t) else float("nan")

    def state(self, name: str) -> np.ndarray:
        return self.y[:, self.state_names.index(name)]

    def discrete(self, name: str) -> np.ndarray:
        return self.z[:, self.discrete_names.index(name)]

    def event_times(self, name: str) -> np.ndarray:
        return np.array([e.t for e in self.events if e.name == name])
