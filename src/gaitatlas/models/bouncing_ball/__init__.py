"""Model ``bouncing_ball``: a point mass bouncing on rigid ground, for the
engine's tests against closed forms (docs/models.md §7)."""

from .dynamics import *  # noqa: F401,F403
from .dynamics import SPEC  # noqa: F401
from gaitatlas.models.base import Model


class BouncingBall(Model):
    name = "bouncing_ball"
    dynamics = "gaitatlas.models.bouncing_ball.dynamics"
    summary = "a point mass bouncing on rigid ground (engine tests)"
    doc_section = "§7"
    engine_only = True


MODEL = BouncingBall()
