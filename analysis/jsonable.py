"""One converter from analysis results to plain JSON types."""

from __future__ import annotations

import pathlib

import numpy as np

__all__ = ["jsonable"]


def jsonable(obj):
    """JSON-ready copy of ``obj``.

    Dicts and sequences recursively; arrays to lists; numpy scalars to Python
    ones; complex numbers to ``[re, im]``; paths and any other object to its
    string. NaN and inf stay floats (``json.dumps(allow_nan=True)``).
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [float(obj.real), float(obj.imag)]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (int, float, str, bool)) or obj is None:
        return obj
    return str(obj)
