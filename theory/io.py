"""Atomic file writes and the one JSON encoder of the project (numpy scalars/arrays, paths), defined once.

Every file a step of the project writes (scene.json, run.json, timeseries.csv, profile HDF5 files, compare
records, CSV tables) appears complete or not at all: it is written to a temporary file in the same folder and
renamed over the target (``os.replace``, atomic on POSIX); on any error the temporary file is removed and an
existing target is left as it was.

JSON: :func:`jsonable` is the ``default=`` hook of :func:`json.dumps` for numpy scalars and arrays and paths;
:func:`to_json_types` converts a whole structure (also keys to str, tuples to lists and, when asked, non-finite
floats to ``null``, for strict JSON readers).
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np

__all__ = ["atomic_path", "atomic_write", "write_text", "write_json_atomic", "jsonable", "to_json_types"]

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | os.PathLike, fsync: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write to; on leaving the block it replaces ``path``.

    The temporary file is ``.<name>.<random>.tmp`` in the target's folder (created if missing), with the
    permissions an ordinary ``open`` would give. ``fsync``: flush it to disk before the rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)
    try:
        yield Path(tmp)
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", **open_kw):
    """``open(path, mode)`` whose content replaces ``path`` only when the block completes."""
    with atomic_path(path) as tmp:
        with open(tmp, mode, **open_kw) as fh:
            yield fh


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)


def jsonable(x: Any) -> Any:
    """``default=`` hook of :func:`json.dumps`: numpy scalars -> Python scalars, arrays -> lists, paths -> str."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serializable: {type(x)}")


def to_json_types(x: Any, nonfinite_to_null: bool = False) -> Any:
    """``x`` with every value a JSON type (dict keys str, tuples lists, numpy values converted as in
    :func:`jsonable`); ``nonfinite_to_null``: nan and inf become None (strict JSON)."""
    if isinstance(x, dict):
        return {str(k): to_json_types(v, nonfinite_to_null) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_json_types(v, nonfinite_to_null) for v in x]
    if isinstance(x, (np.ndarray, np.generic, Path)):
        return to_json_types(jsonable(x), nonfinite_to_null)
    if nonfinite_to_null and isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_json_atomic(path: str | os.PathLike, obj: Any, *, indent: int | None = 2, sort_keys: bool = False,
                      nonfinite_to_null: bool = False) -> Path:
    """Write ``obj`` as JSON (final newline) to ``path`` atomically; returns the path. NaN is written as NaN
    (Python's reading) unless ``nonfinite_to_null`` (strict JSON: null)."""
    if nonfinite_to_null:
        obj = to_json_types(obj, nonfinite_to_null=True)
    text = json.dumps(obj, indent=indent, sort_keys=sort_keys, default=jsonable, allow_nan=True) + "\n"
    return write_text(path, text)
