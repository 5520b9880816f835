"""The main jobs in a few lines each: draw a gait or an atlas, open an atlas,
write the report (docs/api.md).

The other main jobs live where their layer is and are re-exported by
:mod:`gaitatlas`: :func:`~gaitatlas.gaits.find_gait`,
:func:`~gaitatlas.explorer.explore` with
:class:`~gaitatlas.explorer.ExploreOptions`, :func:`~gaitatlas.studies.run_study` with
:class:`~gaitatlas.studies.StudyOptions`, :func:`~gaitatlas.fitting.fit.fit_gait`
with :class:`~gaitatlas.fitting.fit.FitOptions`. Options are objects, as
there: an algorithm's knobs travel together and are checked once.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from gaitatlas.hybrid.model import ParameterError

GAIT_FIGURES = ("footfall", "keyframes", "angles", "animation")


@dataclass(frozen=True)
class GaitFigure:
    """What :func:`draw_gait` draws.

    ``kind``: ``footfall`` (footfall diagram with the vertical GRF of each leg),
    ``keyframes`` (a strip of ``frames`` key frames), ``angles`` (leg angles
    and rates) or ``animation`` (``frames`` frames at ``fps``; GIF, or MP4
    where ffmpeg exists); ``strides``: strides shown (key frames, angles,
    animation); ``dpi``, ``title``: as in matplotlib.
    """

    kind: str = "footfall"
    strides: int = 1
    frames: int = 8
    fps: float = 20.0
    dpi: float = 100.0
    title: str | None = None

    def __post_init__(self):
        if self.kind not in GAIT_FIGURES:
            raise ParameterError(f"figure kind {self.kind!r} is not one of {', '.join(GAIT_FIGURES)}")
        if not (isinstance(self.strides, int) and self.strides >= 1):
            raise ParameterError(f"strides={self.strides!r} must be an integer >= 1")
        if not (isinstance(self.frames, int) and 2 <= self.frames <= 2000):
            raise ParameterError(f"frames={self.frames!r} must be an integer in [2, 2000]")
        if not (0 < self.fps <= 120):
            raise ParameterError(f"fps={self.fps:g} must be in (0, 120]")
        if not (10 <= self.dpi <= 1200):
            raise ParameterError(f"dpi={self.dpi:g} must be in [10, 1200]")


@dataclass(frozen=True)
class AtlasView:
    """What :func:`draw_atlas` draws (see :func:`gaitatlas.viz.atlas.atlas_figure`).

    ``view``: ``"3d"`` (the model's default 3-D view) or ``"KEY1-KEY2"`` /
    ``"KEY1-KEY2-KEY3"`` with section keys, ``energy``, ``speed``,
    ``stride_time``, ``stride_length`` or ``max_compression``;
    ``compression``: grey isolines of leg compression; ``labels``: bifurcation
    labels; ``patterns``, ``classes``, ``branches``: draw only these.
    """

    view: str = "3d"
    compression: bool = True
    labels: bool = True
    legend: bool = True
    patterns: tuple[str, ...] | None = None
    classes: tuple[str, ...] | None = None
    branches: tuple[int, ...] | None = None
    dpi: float = 100.0
    title: str | None = None


@dataclass(frozen=True)
class ReportOptions:
    """What :func:`write_report` puts in the page: an animation for every
    ``every``-th point of a branch (``frames`` frames each) and the GRF curves
    sampled at ``grf_samples`` points a stride."""

    every: int = 3
    frames: int = 40
    grf_samples: int = 61
    title: str | None = None

    def __post_init__(self):
        for name, lo in (("every", 1), ("frames", 2), ("grf_samples", 8)):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= lo):
                raise ParameterError(f"{name}={v!r} must be an integer >= {lo}")


def find_named_gait(model: str, name: str, params: Mapping[str, float] | None = None, *,
                    free_params: Sequence[str] | None = None, box: float = 0.005, tol: float = 1e-9):
    """The periodic gait nearest to the model's named gait ``name``
    (``gaitatlas named-gaits MODEL`` lists them) and what the search changed:
    ``(Gait, NearestInfo)``. The named gait's rounded parameters are freed
    within ``box`` unless ``free_params`` says otherwise (``()``: none);
    ``params`` override the named gait's."""
    from gaitatlas.gaits.nearest import NearestOptions, find_nearest
    from gaitatlas.gaits.poincare import PoincareMap
    from gaitatlas.models import get_model

    named = get_model(model).named_gaits()
    if name not in named:
        raise ParameterError(f"unknown gait {name!r} for model {model}; known: {', '.join(named) or 'none'}")
    start = named[name]
    p = {**start.params, **(params or {})}
    pmap = PoincareMap(model, start.pattern, p)
    free = tuple(start.free_params) if free_params is None else tuple(free_params)
    opts = NearestOptions(free_params=free, box=box, unknown_states=tuple(start.unknown_states),
                          tol=tol)
    return find_nearest(model, start.pattern, start.guess(pmap.keys), p, opts, pmap=pmap)


def open_atlas(path: str | os.PathLike):
    """An existing atlas file, read-only (:class:`~gaitatlas.atlas.Atlas`):
    ``branches()``, ``points(branch_id)``, ``bifurcations()``, ``summary()``."""
    from gaitatlas.atlas import Atlas

    return Atlas.open(path)


def draw_gait(gait, out: str | os.PathLike, figure: GaitFigure | str = GaitFigure()) -> Path:
    """Draw ``gait`` (a :class:`~gaitatlas.gaits.Gait`, a stored atlas point's gait
    or a :class:`~gaitatlas.hybrid.Trajectory`) to the file ``out``; the format
    follows its suffix. Returns the path written (atomically)."""
    from gaitatlas import viz

    fig_opts = GaitFigure(kind=figure) if isinstance(figure, str) else figure
    if fig_opts.kind == "animation":
        return viz.animate_gait(gait, out, fig_opts.frames, strides=fig_opts.strides, fps=fig_opts.fps)
    if fig_opts.kind == "footfall":
        fig = viz.footfall_figure(gait, dpi=fig_opts.dpi, title=fig_opts.title)
    elif fig_opts.kind == "keyframes":
        fig = viz.keyframes_figure(gait, fig_opts.frames, strides=fig_opts.strides, dpi=fig_opts.dpi,
                                   title=fig_opts.title)
    else:
        fig = viz.leg_angle_figure(gait, strides=fig_opts.strides, dpi=fig_opts.dpi, title=fig_opts.title)
    return viz.save_figure(fig, out)


def draw_atlas(atlas, out: str | os.PathLike, view: AtlasView | str = AtlasView()) -> Path:
    """Draw the bifurcation diagram of ``atlas`` (a path or an open atlas) to ``out``."""
    from gaitatlas.viz import save_figure
    from gaitatlas.viz.atlas import atlas_figure

    v = AtlasView(view=view) if isinstance(view, str) else view

    def opt(x: Iterable | None):
        return None if x is None else tuple(x)

    fig = atlas_figure(atlas, v.view, compression=v.compression, labels=v.labels, legend=v.legend,
                       patterns=opt(v.patterns), classes=opt(v.classes), branches=opt(v.branches),
                       dpi=v.dpi, title=v.title)
    return save_figure(fig, out)


def write_report(atlas, out_dir: str | os.PathLike, options: ReportOptions = ReportOptions()):
    """Write the interactive atlas page ``out_dir/atlas.html`` (opens from disk,
    no server) and return what it holds (path, size, animated points)."""
    from gaitatlas.viz.report import write_report as _write

    return _write(atlas, Path(out_dir), every=options.every, frames=options.frames,
                  grf_samples=options.grf_samples, title=options.title)


__all__ = ["AtlasView", "GAIT_FIGURES", "GaitFigure", "ReportOptions", "draw_atlas", "draw_gait",
           "find_named_gait", "open_atlas", "write_report"]
