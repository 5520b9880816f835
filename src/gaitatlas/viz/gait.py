"""Figures of one gait: footfall diagram with vertical GRFs, a key-frame
strip, leg-angle trajectories and an animation.

Each function takes ``source`` — a :class:`~gaitatlas.gaits.gait.Gait`, a
:class:`~gaitatlas.viz.data.GaitData`, a ``(trajectory, metrics)`` pair or a
trajectory (see :func:`~gaitatlas.viz.data.gait_data`; ``model=`` and
``params=`` say which model drew a bare trajectory) — and returns a
matplotlib :class:`~matplotlib.figure.Figure` on the Agg canvas (or, for the
animation, a :class:`~matplotlib.animation.FuncAnimation`). Time is shown as
normalised stride time t/T from the stride's start (the Poincaré section),
lengths in l0, forces in M g (docs/models.md §0).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from matplotlib import animation as mpl_animation
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from .data import GaitData, gait_data, leg_angles, smooth_segments, vertical_grf
from .skeleton import stance_mask
from .draw import (
    LEG_STYLES, PoseArtists, atomic_path, draw_ground, far_side_legs, leg_colors, new_figure,
)

__all__ = [
    "footfall_figure", "keyframes_figure", "leg_angle_figure", "gait_animation",
    "save_animation", "animate_gait", "stance_bars", "keyframe_times", "animation_times",
    "ffmpeg_available",
]


# --- (a) footfall diagram ---------------------------------------------------

def stance_bars(data: GaitData) -> dict[str, list[tuple[float, float]]]:
    """Stance intervals [a, b] (in t/T) of each leg over the first stride, from
    the trajectory's recorded leg phases: a stance that wraps around the
    stride's start shows as one interval at each end."""
    tr = data.trajectory
    T, t0 = data.stride_time, data.t0
    sel = tr.t <= t0 + T * (1 + 1e-12)
    t = tr.t[sel]
    out = {}
    for leg in data.legs:
        st = stance_mask(tr.z[sel], data.spec, leg)
        out[leg] = [((t[s.start] - t0) / T, min((t[s.stop - 1] - t0) / T, 1.0))
                    for s, is_st in _runs(st, t) if is_st and t[s.stop - 1] > t[s.start]]
    return out


def footfall_figure(source, *, model=None, params=None, legs=None, total: bool = True,
                    figsize=(6.4, 4.4), dpi: float = 100, title: str | None = None):
    """Footfall diagram over one stride: a bar per leg (stance filled, gid
    ``stance_<leg>``) above the vertical ground reaction force of every leg
    (gid ``grf_<leg>``, and their sum ``grf_total``) on normalised stride time."""
    data = gait_data(source, model=model, params=params)
    legs = tuple(legs) if legs else data.legs
    colors = leg_colors(data.legs, data.spec.name)
    T, t0 = data.stride_time, data.t0
    fig = new_figure(figsize, dpi)
    title = title if title is not None else _title(data)
    # room for the title's lines (three with a gait-graph line)
    gs = fig.add_gridspec(2, 1, height_ratios=[0.25 + 0.22 * len(legs), 2.2], hspace=0.08,
                          top=0.92 - 0.03 * (title.count("\n") + 1))
    axb = fig.add_subplot(gs[0])
    axf = fig.add_subplot(gs[1], sharex=axb)

    bars = stance_bars(data)
    h = 0.62
    for row, leg in enumerate(legs):
        yc = len(legs) - 1 - row
        axb.add_patch(Rectangle((0.0, yc - h / 2), 1.0, h, fc="none", ec="0.6", lw=0.8,
                                gid=f"row_{leg}"))
        for a, b in bars[leg]:
            axb.add_patch(Rectangle((a, yc - h / 2), b - a, h, fc=colors[leg], ec="black",
                                    lw=0.6, gid=f"stance_{leg}"))
    _girdle_marks(axb, legs, data.spec.name)
    axb.set_yticks(range(len(legs)))
    axb.set_yticklabels(list(reversed(legs)))
    axb.set_ylim(-0.6, len(legs) - 0.4)
    axb.tick_params(labelbottom=False, left=False, bottom=False)
    for side in ("top", "right", "left", "bottom"):
        axb.spines[side].set_visible(False)

    tr = data.trajectory
    sel = tr.t <= t0 + T * (1 + 1e-12)
    x = (tr.t[sel] - t0) / T
    grf = vertical_grf(data)[sel]
    for k, leg in enumerate(data.legs):
        if leg not in legs:
            continue
        axf.plot(x, grf[:, k], color=colors[leg], lw=_lw(k), ls=LEG_STYLES[k % len(LEG_STYLES)],
                 label=f"leg {leg}", gid=f"grf_{leg}")
    if total and len(legs) > 1:
        cols = [data.legs.index(leg) for leg in legs]
        axf.plot(x, grf[:, cols].sum(axis=1), color="0.7", lw=2.6, label="total",
                 gid="grf_total", zorder=1.5)
    axf.axhline(1.0, color="0.6", lw=0.7, ls=":", gid="body_weight")
    axf.set_xlim(0.0, 1.0)
    axf.set_ylim(bottom=0.0)
    axf.set_xlabel("normalised stride time t/T")
    axf.set_ylabel("vertical GRF [M g]")
    axf.legend(loc="upper right", fontsize="small", frameon=False)
    fig.suptitle(title, fontsize="medium")
    return fig


