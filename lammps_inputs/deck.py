"""The LAMMPS deck and data file of a Couette scene.

``in.couette`` is a plain, commented LAMMPS input.  Run by hand in the run directory it starts from
``data.couette`` and runs ``nsteps`` steps (``lmp -in in.couette``); the runner drives the very same
file chunk by chunk through index variables given on the command line::

    lmp -in in.couette -var chunk K -var prev K-1 -var nsteps N -var dump_every D

Every chunk writes ``restart/rst.K`` at its end and its own output files:

``chunks/ts.K.txt``      fix ave/time, one row per sample interval (``sample_every`` steps): the force
                         of the flow on each wall (glued spheres and flat plane separately), averaged
                         over the interval (sampled every ``force_every`` ~ nc/5 steps, i.e. about five
                         times per contact duration: unbiased, and ~30 % cheaper than every step), and the flow-group temperature (LAMMPS
                         units: m <v^2>/3, about the *global* mean; reference only).
``chunks/slices.K.txt``  fix ave/chunk, instantaneous per-slice count, mean velocity and mean |v|^2 of
                         the flowing spheres at the end of each sample interval.  The runner builds the
                         local temperature field from it: ``T(y) = (<|v|^2> - |<v>|^2)/3`` per slice, and
                         the space average ``T_mean = sum_s n_s T_s / N`` (mass-weighted mean of the local
                         field = fluctuation energy about the *local* mean velocity, per sphere).
``dump/atoms.*.gz``, ``dump/contacts.*.gz``  only when ``dump_every > 0`` (production), at the same
                         timesteps (multiples of ``dump_every``, after the chunk's first step).

Atom types: 1 flowing, 2 bottom glued, 3 top glued; all of diameter 1.  Glued spheres are moved
kinematically (``fix move``, never integrated): the top ones at ``V = 1`` along x, the bottom ones at rest.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .formats import ATOM_COLUMNS, CONTACT_COLUMNS, TOP_WALL_VELOCITY, TYPE_BOTTOM, TYPE_FLOW, TYPE_TOP

# fix ave/time columns (after the step), in this order
TS_COLUMNS = ["bot_glued_fx", "bot_glued_fy", "top_glued_fx", "top_glued_fy",
              "bot_flat_fx", "bot_flat_fy", "top_flat_fx", "top_flat_fy", "T_flow_lmp"]
SLICE_COLUMNS = ["chunk", "coord", "count", "vx", "vy", "vz", "v2", "y", "yy", "yvx", "yvy", "yvz"]
# fix ave/time (mode vector) of compute stress/mop/profile across y planes: row, plane height, then the
# momentum flux through the plane (LAMMPS pressure sign: compression positive), kinetic and configurational
MOP_COLUMNS = ["row", "coord", "kin_xy", "kin_yy", "kin_zy", "conf_xy", "conf_yy", "conf_zy"]
# fix ave/chunk of the per-atom virial (compute stress/atom ... virial: minus the pair virial, units stress x volume),
# summed per slice (norm none), sampled every force_every steps and averaged over each sample interval; with the
# per-slice velocity moments for the kinetic part
VIRIAL_COLUMNS = ["chunk", "coord", "count", "wyy", "wxy", "vxvy", "vyvy"]


def write_data(path, geom, glued_density: float, top_velocity: float = 1.0, omega_flow=None) -> dict:
    """Write ``data.couette`` (atom_style sphere: id type diameter density x y z; plus Velocities).

    Flowing spheres get density 1 (mass pi/6) and the geometry's initial velocities (angular velocities
    ``omega_flow``, default 0); glued spheres get ``glued_density`` and the velocity of their wall.  Returns counts
    and the id ranges per type.
    """
    pf = np.asarray(geom.pos_flow, dtype=float).reshape(-1, 3)
    vf = np.asarray(geom.vel_flow, dtype=float).reshape(-1, 3)
    pb = np.asarray(geom.pos_bottom, dtype=float).reshape(-1, 3)
    pt = np.asarray(geom.pos_top, dtype=float).reshape(-1, 3)
    if vf.shape != pf.shape:
        raise ValueError(f"geometry: vel_flow {vf.shape} does not match pos_flow {pf.shape}")
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = _box(geom)
    pos = np.vstack([pf, pb, pt])
    n = len(pos)
    types = np.concatenate([np.full(len(pf), TYPE_FLOW), np.full(len(pb), TYPE_BOTTOM),
                            np.full(len(pt), TYPE_TOP)])
    dens = np.where(types == TYPE_FLOW, 1.0, float(glued_density))
    vel = np.zeros((n, 3))
    vel[: len(pf)] = vf
    vel[types == TYPE_TOP, 0] = top_velocity
    ids = np.arange(1, n + 1)
    om = np.zeros((n, 3))
    if omega_flow is not None:
        om[: len(pf)] = np.asarray(omega_flow, dtype=float).reshape(-1, 3)
    lines = [f"LAMMPS data file: granular Couette scene (lammps_inputs.deck), {len(pf)} flowing + "
             f"{len(pb)} bottom glued + {len(pt)} top glued spheres", "",
             f"{n} atoms", "3 atom types", "",
             f"{xlo:.16g} {xhi:.16g} xlo xhi", f"{ylo:.16g} {yhi:.16g} ylo yhi",
             f"{zlo:.16g} {zhi:.16g} zlo zhi", "", "Atoms # sphere", ""]
    body = np.column_stack([ids, types, np.ones(n), dens, pos])
    lines += [f"{int(r[0])} {int(r[1])} 1 {r[3]:.17g} {r[4]:.17g} {r[5]:.17g} {r[6]:.17g}" for r in body]
    lines += ["", "Velocities", ""]
    lines += [f"{i} {v[0]:.17g} {v[1]:.17g} {v[2]:.17g} {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}"
              for i, v, w in zip(ids, vel, om)]
    Path(path).write_text("\n".join(lines) + "\n")
    return {"n_atoms": int(n), "n_flow": int(len(pf)), "n_bottom": int(len(pb)), "n_top": int(len(pt)),
            "ids_flow": [1, int(len(pf))], "ids_bottom": [int(len(pf)) + 1, int(len(pf) + len(pb))],
            "ids_top": [int(len(pf) + len(pb)) + 1, int(n)]}


def _box(geom):
    box = geom.box
    if isinstance(box, dict):
        return ((box["xlo"], box["xhi"]), (box["ylo"], box["yhi"]), (box["zlo"], box["zhi"]))
    b = np.asarray(box, dtype=float)
    if b.shape == (3, 2):
        return tuple((float(lo), float(hi)) for lo, hi in b)
    if b.shape == (6,):
        return ((b[0], b[1]), (b[2], b[3]), (b[4], b[5]))
    raise ValueError(f"geometry.box has an unknown layout: {box!r}")


_WALLFIX = re.compile(r"^\s*fix\s+(\S+)\s+(\S+)\s+wall/gran\b(.*)$")


def flat_wall_fixes(interaction_lines: list[str], H: float) -> tuple[list[str], dict]:
    """Return the interaction lines with ``contacts`` added to each ``fix wall/gran`` and a map
    {"bottom": fix_id, "top": fix_id} found from their ``yplane`` arguments (lo plane = bottom)."""
    out, ids = [], {}
    for line in interaction_lines:
        m = _WALLFIX.match(line)
        if m:
            fid, rest = m.group(1), m.group(3)
            yp = re.search(r"yplane\s+(\S+)\s+(\S+)", rest)
            if yp is None:
                raise ValueError(f"flat wall fix without yplane: {line!r}")
            lo, hi = yp.group(1), yp.group(2)
            if lo != "NULL" and hi != "NULL":
                raise ValueError(f"one fix wall/gran per wall is required (shear moves both planes): {line!r}")
            side = "bottom" if lo != "NULL" else "top"
            if side in ids:
                raise ValueError(f"two flat-wall fixes for the {side} wall")
            ids[side] = fid
            if not re.search(r"\bcontacts\b", rest):
                line = line.rstrip() + " contacts"
        out.append(line)
    return out, ids


def deck_text(*, interaction_lines: list[str], H: float, box, n_slices: int, sample_every: int,
              default_nsteps: int, dt: float, wall_area: float, header: str = "", force_every: int = 1) -> str:
    """The text of ``in.couette`` (see the module docstring for the variables and outputs)."""
    if sample_every % force_every:
        raise ValueError(f"sample_every = {sample_every} must be a multiple of force_every = {force_every}")
    lines_int, wall_ids = flat_wall_fixes(interaction_lines, H)
    return (_deck_start(header, default_nsteps, sample_every) + "\n".join(lines_int) + "\n"
            + _deck_motion_and_forces(dt, wall_ids, force_every, sample_every, wall_area)
            + _deck_local_fields(H, n_slices, force_every, sample_every) + _deck_dumps() + _deck_run(sample_every))


def _deck_start(header: str, default_nsteps: int, sample_every: int) -> str:
    """Variables, units, atom style and the start from data.couette or the previous chunk's restart."""
    return f"""# in.couette -- granular Couette flow (lammps_inputs.deck); dimensionless: d = 1, rho_p = 1, V = 1.
{header}
# Run by hand in this folder:  lmp -in in.couette   (starts from data.couette, runs ${{nsteps}} steps).
# The runner passes: -var chunk K -var prev K-1 -var nsteps N -var dump_every D  (prev < 0: from data.couette)
variable chunk      index 0
variable prev       index -1
variable nsteps     index {int(default_nsteps)}
variable dump_every index 0
variable sample     equal {int(sample_every)}

units           lj
atom_style      sphere
dimension       3
boundary        p f p
newton          off
comm_modify     vel yes
atom_modify     map array
shell           mkdir restart chunks dump
if "${{prev}} < 0" then "read_data data.couette" else "read_restart restart/rst.${{prev}}"

# ---- interactions (lammps_inputs.contact): pair style, exclusions, time step, flat walls, groups
"""


