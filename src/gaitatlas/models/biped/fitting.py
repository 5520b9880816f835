"""The biped's fitting start (docs/fitting.md): a periodic gait of the walking
pattern, with the parameters a fit frees by default."""

from __future__ import annotations

import math

from gaitatlas.fitting.fit import FitStart

#: the walking-pattern start (symmetric-single-double-stance), see docs/fitting.md
WALK = FitStart(
    "symmetric-single-double-stance",
    {"xd": 0.52986063, "yd": -0.19386698, "alpha_l": -0.33827546, "alpha_r": 0.53005971},
    {"k_leg": 20.0, "omega_swing": math.sqrt(5.0)},
    ("k_leg", "omega_swing"),
    "periodic gait of the walking pattern found by a grid over (xd, yd, alpha) and Newton; "
    "its footfalls are 4-beat hopping (see docs/fitting.md: the swing foot cannot pass "
    "under the ground in this model, so there is no walk with touch-down in front)",
)

FIT_STARTS = {"walk": WALK}
