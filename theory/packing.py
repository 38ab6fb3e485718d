"""Packing concentrations of hard spheres used throughout the model (thesis Sections 4.2.1, 4.3.1).

Defined once here and imported everywhere (theory, lammps_inputs, granpost, benchmarks); this module imports
nothing from the package, so :mod:`theory.kinetic` and :mod:`theory.materials` can both use it without
importing each other.
"""
from __future__ import annotations

__all__ = ["NU_RCP", "NU_FREEZE", "NU_M"]

#: random close packing concentration (Section 4.2.1); g0 of (4.28) and L* of (4.53) diverge there
NU_RCP = 0.636
#: freezing-point concentration: g~0,f of (4.30) and the switch of Torquato's g0 (4.27)
NU_FREEZE = 0.49
#: lower limit nu_m of the dense correction of the thesis's radial distribution function (4.29)
NU_M = 0.4
