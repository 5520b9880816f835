"""An atlas does not depend on the state of the kernel caches (docs/models.md M44).

The same small exploration (running in place up to E 1.3 and the branches
leaving it, with the timed stage) is run in a fresh process on empty caches
(``NUMBA_CACHE_DIR``, ``GAITATLAS_CACHE``: every kernel compiled, the warm-up
worker on) and again in a fresh process on the caches that run filled (every
kernel loaded); at the stored points each process then also takes the
central-difference and the exact monodromy, the exact monodromy's image and
the exact shooting Jacobian and its monodromy (which the explorer takes only
at some points). Every number must be the same bit for bit: a resumed atlas
(kill -9, then ``--resume``) goes on from a run whose kernels another process
compiled. (tests/test_compile_order.py varies how the engine's helpers are
compiled, for maps and the differences' Jacobian.)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow

_SCRIPT = r"""
import json, sys
import numpy as np
from gaitatlas.atlas import Atlas
from gaitatlas.explorer import ExploreOptions, explore
from gaitatlas.gaits import PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, ShootingProblem

path = sys.argv[1]
explore(path, "biped", options=ExploreOptions(patterns=("symmetric-single-stance",), energy_max=1.3,
                                              max_branches=3)).close()
out = {"points": [], "bifurcations": [], "derivatives": []}
hexes = lambda a: [float(v).hex() for v in np.ravel(a)]
with Atlas.open(path) as a:
    branches = [b for b in a.branches() if "+times" not in b["pattern"]]
    for b in a.branches():
        for p in a.points(b["id"]):
            out["points"].append(hexes([*p["state"].values(), p["energy"], p["speed"], p["stride_time"],
                                        *np.ravel(p["multipliers"])]))
    for f in a.bifurcations():
        out["bifurcations"].append([f["kind"], hexes([*f["state"].values(), f["energy"]])])
    for b in branches:
        pm = PoincareMap("biped", b["pattern"])
        pts = a.points(b["id"])
        for p in pts[:: max(1, len(pts) // 3)]:
            z = pm.vector(p["state"])
            J_fd = pm.jacobian(z)[0]
            J_ex, image = pm.jacobian(z, method="exact")
            prob = ShootingProblem(pm, EventSchedule.from_map(pm, z))
            u = prob.unknowns(z)
            out["derivatives"].append(hexes(np.concatenate([J_fd.ravel(), J_ex.ravel(), image,
                                                            prob.jacobian(u).ravel(), prob.monodromy(u).ravel()])))
print(json.dumps(out))
"""


def _run(cache, path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache / "numba"), GAITATLAS_CACHE=str(cache / "gaitatlas"))
    env.pop("GAITATLAS_WARMUP", None)
    p = subprocess.run([sys.executable, "-c", _SCRIPT, str(path)], env=env, capture_output=True, text=True,
                       timeout=3600)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_an_atlas_is_bitwise_the_same_on_empty_and_on_warm_caches(tmp_path):
    cold = _run(tmp_path / "cache", tmp_path / "cold.sqlite")
    warm = _run(tmp_path / "cache", tmp_path / "warm.sqlite")
    # a real exploration: branches leave running in place, and derivatives were taken
    assert len(cold["points"]) > 50 and len(cold["bifurcations"]) >= 3 and len(cold["derivatives"]) >= 6
    for key in ("points", "bifurcations", "derivatives"):
        assert len(cold[key]) == len(warm[key]), key
        diff = [i for i, (x, y) in enumerate(zip(cold[key], warm[key])) if x != y]
        assert not diff, f"{key}: {len(diff)} of {len(cold[key])} differ (first {diff[0]})"
