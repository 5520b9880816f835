"""The two-parameter step of a study (docs/models.md M11, docs/studies.md):
every fold, branch point and period doubling of the study's atlases
followed in (energy, parameter) across the study's range, and the
codimension-two points found on those curves.

After the atlases, :func:`study_critical` takes the atlases in study order
(a one-parameter study: their values of ``param``) and, for each one, every
bifurcation of a continued kind (``fold``, ``branch_point``,
``period_doubling``; period 1) that does not already lie on a curve followed
from an earlier atlas (same pattern and kind, within ``on_curve_tol`` in
(parameter, energy)). Each is followed by one Dask task
(:func:`follow_bifurcation`): the pattern's map at the atlas's parameters
(rtol = atol = 1e-12), the :class:`~gaitatlas.continuation.gaits.GaitParameterFamily`
over the study parameter, :func:`~gaitatlas.continuation.codim2.follow_codim2`
from the stored state (a branch point with its parent branch's secant as the
parent direction), both ways, within the study's parameter range and the
atlases' energy range. So a curve that exists only at some values (the
pitch mode's period doublings of a pitching trunk) is found from the first
atlas that has it, and a curve through several atlases is followed once.

A parameter whose study values include infinity (the leg pairs' ``J``) is
continued in ``q = 1/p`` from ``q = 1 / RECIPROCAL_MAX`` (p = 1000) up to
``1 / min(values)``: the atlas at p = inf has its own section (fewer state
coordinates) and is not a start; 1/p = 0 is reached only as a limit.

The records (``{params, kind, energy, state, curve, pattern, refined}``)
are merged (:func:`~gaitatlas.continuation.codim2.merge_records`) and written
as ``DIR/critical.json``; the curves (parameter, energy, kind, pattern, the
atlas and bifurcation each started from, why each half ended) as
``DIR/critical-curves.json``, which the two-parameter figure reads
(:mod:`gaitatlas.viz.study`). It names no model.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from gaitatlas.continuation.codim2 import TURNING_KIND as TURNING
from gaitatlas.hybrid.model import ParameterError

#: the file of the curves (beside critical.json)
CURVES_NAME = "critical-curves.json"
#: an infinite study value is approached to p = this (q = 1/p = 1e-3)
RECIPROCAL_MAX = 1000.0
#: a point within this fraction of a segment's length of a curve's polyline lies on it (the chord's sag)
SAG = 0.01
#: the bifurcation kinds that are followed
CONTINUED_KINDS = ("fold", "branch_point", "period_doubling")


@dataclass(frozen=True)
class CriticalOptions:
    """Knobs of the two-parameter step (units: those of the parameter and
    the energy, docs/models.md §0).

    ``kinds``: the bifurcation kinds followed; ``patterns``: only those of
    these patterns (None: every pattern of the atlases); ``max_points``: per
    half curve; ``ds``, ``ds_max``: the continuation's step in (z, q)
    arclength; ``beta_tol``: where a branch-point curve ends (|beta|, M11);
    ``on_curve_tol``: a bifurcation closer than this (relative, in q and E)
    to a curve already followed is not followed again; ``energy_range``:
    (lo, hi) of the curves (None: from the lowest energy of the atlases'
    points to the explorer's ``energy_max``); ``from_atlases``: ``"each"``
    (every atlas, skipping points on curves already followed) or
    ``"first"`` (the first atlas that can start curves only);
    ``jacobian``: the maps' monodromies, ``"exact"`` (the variational
    equations; central differences for a model without exact Jacobians) or
    ``"fd"``; ``gradient``: the test function's row of the augmented
    Jacobian (:class:`~gaitatlas.continuation.codim2.Codim2Problem`,
    ``"directional"`` or ``"coordinates"``).
    """

    kinds: tuple[str, ...] = CONTINUED_KINDS
    patterns: tuple[str, ...] | None = None
    max_points: int = 200
    ds: float = 0.02
    ds_max: float = 0.1
    beta_tol: float = 1e-5
    on_curve_tol: float = 2e-4
    energy_range: tuple[float, float] | None = None
    from_atlases: str = "each"
    jacobian: str = "exact"
    gradient: str = "directional"

    def __post_init__(self):
        bad = [k for k in self.kinds if k not in CONTINUED_KINDS]
        if not self.kinds or bad:
            raise ParameterError(f"critical kinds {list(self.kinds)!r}: each one of {', '.join(CONTINUED_KINDS)}")
        if not (isinstance(self.max_points, int) and self.max_points >= 2):
            raise ParameterError(f"critical max_points={self.max_points!r} must be an integer >= 2")
        for name in ("ds", "ds_max", "beta_tol", "on_curve_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"critical {name}={v!r} is outside its allowed range (0, inf)")
        if self.ds > self.ds_max:
            raise ParameterError(f"critical ds={self.ds} must not exceed ds_max={self.ds_max}")
        if self.energy_range is not None:
            lo, hi = self.energy_range
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError(f"critical energy_range={self.energy_range!r} must be (lo, hi), lo < hi")
        if self.from_atlases not in ("each", "first"):
            raise ParameterError(f"critical from_atlases={self.from_atlases!r} must be 'each' or 'first'")
        if self.jacobian not in ("exact", "fd"):
            raise ParameterError(f"critical jacobian={self.jacobian!r} must be 'exact' or 'fd'")
        if self.gradient not in ("directional", "coordinates"):
            raise ParameterError(f"critical gradient={self.gradient!r} must be 'directional' or 'coordinates'")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["kinds"] = list(self.kinds)
        d["patterns"] = None if self.patterns is None else list(self.patterns)
        d["energy_range"] = None if self.energy_range is None else list(self.energy_range)
        return d


# -- the continuation variable ---------------------------------------------------
@dataclass(frozen=True)
class Axis:
    """How the study parameter is continued: ``q`` = p (``reciprocal``
    False) or 1/p, within ``q_range``."""

    param: str
    reciprocal: bool
    q_range: tuple[float, float]

    @classmethod
    def of(cls, param: str, values: Sequence[float]) -> "Axis":
        vals = [float(v) for v in values]
        if len(vals) < 2:
            raise ParameterError("the two-parameter step (--critical) needs at least two values of "
                                 f"{param}: it follows bifurcations across them")
        if any(math.isinf(v) for v in vals):
            finite = [v for v in vals if math.isfinite(v)]
            if not finite or any(v <= 0 for v in vals):
                raise ParameterError(f"--critical with {param} = inf needs positive finite values too "
                                     "(it is continued in 1/" + param + ")")
            return cls(param, True, (1.0 / RECIPROCAL_MAX, 1.0 / min(finite)))
        return cls(param, False, (min(vals), max(vals)))

    def q(self, p: float) -> float:
        return 1.0 / p if self.reciprocal else p

    def p(self, q: float) -> float:
        return 1.0 / q if self.reciprocal else q

    @property
    def name(self) -> str:
        return f"1/{self.param}" if self.reciprocal else self.param

    def can_start(self, p: float) -> bool:
        return math.isfinite(p)


# -- one curve: a Dask task ----------------------------------------------------------
def follow_bifurcation(model: str, params: dict, pattern: str, kind: str, state: dict, tangent: dict | None,
                       axis: dict, energy_range: Sequence[float], options: dict) -> dict:
    """Follow the bifurcation ``kind`` of ``pattern`` at ``state`` (the
    atlas's ``params``) in (energy, q): ``{"records", "q", "params",
    "energy", "stop", "error"}`` (JSON-able; ``error`` a text where the
    start could not be corrected, then no curve)."""
    from gaitatlas.continuation import ContinuationOptions, Palc
    from gaitatlas.continuation.codim2 import follow_codim2
    from gaitatlas.continuation.gaits import GaitFamily, GaitParameterFamily
    from gaitatlas.continuation.problem import ContinuationError, EvaluationFailure
    from gaitatlas.gaits import PoincareMap

    ax = Axis(axis["param"], axis["reciprocal"], tuple(axis["q_range"]))
    opt = CriticalOptions(**{**options, "kinds": tuple(options["kinds"]),
                             "patterns": None if options["patterns"] is None else tuple(options["patterns"]),
                             "energy_range": None if options["energy_range"] is None
                             else tuple(options["energy_range"])})
    out: dict[str, Any] = {"records": [], "q": [], "params": [], "energy": [], "stop": [], "error": None}
    try:
        pmap = PoincareMap(model, pattern, params, rtol=1e-12, atol=1e-12)
        fam = GaitFamily(pmap, 1e-6)
        z = pmap.vector(state)
        sig = fam.signature(z)
        gp = GaitParameterFamily(pmap, ax.param, to_model=ax.p if ax.reciprocal else None,
                                 name=ax.name if ax.reciprocal else None, reference_signature=sig,
                                 jacobian=_jacobian_method(pmap, opt.jacobian))
        t = None if tangent is None else pmap.vector(tangent)
        copts = ContinuationOptions(
            ds=opt.ds, ds_max=opt.ds_max, newton_tol=1e-9, newton_max_iter=12, detect_folds=(ax.name,),
            detect_branch_points=False, limits={ax.name: tuple(ax.q_range), "energy": tuple(energy_range)},
            max_points=opt.max_points)
        q0 = ax.q(float(params[ax.param]))
        curve = follow_codim2(gp.family, kind, z, q0, options=copts, tangent=t, beta_tol=opt.beta_tol,
                              gradient=opt.gradient)
    except (ContinuationError, EvaluationFailure, ValueError, KeyError, np.linalg.LinAlgError) as exc:
        # (a pattern without a Poincaré map of its own, e.g. scheduled events, raises here too)
        out["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:300]
        return out
    for r in curve.records:
        r["pattern"] = pattern
    out["records"] = curve.records
    out["q"] = [float(x) for x in curve.params]
    out["params"] = [float(ax.p(x)) for x in curve.params]
    out["energy"] = [float(x) for x in curve.energy]
    out["stop"] = list(curve.stop)
    return out


def _jacobian_method(pmap, asked: str) -> str:
    """``asked``, or ``"fd"`` where ``"exact"`` is asked for on a model
    without exact Jacobians."""
    if asked != "exact":
        return asked
    from gaitatlas.gaits.monodromy import exact_kernel

    try:
        exact_kernel(pmap)
    except ImportError:     # no exact Jacobians of this model
        return "fd"
    return "exact"


# -- which bifurcations start curves ---------------------------------------------------
def _on_curve(curves: list[dict], pattern: str, kind: str, q: float, e: float, tol: float) -> bool:
    p = np.array([q, e])
    for c in curves:
        if c["pattern"] != pattern or c["kind"] != kind or len(c["q"]) < 1:
            continue
        P = np.column_stack([c["q"], c["energy"]])
        scale = np.array([max(1.0, abs(q)), max(1.0, abs(e))])
        if len(P) == 1:
            if np.all(np.abs(P[0] - p) <= tol * scale):
                return True
            continue
        a, b = P[:-1], P[1:]
        d = b - a
        dd = np.einsum("ij,ij->i", d, d)
        t = np.where(dd > 0, np.clip(np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1.0), 0, 1), 0.0)
        near = a + t[:, None] * d
        # the polyline's chords cut the curve: allow a sag of 1 % of the segment's length
        allow = tol * scale[None, :] + SAG * np.sqrt(dd)[:, None]
        if np.any(np.all(np.abs(near - p) <= allow, axis=1)):
            return True
    return False


def _candidates(atlas, opt: CriticalOptions) -> list[dict]:
    """The bifurcations of ``atlas`` to follow, each with its parent
    branch's secant (branch points)."""
    places = atlas.bifurcation_places()
    names = {b["id"]: b["name"] for b in atlas.branches()}
    points_of: dict[int, list] = {}
    out = []
    for b in atlas.bifurcations():
        if b["kind"] not in opt.kinds or b["period"] != 1:
            continue
        if opt.patterns is not None and b["pattern"] not in opt.patterns:
            continue
        tangent = None
        bid, _ = places.get(b["id"], (None, None))
        if b["kind"] == "branch_point" and bid is not None:
            # the parent branch's secant across its points nearest to the branch point
            keys = list(b["state"])
            pts = points_of.setdefault(bid, atlas.points(bid))
            X = np.array([[float(pt["state"].get(k, np.nan)) for k in keys] for pt in pts])
            if len(X) >= 2 and np.all(np.isfinite(X)):
                x = np.array([float(b["state"][k]) for k in keys])
                k = int(np.argmin(np.linalg.norm(X - x, axis=1)))
                i0, i1 = max(k - 1, 0), min(k + 1, len(X) - 1)
                d = X[i1] - X[i0]
                if np.linalg.norm(d) > 0:
                    tangent = dict(zip(keys, (float(v) for v in d)))
        out.append({"id": b["id"], "pattern": b["pattern"], "kind": b["kind"], "state": b["state"],
                    "energy": float(b["energy"]), "tangent": tangent, "branch": names.get(bid)})
    return out


