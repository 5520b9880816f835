"""gaitatlas: find, map and explain the passive gaits of legged systems.

All quantities are normalised by body mass M, rest leg length l0 and gravity g
(see MODELS.md §0) unless an API says otherwise.
"""

__version__ = "0.1.0"
