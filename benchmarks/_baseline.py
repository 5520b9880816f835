"""The old path of a benchmark: another git revision of the package, run by the
same commands in the same run (``--baseline REV`` of the atlas benchmarks).

:func:`baseline_env` exports ``REV``'s ``src/`` (``git archive``) once into
``.cache/baseline/<commit>/`` of this repository and returns the environment
that makes this virtual environment's ``gaitatlas`` command import it
(``PYTHONPATH``) with kernel caches of its own beside it (its first run
compiles them; the benchmarks' untimed warm-up run does that). Alternating
the two versions run by run spreads the shared machine's load over both.
"""

from __future__ import annotations

import io
import os
import subprocess
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def baseline_env(rev: str, base: dict | None = None) -> tuple[dict, str]:
    """(environment, short commit) that runs revision ``rev`` of the package."""
    p = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=ROOT,
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"error: unknown git revision {rev!r}: {p.stderr.strip()}")
    sha = p.stdout.strip()
    where = ROOT / ".cache" / "baseline" / sha[:12]
    if not (where / "src" / "gaitatlas" / "__init__.py").exists():
        tar = subprocess.run(["git", "archive", sha, "src"], cwd=ROOT, capture_output=True, check=True).stdout
        where.mkdir(parents=True, exist_ok=True)
        with tarfile.open(fileobj=io.BytesIO(tar)) as tf:
            tf.extractall(where, filter="data")
    env = dict(os.environ if base is None else base)
    env.update(PYTHONPATH=str(where / "src"), NUMBA_CACHE_DIR=str(where / "numba"),
               GAITATLAS_CACHE=str(where / "gaitatlas"))
    return env, sha[:10]