def _flat_wall_forces(wall_ids: dict) -> tuple[str, str, str, str]:
    """Commands summing the flat-wall forces of each wall (or a zero variable) and their fix ave/time inputs."""
    out = []
    for side, cid in (("bottom", "fwb"), ("top", "fwt")):
        if wall_ids.get(side):
            out += [f"compute {cid} flow reduce sum f_{wall_ids[side]}[2] f_{wall_ids[side]}[3]", f"c_{cid}[1] c_{cid}[2]"]
        else:
            out += ["variable zero equal 0.0", "v_zero v_zero"]
    return tuple(out)


def _deck_motion_and_forces(dt, wall_ids, force_every, sample_every, wall_area) -> str:
    """Neighbour lists, integration and kinematic walls, and the sampled wall forces (fix ave/time)."""
    flat_b, fb, flat_t, ft = _flat_wall_forces(wall_ids)
    flat_notes = ("# flat-wall forces: per-atom 'contacts' array of fix wall/gran (columns 2-4 = force on the"
                  " sphere from the plane);\n# the force on the wall is minus it (the runner flips the sign).")
    return f"""
neighbor        0.15 bin
neigh_modify    delay 0 every 1 check yes
# time step dt = {dt:.17g} (set with the interactions above)

# ---- motion: flowing spheres integrated, glued spheres moved kinematically (never integrated)
fix             integrate flow nve/sphere
fix             movebottom bottom move linear 0.0 0.0 0.0 units box
fix             movetop top move linear {TOP_WALL_VELOCITY!r} 0.0 0.0 units box

# ---- wall forces: force of the flow on the glued spheres (only flow-glued pairs interact)
compute         fgb bottom reduce sum fx fy
compute         fgt top reduce sum fx fy
{flat_notes}
{flat_b}
{flat_t}
compute         Tflow flow temp
# sampled every {int(force_every)} steps (about 5 samples per contact duration), averaged over each sample interval
fix             wallforce all ave/time {int(force_every)} {int(sample_every) // int(force_every)} ${{sample}} c_fgb[1] c_fgb[2] c_fgt[1] c_fgt[2] {fb} {ft} c_Tflow file chunks/ts.${{chunk}}.txt format " %.12g"
# wall area (Lx Lz) = {wall_area:.17g}

"""


