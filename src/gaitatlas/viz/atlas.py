"""Bifurcation diagrams of a gait atlas (docs/atlas-views.md).

:func:`atlas_figure` draws a stored atlas (:mod:`gaitatlas.atlas.store`) as
the literature draws the passive biped's gaits: every branch (a one-parameter
family of periodic gaits) as a curve through its section states, coloured by
gait class (fixed colours the model declares, ``Model.gait_classes``; see
:func:`class_colors`), thick where the gait
is stable and thin where it is unstable (the stored ``stable`` flag of each
point), bifurcation points as markers whose shape says the kind and whose
label is the bifurcation's id, and, optionally, grey isolines of maximal leg
compression.

Views (``view=``):

- ``"3d"``: a 3-D projection of the section states along the three keys the
  model declares (``Model.default_view_3d``; the biped's: ẏ, ẋ, α_r — keys
  ``yd``, ``xd``, ``alpha_r``; for a model without them: the first three
  section keys);
- ``"KEY1-KEY2"``: a 2-D view, KEY1 horizontal, KEY2 vertical, e.g.
  ``"speed-energy"`` or ``"xd-yd"``; ``"KEY1-KEY2-KEY3"`` a 3-D one. A key is a
  section-state key (``xd``, ``yd``, ``alpha_l``, ``alpha_r``, ``alphad_l``),
  a stored point value (``energy``, ``speed`` — the mean forward speed over
  the stride, ``stride_time``, ``stride_length``) or ``max_compression`` (the
  largest leg compression over the stride, from each point's regenerated
  trajectory, see :func:`point_compression`). Branches of patterns that lack
  a key (``alphad_l`` exists only for single-stance starts) are not drawn.

Each point of a branch owns half of the segment to each neighbour, so a
branch's drawn style changes exactly halfway between two points whose class
or stability differ. Artists carry ``gid`` tags (see the tests):
``branch_<id>`` (one line collection per branch; segment 2i and 2i+1 belong
to points i and i+1), ``bifurcations_<kind>`` (one marker set per kind, in
the order of :meth:`AtlasData.bifurcations`), ``bif_label_<id>`` and
``compression_<legs>_<level>``.

Isolines of maximal leg compression (``compression=True``) are computed on a
grid of **in-place** states: bouncing in place with n legs in stance together
(n = 1 running in place, n = 2 hopping in place; the atlas' in-place points
say which n occur) from touch-down at y = 1 with vertical velocity ẏ0 < 0
compresses the legs by δ with ½ ẏ0² = ½ n k_leg δ² − δ (energy balance
between touch-down and the lowest point), so the isoline of level δ lies at
ẏ0 = −√(n k_leg δ² − 2δ) and at energy E = 1 + ½ ẏ0². They are drawn as
lines of constant ẏ (views with a ``yd`` axis; in 3-D on the floor of the
box) and of constant energy (views with an ``energy`` axis), solid grey for
one leg, dotted grey for two; exact for the in-place gaits, a guide (the
compression that bouncing with that vertical velocity or energy would
reach) elsewhere. A view with neither axis draws none. Models without a
``k_leg`` parameter draw none. Axis labels of a model's own section keys
come from its declaration (``Model.key_labels``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from gaitatlas.atlas.store import Atlas, AtlasError

__all__ = [
    "AtlasData", "BIFURCATION_STYLES", "GAIT_CLASS_COLORS", "POINT_KEYS", "atlas_figure",
    "class_color", "class_colors", "compression_isolines", "in_place_compression",
    "in_place_yd", "load_atlas", "parse_view", "point_compression", "point_gait",
    "point_value", "segment_styles", "trajectory_compression",
]

#: Colours of the gait classes every model may name. A model's own classes
#: take their fixed colours from its declaration (``Model.gait_classes``);
#: classes neither declares get colours from :data:`EXTRA_COLORS` in sorted
#: order (:func:`class_colors`).
GAIT_CLASS_COLORS: dict[str, str] = {
    "unclassified": "#7f7f7f",
}
EXTRA_COLORS = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd",
                "#e6550d", "#31a354", "#756bb1", "#636363")

#: marker, short label and long name of each bifurcation kind the store holds
#: (``gaitatlas.atlas.store.BIFURCATION_KINDS``, every one styled: tested)
BIFURCATION_STYLES: dict[str, tuple[str, str, str]] = {
    "branch_point": ("o", "BP", "branch point"),
    "period_doubling": ("s", "PD", "period doubling"),
    "fold": ("^", "LP", "fold"),
    "footfall_change": ("D", "FC", "footfall change (two events trade places)"),
    "nonsmooth": ("X", "NS", "nonsmooth (derivative jump)"),
    "landing_graze": ("v", "LG", "landing graze (scheduled landings beyond)"),
    "swing_graze": ("<", "SG", "swing graze (a swing foot reaches the ground)"),
    "nonsmooth_end": (">", "NE", "nonsmooth end (the gait goes on through it)"),
}
#: the style of a kind this version does not know (an atlas written by a newer one)
_OTHER_BIF = ("*", "?", "other")

STABLE_WIDTH = 2.8     # line width of stable parts (points)
UNSTABLE_WIDTH = 0.9   # line width of unstable parts
COMPRESSION_GREY = "0.62"

#: scalar values stored with every point (beside the section state)
POINT_KEYS = ("energy", "speed", "stride_time", "stride_length")
COMPUTED_KEYS = ("max_compression",)

#: axis labels of the keys every model has; a model labels its own section
#: keys in its declaration (``Model.key_labels``)
LABELS = {
    "xd": r"$\dot x$", "yd": r"$\dot y$", "energy": "energy E [M g l0]",
    "speed": "speed [√(g l0)]", "stride_time": "stride time T [√(l0/g)]",
    "stride_length": "stride length [l0]", "max_compression": "max. leg compression [l0]",
    "y": "y",
}


def _declaration(model):
    """The registered declaration of ``model`` (a name), or None for a model
    this installation does not know (its atlas still draws, with the generic
    colours and labels)."""
    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.models import get_model

    try:
        return get_model(model)
    except ParameterError:
        return None


def _palette(model) -> Mapping[str, str]:
    m = None if model is None else _declaration(model)
    return {**GAIT_CLASS_COLORS, **(m.gait_classes if m is not None else {})}


# --- the atlas as plain data -----------------------------------------------

@dataclass
class AtlasData:
    """An atlas read into memory: meta, branches with their points, and the
    bifurcations with where they sit on a branch.

    ``branches``: the rows of :meth:`Atlas.branches` with ``points`` replaced
    by the list of point dicts (:meth:`Atlas.points`). ``bifurcations``: the
    rows of :meth:`Atlas.bifurcations` plus ``branch_id`` (the branch it was
    detected on) and ``point_idx`` (its fractional position on that branch:
    the stored one, or, for in-place scans, the index of the nearest point).
    """

    path: Path | None
    meta: dict[str, Any]
    branches: list[dict[str, Any]]
    bifurcations: list[dict[str, Any]]
    _compression: dict[tuple[int, int], float] = field(default_factory=dict, repr=False)

    @property
    def model(self) -> str:
        return str(self.meta.get("model"))

    @property
    def params(self) -> dict[str, float]:
        return dict(self.meta.get("params") or {})

    def branch(self, branch_id: int) -> dict[str, Any]:
        for b in self.branches:
            if b["id"] == branch_id:
                return b
        raise AtlasError(f"no branch with id {branch_id}")

    @property
    def state_keys(self) -> list[str]:
        """Section-state keys of all branches, in first-seen order."""
        out: list[str] = []
        for b in self.branches:
            for p in b["points"][:1]:
                out += [k for k in p["state"] if k not in out]
        return out

    @property
    def gait_classes(self) -> list[str]:
        """Gait classes present, in first-seen order."""
        out: list[str] = []
        for b in self.branches:
            for p in b["points"]:
                if p["gait_class"] not in out:
                    out.append(p["gait_class"])
        return out

    def compression(self, branch_id: int, idx: int) -> float:
        """Maximal leg compression of a point (cached, :func:`point_compression`)."""
        key = (branch_id, idx)
        if key not in self._compression:
            b = self.branch(branch_id)
            self._compression[key] = point_compression(self, b, b["points"][idx])
        return self._compression[key]


def load_atlas(source) -> AtlasData:
    """An :class:`AtlasData` from a path, an open :class:`Atlas` or an
    :class:`AtlasData` (returned as is). Raises :class:`AtlasError` for a
    missing file or a file that is not an atlas."""
    if isinstance(source, AtlasData):
        return source
    if isinstance(source, Atlas):
        return _read(source)
    if isinstance(source, (str, os.PathLike)):
        with Atlas.open(source) as atlas:
            return _read(atlas)
    raise TypeError(f"cannot read an atlas from a {type(source).__name__}; pass a path or an Atlas")


def _read(atlas: Atlas) -> AtlasData:
    import sqlite3

    try:
        with atlas.snapshot():  # one consistent state, even while an exploration writes
            meta = atlas.meta()
            branches = atlas.branches()
            for b in branches:
                b["n_points"] = b["points"]
                b["points"] = atlas.points(b["id"])
            bifs = atlas.bifurcations()
            where = atlas.bifurcation_places()
    except sqlite3.DatabaseError as exc:
        raise AtlasError(f"{atlas.path} is not a readable gaitatlas atlas ({exc})") from None
    by_id = {b["id"]: b for b in branches}
    for f in bifs:
        bid, idx = where.get(f["id"], (None, None))
        if bid not in by_id and f["branches"]:
            bid = f["branches"][0]
        if bid in by_id and idx is None:
            idx = float(_nearest_index(by_id[bid]["points"], f["state"]))
        f["branch_id"] = bid if bid in by_id else None
        f["point_idx"] = None if idx is None else float(idx)
    return AtlasData(atlas.path, meta, branches, bifs)


def _nearest_index(points: Sequence[Mapping], state: Mapping[str, float]) -> int:
    if not points:
        return 0
    keys = [k for k in state if k in points[0]["state"]]
    target = np.array([state[k] for k in keys])
    pts = np.array([[p["state"][k] for k in keys] for p in points])
    return int(np.argmin(np.linalg.norm(pts - target, axis=1)))


# --- values, colours, styles --------------------------------------------------

def class_colors(classes: Iterable[str], model=None) -> dict[str, str]:
    """Colours for ``classes``: the fixed colours ``model`` (a name or a
    declaration) declares and :data:`GAIT_CLASS_COLORS`, then
    :data:`EXTRA_COLORS` for unknown names in sorted order (so one atlas
    always gets the same)."""
    palette = _palette(model)
    classes = list(dict.fromkeys(classes))
    out = {c: palette[c] for c in classes if c in palette}
    unknown = sorted(c for c in classes if c not in palette)
    for i, c in enumerate(unknown):
        out[c] = EXTRA_COLORS[i % len(EXTRA_COLORS)]
    return out


def class_color(name: str, model=None) -> str:
    """The colour of one gait class of ``model`` (unknown: the first extra colour)."""
    return _palette(model).get(name, EXTRA_COLORS[0])


def point_value(data: AtlasData, branch: Mapping, point: Mapping, key: str) -> float:
    """A point's value of ``key`` (a state key, a stored value or
    ``max_compression``); NaN when the point's pattern has no such key."""
    if key in point["state"]:
        return float(point["state"][key])
    if key in POINT_KEYS:
        v = point.get(key)
        return float("nan") if v is None else float(v)
    if key == "max_compression":
        return data.compression(branch["id"], point["idx"])
    return float("nan")


