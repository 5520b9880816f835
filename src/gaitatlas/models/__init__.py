"""The model registry: one package per model, each declaring ``MODEL``.

Built-in models are the sub-packages of :mod:`gaitatlas.models` (the package
name is the model name); models of other packages register through the
entry-point group ``gaitatlas.models`` (``name = "package.module:MODEL"``) or
by calling :func:`register_model` at run time. :func:`get_model` returns a
model's :class:`~gaitatlas.models.base.Model`, :func:`model_names` the names.
"""

from __future__ import annotations

import importlib
import pkgutil
from importlib import metadata

from gaitatlas.hybrid.model import ParameterError

from .base import DemoGait, Model, StartingFamily

ENTRY_POINT_GROUP = "gaitatlas.models"

#: the model generic functions use when they are given none (``model=None``)
DEFAULT_MODEL = "biped"

_REGISTRY: dict[str, Model] = {}
_discovered = False


def register_model(model: Model) -> Model:
    """Add ``model`` to the registry (replacing one of the same name)."""
    if not isinstance(model, Model):
        raise TypeError(f"register_model needs a gaitatlas.models.Model, got {type(model).__name__}")
    if not model.name or not model.dynamics:
        raise ValueError("a model declares its name and its dynamics module")
    _REGISTRY[model.name] = model
    return model


def _builtin_names() -> list[str]:
    """The model packages (a package whose name starts with ``_`` is code
    models share, not a model)."""
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if m.ispkg and not m.name.startswith("_"))


def _discover() -> None:
    global _discovered
    if _discovered:
        return
    _discovered = True
    for name in _builtin_names():
        if name not in _REGISTRY:
            mod = importlib.import_module(f"{__name__}.{name}")
            if isinstance(getattr(mod, "MODEL", None), Model):
                register_model(mod.MODEL)
    try:
        eps = metadata.entry_points(group=ENTRY_POINT_GROUP)
    except TypeError:  # pragma: no cover - old importlib.metadata
        eps = metadata.entry_points().get(ENTRY_POINT_GROUP, [])
    for ep in eps:
        if ep.name not in _REGISTRY:
            obj = ep.load()
            register_model(obj() if isinstance(obj, type) else obj)


def get_model(name: "str | Model") -> Model:
    """The registered model ``name`` (a :class:`Model` is returned as it is)."""
    if isinstance(name, Model):
        return name
    if name not in _REGISTRY:
        if not _discovered and name in _builtin_names():
            mod = importlib.import_module(f"{__name__}.{name}")
            if isinstance(getattr(mod, "MODEL", None), Model):
                register_model(mod.MODEL)
        else:
            _discover()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ParameterError(f"unknown model {name!r}; known: {', '.join(model_names(all=True))}") from None


def default_model() -> str:
    """The name of the model that generic functions use when given none."""
    return DEFAULT_MODEL


def model_names(*, all: bool = False) -> tuple[str, ...]:
    """Names of the registered models (``all``: with the engine-test models)."""
    _discover()
    return tuple(sorted(n for n, m in _REGISTRY.items() if all or not m.engine_only))


def models(*, all: bool = False) -> tuple[Model, ...]:
    return tuple(_REGISTRY[n] for n in model_names(all=all))


__all__ = ["DEFAULT_MODEL", "DemoGait", "ENTRY_POINT_GROUP", "Model", "StartingFamily", "default_model",
           "get_model", "model_names", "models", "register_model"]
