"""Section hooks for a model that has no Poincaré section.

:func:`gaitatlas.hybrid.compile.load_kernel` pairs a model with this module
when no section module is given; ``poincare_map`` then reports BAD_START.
"""

from gaitatlas.hybrid.model import model_function

N_REDUCED = 0
NO_SECTION = 1


@model_function
def section_start(zr, p, cfg, y, z):
    return NO_SECTION


@model_function
def section_stop(cfg):
    return -1, 1


@model_function
def section_end(y, z, p, cfg, zr_out):
    return NO_SECTION, 0.0