def _bifurcation_value(data: AtlasData, bif: Mapping, key: str) -> float:
    if key in bif["state"]:
        return float(bif["state"][key])
    if key in ("energy", "speed") and bif.get(key) is not None:
        return float(bif[key])
    bid, idx = bif.get("branch_id"), bif.get("point_idx")
    if bid is None or idx is None:
        return float("nan")
    b = data.branch(bid)
    pts = b["points"]
    if not pts:
        return float("nan")
    i = int(np.clip(math.floor(idx), 0, len(pts) - 1))
    j = min(i + 1, len(pts) - 1)
    w = float(np.clip(idx - i, 0.0, 1.0))
    a, c = point_value(data, b, pts[i], key), point_value(data, b, pts[j], key)
    return (1 - w) * a + w * c


def parse_view(view: str, data: AtlasData | None = None) -> tuple[str, ...]:
    """The axis keys of a view: ``"3d"`` → the model's default 3-D view
    (``Model.default_view_3d``; the first three state keys of a model
    without one or of an atlas without its keys), ``"speed-energy"`` →
    (speed, energy), ``"a-b-c"`` → a 3-D view. Raises ValueError for an
    unknown key (when ``data`` is given), a malformed view or ``"3d"``
    without ``data``."""
    v = view.strip()
    if v.lower() == "3d":
        if data is None:
            raise ValueError("the 3d view depends on the atlas' model; pass the atlas")
        sk = data.state_keys
        m = _declaration(data.model)
        default = tuple(m.default_view_3d) if m is not None else ()
        if default and all(k in sk for k in default):
            return default
        if len(sk) < 3:
            raise ValueError(f"the atlas has fewer than three state keys ({', '.join(sk)}); "
                             "choose a 2-D view")
        return tuple(sk[:3])
    keys = tuple(k.strip() for k in v.split("-"))
    if len(keys) not in (2, 3) or not all(keys) or len(set(keys)) != len(keys):
        raise ValueError(f"view {view!r}: use 3d or two or three different keys joined by '-', "
                         "e.g. speed-energy or xd-yd")
    if data is not None:
        allowed = list(data.state_keys) + list(POINT_KEYS) + list(COMPUTED_KEYS)
        bad = [k for k in keys if k not in allowed]
        if bad:
            raise ValueError(f"view {view!r}: unknown key(s) {', '.join(bad)}; "
                             f"choose from: {', '.join(allowed)}")
    return keys


