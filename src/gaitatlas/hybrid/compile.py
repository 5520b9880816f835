"""Compose a model (and a section) with the engine template and cache the result.

The engine in :mod:`gaitatlas.hybrid._kernel_template` calls the model's
functions as module globals so that numba inlines them. The template has two
halves. For each model module we write a copy of the engine half (``integrate``
and its helpers) whose import block names that model; for each (model module,
section module) pair a copy of the section half (the Poincaré maps), whose
import block names the section and which imports the model's engine module.
numba caches the machine code of both on disk. So all sections of a model,
and ``integrate`` without a section, share one compiled engine: it is compiled
once per model, not once per pair. A copy's file name carries a hash of the
template and of the modules' sources, so editing any of them compiles afresh
instead of loading stale code.

The cache folder is ``$GAITATLAS_CACHE`` (default ``~/.cache/gaitatlas``);
numba's own cache goes beside the generated files unless ``NUMBA_CACHE_DIR``
is set.
"""

from __future__ import annotations

import ast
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

from . import _kernel_template, _variational_template

_MODEL_BLOCK = re.compile(
    r"# --- BEGIN MODEL IMPORTS ---\n.*?# --- END MODEL IMPORTS ---\n", re.S)
_SECTION_BLOCK = re.compile(
    r"# --- BEGIN SECTION IMPORTS ---\n.*?# --- END SECTION IMPORTS ---\n", re.S)
_HALF = "# --- SECTION HALF ---\n"
NO_SECTION = "gaitatlas.hybrid.no_section"
_loaded: dict[tuple[str, str], ModuleType] = {}
_engines: dict[str, ModuleType] = {}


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


def _imported_from(mod: ModuleType) -> list[str]:
    """The modules ``mod``'s top-level import statements import from (a
    constant imported by name, which numba freezes into the code, leaves no
    other trace in the module)."""
    try:
        tree = ast.parse(inspect.getsource(mod))
    except (OSError, TypeError, SyntaxError):
        return []
    names = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            rel = "." * node.level + (node.module or "")
            base = importlib.util.resolve_name(rel, mod.__package__) if node.level else node.module
            # ``from package import module`` depends on the module, not on the package
            names.extend(f"{base}.{a.name}" if f"{base}.{a.name}" in sys.modules else base
                         for a in node.names)
        elif isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
    return names


def _dependencies(module_names: tuple[str, ...]) -> list[str]:
    """gaitatlas modules (outside :mod:`gaitatlas.hybrid`) whose compiled
    functions or constants the given modules import, transitively, in a
    stable order; the given modules themselves are excluded. numba's cache
    does not see a change in a callee's module, so their sources go into the
    kernel's hash too (a section module importing a model's helpers or
    constants, models built on shared physics or on another model's
    geometry)."""
    seen: set[str] = set(module_names)
    order: list[str] = []
    todo = list(module_names)
    while todo:
        mod = importlib.import_module(todo.pop())
        # (a package's submodules are its attributes once imported: not what it imports)
        names = [value.__name__ if isinstance(value, ModuleType) else getattr(
            getattr(value, "py_func", value), "__module__", None) for value in vars(mod).values()
            if not (isinstance(value, ModuleType) and value.__name__.startswith(mod.__name__ + "."))]
        for name in names + _imported_from(mod):
            if (isinstance(name, str) and name.startswith("gaitatlas.")
                    and not name.startswith("gaitatlas.hybrid") and name not in seen):
                seen.add(name)
                order.append(name)
                todo.append(name)
    return sorted(order)


def _halves() -> tuple[str, str]:
    template = inspect.getsource(_kernel_template)
    if (template.count(_HALF) != 1 or not _MODEL_BLOCK.search(template)
            or not _SECTION_BLOCK.search(template)):
        raise RuntimeError("engine template lost its MODEL IMPORTS, SECTION IMPORTS or "
                           "SECTION HALF markers")
    engine, section = template.split(_HALF)
    if _SECTION_BLOCK.search(engine) or _MODEL_BLOCK.search(section):
        raise RuntimeError("engine template's import blocks are in the wrong halves")
    return engine, _HALF + section


