"""Fuzzed strides: random states and parameters through the compiled engine,
each checked for its invariants, a subset against the ``solve_ivp`` oracle.

    python benchmarks/fuzz.py [--strides 2000] [--oracle 200] [--seed 0] [--models biped hopper ...]
                              [--max-minutes M] [--checkpoint FILE [--allow-code-change]]

Per model (every registered model with a gait layer) each stride is one
application of a Poincaré map of one of the model's patterns, from a random
section state at random parameters:

- parameters: each one, with probability 1/2, at its default (or at the
  named gait's value the state was taken from), otherwise drawn within its
  declared range (uniformly inside a finite range, log-uniformly within a
  factor 2 of the default towards an infinite bound);
- state: a base state of the section (a member of the model's in-place
  starting family at a random energy, or one of its named gaits), every
  coordinate perturbed by ``s * U(-1, 1)`` with ``s`` log-uniform in
  [1e-5, 0.3] (a
  scale of 1 left most quadruped states without a start).

Invariants of every stride that ran, whether it ends at its section or
fails on the way (checked on the engine's own trajectory up to where it
ended, resampled about every T/400, no sample at T: :func:`sample_dt`):

- energy: |E(t) - E(0)| <= 1e-7 (M g l0) at every sample; passive models
  with a section conserve energy (docs/models.md M5);
- guard at its event: every fired event's guard is 0 (|g| <= 1e-8) at the
  state just before (or, for an event switched on by its group, just after)
  the handler;
- no missed crossing: between two consecutive samples with the same
  discrete state and no event, no active guard goes from below -1e-9 to
  above +1e-9 in its firing direction.

The oracle subset integrates the same stride with
:func:`gaitatlas.hybrid.reference.reference_integrate` at
rtol = atol = 1e-12 (the engine too): the same status, model failure code
and section code (the same failure reason), the same events (each event's
k-th occurrence paired with the oracle's, its time within 1e-8, and no two
events more than 2e-9 apart in one list in the other order in the other:
the two integrators list near-ties in different orders, :func:`compare_events`)
and section end states within 1e-8.

Prints the counts per model and outcome, every mismatch (state and
parameters, to turn into a regression test), and ends with the line
``strides=<int> crashes=<int> mismatches=<int>`` (mismatches: oracle
disagreements plus invariant violations; crashes: Python exceptions out of
the engine, or a stride reported as reaching its section with a non-finite
state).

A long run can be accumulated over several invocations (sessions):
``--checkpoint FILE`` writes, at least once a minute and at the end, each
model's run so far to the JSON file FILE (atomically: a temporary file
renamed over it): the arguments (seed, strides, oracle), the index of the
next stride, the random generator's state at it, every count, outcome,
violation and mismatch so far, and the segments run (each with its code
fingerprint, the strides it covered and its wall time). Run again with the
same FILE and arguments, each model goes on from its last checkpoint, at
the same random generator state: the accumulated run draws exactly the
strides of an uninterrupted one, and the strides since the last checkpoint
of a killed run are redone, not counted twice. A model whose run is
complete in FILE is reported from it. The code fingerprint is a SHA-256 of
the sources that decide a stride (``src/gaitatlas/hybrid``,
``src/gaitatlas/models``, ``src/gaitatlas/gaits`` and this script); a resume
on other code is refused (exit 2) unless ``--allow-code-change``, and then
the segments list which strides ran on which code.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import sys
import time
import traceback
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.reference import reference_integrate
from gaitatlas.hybrid.status import MAX_EVENTS, STOPPED
from gaitatlas.models import get_model, model_names

ENERGY_TOL = 1e-7
GUARD_TOL = 1e-8
CROSS_TOL = 1e-9
ORACLE_RTOL = 1e-12
STATE_TOL = 1e-8
TIME_TOL = 1e-8
SAMPLES = 400


@dataclass
class Base:
    """A base state of the section: pattern, state, parameters it belongs to."""

    pattern: str
    state: dict
    params: dict


@dataclass
class Report:
    model: str
    strides: int = 0
    oracle: int = 0
    crashes: int = 0
    outcomes: Counter = field(default_factory=Counter)
    violations: list = field(default_factory=list)   # (kind, text, case)
    worst: dict = field(default_factory=lambda: {"energy": 0.0, "guard": 0.0, "oracle_dz": 0.0,
                                                 "oracle_dt": 0.0})
    mismatches: list = field(default_factory=list)   # (text, case)
    # the stride (case) of the largest oracle deviations, "oracle_dt" and "oracle_dz"
    worst_case: dict = field(default_factory=dict)


def bases(model) -> list[Base]:
    """The base states of ``model``'s sections: in-place family members and named gaits."""
    out = []
    for fam in model.starting_families():
        for v in np.linspace(-2.5, -0.05, 8) if fam.start < 0 else np.linspace(0.05, 2.5, 8):
            out.append(Base(fam.pattern, {fam.key: float(v)}, {}))
    for name, g in model.named_gaits().items():
        out.append(Base(g.pattern, dict(g.state), dict(g.params)))
    return out


