"""The values of a study parameter: ``a:b:n`` (n values from a to b,
evenly spaced, both ends included) or ``v1,v2,…`` (these values), each
checked against the range the model declares for the parameter
(:class:`~gaitatlas.hybrid.model.Parameter`, ``model.spec``).

Bad input is a :class:`~gaitatlas.hybrid.model.ParameterError` that names
the parameter and, for a value outside it, the allowed range.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from gaitatlas.hybrid.model import Parameter, ParameterError

#: at most this many values per study parameter (a typo like 0:1:10000 is refused)
MAX_VALUES = 1000


def study_parameter(model, name: str) -> Parameter:
    """The declared parameter ``name`` of ``model`` (a
    :class:`~gaitatlas.models.base.Model`), or a ParameterError naming the
    known ones."""
    for p in model.spec.parameters:
        if p.name == name:
            return p
    raise ParameterError(f"unknown parameter {name!r} for model {model.name}; "
                         f"known: {', '.join(model.spec.parameter_names)}")


def _number(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(f"{what}: {text.strip()!r} is not a number") from None
    if math.isnan(v):
        raise ParameterError(f"{what}: {text.strip()!r} is not a number")
    return v


def parse_values(text: str, parameter: Parameter) -> tuple[float, ...]:
    """The values of ``parameter`` that ``text`` gives: ``a:b:n`` (``n`` ≥ 1
    values, ``numpy.linspace(a, b, n)``; ``n`` = 1 is ``a`` alone) or
    ``v1,v2,…``. Every value lies in the parameter's allowed range and none
    is given twice; otherwise a ParameterError naming the parameter."""
    what = f"values of {parameter.name}"
    text = (text or "").strip()
    if not text:
        raise ParameterError(f"{what}: empty (give a:b:n or v1,v2,...)")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ParameterError(f"{what}: {text!r} is not of the form a:b:n")
        a, b = _number(parts[0], what), _number(parts[1], what)
        try:
            n = int(parts[2])
        except ValueError:
            raise ParameterError(f"{what}: the count {parts[2].strip()!r} of {text!r} is not an integer") from None
        if n < 1:
            raise ParameterError(f"{what}: {text!r} is an empty range (n = {n}; n must be >= 1)")
        if n > MAX_VALUES:
            raise ParameterError(f"{what}: {text!r} asks for {n} values; at most {MAX_VALUES}")
        if n > 1 and a == b:
            raise ParameterError(f"{what}: {text!r} gives the value {a:g} {n} times")
        values = [a] if n == 1 else [float(v) for v in np.linspace(a, b, n)]
    else:
        items = [t for t in text.split(",")]
        if any(not t.strip() for t in items):
            raise ParameterError(f"{what}: {text!r} has an empty entry")
        values = [_number(t, what) for t in items]
        if len(values) > MAX_VALUES:
            raise ParameterError(f"{what}: {len(values)} values; at most {MAX_VALUES}")
    return check_values(values, parameter)


def check_values(values: Sequence[float], parameter: Parameter) -> tuple[float, ...]:
    """``values`` as a tuple of floats, each in the allowed range of
    ``parameter`` and none twice (ParameterError otherwise)."""
    what = f"values of {parameter.name}"
    out: list[float] = []
    if isinstance(values, (str, bytes)):
        raise ParameterError(f"{what}: give a sequence of numbers or a string a:b:n | v1,v2,...")
    for v in values:
        try:
            parameter.check(v)
        except ParameterError as exc:
            raise ParameterError(f"{what}: {exc}") from None
        v = float(v)
        if v in out:
            raise ParameterError(f"{what}: {v:g} is given twice")
        out.append(v)
    if not out:
        raise ParameterError(f"{what}: empty (give at least one value)")
    return tuple(out)


def as_values(values, parameter: Parameter) -> tuple[float, ...]:
    """:func:`parse_values` of a string, :func:`check_values` of a sequence."""
    if isinstance(values, str):
        return parse_values(values, parameter)
    return check_values(list(values), parameter)


__all__ = ["MAX_VALUES", "as_values", "check_values", "parse_values", "study_parameter"]