def _deck_local_fields(H: float, n_slices: int, force_every: int, sample_every: int) -> str:
    """Instantaneous per-slice count, mean velocity, mean |v|^2 and height moments of the flowing spheres, and the
    per-slice virial sums (fix ave/chunk)."""
    ylo_s, yhi_s = -0.5, H + 0.5            # slices cover every reachable flowing-sphere centre
    width = (yhi_s - ylo_s) / n_slices
    return f"""# ---- local fields: {n_slices} slices of width {width:.6g} over y in [{ylo_s:g}, {yhi_s:g}], instantaneous
compute         slab flow chunk/atom bin/1d y {ylo_s:.17g} {width:.17g} bound y {ylo_s:.17g} {yhi_s:.17g} units box discard no
variable        v2 atom vx*vx+vy*vy+vz*vz
# height moments (y, y^2, y v): the runner removes the within-slice shear variance from T (runner.slice_temperature)
variable        ypos atom y
variable        yy atom y*y
variable        yvx atom y*vx
variable        yvy atom y*vy
variable        yvz atom y*vz
fix             slices flow ave/chunk ${{sample}} 1 ${{sample}} slab vx vy vz v_v2 v_ypos v_yy v_yvx v_yvy v_yvz norm sample file chunks/slices.${{chunk}}.txt format " %.12g"
{virial_profile_lines(force_every, sample_every)}

"""


# the contact dump: its first four columns from compute property/local, the rest from compute pair/local
_PROPERTY_LOCAL = ("patom1", "patom2", "ptype1", "ptype2")


