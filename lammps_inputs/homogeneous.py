r"""Homogeneous simple shear in LAMMPS (Lees-Edwards): a periodic triclinic box sheared by ``fix deform``.

Units: sphere diameter d = 1, particle density rho_p = 1 (mass pi/6), shear rate gamma_dot = 1 (time in 1/gamma_dot).
The box is ``Lx = Ly = Lz = L``; x is the flow direction, y the gradient direction: ``fix deform ... xy erate 1
remap v flip yes`` tilts the box at the shear rate, and ``remap v`` adds the box velocity ``gamma_dot Ly`` to an
atom (and to a ghost image) crossing the y boundary, so that every contact across it sees the Lees-Edwards relative
velocity. ``comm_modify vel yes`` is needed (granular pair styles use relative velocities); ``nve/sphere``
integrates translation and rotation. The streaming profile is ``u = gamma_dot (y - ylo)`` (``compute temp/deform``,
whose kinetic tensor is the sum of m v'v' about it, is the source of T and of the kinetic stress).

Control modes (``mode``):
  ``nu``        fixed concentration: the box volume is imposed (compressed during the transient from a random
                dilute start at nu_0 = min(nu, 0.25), then held);
  ``pressure``  fixed normal stress sigma_yy: ``fix deform/pressure ... y pressure P gain`` adjusts Ly while xy is
                sheared, with the pressure compute built on ``temp/deform`` (``fix_modify press``), so that the
                controlled stress excludes the streaming velocity.

Contact models (all contacts are flow-flow, m_eff = m/2, including those across the Lees-Edwards boundary):
  frictionless  ``gran/hooke`` with ``xmu = 0``;
  frictional    ``gran/hooke/history`` with ``k_t = (2/7) k_n`` and no tangential damping (``dampflag 0``), Coulomb
                friction ``mu``. With k_t/k_n = 2/7 the tangential oscillation of a sticking contact between solid
                spheres (effective tangential mass (2/7) m_eff) has the normal frequency, so the tangential contact
                velocity is (nearly) reversed in a sticking collision: Walton's e_t = 1 of Section 5.3.3 ("e_t = 1"),
                up to the small lengthening of the normal contact by the dashpot; ``tests/test_homogeneous.py``
                measures e_n, e_t and mu in two-body LAMMPS collisions.
The normal dashpot is calibrated for the step actually used on the exact velocity-Verlet replica of
:mod:`lammps_inputs.contact` (the ``flow`` kind). The stiffness is the softest ``k_n`` with ``1 - f_r <= fr_tol`` at
the theory's state (Eq. 5.6, ``theory.kinetic.f_r_shear``), capped at ``kn_max`` (cost grows as k_n^(1/2)); an
explicit ``kn`` (soft regime, Fig. 5.25) overrides it. The realized f_r of the theory is recorded: granpost
compares the DEM with the theory at the same stiffness.

The run is in-process (the ``lammps`` Python module), in chunks of ``chunk_strain``; after every chunk a restart
file, the samples so far and ``state.json`` are written, so a killed run resumes from its last chunk.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from .contact import MASS, contact_model

__all__ = ["MODES", "Params", "box_for", "theory_state", "choose_kn_shear", "realize", "build_commands",
           "sampling_commands", "run_point", "SAMPLE_COLUMNS"]

MODES = ("nu", "pressure")
KT_OVER_KN = 2.0 / 7.0
ONSET_STEPS = 10        # steps per frame over which contact onsets are counted
NU0_MAX = 0.25          # random-insertion concentration before compression
#: columns of one sample row (a time average over one sample interval), in this order
SAMPLE_COLUMNS = ("strain", "pxx", "pyy", "pzz", "pxy", "pxz", "pyz",
                  "kxx", "kyy", "kzz", "kxy", "kxz", "kyz", "Z", "torque_z", "omega_z", "Ly")


@dataclass(frozen=True)
class Params:
    """One homogeneous-shear point. Lengths in d, density rho_p, time 1/gamma_dot."""

    mode: str = "nu"
    e: float = 0.7                 # normal restitution e_n (calibrated, phase-averaged)
    mu: float = 0.0                # Coulomb friction (0: gran/hooke frictionless)
    nu: float = 0.3                # imposed concentration (mode "nu"); initial guess (mode "pressure")
    sigma_dK: float | None = None  # imposed sigma_yy d/K (mode "pressure")
    N_min: int = 1000
    L_min: float = 10.0
    kn: float | None = None
    fr_tol: float = 0.04
    kn_max: float = 1e6
    nc: float = 50.0
    strain_transient: float = 20.0
    strain_production: float = 100.0
    sample_strain: float = 0.05
    frame_strain: float = 1.0
    chunk_strain: float = 20.0
    pressure_gain: float = 0.5     # fix deform/pressure gain (mode "pressure")
    seed: int = 1

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode={self.mode!r}: allowed {MODES}")
        if not 0.0 < self.e < 1.0:
            raise ValueError(f"e={self.e!r} outside the allowed range (0, 1)")
        if not 0.0 <= self.mu <= 10.0:
            raise ValueError(f"mu={self.mu!r} outside the allowed range [0, 10]")
        if not 0.0 < self.nu < 0.66:
            raise ValueError(f"nu={self.nu!r} outside the allowed range (0, 0.66)")
        if self.mode == "pressure" and not (self.sigma_dK is not None and self.sigma_dK > 0):
            raise ValueError("mode 'pressure' needs sigma_dK > 0")
        for nm in ("strain_transient", "strain_production", "sample_strain", "frame_strain", "chunk_strain"):
            if not getattr(self, nm) > 0:
                raise ValueError(f"{nm}={getattr(self, nm)!r} must be > 0")
        if self.N_min < 2 or self.L_min <= 2:
            raise ValueError(f"N_min={self.N_min!r} must be >= 2 and L_min={self.L_min!r} > 2")
        if self.kn is not None and not self.kn > 0:
            raise ValueError(f"kn={self.kn!r} must be > 0")

    @classmethod
    def from_dict(cls, d: dict) -> "Params":
        known = {f.name for f in fields(cls)}
        bad = sorted(set(d) - known)
        if bad:
            raise ValueError(f"unknown homogeneous point keys {bad}; allowed {sorted(known)}")
        return cls(**d)


def box_for(nu: float, N_min: int, L_min: float) -> tuple[int, float]:
    """(N, L): the smallest N >= N_min whose cubic box at concentration nu has side >= L_min."""
    N = max(int(N_min), int(math.ceil(nu * L_min ** 3 / MASS)))
    return N, (N * MASS / nu) ** (1.0 / 3.0)


def _material(e_eff: float, mu: float):
    """Dimensionless theory material (d = rho_p = 1) for effective restitution e_eff and friction mu (Table 4.1)."""
    from theory.materials import NU_RCP, Material, table_4_1

    if mu == 0:
        return Material(name="dem_frictionless", e_n=e_eff, e_t=1.0, mu=0.0, nu_s=NU_RCP, nu_rlp=NU_RCP,
                        tan_phi=0.0, K=1.0, d=1.0, rho_p=1.0, e_override=e_eff)
    row = table_4_1(mu)
    return Material(name=f"dem_mu{mu:g}", e_n=e_eff, e_t=1.0, mu=mu, nu_s=row["nu_s"], nu_rlp=row["nu_rlp"],
                    tan_phi=row["tan_phi"], K=1.0, d=1.0, rho_p=1.0, e_override=e_eff)


def effective_e(e: float, mu: float) -> float:
    """Jenkins-Zhang e_eff with e_t = 1 (Eq. 3.45, Section 5.3.3)."""
    from theory.kinetic import effective_restitution

    return float(effective_restitution(e, 1.0, mu))


def theory_state(nu: float, e: float, mu: float, kn: float) -> dict:
    """Theory at (nu, gamma_dot = 1, K = kn): T, sigma, tau, f_r (Eqs. 5.2-5.6), with e_eff (3.45, e_t = 1)."""
    from theory.simple_shear import concentration_imposed

    m = _material(effective_e(e, mu), mu).with_(K=float(kn))
    if nu >= m.nu_s:
        return dict(T=float("nan"), sigma=float("nan"), tau=float("nan"), f_r=float("nan"), nu_s=m.nu_s)
    s = concentration_imposed(np.array([nu]), np.array([1.0]), m)
    return dict(T=float(s["T"][0]), sigma=float(s["sigma"][0]), tau=float(s["tau"][0]), f_r=float(s["f_r"][0]),
                nu_s=m.nu_s, e_eff=m.e)


def choose_kn_shear(nu: float, e: float, mu: float, fr_tol: float, kn_max: float) -> tuple[float, str]:
    """Softest k_n with 1 - f_r <= fr_tol at the theory's homogeneous state (Eq. 5.6), capped at kn_max."""
    from .contact import choose_kn

    st = theory_state(min(nu, 0.62), e, mu, 1.0)
    if not np.isfinite(st["T"]):
        return float(kn_max), f"nu = {nu} at or above the theory's nu_s: kn = kn_max = {kn_max:g}"
    kn = choose_kn(lambda k: 1.0 - theory_state(min(nu, 0.62), e, mu, k)["f_r"], fr_tol, kn_lo=10.0, kn_hi=1e12)
    if kn > kn_max:
        fr = theory_state(nu, e, mu, kn_max)["f_r"]
        return float(kn_max), (f"softest kn with 1 - f_r <= {fr_tol}: {kn:.4g} > kn_max; kn = kn_max = {kn_max:g} "
                               f"(theory 1 - f_r = {1 - fr:.3g} there)")
    return float(kn), f"softest kn with 1 - f_r <= {fr_tol} at the theory's state (Eq. 5.6): {kn:.4g}"


