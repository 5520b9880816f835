"""Data sets shipped inside gaitatlas (``src/gaitatlas/data``; attribution in its NOTICE).

``load_builtin("human-walking")``: vertical GRF under one foot of a person walking on an
instrumented treadmill, 100 Hz, about 55.6 s, 45 strides (GaitAnalysisToolKit 0.2.0,
Apache-2.0). The source does not say which foot; it is labelled ``"r"`` (the biped
models' section is the right touch-down), so mirroring adds ``"l"``. Newtons.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

from .data import load_grf_csv
from .recording import GrfRecording

__all__ = ["BuiltinDataset", "BUILTIN", "available", "builtin_path", "load_builtin"]


@dataclass(frozen=True)
class BuiltinDataset:
    """A shipped recording: file name in ``gaitatlas/data`` and how to read it."""

    name: str
    filename: str
    description: str
    legs: tuple[str, ...]
    units: str = "N"
    licence: str = ""
    attribution: str = ""


BUILTIN: dict[str, BuiltinDataset] = {
    "human-walking": BuiltinDataset(
        name="human-walking",
        filename="human_walking_vgrf_one_foot.csv",
        description=(
            "Vertical GRF under one foot, human treadmill walking, 100 Hz, 55.6 s, "
            "about 45 strides of 1.20 s, duty factor about 0.62, peak about 1040 N"
        ),
        legs=("r",),
        units="N",
        licence="Apache-2.0",
        attribution=(
            "Copyright 2014-2025 GaitAnalysisToolKit Authors; file "
            "gaitanalysis/tests/data/example_vertical_grf.csv of GaitAnalysisToolKit 0.2.0 "
            "(Cleveland State University, Human Motion and Control Lab)"
        ),
    ),
}


def available() -> dict[str, str]:
    """Names of the built-in data sets → one-line descriptions."""
    return {k: v.description for k, v in BUILTIN.items()}


def _get(name: str) -> BuiltinDataset:
    try:
        return BUILTIN[name]
    except KeyError:
        raise ValueError(f"no built-in data set {name!r}; available: {sorted(BUILTIN)}") from None


def builtin_path(name: str):
    """The shipped file of data set ``name`` (an importlib.resources Traversable)."""
    return resources.files("gaitatlas").joinpath("data", _get(name).filename)


def load_builtin(name: str) -> GrfRecording:
    """Load built-in data set ``name`` (see :func:`available`) as a :class:`GrfRecording`."""
    ds = _get(name)
    with resources.as_file(builtin_path(name)) as path:
        return load_grf_csv(path, legs=ds.legs, units=ds.units, has_header=False)