def _girdles(model) -> dict[str, str]:
    from gaitatlas.models import get_model

    return dict(get_model(model).girdles)


def _girdle_marks(ax, legs, model) -> None:
    """In a footfall diagram of a model with girdles: a line between the rows of
    the hind and the fore legs where they are grouped (gid ``girdle_separator``)
    and each group's name at its right (gids ``girdle_hind``, ``girdle_fore``)."""
    girdles = _girdles(model)
    if not girdles:
        return
    rows = {leg: len(legs) - 1 - r for r, leg in enumerate(legs)}
    for name in ("hind", "fore"):
        ys = [rows[leg] for leg in legs if girdles.get(leg) == name]
        if ys:
            ax.text(1.01, (min(ys) + max(ys)) / 2, name, transform=ax.get_yaxis_transform(),
                    ha="left", va="center", fontsize="small", color="0.35", gid=f"girdle_{name}")
    kinds = [girdles.get(leg) for leg in legs]
    for r in range(1, len(legs)):
        if kinds[r] != kinds[r - 1] and kinds[r] and kinds[r - 1]:
            y = len(legs) - r - 0.5
            ax.plot([0.0, 1.0], [y, y], color="0.45", lw=0.8, ls="--", gid="girdle_separator")


def _title(data: GaitData, sep: str = "\n") -> str:
    parts = [f"T = {data.stride_time:.3f}"]
    extra = ""
    m = data.metrics
    if m is not None:
        parts.append(f"v = {m.speed:.3f}")
        duty = ", ".join(f"{leg} {d:.2f}" for leg, d in m.duty_factors.items())
        parts.append(f"duty {duty}")
        girdles = _girdles(data.spec.name)
        if girdles:
            from gaitatlas.gaits.hildebrand import gait_graph_coordinates

            c = gait_graph_coordinates(m.footfalls, m.stride_time, data.legs, girdles)
            if c is not None:
                extra = (sep + f"gait graph: hind duty {c.duty_factor_hind:.3f}, fore lag "
                         f"{c.phase_fore_hind:.3f} ({'symmetric' if c.symmetric else 'asymmetric'}, "
                         f"{c.region}{', ' + c.leads if c.leads else ''})")
    return (data.label or data.spec.name) + sep + "   ".join(parts) + extra


def _lw(k: int) -> float:
    """Line width of the k-th leg: wider first, so coinciding curves of
    legs moving in unison show every leg's colour."""
    return max(2.6 - 0.8 * k, 1.0)


# --- (b) key-frame strip ----------------------------------------------------

def keyframe_times(data: GaitData, n_frames: int, strides: float = 1.0) -> np.ndarray:
    """Times of ``n_frames`` key frames equally spaced over ``strides`` strides
    from the stride's start (the last one a step before the end)."""
    return data.t0 + np.arange(n_frames) * (strides * data.stride_time / n_frames)


