"""What a ``biped`` figure draws (docs/models.md §2): a point-mass COM with
both legs hinged at it."""

from __future__ import annotations

import numpy as np

from gaitatlas.hybrid.model import ModelSpec
from gaitatlas.viz.skeleton import Pose, columns, feet_at, legs_of, stance_masks


def biped_skeleton(y: np.ndarray, z: np.ndarray, spec: ModelSpec, p: np.ndarray) -> Pose:
    """A point-mass COM, both legs hinged at the COM; a stance foot at
    (foot_i, 0), a swing foot at COM + (sin α_i, −cos α_i)."""
    y, z, col, dcol = columns(y, z, spec)
    com = np.stack([col("x"), col("y")], axis=1)
    legs = legs_of(spec)
    stance = stance_masks(z, spec)
    joints = {leg: com.copy() for leg in legs}
    feet = feet_at(joints, {leg: col(f"alpha_{leg}") for leg in legs}, stance,
                   {leg: dcol(f"foot_{leg}") for leg in legs})
    return Pose(com=com, trunk=com[:, None, :], joints=joints, feet=feet, stance=stance,
                rest_length={leg: 1.0 for leg in legs})