def engine_source(model_module: str) -> str:
    """The engine half of the template for one model module."""
    engine, _ = _halves()
    block = (
        "# --- BEGIN MODEL IMPORTS ---\n"
        f"from {model_module} import (  # noqa: F401\n"
        "    N_DISC, N_EVENTS, N_STATE, directions, events, group_done, handle,\n    rhs,\n)\n"
        "# --- END MODEL IMPORTS ---\n"
    )
    return (_MODEL_BLOCK.sub(lambda _m: block, engine, count=1)
            + "\n# what a section module imports: all of the engine's names, private helpers too\n"
            + '__all__ = [_name for _name in dict(globals()) if not _name.startswith("__")]\n')


def section_source(model_module: str, section_module: str, engine_module: str) -> str:
    """The section half of the template for one (model, section) pair, on top
    of the model's engine module ``engine_module``."""
    _, half = _halves()
    block = (
        "# --- BEGIN SECTION IMPORTS ---\n"
        f"from {section_module} import (  # noqa: F401\n"
        "    N_REDUCED, section_end, section_start, section_stop,\n)\n"
        "# --- END SECTION IMPORTS ---\n"
    )
    head = (
        f'"""Poincaré maps of {model_module}\nwith the section {section_module}: the '
        "section half of\ngaitatlas.hybrid._kernel_template on the model's engine module "
        '(written by\ngaitatlas.hybrid.compile)."""\n\n'
        f"from {engine_module} import *  # noqa: F401, F403\n\n"
    )
    return head + _SECTION_BLOCK.sub(lambda _m: block, half, count=1)


def _safe(text: str) -> str:
    return re.sub(r"\W", "_", text)


def _digest(src: str, modules: tuple[str, ...]) -> str:
    """Hash of a generated source and of the modules it builds on, with the
    sources of further gaitatlas modules those import (empty for a
    self-contained model, which keeps its hash)."""
    # the model functions' compile options live in gaitatlas.hybrid.model; the
    # engine's status codes and limits (gaitatlas.hybrid.status) are compiled into
    # the kernels as constants, so an edit there must not reuse cached kernels
    text = (src + _source_of("gaitatlas.hybrid.model") + _source_of("gaitatlas.hybrid.status")
            + "".join(_source_of(m) for m in modules))
    text += "".join(_source_of(m) for m in _dependencies(modules))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _import_generated(name: str, src: str) -> ModuleType:
    folder = cache_dir()
    path = folder / f"{name}.py"
    exists = path.exists()
    if not exists or path.read_text() != src:
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(src)
        if exists:
            os.replace(tmp, path)
        else:
            # the first of several processes starting together writes it: a
            # second write would change the file's time stamp, and numba would
            # take the first process's cached kernels for stale ones
            try:
                os.link(tmp, path)
            except FileExistsError:
                pass
            except OSError:  # no hard links here
                os.replace(tmp, path)
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


#: what the engine imports from a model module
_ENGINE_NAMES = ("N_DISC", "N_EVENTS", "N_STATE", "directions", "events", "group_done", "handle",
                 "rhs")


def defining_module(model_module: str) -> str:
    """The module that defines the model's ``rhs``, if it also holds every
    other name the engine imports from ``model_module`` (a model package
    that re-exports its dynamics module); else ``model_module`` itself.
    Kernels are keyed by it, so that one model's engine is not compiled
    twice under two module names."""
    mod = importlib.import_module(model_module)
    rhs = getattr(mod, "rhs", None)
    defined = getattr(getattr(rhs, "py_func", rhs), "__module__", None)
    if not isinstance(defined, str) or defined == model_module:
        return model_module
    try:
        other = importlib.import_module(defined)
    except ImportError:
        return model_module
    same = all(getattr(other, n, None) is getattr(mod, n, object()) for n in _ENGINE_NAMES)
    return defined if same else model_module


def load_engine(model_module: str) -> ModuleType:
    """The compiled engine of a model module (``integrate`` and its helpers),
    shared by all of the model's kernels."""
    model_module = defining_module(model_module)
    if model_module in _engines:
        return _engines[model_module]
    src = engine_source(model_module)
    name = f"gaitatlas_engine_{_safe(model_module)}_{_digest(src, (model_module,))}"
    _engines[model_module] = mod = _import_generated(name, src)
    return mod


