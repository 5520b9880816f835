"""Model ``quadruped_aoa``: the quadruped with fixed angles of attack and a
swing timer (docs/models.md §4). Compiled dynamics in :mod:`.dynamics`."""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
