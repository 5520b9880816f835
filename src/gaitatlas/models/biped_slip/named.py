"""Named gaits of ``biped_slip``, found with this package (listed in
docs/quadruped.md): a self-stable run (apex height 1, multiplier 0.70) and a
walk with double-humped forces (unstable, |multipliers| 1.31)."""

from __future__ import annotations

from gaitatlas.gaits.named import NamedGait

NAMED_GAITS: dict[str, NamedGait] = {g.name: g for g in (
    NamedGait("run", "running", {"xd": 1.79, "y": 1.0}, {"k_leg": 20.0, "alpha0": 0.5},
              doc="self-stable run at k_leg = 20, alpha0 = 0.5 (apex height 1, multiplier 0.70)"),
    NamedGait("walk", "walking", {"xd": 0.3, "y": 0.96, "yd": 0.0},
              {"k_leg": 20.0, "alpha0": 0.35},
              doc="walk with double-humped forces at k_leg = 20, alpha0 = 0.35 "
                  "(unstable, |multipliers| 1.31)"),
)}
