"""The declaration of the ``hopper`` (docs/new-model.md): its gait layer,
starting family, gait classes, branch naming, drawing and atlas views."""

from __future__ import annotations

import numpy as np

from gaitatlas.models.base import DemoGait, Model, StartingFamily

from . import section

#: |speed| (√(g l0)) below which a hop is hopping in place
IN_PLACE_SPEED = 1e-6


def in_place_energy(yd: float) -> float:
    """Energy (M g l0) of hopping in place that touches down at y = 1 with ẏ = yd (P9)."""
    return 1.0 + 0.5 * yd * yd


class Hopper(Model):
    name = "hopper"
    dynamics = "gaitatlas.models.hopper.dynamics"
    summary = "one-legged spring-mass hopper with a passive swing leg (the tutorial model)"
    doc_section = "§8"
    legs = ("leg",)
    leg_colors = {"leg": "#1f77b4"}
    gait_classes = {"hopping in place": "#9edae5", "hopping": "#1f77b4"}
    key_labels = {"alpha_leg": r"$\alpha$", "alphad_leg": r"$\dot\alpha$"}
    default_view_3d = ("yd", "xd", "alpha_leg")
    demo_gaits = (DemoGait("hopping", "hopping", "hop"),)
    explore_patterns = ("hop",)

    def gait_layer(self):
        from gaitatlas.gaits.patterns import GaitLayer, Pattern

        hop = Pattern(
            "hop", 0, ("xd", "yd", "alpha_leg"), False,
            "a full stride from a touch-down to the next touch-down (P8)",
            model=self.name, cfg=(0.0,), swing_zero=False, section_touchdown_leg="leg")
        reasons = {
            section.BELOW_GROUND: "state below the ground (|alpha_leg| must be < pi/2 "
                                  "so that y = cos(alpha_leg) > 0)",
            section.BAD_LENGTH: "wrong number of section coordinates",
        }
        return GaitLayer(self.name, section.__name__, {"hop": hop}, reasons, "hop")

    def classify(self, pattern, metrics, state=None):
        return "hopping in place" if abs(metrics.speed) < IN_PLACE_SPEED else "hopping"

    def starting_families(self):
        return (StartingFamily("hop", "yd", -0.02, in_place_energy,
                               "hopping in place: the leg vertical, touch-down at y = 1"),)

    def plain_classes(self):
        return ("hopping in place",)

    def named_gaits(self):
        from gaitatlas.gaits.named import NamedGait

        hop = NamedGait("stable-hop", "hop", {"xd": 0.54, "yd": -1.007, "alpha_leg": 0.189},
                        doc="a self-stable forward hop at the defaults: the leg swings back "
                            "and forward again in each flight")
        return {hop.name: hop}

    def skeleton(self, y, z, p):
        from gaitatlas.viz.skeleton import Pose, columns, feet_at, stance_masks

        y, z, col, dcol = columns(y, z, self.spec)
        com = np.stack([col("x"), col("y")], axis=1)
        joints = {"leg": com.copy()}                  # the leg hangs from the COM
        stance = stance_masks(z, self.spec)
        feet = feet_at(joints, {"leg": col("alpha_leg")}, stance, {"leg": dcol("foot_leg")})
        return Pose(com=com, trunk=com[:, None, :], joints=joints, feet=feet, stance=stance,
                    rest_length={"leg": 1.0})


MODEL = Hopper()
