"""The Dask task of a study: explore one atlas in a worker and return its file.

It runs where the scheduler puts it (a process of the local cluster, or a
``dask worker`` on another machine: the study folder need not be shared).
The atlas is explored into a private temporary folder of the worker with
``workers=1`` and sent back whole, as bytes; the study's own process alone
writes the study folder. The worker's numba kernels come from its kernel
cache (``GAITATLAS_CACHE``, ``NUMBA_CACHE_DIR`` of the worker's environment,
docs/studies.md): compiled once per machine, loaded by every later task.
"""

from __future__ import annotations

import os
import socket
import tempfile
import time
from pathlib import Path


def explore_atlas(model: str, params: dict, options: dict, name: str) -> dict:
    """Explore the atlas of ``model`` at ``params`` with the explorer's
    ``options`` (a dict of :class:`~gaitatlas.explorer.ExploreOptions`) and
    return ``{"data": the atlas file's bytes, "summary": its summary,
    "seconds": wall time (s), "cpu_seconds": CPU time of this process (s),
    "worker": host:pid}``."""
    from gaitatlas.explorer import ExploreOptions, explore

    opts = ExploreOptions(**{**options, "patterns": tuple(options["patterns"])})
    t0, c0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="gaitatlas-study-") as tmp:
        path = Path(tmp) / name
        atlas = explore(path, model, params, opts, workers=1)
        try:
            summary = atlas.summary()
        finally:
            atlas.close()
        data = path.read_bytes()
    return {"data": data, "summary": summary, "seconds": time.perf_counter() - t0,
            "cpu_seconds": time.process_time() - c0,
            "worker": f"{socket.gethostname()}:{os.getpid()}"}


__all__ = ["explore_atlas"]