def segment_styles(points: Sequence[Mapping]) -> list[tuple[str, bool, int]]:
    """(gait class, stable, owning point index) of each drawn half segment of
    a branch: 2(n − 1) of them, segment 2i and 2i + 1 owned by points i and
    i + 1 (a single point: one degenerate segment)."""
    n = len(points)
    if n == 1:
        return [(points[0]["gait_class"], bool(points[0]["stable"]), 0)]
    out = []
    for i in range(n - 1):
        for k in (i, i + 1):
            out.append((points[k]["gait_class"], bool(points[k]["stable"]), k))
    return out


def _half_segments(xyz: np.ndarray) -> np.ndarray:
    """(2(n−1), 2, d) segments from n points: point i to the midpoint, the
    midpoint to point i + 1."""
    if len(xyz) == 1:
        return np.stack([xyz, xyz], axis=1)
    mid = 0.5 * (xyz[:-1] + xyz[1:])
    segs = np.empty((2 * (len(xyz) - 1), 2, xyz.shape[1]))
    segs[0::2, 0], segs[0::2, 1] = xyz[:-1], mid
    segs[1::2, 0], segs[1::2, 1] = mid, xyz[1:]
    return segs


# --- maximal leg compression -----------------------------------------------------

def in_place_compression(yd0, k_leg: float, legs: int = 1):
    """Maximal compression δ of bouncing in place with ``legs`` legs of
    stiffness ``k_leg`` from touch-down at y = 1 with velocity ``yd0``:
    ½ ẏ0² = ½ n k δ² − δ (units docs/models.md §0)."""
    nk = legs * k_leg
    return (1.0 + np.sqrt(1.0 + nk * np.square(yd0))) / nk


