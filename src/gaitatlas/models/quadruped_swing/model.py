"""The declaration of ``quadruped_swing`` (docs/models.md §6, S7): its apex
patterns, starting families (pronking, bounding, trotting and pacing in
place), gait classes and naming, drawing."""

from __future__ import annotations

from types import MappingProxyType

from gaitatlas.models._spring_trunk.declare import SpringTrunkModel, in_place_family
import numpy as np

from gaitatlas.models.base import DemoGait, SectionSymmetry

#: the mirror image at finite J (S7 Decision 11): x → −x turns the trunk round, so each leg
#: plays the part of the leg of the other girdle that keeps the pattern's groups (the
#: girdles' events too); bounding's image is bounding-fore-first, another pattern
_MIRROR_LEGS = {
    "pronking": {"LH": "LF", "RH": "RF", "LF": "LH", "RF": "RH"},
    "trotting": {"LH": "RF", "RF": "LH", "RH": "LF", "LF": "RH"},
    "pacing": {"LH": "LF", "LF": "LH", "RH": "RF", "RF": "RH"},
}
_GIRDLES_SWAPPED = {"H": "F", "F": "H"}
#: the bounds' mirror image at finite J is the other bound's map
_BOUNDS = {"bounding": "bounding-fore-first", "bounding-fore-first": "bounding"}
#: LF <-> RF maps trotting's map onto pacing's and back (Decision 6)
_FORE_LEGS = {"LF": "RF", "RF": "LF"}
_FORE_SWAPPED = {"trotting": "pacing", "pacing": "trotting"}
#: the full strides relabel a girdle's two legs (one group each); the half strides do not
_FULL_STRIDES = ("pronking", "bounding", "bounding-fore-first")
_WITHIN_GIRDLES = ({"LH": "RH", "RH": "LH"}, {"LF": "RF", "RF": "LF"})
#: at J = inf every joint moves with the COM (S7 Decision 1), so a relabelling of legs that
#: keeps the pattern's groups maps its map onto itself (S7 Decision 14): for pronking one
#: hind leg with one fore leg (with the girdles' swaps above: every permutation of the four
#: legs), for trotting and pacing the legs of the other girdle as the finite-J mirror
#: relabels them (the lateral and the diagonal running walks of a trot's split are images)
_RIGID_RELABELS = {
    "pronking": ({"LH": "LF", "LF": "LH"},),
    "trotting": (dict(_MIRROR_LEGS["trotting"]),),
    "pacing": (dict(_MIRROR_LEGS["pacing"]),),
}


def _compose(a, b, pattern=None):
    """The symmetry a ∘ b (b first; None: the identity), into ``pattern``."""
    if b is None:
        return SectionSymmetry(a.matrix, dict(a.legs), pattern)
    legs = {leg: b.legs.get(a.legs.get(leg, leg), a.legs.get(leg, leg))
            for leg in set(a.legs) | set(b.legs)}
    return SectionSymmetry(a.matrix @ b.matrix, {k: v for k, v in legs.items() if k != v}, pattern)


def _closure(gens):
    """Every composition of the pattern's own symmetries ``gens`` but the identity."""
    out = []
    todo = list(gens)
    while todo:
        g = todo.pop(0)
        if np.allclose(g.matrix, np.eye(len(g.matrix))) or any(np.array_equal(g.matrix, h.matrix) for h in out):
            continue
        out.append(g)
        todo += [_compose(g, h) for h in gens]
    return out


def _bounding_state(y0: float, params):
    """Bounding in place at finite J (None at J = inf: the one-coordinate state)."""
    from .families import bounding_in_place

    return bounding_in_place(y0, params)


