"""Model ``hopper``: a one-legged spring-mass hopper with a passive swing leg,
the model of the tutorial docs/new-model.md (its specification: P1–P9 there).

The compiled dynamics live in :mod:`.dynamics`, the Poincaré section in
:mod:`.section`; ``MODEL`` (:mod:`.model`) declares everything else gaitatlas
asks of the model.
"""

from .model import MODEL  # noqa: F401
