"""``timeseries.csv`` of a Couette run: its columns, the writer (used by the runner) and the one reader.

One row per sample interval of the whole run (transient and production), comma separated, one header line::

    t, step, T_mean, T_flow, bot_fx, bot_fy, top_fx, top_fy, tau_bottom, tau_top, sigma_bottom, sigma_top,
    bot_flat_fy, top_flat_fy, T_global, E_flow, production

Wall forces and stresses are per wall area; stresses compression positive, shear positive when transmitted from
the moving top wall (definitions: :func:`lammps_inputs.runner.load_series`); ``production`` is 1 in the
production window, else 0.
"""
from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from theory.io import atomic_path

TS_CSV = ["t", "step", "T_mean", "T_flow", "bot_fx", "bot_fy", "top_fx", "top_fy",
          "tau_bottom", "tau_top", "sigma_bottom", "sigma_top", "bot_flat_fy", "top_flat_fy", "T_global", "E_flow"]
PRODUCTION = "production"


_FMT = ["%.8g", "%d"] + ["%.8g"] * (len(TS_CSV) - 2) + ["%d"]


def _rows(s: dict, t_production_start: float | None, lo: int) -> np.ndarray:
    """Rows ``lo:`` of the file: the columns of :data:`TS_CSV` and the production flag."""
    t = s["t"][lo:]
    phase = np.zeros(len(t), dtype=int) if t_production_start is None else (t > t_production_start + 1e-12).astype(int)
    return np.column_stack([s[k][lo:] for k in TS_CSV] + [phase])


def _stat(path: Path):
    try:
        st = path.stat()
    except FileNotFoundError:
        return None
    return st.st_ino, st.st_size, st.st_mtime_ns


def write_timeseries(path: Path, s: dict, t_production_start: float | None, state: dict | None = None):
    """Write the series ``s`` (arrays named as in :data:`TS_CSV`) atomically; rows after
    ``t_production_start`` are flagged as production.

    ``state``: a dict the caller keeps between calls on one series that only grows (the runner: ``load_series``
    keeps the rows of earlier chunks): when the file is still the one the last call wrote (inode, size and
    modification time), for the same production start, and ``s`` still has the last step written where it was,
    only the new rows are appended (one write; the same bytes as a rewrite, every row being formatted on its own).
    Otherwise -- no state yet (a new runner, e.g. after a resume), the production start set or changed, the file
    touched -- the file is rewritten atomically."""
    path = Path(path)
    n = len(s["t"])
    w = state if state is not None and state.get("path") == str(path) else {}
    if (w and w["t0"] == t_production_start and 0 < w["rows"] <= n and int(s["step"][w["rows"] - 1]) == w["last_step"]
            and _stat(path) == w["stat"]):
        buf = io.StringIO()
        np.savetxt(buf, _rows(s, t_production_start, w["rows"]), delimiter=",", fmt=_FMT)
        with open(path, "a") as fh:
            fh.write(buf.getvalue())
    else:
        header = ",".join(TS_CSV + [PRODUCTION])
        with atomic_path(path) as tmp:
            np.savetxt(tmp, _rows(s, t_production_start, 0), delimiter=",", header=header, comments="", fmt=_FMT)
    if state is not None:
        state.clear()
        if n:
            state.update(path=str(path), t0=t_production_start, rows=n, last_step=int(s["step"][-1]), stat=_stat(path))


def read_timeseries(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a ``timeseries.csv`` by their header names (float arrays; lines starting with '#' are
    comments; empty, 'nan' and 'None' cells read as nan). A row with a different number of cells than the
    header raises ValueError naming the file and line."""
    path = Path(path)
    with open(path, newline="") as fh:
        rows = [(i, r) for i, r in enumerate(csv.reader(ln for ln in fh if not ln.startswith("#")), 1) if r]
    if not rows:
        return {}
    head = [h.strip() for h in rows[0][1]]
    for i, r in rows[1:]:
        if len(r) != len(head):
            raise ValueError(f"{path}: line {i} has {len(r)} cells, the header {len(head)} ({head})")
    data = np.array([[float(v) if v.strip() not in ("", "nan", "None") else np.nan for v in r] for _, r in rows[1:]],
                    dtype=float).reshape(-1, len(head))
    return {h: data[:, i] for i, h in enumerate(head)}
