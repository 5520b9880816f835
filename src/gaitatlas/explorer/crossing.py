"""Going on where a branch's footfall sequence changes (docs/models.md X1).

A branch followed by continuation of the event-driven map ends where the
map stops being smooth: a swing foot's graze becomes a touch-down (a
touch-down/lift-off pair of zero length appears), two events trade places
at a kink, or an event crosses the section event itself — the other leg
lifts off or lands at the section leg's touch-down, so that the gait no
longer fits the section's premise (a double-stance section whose other leg
is now in the air). The gait itself goes on; only its footfall sequence
changed.

:func:`cross_footfall_change` leaps over such a place: from the last points
of the ended branch it extrapolates along the branch's secant by a few
lengths, re-reads the predicted gait in every *compatible* pattern of the
model (the same half- or full-stride map, ending at the same leg's
touch-down: the section event is the same, only the footfall arrangement
at it differs) and corrects it there by Newton at the extrapolated energy.
A corrected gait that is close to the prediction and has another footfall
sequence than the last point is where the branch goes on: the explorer
stores a bifurcation of kind ``footfall_change`` at the last point and
queues a branch from the new gait (in the same pattern or the other one).

Re-reading a gait in another pattern needs the state at that pattern's
section event with the other legs as that pattern expects them: the state
just after the terminal event, just after the first event past it, or just
before the last event before it (at a crossing those events are within a
continuation step of the section event); the pattern's own ``section_end``
packs it, or refuses it with a section code. Nothing here knows a model.

A pattern may also name patterns of *another* section (``Pattern.rereads``):
where its branch ends because its own section event vanishes (a flight apex
as the flight vanishes) the gait goes on in one of those, re-read from the
state at that section's leg's touch-down inside the map (just after the
leg's own event, and after every event at that instant).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gaitatlas.gaits.periodic import find_periodic
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.simulate import simulate

#: leap lengths (units of the section coordinates) tried in turn, past the last point
LEAPS = (2e-3, 5e-3, 1e-2, 2e-2, 4e-2)
#: the secant is taken back to a point at least this far from the last one
SECANT_LENGTH = 2e-3
#: a corrected gait may be this far from the last point (re-read), in leap
#: lengths: the branch may turn where its footfalls change (a kink in the
#: section coordinates), so the prediction's direction is only a guess
ACCEPT_LEAPS = 2.0
#: the note of a task that starts a branch past a footfall change
CROSSING_NOTE = "past a footfall change"
#: events that are bookkeeping, not footfalls
_IGNORED = ("arm_", "graze_")


@dataclass
class Crossing:
    """A gait past a footfall change: ``pattern`` (where it is a gait),
    ``seed`` (converged: periodicity residual ``residual``), ``tangent``
    (the direction away from the change, in that pattern's coordinates),
    ``signature_before`` / ``signature_after`` (the footfall sequences on
    both sides), ``events`` (the events that appeared, vanished or traded
    places), ``leap`` (how far past the last point it was predicted)."""

    pattern: str
    seed: np.ndarray
    tangent: np.ndarray
    residual: float
    signature_before: tuple[str, ...]
    signature_after: tuple[str, ...]
    events: list[str] = field(default_factory=list)
    leap: float = 0.0

    def detail(self) -> dict:
        return {"events": self.events, "to_pattern": self.pattern,
                "before": list(self.signature_before), "after": list(self.signature_after),
                "leap": self.leap}


def compatible_patterns(layer, pattern: str) -> list[str]:
    """``pattern`` first, then the patterns of ``layer`` whose map ends at
    the same event (same half- or full-stride map, same section leg), then
    the patterns of another section it names (``Pattern.rereads``)."""
    p = layer.patterns[pattern]
    out = [pattern]
    for name, q in layer.patterns.items():
        if name != pattern and q.half_stride == p.half_stride \
                and q.section_touchdown_leg == p.section_touchdown_leg:
            out.append(name)
    return out + [name for name in p.rereads if name in layer.patterns and name not in out]


def _touchdown_states(pmap: PoincareMap, z, leg: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """Full states (y, z_discrete) at ``leg``'s touch-downs in the map from
    ``z``: just after its own event, and after every event at that instant."""
    tr = pmap.trajectory(z, dt_out=1e3)
    if not tr.outcome.ok:
        return []
    out = []
    for e in tr.events:
        if e.name == f"touchdown_{leg}":
            out.append((np.array(e.y, float), np.array(e.z, float)))
            idx = np.flatnonzero(tr.t == e.t)
            if idx.size:
                out.append((tr.y[idx[-1]].copy(), tr.z[idx[-1]].copy()))
    return out


def _section_states(pmap: PoincareMap, z) -> list[tuple[np.ndarray, np.ndarray]]:
    """Full states (y, z_discrete) near the terminal event of the map from
    ``z``: just after it, just after the first footfall event past it, just
    before the last footfall event before it."""
    tr = pmap.trajectory(z, dt_out=1e3)
    if not tr.outcome.ok or not len(tr.t):
        return []
    y_end, d_end = tr.y[-1].copy(), tr.z[-1].copy()
    out = [(y_end, d_end)]
    T = tr.t_end
    try:
        after = simulate(pmap.spec, y_end, d_end, pmap.p, t_max=max(T, 1e-3), dt_out=0.0,
                         rtol=pmap.rtol, atol=pmap.atol)
        first = next((e for e in after.events if not e.name.startswith(_IGNORED)), None)
        if first is not None:
            out.append((first.y.copy(), first.z.copy()))
    except ParameterError:
        pass
    footfalls = [e for e in tr.events[:-1] if not e.name.startswith(_IGNORED)]
    if footfalls:
        last = footfalls[-1]
        # the samples hold the state just before and just after each event
        idx = np.flatnonzero(tr.t == last.t)
        if idx.size >= 2:
            out.append((tr.y[idx[0]].copy(), tr.z[idx[0]].copy()))
    return out


def reread(source: PoincareMap, target: PoincareMap, z, states=None) -> list[np.ndarray]:
    """The gait of ``source`` at ``z`` as section states of ``target``
    (every reading its ``section_end`` accepts; ``z`` itself if they are
    the same pattern). ``states``: ``_section_states(source, z)`` if
    already at hand."""
    if target.pattern.name == source.pattern.name:
        return [np.asarray(z, float)]
    out = []
    for y, d in (_section_states(source, z) if states is None else states):
        zr = np.zeros(target.dim)
        code, _ = target.kernel.section_end(y, d, target.p, target.cfg, zr)
        if code == 0 and np.all(np.isfinite(zr)):
            out.append(zr)
    return out


def _events_changed(before: tuple[str, ...], after: tuple[str, ...]) -> list[str]:
    """What changed between two footfall sequences: the events whose count
    differs (a pair that appeared or vanished); else the event that moved
    and the event it crossed (the terminal event, the section's, where it
    moved across the start or end of the map); else the first pair that
    differs."""
    def flat(sig):
        return [n for g in sig for n in g.split("+")]

    a, b = flat(before), flat(after)
    changed = sorted({n for n in set(a) | set(b) if a.count(n) != b.count(n)})
    if changed:
        return changed
    for i, e in enumerate(a):
        j = b.index(e)
        if a[:i] + a[i + 1:] == b[:j] + b[j + 1:]:
            if i == j:
                continue
            if len(a) > 2 and {i, j} == {0, len(a) - 2} and abs(i - j) > 1:
                return [e, a[-1]]   # round the map's ends: across the section event
            return [e, a[i + 1] if j > i else a[i - 1]]
    for x, y in zip(a, b):
        if x != y:
            return [x, y]
    return []


def cross_footfall_change(ex, pattern: str, points: np.ndarray, log: list | None = None) -> Crossing | None:
    """The gait past the footfall change that ended the branch ``points``
    of ``pattern`` (see the module), or None if no leap finds one.
    ``ex``: the explorer (or a worker) with ``context`` and ``model``;
    ``log`` (a list) collects one line per attempt, saying why it was
    rejected."""
    def note(text):
        if log is not None:
            log.append(text)

    pts = np.asarray(points, float)
    if len(pts) < 2:
        return None
    ctx = ex.context(pattern)
    pmap, fam = ctx.pmap, ctx.family
    z_n = pts[-1]
    back = next((pts[k] for k in range(len(pts) - 2, -1, -1)
                 if np.linalg.norm(pts[k] - z_n) >= SECANT_LENGTH), pts[0])
    length = float(np.linalg.norm(z_n - back))
    if not length > 0:
        return None
    try:
        sig_n = fam.signature(z_n)
        e_n, e_back = pmap.energy(z_n), pmap.energy(back)
    except Exception:  # noqa: BLE001 - the last point cannot be evaluated: no leap
        return None
    de = (e_n - e_back) / length
    layer = ex.model.gait_layer()
    states: dict[int, list] = {}   # the full states near the section event, per point, once
    own = layer.patterns[pattern]
    for name in compatible_patterns(layer, pattern):
        qctx = ex.context(name)
        qmap, qfam = qctx.pmap, qctx.family
        try:
            if name in own.rereads:
                leg = qmap.pattern.section_touchdown_leg
                c_n = reread(pmap, qmap, z_n, _touchdown_states(pmap, z_n, leg))
                c_back = reread(pmap, qmap, back, _touchdown_states(pmap, back, leg))
            else:
                if name != pattern and not states:
                    states = {0: _section_states(pmap, z_n), 1: _section_states(pmap, back)}
                c_n = reread(pmap, qmap, z_n, states.get(0))
                c_back = reread(pmap, qmap, back, states.get(1))
        except (MapFailure, ParameterError) as exc:
            note(f"{name}: cannot re-read the gait ({exc})")
            continue
        if not c_n:
            note(f"{name}: its section_end refuses every state near the section event")
        for cn in c_n:
            # the reading of the earlier point that belongs to this one
            cb = min(c_back, key=lambda c: np.linalg.norm(c - cn), default=None)
            if cb is None:
                continue
            slope = (cn - cb) / length
            if not np.all(np.isfinite(slope)) or np.linalg.norm(slope) == 0:
                continue
            for leap in LEAPS:
                guess = cn + leap * slope
                try:
                    sol = find_periodic(qmap, guess, energy=e_n + leap * de, tol=1e-10, max_iter=12,
                                        fd_step=qfam.fd_step)
                except (MapFailure, ParameterError) as exc:
                    note(f"{name} leap {leap:g}: {exc}")
                    continue
                if not sol.converged:
                    note(f"{name} leap {leap:g}: Newton: {sol.reason}")
                    continue
                away = np.linalg.norm(sol.z - cn)
                if away > ACCEPT_LEAPS * leap * np.linalg.norm(slope) + 1e-6:
                    note(f"{name} leap {leap:g}: converged {away:.2e} from the last point")
                    continue
                try:
                    sig = qfam.signature(sol.z)
                except Exception as exc:  # noqa: BLE001
                    note(f"{name} leap {leap:g}: {exc}")
                    continue
                if sig == sig_n or not _events_changed(sig_n, sig):
                    note(f"{name} leap {leap:g}: the same footfalls")
                    continue  # not past a change
                step = sol.z - cn
                tangent = step / np.linalg.norm(step) if np.linalg.norm(step) > 0 else slope / np.linalg.norm(slope)
                return Crossing(name, np.array(sol.z, float), tangent, float(sol.residual), sig_n, sig,
                                _events_changed(sig_n, sig), leap)
    return None