def in_place_yd(delta, k_leg: float, legs: int = 1):
    """Touch-down velocity ẏ0 ≤ 0 of bouncing in place that compresses the
    legs by ``delta`` (NaN below the drop-from-rest compression 2/(n k))."""
    nk = legs * k_leg
    v = nk * np.square(delta) - 2.0 * np.asarray(delta, float)
    return np.where(v >= 0, -np.sqrt(np.maximum(v, 0.0)), np.nan)


def _in_place_legs(data: AtlasData, branches=None) -> list[int]:
    """How many legs share the stance of the atlas' in-place gaits (from the
    footfalls of points with zero speed; of ``branches`` if given)."""
    out = set()
    for b in data.branches if branches is None else branches:
        for p in b["points"]:
            if abs(p["speed"]) < 1e-9 and p["footfalls"]:
                out.add(sum(1 for f in p["footfalls"] if abs(f["touchdown"]) < 1e-9))
                break
    return sorted(n for n in out if n >= 1)


def compression_isolines(data: AtlasData, levels: Sequence[float] | None = None,
                         yd_min: float | None = None, branches=None) -> list[dict[str, float]]:
    """The in-place compression isolines to draw: dicts with ``legs``,
    ``level`` (δ), ``yd`` (touch-down velocity) and ``energy`` (1 + ½ ẏ0²),
    for the levels reached within the ẏ and energy range of the atlas (or of
    ``branches``, a subset of ``data.branches``; or down to ``yd_min``), for
    each number of legs its in-place gaits stand on. Empty for a model
    without ``k_leg``."""
    k = data.params.get("k_leg")
    if k is None:
        return []
    branches = data.branches if branches is None else branches
    if yd_min is None:
        yds = [p["state"]["yd"] for b in branches for p in b["points"] if "yd" in p["state"]]
        es = [p["energy"] for b in branches for p in b["points"]]
        yd_min = min(min(yds, default=0.0), -math.sqrt(max(2 * (max(es, default=1.0) - 1), 0.0)))
    if levels is None:
        levels = np.round(np.arange(0.1, 1.0001, 0.1), 10)
    out = []
    for n in _in_place_legs(data, branches):
        for d in levels:
            yd = float(in_place_yd(d, k, n))
            if np.isfinite(yd) and yd >= yd_min - 1e-12 and yd < 0:
                out.append({"legs": n, "level": float(d), "yd": yd, "energy": 1.0 + 0.5 * yd * yd})
    return out


