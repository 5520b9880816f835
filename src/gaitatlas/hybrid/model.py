"""The model interface: what a model file declares besides its compiled functions.

A model is one module that defines numba-compiled ``rhs``, ``events``,
``directions`` and ``handle`` (see :mod:`gaitatlas.hybrid._kernel_template`),
the integer constants ``N_STATE``, ``N_DISC``, ``N_EVENTS`` and one
:class:`ModelSpec` named ``SPEC`` with the names, parameters and failure
reasons. Nothing generic lives in a model file.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from numba import njit
from numba.core.caching import FunctionCache

from . import _cache_lock  # noqa: F401  (numba's cache index saved under a file lock)

#: numba's fast-math flags of the engine and of every model function:
#: fused multiply-adds only (the engine template's ``CONTRACT``)
ENGINE_FASTMATH = frozenset({"contract"})

#: what :func:`model_function` sets unless told otherwise. Every flag that
#: numba would otherwise take from the function that first calls it
#: (fast-math, inlining, error model, reference counting) is set, so a
#: function compiles to the same code whoever compiles it first
MODEL_FUNCTION_OPTIONS = {"cache": True, "error_model": "numpy", "_nrt": False,
                          "fastmath": set(ENGINE_FASTMATH), "forceinline": False}


@functools.lru_cache(maxsize=None)
def callee_sources_digest(module_name: str) -> str:
    """Hash of the sources of the gaitatlas modules whose compiled functions
    ``module_name`` imports, transitively (:func:`gaitatlas.hybrid.compile.
    _dependencies`; empty for a module that calls only its own, or that
    cannot be imported by its name, e.g. a script loaded from a file)."""
    from .compile import _dependencies, _source_of

    try:
        text = "".join(_source_of(m) for m in _dependencies((module_name,)))
    except (ImportError, OSError, TypeError):
        return ""
    return hashlib.sha256(text.encode()).hexdigest()[:16] if text else ""


class _OptionsKeyedCache(FunctionCache):
    """numba's disk cache of one function, its index keyed by the compile
    options and by the sources of the modules it calls into too. numba's own
    key (argument types, machine, bytecode, and the file's time stamp) would
    hand out code compiled with other flags, e.g. by an older version, and
    code compiled with an older callee from another module: a cached
    function holds the machine code of the functions it calls (a model's
    ``handle`` built on shared kinematics, a section on its model's
    geometry), and numba does not see a change in their file."""

    def __init__(self, py_func, options: str):
        super().__init__(py_func)
        self._options = options
        self._module = py_func.__module__

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), self._options,
                callee_sources_digest(self._module))


def model_function(fn=None, **options):
    """Decorator for a model's compiled functions (rhs, events, handlers, ...).

    ``njit`` cached on disk, with numpy's error model (a division by zero gives
    inf/nan, which the engine reports as a non-finite state) and without
    numba's reference counting, so passing arrays costs nothing. Such a
    function must not allocate arrays; pass ``_nrt=True`` if it must.

    It rounds like the engine: fused multiply-adds (``fastmath=
    ENGINE_FASTMATH``), set here rather than inherited. numba compiles a
    callee that sets no flags with the flags of the function that first
    calls it and caches that code for every caller, so a helper called both
    by the engine and from Python (a section's start, the stance geometry)
    rounded one way or the other depending on which came first. A function
    only ever evaluated from Python, such as ``energy`` and ``vertical_grf``,
    may ask for plain IEEE arithmetic with ``fastmath=False`` (every
    model's do, and their helpers that only they call: that is how they
    always computed). The options are part of the disk cache's key.
    """
    opts = dict(MODEL_FUNCTION_OPTIONS)
    opts.update(options)

    def wrap(f):
        disp = njit(**opts)(f)
        if opts.get("cache"):
            disp._cache = _OptionsKeyedCache(disp.py_func, repr(sorted(
                (k, sorted(v) if isinstance(v, (set, frozenset)) else v)
                for k, v in opts.items())))
        return disp

    if fn is None:
        return wrap
    return wrap(fn)


class ParameterError(ValueError):
    """A parameter, state or option outside its allowed range."""


@dataclass(frozen=True)
class Parameter:
    """One model parameter with its default and allowed open/closed range.

    Values must be finite unless ``allow_infinite`` (then an infinite bound
    that is ``high_inclusive``/``low_inclusive`` is an allowed value, e.g. an
    infinite pitch inertia; the model's compiled code handles it exactly).
    """

    name: str
    default: float
    low: float = -math.inf
    high: float = math.inf
    unit: str = "1"
    doc: str = ""
    low_inclusive: bool = False
    high_inclusive: bool = False
    allow_infinite: bool = False

    def check(self, value: float) -> float:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {self.name}={value!r} is not a number") from None
        lo_ok = v >= self.low if self.low_inclusive else v > self.low
        hi_ok = v <= self.high if self.high_inclusive else v < self.high
        finite_ok = math.isfinite(v) or (self.allow_infinite and not math.isnan(v))
        if not (finite_ok and lo_ok and hi_ok):
            raise ParameterError(
                f"parameter {self.name}={v:g} is outside its allowed range {self.range_text()}"
            )
        return v

    def range_text(self) -> str:
        lb = "[" if self.low_inclusive else "("
        rb = "]" if self.high_inclusive else ")"
        return f"{lb}{self.low:g}, {self.high:g}{rb}"


@dataclass(frozen=True)
class ModelSpec:
    """Names and metadata of a hybrid model (the compiled parts live beside it)."""

    name: str
    version: str
    module: str
    state_names: tuple[str, ...]
    discrete_names: tuple[str, ...]
    event_names: tuple[str, ...]
    parameters: tuple[Parameter, ...]
    failure_reasons: Mapping[int, str] = field(default_factory=dict)
    doc: str = ""

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def params(self, values: Mapping[str, float] | None = None, **kw: float) -> np.ndarray:
        """Validated parameter vector from defaults overridden by ``values``/``kw``."""
        given = dict(values or {})
        given.update(kw)
        unknown = set(given) - set(self.parameter_names)
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(sorted(unknown))} for model {self.name}; "
                f"known: {', '.join(self.parameter_names)}"
            )
        return np.array([p.check(given.get(p.name, p.default)) for p in self.parameters])

    def params_dict(self, p: np.ndarray) -> dict[str, float]:
        return {q.name: float(v) for q, v in zip(self.parameters, p)}

    def event_index(self, name: str) -> int:
        try:
            return self.event_names.index(name)
        except ValueError:
            raise ParameterError(
                f"unknown event {name!r} for model {self.name}; known: {', '.join(self.event_names)}"
            ) from None

    def failure_reason(self, code: int) -> str:
        return self.failure_reasons.get(int(code), f"model failure code {int(code)}")


