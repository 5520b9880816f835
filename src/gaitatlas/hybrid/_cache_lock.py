"""A file lock around numba's on-disk cache index (numba 0.68).

numba saves a compiled signature in three unlocked steps: read the
function's index, pick the first free data-file number, write the index,
then the data file. Two processes compiling two signatures of one
function at once (two pytest-xdist workers, the warm-up workers beside an
exploration, a study's Dask workers) both pick ``.1.nbc``; if their writes
interleave as index A, index B, data B, data A, the index maps B's
signature to A's machine code, and every later process runs A's code on
B's arguments (a kernel specialised for one literal constant run on
another: wrong numbers, no error). Here each save holds an exclusive
``flock`` on ``<index>.lock`` for the three steps, and each load a shared
one, so a reader never sees an index entry before its data file. Where
the lock file cannot be opened (a read-only cache, no ``fcntl``) numba's
own behaviour is kept.
"""

from __future__ import annotations

import contextlib
import functools
import os

from numba.core.caching import IndexDataCacheFile

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None


@contextlib.contextmanager
def _locked(index_path: str, exclusive: bool):
    fd = None
    if fcntl is not None:
        try:
            fd = os.open(index_path + ".lock", os.O_RDWR | os.O_CREAT, 0o666)
        except OSError:
            fd = None
    try:
        if fd is not None:
            fcntl.flock(fd, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield
    finally:
        if fd is not None:
            os.close(fd)            # closing releases the lock


def _wrap(method, exclusive: bool):
    @functools.wraps(method)
    def locked(self, *args, **kwargs):
        with _locked(self._index_path, exclusive):
            return method(self, *args, **kwargs)
    locked._gaitatlas_locked = True
    return locked


def install() -> None:
    """Lock numba's cache saves and loads (idempotent)."""
    if not getattr(IndexDataCacheFile.save, "_gaitatlas_locked", False):
        IndexDataCacheFile.save = _wrap(IndexDataCacheFile.save, exclusive=True)
        IndexDataCacheFile.load = _wrap(IndexDataCacheFile.load, exclusive=False)


install()
