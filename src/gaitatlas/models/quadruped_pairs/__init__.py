"""Model ``quadruped_pairs``: a pitching trunk with two passive swing-leg pairs
(docs/models.md §6).

:mod:`.dynamics` (compiled; S1–S4), :mod:`.section` (the apex section, S5),
:mod:`.patterns` (the gait layer: pronking, bounding), :mod:`.classes` (gait
names, S6), :mod:`.skeleton`; ``MODEL`` (:mod:`.model`) declares the rest.
"""

from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
