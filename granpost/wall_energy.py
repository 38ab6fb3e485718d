"""Energy balance at the bumpy walls of a Couette run, from its production dumps (thesis (6.17)-(6.19)).

Per production frame and per wall, the contacts of the flowing spheres with that wall (its glued spheres and,
where the scene has them, its flat plane) are recomputed exactly as LAMMPS applied them (frictionless
``gran/hooke``, the velocities of :func:`granpost.fields.applied_velocities`).  With ``F`` the force of the wall
on a flowing sphere, ``v`` the sphere's velocity, ``V_w`` the wall's and ``n`` the contact normal:

* ``D``   = sum of ``m_eff gamma_n ((v - V_w).n)^2`` / A: the rate of collisional dissipation in wall
  contacts per unit wall area (the dashpot power; flat planes: ``m gamma_n_wall v_y^2``);
* ``P``   = sum of ``F.(v - V_w)`` / A: the power the wall delivers to the flow in the wall's frame.  Per
  contact ``F.(v - V_w) = -(dashpot power) - d(spring energy)/dt``, so over a steady run ``<P> = -<D>``
  (a check of the two estimators);
* ``M``   = sum of ``F.(u(y_c) - V_w)`` / A, ``u(y_c)`` the mean velocity at the sphere's centre height
  (centre-binned over all flowing spheres and frames): the part of ``P`` carried by the mean motion;
  ``P - M`` = sum of ``F.(v - u(y_c))`` / A is the work of the wall forces on the velocity fluctuations, the
  microscopic fluctuation-energy flux into the flow; ``u_eff = -M/tau`` the force-weighted slip it implies;
* ``tau``, ``sigma``: the shear and normal stress the wall exerts (snapshot sums; the run's time series
  gives the same with far less noise, :mod:`granpost.profile`);
* ``Gamma``: the flow-flow dashpot power per wall area (the bulk dissipation); in a steady state the
  top wall's work ``tau V`` equals ``D_bottom + D_top + Gamma``.

The thesis's wall flux is ``q_w = tau u_w - D`` (6.19): the slip work minus the wall dissipation; with
``<P> = -<D>`` it is ``<P> + tau u_w``, i.e. ``P`` minus the mean-motion part ``-tau u_w``.  Each column is a
frame series; errors are Flyvbjerg-Petersen block errors (:mod:`granpost.blocking`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lammps_inputs.formats import TYPE_BOTTOM, TYPE_FLOW, TYPE_TOP

from .blocking import StreamingBlocker
from .fields import Atoms, Contacts, CouetteProfile, CouetteTrajectory, applied_velocities, hooke_contact_forces
from .profile import read_run_inputs

WALLS = ("bottom", "top")
#: the flat planes of fix wall/gran lie one diameter beyond the wall planes (lammps_inputs.contact)
FLAT_PLANE_OFFSET = 1.0
#: per-frame columns per wall, then the bulk dissipation
WALL_COLUMNS = ("D_glued", "D_flat", "P", "M", "Fx", "Fy", "n_contacts")
BIN_WIDTH = 0.05  # centre bins of the mean-velocity profile u(y) used for M


@dataclass
class FrameWallContacts:
    """One frame's wall contacts, per wall: centre height, force on the sphere, sphere and wall velocity,
    dashpot power; plus the bulk (flow-flow) dashpot power."""

    y: dict = field(default_factory=dict)
    F: dict = field(default_factory=dict)
    v: dict = field(default_factory=dict)
    Vw: dict = field(default_factory=dict)
    diss: dict = field(default_factory=dict)
    flat_diss: dict = field(default_factory=dict)
    flat_P: dict = field(default_factory=dict)
    flat_F: dict = field(default_factory=dict)
    bulk_diss: float = 0.0


def pair_contacts(atoms: Atoms, fc, hooke: dict, where: str):
    """Rows, branch vectors, recomputed forces (on id1) and dashpot powers of one frame's touching pairs."""
    con = Contacts.from_frame(fc)
    key = np.minimum(con.id1, con.id2) * (int(atoms.id.max()) + 1) + np.maximum(con.id1, con.id2)
    _, first = np.unique(key, return_index=True)
    con = con.take(np.sort(first))
    r1, r2 = CouetteProfile._contact_rows(atoms, con, fc, where)
    l = CouetteProfile._branch_vectors(atoms, con, r1, r2, fc.box, fc)
    f = hooke_contact_forces(atoms, r1, r2, l, **hooke)
    vh, m_at = applied_velocities(atoms, hooke["dt"], hooke["mass"], hooke["integrated"])
    r = np.sqrt((l * l).sum(axis=1))
    touching = r < atoms.radius[r1] + atoms.radius[r2]
    vn = ((vh[r1] - vh[r2]) * l).sum(axis=1) / r
    meff = m_at[r1] * m_at[r2] / (m_at[r1] + m_at[r2])
    diss = np.where(touching, meff * hooke["gamma_n"] * vn * vn, 0.0)
    return r1, r2, f, diss, vh, m_at


