"""Atomic file writes and the one JSON encoder of the project (numpy scalars/arrays, paths).

Public: :func:`jsonable` (a ``json.dumps(default=...)`` hook), :func:`write_json_atomic` (temp file in the
target's folder, then ``os.replace``, so a reader never sees a half-written file).
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["jsonable", "write_json_atomic"]


def jsonable(x: Any) -> Any:
    """``default=`` hook of :func:`json.dumps`: numpy scalars -> Python scalars, arrays -> lists, paths -> str."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serializable: {type(x)}")


def write_json_atomic(path: str | os.PathLike, obj: Any, *, indent: int = 2, sort_keys: bool = False) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically (temp file + rename; NaN allowed); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(json.dumps(obj, indent=indent, sort_keys=sort_keys, default=jsonable, allow_nan=True) + "\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
