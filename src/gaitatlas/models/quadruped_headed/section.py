"""Poincaré section of ``quadruped_headed``: RF lift-off, as for
``quadruped_aoa`` (see :mod:`gaitatlas.models.quadruped_aoa.section`), with the
neck's (θ, θ̇) after φ̇ in the reduced coordinates:

    zr = (ẋ, y, ẏ, φ, φ̇, θ, θ̇, legs' foot positions and timers ...)

The head is a planar body, so left↔right relabelling leaves θ, θ̇ unchanged.
"""

from gaitatlas.hybrid.model import model_function
from gaitatlas.models.quadruped_aoa.section import (  # noqa: F401
    BAD_LENGTH, end_legs, n_leg_keys, section_stop, start_legs,
)
from gaitatlas.models.quadruped_aoa import PHI, PHID, X, XD, Y, YD
from gaitatlas.models.quadruped_headed import THETA, THETAD

N_REDUCED = 10
N_BASE = 7


@model_function
def section_start(zr, p, cfg, y, z):
    if zr.shape[0] != N_BASE + n_leg_keys(cfg):
        return BAD_LENGTH
    y[:] = 0.0
    z[:] = 0.0
    y[X] = 0.0
    y[XD] = zr[0]
    y[Y] = zr[1]
    y[YD] = zr[2]
    y[PHI] = zr[3]
    y[PHID] = zr[4]
    y[THETA] = zr[5]
    y[THETAD] = zr[6]
    return start_legs(zr, N_BASE, p, cfg, y, z)


@model_function
def section_end(y, z, p, cfg, zr_out):
    zr_out[0] = y[XD]
    zr_out[1] = y[Y]
    zr_out[2] = y[YD]
    zr_out[3] = y[PHI]
    zr_out[4] = y[PHID]
    zr_out[5] = y[THETA]
    zr_out[6] = y[THETAD]
    return end_legs(y, z, p, cfg, zr_out, N_BASE)