def random_params(spec, near: dict, rng) -> dict:
    out = {}
    for q in spec.parameters:
        v0 = float(near.get(q.name, q.default))
        if rng.random() < 0.5:
            out[q.name] = v0
            continue
        lo, hi = q.low, q.high
        if math.isfinite(lo) and math.isfinite(hi):
            v = lo + (hi - lo) * rng.uniform(0.02, 0.98)
        else:
            v = v0 * math.exp(rng.uniform(-math.log(2), math.log(2))) if v0 != 0 else rng.uniform(-1, 1)
            v = min(max(v, lo + 1e-6 * max(1.0, abs(lo)) if math.isfinite(lo) else v),
                    hi - 1e-6 * max(1.0, abs(hi)) if math.isfinite(hi) else v)
        out[q.name] = float(v)
    return out


class Fuzzer:
    """The strides of one model; ``maps`` are cached per pattern and tolerance."""

    def __init__(self, model_name: str, seed: int = 0):
        self.model = get_model(model_name)
        self.spec = self.model.spec
        self.mod = self.model.module
        self.bases = bases(self.model)
        if not self.bases:
            raise ValueError(f"model {model_name} has no starting family and no named gait to fuzz from")
        self.rng = np.random.default_rng(seed)
        self.maps: dict = {}
        self.report = Report(model_name)

    def pmap(self, pattern: str, rtol: float) -> PoincareMap:
        key = (pattern, rtol)
        if key not in self.maps:
            self.maps[key] = PoincareMap(self.spec.name, pattern, rtol=rtol, atol=rtol)
        return self.maps[key]

    def case(self):
        """A random (pattern, section state, parameters)."""
        b = self.bases[self.rng.integers(len(self.bases))]
        m = self.pmap(b.pattern, 1e-10)
        z = m.vector({k: v for k, v in b.state.items() if k in m.keys})
        s = 10 ** self.rng.uniform(-5, math.log10(0.3))
        z = z + s * self.rng.uniform(-1, 1, z.size)
        return b.pattern, z, random_params(self.spec, b.params, self.rng)

    # -- one stride ---------------------------------------------------------
    def stride(self, pattern, z, params, oracle: bool):
        rep = self.report
        rep.strides += 1
        case = {"model": self.spec.name, "pattern": pattern, "z": [float(v) for v in z], "params": params}
        self._case = case
        try:
            m = self.pmap(pattern, ORACLE_RTOL if oracle else 1e-10).with_params(params)
            if m.layer.check is not None:  # what the pattern allows (with_params does not ask)
                m.layer.check(m.pattern, m.spec.params_dict(m.p))
        except ParameterError as exc:  # a parameter set the pattern does not allow
            rep.outcomes[f"parameters refused: {_short(exc)}"] += 1
            return
        try:
            m.full_state(z)
        except ParameterError as exc:
            rep.outcomes[f"bad start: {_short(exc)}"] += 1
            return
        try:
            r = m(z)
            if r.outcome.ok and not np.all(np.isfinite(r.z)):
                rep.crashes += 1
                rep.violations.append(("non-finite end", "ok outcome with a non-finite state", case))
                return
            # the invariants of every stride that ran, up to where it ended
            # (a fall hides a missed touch-down as well as a section does)
            tr = m.trajectory(z, dt_out=sample_dt(m, r)) if r.time > 0 else None
        except Exception as exc:  # noqa: BLE001 - a crash is what we count
            rep.crashes += 1
            rep.violations.append(("crash", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}", case))
            return
        rep.outcomes["ok" if r.outcome.ok else r.outcome.reason] += 1
        if tr is not None:
            for kind, text in self.invariants(m, tr):
                rep.violations.append((kind, text, case))
        if oracle:
            rep.oracle += 1
            text = self.against_oracle(m, z, r)
            if text:
                rep.mismatches.append((text, case))

    # -- invariants -------------------------------------------------------------
    def invariants(self, m, tr):
        """The invariant violations of the engine's trajectory ``tr`` of a
        stride: [(kind, text)]. The sample loops run compiled
        (:func:`_check_trajectory`, the model's own compiled energy, events
        and directions), so a stride costs about what its map does."""
        mod = self.mod
        ne = mod.N_EVENTS
        ev_t = np.array([ev.t for ev in tr.events], dtype=np.float64)
        ev_k = np.array([ev.index for ev in tr.events], dtype=np.int64)
        T = np.ascontiguousarray(tr.t, dtype=np.float64)
        Y = np.ascontiguousarray(tr.y, dtype=np.float64)
        Z = np.ascontiguousarray(tr.z, dtype=np.float64)
        guard_at = np.empty(ev_t.size)
        missed = np.empty((MAX_MISSED, 2), np.int64)
        de, e0, n_missed = _checker(mod)(T, Y, Z, np.ascontiguousarray(m.p, dtype=np.float64), ne, ev_t, ev_k,
                                         CROSS_TOL, guard_at, missed)
        out = []
        self.report.worst["energy"] = max(self.report.worst["energy"], de)
        if de > ENERGY_TOL * max(1.0, abs(e0)):
            out.append(("energy", f"energy drifts by {de:.2e}"))
        # every guard at its event (the samples at the event time hold the
        # states before and after each handler of the group)
        for ev, g in zip(tr.events, guard_at):
            if g < 0.0:
                out.append(("guard", f"no sample at event {ev.name} t={ev.t!r}"))
                continue
            self.report.worst["guard"] = max(self.report.worst["guard"], float(g))
            if g > GUARD_TOL:
                out.append(("guard", f"event {ev.name} at t={ev.t:.12g}: |guard| = {g:.2e}"))
        # no sign change of an active guard left between events
        for i, k in missed[:min(n_missed, MAX_MISSED)]:
            out.append(("missed", f"guard {self.spec.event_names[k]} changes sign between "
                                  f"t={tr.t[i]:.12g} and {tr.t[i + 1]:.12g} without its event"))
        return out

    # -- the oracle -----------------------------------------------------------------
    def against_oracle(self, m, z, r) -> str:
        """'' if the oracle agrees with the engine on stride ``r`` from ``z``,
        else what differs. A stride on which the oracle disagrees with
        itself at a ten times looser tolerance is ill-conditioned (e.g. a
        swing leg driven by negative damping, ``zeta_swing`` < 0, amplifies
        rounding-level differences a thousandfold before it lands): it is
        counted as such, not as a mismatch."""
        try:
            run = self._oracle_run(m, z, m.rtol, m.atol)
        except Exception as exc:  # noqa: BLE001
            return f"the oracle raised {type(exc).__name__}: {exc}"
        text = self._compare(m, z, r, run)
        if text:
            try:
                loose = self._oracle_run(m, z, 10 * m.rtol, 10 * m.atol)
            except Exception:  # noqa: BLE001 - no second opinion: the mismatch stands
                return text
            if self._oracle_moves(run, loose):
                self.report.outcomes["ill-conditioned (the oracle disagrees with itself at 10x rtol)"] += 1
                return ""
        return text

    def _oracle_run(self, m, z, rtol, atol):
        y, d = m.full_state(z)
        stop_event, stop_count = m.kernel.section_stop(m.cfg)
        return reference_integrate(m.spec, y, d, m.p, t_max=m.t_max, rtol=rtol, atol=atol,
                                   stop_event=stop_event, stop_count=stop_count, max_events=m.max_events)

    def _log_events(self, log):
        names = self.spec.event_names
        return [(tt, names[k]) for tt, k in log]

    def _oracle_moves(self, run, other) -> bool:
        """Whether two oracle runs of one stride differ in outcome, events or
        event times (beyond TIME_TOL)."""
        if run[:2] != other[:2]:
            return True
        text, _ = compare_events(self._log_events(run[5]), self._log_events(other[5]),
                                 stopped=other[0] == STOPPED)
        return bool(text)

    def _compare(self, m, z, r, run) -> str:
        """What differs between the engine's stride ``r`` and the oracle's ``run`` ('' if nothing)."""
        status, code, t, y1, d1, log = run
        scode = 0
        z_ref = None
        if status == STOPPED:
            z_ref = np.zeros(m.dim)
            scode, _ = m.kernel.section_end(y1, d1, m.p, m.cfg, z_ref)
            scode = int(scode)
        o = r.outcome
        same_code = o.model_code == code or status != 5
        if (o.status, o.section_code) != (status, scode) or not same_code:
            return (f"outcome differs: engine ({o.status}, model code {o.model_code}, section {o.section_code}: "
                    f"{o.reason}) vs oracle ({status}, model code {code}, section {scode})")
        tr = m.trajectory(z, dt_out=0)
        if status == MAX_EVENTS:
            # the engine records the first max_events events of the group that
            # reaches the limit (it applies them all); the oracle logs the group
            log = log[:m.max_events]
        text, dt = compare_events([(e.t, e.name) for e in tr.events], self._log_events(log),
                                  stopped=status == STOPPED)
        if dt > self.report.worst["oracle_dt"]:
            self.report.worst["oracle_dt"] = dt
            self.report.worst_case["oracle_dt"] = getattr(self, "_case", None)
        if text:
            return text
        if o.ok:
            dz = float(np.max(np.abs(r.z - z_ref)))
            if dz > self.report.worst["oracle_dz"]:
                self.report.worst["oracle_dz"] = dz
                self.report.worst_case["oracle_dz"] = getattr(self, "_case", None)
            if dz > STATE_TOL * max(1.0, float(np.max(np.abs(z_ref)))):
                return f"end states differ by {dz:.2e}"
        return ""

    def run(self, n: int, n_oracle: int, deadline: float | None = None, start: int = 0,
            checkpoint=None, every: float = 60.0) -> Report:
        """``n`` strides (``n_oracle`` of them against the oracle, spread over
        the run); at ``deadline`` (a ``time.perf_counter()`` value) the run
        ends early with the strides done (``report.strides`` says how many).

        ``start``: the index of the first stride (a resumed run, its report
        and random generator restored by :meth:`restore`); ``checkpoint``:
        called as ``checkpoint(i)`` with the index of the next stride, between
        two strides, at least every ``every`` seconds and when the run ends
        (``self.next`` holds that index too)."""
        self.next = start
        last = time.perf_counter()
        for i in range(start, n):
            if deadline is not None and i % 64 == 0 and time.perf_counter() > deadline:
                break
            if checkpoint is not None and i > start and time.perf_counter() - last > every:
                checkpoint(i)
                last = time.perf_counter()
            pattern, z, params = self.case()
            # spread over the run; a stride that does not start does not use up its turn
            due = self.report.oracle < n_oracle and self.report.oracle * n <= i * n_oracle
            self.stride(pattern, z, params, oracle=due)
            self.next = i + 1
        if checkpoint is not None:
            checkpoint(self.next)
        return self.report

    # -- checkpoints ------------------------------------------------------------------
    def state(self) -> dict:
        """The run so far as JSON-able data: the index of the next stride, the
        random generator's state there and the report."""
        rep = asdict(self.report)
        rep["outcomes"] = dict(self.report.outcomes)
        return {"next": int(self.next), "rng": _jsonable(self.rng.bit_generator.state), "report": rep}

    def restore(self, state: dict) -> int:
        """Go on from ``state`` (:meth:`state`'s): the report and the random
        generator as they were; returns the index of the next stride."""
        self.rng.bit_generator.state = state["rng"]
        rep = dict(state["report"])
        rep["outcomes"] = Counter(rep["outcomes"])
        rep["violations"] = [tuple(v) for v in rep["violations"]]
        rep["mismatches"] = [tuple(v) for v in rep["mismatches"]]
        self.report = Report(**rep)
        self.next = int(state["next"])
        return self.next


def _jsonable(x):
    """``x`` with numpy integers as Python ints (a bit generator's state)."""
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    return x


#: the sources whose content decides a stride (the code fingerprint of a checkpoint)
FINGERPRINTED = ("src/gaitatlas/hybrid", "src/gaitatlas/models", "src/gaitatlas/gaits", "benchmarks/fuzz.py")


def code_fingerprint(root: Path | None = None) -> str:
    """SHA-256 (first 16 hex digits) of the FINGERPRINTED sources' paths and bytes."""
    root = root or Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for rel in FINGERPRINTED:
        p = root / rel
        files = sorted(p.rglob("*.py")) if p.is_dir() else [p]
        for f in files:
            h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


class CheckpointError(Exception):
    """A checkpoint file that does not fit the run asked for."""


class Checkpoint:
    """One JSON file holding each model's run so far (see the module's docstring)."""

    VERSION = 1

    def __init__(self, path, allow_code_change: bool = False):
        self.path = Path(path)
        self.allow_code_change = allow_code_change
        self.fingerprint = code_fingerprint()
        if self.path.exists():
            try:
                self.data = json.loads(self.path.read_text())
            except (OSError, ValueError) as exc:
                raise CheckpointError(f"cannot read checkpoint {self.path}: {exc}") from None
            if not isinstance(self.data, dict) or self.data.get("version") != self.VERSION:
                raise CheckpointError(f"{self.path} is not a fuzz.py checkpoint of version {self.VERSION}")
        else:
            self.data = {"version": self.VERSION, "models": {}}

    def entry(self, model: str, seed: int, n: int, n_oracle: int) -> dict | None:
        """The stored run of ``model`` if there is one (refused if its
        arguments or, unless allowed, its code differ); None for a new one."""
        e = self.data["models"].get(model)
        if e is None:
            return None
        args = {"seed": seed, "strides": n, "oracle": n_oracle}
        if e["args"] != args:
            raise CheckpointError(f"checkpoint {self.path} holds {model} with {e['args']}, not {args}")
        last = e["segments"][-1]["code"] if e["segments"] else None
        if last != self.fingerprint and not self.allow_code_change and e["state"]["next"] < n:
            raise CheckpointError(f"checkpoint {self.path}: {model} ran on code {last}, this is "
                                  f"{self.fingerprint} (--allow-code-change to go on, listed per segment)")
        return e

    def begin(self, model: str, seed: int, n: int, n_oracle: int, start: int) -> dict:
        e = self.data["models"].setdefault(model, {"args": {"seed": seed, "strides": n, "oracle": n_oracle},
                                                   "segments": [], "state": None})
        e["segments"].append({"code": self.fingerprint, "from": start, "to": start, "wall_s": 0.0,
                              "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
        return e

    def save(self, model: str, fuzzer: "Fuzzer", wall: float) -> None:
        e = self.data["models"][model]
        e["state"] = fuzzer.state()
        e["segments"][-1]["to"] = int(fuzzer.next)
        e["segments"][-1]["wall_s"] = round(wall, 1)
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps(self.data, allow_nan=True))
        os.replace(tmp, self.path)


def sample_dt(m, r) -> float:
    """The resampling interval of stride ``r`` of map ``m``: about T/400, with
    no sample at T itself. (At T/400 the last sample fell on the stride's
    end, an event's time, where the recorded dense sample is the
    interpolant's state at the event's polished time: for a guard moving at
    10–65 rad per time unit — a swing leg driven by negative damping — that
    is 1e-8 … 6e-8 off the surface, the interpolant's own root lying 5e-10 …
    1e-9 later, while the state the engine fired the event at is within
    3e-15 of it. "The first sample at its time" was then that dense sample,
    not the event's state: session 9–11's "swing-over guards off their
    surface", tests/test_fuzz.py::test_an_overswing_*.)"""
    return max(r.time / (SAMPLES + 0.5), m.t_max / 2e5)


#: per model module: :func:`_check_trajectory` bound to its energy, events and directions
_CHECKERS: dict = {}


def _checker(mod):
    """:func:`_check_trajectory` with ``mod``'s compiled energy, events and
    directions bound at compile time: the same compiled check, without
    typing three dispatcher arguments at every call (a seventh of a
    stride's time in numba's argument typing)."""
    fn = _CHECKERS.get(mod.__name__)
    if fn is None:
        energy, events, directions = mod.energy, mod.events, mod.directions

        @njit(cache=False)
        def fn(T, Y, Z, p, ne, ev_t, ev_k, cross_tol, guard_at, missed):
            return _check_trajectory(energy, events, directions, T, Y, Z, p, ne, ev_t, ev_k, cross_tol,
                                     guard_at, missed)

        _CHECKERS[mod.__name__] = fn
    return fn


#: the missed crossings of one stride listed in full (the rest counted)
MAX_MISSED = 16


@njit(cache=False)
def _check_trajectory(energy, events, directions, T, Y, Z, p, ne, ev_t, ev_k, cross_tol, guard_at, missed):
    """The invariants of a recorded trajectory (samples T, Y, Z; events at
    ev_t with indices ev_k, in time order): the largest energy change from the
    first sample and that energy; in ``guard_at`` each event's |guard| at the
    first sample at its time (the state before the group's handlers; −1 if
    no sample there); in ``missed`` the (sample i, event k) of every sign
    change of an active guard, in its firing direction from below
    −cross_tol to above +cross_tol, between two consecutive samples with the
    same discrete state and no event in (T[i], T[i+1]]; returns
    (energy change, first energy, number of missed crossings)."""
    n = T.shape[0]
    G = np.empty((n, ne))
    g = np.empty(ne)
    e0 = energy(Y[0], Z[0], p)
    de = 0.0
    for i in range(n):
        d = abs(energy(Y[i], Z[i], p) - e0)
        if d > de:
            de = d
        events(T[i], Y[i], Z[i], p, g)
        for k in range(ne):
            G[i, k] = g[k]
    # (a scan, not a bisection: a dense sample may lie an ulp after the event
    # that follows it, where the stepped root falls just short of the
    # interpolated one)
    a = 0
    for j in range(ev_t.shape[0]):
        guard_at[j] = -1.0
        for q in range(n):
            i = (a + q) % n
            if T[i] == ev_t[j]:
                guard_at[j] = abs(G[i, ev_k[j]])
                a = i
                break
    dirs = np.zeros(ne, np.int64)
    n_missed = 0
    for i in range(n - 1):
        ta, tb = T[i], T[i + 1]
        if not tb > ta:
            continue
        same = True
        for c in range(Z.shape[1]):
            if Z[i, c] != Z[i + 1, c]:
                same = False
                break
        if not same:
            continue
        e = np.searchsorted(ev_t, ta, side="right")        # first event after ta
        if e < ev_t.shape[0] and ev_t[e] <= tb:
            continue
        directions(Z[i], p, dirs)
        for k in range(ne):
            if dirs[k] != 0 and dirs[k] * G[i, k] < -cross_tol and dirs[k] * G[i + 1, k] > cross_tol:
                if n_missed < missed.shape[0]:
                    missed[n_missed, 0] = i
                    missed[n_missed, 1] = k
                n_missed += 1
    return de, e0, n_missed


#: events closer in time than this may be listed in either order: the two
#: integrators order near-ties differently (the engine by time, the oracle by
#: index within its simultaneity tolerance 1e-9, at the first one's time)
CLUSTER_DT = 2e-9


def compare_events(engine, oracle, stopped: bool):
    """('', largest time difference) if the two lists of (time, name) hold the
    same events, else (what differs, that difference so far).

    The k-th occurrence of each event name in the engine's list (in time
    order) is paired with the k-th in the oracle's; every event must have
    its partner, each pair's times must agree to TIME_TOL, and two events
    more than CLUSTER_DT apart in one list must not come in the other order
    in the other list (near-ties may: the oracle fires events within 1e-9 of
    the first of a group at the first's time, the engine each at its own
    root). Where the stride ended at its section (``stopped``) the oracle
    may log events within CLUSTER_DT of the engine's last one that the
    engine's last group ended before (they lie outside the stride). The
    comparison does not cluster each list on its own: a chain of near-ties
    (the engine's four touch-downs 1.4e-10, 2.9e-10 and 1.6e-9 apart, the
    oracle's three at one time and the fourth 2.1e-9 later) then made
    groups on one side that the other split."""
    e = sorted(engine, key=lambda ev: ev[0])
    o = sorted(oracle, key=lambda ev: ev[0])
    where: dict = {}
    for j, (_, name) in enumerate(o):
        where.setdefault(name, []).append(j)
    seen: Counter = Counter()
    pairs = []
    for i, (t, name) in enumerate(e):
        k = seen[name]
        seen[name] += 1
        if k >= len(where.get(name, ())):
            return (f"event sequences differ: the engine fires {name} at t={t:.12g} (its occurrence "
                    f"{k + 1}), the oracle does not: engine {_names(e)} vs oracle {_names(o)}", 0.0)
        pairs.append((i, where[name][k]))
    used = {j for _, j in pairs}
    t_last = e[-1][0] if e else 0.0
    for j, (t, name) in enumerate(o):
        if j not in used and not (stopped and e and abs(t - t_last) <= CLUSTER_DT):
            return (f"event sequences differ: the oracle fires {name} at t={t:.12g}, the engine does "
                    f"not: engine {_names(e)} vs oracle {_names(o)}", 0.0)
    if not pairs:
        return "", 0.0
    te = np.array([e[i][0] for i, _ in pairs])
    to = np.array([o[j][0] for _, j in pairs])
    dts = np.abs(te - to)
    dt = float(dts.max())
    if dt > TIME_TOL:
        q = int(np.argmax(dts))
        return f"event times differ by {dt:.2e} ({e[pairs[q][0]][1]} at t={te[q]:.12g})", dt
    de = te[None, :] - te[:, None]
    do = to[None, :] - to[:, None]
    bad = ((de > CLUSTER_DT) & (do < 0.0)) | ((do > CLUSTER_DT) & (de < 0.0))
    if bad.any():
        a, b = (int(v) for v in np.argwhere(bad)[0])
        return (f"event sequences differ: {e[pairs[a][0]][1]} and {e[pairs[b][0]][1]} in another order "
                f"(engine {te[a]:.12g}, {te[b]:.12g}; oracle {to[a]:.12g}, {to[b]:.12g})"), dt
    return "", dt


def _names(events):
    return [name for _, name in events]


def clusters(events):
    """[(time of the first, sorted names)] of runs of events each within
    CLUSTER_DT of the one before (for reading a stride's events)."""
    out = []
    for t, name in sorted(events, key=lambda e: e[0]):
        if out and t - out[-1][2] <= CLUSTER_DT:
            out[-1][1].append(name)
            out[-1][2] = t
        else:
            out.append([t, [name], t])
    return [(t0, tuple(sorted(names))) for t0, names, _ in out]


def _short(exc) -> str:
    return " ".join(str(exc).split())[:90]


def fuzz_models(names=None) -> list[str]:
    """The models fuzzed by default: every registered one with a gait layer."""
    out = []
    for n in names or model_names():
        m = get_model(n)
        if m.gait_layer() is not None and bases(m):
            out.append(n)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--strides", type=int, default=2000, help="strides per model")
    ap.add_argument("--oracle", type=int, default=200, help="of them against the oracle, per model")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--models", nargs="*", default=None)
    ap.add_argument("--max-minutes", type=float, default=None,
                    help="wall-clock budget per model: a model's run ends early (its strides counted) after it")
    ap.add_argument("--checkpoint", default=None, metavar="FILE",
                    help="write each model's run so far to FILE; with FILE there, go on from it")
    ap.add_argument("--allow-code-change", action="store_true",
                    help="go on from a checkpoint written by other code (listed per segment)")
    a = ap.parse_args(argv)
    try:
        ck = None if a.checkpoint is None else Checkpoint(a.checkpoint, a.allow_code_change)
    except CheckpointError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    total = crashes = mismatches = 0
    for i, name in enumerate(fuzz_models(a.models)):
        seed = a.seed + 1000 * i
        f = Fuzzer(name, seed=seed)
        start, save = 0, None
        if ck is not None:
            try:
                e = ck.entry(name, seed, a.strides, a.oracle)
            except CheckpointError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            if e is not None and e["state"] is not None:
                start = f.restore(e["state"])
                print(f"== {name}: going on from {a.checkpoint} at stride {start} of {a.strides}")
        t0 = time.perf_counter()
        if ck is not None and start < a.strides:
            ck.begin(name, seed, a.strides, a.oracle, start)
            save = lambda _i, name=name, f=f, t0=t0: ck.save(name, f, time.perf_counter() - t0)  # noqa: E731
        deadline = None if a.max_minutes is None else t0 + 60.0 * a.max_minutes
        rep = f.run(a.strides, a.oracle, deadline, start=start, checkpoint=save) if start < a.strides else f.report
        wall = time.perf_counter() - t0
        total += rep.strides
        crashes += rep.crashes
        bad = len(rep.mismatches) + len([v for v in rep.violations if v[0] != "crash"])
        mismatches += bad
        print(f"== {name}: {rep.strides} strides ({rep.oracle} against the oracle) in {wall:.1f} s, "
              f"{rep.crashes} crashes, {len(rep.violations)} invariant violations, "
              f"{len(rep.mismatches)} oracle mismatches")
        if ck is not None:
            for seg in ck.data["models"][name]["segments"]:
                print(f"   segment: strides {seg['from']}..{seg['to']} on code {seg['code']} "
                      f"({seg['wall_s']:.0f} s from {seg['started']})")
        print("   largest: " + ", ".join(f"{k} {v:.1e}" for k, v in rep.worst.items()))
        for reason, k in rep.outcomes.most_common():
            print(f"   {k:7d}  {reason}")
        for kind, text, case in rep.violations[:20]:
            print(f"   VIOLATION {kind}: {text.splitlines()[0]}\n      case {case}")
        for text, case in rep.mismatches[:20]:
            print(f"   MISMATCH {text}\n      case {case}")
        sys.stdout.flush()
    print(f"strides={total} crashes={crashes} mismatches={mismatches}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
