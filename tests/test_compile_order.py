"""A map's result does not depend on which copy of the engine a process runs.

A kernel's machine code holds its own copies of the helpers it calls, a
helper compiled alone is one more copy, and a process runs the first copy of
a function it loaded; and numba compiles a callee that sets no flags with
those of its first caller and caches that code for every caller. Here maps
and a Jacobian are computed in fresh processes with the engine compiled or
loaded in different ways, and must agree bit for bit:

- an empty cache, maps first;
- that cache again, the engine's helpers loaded alone before the first map
  (with the right-hand side LLVM-inlined into the RK step this gave other
  last digits);
- an empty cache, the helpers compiled as the warm-up splits them: the RK
  step and the step to a root in one process, the others in the next, which
  then runs the maps;
- that cache again, maps only;
- the warm-up's whole split: the helpers in two processes, the event loop
  ``_integrate`` in a third, the section's functions and then the maps in
  a fourth.

The states are periodic gaits (running and hopping, docs/models.md B7) and
perturbations of them, so the maps do real work: they must succeed and
return near the start. A second test checks that a model function keeps the
engine's fused multiply-adds when numba first meets it from Python.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

_SCRIPT = r"""
import json, sys
import numpy as np
from gaitatlas.gaits import PoincareMap
from gaitatlas.hybrid import warmup
from gaitatlas.hybrid.compile import load_engine

order = sys.argv[1]
gaits = [
    ("symmetric-single-stance", {"xd": 0.9409372919, "yd": -0.3319767181,
     "alpha_r": 0.3345536499, "alpha_l": -0.3762148401, "alphad_l": 0.6782155427}),
    ("asymmetric-double-stance", {"xd": 1.1497378982, "yd": -0.7024814732,
     "alpha_l": 0.2707956644, "alpha_r": 0.2707956645}),
]
maps = {pattern: PoincareMap("biped", pattern) for pattern, _ in gaits}
engine = load_engine(maps[gaits[0][0]].spec.module)
helpers = {"helpers-first": warmup.HELPERS, "part-a": warmup.PART_A,
           "part-b": warmup.PART_B, "part-b-only": warmup.PART_B}.get(order, ())
for name in helpers:
    getattr(engine, name).compile(warmup.argtypes(warmup.HELPERS[name]))
if order == "loop":
    getattr(engine, warmup.LOOP[0]).compile(warmup.argtypes(warmup.LOOP[1]))
if order == "sections-then-maps":
    kernel = maps[gaits[0][0]].kernel
    for name, codes in warmup.SECTION_FUNCTIONS.items():
        getattr(kernel, name).compile(warmup.argtypes(codes))
if order in ("part-a", "part-b-only", "loop"):
    print(json.dumps({}))
    sys.exit(0)
out = {"maps": [], "start": [], "ok": [], "jacobian": None}
for pattern, state in gaits:
    pm = maps[pattern]
    z0 = pm.vector(state)
    for eps in (0.0, 1e-3, -2e-3):
        z = z0 * (1.0 + eps)
        r = pm(z)
        out["ok"].append(bool(r.outcome.ok))
        out["start"].append(z.tolist())
        out["maps"].append([v.hex() for v in (*r.z, r.time, r.length)])
jac, _ = maps[gaits[0][0]].jacobian(maps[gaits[0][0]].vector(gaits[0][1]))
out["jacobian"] = [v.hex() for v in jac.ravel()]
out["energy"] = float(maps[gaits[0][0]].energy(maps[gaits[0][0]].vector(gaits[0][1]))).hex()
print(json.dumps(out))
"""


def _run(order: str, cache) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache / "numba"),
               GAITATLAS_CACHE=str(cache / "gaitatlas"), GAITATLAS_WARMUP="0")
    p = subprocess.run([sys.executable, "-c", _SCRIPT, order], env=env, capture_output=True,
                       text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_maps_are_bit_identical_however_the_engine_was_compiled_or_loaded(tmp_path):
    runs = {
        "maps first, empty cache": _run("maps-first", tmp_path / "a"),
        "helpers loaded first": _run("helpers-first", tmp_path / "a"),
    }
    _run("part-a", tmp_path / "b")
    runs["warm-up split, empty cache"] = _run("part-b", tmp_path / "b")
    runs["maps, the split's cache"] = _run("maps-first", tmp_path / "b")
    # the warm-up's whole split: the helpers in two parts, the event loop in
    # the worker, the section's functions and then the map in this process
    for order in ("part-a", "part-b-only", "loop"):
        _run(order, tmp_path / "c")
    runs["helpers, loop, sections apart"] = _run("sections-then-maps", tmp_path / "c")
    first = next(iter(runs.values()))
    # real maps: all succeed, and the unperturbed gaits come back to the start
    assert all(first["ok"])
    for i in (0, 3):
        back = np.array([float.fromhex(v) for v in first["maps"][i][:len(first["start"][i])]])
        assert np.allclose(back, first["start"][i], atol=1e-6)
    for name, run in runs.items():
        for key in ("maps", "jacobian", "energy"):
            assert run[key] == first[key], f"{key}: {name} differs"


_FLAGS_SCRIPT = r"""
import json
import numpy as np
from gaitatlas.gaits import PoincareMap
from gaitatlas.models.biped import dynamics

pm = PoincareMap("biped", "symmetric-single-stance")
pm.energy(pm.vector({"xd": 0.9, "yd": -0.3, "alpha_r": 0.33, "alpha_l": -0.37}))
geometry = dynamics._stance_geometry
start = pm.kernel.section_start
print(json.dumps({
    "geometry": "".join(geometry.inspect_llvm().values()),
    "section_start": "".join(start.inspect_llvm().values()),
}))
"""


def test_model_functions_compiled_from_python_keep_the_engines_fused_multiply_adds(tmp_path):
    # energy (plain IEEE arithmetic) is compiled from Python before any map:
    # the stance geometry it calls, and the section start, must still carry
    # the engine's contract flag (numba used to give them energy's flags)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"),
               GAITATLAS_CACHE=str(tmp_path / "gaitatlas"), GAITATLAS_WARMUP="0")
    p = subprocess.run([sys.executable, "-c", _FLAGS_SCRIPT], env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    ir = json.loads(p.stdout.strip().splitlines()[-1])
    for name in ("geometry", "section_start"):
        assert "fmul contract double" in ir[name], name
        assert "fmul double" not in ir[name], name
