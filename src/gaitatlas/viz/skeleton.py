"""Drawing geometry of a model ("skeleton"): trunk, leg joints and feet over time.

A skeleton function turns sampled states into a :class:`Pose`::

    skeleton(y, z, spec, p) -> Pose

with ``y`` (n, n_state) continuous states, ``z`` (n, n_disc) discrete states,
``spec`` the model's :class:`~gaitatlas.hybrid.model.ModelSpec` and ``p`` its
parameter vector. Everything is in model units (l0, MODELS.md §0) and world
coordinates (x forward, y up, ground y = 0).

A model supplies its skeleton either by registering it here::

    from gaitatlas.viz.skeleton import register_skeleton

    @register_skeleton("my_model")
    def my_skeleton(y, z, spec, p): ...

or by defining a plain-numpy function ``skeleton(y, z, spec, p)`` in its model
module. :func:`skeleton_for` looks in the registry first, then the module,
then the built-in skeletons below (``biped``, ``biped_slip``,
``quadruped_aoa``, ``quadruped_headed``), so a model's own function wins over
a built-in one.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, ParameterError

STANCE = 2.0  # phase code of a leg in stance (biped and quadruped models)


@dataclass
class Pose:
    """Geometry of a model at n instants (model units, world frame).

    ``trunk`` is a polyline (n, k, 2): k = 1 draws a point mass (the biped's
    COM), k >= 2 a rigid body (a quadruped's hip–shoulder line). ``joints``
    and ``feet`` map each leg to (n, 2) positions; ``stance`` to (n,) bools.
    ``rest_length`` is each leg's spring rest length (sets the coil drawing).
    ``segments`` are further rigid polylines (n, k, 2), e.g. a head and neck.
    """

    com: np.ndarray
    trunk: np.ndarray
    joints: dict[str, np.ndarray]
    feet: dict[str, np.ndarray]
    stance: dict[str, np.ndarray]
    rest_length: dict[str, float]
    segments: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def legs(self) -> tuple[str, ...]:
        return tuple(self.joints)

    def __len__(self) -> int:
        return int(self.com.shape[0])

    def points(self, i: int | slice = slice(None)) -> np.ndarray:
        """All drawn points at instant(s) ``i`` as (…, m, 2) (for extents)."""
        parts = [self.trunk[i]]
        parts += [self.joints[g][i][..., None, :] for g in self.legs]
        parts += [self.feet[g][i][..., None, :] for g in self.legs]
        parts += [s[i] for s in self.segments.values()]
        return np.concatenate(parts, axis=-2)

    def leg_length(self, leg: str) -> np.ndarray:
        return np.hypot(*(self.feet[leg] - self.joints[leg]).T)


SkeletonFn = Callable[[np.ndarray, np.ndarray, ModelSpec, np.ndarray], Pose]
SKELETONS: dict[str, SkeletonFn] = {}   # registered by users and models
BUILTIN: dict[str, SkeletonFn] = {}     # the defaults of this module


def _builtin(model: str):
    def deco(fn: SkeletonFn) -> SkeletonFn:
        BUILTIN[model] = fn
        return fn

    return deco


def register_skeleton(model: str):
    """Decorator: register ``fn(y, z, spec, p) -> Pose`` as the skeleton of ``model``."""

    def deco(fn: SkeletonFn) -> SkeletonFn:
        SKELETONS[model] = fn
        return fn

    return deco


def skeleton_for(spec: ModelSpec) -> SkeletonFn:
    """The skeleton function of a model: the registry, ``module.skeleton``,
    then the built-in one."""
    if spec.name in SKELETONS:
        return SKELETONS[spec.name]
    mod = importlib.import_module(spec.module)
    fn = getattr(mod, "skeleton", None)
    if callable(fn):
        return fn
    if spec.name in BUILTIN:
        return BUILTIN[spec.name]
    raise ParameterError(
        f"model {spec.name} has no skeleton to draw; register one with "
        f"gaitatlas.viz.skeleton.register_skeleton({spec.name!r}) or define "
        f"skeleton(y, z, spec, p) in {spec.module}")


def legs_of(spec: ModelSpec) -> tuple[str, ...]:
    """Leg labels from the discrete names ``phase_<leg>``."""
    return tuple(n[len("phase_"):] for n in spec.discrete_names if n.startswith("phase_"))


def stance_mask(z: np.ndarray, spec: ModelSpec, leg: str) -> np.ndarray:
    return np.asarray(z)[:, spec.discrete_names.index(f"phase_{leg}")] == STANCE


def _columns(y, z, spec):
    y = np.atleast_2d(np.asarray(y, float))
    z = np.atleast_2d(np.asarray(z, float))
    return y, z, (lambda n: y[:, spec.state_names.index(n)]), \
        (lambda n: z[:, spec.discrete_names.index(n)])


def _param(spec, p, name):
    return float(np.asarray(p)[spec.parameter_names.index(name)])


def _legs_at(joints, angles, stance, ground_x, rest=1.0):
    """Feet: stance legs at (ground_x, 0), others at joint + rest (sin a, -cos a)."""
    feet = {}
    for leg, j in joints.items():
        a = angles[leg]
        free = j + rest * np.stack([np.sin(a), -np.cos(a)], axis=1)
        on = np.stack([ground_x[leg], np.zeros(len(j))], axis=1)
        feet[leg] = np.where(stance[leg][:, None], on, free)
    return feet


@_builtin("biped")
def biped_skeleton(y: np.ndarray, z: np.ndarray, spec: ModelSpec, p: np.ndarray) -> Pose:
    """Biped (MODELS.md §2): a point-mass COM, both legs hinged at the COM;
    a stance foot at (foot_i, 0), a swing foot at COM + (sin α_i, −cos α_i)."""
    y, z, col, dcol = _columns(y, z, spec)
    com = np.stack([col("x"), col("y")], axis=1)
    legs = legs_of(spec)
    stance = {leg: dcol(f"phase_{leg}") == STANCE for leg in legs}
    joints = {leg: com.copy() for leg in legs}
    feet = _legs_at(joints, {leg: col(f"alpha_{leg}") for leg in legs}, stance,
                    {leg: dcol(f"foot_{leg}") for leg in legs})
    return Pose(com=com, trunk=com[:, None, :], joints=joints, feet=feet, stance=stance,
                rest_length={leg: 1.0 for leg in legs})


def spring_path(joint, foot, rest_length: float = 1.0, *, coils: int = 6,
                lead: float = 0.18, width: float = 0.09) -> np.ndarray:
    """Zig-zag polyline (m, 2) of a leg spring from ``joint`` to ``foot``.

    Straight leads of ``lead`` × rest length at both ends; in between
    ``coils`` zig-zag coils whose wire length is that of the spring at rest
    with half-width ``width`` (× rest length), so a compressed spring draws
    wider coils and a stretched one narrower (flat at full extension).
    """
    j = np.asarray(joint, float)
    f = np.asarray(foot, float)
    v = f - j
    length = float(np.hypot(*v))
    if length < 1e-12:
        return np.array([j, f])
    u = v / length
    nrm = np.array([-u[1], u[0]])
    lead_len = min(lead * rest_length, 0.45 * length)
    body = length - 2 * lead_len
    body0 = rest_length * (1 - 2 * lead)
    m = 2 * coils                                # straight strokes in the coil body
    stroke0 = np.hypot(body0 / m, 2 * width * rest_length)  # rest stroke length
    half = 0.5 * np.sqrt(max(stroke0 ** 2 - (body / m) ** 2, 0.0))
    # joint, start of the coil body, m alternating peaks (each inner stroke
    # has the rest stroke length), end of the body, foot
    k = np.arange(m)
    along = lead_len + (k + 0.5) * body / m
    side = np.where(k % 2 == 0, half, -half)
    pts = [j, j + lead_len * u]
    pts += list(j + along[:, None] * u + side[:, None] * nrm)
    pts += [j + (length - lead_len) * u, f]
    return np.array(pts)


@_builtin("biped_slip")
def biped_slip_skeleton(y, z, spec, p) -> Pose:
    """Fixed-angle biped (MODELS.md §3): as the biped, but a leg in the air is
    held at its angle of attack (α_r = alpha0, α_l = alpha0 + dalpha_l)."""
    y, z, col, dcol = _columns(y, z, spec)
    com = np.stack([col("x"), col("y")], axis=1)
    a0 = _param(spec, p, "alpha0")
    angle = {"r": np.full(len(y), a0), "l": np.full(len(y), a0 + _param(spec, p, "dalpha_l"))}
    legs = legs_of(spec)
    stance = {leg: dcol(f"phase_{leg}") == STANCE for leg in legs}
    joints = {leg: com.copy() for leg in legs}
    feet = _legs_at(joints, angle, stance, {leg: dcol(f"foot_{leg}") for leg in legs})
    return Pose(com=com, trunk=com[:, None, :], joints=joints, feet=feet, stance=stance,
                rest_length={leg: 1.0 for leg in legs})


@_builtin("quadruped_aoa")
def quadruped_skeleton(y, z, spec, p) -> Pose:
    """Quadruped with fixed angles of attack (MODELS.md §4, Q1): the trunk from
    hip to shoulder, hind legs at the hip, fore legs at the shoulder; a leg in
    the air (phase 1 or 3) drawn at rest length at its angle of attack α_i
    from the vertical, a stance foot at (pos_i, 0). ``quadruped_headed`` adds
    the head-neck segment from the shoulder to the head's COM (H1)."""
    y, z, col, dcol = _columns(y, z, spec)
    x, yy, phi = col("x"), col("y"), col("phi")
    l_a, d = _param(spec, p, "l_a"), _param(spec, p, "d_COM")
    c, s = np.cos(phi), np.sin(phi)
    com = np.stack([x, yy], axis=1)
    hip = com - l_a * d * np.stack([c, s], axis=1)
    shoulder = com + l_a * (1.0 - d) * np.stack([c, s], axis=1)
    legs = legs_of(spec)
    joints = {leg: (hip if leg.endswith("H") else shoulder).copy() for leg in legs}
    stance = {leg: dcol(f"phase_{leg}") == STANCE for leg in legs}
    angle = {leg: np.full(len(y), _param(spec, p, f"alpha_{leg}")) for leg in legs}
    feet = _legs_at(joints, angle, stance, {leg: dcol(f"pos_{leg}") for leg in legs})
    segments = {}
    if "theta" in spec.state_names:
        a = phi + col("theta")
        head = shoulder + _param(spec, p, "l_head") * np.stack([np.cos(a), np.sin(a)], axis=1)
        segments["head"] = np.stack([shoulder, head], axis=1)
    return Pose(com=com, trunk=np.stack([hip, shoulder], axis=1), joints=joints, feet=feet,
                stance=stance, rest_length={leg: 1.0 for leg in legs}, segments=segments)


BUILTIN["quadruped_headed"] = quadruped_skeleton
