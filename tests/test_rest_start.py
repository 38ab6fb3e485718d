"""benchmarks/rest_start.py --run --wall: the rest-start scene with disordered glued layers (no LAMMPS run).

A small box (requested 5 x 4, H = 18, pi/5): the scene is made from ``rest_params`` as ``--run`` makes it; checked on
the files the scene generator wrote: the wall is disordered (not the lattice), no glued or flowing sphere overlaps,
the realized nu_bar is the full scene's (benchmarks._scenes.density) to half a sphere, the flat walls are in the
deck, and a folder holding another wall or seed is refused before any LAMMPS starts.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from benchmarks import rest_start
from benchmarks._scenes import density
from lammps_inputs import scene
from lammps_inputs.formats import SPHERE_VOLUME


def _atoms(data_file):
    """Rows (id, type, x, y, z) of the LAMMPS data file's Atoms section (atom style sphere: id type d rho x y z)."""
    lines = data_file.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("Atoms"))
    rows = []
    for ln in lines[i + 2:]:
        if not ln.strip():
            break
        f = ln.split()
        rows.append((int(f[0]), int(f[1]), float(f[4]), float(f[5]), float(f[6])))
    return np.array(rows)


def _wrap(p, box):
    """Positions wrapped into [0, box) (a bare ``%`` can round up to ``box``, which cKDTree refuses)."""
    q = np.mod(p, box)
    return np.where(q >= box, q - box, q)


def test_disordered_rest_scene(tmp_path):
    out = tmp_path / "rest_dis"
    p = rest_start.rest_params(0.7, 5.0, 4.0, 300.0, kn=713.0, wall="disordered", seed=2)
    sc = scene.make_scene(p, out)
    assert sc["wall"] == "disordered" and sc["seed"] == 2 and sc["init"] == "rest"
    assert sc["flat_walls"]["needed"]                          # random holes: the flat walls stay
    assert "wall/gran" in (out / "in.couette").read_text()
    # nu_bar: the full thesis scene's, realized to half a sphere in this box's accessible volume
    g = sc["geometry"]
    target = density(math.pi / 5, 20.0 / 200.0)["nu_bar"]
    assert abs(sc["nu_bar"] - target) <= 0.5 * SPHERE_VOLUME / g["accessible_volume"] + 1e-12
    assert sc["nu_bar"] == pytest.approx(sc["N"] * SPHERE_VOLUME / g["accessible_volume"], rel=1e-12)
    # the pocket depth is the disordered layers' own, deeper than the lattice's 0.1033
    assert g["pocket_depth"] > 0.104
    a = _atoms(out / "data.couette")
    Lx, Lz = g["Lx"], g["Lz"]
    glued = a[a[:, 1] != 1]
    assert len(glued) == sc["n_glued_bottom"] + sc["n_glued_top"]
    bottom = glued[np.isclose(glued[:, 3], -0.5)][:, [2, 4]]
    # not the lattice: nearest-neighbour distances scatter (all equal to s = 1.1756 on the lattice)
    bottom = _wrap(bottom, np.array([Lx, Lz]))
    d, _ = cKDTree(bottom, boxsize=[Lx, Lz]).query(bottom, k=2)
    assert d[:, 1].min() >= 1.0 - 1e-9 and d[:, 1].std() > 0.02
    # no overlap anywhere (3-D, periodic in x and z)
    xyz = _wrap(a[:, 2:5] + [0.0, 100.0, 0.0], np.array([Lx, 1e9, Lz]))
    dd, _ = cKDTree(xyz, boxsize=[Lx, 1e9, Lz]).query(xyz, k=2)
    assert dd[:, 1].min() >= 1.0 - 1e-6
    # a folder of another wall (or seed) is refused before the runner starts
    with pytest.raises(ValueError, match="disordered"):
        rest_start.run_rest(out, 0.7, 5.0, 4.0, 300.0, 713.0, wall="hex", seed=2)
    with pytest.raises(ValueError, match="seed"):
        rest_start.run_rest(out, 0.7, 5.0, 4.0, 300.0, 713.0, wall="disordered", seed=1)
    assert not (out / "chunks").exists() or not any((out / "chunks").iterdir())
    assert json.loads((out / "scene.json").read_text())["wall"] == "disordered"