def point_gait(data: AtlasData, branch: Mapping, point: Mapping, pmaps: dict | None = None):
    """The :class:`~gaitatlas.gaits.Gait` of a stored point (regenerated from
    model, parameters, pattern and section state). ``pmaps`` caches one
    Poincaré map per pattern."""
    from gaitatlas.gaits import Gait, PoincareMap
    from gaitatlas.models import get_model

    pat = branch["pattern"]
    own = get_model(data.model).point_gait(pat, point["state"], data.params)
    if own is not None:
        return own
    from gaitatlas.gaits.timed import TimedGait, timed_base

    if timed_base(get_model(data.model), pat) is not None:     # event times as unknowns (M14)
        return TimedGait(data.model, pat, point["state"], data.params)
    pmaps = {} if pmaps is None else pmaps
    if pat not in pmaps:
        pmaps[pat] = PoincareMap(data.model, pat, data.params)
    pmap = pmaps[pat]
    g = Gait(pmap.spec.name, pmap.params, pat, pmap.vector(point["state"]), pmap.spec.version)
    g.__dict__["pmap"] = pmap
    return g


def point_compression(data: AtlasData, branch: Mapping, point: Mapping, *,
                      samples: int = 400, pmaps: dict | None = None) -> float:
    """Maximal leg compression 1 − l over one stride of a stored point, from
    its regenerated trajectory (``samples`` output samples a stride plus the
    events; stance legs only; the largest sample refined by a parabola
    through its neighbours). NaN if the stride cannot be simulated."""
    from gaitatlas.viz.data import GaitData

    g = point_gait(data, branch, point, pmaps)
    T = float(point["stride_time"])
    tr = g.simulate(1, T / samples)
    if not tr.outcome.ok:
        return float("nan")
    return trajectory_compression(GaitData(tr, None, g.pmap.spec, g.pmap.p, T))


