"""Helpers for granpost tests: synthetic run directories in the real LAMMPS text-dump format."""
from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np

from granpost.dumpio import write_dump
from lammps_inputs.formats import ATOM_COLUMNS, CONTACT_COLUMNS

ATOM_FMT = ["%d", "%d"] + ["%.12g"] * 10
CONTACT_FMT = ["%d"] * 4 + ["%.12g"] * 6


def atoms_array(y, v=None, x=None, z=None, types=None, radius=0.5, f=None, ids=None, Lx=10.0, Lz=10.0, rng=None):
    n = len(y)
    rng = np.random.default_rng(0) if rng is None else rng
    a = np.zeros((n, 12))
    a[:, 0] = np.arange(1, n + 1) if ids is None else ids
    a[:, 1] = 1 if types is None else types
    a[:, 2] = rng.random(n) * Lx if x is None else x
    a[:, 3] = y
    a[:, 4] = rng.random(n) * Lz if z is None else z
    if v is not None:
        a[:, 5:8] = v
    a[:, 8] = radius
    if f is not None:
        a[:, 9:12] = f
    return a


def write_run(run_dir: Path, frames, H: float, Lx: float, Lz: float, dt: float = 1e-3, per_file: bool = True,
              scene_extra: dict | None = None, atom_columns=ATOM_COLUMNS) -> Path:
    """frames: list of (timestep, atoms (n,12), contacts (m,10)). Writes scene.json and gz dumps."""
    run_dir = Path(run_dir)
    (run_dir / "dump").mkdir(parents=True, exist_ok=True)
    box = [(0.0, Lx), (-1.0, H + 1.0), (0.0, Lz)]
    scene = {"H": H, "Lx": Lx, "Lz": Lz, "dt": dt, "lammps_version": "synthetic"}
    scene.update(scene_extra or {})
    (run_dir / "scene.json").write_text(json.dumps(scene))
    if per_file:
        for ts, a, c in frames:
            with gzip.open(run_dir / "dump" / f"atoms.{ts}.gz", "wb") as fh:
                write_dump(fh, ts, box, atom_columns, a[:, : len(atom_columns)], fmt=ATOM_FMT[: len(atom_columns)])
            with gzip.open(run_dir / "dump" / f"contacts.{ts}.gz", "wb") as fh:
                write_dump(fh, ts, box, CONTACT_COLUMNS, c, local=True, fmt=CONTACT_FMT)
    else:
        with gzip.open(run_dir / "dump" / "atoms.0.gz", "wb") as fa, \
                gzip.open(run_dir / "dump" / "contacts.0.gz", "wb") as fc:
            for ts, a, c in frames:
                write_dump(fa, ts, box, atom_columns, a[:, : len(atom_columns)], fmt=ATOM_FMT[: len(atom_columns)])
                write_dump(fc, ts, box, CONTACT_COLUMNS, c, local=True, fmt=CONTACT_FMT)
    return run_dir


def no_contacts():
    return np.zeros((0, 10))
