"""Model ``biped_slip``: the classic fixed-angle bipedal spring-mass model
(docs/models.md §3). Compiled dynamics in :mod:`.dynamics` (re-exported)."""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
