"""Drawing geometry of a model ("skeleton"): trunk, leg joints and feet over time.

A model draws itself through its declaration's hook
(:meth:`gaitatlas.models.base.Model.skeleton`), which turns sampled states
into a :class:`Pose`::

    skeleton(y, z, p) -> Pose

with ``y`` (n, n_state) continuous states, ``z`` (n, n_disc) discrete states
and ``p`` the model's parameter vector. Everything is in model units (l0,
docs/models.md §0) and world coordinates (x forward, y up, ground y = 0).
:func:`skeleton_for` returns that function for a model; a user can draw a
registered model differently without touching it::

    from gaitatlas.viz.skeleton import register_skeleton

    @register_skeleton("my_model")
    def my_skeleton(y, z, p): ...

The rest of this module is a small toolkit for writing skeletons:
:func:`columns` (state columns by name), :func:`parameter`, :func:`legs_of`,
:func:`stance_masks` (legs in stance: discrete state ``phase_<leg>`` equal to
:data:`STANCE`), :func:`feet_at` (stance feet on the ground, swing feet at
rest length along the leg angle) and :func:`spring_path` (the drawn spring).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from gaitatlas.hybrid.model import ModelSpec, ParameterError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from gaitatlas.models.base import Model

#: the value of a leg's discrete state ``phase_<leg>`` while it is in stance
#: (the convention the drawing and the footfall diagrams rely on)
STANCE = 2.0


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


SkeletonFn = Callable[[np.ndarray, np.ndarray, np.ndarray], Pose]
SKELETONS: dict[str, SkeletonFn] = {}   # drawing overrides registered by users


def register_skeleton(model: str):
    """Decorator: draw the model named ``model`` with ``fn(y, z, p) -> Pose``
    instead of its own skeleton (or give one to a model that has none)."""

    def deco(fn: SkeletonFn) -> SkeletonFn:
        SKELETONS[model] = fn
        return fn

    return deco


def _model(model: "str | Model | ModelSpec") -> "Model":
    from gaitatlas.models import get_model

    return get_model(model.name if isinstance(model, ModelSpec) else model)


def skeleton_for(model: "str | Model | ModelSpec") -> SkeletonFn:
    """The skeleton function ``fn(y, z, p) -> Pose`` of a model (a name, its
    declaration or its spec): a registered override, else the model's own."""
    m = _model(model)
    if m.name in SKELETONS:
        return SKELETONS[m.name]
    if m.has_skeleton():
        return m.skeleton
    raise ParameterError(
        f"model {m.name} has no skeleton to draw; declare skeleton(y, z, p) in its Model "
        f"or register one with gaitatlas.viz.skeleton.register_skeleton({m.name!r})")


# --- a toolkit for writing skeletons ------------------------------------------

def legs_of(spec: ModelSpec) -> tuple[str, ...]:
    """Leg labels from the discrete names ``phase_<leg>``."""
    return tuple(n[len("phase_"):] for n in spec.discrete_names if n.startswith("phase_"))


def stance_mask(z: np.ndarray, spec: ModelSpec, leg: str) -> np.ndarray:
    """(n,) bools: ``leg`` in stance at each sample of the discrete states ``z``."""
    return np.atleast_2d(np.asarray(z))[:, spec.discrete_names.index(f"phase_{leg}")] == STANCE


def stance_masks(z: np.ndarray, spec: ModelSpec) -> dict[str, np.ndarray]:
    """:func:`stance_mask` of every leg."""
    return {leg: stance_mask(z, spec, leg) for leg in legs_of(spec)}


def columns(y, z, spec: ModelSpec):
    """``(y, z, col, dcol)``: the states as 2-D float arrays and functions
    giving a continuous (``col``) or discrete (``dcol``) state's column by name."""
    y = np.atleast_2d(np.asarray(y, float))
    z = np.atleast_2d(np.asarray(z, float))
    return y, z, (lambda n: y[:, spec.state_names.index(n)]), \
        (lambda n: z[:, spec.discrete_names.index(n)])


def parameter(spec: ModelSpec, p, name: str) -> float:
    """The value of parameter ``name`` in the parameter vector ``p``."""
    return float(np.asarray(p)[spec.parameter_names.index(name)])


def feet_at(joints, angles, stance, ground_x, rest=1.0) -> dict[str, np.ndarray]:
    """Feet (n, 2) of each leg: in stance at (``ground_x[leg]``, 0), else at
    joint + ``rest`` · (sin a, −cos a) with ``a = angles[leg]`` from the vertical."""
    feet = {}
    for leg, j in joints.items():
        a = angles[leg]
        free = j + rest * np.stack([np.sin(a), -np.cos(a)], axis=1)
        on = np.stack([ground_x[leg], np.zeros(len(j))], axis=1)
        feet[leg] = np.where(stance[leg][:, None], on, free)
    return feet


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