def load_kernel(model_module: str, section_module: str | None = None) -> ModuleType:
    """The compiled engine for a model module (and optional section module).

    Returns a module with ``integrate`` (the model's engine, the same for every
    section), ``poincare_map``, ``poincare_map_packed`` and ``map_jacobian``.
    """
    section_module = section_module or NO_SECTION
    model_module = defining_module(model_module)
    key = (model_module, section_module)
    if key in _loaded:
        return _loaded[key]
    engine = load_engine(model_module)
    src = section_source(model_module, section_module, engine.__name__)
    # the engine's name carries the model's hash; the section's sources (and
    # the modules they build on, e.g. the model's helpers) go in here
    digest = _digest(src, (section_module,))
    name = f"gaitatlas_kernel_{_safe(f'{model_module}__{section_module}')}_{digest}"
    _loaded[key] = mod = _import_generated(name, src)
    return mod


# -- exact derivatives: the variational flow (docs/engine.md, "Exact derivatives") --
_VAR_BLOCK = _MODEL_BLOCK
_variational: dict[str, ModuleType] = {}


def jacobians_module(model_module: str) -> str:
    """Dotted name of a model's exact Jacobians: the dynamics module's
    ``JACOBIANS`` if it names one, else ``jacobians`` beside it in its package."""
    mod = importlib.import_module(model_module)
    given = getattr(mod, "JACOBIANS", None)
    if given:
        return str(given)
    return model_module.rsplit(".", 1)[0] + ".jacobians"


def _variational_halves() -> tuple[str, str]:
    template = inspect.getsource(_variational_template)
    if (template.count(_HALF) != 1 or not _VAR_BLOCK.search(template)
            or not _SECTION_BLOCK.search(template)):
        raise RuntimeError("variational template lost its MODEL IMPORTS, SECTION IMPORTS "
                           "or SECTION HALF markers")
    engine, section = template.split(_HALF)
    return engine, _HALF + section


#: the largest generated ``rhs_jacobian_tangent`` / ``rhs_param_jacobian`` (source
#: lines) the variational flow inlines in numba's IR; a larger one is called
#: (docs/models.md M36, M28: numba's passes on the inlined function grow faster
#: than its size; the biped's 277-line product inlined costs 0.3 CPU s more to
#: compile and makes its shooting Jacobian ≈ 7 % faster, quadruped_pairs'
#: 626 lines cost 3.2 s more, quadruped_swing's 4 615 lines ≈ 110 s)
INLINE_MAX_LINES = 300


def _inlined(jac_module: str, name: str) -> bool:
    """Whether the flow inlines the generated function ``name`` (M36)."""
    fn = getattr(importlib.import_module(jac_module), name)
    return inspect.getsource(getattr(fn, "py_func", fn)).count("\n") <= INLINE_MAX_LINES


def variational_source(model_module: str, jac_module: str) -> str:
    """The model half of :mod:`gaitatlas.hybrid._variational_template`."""
    template, _ = _variational_halves()
    block = (
        "# --- BEGIN MODEL IMPORTS ---\n"
        f"from {model_module} import (  # noqa: F401\n"
        "    N_DISC, N_EVENTS, N_STATE, group_done, handle, rhs,\n)\n"
        f"from {jac_module} import (  # noqa: F401\n"
        "    N_PARAM, N_W, N_ZC, ZC, event_gradient, event_param_gradient,\n"
        "    handle_jacobian, handle_param_jacobian, rhs_jacobian_tangent, rhs_param_jacobian,\n)\n"
        f"INLINE_TANGENT = {_inlined(jac_module, 'rhs_jacobian_tangent')}\n"
        f"INLINE_PARAM = {_inlined(jac_module, 'rhs_param_jacobian')}\n"
        "# --- END MODEL IMPORTS ---\n"
    )
    return (_VAR_BLOCK.sub(lambda _m: block, template, count=1)
            + '\n__all__ = [_name for _name in dict(globals()) if not _name.startswith("__")]\n'
            + "\n# the augmented right-hand side, compiled once per model (docs/engine.md M28)\n"
            + "defer_flow(globals())\n")


def load_variational(model_module: str) -> ModuleType:
    """The compiled variational flow of a model module (``flow_stm``,
    ``flow_tangent``, ``stride_tangent``); raises ImportError when the model
    has no Jacobians module."""
    model_module = defining_module(model_module)
    if model_module in _variational:
        return _variational[model_module]
    jac = jacobians_module(model_module)
    importlib.import_module(jac)
    src = variational_source(model_module, jac)
    name = f"gaitatlas_variational_{_safe(model_module)}_{_digest(src, (model_module, jac))}"
    _variational[model_module] = mod = _import_generated(name, src)
    return mod


