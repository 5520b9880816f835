"""Gait layer of the quadrupeds ``quadruped_aoa`` and ``quadruped_headed``
(MODELS.md Q4–Q6): section patterns and the named gaits of the literature.

A quadruped pattern is named by its map and the leg phases at the section
(RF lift-off), in the order LH RH LF RF: ``symmetric-3113`` is the half-stride
map (to the LF lift-off, then relabelling LH↔RH, LF↔RF) of a gait that has LH
in swing, RH and LF ready to touch down when RF lifts off (a trot);
``asymmetric-3323`` is a full-stride map (to the next RF lift-off). RF is
always 3 (it has just lifted off). Aliases name the patterns of the named
gaits: ``trot``, ``pace``, ``walk``, ``tolt``, ``bound``, ``gallop``.

``NAMED_GAITS`` are the starting points of MODELS.md Q6 (table rows, with the
fixes noted there) plus a tölt that this package found by search (the
published row is inconsistent): random section states of the pattern
``symmetric-2113``, least-squares minimisation of the periodicity residual,
Newton; it exists with the trot's parameters and all angles of attack 0.25
(not with 0.2, where the tölt family of that pattern only reaches ẋ ≈ 0.46).

Multipliers (Q5) are reported for the full stride, also for half-stride
patterns: the eigenvalues of J_half(P(z))·J_half(z). Trivial ones:

- +1, the energy family (the model is conservative);
- 0 along the flow: the section is the RF lift-off, after which the RF foot
  no longer acts, so a section state moved along its own trajectory (another
  "RF lift-off" of the same motion) reaches the same next section;
- 0 for every swing timer in the section state that only decides when its leg
  becomes ready (it expires before the touch-down condition, so a small change
  of it changes nothing in the motion);
- if the stride has a flight phase (all feet in the air), the map factors
  through the trunk's flight trajectories (5 trunk coordinates, minus the
  flow direction; 7 − 1 with the head), so its rank is at most 4 (6) and
  the remaining multipliers are 0.

The published multipliers (e.g. the trot's 4.06, 1, 0.56 ± 0.27i) are the
non-zero ones.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models.quadruped_aoa import LEG_NAMES

from .patterns import GaitLayer, Pattern, register_layer
from .sections import quadruped_aoa as _sec

BASE_KEYS = {
    "quadruped_aoa": ("xd", "y", "yd", "phi", "phid"),
    "quadruped_headed": ("xd", "y", "yd", "phi", "phid", "theta", "thetad"),
}
SECTION_MODULE = {
    "quadruped_aoa": "gaitatlas.gaits.sections.quadruped_aoa",
    "quadruped_headed": "gaitatlas.gaits.sections.quadruped_headed",
}
PHASE_NAMES = {1: "ready", 2: "stance", 3: "swing"}

_NAME = re.compile(r"^(symmetric|asymmetric)-([123])([123])([123])3$")

SECTION_REASONS = {
    _sec.BELOW_GROUND: "state below the ground (a hip or shoulder at or below y = 0)",
    _sec.BAD_LENGTH: "wrong number of section coordinates",
    _sec.RF_TOO_HIGH: "the RF shoulder is higher than the rest leg length, so RF cannot lift off "
                      "there (the section is the RF lift-off, l_RF = 1)",
    _sec.STANCE_NOT_COMPRESSED: "a stance leg of the section state is not compressed "
                                "(its foot is at or beyond rest length)",
    _sec.TIMER_EXPIRED: "a swing timer of the section state is not below t_swing (that leg "
                        "would be ready, phase 1)",
    _sec.PHASE_MISMATCH_LH: "footfall sequence broken: LH is not in its section phase at the "
                            "end of the map",
    _sec.PHASE_MISMATCH_LH + 1: "footfall sequence broken: RH is not in its section phase at "
                                "the end of the map",
    _sec.PHASE_MISMATCH_LH + 2: "footfall sequence broken: LF is not in its section phase at "
                                "the end of the map",
    _sec.TERMINAL_NOT_SWING: "the terminal leg is not in swing at the end of the map",
    _sec.BAD_PHASE: "leg phases at the section must be 1 (ready), 2 (stance) or 3 (swing)",
    _sec.NOT_FINITE: "section state values must be finite numbers",
}


def pattern_name(phases: str | tuple[int, ...], symmetric: bool) -> str:
    code = "".join(str(int(c)) for c in phases)
    return f"{'symmetric' if symmetric else 'asymmetric'}-{code}"


def make_pattern(model: str, name: str) -> Pattern | None:
    """The pattern of a name ``(a)symmetric-<phases LH RH LF RF>``, or None."""
    m = _NAME.match(name)
    if not m:
        return None
    half = m.group(1) == "symmetric"
    phases = tuple(int(m.group(i)) for i in (2, 3, 4))
    keys = list(BASE_KEYS[model])
    inert = []
    for leg, ph in zip(LEG_NAMES[:3], phases):
        if ph == 2:
            keys.append(f"pos_{leg}")
        elif ph == 3:
            keys.append(f"timer_{leg}")
            inert.append(f"timer_{leg}")
    desc = ", ".join(f"{leg} {PHASE_NAMES[ph]}" for leg, ph in zip(LEG_NAMES, phases + (3,)))
    doc = (f"section at the RF lift-off with {desc}; "
           + ("half stride to the LF lift-off, then relabelling left-right"
              if half else "full stride to the next RF lift-off"))
    return Pattern(name, 0, tuple(keys), half, doc, model=model,
                   cfg=(1.0 if half else 0.0,) + tuple(float(p) for p in phases),
                   swing_zero=False, full_stride_multipliers=True, inert_keys=tuple(inert),
                   flow_zero=FLOW_ZERO, section_touchdown_leg=None)


FLOW_ZERO = ("section at a lift-off: the RF foot no longer acts, so section states on one "
             "trajectory of the flow lead to the same next section (null vector: the flow)")


def section_flow(pmap, z) -> np.ndarray:
    """d/dt of the section coordinates along the flow at z (pos − x: −ẋ;
    timers: 1)."""
    y, d = pmap.full_state(z)
    f = np.zeros(y.size)
    pmap.model_module.rhs(0.0, y, d, pmap.p, f)
    names = pmap.spec.state_names
    xd = y[names.index("xd")]
    out = []
    for k in pmap.keys:
        if k.startswith("pos_"):
            out.append(-xd)
        elif k.startswith("timer_"):
            out.append(1.0)
        else:
            out.append(f[names.index(k)])
    return np.array(out)


@dataclass(frozen=True)
class NamedGait:
    """A starting point of MODELS.md Q6: section state, foot positions of all
    legs (order LH RH LF RF; only stance legs' are used), swing-timer guesses,
    parameters, and the parameters to free (within a box) by default."""

    name: str
    pattern: str
    state: dict
    pos: tuple[float, float, float, float]
    params: dict
    timers: dict = field(default_factory=dict)
    free_params: tuple[str, ...] = ()
    footfalls: tuple[str, ...] = ()
    doc: str = ""

    def guess(self, keys: tuple[str, ...]) -> dict:
        """Section state in the pattern's keys."""
        out = {}
        for k in keys:
            if k in self.state:
                out[k] = float(self.state[k])
            elif k.startswith("pos_"):
                out[k] = float(self.pos[LEG_NAMES.index(k[4:])])
            elif k.startswith("timer_"):
                out[k] = float(self.timers.get(k, 0.0))
            else:
                out[k] = 0.0
        return out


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
    NamedGait("trot", "symmetric-3113", _TROT_STATE, (-0.7088, -1.2472, -0.2318, 0.3066),
              _TROT_PARAMS, footfalls=("LH+RF", "RH+LF"),
              doc="flying trot, periodic as printed (MODELS.md Q6)"),
    NamedGait("pace", "symmetric-1313", _TROT_STATE, (-1.2472, -0.7088, -0.2318, 0.3066),
              _TROT_PARAMS, footfalls=("LH+LF", "RH+RF"),
              doc="flying pace, the trot's state and parameters with the lateral pairs"),
    NamedGait("walk", "symmetric-2123",
              {"xd": 0.2551, "y": 0.9670, "yd": 0.0102, "phi": -0.0284, "phid": 0.0616},
              (-0.5754, -1.0730, 0.6622, 0.1646),
              {"l_a": 1.0, "j": 0.42, "k_H": 20.02, "k_F": 21.54, **_alphas(0.3), "d_COM": 0.53,
               "t_swing": 0.63},
              free_params=_ROUNDED, footfalls=("RH", "RF", "LH", "LF"),
              doc="lateral four-beat walk; LF foot position sign fixed (MODELS.md Q6)"),
    NamedGait("bound", "asymmetric-1133",
              {"xd": 0.4138, "y": 1.0237, "yd": 0.1683, "phi": -0.0560, "phid": 0.3325},
              (-0.9426, -0.9426, 0.4068, 0.4068),
              {"l_a": 1.0, "j": 0.6, "k_H": 20.0, "k_F": 20.0,
               **_alphas(0.09, 0.09, 0.11, 0.11), "d_COM": 0.5, "t_swing": 0.61},
              free_params=_ROUNDED, footfalls=("LH+RH", "LF+RF"),
              doc="bound: hind pair, then fore pair"),
    NamedGait("gallop", "asymmetric-3323",
              {"xd": 1.4920, "y": 0.9640, "yd": 0.2727, "phi": -0.0511, "phid": 0.1311},
              (-1.2093, -1.4859, 0.3914, 0.1292),
              {"l_a": 1.0, "j": 0.49, "k_H": 12.02, "k_F": 12.54,
               **_alphas(0.34, 0.22, 0.42, 0.35), "d_COM": 0.53, "t_swing": 0.81},
              timers={"timer_LH": 0.23, "timer_RH": 0.36},
              free_params=_ROUNDED_4, footfalls=("RH", "LH", "RF", "LF"),
              doc="transverse gallop; the swing timers at the section are unknowns"),
    NamedGait("tolt", "symmetric-2113",
              {"xd": 0.6723, "y": 0.9624, "yd": -0.0151, "phi": 0.0173, "phid": 0.1752},
              (-0.3657, 0.0, 0.0, 0.0),
              {**_TROT_PARAMS, **_alphas(0.25)}, footfalls=("LH", "LF", "RH", "RF"),
              doc="four-beat tölt found by search (random section states, least squares, "
                  "Newton): the trot's parameters with all angles of attack 0.25; "
                  "single-hump forces, pitch within ±0.04 rad, very unstable"),
)}

