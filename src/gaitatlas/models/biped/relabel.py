"""The same gait seen from the other leg's touch-down (the biped's double-stance sections).

A double-stance section (docs/models.md B7) starts at the touch-down of the
section leg with the other leg in stance. Next to a branch point one side of
the new branch may have the other leg land *after* the section leg: the
section cannot hold those gaits as they are, but by the model's left/right
symmetry they are gaits whose other leg lands first, seen from the other
leg's touch-down. :func:`relabelled_state` follows the motion from a section
state to the other leg's next touch-down with the section leg in stance and
returns the section state there with the legs' labels swapped
(``MODEL.relabel_seed``).
"""

from __future__ import annotations

import numpy as np

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.simulate import simulate

STANCE = 2.0


def relabelled_state(pmap: PoincareMap, z, other: str, t_max: float = 30.0) -> np.ndarray | None:
    """Section coordinates of the other leg's next touch-down, legs relabelled.

    ``other`` is the leg that was in the air at the section leg's touch-down
    (``"l"`` or ``"r"``). Returns None if that leg does not touch down with
    the section leg in stance within ``t_max`` (or within 40 events). Works
    for models with the biped's naming: discrete ``phase_<leg>``,
    ``foot_<leg>``, ``stop_rule``; states ``x``, ``y``, ``xd``, ``yd``.
    """
    if other not in ("l", "r"):
        raise ValueError(f"other must be 'l' or 'r', got {other!r}")
    sec = "r" if other == "l" else "l"
    names, dn = pmap.spec.state_names, pmap.spec.discrete_names
    y, d = pmap.full_state(z)
    d = d.copy()
    d[dn.index("stop_rule")] = 0  # run past the section's own terminal event
    tr = simulate(pmap.spec, y, d, pmap.p, dt_out=0, t_max=t_max, max_events=40,
                  rtol=pmap.rtol, atol=pmap.atol)
    for e in tr.events:
        if (e.name == f"touchdown_{other}" and e.z[dn.index(f"phase_{other}")] == STANCE
                and e.z[dn.index(f"phase_{sec}")] == STANCE):
            x, height = e.y[names.index("x")], e.y[names.index("y")]
            state = {
                "xd": e.y[names.index("xd")], "yd": e.y[names.index("yd")],
                # the landing leg becomes the section leg r, the stance leg l
                "alpha_r": float(np.arctan2(e.z[dn.index(f"foot_{other}")] - x, height)),
                "alpha_l": float(np.arctan2(e.z[dn.index(f"foot_{sec}")] - x, height)),
            }
            return pmap.vector({k: v for k, v in state.items() if k in pmap.keys})
    return None
