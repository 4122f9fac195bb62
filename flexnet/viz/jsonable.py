"""Plain JSON values from flexnet results (numpy arrays, complex numbers,
non-finite floats), for ``--json`` output and ``results.json``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(value: Any) -> Any:
    """numpy arrays, complex numbers and non-finite floats → JSON values.

    Complex numbers become ``{"re": ..., "im": ...}``; NaN and ±inf become
    ``None`` (JSON has no such numbers).

    >>> to_jsonable({"f": np.array([1.5, np.nan]), "z": 1 + 2j})
    {'f': [1.5, None], 'z': {'re': 1.0, 'im': 2.0}}
    """
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (complex, np.complexfloating)):
        return {"re": to_jsonable(value.real), "im": to_jsonable(value.imag)}
    if isinstance(value, np.bool_):
        return bool(value)
    return value
