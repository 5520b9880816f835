"""Model ``quadruped_headed``: ``quadruped_aoa`` with a head-neck segment
(docs/models.md §5). Compiled dynamics in :mod:`.dynamics`."""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