def realize(p: Params) -> dict:
    """Every realized quantity of a point: box, N, contact (calibrated dashpot), dt, steps per strain unit."""
    N, L = box_for(p.nu, p.N_min, p.L_min)
    if p.kn is not None:
        kn, why = float(p.kn), f"kn = {p.kn:g} requested"
    else:
        kn, why = choose_kn_shear(p.nu, p.e, p.mu, p.fr_tol, p.kn_max)
    c = contact_model(p.e, kn=kn, nc=p.nc, calibrate=True)
    steps = lambda s: max(1, int(round(s / c.dt)))
    th = theory_state(p.nu, p.e, p.mu, kn)
    return dict(params=asdict(p), N=N, L=L, nu0=min(p.nu, NU0_MAX), kn=kn, kt=KT_OVER_KN * kn if p.mu > 0 else 0.0,
                gamma_n=c.gamma_n, gamma_n_nominal=c.gamma_n_nominal, t_c=c.t_c, dt=c.dt, e_mean_flow=c.e_mean["flow"],
                e_spread_flow=list(c.e_spread["flow"]), kn_why=why, contact_why=c.why, mass=MASS,
                e_eff=effective_e(p.e, p.mu), theory=th,
                pair_style="gran/hooke/history" if p.mu > 0 else "gran/hooke",
                steps_sample=steps(p.sample_strain), steps_frame=steps(p.frame_strain),
                steps_chunk=steps(p.chunk_strain) // steps(p.frame_strain) * steps(p.frame_strain),
                steps_transient=steps(p.strain_transient), steps_production=steps(p.strain_production))


