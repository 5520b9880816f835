"""What ``quadruped_pairs`` and ``quadruped_swing`` declare alike besides their
dynamics (docs/models.md §6, S1, S5, S6): the apex section's options and
reasons, the in-place families' start and energy, the side of an in-place
split, the flights of a stride and the drawing."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Mapping

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, ParameterError
from gaitatlas.models.base import Model, StartingFamily

from . import section as _sec

if TYPE_CHECKING:
    from gaitatlas.gaits.patterns import Pattern


# -- the apex section (S5) ------------------------------------------------------

#: a foot within this height (l0) of the ground is unarmed at the start or a release (B6)
DEFAULT_ARM_TOLERANCE = 1e-6


def rigid(params: Mapping[str, float]) -> bool:
    """True at J = inf (no pitch coordinates)."""
    return math.isinf(float(params.get("J", math.inf)))


def section_keys(legs) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The apex section's coordinates of these legs: at finite J (ẋ, y, φ, φ̇,
    then α, α̇ of each leg) and at J = inf (without φ, φ̇)."""
    per_leg = tuple(k for leg in legs for k in (f"alpha_{leg}", f"alphad_{leg}"))
    return ("xd", "y", "phi", "phid") + per_leg, ("xd", "y") + per_leg


def apex_patterns(make, names, legs):
    """``(patterns, rigid_patterns, at_params)``: the patterns ``make(name,
    keys)`` of ``names`` with the section coordinates of ``legs`` at finite J
    and at J = inf (:func:`section_keys`), and the gait layer's
    ``specialize``, which gives a pattern with the coordinates of the
    parameters."""
    keys, rigid_keys = section_keys(legs)
    patterns = {n: make(n, keys) for n in names}
    rigid_patterns = {n: make(n, rigid_keys) for n in names}

    def at_params(pattern: Pattern, params: Mapping[str, float]) -> Pattern:
        return (rigid_patterns if rigid(params) else patterns)[pattern.name]

    return patterns, rigid_patterns, at_params


def section_options(model: str):
    """The gait layer's ``options`` of ``model``: :func:`apex_section_options`."""

    def options(options: dict) -> dict:
        return apex_section_options(options, model)

    return options


def apex_section_options(options: dict, model: str) -> dict:
    """The apex section's options (``arm_tolerance``, and ``arming``:
    'passing' or 'b6', applied when a held leg is released), with their
    defaults, checked; ``model`` is named in the error."""
    out = {"arm_tolerance": DEFAULT_ARM_TOLERANCE, "arming": "passing"}
    extra = set(options) - set(out)
    if extra:
        raise ParameterError(f"section option(s) {', '.join(sorted(extra))} do not apply to "
                             f"{model}; known: arm_tolerance, arming")
    out.update(options)
    if not (0 <= out["arm_tolerance"] < 0.1):
        raise ParameterError(f"arm_tolerance={out['arm_tolerance']:g} is outside [0, 0.1)")
    if out["arming"] not in ("passing", "b6"):
        raise ParameterError(f"arming={out['arming']!r} must be 'passing' or 'b6'")
    return out


def section_reasons(n_legs: int, leg: str) -> dict[int, str]:
    """What the apex section's codes mean for n legs (``leg``: what the model
    calls one, for "a leg is in stance at the final apex")."""
    return {
        _sec.BELOW_GROUND: "state below the ground (a hip or shoulder at or below y = 0)",
        _sec.BAD_LENGTH: f"wrong number of section coordinates ({4 + 2 * n_legs} for finite J, "
                         f"{2 + 2 * n_legs} without phi, phid for J = inf)",
        _sec.NOT_FINITE: "section state values must be finite numbers",
        _sec.STANCE_AT_END: f"a {leg} is in stance at the final apex",
    }


# -- the in-place families (§6 Decision 5) ----------------------------------------

#: the apex height (l0) where the in-place scans start: a short flight (E = y0)
IN_PLACE_START = 1.02


def apex_energy(y0: float) -> float:
    """Energy (M g l0) of an in-place motion with its apex at height y0 (at rest there)."""
    return float(y0)


def in_place_family(pattern: str, doc: str, state=None) -> StartingFamily:
    """The scan of an in-place motion of ``pattern`` in its apex height y
    from :data:`IN_PLACE_START` upwards (``state``: the section state at a
    height, where it is not the legs vertical at rest)."""
    return StartingFamily(pattern, "y", IN_PLACE_START, apex_energy, doc, at_energy=apex_energy,
                          direction=1, state=state, report_end=True)


def in_place_side(state: Mapping[str, float], hind: str, fore: str) -> float:
    """α_fore − α_hind of the legs ``hind`` and ``fore``; 0 on the pitching
    bounding in place of finite J, whose apex is symmetric under the
    fore–aft mirror with time reversal (φ = 0, α_fore = −α_hind,
    α̇_fore = α̇_hind, φ̇ ≠ 0: its own mirror image)."""
    g = state.get
    a_h, a_f, ad_h, ad_f = f"alpha_{hind}", f"alpha_{fore}", f"alphad_{hind}", f"alphad_{fore}"
    if ("phid" in state and abs(g("phid")) > 1e-6 and abs(g("phi")) < 1e-6
            and abs(g(a_f) + g(a_h)) < 1e-6 and abs(g(ad_f) - g(ad_h)) < 1e-6):
        return 0.0
    return float(g(a_f, 0.0) - g(a_h, 0.0))


