"""What the atlas and the study index share about their SQLite files: an
exclusive writer's lock, closing connection and lock together, and creating
a file that appears whole or not at all."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path
from typing import Any, Callable


#: the lock fds this process holds (:func:`exclusive_lock`), closed in a forked
#: child: fd -> (device, inode) of the locked file
_HELD: dict[int, tuple[int, int]] = {}


def _close_inherited() -> None:
    """In a forked child (a study's local worker, a warm-up worker): close its
    copies of the parent's lock fds, so that the lock ends with the parent
    (an flock belongs to the open file, shared by every copy of the fd);
    closing a copy does not release the parent's lock. An fd is closed only
    if it is still the locked file: a number left here by mistake may name a
    pipe of the child by now (``subprocess`` with ``preexec_fn`` runs this
    hook too, before ``exec``)."""
    for fd, ident in list(_HELD.items()):
        try:
            st = os.fstat(fd)
            if (st.st_dev, st.st_ino) == ident:
                os.close(fd)
        except OSError:
            pass
    _HELD.clear()


os.register_at_fork(after_in_child=_close_inherited)


def exclusive_lock(path: Path, refused: Exception) -> int:
    """An exclusive, non-blocking ``flock`` on ``path`` (SQLite's own locks are
    POSIX record locks, which flock does not touch; the lock goes with the
    process, kill -9 included): the fd, or ``refused`` raised if another
    process holds it. Give it back with :func:`close_lock`."""
    import fcntl

    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise refused from None
    st = os.fstat(fd)
    _HELD[fd] = (st.st_dev, st.st_ino)
    return fd


def close_lock(lock: int) -> None:
    """Close a lock fd of :func:`exclusive_lock` (which releases the lock)."""
    _HELD.pop(lock, None)
    os.close(lock)


def release(conn: sqlite3.Connection | None, lock: int | None) -> None:
    """Close ``conn`` and the lock fd ``lock`` (either may be None)."""
    if conn is not None:
        conn.close()
    if lock is not None:
        close_lock(lock)


def connect(path: Path, writable: bool) -> sqlite3.Connection:
    """A connection to ``path`` (read-only through SQLite's URI unless
    ``writable``), rows as ``sqlite3.Row``."""
    if writable:
        conn = sqlite3.connect(path, timeout=30)
    else:
        conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=30)
    conn.row_factory = sqlite3.Row
    return conn


def schema_version(conn: sqlite3.Connection):
    """The ``schema_version`` row of the ``meta`` table (None if absent)."""
    return conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()


def create_by_link(path: Path, tmp: Path, schema: str, fill: Callable[[sqlite3.Connection], None],
                   error: type[Exception]) -> None:
    """Write a new SQLite file ``path``: ``schema`` and ``fill(conn)`` (in one
    transaction) under the temporary name ``tmp``, then hard-linked into
    place, so ``path`` appears complete or not at all and never replaces a
    file another process created meanwhile; failures raise ``error`` with one
    line, and ``tmp`` is removed in any case."""
    try:
        conn = sqlite3.connect(tmp)
        try:
            conn.executescript(schema)
            with conn:
                fill(conn)
        finally:
            conn.close()
        os.link(tmp, path)
    except FileExistsError:
        raise error(f"{path} exists (another process created it just now)") from None
    except (OSError, sqlite3.Error) as exc:
        raise error(f"cannot create {path}: {getattr(exc, 'strerror', None) or exc}") from None
    finally:
        if tmp.exists():
            tmp.unlink()


class SqliteFile:
    """What both file classes do alike: a context manager that closes the
    file, and the ``meta`` table as a dict (the keys in ``JSON_META`` hold
    JSON). A subclass has ``conn`` and ``close()``."""

    JSON_META: tuple[str, ...] = ()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def meta(self) -> dict[str, Any]:
        import json

        out = {}
        for k, v in self.conn.execute("SELECT key, value FROM meta"):
            out[k] = json.loads(v) if k in self.JSON_META else v
        return out
