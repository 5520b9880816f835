"""Model ``biped``: the passive swing-leg biped (docs/models.md §2).

The compiled dynamics live in :mod:`.dynamics` (re-exported here); ``MODEL``
declares everything else gaitatlas asks of the model (:mod:`.model`), from the
package's modules: :mod:`.section` (the compiled Poincaré section),
:mod:`.patterns` (the gait layer: footfall patterns, section reasons and
options), :mod:`.classes` (gait classes), :mod:`.relabel` (a gait seen from the
other leg's touch-down), :mod:`.timed` (the start of the explorer's timed stage, docs/models.md
M14), :mod:`.skeleton`, :mod:`.fitting`; and three oracles independent of the
engine's event search: :mod:`.scheduled` and :mod:`.scheduled_stage` (gaits
with scheduled touch-downs, Decision 9: the check of the timed stage),
:mod:`.bvp` (the literature's boundary-value problem) and
:mod:`.hopping_galloping` (where galloping leaves forward hopping in it).
"""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC, _stance_geometry  # noqa: F401
from .model import MODEL  # noqa: F401
