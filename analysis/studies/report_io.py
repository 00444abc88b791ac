"""Writing analysis results: one JSON converter and one stage-file writer."""

from __future__ import annotations

import json
import pathlib

import numpy as np

__all__ = ["jsonable", "write_stage_files"]


def jsonable(obj):
    """JSON-ready copy of ``obj``.

    Dicts and sequences recursively; arrays to lists; numpy scalars to Python
    ones; complex numbers to ``[re, im]``; paths and any other object to its
    string. NaN and inf stay floats (``json.dumps(allow_nan=True)``).

    Parameters
    ----------
    obj : object
        Any value.

    Returns
    -------
    object
        A JSON-ready copy.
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


def write_stage_files(out_dir, stem: str, title: str, data: dict, markdown: str, figure=None):
    """Write ``<stem>.json`` (``data``) and ``<stem>.md`` (``title``, ``markdown``, the figure).

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    stem : str
        File name stem.
    title : str
        Markdown title.
    data : dict
        The numbers.
    markdown : str
        The section.
    figure : str, optional
        A figure to show.

    Returns
    -------
    tuple of pathlib.Path
        ``(json_path, md_path)``.
    """
    out = pathlib.Path(out_dir)
    json_path, md_path = out / f"{stem}.json", out / f"{stem}.md"
    json_path.write_text(json.dumps(jsonable(data), indent=2, allow_nan=True))
    fig = f"\n![{pathlib.Path(figure).stem}]({pathlib.Path(figure).name})\n" if figure else ""
    md_path.write_text(f"# {title}\n\n{markdown}\n{fig}")
    return json_path, md_path
