"""Helper for tests that measure two-body collisions in real LAMMPS: many small experiments (a flowing sphere and a
partner: another flowing sphere, a glued sphere, a flat wall) in one box, far apart on a lateral grid so they never
interact, all run at once with the project's own deck commands."""
from __future__ import annotations

import math

import numpy as np

from lammps_inputs.contact import property_commands

SPACING = 3.5    # lateral distance between experiments (> 2 diameters plus the largest approach gap)
GAP_STEPS = 3.0  # whole steps of free flight before the contact-onset step


def onset_gap(phase: float, dt: float, w0: float, gap0: float = GAP_STEPS) -> float:
    """Surface gap at t = 0 that puts the contact onset at ``phase`` (0..1) within step gap0 + 1 at approach w0."""
    return (gap0 + phase) * dt * w0


def run_collision_box(contact, H: float, experiments, deck_lines, nsteps: int, spacing: float = SPACING):
    """Place every experiment's atoms [(type, pos, vel), ...] at its own grid cell of the (p f p) box with walls
    at y = -1 and y = H + 1, give them the contact's properties and their velocities, issue ``deck_lines``
    (interactions, motion, extra fixes) and run ``nsteps``.

    Returns (ids, v): the LAMMPS atom ids of each experiment (in the order given) and the final velocities
    of all atoms, row id - 1."""
    from lammps_inputs import engine

    ncol = int(math.ceil(math.sqrt(len(experiments))))
    L = ncol * spacing
    lmp = engine.lammps()
    try:
        cmd = lmp.command
        for line in ["units lj", "atom_style sphere", "dimension 3", "boundary p f p", "newton off",
                     f"region box block 0 {L} -1.0 {H + 1.0} 0 {L} units box", "create_box 3 box",
                     "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes"]:
            cmd(line)
        ids, aid = [], 0
        for i, atoms in enumerate(experiments):
            off = np.array([(i % ncol + 0.5) * spacing, 0.0, (i // ncol + 0.5) * spacing])
            mine = []
            for typ, pos, _vel in atoms:
                p = np.asarray(pos, float) + off
                cmd(f"create_atoms {typ} single {float(p[0])!r} {float(p[1])!r} {float(p[2])!r} units box")
                aid += 1
                mine.append(aid)
            ids.append(mine)
        for line in property_commands(contact):
            cmd(line)
        for atoms, mine in zip(experiments, ids):
            for (_typ, _pos, vel), a in zip(atoms, mine):
                cmd(f"set atom {a} vx {float(vel[0])!r} vy {float(vel[1])!r} vz {float(vel[2])!r}")
        for line in deck_lines:
            if line.strip():
                cmd(line)
        cmd(f"run {nsteps}")
        v = np.array(lmp.gather_atoms("v", 1, 3)).reshape(aid, 3)   # ordered by id
    finally:
        lmp.close()
    return ids, v