def _energy_range(study_atlases, explore_energy_max: float) -> tuple[float, float]:
    lo = math.inf
    for atlas in study_atlases:
        e = atlas.energy_min()
        if e is not None:
            lo = min(lo, e)
    if not math.isfinite(lo):
        lo = 0.0
    return (lo, float(explore_energy_max))


def _meaningful_records(curves: list[dict], tol: float) -> list[dict]:
    """The records of every curve, without the meetings of two conditions
    on a curve along which they hold together (a curve of one kind lying
    on a curve of another kind from end to end: e.g. hopping in place where
    the flight lasts half a swing period, a branch point and a period
    doubling at every parameter value); their sign changes there are noise.
    Such curves get ``degenerate_with`` (the other kind)."""
    out = []
    for i, c in enumerate(curves):
        others = [o for j, o in enumerate(curves) if j != i and o["kind"] != c["kind"]
                  and o["pattern"] == c["pattern"]]
        twin = next((o for o in others if len(c["q"]) and all(
            _on_curve([{**o, "kind": c["kind"]}], c["pattern"], c["kind"], q, e, tol)
            for q, e in zip(c["q"], c["energy"]))), None)
        if twin is not None:
            c["degenerate_with"] = twin["kind"]
        for r in c["records"]:
            if twin is not None and r["kind"] not in ("limit", TURNING[c["kind"]]):
                continue
            out.append(r)
    return out


