"""Section hooks for a model that has no Poincaré section.

:func:`gaitatlas.hybrid.compile.load_kernel` pairs a model with this module
when no section module is given; ``poincare_map`` then reports BAD_START.
"""

from numba import njit

N_REDUCED = 0
NO_SECTION = 1


@njit(cache=True)
def section_start(zr, p, cfg, y, z):
    return NO_SECTION


@njit(cache=True)
def section_stop(cfg):
    return -1, 1


@njit(cache=True)
def section_end(y, z, p, cfg, zr_out):
    return NO_SECTION, 0.0