def trajectory_compression(gd) -> float:
    """Maximal leg compression (rest length − leg length) of any stance leg
    over a :class:`~gaitatlas.viz.data.GaitData`'s trajectory: the largest
    sample, refined by the vertex of the parabola through its neighbours."""
    tr = gd.trajectory
    pose = gd.pose()
    t = tr.t
    best = 0.0
    for leg in pose.legs:
        st = pose.stance[leg]
        if not st.any():
            continue
        c = pose.rest_length[leg] - pose.leg_length(leg)
        i = int(np.flatnonzero(st)[np.argmax(c[st])])
        val = float(c[i])
        # refine the sampled maximum by the vertex of the parabola through
        # its neighbours (same stance, no event in between)
        if 0 < i < t.size - 1 and st[i - 1] and st[i + 1] and t[i - 1] < t[i] < t[i + 1]:
            t0, t1, t2 = t[i - 1] - t[i], 0.0, t[i + 1] - t[i]
            A = np.array([[t0 * t0, t0, 1.0], [t1 * t1, t1, 1.0], [t2 * t2, t2, 1.0]])
            a, b, cc = np.linalg.solve(A, c[i - 1:i + 2])
            if a < 0:
                val = max(val, float(cc - b * b / (4 * a)))
        best = max(best, val)
    return best


# --- the figure -------------------------------------------------------------------

def _label(key: str, model=None) -> str:
    m = None if model is None else _declaration(model)
    own = m.key_labels if m is not None else {}
    return own.get(key, LABELS.get(key, key))


#: opacity of the branches of a second atlas drawn underneath (``under=``)
UNDER_ALPHA = 0.25


def _selected(data: AtlasData, patterns, classes, branches) -> list[dict]:
    out = []
    for b in data.branches:
        if patterns is not None and b["pattern"] not in patterns:
            continue
        if branches is not None and b["id"] not in branches:
            continue
        if classes is not None and not any(p["gait_class"] in classes for p in b["points"]):
            continue
        out.append(b)
    return out