def keyframes_figure(source, n_frames: int = 8, *, strides: int = 1, spacing: float | None = None,
                     model=None, params=None, figsize=None, dpi: float = 100,
                     show_time: bool = True, title: str | None = None):
    """A strip of ``n_frames`` key frames of the model moving left to right over
    ``strides`` strides: trunk, spring legs (coils widen with compression),
    stance feet filled, swing feet open and swing legs lighter.

    Frames keep their real forward progress plus a constant gap so that
    consecutive frames are at least ``spacing`` (l0) apart (default: the
    model's widest extent plus a margin); in-place gaits are spread out by the
    gap alone. Artists of frame k are tagged ``trunk_k``, ``leg_<leg>_k``,
    ``foot_<leg>_k``.
    """
    if n_frames < 1:
        raise ValueError(f"n_frames={n_frames} must be >= 1")
    data = gait_data(source, model=model, params=params, strides=strides)
    _check_strides(data, strides)
    times = keyframe_times(data, n_frames, strides)
    pose = data.pose(times)
    pts = pose.points()                                   # (n, m, 2)
    rel = pts[..., 0] - pose.com[:, None, 0]
    if spacing is None:
        spacing = max(float(rel.max() - rel.min()), 0.45) + 0.35
    adv = np.diff(pose.com[:, 0])
    gap = max(0.0, spacing - (adv.min() if adv.size else 0.0))
    dxs = gap * np.arange(n_frames)
    xs = pts[..., 0] + dxs[:, None]
    x0, x1 = float(xs.min()) - 0.2, float(xs.max()) + 0.2
    # room for the trunk's disc (13 pt across) above the highest point: in
    # l0, more in a long strip drawn at a small scale
    w = figsize[0] if figsize is not None else float(np.clip(1.05 * (x1 - x0), 6.4, 16.0))
    ytop = float(pts[..., 1].max()) + max(0.15, 8.0 / 72.0 / (0.98 * w / (x1 - x0)))
    # (a swing foot may pass below the ground line: the limits and the time
    # labels below it come from every frame's points)
    low = min(0.0, float(pts[..., 1].min()) - 0.05)
    ybot = low - (0.3 if show_time else 0.12)
    if figsize is None:
        figsize = (w, w * (ytop - ybot) / (x1 - x0) + (0.45 if title != "" else 0.05))
    fig = new_figure(figsize, dpi)
    ax = fig.add_axes([0.01, 0.01, 0.98, 0.86 if title != "" else 0.98])
    draw_ground(ax, x0, x1)
    colors = leg_colors(pose.legs, data.spec.name)
    far = far_side_legs(pose.legs, data.spec.name)
    for k in range(n_frames):
        PoseArtists(ax, pose, k, dx=dxs[k], tag=f"_{k}", colors=colors, far_side=far)
        if show_time:
            ax.text(pose.com[k, 0] + dxs[k], low - 0.2, f"{(times[k] - data.t0) / data.stride_time:.2f}",
                    ha="center", va="center", fontsize="small", color="0.3", gid=f"time_{k}")
    ax.set_xlim(x0, x1)
    ax.set_ylim(ybot, ytop)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if title != "":
        fig.suptitle(title if title is not None else
                     f"{_title(data)}   (numbers: t/T)", fontsize="small")
    return fig


def _check_strides(data: GaitData, strides: float):
    if strides <= 0:
        raise ValueError(f"strides={strides} must be > 0")
    if data.strides < strides - 1e-9:
        raise ValueError(f"the trajectory covers {data.strides:.3g} strides, fewer than {strides}")


# --- (c) leg angles ---------------------------------------------------------

def _runs(mask: np.ndarray, t: np.ndarray) -> list[tuple[slice, bool]]:
    """Maximal index runs of equal ``mask``; a run never spans an event time
    pair (the two samples at one time belong to the two sides)."""
    out = []
    for seg in smooth_segments(t):
        m = mask[seg]
        cuts = np.flatnonzero(np.diff(m.astype(int)) != 0) + 1
        b = np.concatenate([[0], cuts, [m.size]]) + seg.start
        out += [(slice(p, q), bool(mask[p])) for p, q in zip(b[:-1], b[1:])]
    # join runs of equal kind that touch at an event (no change of phase)
    joined: list[tuple[slice, bool]] = []
    for s, st in out:
        if joined and joined[-1][1] == st and joined[-1][0].stop == s.start:
            joined[-1] = (slice(joined[-1][0].start, s.stop), st)
        else:
            joined.append((s, st))
    return joined