def _pair_lines(r: dict) -> list[str]:
    """pair_style line: frictionless gran/hooke (xmu = 0) or gran/hooke/history, k_t = 2/7 k_n, dampflag 0."""
    mu = r["params"]["mu"]
    if mu > 0:
        return [f"pair_style gran/hooke/history {r['kn']!r} {r['kt']!r} {r['gamma_n']!r} 0.0 {float(mu)!r} 0",
                "pair_coeff * *"]
    return [f"pair_style gran/hooke {r['kn']!r} 0.0 {r['gamma_n']!r} 0.0 0.0 0", "pair_coeff * *"]


def build_commands(r: dict) -> list[str]:
    """Exact LAMMPS lines of a fresh start: dilute random box at nu_0, velocities with the streaming profile."""
    p = r["params"]
    L0 = (r["N"] * MASS / r["nu0"]) ** (1.0 / 3.0)
    T0 = max(r["theory"]["T"], 1e-3) if np.isfinite(r["theory"]["T"]) else 0.1
    seed = int(p["seed"])
    return ["units lj", "atom_style sphere", "dimension 3", "boundary p p p", "comm_modify vel yes",
            f"region box prism 0 {L0!r} 0 {L0!r} 0 {L0!r} 0 0 0 units box", "create_box 1 box",
            f"create_atoms 1 random {r['N']} {1000 + seed} NULL overlap 1.0 maxtry 1000",
            "set type 1 diameter 1.0", "set type 1 density 1.0",
            # T (granular) = m <v'^2>/3 per unit mass -> LAMMPS temperature m T_gran (k_B = 1)
            f"velocity all create {MASS * T0!r} {2000 + seed} dist gaussian mom yes rot yes",
            f"velocity all ramp vx 0.0 {L0!r} y 0.0 {L0!r} sum yes units box"] + _pair_lines(r)


