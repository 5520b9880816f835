"""Model ``bouncing_ball``: a point mass bouncing on rigid ground.

The smallest hybrid system, used to test the engine against closed forms:
y'' = -1 (units of g), impact when y crosses 0 downward, velocity reset
ẏ⁺ = -e ẏ⁻ with restitution ``e``. With e = 1 it conserves E = ½ẏ² + y.
State (y, ẏ); no discrete state besides a bounce counter.
"""

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, Parameter, model_function

N_STATE = 2
N_DISC = 1
N_EVENTS = 2
IMPACT = 0
APEX = 1

#: entries of z that are real functions of the continuous state at events
#: (none): sensitivity coordinates w = (y, zc) of the exact Jacobians
CONTINUOUS_DISC = ()

SPEC = ModelSpec(
    name="bouncing_ball",
    version="1",
    module=__name__,
    state_names=("y", "yd"),
    discrete_names=("bounces",),
    event_names=("impact", "apex"),
    parameters=(
        Parameter("e", 1.0, 0.0, 1.0, doc="coefficient of restitution",
                  low_inclusive=True, high_inclusive=True),
    ),
)


@model_function
def rhs(t, y, z, p, dydt):
    dydt[0] = y[1]
    dydt[1] = -1.0


@model_function
def events(t, y, z, p, g):
    g[IMPACT] = y[0]
    g[APEX] = y[1]


@model_function
def directions(z, p, d):
    d[IMPACT] = -1
    d[APEX] = -1


@model_function
def handle(k, t, y, z, p):
    if k == IMPACT:
        y[1] = -p[0] * y[1]
        z[0] += 1.0
    return 0


@model_function
def group_done(t, y, z, p):
    return 0


@model_function(fastmath=False)
def energy(y, z, p):
    return 0.5 * y[1] * y[1] + y[0]
