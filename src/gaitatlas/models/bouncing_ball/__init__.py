"""Model ``bouncing_ball``: a point mass bouncing on rigid ground, for the
engine's tests against closed forms (docs/models.md §7). Compiled dynamics in
:mod:`.dynamics` (re-exported); ``MODEL`` in :mod:`.model`."""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC  # noqa: F401
from .model import MODEL  # noqa: F401
