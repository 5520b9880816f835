"""Model ``quadruped_swing``: a pitching trunk with four passive swing legs
(docs/models.md §6, S7).

:mod:`.dynamics` (compiled; S1–S4), :mod:`.section` (the apex section, S5),
:mod:`.patterns` (the gait layer: pronking, bounding, trotting, pacing),
:mod:`.classes` (Hildebrand's names), :mod:`.families`; ``MODEL`` (:mod:`.model`)
declares the rest. The physics and the section's coordinates are
:mod:`gaitatlas.models._spring_trunk`'s (shared with ``quadruped_pairs``).
"""

from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
