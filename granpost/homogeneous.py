r"""Measurements of homogeneous simple shear (Lees-Edwards) runs of :mod:`lammps_inputs.homogeneous`.

Units d = rho_p = gamma_dot = 1. From the sample series (LAMMPS time averages over each sample interval):

* T about the streaming profile gamma_dot y, per component ``T_ii = sum m v'_i v'_i / (N m)`` and ``T = tr/3``;
* the full stress tensor (compression positive) ``sigma_ij = P_ij`` of ``compute pressure`` built on
  ``temp/deform``: kinetic ``sum m v'v' / V`` plus contact ``sum r_ij f_ij / V``; ``p = tr sigma / 3``,
  ``tau = sigma_xy`` with the project's sign (``tau = -P_xy > 0`` for ``du/dy = gamma_dot > 0``);
* ``f1 = p/(rho_p T f_r)`` and ``f2 = tau/(rho_p d T^(1/2) gamma_dot f_r)`` (Eqs. 5.38-5.39; the model's
  collisional stresses carry f_r, Eq. 4.42-4.43, so the DEM estimate is divided by f_r of Eq. 4.23 at the
  measured T and the run's k_n; f_r -> 1 for rigid spheres, where this is the thesis's definition);
  ``L = f3 f_r T^(3/2)/(tau gamma_dot)`` (Eq. 5.40: the energy balance tau gamma_dot = Gamma_col of Eq. 4.44,
  f3 of Eq. 4.48 at the measured nu); the ``_raw`` variants use f_r = 1 as printed;
  ``T/(d gamma_dot)^2``, ``sigma/(rho_p d^2 gamma_dot^2)``, ``tau/sigma``, coordination number Z;
* the antisymmetric stress ``sigma_yx - sigma_xy = sum torque_z / V`` (from LAMMPS's torques; 0 for frictionless).

Errors: ratios are formed after time averaging and their errors come from reblocking the ratio of block means
(:mod:`granpost.blocking`). From the frames (instantaneous snapshots every ``frame_strain``):

* the mean velocity profile about gamma_dot (y - ylo) in y slices (the Lees-Edwards images make ``u(y + Ly) =
  u(y) + gamma_dot Ly``, so a profile with zero peculiar mean in every slice and slope gamma_dot is the check);
* the collisional dissipation rate from the contacts, ``D = sum m_eff gamma_n v_n^2 - sum f_t . v_t,c`` (normal
  dashpot power plus the work of the tangential force on the contact-point slip, which in steady state is what
  the spring and Coulomb sliding dissipate), to be compared with ``tau gamma_dot V``;
* contact onsets over one step: collision rate, mean contact duration ``n_contacts / rate`` against the flight
  time ``N/(2 rate) - duration`` (ratio to compare with ``1/f_r - 1``, the f_r check);
* Steinhardt Q6 (global, bonds within 1.35 d) and the ten Wolde solid-like fraction (d6 > 0.7, >= 7 bonds), so
  that ordered states are flagged (``status = "ordered"``) rather than averaged silently.

Replica-calibrated errors (``summary``): block and frame-scatter errors miss the slow collective modes of the
periodic box, so seed replicas of a point disagree by more than them (measured at e = 0.7: F = 2.0-2.4 on T, 1.4-2.5
on p, 20 seeds at seven nu). For
every quantity q in CALIBRATED, the replicas' chi2 against their own errors (granpost.replicas.replica_factor,
R - 1 dof per point) is pooled per nu band (CALIBRATION_BANDS), F = (chi2/dof)^1/2 with a 68 % interval from the
chi2 distribution; each point's ``q_err`` is its block error (combined over its seeds) x max(1, F), and the
block error stays in ``q_err_block`` (:func:`calibrate_errors`). Bands, not single points, because R = 2-3
seeds give F to +-40-70 % per point; a band's F is applied to every e, mu and mode, although the replicas are
at e = 0.7, mu = 0, fixed nu (the shipped file REPLICA_SEEDS_FILE, or the run's own seeds).
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .blocking import StreamingBlocker

__all__ = ["SUMMARY_COLUMNS", "CALIBRATED", "CALIBRATION_BANDS", "REPLICA_SEEDS_FILE", "ORDER_Q6", "BOND_CUTOFF",
           "series", "blocked_scalars", "q6_order", "velocity_profile", "dissipation_rate", "contact_times",
           "theory_point", "measure_point", "write_point_h5", "read_point_h5", "replica_calibration",
           "calibrate_errors", "calibration_table", "read_summary", "write_summary", "summarize"]

#: quantities whose ``<q>_err`` column is calibrated on the seed-replica scatter (see :func:`calibrate_errors`);
#: the uncalibrated (block or frame-scatter) error is kept as ``<q>_err_block``
CALIBRATED = ("nu", "T", "p", "sigma_yy", "sigma_xy", "tau_over_p", "f1", "f2", "L", "D_over_tau_gd", "u_slope")
#: nu bands (edges) over which the replica chi2 is pooled: dilute-moderate, dense (replicas measured at e = 0.7, mu = 0)
CALIBRATION_BANDS = (0.0, 0.25, 0.66)
#: per-seed summary rows of the shipped seed replicas (written by ``summary --seeds-out``), the default calibration
REPLICA_SEEDS_FILE = Path(__file__).resolve().parent / "data" / "homogeneous_replica_seeds.csv"
#: columns of <results>/homogeneous/summary.csv (defined once here)
SUMMARY_COLUMNS = ("mode", "e", "mu", "e_eff", "kn", "N", "nu", "nu_err", "gamma_dot", "T", "T_err", "T_xx",
                   "T_yy", "T_zz", "p", "p_err", "sigma_xx", "sigma_yy", "sigma_yy_err", "sigma_zz", "sigma_xy",
                   "sigma_xy_err", "tau_over_p", "tau_over_p_err", "f_r", "f1", "f1_err", "f2", "f2_err",
                   "L", "L_err", "f1_raw", "f2_raw", "L_raw", "Z", "q6", "solid_fraction", "D_over_tau_gd",
                   "D_over_tau_gd_err", "duration_over_flight", "theory_duration_over_flight",
                   "duration_over_tc", "u_peculiar_max", "u_peculiar_rms_z", "occupancy_rms_z", "u_slope",
                   "u_slope_err", "stress_asym", "strain_production",
                   "cpu_seconds", "T_th", "p_th", "tau_over_p_th", "f1_th", "f2_th", "L_th", "sigma_dK", "I",
                   "tau_over_sigma_yy", "replicas", "status") + tuple(q + "_err_block" for q in CALIBRATED) + (
                   "err_calibration",)
_TEXT_COLUMNS = ("mode", "status", "err_calibration")
ORDER_Q6 = 0.15          # global Q6 above max(this, 4/sqrt(bonds)): ordered (random: 1/sqrt(bonds); fcc 0.575)
BOND_CUTOFF = 1.35       # bond length for Q6 (d), as the Couette core check (LAMMPS_NOTES)
_SAMPLE_IDX = dict(strain=0, pxx=1, pyy=2, pzz=3, pxy=4, pxz=5, pyz=6, kxx=7, kyy=8, kzz=9, kxy=10,
                   Z=13, torque_z=14, omega_z=15, Ly=16)


def series(samples: np.ndarray, point: dict) -> dict:
    """Per-sample physical series (production window only): T components, stresses, nu, Z, torque/V."""
    s = np.asarray(samples, dtype=float)
    t0 = point["params"]["strain_transient"]
    # Ly = 0: a sample taken before fix ave/time's first output (the first one after a resume): no data
    s = s[(s[:, 0] > t0) & (s[:, _SAMPLE_IDX["Ly"]] > 0)]
    if len(s) < 16:
        raise ValueError(f"only {len(s)} production samples (need >= 16): run longer than strain_transient = {t0}")
    N, m, L = point["N"], point["mass"], point["L"]
    c = {k: s[:, i] for k, i in _SAMPLE_IDX.items()}
    V = L * c["Ly"] * L
    out = dict(strain=c["strain"], nu=N * m / V, Z=c["Z"], torque_over_V=c["torque_z"] / V, omega_z=c["omega_z"])
    for a in ("xx", "yy", "zz"):
        out["T_" + a] = c["k" + a] / (N * m)
        out["sigma_" + a] = c["p" + a]
        out["sigma_kin_" + a] = c["k" + a] / V
    out["T"] = (out["T_xx"] + out["T_yy"] + out["T_zz"]) / 3.0
    out["sigma_xy"] = -c["pxy"]
    out["sigma_kin_xy"] = -c["kxy"] / V
    out["p"] = (out["sigma_xx"] + out["sigma_yy"] + out["sigma_zz"]) / 3.0
    return out


_BASE = ("T", "T_xx", "T_yy", "T_zz", "p", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "nu", "Z",
         "torque_over_V", "sigma_kin_xy", "omega_z")


def _derived(point: dict, g0: str = "thesis"):
    """Estimator g(mean of base series) -> base + derived (f_r, f1, f2, L, their raw forms, tau/p)."""
    from theory import kinetic as kin

    kn, e_eff, nu_s = point["kn"], point["e_eff"], point["theory"]["nu_s"]
    ib = {k: i for i, k in enumerate(_BASE)}

    def g(a):
        T, p, tau, nu = a[ib["T"]], a[ib["p"]], a[ib["sigma_xy"]], a[ib["nu"]]
        nu_c = float(np.clip(nu, 1e-4, nu_s * (1 - 1e-9)))
        fr = float(kin.f_r_temperature(nu_c, T, kn, 1.0, 1.0, nu_s=nu_s, g0=g0)) if T > 0 else np.nan
        f3 = float(kin.functions(nu_c, e_eff, nu_s, g0=g0)["f3"])
        f1r, f2r = p / T, tau / math.sqrt(T) if T > 0 else np.nan
        Lr = f3 * T ** 1.5 / tau if tau > 0 and T > 0 else np.nan
        return np.concatenate([a, [fr, f1r / fr, f2r / fr, Lr * fr, f1r, f2r, Lr, tau / p]])

    return g, list(_BASE) + ["f_r", "f1", "f2", "L", "f1_raw", "f2_raw", "L_raw", "tau_over_p"]


def blocked_scalars(ser: dict, point: dict, g0: str = "thesis") -> dict:
    """Time-averaged values with reblocking errors of every base and derived scalar: {name: (value, err)}."""
    g, names = _derived(point, g0)
    b = StreamingBlocker(g)
    for row in np.column_stack([ser[k] for k in _BASE]):
        b.push(row)
    res = b.result(min_blocks=8)
    return {k: (float(res.value[i]), float(res.err[i])) for i, k in enumerate(names)} | {
        "_converged": bool(np.all(res.converged[:len(_BASE)]))}


def _box_vectors(fr: dict) -> np.ndarray:
    lo, hi = fr["boxlo"], fr["boxhi"]
    Lx, Ly, Lz = hi - lo
    return np.array([[Lx, 0, 0], [float(fr["xy"]), Ly, 0], [float(fr["xz"]), float(fr["yz"]), Lz]])


def _bonds(fr: dict, rc: float):
    """All pairs (i, j, r_ij) with |r_ij| < rc, periodic images of the triclinic box included (each pair twice)."""
    from scipy.spatial import cKDTree

    x = np.asarray(fr["x"], dtype=float)
    H = _box_vectors(fr)
    sh = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], dtype=float) @ H
    img = (x[None, :, :] + sh[:, None, :]).reshape(-1, 3)
    lists = cKDTree(img).query_ball_point(x, rc)
    i = np.repeat(np.arange(len(x)), [len(l) for l in lists])
    jj = np.concatenate([np.asarray(l, dtype=np.int64) for l in lists])
    r = img[jj] - x[i]
    keep = np.einsum("ij,ij->i", r, r) > 1e-12
    return i[keep], (jj % len(x))[keep], r[keep]


def q6_order(fr: dict, rc: float = BOND_CUTOFF, per_sphere: bool = False) -> dict:
    """Global Steinhardt Q6 (bond average), mean local q6 and ten Wolde solid-like fraction of one frame
    (``per_sphere``: also each sphere's local q6 and solid-like flag, arrays "q6" and "solid")."""
    from scipy.special import sph_harm_y

    i, j, r = _bonds(fr, rc)
    N = len(fr["x"])
    if len(i) == 0:
        return dict(Q6=0.0, q6_local=0.0, solid_fraction=0.0, n_bonds=0)
    d = np.linalg.norm(r, axis=1)
    theta = np.arccos(np.clip(r[:, 2] / d, -1, 1))
    phi = np.arctan2(r[:, 1], r[:, 0])
    Y = np.stack([sph_harm_y(6, m, theta, phi) for m in range(-6, 7)], axis=1)      # (bonds, 13)
    Q6 = math.sqrt(4 * math.pi / 13 * np.sum(np.abs(Y.mean(axis=0)) ** 2))
    nb = np.bincount(i, minlength=N).astype(float)
    qlm = np.stack([np.bincount(i, weights=Y[:, k].real, minlength=N)
                    + 1j * np.bincount(i, weights=Y[:, k].imag, minlength=N) for k in range(13)], axis=1)
    qlm /= np.maximum(nb, 1)[:, None]
    norm = np.linalg.norm(qlm, axis=1)
    ql = np.sqrt(4 * math.pi / 13) * norm
    with np.errstate(invalid="ignore", divide="ignore"):
        d6 = np.real(np.sum(qlm[i] * np.conj(qlm[j]), axis=1)) / (norm[i] * norm[j])
    nsolid_bonds = np.bincount(i, weights=(d6 > 0.7).astype(float), minlength=N)
    out = dict(Q6=float(Q6), q6_local=float(np.mean(ql[nb > 0])) if np.any(nb > 0) else 0.0,
               solid_fraction=float(np.mean(nsolid_bonds >= 7)), n_bonds=int(len(i)))
    if per_sphere:
        out.update(q6=ql, solid=nsolid_bonds >= 7)
    return out


def velocity_profile(frames: list, n_slices: int = 10) -> dict:
    """Mean peculiar velocity u_x - gamma_dot (y - ylo) per y slice over frames, its frame-scatter error, and slope."""
    prof = []
    slopes = []
    counts = []
    for fr in frames:
        lo, hi = fr["boxlo"], fr["boxhi"]
        s = np.clip((fr["x"][:, 1] - lo[1]) / (hi[1] - lo[1]), 0, 1 - 1e-12)
        k = (s * n_slices).astype(int)
        up = fr["v"][:, 0] - (fr["x"][:, 1] - lo[1])
        cnt = np.bincount(k, minlength=n_slices)
        counts.append(cnt)
        prof.append(np.bincount(k, weights=up, minlength=n_slices) / np.maximum(cnt, 1))
        slopes.append(np.polyfit(fr["x"][:, 1] - lo[1], fr["v"][:, 0], 1)[0])
    P = np.array(prof)
    n = len(P)
    C = np.array(counts, dtype=float)
    # time-averaged slice occupancy against uniform: its frame-scatter error; large z = a standing density layer
    occ = C.mean(axis=0) / C.mean()
    occ_err = C.std(axis=0, ddof=1) / math.sqrt(max(n - 1, 1)) / C.mean()
    return dict(u_peculiar=P.mean(axis=0), u_peculiar_err=P.std(axis=0, ddof=1) / math.sqrt(max(n - 1, 1)),
                occupancy=occ, occupancy_err=occ_err,
                slope=float(np.mean(slopes)), slope_err=float(np.std(slopes, ddof=1) / math.sqrt(max(n - 1, 1))))


def dissipation_rate(fr: dict, point: dict) -> float:
    """Collisional dissipation rate of one frame: sum m_eff gamma_n v_n^2 - sum f_t . v_t at the contact point."""
    c = fr["contacts"]
    if len(c) == 0:
        return 0.0
    meff = point["mass"] / 2.0
    vn = c[:, 11:14]
    D = meff * point["gamma_n"] * np.einsum("ij,ij->i", vn, vn).sum()
    if point["params"]["mu"] > 0:
        ids = fr["pairs"] - 1
        om = np.asarray(fr["omega"])
        dl = c[:, 1:4]
        r = c[:, 0:1]
        wr = 0.5 * (om[ids[:, 0]] + om[ids[:, 1]]) / r          # radius 1/2 each
        vtr = c[:, 14:17] + np.cross(dl, wr)
        D -= np.einsum("ij,ij->i", c[:, 7:10], vtr).sum()
    return float(D)


def contact_times(frames: list, point: dict) -> dict:
    """Collision rate R, mean contact duration n_contacts/R and mean free time N/(2R) from onsets per step.

    ``duration_over_flight`` = duration / free time = omega t_contact with omega = 2R/N the collision frequency of a
    sphere; for binary collisions of duration t_c it is what ``1/f_r - 1`` of Eq. 4.23 models (f_r = fraction of
    time in free flight)."""
    n_c = float(np.mean([len(f["contacts"]) for f in frames]))
    ons = np.array([float(f["onsets"]) / float(f.get("onset_steps", 1)) for f in frames])
    rate = ons.mean() / point["dt"]
    if rate <= 0:
        return dict(rate=0.0, duration=float("nan"), flight=float("nan"), duration_over_flight=float("nan"))
    dur = n_c / rate
    flight = point["N"] / (2.0 * rate)
    return dict(rate=float(rate), rate_err=float(ons.std(ddof=1) / math.sqrt(len(ons)) / point["dt"]),
                duration=float(dur), flight=float(flight), duration_over_flight=float(dur / flight),
                duration_over_tc=float(dur / point["t_c"]), n_contacts=n_c)


def theory_point(nu: float, e: float, mu: float, kn: float | None, g0: str = "thesis") -> dict:
    """Theory at (nu, gamma_dot = 1): f1, f2, f3, L (5.4), T, sigma, tau/sigma (5.2-5.6) at stiffness kn (None: rigid)."""
    from lammps_inputs.homogeneous import _material, effective_e
    from theory import kinetic as kin
    from theory.simple_shear import concentration_imposed

    e_eff = effective_e(e, mu)
    m = _material(e_eff, mu).with_(K=float(kn) if kn else 1e30)
    if not 0 < nu < m.nu_s:
        return dict(f1=np.nan, f2=np.nan, f3=np.nan, L=np.nan, T=np.nan, sigma=np.nan, ratio=np.nan, f_r=np.nan)
    fn = kin.functions(nu, e_eff, m.nu_s, g0=g0)
    s = concentration_imposed(np.array([nu]), np.array([1.0]), m, g0=g0)
    return dict(f1=float(fn["f1"]), f2=float(fn["f2"]), f3=float(fn["f3"]),
                L=float(kin.correlation_length_shear(nu, e_eff)), T=float(s["T"][0]), sigma=float(s["sigma"][0]),
                ratio=float(s["ratio"][0]), f_r=float(s["f_r"][0]), e_eff=e_eff)


def _steady_status(ser: dict, point: dict) -> tuple[str, str]:
    """'steady' unless T or p drift over the production window by more than 3 errors and 2 % (fit_line)."""
    from lammps_inputs.steady import fit_line

    x = ser["strain"]
    dt = float(np.median(np.diff(x)))
    why = []
    for k in ("T", "p"):
        a, _, ea = fit_line(x, ser[k], dt)
        drift = a * (x[-1] - x[0]) / np.mean(ser[k])
        if abs(a) > 3 * ea and abs(drift) > 0.02:
            why.append(f"{k} drifts by {100 * drift:+.1f} % over the window (slope {a:.3g} +- {ea:.2g})")
    return ("not_steady", "; ".join(why)) if why else ("steady", "T and p drift < 2 % or within 3 errors")


def measure_point(rundir) -> dict:
    """Every measurement of one run directory (point.json, samples.npz, frames.npz, state.json) and the theory."""
    from lammps_inputs.homogeneous import load_frames

    rundir = Path(rundir)
    point = json.loads((rundir / "point.json").read_text())
    state = json.loads((rundir / "state.json").read_text())
    ser = series(np.load(rundir / "samples.npz")["samples"], point)
    sc = blocked_scalars(ser, point)
    t0 = point["params"]["strain_transient"]
    frames = [f for f in load_frames(rundir) if float(f["strain"]) > t0]
    if len(frames) < 4:
        raise ValueError(f"{rundir}: only {len(frames)} production frames (need >= 4)")
    late = frames[len(frames) // 2:]
    order = [q6_order(f) for f in late[:: max(1, len(late) // 10)]]
    prof = velocity_profile(frames)
    D = np.array([dissipation_rate(f, point) for f in frames])
    V = np.array([np.prod(f["boxhi"] - f["boxlo"]) for f in frames])
    ct = contact_times(frames, point)
    p = point["params"]
    th = theory_point(sc["nu"][0], p["e"], p["mu"], point["kn"])
    th_rigid = theory_point(sc["nu"][0], p["e"], p["mu"], None)
    tau, tau_e = sc["sigma_xy"]
    DV = D / V
    status, why = _steady_status(ser, point)
    q6 = float(np.mean([o["Q6"] for o in order]))
    solid = float(np.mean([o["solid_fraction"] for o in order]))
    q6_cut = max(ORDER_Q6, 4.0 / math.sqrt(max(1, min(o["n_bonds"] for o in order))))  # random bonds: 1/sqrt(n)
    if q6 > q6_cut:
        status, why = "ordered", f"global Q6 = {q6:.3f} > {q6_cut:.3f} ({why})"
    fr_m = sc["f_r"][0]
    return dict(point=point, state=state, scalars=sc, profile=prof, contact_times=ct, q6=q6, solid_fraction=solid,
                q6_local=float(np.mean([o["q6_local"] for o in order])),
                D_over_V=float(DV.mean()), D_over_V_err=float(DV.std(ddof=1) / math.sqrt(len(DV))),
                D_over_tau_gd=float(DV.mean() / tau), D_over_tau_gd_err=float(math.hypot(
                    DV.std(ddof=1) / math.sqrt(len(DV)) / tau, DV.mean() * tau_e / tau ** 2)),
                theory=th, theory_rigid=th_rigid, theory_duration_over_flight=float(1 / fr_m - 1),
                status=status, reason=why, series=ser,
                strain_production=float(ser["strain"][-1] - ser["strain"][0]))


def summary_row(m: dict) -> dict:
    """One summary.csv row (SUMMARY_COLUMNS) of a measure_point result."""
    p, pt, sc, th = m["point"]["params"], m["point"], m["scalars"], m["theory"]
    v = lambda k: sc[k][0]
    er = lambda k: sc[k][1]
    row = dict(mode=p["mode"], e=p["e"], mu=p["mu"], e_eff=pt["e_eff"], kn=pt["kn"], N=pt["N"], nu=v("nu"),
               nu_err=er("nu"), gamma_dot=1.0, T=v("T"), T_err=er("T"), T_xx=v("T_xx"), T_yy=v("T_yy"),
               T_zz=v("T_zz"), p=v("p"), p_err=er("p"), sigma_xx=v("sigma_xx"), sigma_yy=v("sigma_yy"),
               sigma_yy_err=er("sigma_yy"), sigma_zz=v("sigma_zz"), sigma_xy=v("sigma_xy"),
               sigma_xy_err=er("sigma_xy"), tau_over_p=v("tau_over_p"), tau_over_p_err=er("tau_over_p"),
               f_r=v("f_r"), f1=v("f1"), f1_err=er("f1"), f2=v("f2"), f2_err=er("f2"), L=v("L"), L_err=er("L"),
               f1_raw=v("f1_raw"), f2_raw=v("f2_raw"), L_raw=v("L_raw"), Z=v("Z"), q6=m["q6"],
               solid_fraction=m["solid_fraction"], D_over_tau_gd=m["D_over_tau_gd"],
               D_over_tau_gd_err=m["D_over_tau_gd_err"],
               duration_over_flight=m["contact_times"]["duration_over_flight"],
               theory_duration_over_flight=m["theory_duration_over_flight"],
               duration_over_tc=m["contact_times"].get("duration_over_tc", float("nan")),
               u_peculiar_max=float(np.max(np.abs(m["profile"]["u_peculiar"]))),
               u_peculiar_rms_z=float(np.sqrt(np.mean((m["profile"]["u_peculiar"] / m["profile"]["u_peculiar_err"]) ** 2))),
               occupancy_rms_z=float(np.sqrt(np.mean(((m["profile"]["occupancy"] - 1) / m["profile"]["occupancy_err"]) ** 2))),
               u_slope=m["profile"]["slope"], u_slope_err=m["profile"]["slope_err"],
               stress_asym=float(v("torque_over_V") / v("sigma_xy")), strain_production=m["strain_production"],
               cpu_seconds=m["state"].get("cpu_seconds", float("nan")), T_th=th["T"], p_th=th["sigma"],
               tau_over_p_th=th["ratio"], f1_th=th["f1"], f2_th=th["f2"], L_th=th["L"],
               sigma_dK=v("sigma_yy") / pt["kn"], I=math.sqrt(v("nu") / v("sigma_yy")),       # Eq. 5.14, gd = d = 1
               tau_over_sigma_yy=v("sigma_xy") / v("sigma_yy"), replicas=1, status=m["status"])
    row.update({q + "_err_block": row[q + "_err"] for q in CALIBRATED}, err_calibration="block")
    return {k: row[k] for k in SUMMARY_COLUMNS}


def write_point_h5(m: dict, path) -> None:
    """Per-point HDF5: /scalars (value, value_err attrs), /series, /profile, /theory, /theory_rigid, json attrs."""
    import h5py

    path = Path(path)
    tmp = path.with_suffix(".h5.tmp")
    with h5py.File(tmp, "w") as h:
        g = h.create_group("scalars")
        for k, (val, err) in ((k, v) for k, v in m["scalars"].items() if not k.startswith("_")):
            g.attrs[k] = val
            g.attrs[k + "_err"] = err
        for k, val in summary_row(m).items():
            h.attrs[k] = val
        for grp in ("series", "profile"):
            gg = h.create_group(grp)
            for k, val in m[grp].items():
                gg.create_dataset(k, data=np.asarray(val))
        for grp in ("theory", "theory_rigid", "contact_times"):
            gg = h.create_group(grp)
            for k, val in m[grp].items():
                gg.attrs[k] = val
        h.attrs["point_json"] = json.dumps(m["point"], default=float)
        h.attrs["reason"] = m["reason"]
    tmp.replace(path)


def read_point_h5(path) -> dict:
    """The summary row stored in a per-point HDF5 file."""
    import h5py

    with h5py.File(path, "r") as h:
        row = {k: (h.attrs[k].decode() if isinstance(h.attrs[k], bytes) else h.attrs[k])
               for k in SUMMARY_COLUMNS if k in h.attrs}
    # files written before the calibration columns existed: their errors are the raw block errors
    row.update({q + "_err_block": row[q + "_err"] for q in CALIBRATED if q + "_err_block" not in row})
    row.setdefault("err_calibration", "block")
    missing = [k for k in SUMMARY_COLUMNS if k not in row]
    if missing:
        raise ValueError(f"{path}: summary attributes {missing} missing (not a granpost.homogeneous point file?)")
    return row


def _same_point(r: dict, o: dict) -> bool:
    """Seed replicas of one point share mode, e, mu, k_n and nu (fixed nu) or sigma_dK (fixed pressure; measured,
    so within 5 %); compared with tolerances, as values read back from summary.csv carry 6 digits."""
    if (str(r["mode"]), float(r["e"]), float(r["mu"])) != (str(o["mode"]), float(o["e"]), float(o["mu"])):
        return False
    if not math.isclose(float(r["kn"]), float(o["kn"]), rel_tol=1e-4):
        return False
    if r["mode"] == "nu":
        return abs(float(r["nu"]) - float(o["nu"])) < 5e-3
    return math.isclose(float(r["sigma_dK"]), float(o["sigma_dK"]), rel_tol=0.05)


def _band(nu: float) -> int:
    """Index of the CALIBRATION_BANDS interval holding nu."""
    edges = CALIBRATION_BANDS
    if not edges[0] <= nu < edges[-1]:
        raise ValueError(f"nu = {nu} outside the calibration bands [{edges[0]}, {edges[-1]})")
    return int(np.searchsorted(edges, nu, side="right") - 1)


def _groups(rows: list[dict]) -> list[list[dict]]:
    """Rows grouped by point (:func:`_same_point`), duplicates dropped: the same run listed twice, or rerun with
    the same seed (equal T, p, sigma_xy, sigma_yy; its CPU time may differ), is not a replica."""
    groups: list[list[dict]] = []
    for r in rows:
        g = next((g for g in groups if _same_point(g[0], r)), None)
        if g is None:
            groups.append([r])
        elif not any(all(math.isclose(float(r[k]), float(o[k]), rel_tol=1e-5, abs_tol=1e-12)
                         for k in ("T", "p", "sigma_xy", "sigma_yy")) for o in g):
            g.append(r)
    return groups


def replica_calibration(rows: list[dict]) -> dict:
    """Replica factors pooled per nu band: {band: {q: dict(F, F_lo, F_hi, chi2, dof, groups)}} (module docstring).

    Points with >= 2 seeds and no ordered seed calibrate, drifting ('not_steady') seeds included: the drifts are
    the slow modes the block errors miss and are themselves seed-dependent (measured at e = 0.7: one of three
    seeds drifts by 5-6 % at nu = 0.05, two of three by 4-9 % at nu = 0.3, over 20 strain units). Per
    quantity q and point, granpost.replicas.replica_factor gives chi2 and dof = R - 1 of the seeds against their
    uncalibrated errors; chi2 and dof are summed over the band's points, F = (chi2/dof)^1/2, and [F_lo, F_hi] is
    its 68 % interval from the chi2 distribution with that dof (few replicas: wide)."""
    from scipy.stats import chi2 as chi2_dist

    from .replicas import replica_factor

    pool: dict = {}
    for g in _groups(rows):
        if len(g) < 2 or any(r["status"] == "ordered" for r in g):
            continue
        band = pool.setdefault(_band(float(g[0]["nu"])), {})
        for q in CALIBRATED:
            x = np.array([[float(r[q])] for r in g])
            e = np.array([[float(r[q + "_err_block"])] for r in g])
            _, c2, dof = replica_factor(x, e)
            if dof > 0:
                acc = band.setdefault(q, dict(chi2=0.0, dof=0, groups=0))
                acc.update(chi2=acc["chi2"] + c2, dof=acc["dof"] + dof, groups=acc["groups"] + 1)
    for band in pool.values():
        for acc in band.values():
            c2, k = acc["chi2"], acc["dof"]
            acc.update(F=math.sqrt(c2 / k), F_lo=math.sqrt(c2 / chi2_dist.ppf(0.84, k)),
                       F_hi=math.sqrt(c2 / chi2_dist.ppf(0.16, k)))
    return pool


def _factor(cal: dict, nu: float, q: str) -> tuple[float, str]:
    """max(1, F) of quantity q in nu's band; a quantity without replica data (nu_err at fixed nu) takes the band's
    largest F; a band without replicas: 1 and 'none'."""
    band = cal.get(_band(nu), {})
    if not band:
        return 1.0, "none"
    if q in band:
        return max(1.0, band[q]["F"]), "F"
    return max(1.0, max(a["F"] for a in band.values())), "band max F"


def calibrate_errors(rows: list[dict], calibration: dict | None = None) -> list[dict]:
    """Summary rows with honest errors: seed replicas combined, every <q>_err (q in CALIBRATED) scaled by the
    nu band's replica factor; the uncalibrated error kept as <q>_err_block.

    A point with R seeds: means of every numeric column, <q>_err_block = (mean e^2 / R)^1/2 and <q>_err =
    <q>_err_block max(1, F) with the band's pooled F (:func:`replica_calibration`), or the point's own F
    (R - 1 dof, granpost.replicas) when its band has no calibration; status the worst of the seeds (ordered >
    not_steady > steady). A single seed: <q>_err = block error x max(1, F) of its band (F < 1 never shrinks an
    error). ``calibration`` defaults to :func:`replica_calibration` of ``rows``; ``err_calibration`` says which."""
    from .replicas import replica_factor

    cal = replica_calibration(rows) if calibration is None else calibration
    rank = {"steady": 0, "not_steady": 1, "ordered": 2}
    out = []
    for g in _groups(rows):
        c = dict(g[0])
        R = len(g)
        if R > 1:
            for k in SUMMARY_COLUMNS:
                if k in _TEXT_COLUMNS or k.endswith("_err"):
                    continue
                vals = [float(r[k]) for r in g]
                if len(set(vals)) > 1:
                    c[k] = float(np.mean(vals))          # (a column the seeds share, e.g. e, keeps its value)
            c["status"] = max((r["status"] for r in g), key=lambda s: rank.get(s, 1))
        c["replicas"] = R
        lo, hi = CALIBRATION_BANDS[_band(float(c["nu"]))], CALIBRATION_BANDS[_band(float(c["nu"])) + 1]
        how = set()
        for q in CALIBRATED:
            e = np.array([float(r[q + "_err_block"]) for r in g])
            block = float(np.sqrt(np.mean(e ** 2) / R))
            f, src = _factor(cal, float(c["nu"]), q)
            if src == "none" and R > 1 and np.all(e > 0):
                own = replica_factor(np.array([[float(r[q])] for r in g]), e[:, None])[0]
                f, src = max(1.0, own), "own seeds' F"
            c[q + "_err_block"], c[q + "_err"] = block, block * f
            if block > 0:                    # (nu_err = 0 at fixed nu: nothing to calibrate)
                how.add(src)
        c["err_calibration"] = (f"{R} seeds; " if R > 1 else "") + (
            "block errors (no replicas in nu band)" if how <= {"none"} else
            f"x max(1, F) of nu band [{lo:g}, {hi:g}) ({'; '.join(sorted(how))})")
        out.append(c)
    return out


def combine_seeds(rows: list[dict]) -> list[dict]:
    """Seed replicas combined, errors calibrated on their own scatter: :func:`calibrate_errors` of rows alone."""
    return calibrate_errors(rows)


def calibration_table(cal: dict) -> str:
    """Printed replica calibration: per band and quantity F with its 68 % interval, chi2 dof and points."""
    lines = ["nu band | quantity: F [68 % interval] (dof, points)"]
    for b in sorted(cal):
        lo, hi = CALIBRATION_BANDS[b], CALIBRATION_BANDS[b + 1]
        cells = [f"{q} {a['F']:.2f} [{a['F_lo']:.2f}, {a['F_hi']:.2f}] ({a['dof']}, {a['groups']})"
                 for q, a in cal[b].items()]
        lines.append(f"[{lo:g}, {hi:g}) | " + "; ".join(cells))
    return "\n".join(lines)


def read_summary(path) -> list[dict]:
    """Rows of a summary.csv (SUMMARY_COLUMNS; numbers as float, text columns as str)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and set(SUMMARY_COLUMNS) - set(rows[0]):
        raise ValueError(f"{path}: columns {sorted(set(SUMMARY_COLUMNS) - set(rows[0]))} missing")
    return [{k: (r[k] if k in _TEXT_COLUMNS else float(r[k])) for k in SUMMARY_COLUMNS} for r in rows]


def write_summary(rows: list[dict], path) -> None:
    """summary.csv with SUMMARY_COLUMNS, rows sorted by mode, mu, e, nu."""
    rows = sorted(rows, key=lambda r: (str(r["mode"]), float(r["mu"]), float(r["e"]), float(r["nu"])))
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(SUMMARY_COLUMNS))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{float(r[k]):.6g}" if isinstance(r[k], (float, np.floating)) else r[k])
                        for k in SUMMARY_COLUMNS})


def summarize(points, out, calibration=REPLICA_SEEDS_FILE, seeds_out=None, log=print) -> list[dict]:
    """Per-point files -> summary.csv with calibrated errors (:func:`calibrate_errors`); the calibration pools the
    seed replicas among ``points`` with those of the per-seed CSV ``calibration`` (None: the points' own only).
    ``seeds_out``: the uncombined rows of the points that have several seeds (a calibration file)."""
    rows = [read_point_h5(p) for p in points]
    extra = []
    if calibration is not None:
        if not Path(calibration).is_file():
            raise FileNotFoundError(f"replica calibration file {calibration} not found (--calibration none: "
                                    f"calibrate on the points' own seeds only)")
        extra = read_summary(calibration)
    cal = replica_calibration(rows + extra)
    write_summary(calibrate_errors(rows, cal), out)
    if seeds_out:
        write_summary([r for g in _groups(rows) if len(g) > 1 for r in g], seeds_out)
    log(f"{out}: {len(rows)} point files; replica calibration from "
        f"{'the points and ' + str(calibration) if calibration else 'the points alone'}:\n" + calibration_table(cal))
    return rows


def main(argv=None) -> int:
    """python -m granpost.homogeneous point RUN -o point.h5 | summary P1.h5 ... -o summary.csv [--calibration F]"""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m granpost.homogeneous")
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("point")
    a.add_argument("rundir")
    a.add_argument("-o", required=True)
    b = sub.add_parser("summary", help="point files -> summary.csv, seeds combined, errors replica-calibrated")
    b.add_argument("points", nargs="+")
    b.add_argument("-o", required=True)
    b.add_argument("--calibration", default=str(REPLICA_SEEDS_FILE),
                   help="per-seed summary CSV of seed replicas pooled into the calibration (default: the shipped "
                        "granpost/data/homogeneous_replica_seeds.csv; 'none': the points' own seeds only)")
    b.add_argument("--seeds-out", default=None, help="write the uncombined rows of multi-seed points here")
    args = ap.parse_args(argv)
    if args.cmd == "point":
        write_point_h5(measure_point(args.rundir), args.o)
        return 0
    try:
        summarize(args.points, args.o, None if args.calibration == "none" else args.calibration, args.seeds_out)
    except (ValueError, FileNotFoundError) as exc:
        print(f"granpost.homogeneous summary: error: {exc}")
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
