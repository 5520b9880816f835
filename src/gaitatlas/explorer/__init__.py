"""The explorer: grow a model's whole gait atlas into a SQLite file::

    from gaitatlas.explorer import ExploreOptions, explore

    atlas = explore("atlas.sqlite", "biped", options=ExploreOptions(energy_max=2.0))

One idea per module: :mod:`.options` (limits and numerics), :mod:`.seeding`
(in-place families → first branches and tasks), :mod:`.follow` (following one
branch), :mod:`.geometry` (distances to the stored branches; duplicate, rejoin
and re-trace checks), :mod:`.refine` (branch points located precisely),
:mod:`.naming` (branch names), :mod:`.records` (the record of one gait) and
:mod:`.driver` (:class:`Explorer`, :func:`explore`). It names no model: what
it needs it asks the model (:class:`~gaitatlas.models.base.Model`). See
docs/atlas.md.
"""

from .driver import Explorer, Progress, ResumeRefused, explore
from .options import (ACCURATE_FD_STEP, BRANCH_POINT_SV, MAX_RESIDUAL, PERIOD_DOUBLING_TOL,
                      ExploreOptions)
from .refine import extra_multiplier_distance

__all__ = [
    "ACCURATE_FD_STEP", "BRANCH_POINT_SV", "ExploreOptions", "Explorer", "MAX_RESIDUAL",
    "PERIOD_DOUBLING_TOL", "Progress", "ResumeRefused", "explore", "extra_multiplier_distance",
]