class SpringTrunkModel(Model):
    """What the declarations of the models on a trunk with spring legs share:
    the section time, the in-place side of the legs ``mirror_legs`` (hind,
    fore), its names and the drawing."""

    doc_section = "§6"
    section_time_key = "t_apex"
    mirror_legs: tuple[str, str] = ("H", "F")

    def in_place_side(self, state):
        """α_fore − α_hind (:func:`in_place_side`; 0 on the pitching bounding in
        place of finite J, its own mirror image)."""
        return in_place_side(state, *self.mirror_legs)

    def in_place_side_names(self):
        return ("with extended suspension", "with gathered suspension")

    def skeleton(self, y, z, p):
        return trunk_skeleton(y, z, self.spec, p)


# -- the mirror image (S7 Decision 11) -----------------------------------------------

def mirror_matrix(keys, legs: Mapping[str, str]) -> np.ndarray:
    """The signed permutation of the section coordinates ``keys`` of the
    mirror image x → −x: ẋ, φ, φ̇ and every leg's α, α̇ change sign, y and ẏ stay;
    leg ``a`` takes the coordinates of ``legs.get(a, a)`` (at finite J the
    mirror turns the trunk round: hip and shoulder trade places)."""
    keys = list(keys)
    index = {k: i for i, k in enumerate(keys)}
    S = np.zeros((len(keys), len(keys)))
    for i, k in enumerate(keys):
        q, _, leg = k.partition("_")
        if q in ("alpha", "alphad"):
            S[i, index[f"{q}_{legs.get(leg, leg)}"]] = -1.0
        else:
            S[i, i] = 1.0 if k in ("y", "yd") else -1.0
    return S


def relabel_matrix(keys, legs: Mapping[str, str], target=None) -> np.ndarray:
    """The permutation of the section coordinates ``keys`` in which leg ``a``
    takes the coordinates of ``legs.get(a, a)`` (nothing changes sign), into
    the coordinates ``target`` of another pattern (None: ``keys``; a leg
    standing at a touch-down section has no α̇ among them)."""
    keys = list(keys)
    target = keys if target is None else list(target)
    index = {k: i for i, k in enumerate(keys)}
    S = np.zeros((len(target), len(keys)))
    for i, k in enumerate(target):
        q, _, leg = k.partition("_")
        S[i, index[f"{q}_{legs.get(leg, leg)}"] if q in ("alpha", "alphad") else index[k]] = 1.0
    return S


# -- gait classes (S6) --------------------------------------------------------------

#: legs whose section angles differ by more than this (rad) are split
SPLIT_ANGLE = 1e-5


def angles_split(state, a: str, b: str) -> bool:
    """True if legs ``a`` and ``b``'s angles are in the section state and differ."""
    if not state or f"alpha_{a}" not in state or f"alpha_{b}" not in state:
        return False
    return abs(state[f"alpha_{a}"] - state[f"alpha_{b}"]) > SPLIT_ANGLE


def _in_stance(feet, t, T) -> bool:
    for f in feet:
        a, b = f.touchdown, f.liftoff
        if (a <= t < b) if b >= a else (t >= a or t < b):
            return True
    return False


def flights(feet, T, tol=1e-7):
    """The legs whose touch-downs end a flight, one tuple per flight (in stride
    order; legs landing within ``tol`` T of each other end the same one)."""
    eps = tol * max(T, 1.0)
    ends = sorted(f.touchdown for f in feet if not _in_stance(feet, (f.touchdown - eps) % T, T))
    groups: list[list[float]] = []
    for t in ends:
        if groups and t - groups[-1][-1] <= eps:
            groups[-1].append(t)
        else:
            groups.append([t])
    return [tuple(sorted({f.leg for f in feet if any(abs(f.touchdown - t) <= eps for t in g)}))
            for g in groups]


# -- drawing (S1) ------------------------------------------------------------------

def trunk_skeleton(y: np.ndarray, z: np.ndarray, spec: ModelSpec, p: np.ndarray):
    """What a figure draws: the trunk from hip to shoulder at its pitch, the
    legs whose names end in H at the hip (COM − l_b (cos φ, sin φ)), the
    others at the shoulder (COM + l_b (cos φ, sin φ)); a swing foot at joint
    + (sin ψ, −cos ψ) with ψ = α + φ, a stance foot at (foot_i, 0)."""
    from gaitatlas.viz.skeleton import Pose, columns, feet_at, legs_of, parameter, stance_masks

    y, z, col, dcol = columns(y, z, spec)
    x, yy, phi = col("x"), col("y"), col("phi")
    lb = parameter(spec, p, "l_b")
    axis = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    com = np.stack([x, yy], axis=1)
    hip, shoulder = com - lb * axis, com + lb * axis
    legs = legs_of(spec)
    joints = {leg: (hip if leg.endswith("H") else shoulder) for leg in legs}
    stance = stance_masks(z, spec)
    feet = feet_at(joints, {leg: col(f"alpha_{leg}") + phi for leg in legs}, stance,
                   {leg: dcol(f"foot_{leg}") for leg in legs})
    return Pose(com=com, trunk=np.stack([hip, shoulder], axis=1), joints=joints, feet=feet,
                stance=stance, rest_length={leg: 1.0 for leg in legs})
