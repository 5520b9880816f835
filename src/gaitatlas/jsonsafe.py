"""One JSON representation of numbers for every file and output gaitatlas writes."""

from __future__ import annotations

import math

import numpy as np


def json_safe(obj):
    """``obj`` with every non-finite float replaced so that the text is valid
    JSON: +∞ and −∞ by the strings ``"inf"`` and ``"-inf"`` (a parameter
    J = inf), NaN by null; numpy scalars and arrays as plain numbers and
    lists, mapping keys as strings."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        if math.isnan(v):
            return None
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
