"""The atlas on disk: one SQLite file of branches, points and bifurcations.

Readable with plain ``sqlite3`` or pandas; no pickles. The schema
(``SCHEMA_VERSION`` 3; a version-1 or -2 file is read as it is and upgraded
when opened for writing — version 2 added ``bifurcations.detail``, version 3
the ``period`` of branches, points, bifurcations and tasks):

``meta(key, value)``
    ``model``, ``model_version``, ``params`` (JSON), ``options`` (JSON),
    ``schema_version``, ``status`` (``running`` or ``complete``).
``branches(id, pattern, name, keys, status, stop_reason, n_points, parent_task, period)``
    one row per branch; ``keys`` is the JSON list of section-state keys;
    ``period`` the number of applications n of the pattern's section map
    after which its gaits repeat (1, 2, 4, …: strides for a full-stride
    pattern, half strides for a half-stride one; docs/models.md M12): the
    branch's points are fixed points of the n-fold map, and a branch of
    period 2n starts at a period doubling of one of period n.
``points(branch_id, idx, state, energy, speed, stride_time, stride_length,
residual, multipliers, stable, footfalls, gait_class, swing_oscillations,
humps, signature, period)``
    ordered solution points; ``state`` is a JSON object of section
    coordinates (docs/models.md B7), ``multipliers`` a JSON list of [re, im],
    ``footfalls`` a JSON list of {leg, touchdown, liftoff}. A point of
    period n: ``state`` is the first of its n section states, the
    multipliers are those of the n-fold map, ``stride_time`` and
    ``stride_length`` are summed over the whole period, ``speed`` is their
    ratio and the footfalls are every stance in it (times from its start).
``bifurcations(id, kind, pattern, state, energy, speed, eigenvectors,
multipliers, branch_id, point_idx, singular_value, detail, period)``
    ``kind`` is ``branch_point``, ``period_doubling``, ``fold`` or
    ``footfall_change`` (two events of the stride trade places along the
    branch; ``detail`` (JSON) names them: ``{"events": [a, b]}`` with a
    firing before b on the branch before the point, b before a after it;
    where the explorer went on past a change the map could not pass
    smoothly, docs/models.md M10, ``detail`` also has ``to_pattern``,
    ``before`` and ``after`` (the footfall sequences) and ``leap``, and
    ``events`` names the events that appeared or vanished, or the one that
    moved and the one it crossed), or
    ``nonsmooth`` for a sign change of the branch-point test where J − I
    keeps rank m − 1 (the map's derivative jumps, e.g. where the order of two
    nearly simultaneous touch-downs flips). ``singular_value`` is the
    second-smallest singular value of J − I (0 at a branch point, where the
    extra Floquet multiplier is +1; for a period doubling the smallest of
    J + I), and ``multipliers`` the eigenvalues of J, both from maps
    integrated at rtol = atol = 1e-12; on a branch of period n (``period``) of
    the n-fold map.
``connections(bifurcation_id, branch_id, role)``
    which branches meet at a bifurcation (``on``: the point lies on the
    branch; ``start``: the branch was started there).
``tasks(id, pattern, bifurcation_id, seed, tangent, status, branch_id, note, period)``
    the explorer's queue; ``status`` ``pending``, ``done``, ``duplicate`` or
    ``failed``; ``period`` that of the branch to follow. A branch, its points, its bifurcations and the tasks it
    spawns are written in one transaction with its task marked done, so an
    interrupted exploration resumes at the first pending task and a crash
    never leaves half a branch.

The database runs in WAL mode while an exploration writes it (readers see
whole committed branches, :meth:`Atlas.snapshot`); the writer holds an
exclusive ``flock`` on the file, and when it closes the atlas it leaves a
plain file again (journal mode DELETE, no ``-wal``/``-shm`` beside it).
"""

from __future__ import annotations

import json
import re
import os
import sqlite3
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from ._files import SqliteFile, close_lock, connect, create_by_link, exclusive_lock, release, schema_version

SCHEMA_VERSION = 3
#: the orders in which :meth:`Atlas.pending_tasks` runs the queue
TASK_ORDERS = ("queue", "novelty")
#: what ``ExploreOptions.max_branches`` counts (``Atlas.n_branches(budget)``): every stored
#: branch, or only the followed ones (a mirror image, stored from its partner's branch, is free)
BRANCH_BUDGETS = ("stored", "followed")
#: every ``bifurcations.kind`` an atlas holds (:meth:`Atlas.add_bifurcation` refuses
#: any other; the figures and the report page style each of them)
BIFURCATION_KINDS = ("branch_point", "period_doubling", "fold", "footfall_change", "nonsmooth",
                     "landing_graze", "swing_graze", "nonsmooth_end")
#: the options an exploration can change when it is resumed (docs/models.md M29): its budgets
RESUMABLE_OPTIONS = ("max_branches", "max_points")
#: the options that bound an exploration, as ``summary()["limits"]`` lists them: the limits
#: every branch meets (energy, speed, swing oscillations per swing phase, period) and the
#: budgets (tests/test_atlas.py checks every limit of ExploreOptions is here)
LIMIT_OPTIONS = ("energy_max", "speed_max", "max_swing_oscillations", "max_period",
                 *RESUMABLE_OPTIONS, "max_points_per_branch")