def leg_angle_figure(source, *, strides: int = 1, model=None, params=None, legs=None,
                     figsize=(6.4, 4.8), dpi: float = 100, degrees: bool = False,
                     title: str | None = None):
    """Leg angle α and angular rate α̇ of every leg over ``strides`` strides,
    stance dotted and swing solid (Line2D gids ``angle_<leg>_stance|swing``
    and ``rate_<leg>_stance|swing``, one line per phase interval)."""
    data = gait_data(source, model=model, params=params, strides=strides)
    _check_strides(data, strides)
    legs = tuple(legs) if legs else data.legs
    colors = leg_colors(data.legs, data.spec.name)
    tr = data.trajectory
    sel = tr.t <= data.t0 + strides * data.stride_time * (1 + 1e-12)
    t = tr.t[sel]
    x = (t - data.t0) / data.stride_time
    ang = leg_angles(data)
    scale = 180.0 / np.pi if degrees else 1.0
    unit = "deg" if degrees else "rad"
    fig = new_figure(figsize, dpi)
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    for k, leg in enumerate(legs):
        a, r = ang[leg]
        st = stance_mask(tr.z, data.spec, leg)[sel]
        for s, is_st in _runs(st, t):
            if t[s.stop - 1] <= t[s.start]:
                continue                   # a phase lasting no time (the last sample)
            kind = "stance" if is_st else "swing"
            ls = ":" if is_st else "-"
            ax1.plot(x[s], scale * a[sel][s], color=colors[leg], ls=ls, lw=_lw(k),
                     gid=f"angle_{leg}_{kind}")
            ax2.plot(x[s], scale * r[sel][s], color=colors[leg], ls=ls, lw=_lw(k),
                     gid=f"rate_{leg}_{kind}")
    for k in range(1, int(np.ceil(strides))):
        for ax in (ax1, ax2):
            ax.axvline(k, color="0.7", lw=0.7)
    for ax in (ax1, ax2):
        ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
    ax1.set_ylabel(f"leg angle α [{unit}]")
    ax2.set_ylabel(f"α̇ [{unit} / √(l0/g)]")
    ax2.set_xlabel("normalised stride time t/T")
    ax1.set_xlim(0.0, float(x[-1]))
    ax1.tick_params(labelbottom=False)
    handles = [Line2D([], [], color=colors[leg], lw=_lw(k), label=f"leg {leg}")
               for k, leg in enumerate(legs)]
    handles += [Line2D([], [], color="0.3", ls="-", label="swing"),
                Line2D([], [], color="0.3", ls=":", label="stance")]
    title = title if title is not None else _title(data)
    drop = 0.035 * max(title.count("\n") - 1, 0)    # a third title line moves the legend down
    fig.subplots_adjust(top=0.83 - drop, hspace=0.12)
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.91 - drop),
               fontsize="small", frameon=False, ncol=len(handles))
    fig.suptitle(title, fontsize="medium")
    fig.align_ylabels([ax1, ax2])
    return fig


# --- (d) animation ----------------------------------------------------------

def animation_times(data: GaitData, n_frames: int, strides: float) -> np.ndarray:
    """Frame times: ``n_frames`` equally spaced over ``strides`` strides (the
    last a step before the end, so the animation loops without a repeat)."""
    return data.t0 + np.arange(n_frames) * (strides * data.stride_time / n_frames)


def ffmpeg_available() -> bool:
    return shutil.which("ffmpeg") is not None and mpl_animation.writers.is_available("ffmpeg")