def atlas_figure(source, view: str = "3d", *, compression: bool = True,
                 labels: bool | Iterable[str] = True,
                 legend: bool = True, patterns: Iterable[str] | None = None,
                 classes: Iterable[str] | None = None, branches: Iterable[int] | None = None,
                 figsize=None, dpi: float = 100, title: str | None = None,
                 elev: float = 22.0, azim: float = -58.0, label_size: float = 5.5,
                 under=None, under_alpha: float = UNDER_ALPHA):
    """The bifurcation diagram of an atlas (a path, an :class:`Atlas` or an
    :class:`AtlasData`) as a matplotlib Figure on the Agg canvas.

    ``view``: ``"3d"``, ``"speed-energy"``, ``"KEY1-KEY2"`` or
    ``"KEY1-KEY2-KEY3"`` (see the module docstring). ``patterns``, ``classes``
    and ``branches`` (ids) select what is drawn (a branch is drawn whole if any
    of its points has one of ``classes``); bifurcations are drawn where they
    lie on a drawn branch. ``compression`` adds the grey in-place isolines of
    maximal leg compression, ``labels`` the bifurcation labels (kind and id,
    e.g. ``BP12``; True: all, False: none, or the kinds to label, e.g.
    ``("branch_point",)``), ``legend`` the colour key. ``elev``/``azim`` orient a 3-D view.
    ``under``: a second atlas (e.g. the same model at other parameters)
    drawn faded underneath (opacity ``under_alpha``, thin, no markers; gids
    ``under_branch_<id>``), with the same selection; its branches that lack
    a key of the view are left out.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    from .draw import new_figure, widen_to_fit

    data = load_atlas(source)
    keys = parse_view(view, data)
    three = len(keys) == 3
    patterns = None if patterns is None else set(patterns)
    classes = None if classes is None else set(classes)
    branches = None if branches is None else set(branches)
    drawn = _selected(data, patterns, classes, branches)
    colors = class_colors(data.gait_classes, data.model)

    fig = new_figure(figsize or ((9.4, 6.6) if three else (9.2, 5.8)), dpi)
    if three:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        ax = fig.add_axes([-0.02, -0.04, 0.7, 0.98], projection="3d")
        ax.view_init(elev=elev, azim=azim)
    else:
        ax = fig.add_axes([0.08, 0.1, 0.58, 0.78])

    lo = np.full(len(keys), np.inf)
    hi = np.full(len(keys), -np.inf)
    used_classes: list[str] = []
    n_drawn = 0
    under_data = None if under is None else load_atlas(under)
    if under_data is not None:
        ucolors = class_colors(under_data.gait_classes, under_data.model)
        for b in _selected(under_data, patterns, classes, branches):
            pts = b["points"]
            if not pts:
                continue
            xyz = np.array([[point_value(under_data, b, p, k) for k in keys] for p in pts])
            if not np.all(np.isfinite(xyz)):
                continue
            segs = _half_segments(xyz)
            cols = [ucolors[c] for c, _, _ in segment_styles(pts)]
            kw = dict(colors=cols, linewidths=UNSTABLE_WIDTH + 0.6, alpha=under_alpha,
                      gid=f"under_branch_{b['id']}", zorder=0.8)
            if three:
                from mpl_toolkits.mplot3d.art3d import Line3DCollection

                coll = Line3DCollection(segs, **kw)
                ax.add_collection3d(coll)
            else:
                coll = LineCollection(segs, capstyle="round", **kw)
                ax.add_collection(coll)
            coll.set_label(f"_under branch {b['id']}")
            lo = np.minimum(lo, xyz.min(axis=0))
            hi = np.maximum(hi, xyz.max(axis=0))
    for b in drawn:
        pts = b["points"]
        if not pts:
            continue
        xyz = np.array([[point_value(data, b, p, k) for k in keys] for p in pts])
        if not np.all(np.isfinite(xyz)):
            continue  # this pattern has no such key
        segs = _half_segments(xyz)
        styles = segment_styles(pts)
        cols = [colors[c] for c, _, _ in styles]
        widths = [STABLE_WIDTH if s else UNSTABLE_WIDTH for _, s, _ in styles]
        for c, _, _ in styles:
            if c not in used_classes:
                used_classes.append(c)
        if three:
            coll = Line3DCollection(segs, colors=cols, linewidths=widths, gid=f"branch_{b['id']}")
            ax.add_collection3d(coll)
        else:
            coll = LineCollection(segs, colors=cols, linewidths=widths, gid=f"branch_{b['id']}",
                                  capstyle="round")
            ax.add_collection(coll)
        coll.set_label(f"_branch {b['id']}")
        lo = np.minimum(lo, xyz.min(axis=0))
        hi = np.maximum(hi, xyz.max(axis=0))
        n_drawn += 1

    # bifurcations on the drawn branches
    drawn_ids = {b["id"] for b in drawn}
    bifs = [f for f in data.bifurcations
            if (f.get("branch_id") in drawn_ids or any(x in drawn_ids for x in f["branches"]))]
    kinds_used = []
    for kind in list(BIFURCATION_STYLES) + sorted({f["kind"] for f in bifs} - set(BIFURCATION_STYLES)):
        sel = [f for f in bifs if f["kind"] == kind]
        if not sel:
            continue
        pos = np.array([[_bifurcation_value(data, f, k) for k in keys] for f in sel])
        ok = np.all(np.isfinite(pos), axis=1)
        sel = [f for f, o in zip(sel, ok) if o]
        pos = pos[ok]
        if not sel:
            continue
        kinds_used.append(kind)
        marker, short, _ = BIFURCATION_STYLES.get(kind, _OTHER_BIF)
        kw = dict(marker=marker, s=22, facecolor="white", edgecolor="black", linewidths=0.8,
                  zorder=6, gid=f"bifurcations_{kind}")
        if three:
            ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], depthshade=False, **kw)
        else:
            ax.scatter(pos[:, 0], pos[:, 1], **kw)
        if labels is True or (labels and not isinstance(labels, bool) and kind in set(labels)):
            for f, p in zip(sel, pos):
                txt = f"{short}{f['id']}"
                if three:
                    ax.text(p[0], p[1], p[2], " " + txt, fontsize=label_size, gid=f"bif_label_{f['id']}",
                            zorder=7)
                else:
                    ax.annotate(txt, (p[0], p[1]), xytext=(3, 2), textcoords="offset points",
                                fontsize=label_size, gid=f"bif_label_{f['id']}", zorder=7)
        lo = np.minimum(lo, pos.min(axis=0))
        hi = np.maximum(hi, pos.max(axis=0))

    if not np.all(np.isfinite(lo)):
        lo, hi = np.zeros(len(keys)), np.ones(len(keys))
    pad = 0.04 * np.maximum(hi - lo, 1e-3)
    lo, hi = lo - pad, hi + pad

    # grey isolines of maximal leg compression (in place)
    iso_used = set()
    if compression:
        iso = compression_isolines(data, branches=drawn)
        for line in iso:
            n, d = line["legs"], line["level"]
            style = dict(color=COMPRESSION_GREY, lw=0.8, ls="-" if n == 1 else ":", zorder=0.5,
                         gid=f"compression_{n}_{d:.1f}")
            tag = f"{d:.1f}"
            axis = next((keys.index(k) for k in ("yd", "energy") if k in keys[:2]), None)
            if axis is None:
                continue
            v = line["yd"] if keys[axis] == "yd" else line["energy"]
            if not (lo[axis] <= v <= hi[axis]):
                continue
            iso_used.add(n)
            other = 1 - axis
            ends = np.empty((2, 2))
            ends[:, axis] = v
            ends[:, other] = [lo[other], hi[other]]
            at = ends[1]
            if three:
                # on the floor of the box
                ax.plot(ends[:, 0], ends[:, 1], [lo[2], lo[2]], **style)
                ax.text(at[0], at[1], lo[2], tag, fontsize=label_size, color="0.45",
                        gid=f"compression_label_{n}_{d:.1f}")
            else:
                ax.plot(ends[:, 0], ends[:, 1], **style)
                ax.text(at[0], at[1], " " + tag, fontsize=label_size, color="0.45",
                        ha="center" if axis == 0 else "left", va="bottom" if axis == 0 else "center",
                        gid=f"compression_label_{n}_{d:.1f}")

    if three:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_xlabel(_label(keys[0], data.model))
        ax.set_ylabel(_label(keys[1], data.model))
        ax.set_zlabel(_label(keys[2], data.model))
        for a in (ax.xaxis, ax.yaxis, ax.zaxis):
            a.pane.set_alpha(0.15)
    else:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel(_label(keys[0], data.model))
        ax.set_ylabel(_label(keys[1], data.model))
        ax.grid(True, color="0.92", lw=0.6, zorder=0)

    if legend:
        handles = [Line2D([], [], color=colors[c], lw=STABLE_WIDTH, label=c) for c in used_classes]
        handles += [Line2D([], [], color="black", lw=STABLE_WIDTH, label="stable"),
                    Line2D([], [], color="black", lw=UNSTABLE_WIDTH, label="unstable")]
        for kind in kinds_used:
            marker, short, name = BIFURCATION_STYLES.get(kind, _OTHER_BIF)
            handles.append(Line2D([], [], ls="none", marker=marker, mfc="white", mec="black",
                                  label=f"{short}: {name}"))
        if under_data is not None:
            upar = ", ".join(f"{k} = {v:.4g}" for k, v in under_data.params.items()
                             if data.params.get(k) != v)
            handles.append(Line2D([], [], color="0.5", lw=UNSTABLE_WIDTH + 0.6, alpha=under_alpha,
                                  label=f"faded: {upar or 'second atlas'}"))
        for n in sorted(iso_used):
            handles.append(Line2D([], [], color=COMPRESSION_GREY, lw=0.8, ls="-" if n == 1 else ":",
                                  label=f"max. compression, {n} leg{'s' if n > 1 else ''}\n(in place, level in l0)"))
        leg = fig.legend(handles=handles, loc="center left", bbox_to_anchor=(0.72 if three else 0.69, 0.5),
                         fontsize="small", frameon=False)
    if title is None:
        par = ", ".join(f"{k} = {v:.4g}" for k, v in data.params.items())
        title = (f"{data.model} atlas: {n_drawn} branches, {len(bifs)} bifurcations"
                 + (f"\n{par}" if par else ""))
    fig.suptitle(title, fontsize="medium", x=0.37 if legend else 0.5)
    if legend and figsize is None:
        widen_to_fit(fig, leg)   # long entries widen the figure, not run off its edge
    fig.atlas_keys = keys  # for callers and tests
    return fig
