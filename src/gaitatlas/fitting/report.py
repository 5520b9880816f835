"""Figures and files of a fit: measured vs model forces, sensitivity bars, fit.json.

All figures are matplotlib Figures on the Agg canvas (no pyplot state) and are saved
atomically (temporary file beside the target, then one rename), as is fit.json.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gaitatlas.viz.draw import atomic_path, leg_colors, new_figure, save_figure

from .fit import FitResult
from .sensitivity import SensitivityResult

__all__ = ["fit_figure", "sensitivity_figure", "write_json", "write_fit_json"]


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def write_json(obj, path: str | Path) -> Path:
    """Write ``obj`` as JSON atomically (temporary file, then rename)."""
    path = Path(path)
    text = json.dumps(obj, indent=2, default=_json_default, allow_nan=True)
    with atomic_path(path) as tmp:
        tmp.write_text(text + "\n")
    return path


def write_fit_json(fit: FitResult, path: str | Path,
                   sens: SensitivityResult | None = None) -> Path:
    """fit.json: :meth:`FitResult.to_dict`, plus the sensitivity study if given."""
    d = fit.to_dict()
    if sens is not None:
        d["sensitivity"] = sens.to_dict()
    return write_json(d, path)


def fit_figure(fit: FitResult, out: str | Path | None = None, *, title: str | None = None):
    """Measured mean ± sd versus the fitted model, one panel per leg (t/T, body weights).

    Returns the Figure; saves it to ``out`` (format from the suffix) if given.
    """
    legs = fit.curves.legs
    n = len(legs)
    ncol = 2 if n > 1 else 1
    nrow = (n + ncol - 1) // ncol
    fig = new_figure(figsize=(5.2 * ncol, 2.9 * nrow + 0.7), dpi=110)
    colors = leg_colors(fit.curves.model_legs)
    data = fit.data
    phase = np.asarray(fit.curves.phase)
    axes = []
    for k, leg in enumerate(legs):
        ax = fig.add_subplot(nrow, ncol, k + 1, sharey=axes[0] if axes else None)
        axes.append(ax)
        mean = np.asarray(data.curve(leg))
        sd = np.asarray(data.sd[data.index(leg)])
        ax.fill_between(phase, mean - sd, mean + sd, color="0.8", lw=0,
                        label="measured ± sd")
        ax.plot(phase, mean, color="0.25", lw=1.4, label="measured mean")
        mleg = fit.curves.model_legs[k]
        ax.plot(phase, fit.curves.forces[k], color=colors.get(mleg, "C0"), lw=1.8,
                ls="--", label=f"model ({mleg})")
        tag = " (mirrored)" if leg in data.mirrored else ""
        ax.set_title(f"leg {leg}{tag}: R² = {fit.r2[leg]:.3f}", fontsize=10)
        ax.set_xlim(0, 1)
        ax.grid(alpha=0.3)
        if k % ncol == 0:
            ax.set_ylabel("vertical GRF [body weights]")
        if k >= n - ncol:
            ax.set_xlabel("normalised stride time t/T")
        if k == 0:
            handles, labels = ax.get_legend_handles_labels()
    dim = ""
    if fit.stride_time_s is not None:
        dim = (f", stride {fit.stride_time_s:.3f} s (measured {fit.measured_stride_time_s:.3f} s)"
               f", speed {fit.speed_m_s:.2f} m/s at l0 = {fit.leg_length_m:.2f} m")
    pars = ", ".join(f"{k} = {fit.params[k]:.4g}" for k in fit.params
                     if k in _param_names(fit))
    fig.suptitle(title or f"{fit.model} {fit.gait} fitted to {Path(str(data.source)).name}: "
                 f"mean R² = {fit.r2_mean:.3f}\n{pars}{dim}", fontsize=9.5)
    labels = [lab.replace(f" ({fit.curves.model_legs[0]})", "") for lab in labels]
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    if out is not None:
        save_figure(fig, out)
    return fig


def _param_names(fit: FitResult) -> set[str]:
    """The model parameters that were free (group names resolved to their members)."""
    prob = fit.problem
    if prob is None:
        return set(fit.free_params)
    names = prob.pmap.spec.parameter_names
    return {names[idx[0]] for idx in prob.pi}


def sensitivity_figure(sens: SensitivityResult, out: str | Path | None = None, *,
                       title: str | None = None):
    """Cost increase when each free value is fixed at ±δ and the others re-optimised.

    Bars (log scale) for +δ and −δ per value; the dashed line is ΔC_noise, the increase
    that one standard deviation of the value costs (so a bar at 100 × the line means
    δ ≈ 10 σ). Returns the Figure; saves it to ``out`` if given.
    """
    names = [e.name for e in sens.entries]
    n = len(names)
    fig = new_figure(figsize=(max(5.0, 0.75 * n + 2.0), 3.8), dpi=110)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(n)
    plus = np.array([e.increase_plus for e in sens.entries], float)
    minus = np.array([e.increase_minus for e in sens.entries], float)
    floor = max(1e-16, 1e-3 * np.nanmin(np.concatenate([plus[plus > 0], minus[minus > 0],
                                                         [sens.noise_cost or 1.0]])))
    ax.bar(x - 0.2, np.where(plus > 0, plus, floor), width=0.4, color="C0",
           label=f"+{sens.relative_delta:.0%}")
    ax.bar(x + 0.2, np.where(minus > 0, minus, floor), width=0.4, color="C1",
           label=f"−{sens.relative_delta:.0%}")
    for i, (p, m) in enumerate(zip(plus, minus)):
        if not np.isfinite(p):
            ax.text(i - 0.2, floor, "n/a", ha="center", va="bottom", fontsize=7, rotation=90)
        if not np.isfinite(m):
            ax.text(i + 0.2, floor, "n/a", ha="center", va="bottom", fontsize=7, rotation=90)
    if sens.noise_cost > 0:
        ax.axhline(sens.noise_cost, color="k", ls="--", lw=1,
                   label="ΔC_noise (1 σ of a value)")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=30, ha="right")
    ax.set_ylabel("cost increase [(M g)²]")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    ax.set_title(title or f"sensitivity: one value fixed at ±{sens.relative_delta:.0%}, "
                          f"the others re-optimised\n(optimum cost {sens.cost:.3g}; "
                          f"noise se from {sens.noise_source})", fontsize=9)
    fig.tight_layout()
    if out is not None:
        save_figure(fig, out)
    return fig