_variational_sections: dict[tuple[str, str], ModuleType] = {}
_MAP_BLOCK = re.compile(r"# --- BEGIN MAP IMPORTS ---\n.*?# --- END MAP IMPORTS ---\n", re.S)


def load_variational_section(model_module: str, section_module: str) -> ModuleType:
    """The compiled exact monodromy (``exact_monodromy``,
    ``map_and_monodromy_packed``) of one (model, section) pair: the section
    half of the variational template on top of the model's variational
    module, calling the pair's Poincaré map kernel (:func:`load_kernel`)."""
    model_module = defining_module(model_module)
    key = (model_module, section_module)
    if key in _variational_sections:
        return _variational_sections[key]
    var = load_variational(model_module)
    kernel = load_kernel(model_module, section_module)
    _, half = _variational_halves()
    block = (
        "# --- BEGIN SECTION IMPORTS ---\n"
        f"from {section_module} import (  # noqa: F401\n"
        "    section_end, section_start, section_stop,\n)\n"
        "# --- END SECTION IMPORTS ---\n"
    )
    head = (f'"""Exact monodromy of {model_module} with the section {section_module} '
            '(written by\ngaitatlas.hybrid.compile)."""\n\n'
            f"from {var.__name__} import *  # noqa: F401, F403\n\n")
    map_block = (
        "# --- BEGIN MAP IMPORTS ---\n"
        f"from {kernel.__name__} import (  # noqa: F401\n"
        "    IWORK_SIZE as MAP_IWORK_SIZE, STOPPED as MAP_STOPPED, WORK_SIZE as MAP_WORK_SIZE,\n"
        "    _poincare_map as _section_map,\n)\n"
        "# --- END MAP IMPORTS ---\n"
    )
    if not _MAP_BLOCK.search(half):
        raise RuntimeError("variational template lost its MAP IMPORTS markers")
    src = head + _MAP_BLOCK.sub(lambda _m: map_block, _SECTION_BLOCK.sub(
        lambda _m: block, half, count=1), count=1)
    # (its kernels hold the model's flow's calls by symbol: docs/engine.md M28)
    src += "\ndefer_flow(globals())\n"
    name = (f"gaitatlas_varsection_{_safe(f'{model_module}__{section_module}')}_"
            f"{_digest(src, (section_module,))}")
    _variational_sections[key] = mod = _import_generated(name, src)
    return mod


# -- a model's functions at many samples (the dense output of a stride) -----------
_samplers: dict[str, ModuleType] = {}


def sampler_source(model_module: str) -> str:
    """A model's energy and vertical GRF over the rows of a recorded
    trajectory, as one compiled loop (``sample_energy_grf``)."""
    return (
        f'"""Energy and vertical GRF of {model_module} at many samples (written by\n'
        'gaitatlas.hybrid.compile)."""\n\n'
        "from numba import njit\n\n"
        f"from {model_module} import energy, vertical_grf  # noqa: F401\n\n\n"
        '@njit(cache=True, error_model="numpy", _nrt=False)\n'
        "def sample_energy_grf(Y, Z, p, E, G):\n"
        '    """E[k] = energy(Y[k], Z[k], p) and vertical_grf(Y[k], Z[k], p, G[k]) for every row k."""\n'
        "    for k in range(Y.shape[0]):\n"
        "        vertical_grf(Y[k], Z[k], p, G[k])\n"
        "        E[k] = energy(Y[k], Z[k], p)\n"
    )


def load_samplers(model_module: str) -> ModuleType:
    """The compiled sampling loop of a model module (:func:`sampler_source`;
    about a second to compile, cached on disk): its functions themselves are
    the model's, so the values are bitwise those of calling them one sample at
    a time from Python, at a hundredth of the cost. Raises ImportError when the
    model has no ``vertical_grf``."""
    if model_module in _samplers:
        return _samplers[model_module]
    mod = importlib.import_module(model_module)
    if not hasattr(mod, "vertical_grf") or not hasattr(mod, "energy"):
        raise ImportError(f"{model_module} has no energy or vertical_grf")
    src = sampler_source(model_module)
    name = f"gaitatlas_samples_{_safe(model_module)}_{_digest(src, (model_module,))}"
    _samplers[model_module] = out = _import_generated(name, src)
    return out
