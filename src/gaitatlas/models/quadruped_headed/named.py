"""Named gaits of ``quadruped_headed`` (docs/models.md §5, Q7): the horse walk,
tölt and trot of the fitting study with the head and neck, plus the starting
points of ``quadruped_aoa`` (Q6; their head starts level and at rest, θ = θ̇ = 0).

Q7's headed rows are read like the headless ones (hind legs first, see
:mod:`gaitatlas.models.quadruped_aoa.named`) with the head's parameters in the
printed order (m2 = 1 − m1, l2, j2, k_head, θ_rest): of the last four values
only the last lies near the printed neck angle θ in all three rows (within
0.06 rad; the others are 0.23–2.5 rad away), so it is the rest angle; the
mean neck angle of each gait found is θ_rest minus the static sag under the
head's weight, m2 l2 cos(φ + θ) / k_head, to within 0.01 rad (tested).

The printed states are on no periodic gait of this model at the printed
parameters (the map from them returns the neck speed off by up to 0.8 rad per
unit time, and Newton from there stalls), so each gait here was reached by a
path that starts on a periodic gait and ends at the printed parameters
(docs/quadruped.md, "The headed horse gaits"):

- trot: least squares on the periodicity residual from the printed row (all
  states and the parameters within ±0.005), then the map's state at the
  printed parameters;
- tölt: continuation in the head's mass from the headless ``horse-tolt``:
  m2, j2 and k_head scaled by s from 0 to 1 at fixed total mass, the trunk's
  parameters moved linearly from the headless row's to the headed row's, φ̇ at
  the section held at 0.1666 (pseudo-arclength in s);
- walk: least squares from the printed row with the parameters within ±0.01,
  then continuation in the parameters to the printed ones (ẋ held). (The
  continuation in head mass from the headless walk folds back at once: at
  s = 0.002 with ẋ held, at s = 0.05 with the energy held.)

Each state is the gait's section state rounded to four decimals; the default
search frees the trunk's parameters within ±0.005 to land on the exact gait.
"""

from __future__ import annotations

from gaitatlas.gaits.named import NamedGait
from gaitatlas.models.quadruped_aoa.named import HORSE_GAITS as _HEADLESS_HORSE
from gaitatlas.models.quadruped_aoa.named import NAMED_GAITS as _Q6
from gaitatlas.models.quadruped_aoa.named import Q7_FREE, q7_params


def _head(m_head, l_head, j_head, k_head, theta_rest):
    return {"m_head": m_head, "l_head": l_head, "j_head": j_head, "k_head": k_head,
            "theta_rest": theta_rest}


#: the headed rows of Q7 as printed: section state (with θ, θ̇), foot positions
#: [LH, RH, LF, RF], parameters (trunk, legs, head)
Q7_HEADED_ROWS = {
    "horse-walk": ("symmetric-2123",
                   {"xd": 0.3236, "y": 0.9604, "yd": -0.0045, "phi": -0.0351, "phid": 0.0731,
                    "theta": 0.4186, "thetad": -0.2921},
                   (-0.5519, -1.0877, 0.6611, 0.1253),
                   {**q7_params(0.95, 0.25, 14.26, 15.50, 0.33, 0.33, 0.52, 0.55),
                    **_head(0.13, 0.69, 0.07, 1.30, 0.38)}),
    "horse-tolt": ("symmetric-2113",
                   {"xd": 0.8737, "y": 0.9656, "yd": 0.0182, "phi": 0.0076, "phid": 0.0334,
                    "theta": 0.7927, "thetad": -0.1942},
                   (-0.5364, -1.1057, -0.2537, 0.3156),
                   {**q7_params(1.13, 0.67, 18.65, 23.33, 0.27, 0.25, 0.51, 0.42),
                    **_head(0.11, 0.51, 0.22, 3.25, 0.85)}),
    "horse-trot": ("symmetric-3113",
                   {"xd": 0.6490, "y": 0.9866, "yd": 0.0393, "phi": -0.0103, "phid": 0.0064,
                    "theta": 0.3388, "thetad": -0.0329},
                   (-0.7914, -1.2533, -0.0792, 0.3960),
                   {**q7_params(1.15, 1.15, 25.18, 21.87, 0.16, 0.20, 0.49, 0.43),
                    **_head(0.14, 0.74, 0.11, 2.37, 0.39)}),
}

#: the section states reached (see the module doc), four decimals
_FOUND = {
    "horse-walk": {"xd": 0.4246, "y": 0.9482, "yd": -0.0391, "phi": -0.0206, "phid": 0.1860,
                   "theta": 0.3256, "thetad": -0.3325, "pos_LH": -0.6412, "pos_LF": 0.6275},
    "horse-tolt": {"xd": 0.8540, "y": 0.9589, "yd": 0.0281, "phi": 0.0130, "phid": 0.1666,
                   "theta": 0.8161, "thetad": -0.2618, "pos_LH": -0.4488},
    "horse-trot": {"xd": 0.6541, "y": 0.9889, "yd": 0.1184, "phi": -0.0178, "phid": 0.0122,
                   "theta": 0.3344, "thetad": -0.0993, "timer_LH": 0.0603},
}

_PATHS = {
    "horse-walk": "least squares (parameters within ±0.01), then continuation to the printed "
                  "parameters",
    "horse-tolt": "continuation in head mass from the headless horse-tolt",
    "horse-trot": "least squares on the periodicity residual from the printed row",
}


def _headed(name: str) -> NamedGait:
    pattern, _, _, params = Q7_HEADED_ROWS[name]
    state = dict(_FOUND[name])
    unknown = tuple(k for k in state if k.startswith("timer_"))
    return NamedGait(name, pattern, state, params, Q7_FREE, unknown,
                     _HEADLESS_HORSE[name].footfalls,
                     f"{name[6:]} of the fitting study with head and neck (docs/models.md Q7) at "
                     f"the printed parameters; reached by {_PATHS[name]}")


HORSE_GAITS: dict[str, NamedGait] = {n: _headed(n) for n in Q7_HEADED_ROWS}

NAMED_GAITS: dict[str, NamedGait] = {
    **{n: g for n, g in _Q6.items() if n not in HORSE_GAITS}, **HORSE_GAITS}
