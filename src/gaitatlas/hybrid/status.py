"""Why a run ended: engine status codes and their reasons.

A run that ends any other way than at its terminal event is a *result with a
reason*, never an exception: see :class:`Outcome`.
"""

from __future__ import annotations

from dataclasses import dataclass

STOPPED = 0
T_MAX = 1
MAX_EVENTS = 2
STEP_TOO_SMALL = 3
NON_FINITE = 4
MODEL_FAILURE = 5
MAX_STEPS_REACHED = 6
OUTPUT_FULL = 7
BAD_START = 8

ENGINE_REASONS = {
    STOPPED: "reached the terminal event",
    T_MAX: "missed the terminal event (reached the time limit)",
    MAX_EVENTS: "missed the terminal event (reached the event limit)",
    STEP_TOO_SMALL: "step size fell below the minimum",
    NON_FINITE: "state became non-finite",
    MODEL_FAILURE: "model failure",
    MAX_STEPS_REACHED: "reached the step limit",
    OUTPUT_FULL: "trajectory buffer full",
    BAD_START: "the start state does not fit the section",
}


@dataclass(frozen=True)
class Outcome:
    """How a run ended. ``ok`` is True only when it reached its terminal event."""

    status: int
    reason: str
    model_code: int = 0
    section_code: int = 0

    @property
    def ok(self) -> bool:
        return self.status == STOPPED and self.section_code == 0
