"""The declaration of ``quadruped_pairs`` (docs/models.md §6): its apex
patterns, starting families (pronking and bounding in place), gait classes
and naming, drawing."""

from __future__ import annotations

from gaitatlas.models._spring_trunk.declare import SpringTrunkModel, in_place_family
from gaitatlas.models.base import DemoGait


def _bounding_state(y0: float, params):
    """Bounding in place at finite J (None at J = inf: the one-coordinate state)."""
    from .families import bounding_in_place

    return bounding_in_place(y0, params)


class QuadrupedPairs(SpringTrunkModel):
    name = "quadruped_pairs"
    dynamics = "gaitatlas.models.quadruped_pairs.dynamics"
    summary = "pitching trunk with two passive swing-leg pairs (hind, fore): pronking, bounding"
    legs = ("F", "H")
    leg_colors = {"F": "#1f77b4", "H": "#d62728"}
    contralateral = {}
    #: the legs whose angles tell the mirror-image in-place branches apart
    mirror_legs = ("H", "F")
    girdles = {"H": "hind", "F": "fore"}
    gait_classes = {
        "pronking in place": "#9edae5",
        "pronking": "#1f77b4",
        "bounding in place": "#ff9896",
        "bounding with gathered suspension": "#9467bd",
        "bounding with extended suspension": "#2ca02c",
        "bounding with two suspensions": "#d62728",
    }
    key_labels = {"y": r"$y_0$", "phi": r"$\varphi$", "phid": r"$\dot\varphi$",
                  "alpha_H": r"$\alpha_H$", "alpha_F": r"$\alpha_F$",
                  "alphad_H": r"$\dot\alpha_H$", "alphad_F": r"$\dot\alpha_F$"}
    default_view_3d = ("y", "xd", "alpha_F")
    #: the literature's diagrams: apex height, forward speed and front-leg angle against energy
    atlas_views = ("energy-y", "energy-xd", "energy-alpha_F", "speed-energy")
    demo_gaits = (DemoGait("pronking", "pronking", "pronking"),
                  DemoGait("bounding", "bounding with two suspensions", "bounding"))
    explore_patterns = ("pronking", "bounding")

    def gait_layer(self):
        from .patterns import LAYER

        return LAYER

    def classify(self, pattern, metrics, state=None):
        from .classes import classify

        return classify(pattern, metrics, state)

    def starting_families(self):
        return (
            in_place_family("pronking", "pronking in place: both pairs vertical at rest at the "
                            "apex height y"),
            in_place_family("bounding", "bounding in place: the hind pair, then the fore pair; at "
                            "J = inf legs vertical at rest at the apex height y, at finite J "
                            "pitching (families.bounding_in_place)", _bounding_state),
        )

    def plain_classes(self):
        return ("pronking in place", "bounding in place")


MODEL = QuadrupedPairs()
