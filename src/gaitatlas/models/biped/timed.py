"""The biped's start for branches with event times as unknowns (docs/models.md M14, §2 Decision 12).

:data:`TIMED_RUNNING` is a running gait of the default biped (pattern
``symmetric-single-stance``, section the right touch-down) whose left foot
lands as it comes back *up* to the ground after passing below it in swing:
B4 fires only on a downward crossing, so the event-driven map never finds
it; the explorer's timed stage (``--timed``) corrects it by Newton and
follows its branch, which turns into grounded running where the flight
vanishes (v 0.348). State to 8 digits (√(g l0), rad, rad √(g/l0)); the times
of the right lift-off and of the left touch-down (the half stride), √(l0/g).
It is the point at v 0.61 of the scheduled stage's branch (Decision 9).
"""

TIMED_RUNNING = {"xd": 0.63611388, "yd": -0.07939841, "alpha_r": 0.28589169, "alpha_l": -0.35946502,
                 "alphad_l": -0.32897526, "t_liftoff_r": 0.92834808, "t_touchdown_l": 1.0871449}
