"""The variational template's stand-in model Jacobians (one state, no zc).

:mod:`gaitatlas.hybrid._variational_template` imports a model's Jacobians by
name; :func:`gaitatlas.hybrid.compile.load_variational` replaces that import
block with the real model's. This module fills the block in the template
itself, so the template stays importable without naming any model.
"""

import numpy as np

from gaitatlas.hybrid.model import model_function
from gaitatlas.hybrid.no_model import (  # noqa: F401
    N_DISC, N_EVENTS, N_STATE, events, handle, rhs,
)

N_PARAM = 1
ZC = np.zeros(0, dtype=np.int64)
N_ZC = 0
N_W = 1


@model_function
def rhs_jacobian(t, y, z, p, A):
    A[:] = 0.0


@model_function
def rhs_jacobian_tangent(t, y, z, p, Ty, Tc, m, out):
    for i in range(N_STATE * m):
        out[i] = 0.0


@model_function
def rhs_param_jacobian(t, y, z, p, B):
    B[:] = 0.0


@model_function
def event_gradient(k, t, y, z, p, dg):
    dg[:] = 0.0


@model_function
def event_param_gradient(k, t, y, z, p, dgp):
    dgp[:] = 0.0


@model_function
def handle_jacobian(k, t, y, z, p, R):
    R[:] = 0.0
    R[0, 0] = 1.0


@model_function
def handle_param_jacobian(k, t, y, z, p, Rp):
    Rp[:] = 0.0
