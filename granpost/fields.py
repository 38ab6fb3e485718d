"""Coarse-grained Couette fields per slice (thesis Section 6.2.1), streaming, with blocked errors.

Structure follows MDAnalysis' analysis classes: :meth:`_prepare`, :meth:`_single_frame`, :meth:`_conclude`,
driven by :meth:`run`. Every frame is reduced to *additive* sums per slice (vectorised numpy: each sphere's
weights in the <= ceil(d/Δs)+1 slices it touches, scattered into a (slices x particles) matrix and multiplied
with the (particles x moments) matrix once; contacts likewise; no per-particle Python loop); those are
time-averaged, and the ratios (``u``, ``T``, stresses, slip, ...) are formed afterwards. Errors come from
reblocking the ratio estimator (:mod:`granpost.blocking`).

Definitions (dimensionless units; flowing spheres = atom type 1 unless told otherwise; particle density 1):

* weights: ``w_ik`` = fraction of sphere ``i`` inside slice ``k`` (:mod:`granpost.kernels`); ``kernel="sphere"``
  (Babić, default) or ``"point"`` (centre counting). ``nu`` always uses the exact sphere–slab volumes.
* ``nu_k = sum_i w_ik V_i / (L_x L_z Δs)``;  ``S0 = sum w m``, ``u = sum w m v / S0`` (mass-weighted).
* temperature without shear bias: within each slice the mean velocity is taken linear in the particle
  height, ``v ≈ ū + b (y_i - c)``, with ``c`` the weighted mean height and ``b`` the weighted least-squares
  slope, both from the time-averaged moments ``S0, Σwmy, Σwmy², Σwmv, Σwmvy``. The fluctuation tensor about
  this local mean is exactly ``T_ij = Σwm v_i v_j/S0 - ū_i ū_j - b_i b_j var_y``. A linear velocity profile
  therefore leaves no ``(u' Δs)^2/12`` bias in ``T_xx``; curvature leaves ``O(u''^2 Δs^4)``.
  ``du_dy`` is the slope ``b_x``. ``T = (T_xx + T_yy + T_zz)/3``.
* stress (momentum flux ``P``, compression positive): ``P = K + C``,
  ``K_ij = Σ w m V_i V_j / V_slice = S0 T_ij / V_slice``,
  ``C_ij = Σ_contacts f_i l_j λ_k / V_slice`` with ``l = x_id1 - x_id2``, ``f`` the force on ``id1``, and
  ``λ_k`` the line integral of the same kernel along the branch segment inside slice ``k`` (Babić).
  Reported: ``sigma_xx = P_xx``, ``sigma_yy = P_yy``, ``sigma_zz = P_zz``, ``sigma_xy = -P_xy`` (so that the
  shear stress transmitted from the moving top wall is positive, as the contract says). With one kernel for
  both parts, ``K + C`` obeys the coarse-grained momentum balance exactly, so ``sigma_yy`` and ``sigma_xy``
  are constant across a steady gap.
* glued spheres (types 2, 3) carry no kinetic part (their kernels lie in ``[-1, 0]`` and ``[H, H+1]``);
  a flowing–glued contact is spread along its whole branch vector, of which only the part above ``y = 0``
  (below ``y = H``) lands in slices. Because a flowing sphere touching a glued one (centre at ``-0.5``)
  has its contact point at ``y <= 0``, this equals "segment to the contact point": the wall side of the
  contact is outside the gap either way. Flat-wall contacts (``fix wall/gran``) act on spheres centred
  below 0 (above H) and do not enter any slice; their force is still part of the wall force (below).
* contact forces: for a frictionless ``gran/hooke`` run (scene.json with its ``contact`` record) they are recomputed exactly as
  LAMMPS applied them (:func:`hooke_contact_forces`; the contact dump's own forces carry a dashpot lag of
  ``-ln(e)/n_c``), with branch vectors from the atom positions; otherwise the dump's ``fx fy fz`` are used.
* energy flux (optional, ``mean_velocity`` given, e.g. from a first pass): ``q = q_kin + q_coll``,
  ``q_kin = Σ w m |V|² V_y / 2 / V_slice``, ``q_coll = Σ_contacts λ f·(V_1 + V_2) l_y / 2 / V_slice`` with
  ``V = v - u(y_i)`` at each particle's own height (glued spheres: ``V = 0``).
* wall forces from the dump: ``F_glued`` = sum of the per-atom forces of the glued spheres; the flat-wall
  reaction = minus the sum over flowing spheres of (per-atom force - sum of their pair forces), split
  by half-gap. ``sigma_wall = F_y/A`` (top), ``-F_y/A`` (bottom); ``tau_wall = -F_x/A`` (top), ``F_x/A`` (bottom).
* slip: the wall-adjacent slice's linear fit extrapolated to the wall plane,
  ``u(0) = ū_0 + b_0 (0 - c_0)``, ``u(H) = ū_n + b_n (H - c_n)``; ``u_slip_bottom = u(0) - U_bottom``,
  ``u_slip_top = U_top - u(H)``. ``nu_0``, ``T_0`` are the wall-adjacent slices' values (mean of both walls,
  and each wall separately).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Iterator

import numpy as np

from lammps_inputs.slice_moments import linear_mean_fit

from .blocking import BlockResult, StreamingBlocker
from .dumpio import ATOM_COLUMNS, CONTACT_COLUMNS, DumpFormatError, DumpFrame, iter_dumps
from .kernels import accumulate, segment_weights, slab_weights_sparse

# per-slice additive moments
_SLAB = ["vol", "S0", "S1", "S2", "Svx", "Svy", "Svz", "Syvx", "Syvy", "Syvz",
         "Sxx", "Syy", "Szz", "Sxy", "Sxz", "Syz"] + [f"C{a}{b}" for a in "xyz" for b in "xyz"] + ["qk", "qc"]
_SI = {k: i for i, k in enumerate(_SLAB)}
# per-frame additive scalars
_SCAL = ["Fg_bot_x", "Fg_bot_y", "Fg_bot_z", "Fg_top_x", "Fg_top_y", "Fg_top_z",
         "Ff_bot_x", "Ff_bot_y", "Ff_bot_z", "Ff_top_x", "Ff_top_y", "Ff_top_z", "n_flow", "vol_flow"]
_CI = {k: i for i, k in enumerate(_SCAL)}
_PAIRS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


@dataclass
class FrameSums:
    """The additive sums of one frame: per slice (``n_slices x len(_SLAB)``) and per frame (``_SCAL``)."""

    slab: np.ndarray
    scal: np.ndarray

    def vector(self) -> np.ndarray:
        return np.concatenate([self.slab.ravel(), self.scal])


def _where(fr: DumpFrame) -> str:
    return f"{fr.path}: frame {fr.index} (timestep {fr.timestep})"


def _moment_matrix(m, y, v, vol_i) -> np.ndarray:
    """(n_particles, 16) per-particle moments in the order of ``_SLAB[1:16]`` then the volume."""
    M = np.empty((y.size, 16))
    M[:, 15] = vol_i
    M[:, 0] = m
    M[:, 1] = m * y
    M[:, 2] = m * y * y
    M[:, 3:6] = m[:, None] * v
    M[:, 6:9] = (m * y)[:, None] * v
    mv = m[:, None] * v
    M[:, 9] = mv[:, 0] * v[:, 0]
    M[:, 10] = mv[:, 1] * v[:, 1]
    M[:, 11] = mv[:, 2] * v[:, 2]
    M[:, 12] = mv[:, 0] * v[:, 1]
    M[:, 13] = mv[:, 0] * v[:, 2]
    M[:, 14] = mv[:, 1] * v[:, 2]
    return M


@dataclass
class Atoms:
    """The per-atom columns of one dump frame, looked up by name (``lammps_inputs.formats.ATOM_COLUMNS``)."""

    id: np.ndarray      # (n,) int
    type: np.ndarray    # (n,) int
    pos: np.ndarray     # (n, 3) x y z
    vel: np.ndarray     # (n, 3) vx vy vz
    radius: np.ndarray  # (n,)
    force: np.ndarray   # (n, 3) fx fy fz

    @classmethod
    def from_frame(cls, fr: DumpFrame) -> "Atoms":
        return cls(id=fr.col("id").astype(np.int64), type=fr.col("type").astype(np.int64),
                   pos=fr.cols(("x", "y", "z")), vel=fr.cols(("vx", "vy", "vz")), radius=fr.col("radius"),
                   force=fr.cols(("fx", "fy", "fz")))


@dataclass
class Contacts:
    """The per-contact columns of one dump frame, by name (``lammps_inputs.formats.CONTACT_COLUMNS``):
    ``branch = x_id1 - x_id2`` as dumped, ``force`` on ``id1``."""

    id1: np.ndarray
    id2: np.ndarray
    branch: np.ndarray  # (m, 3) dx dy dz
    force: np.ndarray   # (m, 3) fx fy fz

    @classmethod
    def from_frame(cls, fr: DumpFrame) -> "Contacts":
        return cls(id1=fr.col("id1").astype(np.int64), id2=fr.col("id2").astype(np.int64),
                   branch=fr.cols(("dx", "dy", "dz")), force=fr.cols(("fx", "fy", "fz")))

    def take(self, rows: np.ndarray) -> "Contacts":
        return Contacts(self.id1[rows], self.id2[rows], self.branch[rows], self.force[rows])


def applied_velocities(atoms: Atoms, dt, mass, integrated=(1,)):
    """The velocities LAMMPS evaluated the dumped step's forces with, and each atom's mass: the half-step
    ``v(t + dt/2) = v(t + dt) - (dt/2) F/m`` of integrated atoms, the imposed velocity of moved (glued) ones."""
    typ = atoms.type
    mtab = np.zeros(int(typ.max()) + 1)
    for t_, m_ in dict(mass).items():
        if int(t_) < mtab.size:
            mtab[int(t_)] = float(m_)
    m_at = mtab[typ]
    if np.any(m_at <= 0):
        raise ValueError("contact forces: an atom type without mass in the scene")
    integ = np.isin(typ, np.asarray(integrated, dtype=np.int64))
    vh = atoms.vel - np.where(integ[:, None], 0.5 * dt * atoms.force / m_at[:, None], 0.0)
    return vh, m_at


def hooke_contact_forces(atoms: Atoms, r1, r2, l, kn, gamma_n, dt, mass, integrated=(1,)):
    """The frictionless ``gran/hooke`` contact forces exactly as LAMMPS applied them in the dumped step.

    ``atoms``: the frame's :class:`Atoms`, ``r1``, ``r2``: rows of each contact's id1, id2, ``l = x_id1 - x_id2``.
    ``f_1 = l [k_n (R_1 + R_2 - r)/r - m_eff gamma_n (v_1 - v_2).l / r^2]`` with the velocities LAMMPS used:
    the half-step ``v(t + dt/2) = v(t + dt) - (dt/2) F/m`` of integrated atoms (the dump holds ``v(t + dt)``
    and the step's ``F``), the imposed velocity of kinematically moved (glued) spheres.

    Why not the contact dump's own ``fx fy fz``: ``compute pair/local`` re-evaluates the pair force at dump
    time with end-of-step velocities -- and with the *half-step* velocities of ghost atoms, which are not
    re-communicated after the final update -- so its dashpot part is off by up to ``gamma_n dt/2 = -ln(e)/n_c``
    relative (0.7 % at e = 0.7, n_c = 50), systematically, in a way that depends on the domain decomposition.
    The tests check these forces against LAMMPS's per-atom forces to 1e-6.
    """
    vh, m_at = applied_velocities(atoms, dt, mass, integrated)
    m1, m2 = m_at[r1], m_at[r2]
    meff = m1 * m2 / (m1 + m2)
    rsq = (l * l).sum(axis=1)
    r = np.sqrt(rsq)
    vnnr = ((vh[r1] - vh[r2]) * l).sum(axis=1)
    ccel = kn * (atoms.radius[r1] + atoms.radius[r2] - r) / r - meff * gamma_n * vnnr / rsq
    return ccel[:, None] * l


def mean_velocity_from(results: dict, H: float):
    """Callable y -> (n, 3) mean velocity from a first pass: linear interpolation between the slice values at
    the slices' mass centres, extended to the walls with the wall slices' within-slice slopes."""
    F = results["fields"]
    yc = np.where(np.isfinite(F["y_mass"]), F["y_mass"], F["y"])
    U = np.stack([F["u"], F["v_y"], F["v_z"]], axis=1)
    dU = np.zeros_like(U)
    dU[:, 0] = F["du_dy"]

    def u_of(y):
        y = np.asarray(y, dtype=float)
        out = np.empty((y.size, 3))
        for a in range(3):
            out[:, a] = np.interp(y, yc, U[:, a])
        lo, hi = y < yc[0], y > yc[-1]
        out[lo] = U[0] + np.outer(y[lo] - yc[0], dU[0])
        out[hi] = U[-1] + np.outer(y[hi] - yc[-1], dU[-1])
        return out

    return u_of


class CouetteTrajectory:
    """Paired per-atom and per-contact frames (same timesteps), streamed from dump files."""

    def __init__(self, atom_files, contact_files=None, window=None, dt=None):
        self.atom_files = [str(p) for p in atom_files]
        self.contact_files = [str(p) for p in contact_files] if contact_files else []
        self.window = window  # (t0, t1) in time units (needs dt) -- frames outside are skipped
        self.dt = dt
        if not self.atom_files:
            raise FileNotFoundError("no per-atom dump files given")

    def __iter__(self) -> Iterator[tuple[DumpFrame, DumpFrame | None]]:
        atoms = iter_dumps(self.atom_files, ATOM_COLUMNS)
        contacts = iter_dumps(self.contact_files, CONTACT_COLUMNS) if self.contact_files else None
        for fa in atoms:
            fc = None
            if contacts is not None:
                fc = next(contacts, None)
                if fc is None:
                    raise DumpFormatError(
                        f"{fa.path}: frame {fa.index} (timestep {fa.timestep}) has no matching contact frame "
                        f"(contact dumps end early)")
                if fc.timestep != fa.timestep:
                    raise DumpFormatError(
                        f"{fc.path}: frame {fc.index} has timestep {fc.timestep} but the atom frame "
                        f"{fa.path}: frame {fa.index} has timestep {fa.timestep}")
            if self.window is not None and self.dt is not None:
                t = fa.timestep * self.dt
                if t < self.window[0] - 0.5 * self.dt or t > self.window[1] + 0.5 * self.dt:
                    continue
            yield fa, fc
        if contacts is not None:
            extra = next(contacts, None)
            if extra is not None:
                raise DumpFormatError(f"{extra.path}: frame {extra.index} (timestep {extra.timestep}) has no "
                                      f"matching atom frame (atom dumps end early)")


class Results(dict):
    """The analysis results: a dict whose keys are also attributes (as MDAnalysis's ``Results``)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


class AnalysisBase:
    """Minimal MDAnalysis-style driver: ``run()`` calls ``_prepare``, ``_single_frame`` per frame, ``_conclude``."""

    def __init__(self, trajectory: Iterable, n_frames: int | None = None):
        self._trajectory = trajectory
        self.n_frames_hint = n_frames
        self.results = Results()

    def run(self, progress: bool = False):
        # the per-frame matrix products are small (slices x particles): OpenBLAS's thread pool (sized to the
        # host's cores, not to the CPUs this process may use) makes them ~100x slower on a busy machine
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:  # pragma: no cover - comes with scipy's usual stack
            return self._run(progress)
        with threadpool_limits(limits=1, user_api="blas"):
            return self._run(progress)

    def _run(self, progress: bool):
        self._prepare()
        it = iter(self._trajectory)
        if progress:
            from tqdm import tqdm

            it = tqdm(it, total=self.n_frames_hint, unit="frame", desc="granpost", mininterval=0.5)
        self.n_frames = 0
        for frame in it:
            self._single_frame(frame)
            self.n_frames += 1
        if self.n_frames == 0:
            raise ValueError("no frames to analyse (empty dumps or production window outside the dumps)")
        self._conclude()
        return self


class CouetteProfile(AnalysisBase):
    """Slice fields of a Couette run; see the module docstring for definitions.

    Parameters: ``H`` gap, ``n_slices`` (or ``slice_thickness``), ``kernel`` ("sphere" | "point"),
    ``U_bottom``/``U_top`` wall speeds, ``flow_type``/``bottom_type``/``top_type``, ``nu_bar`` (for the
    trapped-layer thickness 6.30), ``rho_p`` particle density.
    """

    def __init__(self, trajectory, H: float, n_slices: int | None = 20, slice_thickness: float | None = None,
                 kernel: str = "sphere", U_bottom: float = 0.0, U_top: float = 1.0, flow_type: int = 1,
                 bottom_type: int = 2, top_type: int = 3, nu_bar: float | None = None, rho_p: float = 1.0,
                 n_frames: int | None = None, min_blocks: int = 8, hooke: dict | None = None,
                 mean_velocity=None, derived=None):
        super().__init__(trajectory, n_frames)
        # derived: callable (fields, scalars, self) -> more scalars of the same block (e.g.
        # granpost.derived.block_estimator); evaluated per block, so its ratios are blocked as a whole
        self.derived = derived
        # hooke: {"kn", "gamma_n", "dt", "mass": {type: mass}, "integrated": (types integrated by LAMMPS)}:
        # recompute the frictionless gran/hooke contact forces as applied (see hooke_contact_forces);
        # None: use the contact dump's fx fy fz as they are
        self.hooke = hooke
        # mean_velocity: callable y -> (n, 3) mean velocity (e.g. from a first pass, see mean_velocity_from);
        # when given, the fluctuating energy flux q (kinetic + collisional) is accumulated about it
        self.mean_velocity = mean_velocity
        if slice_thickness is not None:
            n_slices = int(round(H / slice_thickness))
            if n_slices < 1 or abs(n_slices * slice_thickness - H) > 1e-9 * H:
                raise ValueError(f"slice thickness {slice_thickness} does not divide H = {H}")
        if not n_slices or n_slices < 1:
            raise ValueError("n_slices must be >= 1")
        if kernel not in ("sphere", "point"):
            raise ValueError(f"kernel must be 'sphere' or 'point', got {kernel!r}")
        self.H = float(H)
        self.n = int(n_slices)
        self.ds = self.H / self.n
        self.edges = np.linspace(0.0, self.H, self.n + 1)
        self.y = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.kernel = kernel
        self.U_bottom, self.U_top = float(U_bottom), float(U_top)
        self.types = (int(flow_type), int(bottom_type), int(top_type))
        self.nu_bar = nu_bar
        self.rho_p = float(rho_p)
        self.min_blocks = min_blocks

    # ------------------------------------------------------------------ per-frame reduction
    def _prepare(self):
        self._blocker = StreamingBlocker(self._derive)
        self._timesteps: list[int] = []
        self._Tbar: list[float] = []
        self._Px: list[tuple[float, float]] = []  # x-momentum of the lower / upper half of the gap per frame
        self.area = None
        self.box = None
        self._max_force_dev = 0.0
        self._duplicates = 0

    def _frame_sums(self, fa: DumpFrame, fc: DumpFrame | None) -> np.ndarray:
        """The additive sums of one frame (slice moments, then per-frame scalars) as one vector."""
        atoms = Atoms.from_frame(fa)
        self._check_box(fa)
        sums = FrameSums(np.zeros((self.n, len(_SLAB))), np.zeros(len(_SCAL)))
        flow = self._particle_moments(atoms, sums, _where(fa))
        fpair = self._contact_sums(atoms, fc, fa.box, sums, _where(fa))
        self._wall_forces(atoms, flow, fpair, sums)
        return sums.vector()

    def _check_box(self, fa: DumpFrame) -> None:
        box = fa.box
        area = (box[0, 1] - box[0, 0]) * (box[2, 1] - box[2, 0])
        if self.area is None:
            self.area, self.box = area, box.copy()
        elif abs(area - self.area) > 1e-9 * self.area:
            raise DumpFormatError(f"{_where(fa)}: box changed (area {area} vs {self.area})")

    def _particle_moments(self, atoms: Atoms, sums: "FrameSums", where: str) -> np.ndarray:
        """Kernel-weighted mass, momentum and second moments of the flowing spheres per slice (and their
        kinetic energy flux when a mean velocity is given); returns the mask of flowing spheres."""
        flow = atoms.type == self.types[0]
        y, v, R = atoms.pos[flow, 1], atoms.vel[flow], atoms.radius[flow]
        if not np.all(R > 0):
            raise DumpFormatError(f"{where}: non-positive radius")
        vol_i = (4.0 / 3.0) * math.pi * R ** 3
        m = self.rho_p * vol_i
        kv, wv = slab_weights_sparse(self.ds, self.n, y, R, "sphere")
        kW, W = (kv, wv) if self.kernel == "sphere" else slab_weights_sparse(self.ds, self.n, y, R, "point")
        M = _moment_matrix(m, y, v, vol_i)
        if self.mean_velocity is not None:
            V = v - self.mean_velocity(y)
            M = np.column_stack([M, 0.5 * m * (V * V).sum(axis=1) * V[:, 1]])
        S = accumulate(kW, W, M, self.n)  # (n_particles, n_moments) -> (n_slices, n_moments), one product
        slab = sums.slab
        slab[:, 1:16] = S[:, :15]
        slab[:, 0] = S[:, 15] if self.kernel == "sphere" else accumulate(kv, wv, vol_i[:, None], self.n)[:, 0]
        if self.mean_velocity is not None:
            slab[:, _SI["qk"]] = S[:, 16]
        sums.scal[_CI["n_flow"]] = flow.sum()
        sums.scal[_CI["vol_flow"]] = vol_i.sum()
        return flow

    def _contact_sums(self, atoms: Atoms, fc: DumpFrame | None, box: np.ndarray, sums: "FrameSums",
                      where: str) -> np.ndarray:
        """Contact stress ``f_i l_j`` spread along the branch vectors per slice (and the collisional energy
        flux); returns the (n_atoms, 3) sum of the pair forces on each atom."""
        fpair = np.zeros((atoms.id.size, 3))
        if fc is None or not fc.data.shape[0]:
            return fpair
        con = self._unique_contacts(Contacts.from_frame(fc))
        r1, r2 = self._contact_rows(atoms, con, fc, where)
        l = self._branch_vectors(atoms, con, r1, r2, box, fc)
        f = con.force if self.hooke is None else self._hooke_forces(atoms, con, r1, r2, l, fc)
        flowing = atoms.type == self.types[0]
        # both ends glued: not part of the flow (the contract excludes them; skip if present)
        keep = flowing[r1] | flowing[r2]
        lam = segment_weights(self.edges, atoms.pos[r1, 1][keep], atoms.pos[r2, 1][keep], atoms.radius[r1][keep],
                              self.kernel)
        sums.slab[:, 16:25] = lam @ (f[keep][:, :, None] * l[keep][:, None, :]).reshape(-1, 9)  # f_i l_j
        if self.mean_velocity is not None:
            # collisional energy flux: (1/2) f.(V_1 + V_2) l_y along the branch; glued spheres carry V = 0
            Vall = np.where(flowing[:, None], atoms.vel - self.mean_velocity(atoms.pos[:, 1]), 0.0)
            pw = 0.5 * ((f * (Vall[r1] + Vall[r2])).sum(axis=1) * l[:, 1])
            sums.slab[:, _SI["qc"]] = lam @ pw[keep]
        nat = atoms.id.size
        for k in range(3):
            fpair[:, k] = np.bincount(r1, f[:, k], nat) - np.bincount(r2, f[:, k], nat)
        return fpair

    def _unique_contacts(self, con: Contacts) -> Contacts:
        """A pair listed twice (newton off across MPI ranks) counts once."""
        key = np.minimum(con.id1, con.id2) * (int(max(con.id1.max(), con.id2.max())) + 1) + np.maximum(con.id1, con.id2)
        uniq, first = np.unique(key, return_index=True)
        if uniq.size == key.size:
            return con
        self._duplicates += key.size - uniq.size
        first.sort()
        return con.take(first)

    @staticmethod
    def _contact_rows(atoms: Atoms, con: Contacts, fc: DumpFrame, where: str):
        ids = atoms.id
        lut = np.full(max(ids.max(), con.id1.max(), con.id2.max()) + 1, -1, dtype=np.int64)
        lut[ids] = np.arange(ids.size)
        r1, r2 = lut[con.id1], lut[con.id2]
        if (r1 < 0).any() or (r2 < 0).any():
            raise DumpFormatError(f"{_where(fc)}: contact ids not in the atom frame {where}")
        return r1, r2

    @staticmethod
    def _branch_vectors(atoms: Atoms, con: Contacts, r1, r2, box, fc: DumpFrame) -> np.ndarray:
        """``l = x_id1 - x_id2`` from the atom positions (the local dump's dx, dy, dz carry LAMMPS's default
        6 significant digits, too few for the overlap ~1e-4 of a stiff contact), minimum image in x, z; the
        dump's own dx, dy, dz must agree (sign convention check)."""
        l = atoms.pos[r1] - atoms.pos[r2]
        for ax in (0, 2):
            Lb = box[ax, 1] - box[ax, 0]
            l[:, ax] -= Lb * np.round(l[:, ax] / Lb)
        bad = np.abs(l - con.branch).max(axis=1) > 1e-3
        if bad.any():
            k = int(np.argmax(bad))
            raise DumpFormatError(
                f"{_where(fc)}: contact {int(con.id1[k])}-{int(con.id2[k])} has (dx, dy, dz) = "
                f"{tuple(np.round(con.branch[k], 6))} but x_id1 - x_id2 = {tuple(np.round(l[k], 6))} "
                f"(minimum image): the contact dump must hold dx = x_id1 - x_id2 (docs/CONTRACTS.md)")
        return l

    def _hooke_forces(self, atoms: Atoms, con: Contacts, r1, r2, l, fc: DumpFrame) -> np.ndarray:
        """The recomputed gran/hooke forces; they may differ from pair/local's only by its dashpot lag."""
        f_dump = con.force
        f = hooke_contact_forces(atoms, r1, r2, l, **self.hooke)
        dev = np.abs(f - f_dump).sum() / max(np.abs(f_dump).sum(), 1e-300)
        self._max_force_dev = max(self._max_force_dev, dev)
        lim = 3.0 * 0.5 * self.hooke["gamma_n"] * self.hooke["dt"] + 0.01
        if dev > lim:
            raise DumpFormatError(
                f"{_where(fc)}: the contact forces recomputed with gran/hooke (kn = {self.hooke['kn']:.6g}, "
                f"gamma_n = {self.hooke['gamma_n']:.6g}) differ from the dumped ones by {dev:.3g} (relative, "
                f"summed), more than a dashpot lag ({lim:.3g}): the scene's contact parameters or masses do not "
                f"match the run")
        return f

    def _wall_forces(self, atoms: Atoms, flow: np.ndarray, fpair: np.ndarray, sums: "FrameSums") -> None:
        """Force of the flow on each wall: on its glued spheres (their per-atom forces) and on its flat plane
        (minus the external force on the flowing spheres = dump force - sum of pair forces), by half-gap."""
        for k, t in ((0, self.types[1]), (3, self.types[2])):
            sums.scal[k:k + 3] = atoms.force[atoms.type == t].sum(axis=0)
        fext = atoms.force[flow] - fpair[flow]
        lower = atoms.pos[flow, 1] < 0.5 * self.H
        sums.scal[6:9] = -fext[lower].sum(axis=0)  # force of the flow on the bottom flat wall
        sums.scal[9:12] = -fext[~lower].sum(axis=0)

    def _single_frame(self, frame):
        a = self._frame_sums(*frame)
        self._blocker.push(a)
        self._record_frame(frame[0].timestep, a)

    def _record_frame(self, timestep: int, a: np.ndarray) -> None:
        """Per-frame series: the space-averaged temperature (mass-weighted mean of the local T) and the
        x-momentum of each half of the gap."""
        self._timesteps.append(timestep)
        slab = a[: self.n * len(_SLAB)].reshape(self.n, len(_SLAB))
        with np.errstate(all="ignore"):
            Tij, S0, _, _ = self._temperature(slab)
            T = (Tij["xx"] + Tij["yy"] + Tij["zz"]) / 3.0
            ok = (S0 > 0) & np.isfinite(T)
            self._Tbar.append(float((S0[ok] * T[ok]).sum() / S0[ok].sum()) if ok.any() else float("nan"))
        lower = self.y < 0.5 * self.H
        px = slab[:, _SI["Svx"]]
        self._Px.append((float(px[lower].sum()), float(px[~lower].sum())))

    # ------------------------------------------------------------------ estimators (of time-averaged sums)
    def _temperature(self, slab):
        S0 = slab[:, _SI["S0"]]
        ubar, b, c, var_y = linear_mean_fit(
            S0, slab[:, _SI["S1"]], slab[:, _SI["S2"]], np.stack([slab[:, _SI[k]] for k in ("Svx", "Svy", "Svz")], axis=1),
            np.stack([slab[:, _SI[k]] for k in ("Syvx", "Syvy", "Syvz")], axis=1), 1e-12 * max(self.ds, 1.0) ** 2)
        T = {}
        for name, (i, j) in _PAIRS.items():
            T[name] = slab[:, _SI["S" + name]] / S0 - ubar[:, i] * ubar[:, j] - b[:, i] * b[:, j] * var_y
        return T, S0, ubar, (b, c)

    def _derive(self, a: np.ndarray) -> np.ndarray:
        n = self.n
        slab = a[: n * len(_SLAB)].reshape(n, len(_SLAB))
        sc = a[n * len(_SLAB):]
        A = self.area
        Vs = A * self.ds
        out: dict[str, np.ndarray] = {}
        out["nu"] = slab[:, _SI["vol"]] / Vs
        Tij, S0, ubar, (b, c) = self._temperature(slab)
        out["u"] = ubar[:, 0]
        out["v_y"] = ubar[:, 1]
        out["y_mass"] = c  # mass centre of the slice (where u is the local mean velocity)
        out["v_z"] = ubar[:, 2]
        out["du_dy"] = b[:, 0]
        for k in ("xx", "yy", "zz", "xy"):
            out["T_" + k] = Tij[k]
        out["T"] = (Tij["xx"] + Tij["yy"] + Tij["zz"]) / 3.0
        P = {}
        for name, (i, j) in _PAIRS.items():
            K = np.where(S0 > 0, S0 * Tij[name], 0.0) / Vs  # an empty slice has no kinetic stress
            C = slab[:, _SI["C" + "xyz"[i] + "xyz"[j]]] / Vs
            P[name] = (K, C)
        for k in ("xx", "yy", "zz"):
            out["sigma_" + k] = P[k][0] + P[k][1]
            out["sigma_kin_" + k] = P[k][0]
        out["sigma_xy"] = -(P["xy"][0] + P["xy"][1])
        out["q_kin"] = slab[:, _SI["qk"]] / Vs
        out["q_coll"] = slab[:, _SI["qc"]] / Vs
        out["q"] = out["q_kin"] + out["q_coll"]
        out["sigma_kin_xy"] = -P["xy"][0]
        # the other shear component order (f_y l_x); equal to sigma_xy for frictionless contacts
        out["sigma_yx"] = -(P["xy"][0] + slab[:, _SI["Cyx"]] / Vs)
        # scalars
        s = {}
        s["sigma"] = out["sigma_yy"].mean()
        s["tau"] = out["sigma_xy"].mean()
        s["tau_over_sigma"] = s["tau"] / s["sigma"]
        Fg_b, Fg_t = sc[0:3], sc[3:6]
        Ff_b, Ff_t = sc[6:9], sc[9:12]
        s["sigma_wall_bottom"] = -(Fg_b[1] + Ff_b[1]) / A
        s["sigma_wall_top"] = (Fg_t[1] + Ff_t[1]) / A
        s["tau_wall_bottom"] = (Fg_b[0] + Ff_b[0]) / A
        s["tau_wall_top"] = -(Fg_t[0] + Ff_t[0]) / A
        s["sigma_flatwall_bottom"] = -Ff_b[1] / A
        s["sigma_flatwall_top"] = Ff_t[1] / A
        s["sigma_wall"] = 0.5 * (s["sigma_wall_bottom"] + s["sigma_wall_top"])
        s["tau_wall"] = 0.5 * (s["tau_wall_bottom"] + s["tau_wall_top"])
        s["tau_over_sigma_wall"] = s["tau_wall"] / s["sigma_wall"]
        s["tau_over_sigma_wall_bottom"] = s["tau_wall_bottom"] / s["sigma_wall_bottom"]
        s["tau_over_sigma_wall_top"] = s["tau_wall_top"] / s["sigma_wall_top"]
        u0 = ubar[0, 0] + b[0, 0] * (0.0 - c[0])
        uH = ubar[-1, 0] + b[-1, 0] * (self.H - c[-1])
        s["u_wall_bottom"] = u0
        s["u_wall_top"] = uH
        s["u_slip_bottom"] = u0 - self.U_bottom
        s["u_slip_top"] = self.U_top - uH
        s["nu_0_bottom"], s["nu_0_top"] = out["nu"][0], out["nu"][-1]
        s["T_0_bottom"], s["T_0_top"] = out["T"][0], out["T"][-1]
        s["nu_0"] = 0.5 * (s["nu_0_bottom"] + s["nu_0_top"])
        s["T_0"] = 0.5 * (s["T_0_bottom"] + s["T_0_top"])
        # 6.28 left-hand side, u_w sigma / (T0^1/2 tau), per wall
        s["slip_ratio_bottom"] = s["u_slip_bottom"] * s["sigma"] / (np.sqrt(s["T_0_bottom"]) * s["tau"])
        s["slip_ratio_top"] = s["u_slip_top"] * s["sigma"] / (np.sqrt(s["T_0_top"]) * s["tau"])
        s["nu_mean"] = out["nu"].mean()
        s["T_mean"] = (S0 * out["T"]).sum() / S0.sum()
        n_flow = sc[_CI["n_flow"]]
        s["N_flow"] = n_flow
        s["N_in_gap"] = slab[:, _SI["vol"]].sum() / (sc[_CI["vol_flow"]] / n_flow)
        s["volume_outside_gap_fraction"] = 1.0 - slab[:, _SI["vol"]].sum() / sc[_CI["vol_flow"]]
        # Fig. 6.5 inferred functions, with the gap-averaged sigma, tau
        out["sigma_over_T"] = s["sigma"] / out["T"]
        out["f2_inferred"] = s["tau"] / (np.sqrt(out["T"]) * out["du_dy"])
        if self.derived is not None:
            s.update(self.derived(out, s, self))
        self._names_fields = list(out)
        self._names_scalars = list(s)
        return np.concatenate([np.concatenate([out[k] for k in out]), np.array([s[k] for k in s], dtype=float)])

    def _conclude(self):
        res: BlockResult = self._blocker.result(self.min_blocks)
        n = self.n
        nf = len(self._names_fields)
        fields, errors, neff, conv = {"y": self.y.copy()}, {}, {}, {}
        for i, k in enumerate(self._names_fields):
            sl = slice(i * n, (i + 1) * n)
            fields[k], errors[k], neff[k], conv[k] = res.value[sl], res.err[sl], res.n_eff[sl], res.converged[sl]
        scalars, scalar_err, scalar_neff = {}, {}, {}
        off = nf * n
        for j, k in enumerate(self._names_scalars):
            scalars[k] = float(res.value[off + j])
            scalar_err[k] = float(res.err[off + j])
            scalar_neff[k] = float(res.n_eff[off + j])
            conv[k] = bool(res.converged[off + j])
        self.results = Results(fields=fields, errors=errors, n_eff=neff, converged=conv, scalars=scalars,
                            scalar_errors=scalar_err, scalar_n_eff=scalar_neff, n_frames=res.n_frames,
                            timesteps=np.asarray(self._timesteps), T_bar=np.asarray(self._Tbar),
                            Px_halves=np.asarray(self._Px).reshape(-1, 2),
                            y_half_plane=float(self.edges[np.searchsorted(self.y, 0.5 * self.H)]),
                            area=self.area, box=self.box, mean_sums=self._blocker.mean(),
                            max_contact_force_deviation=self._max_force_dev,
                            duplicate_contacts_dropped=self._duplicates)
