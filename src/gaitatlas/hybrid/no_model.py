"""The engine template's stand-in model: no motion, no events.

:mod:`gaitatlas.hybrid._kernel_template` imports a model's compiled
functions by name; :mod:`gaitatlas.hybrid.compile` replaces that import block
with the real model's for every kernel it builds. This module fills the block
in the template itself, so the template stays an importable module (its
source is read from the imported module) without naming any model.
"""

from gaitatlas.hybrid.model import model_function

N_STATE = 1
N_DISC = 1
N_EVENTS = 1


@model_function
def rhs(t, y, z, p, dydt):
    dydt[0] = 0.0


@model_function
def events(t, y, z, p, g):
    g[0] = 1.0


@model_function
def directions(z, p, d):
    d[0] = 0


@model_function
def handle(k, t, y, z, p):
    return 0


@model_function
def group_done(t, y, z, p):
    return 0
