"""The file-format facts of a Couette run, defined once: sphere size and mass, atom types, dump columns.

The deck (:mod:`lammps_inputs.deck`) writes these dumps, :mod:`granpost` reads them by these names.
Units are dimensionless (docs/CONTRACTS.md): diameter ``d = 1``, particle density ``rho_p = 1``, so the
mass of a flowing sphere is its volume ``pi/6``.
"""
from __future__ import annotations

import math

SPHERE_DIAMETER = 1.0
SPHERE_VOLUME = math.pi / 6.0          # (pi/6) d^3
SPHERE_MASS = SPHERE_VOLUME            # rho_p = 1

# atom types: flowing spheres, glued spheres of the bottom wall, glued spheres of the top wall
TYPE_FLOW, TYPE_BOTTOM, TYPE_TOP = 1, 2, 3

# per-atom dump (``dump custom``): the deck writes these columns in this order; readers look them up by name
ATOM_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "fx", "fy", "fz")
# per-contact dump (``dump local`` of property/local + pair/local, renamed with ``colname``):
# ``dx = x_id1 - x_id2``, ``f`` the force on ``id1``
CONTACT_COLUMNS = ("id1", "id2", "type1", "type2", "dx", "dy", "dz", "fx", "fy", "fz")

# the top wall (its glued spheres and flat plane) moves at +V along x, the bottom one is at rest: V is the unit
TOP_WALL_VELOCITY = 1.0
