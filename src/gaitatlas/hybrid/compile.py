"""Compose a model (and a section) with the engine template and cache the result.

The engine in :mod:`gaitatlas.hybrid._kernel_template` calls the model's
functions as module globals so that numba inlines them. For each
(model module, section module) pair we write a copy of the template whose import
block names that pair, import it, and let numba cache its machine code on disk.
The copy's file name carries a hash of the template and of both modules'
sources, so editing any of them compiles afresh instead of loading stale code.

The cache folder is ``$GAITATLAS_CACHE`` (default ``~/.cache/gaitatlas``);
numba's own cache goes beside the generated files unless ``NUMBA_CACHE_DIR``
is set.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import re
import sys
import tempfile
from pathlib import Path
from types import ModuleType

from . import _kernel_template

_MARK = re.compile(r"# --- BEGIN MODEL IMPORTS ---\n.*?# --- END MODEL IMPORTS ---\n", re.S)
_loaded: dict[tuple[str, str], ModuleType] = {}


def cache_dir() -> Path:
    root = os.environ.get("GAITATLAS_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "gaitatlas"
    )
    path = Path(root) / "kernels"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".probe"
        probe.write_text("")
        probe.unlink()
    except OSError:
        path = Path(tempfile.gettempdir()) / "gaitatlas-kernels"
        path.mkdir(parents=True, exist_ok=True)
    return path


def _source_of(module_name: str) -> str:
    mod = importlib.import_module(module_name)
    return inspect.getsource(mod)


def _dependencies(module_names: tuple[str, ...]) -> list[str]:
    """gaitatlas modules (outside :mod:`gaitatlas.hybrid`) whose compiled
    functions or constants the given modules import, transitively, in a
    stable order; the given modules themselves are excluded. numba's cache
    does not see a change in a callee's module, so their sources go into the
    kernel's hash too (a section module importing a model's helpers, a model
    built on another model's geometry)."""
    seen: set[str] = set(module_names)
    order: list[str] = []
    todo = list(module_names)
    while todo:
        mod = importlib.import_module(todo.pop())
        for value in vars(mod).values():
            target = getattr(value, "py_func", value)
            name = value.__name__ if isinstance(value, ModuleType) else getattr(
                target, "__module__", None)
            if (isinstance(name, str) and name.startswith("gaitatlas.")
                    and not name.startswith("gaitatlas.hybrid") and name not in seen):
                seen.add(name)
                order.append(name)
                todo.append(name)
    return sorted(order)


def kernel_source(model_module: str, section_module: str) -> str:
    template = inspect.getsource(_kernel_template)
    block = (
        "# --- BEGIN MODEL IMPORTS ---\n"
        f"from {model_module} import (  # noqa: F401\n"
        "    N_DISC, N_EVENTS, N_STATE, directions, events, group_done, handle,\n    rhs,\n)\n"
        f"from {section_module} import (  # noqa: F401\n"
        "    N_REDUCED, section_end, section_start, section_stop,\n)\n"
        "# --- END MODEL IMPORTS ---\n"
    )
    if not _MARK.search(template):
        raise RuntimeError("engine template lost its MODEL IMPORTS markers")
    return _MARK.sub(lambda _m: block, template, count=1)


def load_kernel(model_module: str, section_module: str | None = None) -> ModuleType:
    """The compiled engine for a model module (and optional section module).

    Returns a module with ``integrate``, ``poincare_map`` and ``map_jacobian``.
    """
    section_module = section_module or "gaitatlas.hybrid.no_section"
    key = (model_module, section_module)
    if key in _loaded:
        return _loaded[key]
    src = kernel_source(model_module, section_module)
    text = src + _source_of(model_module) + _source_of(section_module)
    # sources of further gaitatlas modules the two build on (empty for a
    # self-contained model, which keeps its hash)
    text += "".join(_source_of(m) for m in _dependencies((model_module, section_module)))
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    safe = re.sub(r"\W", "_", f"{model_module}__{section_module}")
    name = f"gaitatlas_kernel_{safe}_{digest}"
    folder = cache_dir()
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text() != src:
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _loaded[key] = mod
    return mod