def _touchdown_symmetries(pattern, keys, params):
    """The symmetries of a pattern of LH's touch-down section (S7 Decision
    16): at J = inf the mirror image x → −x (ẋ, α, α̇ change sign, ẏ stays;
    onto the same pattern: the same legs stand); at every J LF ↔ RF (the
    fore legs share their joint, Decision 6), onto the pattern with LF's
    and RF's parts in stance swapped (lateral-sequence walks onto
    diagonal-sequence ones); and their composition. The finite-J mirror and
    S7 Decision 14's relabellings move LH's part to another leg: they map
    this section onto another leg's touch-down, no symmetry here."""
    from gaitatlas.models._spring_trunk.declare import mirror_matrix, relabel_matrix, rigid

    from .patterns import TOUCHDOWN_LEGS, touchdown_keys

    stance = TOUCHDOWN_LEGS[pattern]
    swapped = {_FORE_LEGS.get(leg, leg) for leg in stance}
    other = next(n for n, legs in TOUCHDOWN_LEGS.items() if set(legs) == swapped)
    gens = []
    if rigid(params):
        gens.append(SectionSymmetry(mirror_matrix(keys, {}), {}))
    if other == pattern:
        gens.append(SectionSymmetry(relabel_matrix(keys, _FORE_LEGS), dict(_FORE_LEGS)))
    out = _closure(gens)
    if other != pattern:
        target = touchdown_keys(TOUCHDOWN_LEGS[other], rigid(params))
        m = SectionSymmetry(relabel_matrix(keys, _FORE_LEGS, target), dict(_FORE_LEGS), other)
        out += [_compose(m, g, other) for g in [None] + out]
    return tuple(out)


