"""Named gaits of the quadrupeds (docs/models.md Q6): the starting points of
the literature's table (rows with the fixes noted there) plus a tölt that this
package found by search (the published row is inconsistent): random section
states of the pattern ``symmetric-2113``, least-squares minimisation of the
periodicity residual, Newton; it exists with the trot's parameters and all
angles of attack 0.25 (not with 0.2, where the tölt family of that pattern
only reaches ẋ ≈ 0.46).

Each is a :class:`~gaitatlas.gaits.named.NamedGait` whose state holds the
trunk's section coordinates, the foot positions ``pos_<leg>`` of all four legs
(a pattern uses those of its stance legs) and swing-timer guesses
``timer_<leg>`` (the gallop's are unknowns of the nearest-gait search). The
same table serves ``quadruped_headed`` (its head starts at θ = θ̇ = 0).
``ALIASES`` name the patterns of the named gaits.
"""

from __future__ import annotations

from gaitatlas.gaits.named import NamedGait

from .dynamics import LEG_NAMES


def _gait(name, pattern, state, pos, params, timers=None, free_params=(), footfalls=(), doc=""):
    """A named gait from the table's columns: trunk state, foot positions of
    the legs in LEG_NAMES order, swing-timer guesses (unknowns)."""
    timers = dict(timers or {})
    full = {**state, **{f"pos_{leg}": x for leg, x in zip(LEG_NAMES, pos)}, **timers}
    return NamedGait(name, pattern, full, dict(params), tuple(free_params), tuple(timers),
                     tuple(footfalls), doc)


def _alphas(a, b=None, c=None, d=None):
    if b is None:
        b = c = d = a
    return {"alpha_LH": a, "alpha_RH": b, "alpha_LF": c, "alpha_RF": d}


_TROT_STATE = {"xd": 0.6742, "y": 0.9805, "yd": 0.1011, "phi": 0.0013, "phid": 0.0052}
_TROT_PARAMS = {"l_a": 1.0, "j": 0.6, "k_H": 20.0, "k_F": 21.0, **_alphas(0.2), "d_COM": 0.5,
                "t_swing": 0.51}
_ROUNDED = ("j", "k_H", "k_F", "alpha_H", "alpha_F", "d_COM")
_ROUNDED_4 = ("j", "k_H", "k_F", "alpha_LH", "alpha_RH", "alpha_LF", "alpha_RF", "d_COM")

NAMED_GAITS: dict[str, NamedGait] = {g.name: g for g in (
    _gait("trot", "symmetric-3113", _TROT_STATE, (-0.7088, -1.2472, -0.2318, 0.3066),
          _TROT_PARAMS, footfalls=("LH+RF", "RH+LF"),
          doc="flying trot, periodic as printed (docs/models.md Q6)"),
    _gait("pace", "symmetric-1313", _TROT_STATE, (-1.2472, -0.7088, -0.2318, 0.3066),
          _TROT_PARAMS, footfalls=("LH+LF", "RH+RF"),
          doc="flying pace, the trot's state and parameters with the lateral pairs"),
    _gait("walk", "symmetric-2123",
          {"xd": 0.2551, "y": 0.9670, "yd": 0.0102, "phi": -0.0284, "phid": 0.0616},
          (-0.5754, -1.0730, 0.6622, 0.1646),
          {"l_a": 1.0, "j": 0.42, "k_H": 20.02, "k_F": 21.54, **_alphas(0.3), "d_COM": 0.53,
           "t_swing": 0.63},
          free_params=_ROUNDED, footfalls=("RH", "RF", "LH", "LF"),
          doc="lateral four-beat walk; LF foot position sign fixed (docs/models.md Q6)"),
    _gait("bound", "asymmetric-1133",
          {"xd": 0.4138, "y": 1.0237, "yd": 0.1683, "phi": -0.0560, "phid": 0.3325},
          (-0.9426, -0.9426, 0.4068, 0.4068),
          {"l_a": 1.0, "j": 0.6, "k_H": 20.0, "k_F": 20.0,
           **_alphas(0.09, 0.09, 0.11, 0.11), "d_COM": 0.5, "t_swing": 0.61},
          free_params=_ROUNDED, footfalls=("LH+RH", "LF+RF"),
          doc="bound: hind pair, then fore pair"),
    _gait("gallop", "asymmetric-3323",
          {"xd": 1.4920, "y": 0.9640, "yd": 0.2727, "phi": -0.0511, "phid": 0.1311},
          (-1.2093, -1.4859, 0.3914, 0.1292),
          {"l_a": 1.0, "j": 0.49, "k_H": 12.02, "k_F": 12.54,
           **_alphas(0.34, 0.22, 0.42, 0.35), "d_COM": 0.53, "t_swing": 0.81},
          timers={"timer_LH": 0.23, "timer_RH": 0.36},
          free_params=_ROUNDED_4, footfalls=("RH", "LH", "RF", "LF"),
          doc="transverse gallop; the swing timers at the section are unknowns"),
    _gait("tolt", "symmetric-2113",
          {"xd": 0.6723, "y": 0.9624, "yd": -0.0151, "phi": 0.0173, "phid": 0.1752},
          (-0.3657, 0.0, 0.0, 0.0),
          {**_TROT_PARAMS, **_alphas(0.25)}, footfalls=("LH", "LF", "RH", "RF"),
          doc="four-beat tölt found by search (random section states, least squares, "
              "Newton): the trot's parameters with all angles of attack 0.25; "
              "single-hump forces, pitch within ±0.04 rad, very unstable"),
)}

ALIASES = {g.name: g.pattern for g in NAMED_GAITS.values()}