def flat_wall_contacts(atoms: Atoms, vh, m_at, hooke: dict, gamma_wall: float, H: float, wall: str):
    """Force on, dashpot power of, and power into the flowing spheres touching one flat plane (fix wall/gran
    hooke: ``F_n = k_n delta - m gamma_n_wall v_n``, ``m_eff`` = the sphere's mass)."""
    flow = atoms.type == TYPE_FLOW
    y, R = atoms.pos[:, 1], atoms.radius
    if wall == "bottom":
        delta, nrm = R - (y + FLAT_PLANE_OFFSET), 1.0
    else:
        delta, nrm = R - (H + FLAT_PLANE_OFFSET - y), -1.0
    hit = flow & (delta > 0)
    vn = nrm * vh[hit, 1]
    Fy = nrm * (hooke["kn"] * delta[hit] - m_at[hit] * gamma_wall * vn)
    diss = float((m_at[hit] * gamma_wall * vn * vn).sum())
    P = float((Fy * vh[hit, 1]).sum())  # frictionless plane: no x force, so the plane's V_w drops out
    return diss, P, float(Fy.sum())


def frame_wall_contacts(fa, fc, hooke: dict, H: float, gamma_wall: float | None) -> FrameWallContacts:
    """The wall contacts of one production frame (see the module docstring)."""
    atoms = Atoms.from_frame(fa)
    where = f"{fa.path}: frame {fa.index}"
    r1, r2, f, diss, vh, m_at = pair_contacts(atoms, fc, hooke, where)
    t1, t2 = atoms.type[r1], atoms.type[r2]
    out = FrameWallContacts()
    out.bulk_diss = float(diss[(t1 == TYPE_FLOW) & (t2 == TYPE_FLOW)].sum())
    for wall, tw in zip(WALLS, (TYPE_BOTTOM, TYPE_TOP)):
        a = (t1 == TYPE_FLOW) & (t2 == tw)  # id1 flowing: f is the force on it
        b = (t2 == TYPE_FLOW) & (t1 == tw)
        rp = np.concatenate([r1[a], r2[b]])
        rw = np.concatenate([r2[a], r1[b]])
        out.F[wall] = np.concatenate([f[a], -f[b]])
        out.y[wall], out.v[wall], out.Vw[wall] = atoms.pos[rp, 1], vh[rp], vh[rw]
        out.diss[wall] = np.concatenate([diss[a], diss[b]])
        if gamma_wall is None:
            out.flat_diss[wall], out.flat_P[wall], out.flat_F[wall] = 0.0, 0.0, 0.0
        else:
            out.flat_diss[wall], out.flat_P[wall], out.flat_F[wall] = flat_wall_contacts(
                atoms, vh, m_at, hooke, gamma_wall, H, wall)
    return out


class MeanVelocityBins:
    """Centre-binned mean velocity of the flowing spheres over all frames, ``u(y)`` for the split of ``P``."""

    def __init__(self, H: float, width: float = BIN_WIDTH):
        self.lo = -FLAT_PLANE_OFFSET
        self.n = int(np.ceil((H + 2 * FLAT_PLANE_OFFSET) / width))
        self.width = width
        self.count = np.zeros(self.n)
        self.sv = np.zeros((self.n, 3))

    def _bin(self, y):
        return np.clip(((np.asarray(y) - self.lo) / self.width).astype(int), 0, self.n - 1)

    def push(self, fa) -> None:
        atoms = Atoms.from_frame(fa)
        flow = atoms.type == TYPE_FLOW
        k = self._bin(atoms.pos[flow, 1])
        self.count += np.bincount(k, minlength=self.n)
        for ax in range(3):
            self.sv[:, ax] += np.bincount(k, atoms.vel[flow, ax], minlength=self.n)

    def __call__(self, y) -> np.ndarray:
        u = self.sv / np.maximum(self.count, 1)[:, None]
        return u[self._bin(y)]


