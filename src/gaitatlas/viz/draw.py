"""Drawing primitives shared by the gait figures: leg colours, the model
(trunk, spring legs, feet), the ground, new Agg figures and atomic saving.

Artists carry ``gid`` tags so figures can be checked by content:
``trunk<tag>``, ``leg_<leg><tag>``, ``foot_<leg><tag>``, ``segment_<name><tag>``
and ``ground``. A stance foot is filled with its leg's colour, a swing foot
is open (white face); a stance leg is drawn in its colour, a swing leg
lighter. The far-side legs of a model with girdles (:func:`far_side_legs`)
are dashed, with smaller feet, behind the near-side legs.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from .skeleton import Pose, spring_path

#: colours of legs a model declares none for, by the leg's place in the model's leg order
LEG_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")
LEG_STYLES = ("-", "--", "-.", (0, (5, 1, 1, 1)))
TRUNK_COLOR = "#333333"
SWING_LIGHTEN = 0.45   # swing legs: the leg colour mixed with this much white
OPEN_FACE = "white"


def lighten(color, amount: float = SWING_LIGHTEN):
    """``color`` mixed with ``amount`` white (opaque, so overlapping legs do not blend)."""
    from matplotlib.colors import to_rgb

    c = np.array(to_rgb(color))
    return tuple(c + (1.0 - c) * amount)


def leg_colors(legs, model=None) -> dict[str, str]:
    """The colour of each of ``legs``: the one ``model`` (a name or a
    declaration) declares in ``leg_colors``, else :data:`LEG_PALETTE` by the
    leg's place in ``legs``."""
    declared = {}
    if model is not None:
        from gaitatlas.models import get_model

        declared = get_model(model).leg_colors
    return {leg: declared.get(leg, LEG_PALETTE[i % len(LEG_PALETTE)]) for i, leg in enumerate(legs)}


#: the dash pattern of a far-side leg's spring (a model with girdles, :func:`far_side_legs`)
FAR_SIDE_DASHES = (0, (2.2, 1.3))
#: marker size of a far-side foot relative to a near-side one
FAR_SIDE_FOOT = 0.75


def far_side_legs(legs, model=None) -> tuple[str, ...]:
    """The legs drawn on the far side (dashed, behind the others) of a model
    with girdles (``Model.girdles``: a four-legged model seen from its side):
    of each pair of mirror-image legs (``Model.contralateral``) the one the
    model lists later in ``legs`` (the viewer faces the side listed first).
    None for a model without girdles or without mirror-image legs (a biped,
    the leg pairs drawn as one leg each)."""
    if model is None:
        return ()
    from gaitatlas.models import get_model

    m = get_model(model)
    if not m.girdles:
        return ()
    order = {leg: i for i, leg in enumerate(m.legs or legs)}
    far = []
    for leg in legs:
        other = m.contralateral.get(leg)
        if other is not None and other != leg and order.get(leg, 0) > order.get(other, 0):
            far.append(leg)
    return tuple(far)


def new_figure(figsize=(6.4, 4.0), dpi: float = 100) -> Figure:
    """A figure on the Agg canvas (no pyplot state)."""
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


class PoseArtists:
    """The artists of one drawn instant of a model; :meth:`update` moves them."""

    def __init__(self, ax, pose: Pose, i: int = 0, *, dx: float = 0.0, tag: str = "",
                 colors: dict[str, str] | None = None, coils: int = 6, scale: float = 1.0,
                 far_side: tuple[str, ...] = ()):
        self.ax = ax
        self.legs = pose.legs
        self.colors = colors or leg_colors(self.legs)
        self.coils = coils
        self.far_side = tuple(far_side)
        self.springs, self.feet = {}, {}
        for k, leg in enumerate(self.legs):
            c = self.colors[leg]
            far = leg in self.far_side
            # the first legs drawn wider, so legs moving in unison all show;
            # far-side legs dashed, with smaller feet, behind the near side
            (self.springs[leg],) = ax.plot([], [], color=c, lw=max(2.4 - 0.8 * k, 1.0) * scale,
                                           ls=FAR_SIDE_DASHES if far else "-",
                                           solid_joinstyle="miter", gid=f"leg_{leg}{tag}")
            (self.feet[leg],) = ax.plot([], [], ls="none", marker="o",
                                        ms=5 * scale * (FAR_SIDE_FOOT if far else 1.0),
                                        mec=c, mew=1.2 * scale, gid=f"foot_{leg}{tag}")
        point_mass = pose.trunk.shape[1] == 1
        self.trunk, = ax.plot([], [], color=TRUNK_COLOR, solid_capstyle="round",
                              lw=(0 if point_mass else 7 * scale), marker="o",
                              ms=(13 * scale if point_mass else 0), mfc=TRUNK_COLOR,
                              mec="black", zorder=5, gid=f"trunk{tag}")
        self.segments = {}
        for name in pose.segments:
            (self.segments[name],) = ax.plot([], [], color=TRUNK_COLOR, lw=5 * scale,
                                             solid_capstyle="round", zorder=5,
                                             gid=f"segment_{name}{tag}")
        self.update(pose, i, dx)

    def update(self, pose: Pose, i: int, dx: float = 0.0):
        off = np.array([dx, 0.0])
        for leg in self.legs:
            st = bool(pose.stance[leg][i])
            path = spring_path(pose.joints[leg][i] + off, pose.feet[leg][i] + off,
                               pose.rest_length[leg], coils=self.coils)
            s = self.springs[leg]
            s.set_data(path[:, 0], path[:, 1])
            s.set_color(self.colors[leg] if st else lighten(self.colors[leg]))
            behind = 1.5 if leg in self.far_side else 0.0
            s.set_zorder((3 if st else 2) - behind + 0.01 * self.legs.index(leg))
            f = self.feet[leg]
            foot = pose.feet[leg][i] + off
            f.set_data([foot[0]], [foot[1]])
            f.set_markerfacecolor(self.colors[leg] if st else OPEN_FACE)
            f.set_zorder((4.5 if st else 4) - behind)
        tr = pose.trunk[i] + off
        self.trunk.set_data(tr[:, 0], tr[:, 1])
        for name, art in self.segments.items():
            seg = pose.segments[name][i] + off
            art.set_data(seg[:, 0], seg[:, 1])
        return self.artists

    @property
    def artists(self):
        return [*self.springs.values(), *self.feet.values(), self.trunk, *self.segments.values()]


