"""The declaration of ``bouncing_ball`` (docs/models.md §7): engine tests only,
no section, hidden from the command line's model lists."""

from __future__ import annotations

from gaitatlas.models.base import Model


class BouncingBall(Model):
    name = "bouncing_ball"
    dynamics = "gaitatlas.models.bouncing_ball.dynamics"
    summary = "a point mass bouncing on rigid ground (engine tests)"
    doc_section = "§7"
    engine_only = True


MODEL = BouncingBall()
