"""The declaration of ``quadruped_aoa`` (docs/models.md §4)."""

from __future__ import annotations

from gaitatlas.models.base import Model


class QuadrupedAoa(Model):
    name = "quadruped_aoa"
    dynamics = "gaitatlas.models.quadruped_aoa.dynamics"
    summary = "quadruped with a pitching trunk, fixed angles of attack and a swing timer"
    doc_section = "§4"
    legs = ("LH", "RH", "LF", "RF")
    leg_colors = {"LH": "#1f77b4", "RH": "#d62728", "LF": "#2ca02c", "RF": "#ff7f0e"}
    contralateral = {"LH": "RH", "RH": "LH", "LF": "RF", "RF": "LF"}
    key_labels = {"phi": r"$\varphi$", "phid": r"$\dot\varphi$"}

    def gait_layer(self):
        import gaitatlas.gaits.quadruped  # noqa: F401  (registers the layer)
        from gaitatlas.gaits.patterns import _LAYERS

        return _LAYERS[self.name]

    def named_gaits(self):
        from gaitatlas.gaits.quadruped import NAMED_GAITS

        return NAMED_GAITS

    def skeleton(self, y, z, p):
        from gaitatlas.viz.skeleton import quadruped_skeleton

        return quadruped_skeleton(y, z, self.spec, p)

    def fit_starts(self):
        from gaitatlas.fitting.fit import _named_starts

        return _named_starts(self.name)


MODEL = QuadrupedAoa()