class QuadrupedSwing(SpringTrunkModel):
    name = "quadruped_swing"
    dynamics = "gaitatlas.models.quadruped_swing.dynamics"
    summary = "pitching trunk with four passive swing legs: trot, pace, walks, bounds, half-bounds, gallops"
    legs = ("LH", "RH", "LF", "RF")
    # left legs dark, right legs light (hind red, fore blue)
    leg_colors = {"LH": "#8c1a1a", "RH": "#ff9896", "LF": "#1f4e79", "RF": "#9ecae1"}
    contralateral = {"LH": "RH", "RH": "LH", "LF": "RF", "RF": "LF"}
    #: the legs whose angles tell the mirror-image in-place branches apart
    mirror_legs = ("LH", "LF")
    girdles = {"LH": "hind", "RH": "hind", "LF": "fore", "RF": "fore"}
    gait_classes = {
        "pronking in place": "#9edae5",
        "pronking": "#1f77b4",
        "bounding in place": "#ff9896",
        "bounding with gathered suspension": "#9467bd",
        "bounding with extended suspension": "#2ca02c",
        "bounding with two suspensions": "#d62728",
        "half-bound with gathered suspension": "#c5b0d5",
        "half-bound with extended suspension": "#98df8a",
        "half-bound with two suspensions": "#f7b6d2",
        "transverse gallop": "#8c564b",
        "rotary gallop": "#e377c2",
        "trotting in place": "#dbdb8d",
        "trot": "#bcbd22",
        "pacing in place": "#c7c7c7",
        "pace": "#7f7f7f",
        "walk, lateral sequence": "#17becf",
        "walk, diagonal sequence": "#aec7e8",
        "running walk, lateral sequence": "#ff7f0e",
        "running walk, diagonal sequence": "#ffbb78",
    }
    key_labels = {"y": r"$y_0$", "phi": r"$\varphi$", "phid": r"$\dot\varphi$",
                  **{f"alpha_{leg}": rf"$\alpha_{{{leg}}}$" for leg in ("LH", "RH", "LF", "RF")},
                  **{f"alphad_{leg}": rf"$\dot\alpha_{{{leg}}}$" for leg in ("LH", "RH", "LF", "RF")}}
    default_view_3d = ("y", "xd", "alpha_LF")
    atlas_views = ("energy-y", "energy-xd", "energy-alpha_LF", "speed-energy")
    demo_gaits = (DemoGait("trotting", "trot", "trotting"),
                  DemoGait("bounding", "bounding with two suspensions", "bounding"))
    #: pacing is trotting with LF <-> RF relabelled (the model is planar: S7 Decision 6); with
    #: trotting explored before it its branches are the trots' images (M16), stored, not
    #: followed (S7 Decision 13)
    explore_patterns = ("pronking", "bounding", "trotting", "pacing")
    #: S7 Decision 13: the branches leaving each gait class in turns (the in-place families'
    #: chains of splits would otherwise fill the branch budget before the half-bounds' gallops)
    explore_task_order = "novelty"
    #: S7 Decision 17: the branch budget counts the followed branches (most of this model's
    #: branches are mirror images and leg relabellings, stored at the cost of their records)
    explore_branch_budget = "followed"
    #: S7 Decision 18: exact monodromies (generated jacobians.py; M7, M9): 3-4.5 times cheaper
    #: than central differences here, the same classes, and on past kinks where the
    #: differences' corrector stops (M17's stall on a kink was not seen on this model)
    explore_jacobian = "exact"
    #: S7 Decision 17: 100 followed branches hold every class of the default atlas (the walks
    #: from the 66th and 72nd, the half-bound with two suspensions from the 99th) at about
    #: two thirds of the cost of 150
    explore_limits = MappingProxyType({"max_branches": 100})

    def gait_layer(self):
        from .patterns import LAYER

        return LAYER

    def classify(self, pattern, metrics, state=None):
        from .classes import classify

        return classify(pattern, metrics, state)

    def starting_families(self):
        return (
            in_place_family("pronking", "pronking in place: all four legs vertical at rest at the "
                            "apex height y"),
            in_place_family("bounding", "bounding in place: the hind legs, then the fore legs; at "
                            "J = inf legs vertical at rest at the apex height y, at finite J "
                            "pitching (the pairs model's family with the pairs in unison, "
                            "families.bounding_in_place)", _bounding_state),
            in_place_family("trotting", "trotting in place: the diagonal pairs alternate, legs "
                            "vertical at rest at the apex height y"),
            in_place_family("pacing", "pacing in place: the lateral pairs alternate, legs vertical "
                            "at rest at the apex height y (its trunk motion is trotting's)"),
        )

    def section_symmetries(self, pattern, keys, params):
        """The symmetries of ``pattern``'s map (S7 Decision 11): the mirror
        image x → −x — at J = inf as it is (the joints are at the COM; ẋ, α,
        α̇ change sign, no leg is relabelled), at finite J with hip and
        shoulder swapped (pronking, trotting, pacing onto themselves, the
        bounds onto each other) —; for the full strides, whose legs of a
        girdle are in one group, LH ↔ RH and LF ↔ RF (the model is planar:
        the legs of a girdle share their joint), and every composition of
        these; at J = inf the relabellings of legs between the girdles that
        keep the pattern's groups (every joint moves with the COM: S7
        Decision 14; for pronking every permutation of the four legs); and
        LF ↔ RF from trotting onto pacing and back (Decision 6)."""
        from gaitatlas.models._spring_trunk.declare import mirror_matrix, relabel_matrix, rigid

        from .patterns import TOUCHDOWN_LEGS
        if pattern in TOUCHDOWN_LEGS:
            return _touchdown_symmetries(pattern, keys, params)
        gens = []
        if rigid(params):
            gens.append(SectionSymmetry(mirror_matrix(keys, {}), {}))
            gens += [SectionSymmetry(relabel_matrix(keys, legs), legs) for legs in _RIGID_RELABELS.get(pattern, ())]
        elif pattern in _MIRROR_LEGS:
            legs = {**_MIRROR_LEGS[pattern], **_GIRDLES_SWAPPED}
            gens.append(SectionSymmetry(mirror_matrix(keys, legs), legs))
        if pattern in _FULL_STRIDES:
            gens += [SectionSymmetry(relabel_matrix(keys, legs), legs) for legs in _WITHIN_GIRDLES]
        out = _closure(gens)
        if not rigid(params) and pattern in _BOUNDS:
            legs = {**_MIRROR_LEGS["pacing"], **_GIRDLES_SWAPPED}
            m = SectionSymmetry(mirror_matrix(keys, legs), legs)
            out += [_compose(m, g, _BOUNDS[pattern]) for g in [None] + out]
        if pattern in _FORE_SWAPPED:
            out.append(SectionSymmetry(relabel_matrix(keys, _FORE_LEGS), _FORE_LEGS, _FORE_SWAPPED[pattern]))
        return tuple(out)

    def plain_classes(self):
        return ("pronking in place", "bounding in place", "trotting in place", "pacing in place")


MODEL = QuadrupedSwing()