#: the mark of a branch stored as a mirror image (docs/models.md M16) in its stop reason
IMAGE_NOTE = "(the image of task "
#: older schema versions this code reads (and upgrades when writing)
READABLE_VERSIONS = (1, 2, 3)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS branches(
    id INTEGER PRIMARY KEY, pattern TEXT NOT NULL, name TEXT NOT NULL, keys TEXT NOT NULL,
    status TEXT NOT NULL, stop_reason TEXT, n_points INTEGER NOT NULL, parent_task INTEGER,
    period INTEGER NOT NULL DEFAULT 1);
CREATE TABLE IF NOT EXISTS points(
    branch_id INTEGER NOT NULL REFERENCES branches(id), idx INTEGER NOT NULL,
    state TEXT NOT NULL, energy REAL, speed REAL, stride_time REAL, stride_length REAL,
    residual REAL, multipliers TEXT, stable INTEGER, footfalls TEXT, gait_class TEXT,
    swing_oscillations INTEGER, humps TEXT, signature TEXT, period INTEGER NOT NULL DEFAULT 1,
    PRIMARY KEY(branch_id, idx));
CREATE TABLE IF NOT EXISTS bifurcations(
    id INTEGER PRIMARY KEY, kind TEXT NOT NULL, pattern TEXT NOT NULL, state TEXT NOT NULL,
    energy REAL, speed REAL, eigenvectors TEXT, multipliers TEXT,
    branch_id INTEGER, point_idx REAL, singular_value REAL, detail TEXT,
    period INTEGER NOT NULL DEFAULT 1);
CREATE TABLE IF NOT EXISTS connections(
    bifurcation_id INTEGER NOT NULL REFERENCES bifurcations(id),
    branch_id INTEGER NOT NULL REFERENCES branches(id), role TEXT NOT NULL,
    PRIMARY KEY(bifurcation_id, branch_id));
CREATE TABLE IF NOT EXISTS tasks(
    id INTEGER PRIMARY KEY, pattern TEXT NOT NULL, bifurcation_id INTEGER,
    seed TEXT NOT NULL, tangent TEXT NOT NULL, status TEXT NOT NULL,
    branch_id INTEGER, note TEXT, period INTEGER NOT NULL DEFAULT 1);
"""

#: the tables that gained a ``period`` column in schema version 3
_PERIOD_TABLES = ("branches", "points", "bifurcations", "tasks")


def _task_record(r) -> TaskRecord:
    """A row of the tasks table as a :class:`TaskRecord`."""
    return TaskRecord(r["id"], r["pattern"], r["bifurcation_id"], json.loads(r["seed"]),
                      json.loads(r["tangent"]), r["status"], r["branch_id"], r["note"], _period(r))


def _period(row) -> int:
    """The ``period`` of a row (1 in a file of schema version 1 or 2, read as it is)."""
    return int(row["period"]) if "period" in row.keys() else 1


#: (what the explorer appends to a stop reason where it went on past the branch's end,
#: the class counted for it), the first that matches
CONTINUED_CLASSES = (("goes on past a footfall change", "goes on past a footfall change"),
                     ("the gait goes on past the end", "goes on past a nonsmooth end"),
                     ("continued with event times as unknowns", "continued with event times as unknowns"))


#: what separates a timed branch's start from its end in its stop reason
#: ("past the swing graze of branch 7; ends: …", explorer/timed.py)
TIMED_ENDS = "; ends: "


def split_timed(reason: str) -> tuple[str, str]:
    """A timed branch's stop reason as (how it began, how it ends), split at
    its first "; ends: " (docs/models.md M33): "past the swing graze of branch
    9; ends: stalled: 10 steps …" → ("past the swing graze of branch 9",
    "stalled: 10 steps …"); ("", ``reason``) for any other stop reason."""
    r = reason or ""
    if TIMED_ENDS not in r:
        return "", r
    began, ends = r.split(TIMED_ENDS, 1)
    return began, ends


def _head_class(reason: str) -> str:
    # (a comma ends the head too: "rejoins branch 74 at v -3.9, E 10.1 (…)")
    head = re.split(r"[(:;,]", reason or "", maxsplit=1)[0]
    head = re.sub(r"\s+at (step|v)\b.*$", "", head)
    words = [w for w in head.split()
             if not re.fullmatch(r"[-+]?[\d.]+(e[-+]?\d+)?|[<>=≤≥]+", w)]
    return " ".join(words) or "unknown"


def stop_reason_class(reason: str) -> str:
    """The kind of a branch's stop reason without its numbers and details:
    "Newton corrector failed at step 1.9e-07 (no convergence …)" → "Newton
    corrector failed", "energy reached its upper limit 3" → "energy reached
    its upper limit", "rejoins branch 22 (…)" → "rejoins branch"; a branch
    the explorer went on past (its map stopped being smooth there) counts by
    how it went on (:data:`CONTINUED_CLASSES`): "goes on past a footfall
    change" (M24, M27), "goes on past a nonsmooth end" (M26), "continued with
    event times as unknowns" (a landing or swing graze, M14) — not by the
    corrector's words that head it. A timed branch counts by how it ends, the
    part after "; ends: " (M33; how it began: :func:`stop_reason_start`):
    "… ends: Newton corrector failed at step …" → "Newton corrector failed",
    "… ends: liftoff_l at negative time -0.00145" → "an event at negative
    time", "… ends: liftoff_l at t 0.1144: the leg was longer …" → the
    model's words after the event ("the leg was longer than its rest length
    before it")."""
    for marker, kind in CONTINUED_CLASSES:
        if marker in (reason or ""):
            return kind
    began, ends = split_timed(reason)
    if not began:
        return _head_class(reason)
    if re.match(r"\s*\S+ at negative time\b", ends):
        return "an event at negative time"
    m = re.match(r"\s*\S+ at t [-+]?[\d.]+(e[-+]?\d+)?:\s*(.*)$", ends)
    return _head_class(m.group(2) if m else ends)


