"""What a quadruped figure draws (docs/models.md §4, Q1; ``quadruped_headed``
§5 uses it too): the trunk from hip to shoulder, the legs, and the head."""

from __future__ import annotations

import numpy as np

from gaitatlas.hybrid.model import ModelSpec
from gaitatlas.viz.skeleton import Pose, columns, feet_at, legs_of, parameter, stance_masks


def quadruped_skeleton(y: np.ndarray, z: np.ndarray, spec: ModelSpec, p: np.ndarray) -> Pose:
    """Quadruped with fixed angles of attack: the trunk from hip to shoulder,
    hind legs at the hip, fore legs at the shoulder; a leg in the air (phase
    1 or 3) drawn at rest length at its angle of attack α_i from the
    vertical, a stance foot at (pos_i, 0). With the head's states
    (``quadruped_headed``, H1) the head-neck segment from the shoulder to the
    head's COM is added."""
    y, z, col, dcol = columns(y, z, spec)
    x, yy, phi = col("x"), col("y"), col("phi")
    l_a, d = parameter(spec, p, "l_a"), parameter(spec, p, "d_COM")
    c, s = np.cos(phi), np.sin(phi)
    com = np.stack([x, yy], axis=1)
    hip = com - l_a * d * np.stack([c, s], axis=1)
    shoulder = com + l_a * (1.0 - d) * np.stack([c, s], axis=1)
    legs = legs_of(spec)
    joints = {leg: (hip if leg.endswith("H") else shoulder).copy() for leg in legs}
    stance = stance_masks(z, spec)
    angle = {leg: np.full(len(y), parameter(spec, p, f"alpha_{leg}")) for leg in legs}
    feet = feet_at(joints, angle, stance, {leg: dcol(f"pos_{leg}") for leg in legs})
    segments = {}
    if "theta" in spec.state_names:
        a = phi + col("theta")
        head = shoulder + parameter(spec, p, "l_head") * np.stack([np.cos(a), np.sin(a)], axis=1)
        segments["head"] = np.stack([shoulder, head], axis=1)
    return Pose(com=com, trunk=np.stack([hip, shoulder], axis=1), joints=joints, feet=feet,
                stance=stance, rest_length={leg: 1.0 for leg in legs}, segments=segments)
