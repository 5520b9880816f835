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
#: the events at one instant re-fire without end: after the group that fired,
#: ``MAX_IMMEDIATE`` follow-up groups of events switched on at their surface
#: and moving at once in their firing direction, yet another one is due (a
#: biped_slip flight that lands both legs, each touch-down lifting off at once
#: and re-arming the other leg, chatters so). How such a chain ends is not
#: defined by the model's rules, so the run ends here, as a failure.
CHATTER = 9

#: follow-up groups of events fired at one instant before a run is CHATTER
MAX_IMMEDIATE = 4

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
    CHATTER: "events chatter: they re-fire at one instant without end",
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
