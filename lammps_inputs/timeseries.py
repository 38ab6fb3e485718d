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
from pathlib import Path

import numpy as np

from theory.io import atomic_path

TS_CSV = ["t", "step", "T_mean", "T_flow", "bot_fx", "bot_fy", "top_fx", "top_fy",
          "tau_bottom", "tau_top", "sigma_bottom", "sigma_top", "bot_flat_fy", "top_flat_fy", "T_global", "E_flow"]
PRODUCTION = "production"


def write_timeseries(path: Path, s: dict, t_production_start: float | None):
    """Write the series ``s`` (arrays named as in :data:`TS_CSV`) atomically; rows after
    ``t_production_start`` are flagged as production."""
    phase = np.zeros(len(s["t"]), dtype=int) if t_production_start is None else (s["t"] > t_production_start + 1e-12).astype(int)
    cols = [s[k] for k in TS_CSV] + [phase]
    arr = np.column_stack(cols)
    header = ",".join(TS_CSV + [PRODUCTION])
    with atomic_path(path) as tmp:
        np.savetxt(tmp, arr, delimiter=",", header=header, comments="",
                   fmt=["%.8g", "%d"] + ["%.8g"] * (len(TS_CSV) - 2) + ["%d"])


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
