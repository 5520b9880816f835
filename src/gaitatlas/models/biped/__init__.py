"""Model ``biped``: the passive swing-leg biped (docs/models.md §2).

The compiled dynamics live in :mod:`.dynamics` (re-exported here); ``MODEL``
declares everything else gaitatlas asks of the model (:mod:`.model`).
"""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC, _stance_geometry  # noqa: F401
from .model import MODEL  # noqa: F401