def outside_figure(fig: Figure, tol: float = 0.5) -> list:
    """What of ``fig`` a saved file would cut: the legends, the figure's
    texts (its title) and the axes (with their tick labels, axis labels and
    texts, as drawn) whose extent reaches beyond the figure's edges by more
    than ``tol`` pixels."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    w, h = fig.bbox.width, fig.bbox.height
    out = []
    for a in [*fig.legends, *fig.texts, *([fig._suptitle] if fig._suptitle is not None else []), *fig.axes]:
        if not a.get_visible() or (hasattr(a, "get_text") and not a.get_text().strip()):
            continue
        e = a.get_tightbbox(r) if a in fig.axes else a.get_window_extent(r)
        if e is not None and (e.x0 < -tol or e.y0 < -tol or e.x1 > w + tol or e.y1 > h + tol):
            out.append(a)
    return out


def widen_to_fit(fig: Figure, artist, pad: float = 0.1) -> None:
    """Widen ``fig`` on the right until ``artist`` (a legend beside the
    axes) ends ``pad`` inches inside it, everything else kept where it is in
    inches: the axes, the figure legends and the title are anchored in
    figure fractions, which are scaled to the new width."""
    fig.canvas.draw()
    right = artist.get_window_extent(fig.canvas.get_renderer()).x1 / fig.dpi + pad
    old = fig.get_figwidth()
    if right <= old:
        return
    r = old / right
    fig.set_figwidth(right)
    for ax in fig.axes:
        p = ax.get_position()
        ax.set_position([p.x0 * r, p.y0, p.width * r, p.height])
    for leg in fig.legends:
        b = leg.get_bbox_to_anchor().transformed(fig.transFigure.inverted())
        leg.set_bbox_to_anchor((b.x0 * r, b.y0, b.width * r, b.height), transform=fig.transFigure)
    if fig._suptitle is not None:
        fig._suptitle.set_x(fig._suptitle.get_position()[0] * r)


def draw_ground(ax, x0: float, x1: float, *, hatch: float = 0.1, depth: float = 0.06):
    """The ground line y = 0 from x0 to x1 with hatching below it (moves with
    the world, so a moving camera shows motion)."""
    ax.plot([x0, x1], [0.0, 0.0], color="black", lw=1.0, zorder=1, gid="ground")
    xs = np.arange(np.floor(x0 / hatch) * hatch, x1 + hatch, hatch)
    segs = [[(x, 0.0), (x - depth, -depth)] for x in xs]
    ax.add_collection(LineCollection(segs, colors="0.55", lw=0.7, zorder=1))


@contextmanager
def atomic_path(out):
    """Yield a temporary path beside ``out`` (same suffix); on success it
    replaces ``out`` in one rename, on failure it is removed."""
    out = Path(out)
    fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".",
                               prefix=f".{out.name}.", suffix=out.suffix)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def save_figure(fig: Figure, out, *, dpi: float | None = None) -> Path:
    """Save ``fig`` atomically; the format follows the suffix (png, pdf, svg, ...)."""
    out = Path(out)
    fmt = out.suffix.lstrip(".").lower()
    if fmt not in fig.canvas.get_supported_filetypes():
        raise ValueError(f"cannot save a figure as {out.suffix or 'a file without suffix'}; "
                         f"use one of: {', '.join(sorted(fig.canvas.get_supported_filetypes()))}")
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi)
    return out
