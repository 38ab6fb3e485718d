"""Shared pieces of the DEM benchmarks: the thesis scene's density and psi parsing."""
from __future__ import annotations

from pathlib import Path

from lammps_inputs.cases import parse_psi  # noqa: E402,F401  (the workflow's parser: 'pi/5', '2*pi/7' or rad)


def density(psi: float, scale: float) -> dict:
    """N = 3132 in the full thesis box; a reduced box keeps the full scene's realized nu_bar (the lattice fit
    changes the reduced box's area by up to ~20 %, so scaling N would change the concentration)."""
    if scale == 1.0:
        return {"N": 3132}
    from lammps_inputs.geometry import build_geometry

    return {"nu_bar": float(build_geometry(psi, 18.0, 20.0, 10.0, N=3132).nu_bar)}