def sampling_commands(r: dict, stage: str) -> list[str]:
    """Integrator, deformation (per stage: compress | shear | pressure), computes and the sample average."""
    p = r["params"]
    L, S = r["L"], r["steps_sample"]
    lines = ["neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes", f"timestep {r['dt']!r}",
             "fix integrate all nve/sphere"]
    if stage == "compress":
        lines.append(f"fix shear all deform 1 xy erate 1.0 x final 0.0 {L!r} y final 0.0 {L!r} z final 0.0 {L!r} "
                     "remap v flip yes")
    elif stage == "shear":
        lines.append("fix shear all deform 1 xy erate 1.0 remap v flip yes")
    elif stage == "pressure":
        P = float(p["sigma_dK"]) * r["kn"]
        lines.append(f"fix shear all deform/pressure 1 y pressure {P!r} {float(p['pressure_gain'])!r} "
                     "xy erate 1.0 remap v flip yes max/rate 0.01")
    else:
        raise ValueError(f"stage={stage!r}: allowed compress | shear | pressure")
    lines += ["compute tdef all temp/deform", "compute pr all pressure tdef",
              "compute cn all contact/atom", "compute zc all reduce ave c_cn",
              "compute tqo all property/atom tqz omegaz", "compute tq all reduce sum c_tqo[1]",
              "compute om all reduce ave c_tqo[2]", "variable Ly equal ly",
              f"fix samp all ave/time 1 {S} {S} c_pr[*] c_tdef[*] c_zc c_tq c_om v_Ly",
              "compute pl all pair/local dist dx dy dz fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 cutoff radius",
              "compute plid all property/local patom1 patom2 cutoff radius", "thermo 0"]
    if stage == "pressure":
        lines.append("fix_modify shear press pr")
    return lines


def _lmp():
    from .engine import lammps

    return lammps()