@dataclass
class CriticalResult:
    records: list[dict] = field(default_factory=list)
    curves: list[dict] = field(default_factory=list)
    failed: list[dict] = field(default_factory=list)


def study_critical(root: Path, plan, entries, options: CriticalOptions, submit: Callable,
                   progress: Callable[[str], None] | None = None, width: int = 1) -> CriticalResult:
    """Follow the bifurcations of the complete atlases ``entries`` of the
    study ``plan`` (in ``root``). ``submit(fn, *args) -> future`` runs a task
    (a Dask client's ``submit``; each future has ``.result()``); ``width``:
    how many candidates of one (pattern, kind) a wave may hold (the workers
    there are). The result does not depend on it: a wave's curves are taken
    in the candidates' order, and one whose start lies on a curve taken
    before it is dropped, as the one-at-a-time order would not have
    followed it."""
    from gaitatlas.atlas import Atlas
    from gaitatlas.continuation.codim2 import merge_records

    axis = Axis.of(plan.param, plan.values)
    atlases = []
    try:
        for e in entries:
            atlases.append((e, Atlas.open(Path(root) / e.path)))
        erange = options.energy_range or _energy_range([a for _, a in atlases], plan.options.energy_max)
        res = CriticalResult()
        started = False
        for e, atlas in atlases:
            p = float(e.params[plan.param])
            if not axis.can_start(p) or (options.from_atlases == "first" and started):
                continue
            q = axis.q(p)
            cands = [c for c in _candidates(atlas, options)
                     if not _on_curve(res.curves, c["pattern"], c["kind"], q, c["energy"], options.on_curve_tol)]
            # two points of one atlas on one curve (the two folds of a cusp's pair, mirror images): the
            # tasks go in waves, one per (pattern, kind) at a time, each candidate checked against the
            # curves known when its wave starts
            while cands:
                wave, rest, seen = [], [], {}
                for c in cands:
                    key = (c["pattern"], c["kind"])
                    if seen.get(key, 0) >= max(1, width):
                        rest.append(c)
                    elif not _on_curve(res.curves, c["pattern"], c["kind"], q, c["energy"], options.on_curve_tol):
                        wave.append(c)
                        seen[key] = seen.get(key, 0) + 1
                cands = rest
                futs = [(c, submit(follow_bifurcation, plan.model, dict(e.params), c["pattern"], c["kind"],
                                   c["state"], c["tangent"], asdict(axis), list(erange), options.as_dict()))
                        for c in wave]
                for c, f in futs:
                    out = f.result()
                    if _on_curve(res.curves, c["pattern"], c["kind"], q, c["energy"], options.on_curve_tol):
                        continue    # on a curve of this wave taken before it: not followed one at a time
                    where = {"atlas": e.id, plan.param: p, "bifurcation": c["id"], "energy": c["energy"]}
                    if out["error"] is not None:
                        res.failed.append({**where, "kind": c["kind"], "pattern": c["pattern"],
                                           "error": out["error"]})
                        msg = f"{plan.param}={p:g}: {c['kind']} at E={c['energy']:.6f} not followed ({out['error'][:80]})"
                    else:
                        res.curves.append({"kind": c["kind"], "pattern": c["pattern"], "branch": c["branch"],
                                           "start": where,
                                           "q": out["q"], "params": out["params"], "energy": out["energy"],
                                           "stop": out["stop"], "records": out["records"]})
                        msg = (f"{plan.param}={p:g}: {c['kind']} at E={c['energy']:.6f} followed, "
                               f"{len(out['q'])} points, {plan.param} {min(out['params']):.4g}..{max(out['params']):.4g}")
                    if progress is not None:
                        progress(msg)
            started = True
        res.records = merge_records(_meaningful_records(res.curves, options.on_curve_tol))
        for c in res.curves:
            c.pop("records")
        return res
    finally:
        for _, a in atlases:
            a.close()


__all__ = ["Axis", "CONTINUED_KINDS", "CURVES_NAME", "CriticalOptions", "CriticalResult", "RECIPROCAL_MAX",
           "follow_bifurcation", "study_critical"]
