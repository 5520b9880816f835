"""What a study computes: :class:`StudyPlan` (the model, the study
parameter(s) and their values, the fixed parameters, the explorer's options)
and its atlases, one per value (or per pair of values), each with every
model parameter and its file name. Everything is checked here, before any
file is written."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

from gaitatlas.explorer.options import ExploreOptions
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models import get_model

from .values import as_values, study_parameter

#: the folder of the atlases inside the study folder
ATLAS_DIR = "atlases"


@dataclass(frozen=True)
class PlannedAtlas:
    """One atlas of a study: its study value(s), every model parameter, its path (relative to DIR)."""

    id: int
    value: float
    value2: float | None
    params: dict[str, float]
    path: str


@dataclass(frozen=True)
class StudyPlan:
    model: str
    model_version: str
    param: str
    values: tuple[float, ...]
    param2: str | None
    values2: tuple[float, ...] | None
    params: dict[str, float]     # the fixed model parameters given (the others keep their defaults)
    options: ExploreOptions      # patterns resolved

    @classmethod
    def make(cls, model, param: str, values, *, param2: str | None = None, values2=None,
             params: Mapping[str, float] | None = None, options: ExploreOptions | None = None) -> "StudyPlan":
        """The checked plan; a ParameterError for an unknown model or
        parameter, an empty range, a value outside the parameter's range, a
        fixed parameter that is also a study parameter."""
        m = get_model(model)
        p1 = study_parameter(m, param)
        vals = as_values(values, p1)
        vals2 = None
        if param2 is not None:
            if param2 == param:
                raise ParameterError(f"--param2 {param2} is the study's first parameter too")
            p2 = study_parameter(m, param2)
            if values2 is None:
                raise ParameterError(f"parameter {param2}: no values given (--values2)")
            vals2 = as_values(values2, p2)
        elif values2 is not None:
            raise ParameterError("values2 given without param2")
        fixed = dict(params or {})
        for name in (param, param2):
            if name is not None and name in fixed:
                raise ParameterError(f"parameter {name} is a study parameter; it cannot be fixed too")
        fixed = {k: float(v) for k, v in fixed.items()}
        m.spec.params(fixed)  # unknown names, values out of range
        opts = (options or ExploreOptions()).for_model(m)
        plan = cls(m.name, m.spec.version, param, vals, param2, vals2, fixed, opts)
        plan.atlases()  # every combination within the ranges
        return plan

    def atlases(self) -> list[PlannedAtlas]:
        """The atlases in study order (the first parameter's values outermost)."""
        spec = get_model(self.model).spec
        pairs = [(v, None) for v in self.values] if self.param2 is None else \
            [(v, v2) for v in self.values for v2 in self.values2]
        out = []
        for i, (v, v2) in enumerate(pairs):
            given = {**self.params, self.param: v}
            if self.param2 is not None:
                given[self.param2] = v2
            full = spec.params_dict(spec.params(given))
            out.append(PlannedAtlas(i, v, v2, full, f"{ATLAS_DIR}/atlas-{i:04d}.sqlite"))
        return out

    def meta(self) -> dict:
        """What the index's ``meta`` holds of the plan (and compares on resume)."""
        return {"model": self.model, "model_version": self.model_version, "param": self.param,
                "values": list(self.values), "param2": self.param2,
                "values2": None if self.values2 is None else list(self.values2),
                "params": self.params, "options": self.options.as_dict()}

    def differences(self, meta: Mapping) -> list[str]:
        """What differs between this plan and the ``meta`` of a stored study."""
        mine = self.meta()
        out = []
        for k in ("model", "param", "values", "param2", "values2", "params", "options"):
            theirs = meta.get(k)
            if theirs == mine[k]:
                continue
            if isinstance(theirs, dict) and isinstance(mine[k], dict):
                keys = sorted(n for n in set(theirs) | set(mine[k]) if theirs.get(n) != mine[k].get(n))
                out.append(f"{k} " + ", ".join(f"{n}={theirs.get(n)} (this run: {mine[k].get(n)})" for n in keys))
            else:
                out.append(f"{k} {_short(theirs)} (this run: {_short(mine[k])})")
        return out


def _short(v) -> str:
    if isinstance(v, list):
        v = [round(x, 6) if isinstance(x, float) else x for x in v]
    return str(v)


__all__ = ["ATLAS_DIR", "PlannedAtlas", "StudyPlan"]