ALIASES = {g.name: g.pattern for g in NAMED_GAITS.values()}


FLIGHT_ZERO = ("the stride has a flight phase (all feet in the air): the motion after it is "
               "fixed by the trunk's state on its flight trajectory, so the map's rank is at "
               "most the number of trunk coordinates minus one")


def has_flight(pmap, z) -> bool:
    """Whether one map application from z has an interval with no leg in stance."""
    tr = pmap.trajectory(z, dt_out=0.0)
    names = pmap.spec.discrete_names
    cols = [names.index(f"phase_{leg}") for leg in LEG_NAMES]
    y, d = pmap.full_state(z)
    states = [d] + [e.z for e in tr.events]
    return any(all(st[c] != 2.0 for c in cols) for st in states)


def trivial_zeros(pmap, z, J) -> tuple[str, ...]:
    """Reasons of the structural zero multipliers (see the module doc)."""
    from .gait import structural_zeros

    reasons = list(structural_zeros(pmap, z, J))
    n = len(pmap.keys)
    if has_flight(pmap, z):
        rank_bound = len(BASE_KEYS[pmap.spec.name]) - 1
        reasons += [FLIGHT_ZERO] * max(0, n - rank_bound - len(reasons))
    return tuple(reasons)


SYMMETRY_TOL = 1e-12
PAIR_GROUPS = {"alpha_H": ("alpha_LH", "alpha_RH"), "alpha_F": ("alpha_LF", "alpha_RF")}