def wall_frame_series(run_dir) -> tuple[np.ndarray, dict]:
    """Per production frame: ``WALL_COLUMNS`` for each wall (per unit wall area), then ``Gamma``."""
    ri = read_run_inputs(run_dir)
    if ri.hooke is None:
        raise ValueError(f"{run_dir}: scene.json has no frictionless gran/hooke contact record")
    flat = (ri.scene.get("flat_walls") or {}).get("needed", False)
    gamma_wall = float(ri.scene["contact"]["gamma_n_wall"]) if flat else None
    traj = CouetteTrajectory(ri.atoms, ri.contacts, window=ri.window, dt=ri.dt)
    ubins = MeanVelocityBins(ri.H)
    frames, area = [], None
    for fa, fc in traj:
        ubins.push(fa)
        frames.append(frame_wall_contacts(fa, fc, ri.hooke, ri.H, gamma_wall))
        area = (fa.box[0, 1] - fa.box[0, 0]) * (fa.box[2, 1] - fa.box[2, 0])
    if not frames:
        raise ValueError(f"{run_dir}: no production frames in the dumps")
    rows = []
    for fw in frames:
        row = []
        for wall in WALLS:
            F, v, Vw = fw.F[wall], fw.v[wall], fw.Vw[wall]
            M = (F * (ubins(fw.y[wall]) - Vw)).sum()
            P = (F * (v - Vw)).sum() + fw.flat_P[wall]
            row += [fw.diss[wall].sum(), fw.flat_diss[wall], P, M, F[:, 0].sum(), F[:, 1].sum() + fw.flat_F[wall],
                    F.shape[0]]
        row.append(fw.bulk_diss)
        rows.append(row)
    S = np.asarray(rows, float)
    per_area = np.ones(S.shape[1], bool)
    per_area[[w * len(WALL_COLUMNS) + WALL_COLUMNS.index("n_contacts") for w in range(2)]] = False
    S[:, per_area] /= area  # contact counts stay counts
    return S, {"area": area, "scene": ri.scene, "frames": len(frames), "flat": flat, "run_inputs": ri}


def _wall_estimates(mean: np.ndarray) -> np.ndarray:
    """Per wall: D, P, P - M, tau, sigma, u_eff = -M/tau, P/(-D); then Gamma (see :data:`ESTIMATES`)."""
    nc = len(WALL_COLUMNS)
    out = []
    for w, sgn in ((0, -1.0), (1, 1.0)):  # tau = -Fx/A at the bottom, +Fx/A at the top
        Dg, Df, P, M, Fx, Fy, _ = mean[w * nc:(w + 1) * nc]
        D, tau, sigma = Dg + Df, sgn * Fx, -sgn * Fy
        out += [D, P, P - M, tau, sigma, -M / tau if tau else np.nan, -P / D if D else np.nan]
    out.append(mean[-1])
    return np.asarray(out)


ESTIMATES = tuple(f"{k}_{w}" for w in WALLS for k in ("D", "P", "P_fluct", "tau_snap", "sigma_snap", "u_eff",
                                                       "P_over_minus_D")) + ("Gamma",)


def wall_energy(run_dir, min_blocks: int = 8) -> dict:
    """Blocked estimates :data:`ESTIMATES` (value, ``_err``) of a finished run's production window."""
    S, info = wall_frame_series(run_dir)
    b = StreamingBlocker(_wall_estimates)
    for row in S:
        b.push(row)
    res = b.result(min_blocks=min(min_blocks, max(2, len(S) // 4)))
    out = {k: float(v) for k, v in zip(ESTIMATES, res.value)}
    out.update({f"{k}_err": float(v) for k, v in zip(ESTIMATES, res.err)})
    nc = len(WALL_COLUMNS)
    out.update({f"n_contacts_{w}": float(S[:, i * nc + nc - 1].mean()) for i, w in enumerate(WALLS)})
    out.update({f"D_flat_{w}": float(S[:, i * nc + 1].mean()) for i, w in enumerate(WALLS)})
    out["frames"], out["area"], out["flat"] = info["frames"], info["area"], info["flat"]
    return out
