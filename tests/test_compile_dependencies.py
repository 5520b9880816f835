"""A change in a module that compiled code calls into reaches every cache
that holds it (docs/engine.md).

``quadruped_pairs`` and ``quadruped_swing`` run one body of compiled physics,
:mod:`gaitatlas.models._spring_trunk`; their own modules import its functions
and constants. numba caches a function's machine code with the code of its
callees and checks only the function's own file, so a change in the shared
module left both models' ``handle`` (and a section's start) running the old
code from a warm cache (found while sharing the code: a map kept its old last
digits until the cache was emptied). Here the kernels' names and the model
functions' cache keys must change with the source of a module they import
from, functions or constants; none of this compiles anything.
"""

from __future__ import annotations

import importlib

import pytest

from gaitatlas.hybrid import compile as comp
from gaitatlas.hybrid.model import callee_sources_digest

SHARED = "gaitatlas.models._spring_trunk.dynamics"
SHARED_SECTION = "gaitatlas.models._spring_trunk.section"


@pytest.mark.parametrize("model", ["quadruped_pairs", "quadruped_swing"])
def test_the_models_kernels_depend_on_the_shared_physics(model):
    dyn, sec = f"gaitatlas.models.{model}.dynamics", f"gaitatlas.models.{model}.section"
    assert comp._dependencies((dyn,)) == [SHARED]
    # the section imports only constants of its model's dynamics (the phases, the groups)
    assert comp._dependencies((sec,)) == sorted([SHARED, SHARED_SECTION, dyn])


def test_a_package_is_not_its_submodules():
    # importing one submodule of a package (``from package import dynamics``)
    # does not make the package's other submodules a dependency
    deps = comp._dependencies(("gaitatlas.models.quadruped_pairs.section",))
    assert "gaitatlas.models._spring_trunk" not in deps
    assert "gaitatlas.models._spring_trunk.declare" not in deps


def _edited(monkeypatch, module: str):
    real = comp._source_of

    def source_of(name):
        return real(name) + ("\n# edited\n" if name == module else "")

    monkeypatch.setattr(comp, "_source_of", source_of)
    callee_sources_digest.cache_clear()


@pytest.mark.parametrize("model", ["quadruped_pairs", "quadruped_swing"])
def test_editing_the_shared_physics_renames_the_models_kernels(monkeypatch, model):
    dyn = f"gaitatlas.models.{model}.dynamics"
    src = comp.engine_source(dyn)
    before = comp._digest(src, (dyn,))
    _edited(monkeypatch, SHARED)
    assert comp._digest(src, (dyn,)) != before
    # and a model without it keeps its name
    biped = "gaitatlas.models.biped.dynamics"
    monkeypatch.undo()
    b0 = comp._digest(comp.engine_source(biped), (biped,))
    _edited(monkeypatch, SHARED)
    assert comp._digest(comp.engine_source(biped), (biped,)) == b0


@pytest.mark.parametrize("module, function, edited", [
    ("gaitatlas.models.quadruped_pairs.dynamics", "handle", SHARED),
    ("gaitatlas.models.quadruped_swing.dynamics", "handle", SHARED),
    ("gaitatlas.models.quadruped_swing.section", "section_start", SHARED_SECTION),
    # constants only: the groups' and flags' places in the discrete state
    ("gaitatlas.models.quadruped_swing.section", "section_start",
     "gaitatlas.models.quadruped_swing.dynamics"),
])
def test_editing_a_callee_module_changes_a_model_functions_cache_key(monkeypatch, module, function,
                                                                     edited):
    from numba.core import types

    disp = getattr(importlib.import_module(module), function)
    sig = (types.int64,)
    codegen = disp.targetctx.codegen()
    callee_sources_digest.cache_clear()
    before = disp._cache._index_key(sig, codegen)
    assert disp._cache._index_key(sig, codegen) == before
    _edited(monkeypatch, edited)
    try:
        assert disp._cache._index_key(sig, codegen) != before
    finally:
        monkeypatch.undo()
        callee_sources_digest.cache_clear()
    assert disp._cache._index_key(sig, codegen) == before


def test_a_self_contained_module_has_no_callee_digest():
    callee_sources_digest.cache_clear()
    assert callee_sources_digest("gaitatlas.models.biped.dynamics") == ""
    assert callee_sources_digest("no.such.module") == ""


def test_a_generated_module_written_meanwhile_by_another_process_is_not_rewritten(monkeypatch, tmp_path):
    # two processes starting together on an empty cache both find the module
    # missing; the second must not replace the first one's file (a new time
    # stamp would make numba take the first process's cached kernels for stale)
    import os
    import sys
    from pathlib import Path

    monkeypatch.setenv("GAITATLAS_CACHE", str(tmp_path))
    folder = comp.cache_dir()
    name, src = "gaitatlas_generated_race_probe", "X = 1\n"
    path = folder / f"{name}.py"
    path.write_text(src)  # the other process's file, written after our check
    os.utime(path, (1_000_000_000, 1_000_000_000))
    real_exists = Path.exists
    monkeypatch.setattr(Path, "exists", lambda self: False if self == path else real_exists(self))
    try:
        mod = comp._import_generated(name, src)
    finally:
        sys.modules.pop(name, None)
    assert mod.X == 1
    assert os.stat(path).st_mtime == 1_000_000_000  # untouched
    assert sorted(p.name for p in folder.iterdir() if p.suffix == ".tmp") == []  # no temporary left


def test_editing_the_engine_status_codes_renames_every_kernel(monkeypatch):
    # the template imports the status codes and limits (T_MAX, MAX_EVENTS, …)
    # by name: numba freezes them into the machine code
    biped = "gaitatlas.models.biped.dynamics"
    src = comp.engine_source(biped)
    assert "from gaitatlas.hybrid.status import" in src
    before = comp._digest(src, (biped,))
    _edited(monkeypatch, "gaitatlas.hybrid.status")
    assert comp._digest(src, (biped,)) != before