def _deck_dumps() -> str:
    """Production dumps (dump_every > 0): all atoms and all contacts at the same timesteps, columns named as in
    :mod:`lammps_inputs.formats`."""
    n_prop = len(_PROPERTY_LOCAL)
    pair_local = CONTACT_COLUMNS[n_prop:]
    refs = [f"c_cpl[{i}]" for i in range(1, n_prop + 1)] + [f"c_cpf[{i}]" for i in range(1, len(pair_local) + 1)]
    colnames = " ".join(f"colname {i} {name}" for i, name in enumerate(CONTACT_COLUMNS, 1))
    return f"""# ---- production dumps (dump_every > 0): all atoms and all contacts at the same timesteps
variable        first equal step+1
compute         cpl all property/local {' '.join(_PROPERTY_LOCAL)} cutoff radius
compute         cpf all pair/local {' '.join(pair_local)} cutoff radius
if "${{dump_every}} > 0" then &
  "dump atoms all custom/gz ${{dump_every}} dump/atoms.*.gz {' '.join(ATOM_COLUMNS)}" &
  "dump_modify atoms sort id pbc yes delay ${{first}} format float %.10g" &
  "dump contacts all local/gz ${{dump_every}} dump/contacts.*.gz {' '.join(refs)}" &
  "dump_modify contacts delay ${{first}} format float %.10g {colnames}"

"""


def _deck_run(sample_every: int) -> str:
    return f"""thermo_style    custom step time c_Tflow c_fgt[1] c_fgt[2] cpu spcpu
thermo          {max(int(sample_every) * 10, 1)}
thermo_modify   norm no lost error

run             ${{nsteps}}
write_restart   restart/rst.${{chunk}}
"""


def stress_profile_lines(ylo: float, width: float, mop_every: int, sample_every: int) -> str:
    """Method-of-planes stress (Todd et al. 1995) on the slice boundaries every ``mop_every`` steps, averaged over
    each sample interval into ``chunks/mop.K.txt`` (columns ``MOP_COLUMNS``).  Not in the default deck (only
    benchmarks/dem_stress_mop.py adds it): one evaluation loops over every pair for every plane, every 10 steps it
    cost twice the whole time stepping (thesis scene, 21 planes), once per sample interval (~200 steps) ~+18 %, and
    its kinetic part (momentum of the spheres crossing a plane within ONE step) is so noisy when sampled that
    rarely that the per-plane errors were 14 % (sigma_yy) and 140 % (sigma_xy) against 2 % and 4 % for the
    per-atom virial summed per slice every force_every steps (``virial_profile_lines``)."""
    if sample_every % mop_every:
        raise ValueError(f"sample_every = {sample_every} must be a multiple of mop_every = {mop_every}")
    return (f"# ---- stresses across the slice boundaries (method of planes, all pairs incl. flow-glued), averaged in LAMMPS\n"
            f"compute         mop all stress/mop/profile y {ylo:.17g} {width:.17g} kin conf\n"
            f"fix             mopave all ave/time {int(mop_every)} {int(sample_every) // int(mop_every)} ${{sample}} "
            f"c_mop[*] mode vector file chunks/mop.${{chunk}}.txt format \" %.12g\"")


def virial_profile_lines(force_every: int, sample_every: int) -> str:
    """Per-slice sums of the per-atom pair virial of the flowing spheres (each contact's virial split half to each
    sphere, point kernel) and the moments v_x v_y, v_y v_y, every ``force_every`` steps (like the wall forces: five
    times per contact duration), averaged over each sample interval: ``chunks/virial.K.txt`` (``VIRIAL_COLUMNS``).
    The stress of slice k: ``sigma_yy = -(sum w_yy)/V_k + (kinetic)``, ``sigma_xy = +(sum w_xy)/V_k - (kinetic)``
    (runner.virial_stress)."""
    return (f"# ---- per-atom pair virial summed per slice (every {int(force_every)} steps), for the slice stresses\n"
            f"compute         pvir flow stress/atom NULL virial\n"
            f"variable        vxvy atom vx*vy\n"
            f"variable        vyvy atom vy*vy\n"
            f"fix             virial flow ave/chunk {int(force_every)} {int(sample_every) // int(force_every)} ${{sample}} "
            f"slab c_pvir[2] c_pvir[4] v_vxvy v_vyvy norm none file chunks/virial.${{chunk}}.txt format \" %.12g\"")


def slice_centres(H: float, n_slices: int) -> np.ndarray:
    ylo_s, yhi_s = -0.5, H + 0.5
    w = (yhi_s - ylo_s) / n_slices
    return ylo_s + w * (np.arange(n_slices) + 0.5)


def default_n_slices(H: float) -> int:
    """Slices of about one diameter over [-0.5, H + 0.5]."""
    return max(4, int(round(H + 1.0)))


def sample_steps(dt: float, sample_time: float, multiple_of: int = 1) -> int:
    n = max(1, int(math.ceil(sample_time / dt - 1e-9)))
    return int(math.ceil(n / multiple_of)) * multiple_of