def _sample_row(lmp, strain: float) -> list[float]:
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    vals = [float(lmp.extract_fix("samp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i)) for i in range(16)]
    return [strain] + vals


def _frame(lmp, r: dict) -> dict:
    """One frame: positions, velocities, spins, box, and the contact list with LAMMPS's single() quantities."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

    nl = lmp.numpy
    n = int(lmp.extract_global("nlocal"))       # the numpy views include ghost atoms: keep the owned ones
    ids = np.array(nl.extract_atom("id")[:n], dtype=np.int64)
    order = np.argsort(ids)
    x = np.array(nl.extract_atom("x")[:n])[order]
    v = np.array(nl.extract_atom("v")[:n])[order]
    om = np.array(nl.extract_atom("omega")[:n])[order]
    box = lmp.extract_box()   # boxlo, boxhi, xy, yz, xz, periodicity, box_change
    pl = nl.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    pid = nl.extract_compute("plid", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    pl = np.zeros((0, 17)) if pl is None else np.array(pl, dtype=float).reshape(-1, 17)
    pid = np.zeros((0, 2)) if pid is None else np.array(pid, dtype=float).reshape(-1, 2)
    touching = pl[:, 0] < 1.0 if len(pl) else np.zeros(0, bool)
    return dict(x=x, v=v, omega=om, boxlo=np.array(box[0]), boxhi=np.array(box[1]), xy=float(box[2]),
                xz=float(box[4]), yz=float(box[3]), contacts=pl[touching], pairs=pid[touching].astype(np.int64),
                step=int(lmp.get_thermo("step")))


def _onsets(lmp, frame: dict, n_steps: int = 10) -> int:
    """Contacts that start during the next ``n_steps`` steps (pairs touching after a step and not before it)."""
    before = {tuple(sorted(p)) for p in frame["pairs"].tolist()}
    count = 0
    for _ in range(n_steps):
        lmp.command("run 1 post no")
        now = {tuple(sorted(p)) for p in _frame(lmp, None)["pairs"].tolist()}
        count += len(now - before)
        before = now
    return count


def _save(rundir: Path, samples: list, frames: list, state: dict) -> None:
    """Write samples, frames (npz) and state.json atomically."""
    tmp = rundir / "samples.npz.tmp"
    with open(tmp, "wb") as fh:
        np.savez(fh, samples=np.array(samples, dtype=float).reshape(-1, len(SAMPLE_COLUMNS)),
                 columns=np.array(SAMPLE_COLUMNS))
    os.replace(tmp, rundir / "samples.npz")
    tmp = rundir / "frames.npz.tmp"
    flat = {f"{k}_{i}": np.asarray(v) for i, fr in enumerate(frames) for k, v in fr.items()}
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, n=len(frames), **flat)
    os.replace(tmp, rundir / "frames.npz")
    (rundir / "state.json.tmp").write_text(json.dumps(state, indent=1, default=float))
    os.replace(rundir / "state.json.tmp", rundir / "state.json")


def load_frames(rundir) -> list[dict]:
    """Frames written by :func:`run_point` (list of dicts)."""
    z = np.load(Path(rundir) / "frames.npz")
    n = int(z["n"])
    keys = sorted({k.rsplit("_", 1)[0] for k in z.files if k != "n"})
    return [{k: z[f"{k}_{i}"] for k in keys} for i in range(n)]


def remove_mean_peculiar(lmp) -> list[float]:
    """Zero the mean velocity about the streaming profile u = y - ylo (the compression leaves an offset); returns it."""
    nl = lmp.numpy
    n = int(lmp.extract_global("nlocal"))
    x = nl.extract_atom("x")[:n]
    v = nl.extract_atom("v")[:n]      # a view on LAMMPS's own array (owned atoms): edited in place
    ylo = lmp.extract_box()[0][1]
    off = [float(np.mean(v[:, 0] - (x[:, 1] - ylo))), float(np.mean(v[:, 1])), float(np.mean(v[:, 2]))]
    v[:, 0] -= off[0]
    v[:, 1] -= off[1]
    v[:, 2] -= off[2]
    return off


def _start(lmp, r: dict, rundir: Path, state: dict) -> str:
    """Fresh start (build + compression stage) or resume from the last chunk's restart; returns the stage."""
    p = r["params"]
    if state.get("restart") and (rundir / state["restart"]).exists():
        lmp.command("atom_style sphere")
        lmp.command("comm_modify vel yes")
        lmp.command(f"read_restart {rundir / state['restart']}")
        for ln in _pair_lines(r) if p["mu"] == 0 else []:
            lmp.command(ln)
        return "pressure" if p["mode"] == "pressure" else "shear"
    for ln in build_commands(r):
        lmp.command(ln)
    if p["mode"] == "nu":
        for ln in sampling_commands(r, "compress"):
            lmp.command(ln)
        lmp.command(f"run {max(1, r['steps_transient'] // 4)}")   # compress over a quarter of the transient
        for ln in ("unfix shear", "fix shear all deform 1 xy erate 1.0 remap v flip yes"):
            lmp.command(ln)
        state["peculiar_removed"] = remove_mean_peculiar(lmp)
        return "shear"
    for ln in sampling_commands(r, "compress"):
        lmp.command(ln)
    lmp.command(f"run {max(1, r['steps_transient'] // 8)}")
    lmp.command("unfix shear")
    lmp.command(f"fix shear all deform/pressure 1 y pressure {float(p['sigma_dK']) * r['kn']!r} "
                f"{float(p['pressure_gain'])!r} xy erate 1.0 remap v flip yes max/rate 0.01")
    lmp.command("fix_modify shear press pr")
    state["peculiar_removed"] = remove_mean_peculiar(lmp)
    return "pressure"


def run_point(rundir, params: dict | Params | None = None, log=print) -> dict:
    """Run (or resume) one point into ``rundir``: point.json, samples.npz, frames.npz, state.json (status)."""
    rundir = Path(rundir)
    rundir.mkdir(parents=True, exist_ok=True)
    if params is None:
        params = json.loads((rundir / "point.json").read_text())["params"]
    p = params if isinstance(params, Params) else Params.from_dict(params)
    r = realize(p)
    (rundir / "point.json").write_text(json.dumps(r, indent=1, default=float))
    state = json.loads((rundir / "state.json").read_text()) if (rundir / "state.json").exists() else {}
    if state.get("finished"):
        if state["step"] - state["step0"] >= r["steps_transient"] + r["steps_production"]:
            return state
        state["finished"] = False        # a longer production was asked for: continue from the last chunk
    samples, frames = [], []
    if state.get("restart"):
        samples = np.load(rundir / "samples.npz")["samples"].tolist()
        frames = load_frames(rundir)
    lmp = _lmp()
    cpu0, wall0 = time.process_time(), time.time()
    try:
        stage = _start(lmp, r, rundir, state)
        if state.get("restart"):
            for ln in sampling_commands(r, stage):
                lmp.command(ln)
        _production_loop(lmp, r, rundir, state, samples, frames, stage, log)
    finally:
        lmp.close()
    state["cpu_seconds"] = state.get("cpu_seconds", 0.0) + time.process_time() - cpu0
    state["wall_seconds"] = state.get("wall_seconds", 0.0) + time.time() - wall0
    state.update(finished=True)
    _save(rundir, samples, frames, state)
    return state


def _production_loop(lmp, r, rundir, state, samples, frames, stage, log) -> None:
    """Transient then production in chunks; samples every sample interval, frames every frame interval."""
    S, F = r["steps_sample"], r["steps_frame"]
    total = r["steps_transient"] + r["steps_production"]
    step = int(lmp.get_thermo("step"))
    step0 = state.setdefault("step0", step)
    state.setdefault("production_step0", step0 + r["steps_transient"])
    cpu0 = time.process_time()
    while step - step0 < total:
        n_chunk = min(r["steps_chunk"], total - (step - step0))
        for _ in range(max(1, n_chunk // F)):
            for _ in range(F // S):
                # pre yes on every run: fix deform's erate restarts its tilt from the tilt at the run's start
                lmp.command(f"run {S} post no")
                step += S
                row = _sample_row(lmp, (step - step0) * r["dt"])
                if row[-1] > 0:           # Ly = 0: fix ave/time has not output yet (first sample after a resume)
                    samples.append(row)
            fr = _frame(lmp, r)
            fr["onsets"] = _onsets(lmp, fr, ONSET_STEPS)
            fr["onset_steps"] = ONSET_STEPS
            step += ONSET_STEPS
            fr["strain"] = (step - step0) * r["dt"]
            frames.append(fr)
        state.update(restart="restart.chunk", step=step, strain=(step - step0) * r["dt"])
        lmp.command(f"write_restart {rundir / 'restart.chunk'}")
        state["cpu_seconds_chunks"] = state.get("cpu_seconds_chunks", 0.0) + time.process_time() - cpu0
        cpu0 = time.process_time()
        _save(rundir, samples, frames, state)
        log(f"[homogeneous] {rundir.name}: strain {state['strain']:.1f} / {total * r['dt']:.1f}, "
            f"T = {np.mean([s[7] + s[8] + s[9] for s in samples[-20:]]) / (3 * r['N'] * MASS):.4g}")


def points_from_config(section: dict) -> dict[str, dict]:
    """The config's ``homogeneous:`` section -> {point name: Params dict} (mode nu: e x mu x nu x seeds;
    mode pressure: e x mu x sigma_dK x seeds)."""
    import itertools

    common = {k: section[k] for k in ("N_min", "L_min", "kn", "fr_tol", "kn_max", "nc", "strain_transient",
                                      "strain_production", "sample_strain", "frame_strain", "chunk_strain")
              if k in section}
    mode = section.get("mode", "nu")
    out = {}
    values = section.get("nu", []) if mode == "nu" else section.get("sigma_dK", [])
    for e, mu, x, seed in itertools.product(section.get("e", [0.7]), section.get("mu", [0.0]), values,
                                            section.get("seeds", [1])):
        if mode == "nu":
            pt = dict(common, mode="nu", e=float(e), mu=float(mu), nu=float(x), seed=int(seed))
            name = f"nu_e{e:g}_mu{mu:g}_nu{x:g}_s{seed}"
        else:
            pt = dict(common, mode="pressure", e=float(e), mu=float(mu), sigma_dK=float(x),
                      nu=float(section.get("nu_start", 0.5)), seed=int(seed))
            name = f"p_e{e:g}_mu{mu:g}_s{x:g}_s{seed}"
        Params.from_dict(pt)            # validate now: a bad point fails at parse time, naming the field
        out[name] = pt
    return out


def main(argv=None) -> int:
    """python -m lammps_inputs.homogeneous run RUN_DIR [--params P.json]  (resumes from the last chunk)"""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m lammps_inputs.homogeneous")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("rundir")
    r.add_argument("--params", default=None, help="JSON of Params fields (default: RUN_DIR/point.json)")
    w = sub.add_parser("params", help="validate a point's Params (JSON text) and write them to a file")
    w.add_argument("json")
    w.add_argument("-o", required=True)
    a = ap.parse_args(argv)
    if a.cmd == "params":
        pt = json.loads(a.json)
        Params.from_dict(pt)
        Path(a.o).write_text(json.dumps(pt, indent=1))
        return 0
    params = json.loads(Path(a.params).read_text()) if a.params else None
    st = run_point(a.rundir, params)
    print(json.dumps({k: st[k] for k in ("strain", "cpu_seconds", "wall_seconds") if k in st}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