def param_groups(pattern: Pattern) -> dict[str, tuple[str, ...]]:
    """Parameters freed together: the angles of attack of a leg pair
    (``alpha_H``, ``alpha_F``); in a symmetric gait a left leg's angle is
    always tied to its right twin (freeing ``alpha_LH`` frees the pair)."""
    groups = dict(PAIR_GROUPS)
    if pattern.half_stride:
        for pair in PAIR_GROUPS.values():
            for name in pair:
                groups[name] = pair
    return groups


def check_params(pattern: Pattern, params) -> None:
    """A symmetric (half-stride, relabelled) map is the model's motion only
    if the model is left-right symmetric: α_LH = α_RH and α_LF = α_RF."""
    if not pattern.half_stride:
        return
    for group, (a, b) in PAIR_GROUPS.items():
        if abs(params[a] - params[b]) > SYMMETRY_TOL:
            raise ParameterError(
                f"pattern {pattern.name} is a symmetric (relabelled half-stride) gait, which "
                f"needs a left-right symmetric model, but {a}={params[a]:g} != {b}={params[b]:g}")


def _layer(model: str) -> GaitLayer:
    return GaitLayer(
        model, SECTION_MODULE[model],
        patterns={},
        reasons=SECTION_REASONS,
        default_pattern="symmetric-3113",
        resolve=lambda name, model=model: make_pattern(model, name),
        aliases=ALIASES,
        flow=section_flow,
        param_groups=param_groups,
        check=check_params,
        zeros=trivial_zeros,
    )


for _model in BASE_KEYS:
    register_layer(_layer(_model))