def stop_reason_start(reason: str) -> str:
    """How a timed branch began, without numbers ("past the swing graze of
    branch 9 (the mirror image …); ends: …" → "past the swing graze of
    branch"), "" for a branch that is not timed (M33)."""
    began, _ = split_timed(reason)
    return _head_class(began) if began else ""


def stop_reason_counts(reasons) -> dict[str, int]:
    """How many branches stopped for each kind of reason (:func:`stop_reason_class`)."""
    counts: dict[str, int] = {}
    for r in reasons:
        k = stop_reason_class(r)
        counts[k] = counts.get(k, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def timed_start_counts(reasons) -> dict[str, int]:
    """How many timed branches began each way (:func:`stop_reason_start`; M33)."""
    counts: dict[str, int] = {}
    for r in reasons:
        k = stop_reason_start(r)
        if k:
            counts[k] = counts.get(k, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def _extra_multiplier(multipliers, kind):
    """|μ − 1| of the multiplier second closest to +1 at a branch point (the
    closest is the family's trivial one), |μ + 1| of the one closest to −1 at a
    period doubling; None for other kinds."""
    mu = np.array([complex(*m) for m in multipliers])
    if mu.size < 2 or kind not in ("branch_point", "nonsmooth", "period_doubling"):
        return None
    if kind == "period_doubling":
        return float(np.min(np.abs(mu + 1.0)))
    return float(np.sort(np.abs(mu - 1.0))[1])


def _remove_stale_creations(path: Path) -> None:
    """Remove the half-created files ``<name>.creating-<pid>[-journal]`` that
    a process killed inside :meth:`Atlas.create` left (its pid is gone)."""
    for p in path.parent.glob(f"{path.name}.creating-*"):
        pid = p.name[len(path.name) + len(".creating-"):].split("-")[0]
        if not pid.isdigit():
            continue
        if int(pid) != os.getpid():
            try:
                os.kill(int(pid), 0)
                continue  # that process still runs
            except ProcessLookupError:
                pass
            except PermissionError:
                continue
        try:
            p.unlink()
        except OSError:
            pass


class AtlasError(ValueError):
    """An atlas file that cannot be used as asked (wrong model, bad file)."""


@dataclass
class PointRecord:
    """One solution point of a branch (a row of ``points``)."""

    state: dict[str, float]
    energy: float
    speed: float
    stride_time: float
    stride_length: float
    residual: float
    multipliers: list[list[float]]
    stable: bool
    footfalls: list[dict[str, Any]]
    gait_class: str
    swing_oscillations: int
    humps: dict[str, int]
    signature: str
    period: int = 1


@dataclass
class BranchRecord:
    """A row of ``branches``: written by :meth:`Atlas.add_branch` with its points
    (``id`` and ``n_points`` are filled in from the file)."""

    pattern: str
    name: str
    keys: Sequence[str]
    stop_reason: str = ""
    status: str = "complete"
    parent_task: int | None = None
    id: int | None = None
    n_points: int = 0
    period: int = 1


@dataclass
class BifurcationRecord:
    """A row of ``bifurcations`` (``id`` is filled in from the file)."""

    kind: str
    pattern: str
    state: dict[str, float]
    energy: float
    speed: float
    eigenvectors: list = field(default_factory=list)
    multipliers: list = field(default_factory=list)
    branch_id: int | None = None
    point_idx: float | None = None
    singular_value: float | None = None
    id: int | None = None
    detail: dict = field(default_factory=dict)
    period: int = 1


@dataclass
class TaskRecord:
    """A row of ``tasks``, the explorer's queue: start a branch at ``seed``
    along ``tangent`` (section vectors), from bifurcation ``bifurcation_id``;
    the branch's gaits have ``period`` (fixed points of the n-fold map)."""

    id: int
    pattern: str
    bifurcation_id: int | None
    seed: list[float]
    tangent: list[float]
    status: str
    branch_id: int | None
    note: str
    period: int = 1


class Atlas(SqliteFile):
    """An atlas file. ``Atlas.open(path)`` for reading; the explorer uses
    ``Atlas.create``/``Atlas.open(path, writable=True)``."""

    JSON_META = ("params", "options")

    def __init__(self, path: str | os.PathLike, conn: sqlite3.Connection):
        self.path = Path(path)
        self.conn = conn
        self._lock_fd = None

    # -- opening ----------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike, writable: bool = False) -> "Atlas":
        """Open the atlas file ``path`` (read-only unless ``writable``).

        Refused with an :class:`AtlasError` (and the file left as it was): a
        missing file, a file that is not an atlas, a damaged one (truncated or
        corrupted: SQLite's ``quick_check``), one of another schema version
        (a newer gaitatlas wrote it), and for writing a read-only file or one
        another process is writing (an exclusive ``flock`` on the file, held
        until :meth:`close` or the writer's end, kill -9 included).
        """
        path = Path(path)
        if not path.exists():
            raise AtlasError(f"atlas file {path} does not exist")
        if path.is_dir():
            raise AtlasError(f"{path} is a directory, not an atlas file")
        if writable and not (os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)):
            raise AtlasError(f"{path} is read-only (or its folder is); an exploration cannot continue it")
        lock = cls._lock(path) if writable else None
        conn = None
        try:
            conn = connect(path, writable)
            ver = schema_version(conn)
            if ver is not None and str(ver[0]).isdigit() and int(ver[0]) in READABLE_VERSIONS:
                check = conn.execute("PRAGMA quick_check(1)").fetchone()[0]
                if check != "ok":
                    first = [ln for ln in check.splitlines() if ln.strip() and not ln.startswith("***")][:1]
                    raise AtlasError(f"{path} is damaged (truncated or corrupted: "
                                     f"{(first or [check])[0][:120]}); it was not changed")
        except sqlite3.DatabaseError as exc:
            cls._release(conn, lock)
            text = str(exc)
            if "malformed" in text or "disk image" in text:
                raise AtlasError(f"{path} is damaged (truncated or corrupted: {text}); it was not changed") from None
            raise AtlasError(f"{path} is not a gaitatlas atlas ({text})") from None
        except AtlasError:
            cls._release(conn, lock)
            raise
        if ver is None or not str(ver[0]).isdigit() or int(ver[0]) not in READABLE_VERSIONS:
            cls._release(conn, lock)
            if ver is not None and str(ver[0]).isdigit() and int(ver[0]) > SCHEMA_VERSION:
                raise AtlasError(f"{path} has atlas schema version {ver[0]}, newer than this gaitatlas "
                                 f"reads ({SCHEMA_VERSION}): update gaitatlas to read it")
            raise AtlasError(f"{path}: unsupported atlas schema version {None if ver is None else ver[0]}")
        if writable:
            conn.execute("PRAGMA journal_mode=WAL")
            if int(ver[0]) < SCHEMA_VERSION:
                with conn:
                    if int(ver[0]) < 2:   # version 1 → 2: the bifurcations' detail column
                        conn.execute("ALTER TABLE bifurcations ADD COLUMN detail TEXT")
                    for table in _PERIOD_TABLES:   # → 3: every row so far has period 1
                        conn.execute(f"ALTER TABLE {table} ADD COLUMN period INTEGER NOT NULL DEFAULT 1")
                    conn.execute("UPDATE meta SET value=? WHERE key='schema_version'",
                                 (str(SCHEMA_VERSION),))
        atlas = cls(path, conn)
        atlas._lock_fd = lock
        return atlas

    @staticmethod
    def _lock(path: Path):
        """The writer's exclusive ``flock`` on ``path`` (the fd), or an AtlasError."""
        return exclusive_lock(path, AtlasError(
            f"{path} is being written by another process (an exploration running on it); "
            "wait for it to end or stop it, then use --resume"))

    _release = staticmethod(release)

    @contextmanager
    def snapshot(self) -> Iterator["Atlas"]:
        """Read inside the block from one consistent snapshot of the file (one
        read transaction): an exploration writing at the same time commits
        whole branches, and none of them appears half-way through the reads."""
        if self.conn.in_transaction:
            yield self
            return
        self.conn.execute("BEGIN")
        try:
            yield self
        finally:
            if self.conn.in_transaction:
                self.conn.execute("COMMIT")

    @classmethod
    def create(cls, path: str | os.PathLike, model: str, model_version: str,
               params: dict, options: dict) -> "Atlas":
        path = Path(path)
        if path.exists():
            raise AtlasError(f"{path} exists; use --resume to continue it or remove it")
        path.parent.mkdir(parents=True, exist_ok=True)
        # written under a name of this process, then linked into place: the
        # path appears complete or not at all, and never replaces a file
        # another process created meanwhile
        tmp = path.with_name(f"{path.name}.creating-{os.getpid()}")
        _remove_stale_creations(path)

        def fill(conn):
            conn.executemany("INSERT INTO meta VALUES (?, ?)", [
                ("schema_version", str(SCHEMA_VERSION)), ("model", model),
                ("model_version", model_version), ("params", json.dumps(params)),
                ("options", json.dumps(options)), ("status", "running")])

        create_by_link(path, tmp, _SCHEMA, fill, AtlasError)
        return cls.open(path, writable=True)

    def close(self) -> None:
        fd = getattr(self, "_lock_fd", None)
        if fd is not None:
            # the writer leaves a plain file (no -wal, -shm): a reader then
            # opens it without creating anything next to it; with readers
            # still on it, the switch waits for none and is left for later
            try:
                self.conn.execute("PRAGMA busy_timeout = 0")
                self.conn.execute("PRAGMA journal_mode=DELETE")
            except sqlite3.Error:
                pass
        self.conn.close()
        if fd is not None:
            close_lock(fd)
            self._lock_fd = None

    # -- metadata ---------------------------------------------------------

    def set_status(self, status: str) -> None:
        with self.conn:
            self.conn.execute("UPDATE meta SET value=? WHERE key='status'", (status,))

    # -- writing (used by the explorer) -----------------------------------
    # The writing methods below do not commit: call them inside
    # ``with atlas.transaction():``, which commits them together (or none).

    @contextmanager
    def transaction(self) -> Iterator["Atlas"]:
        """Commit every write inside the block together, or none of them if it raises."""
        with self.conn:
            yield self

    def set_meta(self, key: str, value: str) -> None:
        """Set (or replace) the ``meta`` entry ``key``."""
        self.conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    def add_task(self, pattern: str, bifurcation_id: int | None, seed, tangent, note: str = "",
                 status: str = "pending", period: int = 1) -> int:
        cur = self.conn.execute(
            "INSERT INTO tasks(pattern, bifurcation_id, seed, tangent, status, note, period)"
            " VALUES (?,?,?,?,?,?,?)",
            (pattern, bifurcation_id, json.dumps(list(map(float, seed))),
             json.dumps(list(map(float, tangent))), status, note, int(period)))
        return int(cur.lastrowid)

    def finish_task(self, task_id: int, status: str, branch_id: int | None = None, note: str = "") -> None:
        self.conn.execute("UPDATE tasks SET status=?, branch_id=?, note=? WHERE id=?",
                          (status, branch_id, note, task_id))

    def add_branch(self, branch: BranchRecord, points: list[PointRecord]) -> int:
        """Store ``branch`` with its ``points``; its id."""
        cur = self.conn.execute(
            "INSERT INTO branches(pattern, name, keys, status, stop_reason, n_points, parent_task, period)"
            " VALUES (?,?,?,?,?,?,?,?)",
            (branch.pattern, branch.name, json.dumps(list(branch.keys)), branch.status, branch.stop_reason,
             len(points), branch.parent_task, int(branch.period)))
        bid = int(cur.lastrowid)
        self.conn.executemany(
            "INSERT INTO points(branch_id, idx, state, energy, speed, stride_time, stride_length,"
            " residual, multipliers, stable, footfalls, gait_class, swing_oscillations, humps,"
            " signature, period) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
            [(bid, i, json.dumps(p.state), p.energy, p.speed, p.stride_time, p.stride_length,
              p.residual, json.dumps(p.multipliers), int(p.stable), json.dumps(p.footfalls),
              p.gait_class, p.swing_oscillations, json.dumps(p.humps), p.signature, int(p.period))
             for i, p in enumerate(points)])
        return bid

    def append_stop_reason(self, branch_id: int, text: str) -> None:
        """Append ``text`` to the stop reason of branch ``branch_id``."""
        self.conn.execute("UPDATE branches SET stop_reason = stop_reason || ? WHERE id=?", (text, branch_id))

    def set_stop_reason(self, branch_id: int, text: str) -> None:
        """Replace the stop reason of branch ``branch_id`` by ``text`` (a
        later stage that tells why a branch ended, docs/models.md M27)."""
        self.conn.execute("UPDATE branches SET stop_reason = ? WHERE id=?", (text, branch_id))

    def set_name(self, branch_id: int, name: str) -> None:
        """Rename branch ``branch_id`` (a stage whose branch's first point is
        another family's gait, docs/models.md M37)."""
        self.conn.execute("UPDATE branches SET name = ? WHERE id=?", (name, branch_id))

    def add_bifurcation(self, bif: BifurcationRecord) -> int:
        """Store ``bif``; its id (AtlasError for a kind not in :data:`BIFURCATION_KINDS`)."""
        if bif.kind not in BIFURCATION_KINDS:
            raise AtlasError(f"bifurcation kind {bif.kind!r} is not one of: {', '.join(BIFURCATION_KINDS)}")
        cur = self.conn.execute(
            "INSERT INTO bifurcations(kind, pattern, state, energy, speed, eigenvectors, multipliers,"
            " branch_id, point_idx, singular_value, detail, period) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
            (bif.kind, bif.pattern, json.dumps(bif.state), bif.energy, bif.speed, json.dumps(bif.eigenvectors),
             json.dumps(bif.multipliers), bif.branch_id, bif.point_idx, bif.singular_value,
             json.dumps(bif.detail or {}), int(bif.period)))
        return int(cur.lastrowid)

    def connect(self, bifurcation_id: int, branch_id: int, role: str) -> None:
        self.conn.execute("INSERT OR IGNORE INTO connections VALUES (?,?,?)",
                          (bifurcation_id, branch_id, role))

    def checkpoint(self) -> None:
        """Write the WAL back into the main file (before moving or copying it)."""
        self.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")

    # -- the explorer's queries -------------------------------------------
    def energy_min(self) -> float | None:
        """The lowest energy (M g l0) of any stored point, or None without points."""
        row = self.conn.execute("SELECT MIN(energy) FROM points").fetchone()
        return None if row is None or row[0] is None else float(row[0])

    def n_points(self) -> int:
        return self.conn.execute("SELECT COUNT(*) FROM points").fetchone()[0]

    def n_branches(self, budget: str = "stored") -> int:
        """The number of stored branches; ``budget`` "followed": of those not
        stored as mirror images (their stop reason does not hold IMAGE_NOTE)."""
        if budget == "stored":
            return self.conn.execute("SELECT COUNT(*) FROM branches").fetchone()[0]
        if budget != "followed":
            raise ValueError(f"branch budget {budget!r} is not one of {', '.join(BRANCH_BUDGETS)}")
        return self.conn.execute("SELECT COUNT(*) FROM branches WHERE instr(stop_reason, ?) = 0",
                                 (IMAGE_NOTE,)).fetchone()[0]

    def pending_count(self) -> int:
        """The number of pending tasks."""
        return self.conn.execute("SELECT COUNT(*) FROM tasks WHERE status='pending'").fetchone()[0]

    def pending_tasks(self, max_period: int | None = None, order: str = "queue") -> list[TaskRecord]:
        """The pending tasks (of period ≤ ``max_period`` only, if given) in the
        order the explorer runs them: shortest period first (every branch of
        period 1 before those of period 2, …: the budgets cut the longer
        periods), oldest first within a period (``order`` "queue").

        ``order`` "novelty": within a period, the tasks whose parent class —
        the gait class of the parent branch's point at the task's bifurcation
        ("" for a task that no bifurcation started) — has had the fewest of
        its tasks run (status other than pending) go first, the oldest first
        among those: the branches leaving each gait class of the atlas are
        followed in turns, so that one class with many bifurcations (an
        in-place family's chain of splits) does not fill the budgets before
        the branches leaving the other classes start. The key depends on the
        stored atlas alone, so every run, with any number of workers, runs
        the tasks in one order."""
        if order not in TASK_ORDERS:
            raise ValueError(f"task order {order!r} is not one of {', '.join(TASK_ORDERS)}")
        tasks = self._pending_tasks(max_period)
        if order == "queue" or len(tasks) < 2:
            return tasks
        parent = self._task_parent_classes()
        runs: dict[str, int] = {}
        for r in self.conn.execute("SELECT id FROM tasks WHERE status != 'pending'"):
            key = parent.get(r[0], "")
            runs[key] = runs.get(key, 0) + 1
        return sorted(tasks, key=lambda t: (t.period, runs.get(parent.get(t.id, ""), 0), t.id))

    def _task_parent_classes(self) -> dict[int, str]:
        """Task id → the gait class of its parent branch's point nearest its
        bifurcation ("" where none is stored)."""
        rows = self.conn.execute(
            "SELECT t.id, p.gait_class FROM tasks t JOIN bifurcations b ON t.bifurcation_id = b.id"
            " LEFT JOIN points p ON p.branch_id = b.branch_id"
            " AND p.idx = CAST(ROUND(COALESCE(b.point_idx, 0)) AS INTEGER)")
        return {int(r[0]): (r[1] or "") for r in rows}

    def _pending_tasks(self, max_period: int | None = None) -> list[TaskRecord]:
        has_period = "period" in self._columns("tasks")
        order = "period, id" if has_period else "id"
        where = "status='pending'"
        args: tuple = ()
        if max_period is not None and has_period:
            where += " AND period <= ?"
            args = (int(max_period),)
        return [_task_record(r) for r in self.conn.execute(f"SELECT * FROM tasks WHERE {where} ORDER BY {order}", args)]

    def finished_tasks(self) -> list[TaskRecord]:
        """The tasks that are not pending (done, duplicate, failed), oldest first."""
        return [_task_record(r) for r in self.conn.execute("SELECT * FROM tasks WHERE status != 'pending' ORDER BY id")]

    def _columns(self, table: str) -> list[str]:
        return [r[1] for r in self.conn.execute(f"PRAGMA table_info({table})")]

    def seeded(self, pattern: str) -> bool:
        """True if a branch of ``pattern`` that no task started (an in-place
        family) is stored, or the task of an in-place family that is not
        one-coordinate (note ``in place``, no bifurcation) queued."""
        if self.conn.execute("SELECT 1 FROM branches WHERE pattern=? AND parent_task IS NULL",
                             (pattern,)).fetchone() is not None:
            return True
        # a family that is not one-coordinate is seeded as a task (explorer.seeding)
        return self.conn.execute("SELECT 1 FROM tasks WHERE pattern=? AND bifurcation_id IS NULL "
                                 "AND note='in place'", (pattern,)).fetchone() is not None

    def branch_records(self, patterns: Sequence[str] | None = None) -> list[BranchRecord]:
        """The stored branches (of ``patterns`` only, if given), by id."""
        if patterns is None:
            rows = self.conn.execute("SELECT * FROM branches ORDER BY id")
        else:
            patterns = tuple(patterns)
            rows = self.conn.execute("SELECT * FROM branches WHERE pattern IN (%s) ORDER BY id"
                                     % ",".join("?" * len(patterns)), patterns)
        return [BranchRecord(r["pattern"], r["name"], json.loads(r["keys"]), r["stop_reason"], r["status"],
                             r["parent_task"], r["id"], r["n_points"], _period(r)) for r in rows]

    def bifurcation_states(self, pattern: str, kinds: Sequence[str],
                           branch_id: int | None = None, period: int = 1) -> list[tuple[int, dict[str, float]]]:
        """(id, state) of every stored bifurcation of one of ``kinds`` in
        ``pattern`` on branches of ``period``, or, if ``branch_id`` is given,
        of those connected to that branch."""
        kinds = tuple(kinds)
        marks = ",".join("?" * len(kinds))
        if branch_id is None:
            rows = self.conn.execute(
                f"SELECT id, state FROM bifurcations WHERE pattern=? AND period=? AND kind IN ({marks})",
                (pattern, int(period), *kinds))
        else:
            rows = self.conn.execute(
                "SELECT b.id, b.state FROM bifurcations b JOIN connections c ON c.bifurcation_id = b.id "
                f"WHERE c.branch_id=? AND b.kind IN ({marks})", (branch_id, *kinds))
        return [(int(r[0]), json.loads(r[1])) for r in rows]

    def bifurcation_tasks(self, bifurcation_id: int) -> list[tuple[str, str]]:
        """(status, note) of every task started at bifurcation ``bifurcation_id``, oldest first."""
        return [(r[0], r[1] or "") for r in self.conn.execute(
            "SELECT status, note FROM tasks WHERE bifurcation_id=? ORDER BY id", (bifurcation_id,))]

    def bifurcation_row(self, bifurcation_id: int) -> dict[str, Any] | None:
        """kind, branch_id, point_idx and detail of bifurcation ``bifurcation_id`` (None: no such one)."""
        r = self.conn.execute("SELECT kind, branch_id, point_idx, detail FROM bifurcations WHERE id=?",
                              (bifurcation_id,)).fetchone()
        if r is None:
            return None
        return {"kind": r[0], "branch_id": r[1], "point_idx": r[2], "detail": json.loads(r[3] or "{}")}

    def set_bifurcation_kind(self, bifurcation_id: int, kind: str, detail: Mapping[str, Any]) -> None:
        """Set the kind and detail of bifurcation ``bifurcation_id`` (docs/models.md M35: a
        branch point no branch leaves, stored with why)."""
        if kind not in BIFURCATION_KINDS:
            raise AtlasError(f"unknown bifurcation kind {kind!r}")
        self.conn.execute("UPDATE bifurcations SET kind=?, detail=? WHERE id=?",
                          (kind, json.dumps(dict(detail)), bifurcation_id))

    def bifurcation_places(self) -> dict[int, tuple[int | None, float | None]]:
        """Where each bifurcation was found: id -> (branch id, fractional point index)."""
        return {r[0]: (r[1], r[2]) for r in self.conn.execute("SELECT id, branch_id, point_idx FROM bifurcations")}

    # -- reading ----------------------------------------------------------
    def branches(self) -> list[dict[str, Any]]:
        with self.snapshot():
            return self._branches()

    def _branches(self) -> list[dict[str, Any]]:
        out = []
        for b in self.conn.execute("SELECT * FROM branches ORDER BY id"):
            stats = self.conn.execute(
                "SELECT MIN(speed), MAX(speed), MIN(energy), MAX(energy) FROM points WHERE branch_id=?",
                (b["id"],)).fetchone()
            classes = [r[0] for r in self.conn.execute(
                "SELECT gait_class FROM points WHERE branch_id=? GROUP BY gait_class ORDER BY MIN(idx)",
                (b["id"],))]
            frm = [r[0] for r in self.conn.execute(
                "SELECT bifurcation_id FROM connections WHERE branch_id=? AND role='start' ORDER BY bifurcation_id",
                (b["id"],))]
            to = [r[0] for r in self.conn.execute(
                "SELECT bifurcation_id FROM connections WHERE branch_id=? AND role='on' ORDER BY bifurcation_id",
                (b["id"],))]
            folds = [{"energy": r[0], "speed": r[1], "state": json.loads(r[2])} for r in self.conn.execute(
                "SELECT b.energy, b.speed, b.state FROM bifurcations b JOIN connections c ON "
                "c.bifurcation_id = b.id WHERE c.branch_id=? AND c.role='on' AND b.kind='fold' "
                "ORDER BY b.id", (b["id"],))]
            # a fold located between two stored points lies beyond both in energy: the range the
            # branch spans includes it
            energies = [e for e in (stats[2], stats[3]) if e is not None] + [f["energy"] for f in folds]
            e_range = [min(energies), max(energies)] if energies else [None, None]
            out.append({
                "id": b["id"], "name": b["name"], "pattern": b["pattern"], "period": _period(b),
                "points": b["n_points"],
                "status": b["status"], "stop_reason": b["stop_reason"],
                "gait_classes": classes, "speed_range": [stats[0], stats[1]],
                "energy_range": e_range, "folds": folds, "from": frm, "to": to,
            })
        return out

    def bifurcations(self) -> list[dict[str, Any]]:
        with self.snapshot():
            return self._bifurcations()

    def _bifurcations(self) -> list[dict[str, Any]]:
        out = []
        for r in self.conn.execute("SELECT * FROM bifurcations ORDER BY id"):
            brs = [x[0] for x in self.conn.execute(
                "SELECT branch_id FROM connections WHERE bifurcation_id=? ORDER BY branch_id", (r["id"],))]
            out.append({
                "id": r["id"], "kind": r["kind"], "pattern": r["pattern"], "period": _period(r),
                "branches": brs,
                "state": json.loads(r["state"]), "energy": r["energy"], "speed": r["speed"],
                "eigenvectors": json.loads(r["eigenvectors"] or "[]"),
                "multipliers": json.loads(r["multipliers"] or "[]"),
                "singular_value": r["singular_value"],
                "extra_multiplier": _extra_multiplier(json.loads(r["multipliers"] or "[]"), r["kind"]),
                "detail": json.loads(r["detail"] or "{}") if "detail" in r.keys() else {},
            })
        return out

    def point_multipliers(self, branch_id: int, lo: int, hi: int) -> dict[int, list]:
        """The stored multipliers (as [re, im] pairs) of branch ``branch_id``'s
        points with index lo … hi, by index (M35's reading of the count
        beyond +1 either side of a special point)."""
        return {int(r[0]): json.loads(r[1]) for r in self.conn.execute(
            "SELECT idx, multipliers FROM points WHERE branch_id=? AND idx BETWEEN ? AND ?",
            (branch_id, lo, hi))}

    def points(self, branch_id: int) -> list[dict[str, Any]]:
        if self.conn.execute("SELECT 1 FROM branches WHERE id=?", (branch_id,)).fetchone() is None:
            raise AtlasError(f"no branch with id {branch_id} in {self.path}")
        out = []
        for r in self.conn.execute("SELECT * FROM points WHERE branch_id=? ORDER BY idx", (branch_id,)):
            out.append({
                "idx": r["idx"], "state": json.loads(r["state"]), "energy": r["energy"],
                "speed": r["speed"], "stride_time": r["stride_time"],
                "stride_length": r["stride_length"], "residual": r["residual"],
                "multipliers": json.loads(r["multipliers"]), "stable": bool(r["stable"]),
                "footfalls": json.loads(r["footfalls"]), "gait_class": r["gait_class"],
                "swing_oscillations": r["swing_oscillations"], "humps": json.loads(r["humps"]),
                "period": _period(r),
            })
        return out

    def summary(self) -> dict[str, Any]:
        with self.snapshot():
            return self._summary()

    def _branches_by_period(self) -> dict[str, int]:
        """How many branches have each period (keys: the period as text, for JSON)."""
        if "period" not in self._columns("branches"):   # a version-1 or -2 file read as it is
            return {"1": self.n_branches()} if self.n_branches() else {}
        return {str(k): n for k, n in self.conn.execute(
            "SELECT period, COUNT(*) FROM branches GROUP BY period ORDER BY period")}

    def _summary(self) -> dict[str, Any]:
        m = self.meta()
        q = self.conn.execute
        return {
            "model": m.get("model"), "model_version": m.get("model_version"),
            "params": m.get("params"), "status": m.get("status"),
            "branches": q("SELECT COUNT(*) FROM branches").fetchone()[0],
            "points": q("SELECT COUNT(*) FROM points").fetchone()[0],
            "bifurcations": q("SELECT COUNT(*) FROM bifurcations").fetchone()[0],
            "bifurcations_by_kind": {k: n for k, n in q("SELECT kind, COUNT(*) FROM bifurcations GROUP BY kind")},
            "tasks_pending": q("SELECT COUNT(*) FROM tasks WHERE status='pending'").fetchone()[0],
            "patterns": [r[0] for r in q("SELECT DISTINCT pattern FROM branches ORDER BY pattern")],
            "gait_classes": {k: n for k, n in q("SELECT gait_class, COUNT(*) FROM points GROUP BY gait_class")},
            "stop_reasons": stop_reason_counts(r[0] for r in q("SELECT stop_reason FROM branches")),
            # how the timed branches (counted above by how they end) began (M33)
            "timed_starts": timed_start_counts(r[0] for r in q("SELECT stop_reason FROM branches")),
            "branches_by_period": self._branches_by_period(),
            # default patterns the explorer left out (their starting family is not found at these parameters)
            "patterns_skipped": {k.split(":", 1)[1]: v for k, v in m.items() if k.startswith("pattern_skipped:")},
            **self._limits(m),
        }

    def _limits(self, m: dict) -> dict[str, Any]:
        """``limits``: the exploration's limits and budgets as stored
        (:data:`LIMIT_OPTIONS` of its options, None where an older file
        stored none; a resume that raised a budget stored the new one, M29);
        ``budget_reached``: the budget option that stopped it with tasks
        left (``max_branches`` or ``max_points``), else None."""
        opt = m.get("options") if isinstance(m.get("options"), dict) else {}
        limits = {k: opt.get(k) for k in LIMIT_OPTIONS}
        reached = None
        if m.get("status") != "complete" and self.pending_count():
            counted = opt.get("branch_budget") if opt.get("branch_budget") in BRANCH_BUDGETS else "stored"
            if isinstance(limits["max_branches"], int) and self.n_branches(counted) >= limits["max_branches"]:
                reached = "max_branches"
            elif isinstance(limits["max_points"], int) and self.n_points() >= limits["max_points"]:
                reached = "max_points"
        return {"limits": limits, "budget_reached": reached}
