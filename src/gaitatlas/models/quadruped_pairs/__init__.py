"""Model ``quadruped_pairs``: a pitching trunk with two passive swing-leg pairs
(docs/models.md §6).

:mod:`.dynamics` (compiled; S1–S4: the discrete state, the holds), :mod:`.section`
(the apex section, S5), :mod:`.patterns` (the gait layer: pronking, bounding),
:mod:`.classes` (gait names, S6); ``MODEL`` (:mod:`.model`) declares the rest.
The physics and the section's coordinates are :mod:`gaitatlas.models._spring_trunk`'s
(shared with ``quadruped_swing``).
"""

from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
