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
``ALIASES`` name the patterns of the named gaits. ``HORSE_GAITS`` are the
walk, tölt and trot of the fitting study (docs/models.md Q7, read hind legs
first; ``Q7_ROWS`` holds the rows as printed).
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


# --- the horse gaits of the fitting study (docs/models.md Q7) ---------------------------
#: Q7's parameter rows read as (m1, l_a, j, k_H, k_F, alpha_H, alpha_F, d_COM, t_swing):
#: stiffness and angle of attack of the hind legs first, as in the Q6 table. Checked
#: numerically (docs/quadruped.md, "Horse gaits"): with the stiffnesses swapped no walk
#: is periodic within the box, with the trot's angles swapped no trot.
Q7_FREE = ("j", "k_H", "k_F", "alpha_H", "alpha_F", "d_COM", "l_a")


def q7_params(l_a, j, k_H, k_F, alpha_H, alpha_F, d_COM, t_swing):
    """The trunk and leg parameters of a Q7 row (hind-first reading)."""
    return {"l_a": l_a, "j": j, "k_H": k_H, "k_F": k_F,
            **_alphas(alpha_H, alpha_H, alpha_F, alpha_F), "d_COM": d_COM, "t_swing": t_swing}


#: the rows of Q7 as printed (headless): section state, foot positions [LH, RH, LF, RF],
#: parameters; ``horse_gaits`` starts from them
Q7_ROWS = {
    "horse-walk": ("symmetric-2123",
                   {"xd": 0.2601, "y": 0.9670, "yd": 0.0100, "phi": -0.0208, "phid": 0.0566},
                   (-0.6708, -1.1352, 0.6121, 0.1477),
                   q7_params(1.06, 0.28, 18.31, 24.69, 0.28, 0.28, 0.59, 0.58)),
    "horse-tolt": ("symmetric-2113",
                   {"xd": 0.6818, "y": 0.9685, "yd": 0.0148, "phi": 0.0082, "phid": 0.0349},
                   (-0.5441, -1.0850, -0.3414, 0.1995),
                   q7_params(1.01, 0.42, 20.60, 24.88, 0.24, 0.24, 0.57, 0.41)),
    "horse-trot": ("symmetric-3113",
                   {"xd": 0.5701, "y": 0.9862, "yd": 0.0417, "phi": -0.0126, "phid": 0.0065},
                   (-0.7688, -1.2293, -0.2419, 0.2304),
                   q7_params(0.96, 0.80, 21.46, 19.83, 0.16, 0.20, 0.56, 0.50)),
}

#: the headless tölt: Q7's state (ẋ 0.6818) is on no periodic tölt at its parameters; the
#: family of its pattern there has ẋ >= 0.816 at the section (a fold; beyond it the RH
#: swing timer still runs at the section, pattern symmetric-2313). Found by least
#: squares on the periodicity residual from the printed row (states and the free
#: parameters within ±0.005), followed along the family; this is its point at ẋ = 0.8166.
_TOLT_FOUND = {"xd": 0.8166, "y": 0.9651, "yd": 0.0130, "phi": 0.0139, "phid": 0.1666}
_TOLT_FOUND_POS = (-0.4690, 0.0, 0.0, 0.0)

HORSE_GAITS: dict[str, NamedGait] = {
    "horse-walk": _gait("horse-walk", *Q7_ROWS["horse-walk"][:4], free_params=Q7_FREE,
                        footfalls=("RH", "RF", "LH", "LF"),
                        doc="lateral walk of the fitting study (docs/models.md Q7), as printed"),
    "horse-tolt": _gait("horse-tolt", "symmetric-2113", _TOLT_FOUND, _TOLT_FOUND_POS,
                        Q7_ROWS["horse-tolt"][3], free_params=Q7_FREE,
                        footfalls=("LH", "LF", "RH", "RF"),
                        doc="tölt of the fitting study (docs/models.md Q7): its parameters; "
                            "the printed state is on no tölt, this one was found by search"),
    "horse-trot": _gait("horse-trot", *Q7_ROWS["horse-trot"][:4], timers={"timer_LH": 0.05},
                        free_params=Q7_FREE, footfalls=("LH+RF", "RH+LF"),
                        doc="trot of the fitting study (docs/models.md Q7), as printed; the LH "
                            "swing timer at the section is an unknown"),
}
NAMED_GAITS.update(HORSE_GAITS)

ALIASES = {g.name: g.pattern for g in NAMED_GAITS.values()}
