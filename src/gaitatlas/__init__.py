"""gaitatlas: find, map and explain the passive gaits of legged systems.

All quantities are normalised by body mass M, rest leg length l0 and gravity g
(see MODELS.md §0) unless an API says otherwise.
"""

__version__ = "0.1.0"


def __getattr__(name):
    # light top-level access without importing numba at ``import gaitatlas``
    if name == "Atlas":
        from gaitatlas.atlas import Atlas

        return Atlas
    raise AttributeError(name)
