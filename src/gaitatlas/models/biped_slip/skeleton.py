"""What a ``biped_slip`` figure draws (docs/models.md §3): the biped's point
mass and legs, a leg in the air held at its angle of attack."""

from __future__ import annotations

import numpy as np

from gaitatlas.hybrid.model import ModelSpec
from gaitatlas.viz.skeleton import Pose, columns, feet_at, legs_of, parameter, stance_masks


def biped_slip_skeleton(y: np.ndarray, z: np.ndarray, spec: ModelSpec, p: np.ndarray) -> Pose:
    """As the biped, but a leg in the air is held at its angle of attack
    (α_r = alpha0, α_l = alpha0 + dalpha_l)."""
    y, z, col, dcol = columns(y, z, spec)
    com = np.stack([col("x"), col("y")], axis=1)
    a0 = parameter(spec, p, "alpha0")
    angle = {"r": np.full(len(y), a0), "l": np.full(len(y), a0 + parameter(spec, p, "dalpha_l"))}
    legs = legs_of(spec)
    stance = stance_masks(z, spec)
    joints = {leg: com.copy() for leg in legs}
    feet = feet_at(joints, angle, stance, {leg: dcol(f"foot_{leg}") for leg in legs})
    return Pose(com=com, trunk=com[:, None, :], joints=joints, feet=feet, stance=stance,
                rest_length={leg: 1.0 for leg in legs})
