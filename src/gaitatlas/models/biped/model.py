"""The declaration of the ``biped`` (docs/models.md §2): patterns, starting
families, gait classes and naming, drawing, fitting."""

from __future__ import annotations

from gaitatlas.models.base import DemoExtra, DemoGait, Model, StartingFamily

PATTERN_NAMES = ("symmetric-single-stance", "asymmetric-double-stance", "symmetric-double-stance",
                 "symmetric-single-double-stance")


def _in_place_energy(yd: float) -> float:
    """Energy (M g l0) of bouncing in place that touches down at y = 1 with ẏ = yd."""
    return 1.0 + 0.5 * yd * yd


def _in_place_touchdown_speed(energy: float) -> float:
    """The touch-down speed ẏ < 0 of bouncing in place with that energy (its
    inverse; ẏ = −1e-3 for energies at or below the standing one, 1)."""
    import numpy as np

    return -np.sqrt(max(2 * (energy - 1.0), 1e-6))


#: the apex height (l0) the apex section's in-place families start from (B10)
APEX_IN_PLACE_START = 1.0002


def _apex_energy(y: float) -> float:
    """Energy (M g l0) of an in-place apex at height y, legs vertical at rest (its own inverse)."""
    return float(y)


class Biped(Model):
    name = "biped"
    dynamics = "gaitatlas.models.biped.dynamics"
    summary = "passive swing-leg biped: point-mass trunk, two spring legs with hip springs"
    doc_section = "§2"
    legs = ("l", "r")
    leg_colors = {"l": "#1f77b4", "r": "#d62728"}
    contralateral = {"l": "r", "r": "l"}
    fit_single_leg = "r"
    gait_classes = {
        "running in place": "#ff9896",
        "running": "#d62728",
        "grounded running": "#8c1a1b",
        "hopping in place": "#9edae5",
        "hopping": "#1f77b4",
        "galloping in place": "#c5b0d5",
        "bipedal galloping (leaping)": "#9467bd",
        "bipedal galloping (two flight phases)": "#5b3a8a",
        "skipping in place": "#98df8a",
        "skipping": "#2ca02c",
        "4-beat hopping": "#ff7f0e",
        "level walking": "#e377c2",
        "double-humped walking": "#8c564b",
        "triple-humped walking": "#bcbd22",
    }
    key_labels = {"alpha_l": r"$\alpha_l$", "alpha_r": r"$\alpha_r$",
                  "alphad_l": r"$\dot\alpha_l$", "alphad_r": r"$\dot\alpha_r$"}
    default_view_3d = ("yd", "xd", "alpha_r")
    demo_gaits = (
        DemoGait("running", "running", "symmetric-single-stance"),
        DemoGait("hopping", "hopping", "asymmetric-double-stance"),
        DemoGait("skipping", "skipping", "symmetric-double-stance"),
        DemoGait("galloping", "bipedal galloping (leaping)", "asymmetric-double-stance"),
        DemoGait("walking", "double-humped walking", "symmetric-single-double-stance"),
        DemoGait("walking-triple", "triple-humped walking", "symmetric-single-double-stance"),
    )
    # the classic SLIP walk, for comparison with the swing-leg biped's walks
    demo_extras = (DemoExtra("walking-slip", "biped_slip", "walk", fix="xd"),)
    explore_patterns = PATTERN_NAMES

    def gait_layer(self):
        from .patterns import LAYER

        return LAYER

    def classify(self, pattern, metrics, state=None):
        from .classes import classify

        return classify(pattern, metrics, state)

    def starting_families(self):
        touchdown = tuple(StartingFamily(p, "yd", -0.02, _in_place_energy,
                                         "bouncing in place: all legs vertical, touch-down at y = 1",
                                         at_energy=_in_place_touchdown_speed)
                          for p in PATTERN_NAMES)
        # the apex section (B10): the same in-place orbits seen at their apex,
        # both legs vertical at rest; E = y there
        apex = tuple(StartingFamily(p, "y", APEX_IN_PLACE_START, _apex_energy, doc,
                                    at_energy=_apex_energy, direction=1)
                     for p, doc in (("apex", "hopping in place: both legs vertical at rest at the "
                                             "apex height y"),
                                    ("apex-alternating", "running in place: both legs vertical at "
                                                         "rest at the apex height y")))
        return touchdown + apex

    def in_place_side(self, state):
        return float(state.get("alpha_l", 0.0) - state.get("alpha_r", 0.0))

    def in_place_side_names(self):
        return ("left leg in front", "right leg in front")

    def plain_classes(self):
        return ("hopping in place", "running in place")

    def relabel_seed(self, pmap, z, outcome):
        from .relabel import relabelled_state
        from .section import LEFT_NOT_IN_STANCE, RIGHT_NOT_IN_STANCE

        leg = {LEFT_NOT_IN_STANCE: "l", RIGHT_NOT_IN_STANCE: "r"}.get(getattr(outcome, "section_code", None))
        if leg is None:
            return None
        return relabelled_state(pmap, z, leg)

    def point_gait(self, pattern, state, params):
        from .scheduled import SCHEDULED_PATTERN, ScheduledGait

        return ScheduledGait(params, state) if pattern == SCHEDULED_PATTERN else None

    def explore_stages(self):
        from .scheduled_stage import scheduled_stage

        return (scheduled_stage,)

    def skeleton(self, y, z, p):
        from .skeleton import biped_skeleton

        return biped_skeleton(y, z, self.spec, p)

    def fit_starts(self):
        from .fitting import FIT_STARTS

        return FIT_STARTS


MODEL = Biped()
