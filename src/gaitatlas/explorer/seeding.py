"""Seeding: a model's in-place family (:class:`~gaitatlas.models.base.StartingFamily`)
becomes the first branch of its pattern, its multiplier crossings become
bifurcations, each branch point two tasks (both directions of the new
branch) and each period doubling one task of period 2."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from gaitatlas.atlas import BifurcationRecord, BranchRecord
from gaitatlas.gaits.scan import scan_in_place

from .follow import queue_period_doubling
from .inplace import EXACT_NOTE, CheckedCrossing, check_crossing
from .options import ACCURATE_FD_STEP
from .refine import period_doubling_direction

#: a period doubling of the in-place family queues its period-2 branch when
#: σ_min(J + I) of the accurate map is this small (the crossings are located
#: on the family's coordinate to ~1e-12: σ_min is 1e-9 … 1e-12 there)
PERIOD_DOUBLING_SV = 1e-6


def key_limit(family, energy_max: float, end: float) -> float | None:
    """The family coordinate where the family reaches ``energy_max``, between
    its start and its ``end``; None if it stays below (or declares no energy)."""
    if family.at_energy is not None:
        return family.at_energy(energy_max)
    if family.energy is None:
        return None

    def excess(v):
        return family.energy(v) - energy_max

    if not excess(end) > 0:
        return None
    if excess(family.start) >= 0:
        return family.start
    return brentq(excess, family.start, end, xtol=1e-14, rtol=4 * np.finfo(float).eps)


def moving_start(family, params):
    """The section state of ``family`` at its start when it is not the
    one-coordinate state there (``StartingFamily.state``), else None;
    raises :class:`~gaitatlas.models.base.FamilyNotFound`."""
    if family.state is None:
        return None
    return family.state(family.start, params)


def seed_moving_family(ex, family, start_state) -> None:
    """A family that is not one-coordinate at these parameters (e.g. an
    in-place motion that pitches) may fold in its key, so it is not scanned:
    its start becomes a task (no bifurcation, note ``in place``) that the
    branch follower continues by arclength, locating its branch points and
    folds like any other branch."""
    pattern = family.pattern
    pmap = ex.context(pattern).pmap
    z0 = pmap.vector(start_state)
    h = 1e-3 * (1 if family.direction > 0 else -1)
    z1 = pmap.vector(family.state(family.start + h, ex.params))
    tangent = (z1 - z0) / np.linalg.norm(z1 - z0)
    with ex.atlas.transaction():
        ex.atlas.add_task(pattern, None, z0, tangent, note="in place")
    ex.report(f"queued the in-place family of {pattern} (not one-coordinate here)")


def scan_family(model_name: str, params, family, opt):
    """The in-place scan (:func:`~gaitatlas.gaits.scan.scan_in_place`) of a
    one-coordinate starting ``family`` with the options ``opt``."""
    return _scan(*_scan_args(model_name, params, family, opt))


def _scan_args(model_name: str, params, family, opt) -> tuple:
    """The plain arguments of :func:`_scan` for ``family`` (picklable: a
    worker process runs it too)."""
    return (model_name, dict(params), family.pattern, family.start, family.key, family.direction,
            opt.scan_points, opt.fd_step)


def _scan(model_name, params, pattern, start, key, direction, points, fd_step):
    # a function of plain arguments: it runs in worker processes too
    return scan_in_place(model_name, pattern, params, points=points, yd_start=start, key=key,
                         direction=direction, fd_step=fd_step)


def scans_in_parallel(ex, families, pool) -> dict:
    """The scans of the one-coordinate ``families`` (pattern -> ScanResult),
    computed by the worker processes of ``pool`` (None: {}), all at once, each
    bitwise what this process computes (the quadrupeds' in-place scans refine
    a hundred or more multiplier crossings with tightly integrated maps, which
    took a third of a leg-pairs exploration's wall time in this process alone);
    {} for fewer than two. A scan that raises is left out: :func:`seed_in_place`
    runs it again here and raises where a sequential run does."""
    todo = [f for f in families if moving_start(f, ex.params) is None]
    if pool is None or len(todo) < 2:
        return {}
    futs = {f.pattern: pool.submit(_scan, *_scan_args(ex.model_name, ex.params, f, ex.opt)) for f in todo}
    out = {}
    for pattern, fut in futs.items():
        try:
            out[pattern] = fut.result()
        except Exception:  # noqa: BLE001 - raised again by the sequential scan
            pass
    return out


def checked_crossings(ex, pattern: str, key: str, scan, crossings, span: float) -> list:
    """[(crossing, :class:`~.inplace.CheckedCrossing`)]: the +1 and the −1
    crossings checked with the exact monodromy (docs/models.md M35, M43); a
    crossing relocated onto the place of another one of its multiplier (the
    same exact crossing, to 1e-9) is left out. ``span``: the family's extent in
    its key (the grid spacing is span / scan points where the scan keeps no grid)."""
    amap = ex.accurate_map(pattern)
    spacing = (float(np.mean(np.abs(np.diff(scan.grid)))) if scan.grid is not None and len(scan.grid) > 1
               else abs(span) / ex.opt.scan_points)
    out: list = []
    for c in crossings:
        cc = check_crossing(amap, key, c.yd0, spacing, lambda v: amap.energy(amap.vector({key: v})),
                            multiplier=c.multiplier)
        if any(o.kind == "branch_point" and oc.multiplier == c.multiplier and abs(o.key_value - cc.key_value) <= 1e-9
               for oc, o in out):
            continue
        out.append((c, cc))
    return out


def seed_in_place(ex, family, scan=None) -> None:
    """Store the in-place branch of ``family`` up to the energy limit with its
    crossings, and queue the branches of its branch points (a family that is
    not one-coordinate at these parameters: :func:`seed_moving_family`).
    ``ex``: the :class:`~gaitatlas.explorer.Explorer`; ``scan``: the family's
    :func:`scan_family` if computed already."""
    pattern, key, opt = family.pattern, family.key, ex.opt
    moving = moving_start(family, ex.params)
    if moving is not None:
        seed_moving_family(ex, family, moving)
        return
    ctx = ex.context(pattern)
    pmap = ctx.pmap
    if scan is None:
        scan = scan_family(ex.model_name, ex.params, family, opt)
    # the in-place branch, up to the energy limit
    end = scan.end_yd0
    side = np.sign(end - family.start)  # the direction of the family from its start
    lo = end * (1 - 1e-4)
    limit = key_limit(family, opt.energy_max, end)
    if limit is not None:
        lo = max(lo, limit) if side < 0 else min(lo, limit)
    grid = np.linspace(family.start, lo, opt.in_place_points)
    crossings = [c for c in scan.crossings if (c.yd0 - lo) * side <= 0]
    checked = checked_crossings(ex, pattern, key, scan, crossings, end - family.start)
    grid = np.unique(np.concatenate([grid, [cc.key_value for _, cc in checked]]))
    if side < 0:
        grid = grid[::-1]
    recs = []
    for v in grid:
        r = ex.record(ctx, pmap.vector({key: v}))
        if r is not None:
            recs.append(r)
    stop = f"energy limit {opt.energy_max:g}" if limit is not None and lo == limit else scan.end_reason
    if family.report_end and stop != scan.end_reason:
        stop += f"; the family ends at {key} = {end:.7g} ({scan.end_reason})"
    with ex.atlas.transaction():
        bid = ex.atlas.add_branch(
            BranchRecord(pattern, f"{recs[0].gait_class if recs else 'in place'} ({pattern})", pmap.keys, stop),
            recs)
        ctx.branch_points[bid] = np.array([list(r.state.values()) for r in recs])
        for c, cc in checked:
            z = pmap.vector({key: cc.key_value})
            kind = ("branch_point" if c.multiplier == 1 else "period_doubling") if cc.kind == "branch_point" \
                else cc.kind
            v = (cc.eigenvector if cc.eigenvector is not None
                 else np.array([c.eigenvector.get(k, 0.0) for k in pmap.keys]))
            e = pmap.energy(z)
            J = cc.J if cc.J is not None else ex.accurate_map(pattern).jacobian(z, ACCURATE_FD_STEP)[0]
            sv = np.linalg.svd(J - np.eye(J.shape[0]) if kind != "period_doubling"
                               else J + np.eye(J.shape[0]), compute_uv=False)
            mu = np.linalg.eigvals(J)
            bif = ex.atlas.add_bifurcation(BifurcationRecord(
                kind, pattern, pmap.as_dict(z), e, 0.0, [pmap.as_dict(v)],
                [[float(x.real), float(x.imag)] for x in mu], bid, None,
                float(sv[-2] if kind != "period_doubling" else sv[-1]), detail=cc.detail))
            ex.atlas.connect(bif, bid, "on")
            if kind == "branch_point":
                for sign in (1.0, -1.0):
                    tangent = sign * v / np.linalg.norm(v)
                    seed = z + opt.seed_amplitude * tangent
                    ex.atlas.add_task(pattern, bif, seed, tangent, note=("forward" if sign > 0 else "backward")
                                      + (EXACT_NOTE if "relocated" in cc.detail else ""))
            elif kind == "period_doubling" and sv[-1] <= PERIOD_DOUBLING_SV:
                # the gaits of period 2 that leave the in-place family here
                queue_period_doubling(ex, pattern, bif, z, period_doubling_direction(J)[0], 1)
    ex.report(f"scanned {pattern}: {len(crossings)} crossings")
