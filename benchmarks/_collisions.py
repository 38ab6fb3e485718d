"""Two-body collisions measured in real LAMMPS (used by tests/test_restitution.py, tests/test_physics_benchmarks.py
and benchmarks/dem_protocol.py): many small experiments (a flowing sphere and a partner: another flowing sphere, a
glued sphere, a flat wall) in one box, far apart on a lateral grid so they never interact, all run at once with the
project's own deck commands."""
from __future__ import annotations

import math

import numpy as np

from lammps_inputs.contact import interaction_commands, motion_commands, property_commands

SPACING = 3.5    # lateral distance between experiments (> 2 diameters plus the largest approach gap)
GAP_STEPS = 3.0  # whole steps of free flight before the contact-onset step
K = 12           # onset phases per collision kind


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


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def restitution_experiments(contact, top_velocity=1.0, H=6.0):
    """Normal restitution of every collision kind (flow-flow, flow-glued still and moving, flow-flat wall bottom and
    top) at K onset phases within a step, in one LAMMPS box of gap H: ({kind: measured e[K]}, phases[K])."""
    phases = (np.arange(K) + 0.5) / K
    dt = contact.dt
    w0 = 1.0                                   # normal approach speed
    gap0 = GAP_STEPS                           # whole steps of free flight before the onset step
    experiments = []                           # (kind, atoms [(type, pos, vel)], measure info)
    n_ff = _unit([1.0, 0.4, 0.7])              # flow-flow line of centres
    n_gb = _unit([0.3, 1.0, -0.2])             # from bottom glued centre to flowing centre
    n_gt = _unit([-0.25, -1.0, 0.35])          # from top glued centre to flowing centre
    drift = np.array([0.3, -0.1, 0.2])
    for k, ph in enumerate(phases):
        g = onset_gap(ph, dt, w0, gap0)        # gap at t = 0 (relative approach speed w0)
        # flow-flow
        c = np.array([0.0, 0.5 * H, 0.0])
        r = 0.5 * (1.0 + g)
        experiments.append(("flow", [(1, c - r * n_ff, drift + 0.5 * w0 * n_ff), (1, c + r * n_ff, drift - 0.5 * w0 * n_ff)],
                            {"n": n_ff, "V": np.zeros(3)}))
        # flow - still bottom glued sphere
        gb = np.array([0.0, -0.5, 0.0])
        experiments.append(("glued", [(2, gb, np.zeros(3)), (1, gb + (1.0 + g) * n_gb, -w0 * n_gb)],
                            {"n": n_gb, "V": np.zeros(3)}))
        # flow - moving top glued sphere (V e_x); flowing sphere moves with the wall plus -w0 n
        gt = np.array([0.0, H + 0.5, 0.0])
        Vt = np.array([top_velocity, 0.0, 0.0])
        experiments.append(("glued_moving", [(3, gt, Vt), (1, gt + (1.0 + g) * n_gt, Vt - w0 * n_gt)],
                            {"n": n_gt, "V": Vt}))
        # flow - bottom flat wall (y = -1), with a tangential velocity
        experiments.append(("wall", [(1, np.array([0.0, -0.5 + g, 0.0]), np.array([0.2, -w0, -0.1]))],
                            {"n": np.array([0.0, 1.0, 0.0]), "V": np.zeros(3)}))
        # flow - top flat wall (y = H + 1, shearing at V)
        experiments.append(("wall_top", [(1, np.array([0.0, H + 0.5 - g, 0.0]), np.array([0.7, w0, 0.1]))],
                            {"n": np.array([0.0, -1.0, 0.0]), "V": np.zeros(3)}))
    lines = interaction_commands(contact, H, top_velocity=top_velocity) + motion_commands(top_velocity)
    # long enough for the slowest (flow-glued, sqrt(2) t_c) collision to finish
    nsteps = int(gap0 + 2) + int(math.ceil(2.0 * math.sqrt(2.0) * contact.t_c / dt)) + 20
    ids, v = run_collision_box(contact, H, [atoms for _, atoms, _ in experiments], lines, nsteps)
    out: dict[str, list] = {}
    for i, (kind, atoms, info) in enumerate(experiments):
        n, V = info["n"], info["V"]
        if kind == "flow":
            a, b = ids[i]
            before = np.dot(atoms[1][2] - atoms[0][2], n)               # < 0 (approaching)
            after = np.dot(v[b - 1] - v[a - 1], n)
        else:
            b = ids[i][-1]
            before = np.dot(atoms[-1][2] - V, n)
            after = np.dot(v[b - 1] - V, n)
        out.setdefault(kind, []).append(-after / before)
    return {k: np.array(x) for k, x in out.items()}, phases
