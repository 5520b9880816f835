"""The declaration of ``biped_slip`` (docs/models.md §3)."""

from __future__ import annotations

from gaitatlas.models.base import Model


class BipedSlip(Model):
    name = "biped_slip"
    dynamics = "gaitatlas.models.biped_slip.dynamics"
    summary = "classic bipedal spring-mass model with fixed angles of attack (baseline)"
    doc_section = "§3"
    legs = ("l", "r")
    leg_colors = {"l": "#1f77b4", "r": "#d62728"}
    contralateral = {"l": "r", "r": "l"}
    fit_single_leg = "r"

    def gait_layer(self):
        from gaitatlas.models.biped_slip.patterns import LAYER

        return LAYER

    def named_gaits(self):
        from gaitatlas.models.biped_slip.named import NAMED_GAITS

        return NAMED_GAITS

    def skeleton(self, y, z, p):
        from .skeleton import biped_slip_skeleton

        return biped_slip_skeleton(y, z, self.spec, p)

    def fit_starts(self):
        from gaitatlas.fitting.fit import named_gait_starts

        return named_gait_starts(self, ("k_leg", "alpha0"))


MODEL = BipedSlip()
