"""The periodicity equations with free parameters: residual and Jacobian.

Shared by the nearest-gait search (gaits/nearest.py) and the GRF fit
(fitting/fit.py), which both solve P(z; p) − z = 0 (MODELS.md M5) for some
state coordinates and some parameter groups at once.
"""

from __future__ import annotations

import numpy as np

from .poincare import PoincareMap


def periodicity_system(pmap: PoincareMap, z, p, state_idx, param_groups, fd_step: float = 1e-6):
    """(P(z) − z, its Jacobian with respect to the free unknowns).

    The unknowns are the state coordinates ``z[state_idx]`` and, for each
    index array in ``param_groups``, one common change of those parameters
    (a group such as both legs' stiffness moves together). Columns: the
    monodromy minus identity for the states (central differences, relative
    step ``fd_step``), then central differences of P in each parameter group
    (step ``fd_step * max(1, |p_group|)``). ``pmap.p`` is left at ``p``.
    Raises :class:`MapFailure` or :class:`ParameterError` where a map fails.
    """
    z = np.asarray(z, float)
    p = np.asarray(p, float)
    pmap.p = p
    try:
        J, pz = pmap.jacobian(z, fd_step)
        A = np.zeros((z.size, len(state_idx) + len(param_groups)))
        A[:, :len(state_idx)] = (J - np.eye(z.size))[:, state_idx]
        for col, idx in enumerate(param_groups, start=len(state_idx)):
            h = fd_step * max(1.0, float(np.max(np.abs(p[idx]))))
            pp, pmn = p.copy(), p.copy()
            pp[idx] += h
            pmn[idx] -= h
            pmap.p = pp
            fp = pmap.image(z)
            pmap.p = pmn
            fm = pmap.image(z)
            A[:, col] = (fp - fm) / (2 * h)
    finally:
        pmap.p = p
    return pz - z, A