def gait_animation(source, n_frames: int = 60, *, strides: int = 3, fps: float = 20,
                   view_width: float = 3.0, model=None, params=None, width: float = 6.0,
                   dpi: float = 80, show_time: bool = True):
    """An animation of ``n_frames`` frames over ``strides`` strides: the model on
    a hatched ground line, the camera following the COM horizontally
    (``view_width`` l0 wide, or wider where the body is: every frame's body
    and feet inside, as in height). Returns a FuncAnimation (its
    ``save_count`` is ``n_frames``; the figure is ``anim._fig``)."""
    if n_frames < 1:
        raise ValueError(f"n_frames={n_frames} must be >= 1")
    if not view_width > 0:
        raise ValueError(f"view_width={view_width} must be > 0")
    data = gait_data(source, model=model, params=params, strides=strides)
    _check_strides(data, strides)
    times = animation_times(data, n_frames, strides)
    pose = data.pose(times)
    pts = pose.points()
    # the limits from the whole track: every frame's body and feet inside (a
    # long flight's apex, a swing foot below the ground line, a long trunk)
    ytop = max(float(pts[..., 1].max()) + 0.25, 1.3)
    ybot = min(-0.15, float(pts[..., 1].min()) - 0.1)
    view_width = max(view_width, 2 * float(np.abs(pts[..., 0] - pose.com[:, None, 0]).max()) + 0.3)
    fig = new_figure((width, width * (ytop - ybot) / view_width), dpi)
    ax = fig.add_axes([0.0, 0.0, 1.0, 1.0])
    ax.set_axis_off()
    ax.set_aspect("equal")
    ax.set_ylim(ybot, ytop)
    cx = pose.com[:, 0]
    draw_ground(ax, float(cx.min()) - view_width, float(cx.max()) + view_width)
    arts = PoseArtists(ax, pose, 0, colors=leg_colors(pose.legs, data.spec.name),
                       far_side=far_side_legs(pose.legs, data.spec.name))
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, ha="left", va="top",
                    fontsize="small", color="0.25")
    name = data.label or data.spec.name

    def frame(k):
        arts.update(pose, k)
        ax.set_xlim(cx[k] - view_width / 2, cx[k] + view_width / 2)
        if show_time:
            label.set_text(f"{name}   t/T = {(times[k] - data.t0) / data.stride_time:5.2f}")
        return [*arts.artists, label]

    anim = mpl_animation.FuncAnimation(fig, frame, frames=n_frames, interval=1000.0 / fps,
                                       blit=False, repeat=True, cache_frame_data=False)
    anim.gaitatlas_fps = fps
    anim.gaitatlas_times = times
    return anim


def save_animation(anim, out, *, fps: float | None = None, dpi: float | None = None) -> Path:
    """Save atomically: ``.gif`` with Pillow, ``.mp4`` with ffmpeg (which must
    be on PATH)."""
    out = Path(out)
    fps = fps or getattr(anim, "gaitatlas_fps", 20)
    suffix = out.suffix.lower()
    if suffix == ".gif":
        writer = mpl_animation.PillowWriter(fps=fps)
    elif suffix == ".mp4":
        if not ffmpeg_available():
            raise ValueError("writing .mp4 needs ffmpeg on PATH; write a .gif instead")
        writer = mpl_animation.FFMpegWriter(fps=fps, codec="libx264",
                                            extra_args=["-pix_fmt", "yuv420p"])
    else:
        raise ValueError(f"cannot write an animation as {out.suffix or 'a file without suffix'};"
                         " use .gif (or .mp4 with ffmpeg)")
    with atomic_path(out) as tmp:
        anim.save(str(tmp), writer=writer, dpi=dpi or anim._fig.dpi)
    return out


def animate_gait(source, out, n_frames: int = 60, *, strides: int = 3, fps: float = 20,
                 **kwargs) -> Path:
    """:func:`gait_animation` saved to ``out`` (see :func:`save_animation`)."""
    out = Path(out)
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"cannot write an animation as {out.suffix or 'a file without suffix'};"
                         " use .gif (or .mp4 with ffmpeg)")
    if out.suffix.lower() == ".mp4" and not ffmpeg_available():
        raise ValueError("writing .mp4 needs ffmpeg on PATH; write a .gif instead")
    anim = gait_animation(source, n_frames, strides=strides, fps=fps, **kwargs)
    return save_animation(anim, out, fps=fps)
