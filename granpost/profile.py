"""A DEM run directory -> one DEM profile file (``theory.profiles`` schema), with errors and derived scalars.

``profile_run(RUN_DIR, n_slices=20)`` reads ``scene.json`` (H, box, N, nu_bar, dt, ...), ``run.json``
(production window), ``dump/atoms.*.gz`` + ``dump/contacts.*.gz`` (streamed, see :mod:`granpost.fields`)
and, when present, ``timeseries.csv`` (space-averaged temperature and wall forces over the whole run).
Nothing is written until every number has been computed; :func:`theory.profiles.write_profile` then
writes atomically, so an error never leaves an output file.

Scalars (in ``/scalars``, each with ``<name>_err`` and ``<name>_n_eff``):

* ``sigma``, ``tau``, ``tau_over_sigma``: gap averages of the ``sigma_yy``, ``sigma_xy`` profiles;
* ``sigma_wall*``, ``tau_wall*``, ``tau_over_sigma_wall*``: from the forces on the walls in the dumps
  (glued spheres + flat-wall reaction), per wall and averaged; ``*_ts`` the same from ``timeseries.csv``;
* ``u_w``, ``nu_0``, ``T_0``, ``slip_ratio``, ``tau_over_sigma``, ``trapped_layer``: :mod:`granpost.derived` (thesis
  definitions, blocked per block); ``u_slip_bottom``, ``u_slip_top``: linear fit inside the wall slice extrapolated
  to the wall plane (``*_slice``: the wall slices' values, the former definition); ``nu_mean``; ``T_mean``;
* ``haff_exponent`` (Fig. 6.3): ``T ∝ (1 + (t - t0)/t_H)^(-p)`` fitted to the space-averaged temperature.
"""
from __future__ import annotations

import json
import math
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lammps_inputs.formats import TOP_WALL_VELOCITY, TYPE_BOTTOM, TYPE_FLOW, TYPE_TOP
from lammps_inputs.timeseries import read_timeseries
from theory.profiles import Profile, write_profile

from . import derived as _derived
from .blocking import StreamingBlocker, reblock
from .dumpio import numbered_files
from .fields import CouetteProfile, CouetteTrajectory, mean_velocity_from

STANDARD = ("nu", "u", "T", "T_xx", "T_yy", "T_zz", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "du_dy")
EXTRA_FIELDS = ("T_xy", "v_y", "v_z", "y_mass", "sigma_yx", "sigma_kin_xx", "sigma_kin_yy", "sigma_kin_zz",
                "sigma_kin_xy")

SCALAR_UNITS = {
    "sigma": "rho_p V^2", "tau": "rho_p V^2", "tau_over_sigma": "1", "u_slip_bottom": "V", "u_slip_top": "V",
    "u_w": "V", "nu_0": "1", "T_0": "V^2", "trapped_layer": "d", "haff_exponent": "1", "nu_mean": "1",
    "T_mean": "V^2",
}


def _git_commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except Exception:
        return "unknown"


def haff_fit(t: np.ndarray, T: np.ndarray) -> dict[str, float]:
    """Haff's law check of the space-averaged temperature (Fig. 6.3).

    ``haff_loglog_slope``: least-squares slope of ``ln T`` against ``ln t`` over the second half of the
    series (run time ``t > 0``, as in the thesis's log-log plot): -2 for Haff cooling at ``t >> t_H``, about 0
    in a steady state. ``haff_exponent``: ``p`` of the fit ``T = T0 (1 + (t - t[0])/t_H)^(-p)``, reported only
    when the fit determines it (relative error < 0.25), else nan (a steady series makes ``p`` and ``t_H``
    degenerate). Errors come from the fit covariance and ignore autocorrelation.
    """
    import warnings

    from scipy.optimize import curve_fit

    t = np.asarray(t, float)
    T = np.asarray(T, float)
    ok = np.isfinite(t) & np.isfinite(T) & (T > 0)
    t, T = t[ok], T[ok]
    out = {"haff_exponent": float("nan"), "haff_exponent_err": float("nan"), "haff_tH": float("nan"),
           "haff_loglog_slope": float("nan"), "haff_loglog_slope_err": float("nan")}
    if t.size < 5:
        return out
    late = (t >= t[0] + 0.5 * (t[-1] - t[0])) & (t > 0)
    if late.sum() >= 3:
        x, yv = np.log(t[late]), np.log(T[late])
        coef, cov = np.polyfit(x, yv, 1, cov=True)
        out["haff_loglog_slope"] = float(coef[0])
        out["haff_loglog_slope_err"] = float(np.sqrt(cov[0, 0]))
    s = t - t[0]
    span = max(s[-1], 1e-12)

    def model(x, lnT0, ln_tH, p):
        return lnT0 - p * np.log1p(x / np.exp(ln_tH))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            popt, pcov = curve_fit(model, s, np.log(T), p0=(math.log(T[0]), math.log(0.1 * span), 2.0),
                                   maxfev=2000)
            perr = float(np.sqrt(pcov[2, 2])) if np.isfinite(pcov[2, 2]) else float("inf")
            if perr < 0.25 * abs(popt[2]):
                out["haff_exponent"], out["haff_exponent_err"] = float(popt[2]), perr
                out["haff_tH"] = float(np.exp(popt[1]))
        except Exception:
            pass
    return out


@dataclass
class RunInputs:
    """What ``profile_run`` reads from a run directory besides the dumps' content."""

    run_dir: Path
    scene: dict
    run: dict
    H: float
    dt: float | None
    nu_bar: float | None
    atoms: list[Path]
    contacts: list[Path]
    window: tuple[float, float] | None  # production window (run.json), None: all dump frames
    hooke: dict | None                  # contact model for recomputing the forces (None: the dump's forces)
    force_source: str


def production_window(run: dict) -> tuple[float, float] | None:
    """The finished production window ``[t0, t1]`` of ``run.json`` (``production.t0``, ``production.t1``)."""
    prod = run.get("production") or {}
    if "t0" in prod and "t1" in prod:
        return float(prod["t0"]), float(prod["t1"])
    return None


def hooke_from_scene(scene: dict, dt: float | None) -> tuple[dict | None, str]:
    """The frictionless gran/hooke contact model of scene.json's ``contact`` record (``kn``, ``gamma_n``,
    ``mass_flow``, ``mass_glued``) for :func:`granpost.fields.hooke_contact_forces`, and how forces are obtained."""
    con = scene.get("contact")
    if not isinstance(con, dict) or dt is None:
        return None, "contact dump fx fy fz (as written by compute pair/local)"
    missing = [k for k in ("kn", "gamma_n", "mass_flow", "mass_glued") if k not in con]
    if missing:
        raise ValueError(f"scene.json: the contact record lacks {missing} (needed to recompute the contact forces)")
    kn, gn, mg = float(con["kn"]), float(con["gamma_n"]), float(con["mass_glued"])
    hooke = {"kn": kn, "gamma_n": gn, "dt": float(dt),
             "mass": {TYPE_FLOW: float(con["mass_flow"]), TYPE_BOTTOM: mg, TYPE_TOP: mg}, "integrated": (TYPE_FLOW,)}
    return hooke, (f"recomputed frictionless gran/hooke forces at the half-step velocities LAMMPS applied them with "
                   f"(kn = {kn:.6g}, gamma_n = {gn:.6g}, dt = {float(dt):.6g}); contact dump used for pairs and "
                   f"branch vectors")


def read_run_inputs(run_dir: str | Path) -> RunInputs:
    """scene.json, run.json and the dump file lists of a run directory (docs/CONTRACTS.md)."""
    run_dir = Path(run_dir)
    scene_path = run_dir / "scene.json"
    if not scene_path.exists():
        raise FileNotFoundError(f"{scene_path} not found (a run directory needs scene.json, docs/CONTRACTS.md)")
    scene = json.loads(scene_path.read_text())
    run = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").exists() else {}
    if scene.get("H") is None:
        raise ValueError(f"{scene_path}: no 'H'")
    atoms = numbered_files(run_dir / "dump", "atoms.*")
    contacts = numbered_files(run_dir / "dump", "contacts.*")
    if not atoms:
        raise FileNotFoundError(f"{run_dir / 'dump'}: no atoms.* dump files")
    if not contacts:
        raise FileNotFoundError(f"{run_dir / 'dump'}: no contacts.* dump files (needed for the contact stress)")
    dt = scene.get("dt")
    hooke, force_source = hooke_from_scene(scene, dt)
    return RunInputs(run_dir=run_dir, scene=scene, run=run, H=float(scene["H"]), dt=dt, nu_bar=scene.get("nu_bar"),
                     atoms=atoms, contacts=contacts, window=production_window(run), hooke=hooke,
                     force_source=force_source)


def profile_run(run_dir: str | Path, n_slices: int = 20, kernel: str = "sphere", progress: bool = False,
                min_blocks: int = 8, flux: bool = False) -> tuple[Profile, CouetteProfile]:
    """Coarse-grain a run directory; ``flux=True`` adds the energy flux ``q`` (a second pass over the dumps,
    about the mean velocity of the first)."""
    ri = read_run_inputs(run_dir)
    traj = CouetteTrajectory(ri.atoms, ri.contacts, window=ri.window, dt=ri.dt)
    hint = len(ri.atoms) if len(ri.atoms) > 1 else None

    def analysis(mean_velocity=None):
        return CouetteProfile(traj, H=ri.H, n_slices=n_slices, kernel=kernel, U_top=TOP_WALL_VELOCITY,
                              nu_bar=ri.nu_bar, n_frames=hint, min_blocks=min_blocks, hooke=ri.hooke,
                              mean_velocity=mean_velocity,
                              derived=_derived.block_estimator(ri.scene)).run(progress=progress)

    an = analysis()
    if flux:  # second pass: fluctuations about the first pass's mean velocity profile
        an = analysis(mean_velocity_from(an.results, ri.H))
    r = an.results
    fields, errors = _fields_and_errors(r, flux)
    scalars = _scalars(r, ri.H)
    extra = _extra(an, flux, ri.dt)
    _momentum_drift(r, an.area, ri.dt, min_blocks, scalars, extra)
    ts_info = _timeseries_scalars(ri.run_dir / "timeseries.csv", ri.window, min_blocks, scalars, extra)
    if "haff_exponent" not in scalars and extra["frames"].get("t") is not None:
        scalars.update(haff_fit(extra["frames"]["t"], r["T_bar"]))
        ts_info["haff_source"] = "dump frames (production window)"
    prof = Profile(source="dem", fields=fields, errors=errors, scalars=scalars,
                   attrs=_attrs(ri, an, kernel, flux), provenance=_provenance(ri, r, ts_info), extra=extra)
    prof.validate()
    return prof, an


def _fields_and_errors(r: dict, flux: bool):
    fields = {"y": r["fields"]["y"]}
    errors = {}
    for k in STANDARD + (("q",) if flux else ()):
        fields[k] = r["fields"][k]
        errors[k] = r["errors"][k]
    return fields, errors


def _scalars(r: dict, H: float) -> dict[str, Any]:
    scalars: dict[str, Any] = {}
    for k, v in r["scalars"].items():
        scalars[k] = v
        scalars[k + "_err"] = r["scalar_errors"][k]
        scalars[k + "_n_eff"] = r["scalar_n_eff"][k]
    # u_w, nu_0, T_0, tau_over_sigma, slip_ratio, trapped_layer: granpost.derived, blocked per block
    scalars["H"] = float(H)
    return scalars


def _extra(an: CouetteProfile, flux: bool, dt: float | None) -> dict[str, dict[str, np.ndarray]]:
    r = an.results
    more = EXTRA_FIELDS + (("q_kin", "q_coll") if flux else ())
    extra: dict[str, dict[str, np.ndarray]] = {
        "slices": {"y_edges": an.edges, "y_lo": an.edges[:-1], "y_hi": an.edges[1:]},
        "fields": {k: r["fields"][k] for k in more},
        "fields_err": {k: r["errors"][k] for k in more},
        "n_eff": {k: r["n_eff"][k] for k in STANDARD + EXTRA_FIELDS},
        "fig65": {"nu": r["fields"]["nu"], "nu_err": r["errors"]["nu"],
                  "sigma_over_T": r["fields"]["sigma_over_T"], "sigma_over_T_err": r["errors"]["sigma_over_T"],
                  "tau_over_sqrtT_du_dy": r["fields"]["f2_inferred"],
                  "tau_over_sqrtT_du_dy_err": r["errors"]["f2_inferred"]},
        "frames": {"timestep": r["timesteps"], "T_bar": r["T_bar"]},
    }
    if dt is not None:
        extra["frames"]["t"] = r["timesteps"] * float(dt)
    return extra


def _momentum_drift(r: dict, area: float, dt: float | None, min_blocks: int, scalars: dict, extra: dict) -> None:
    """Steadiness of the mean flow: drift of the x-momentum of each half of the gap. In a steady state it is
    zero; otherwise the momentum balance reads dP_lower/dt / A = tau(y_half) - tau_wall_bottom, and the
    shear-stress profile is not flat (the stresses are right, the run is not steady)."""
    if dt is None or r["n_frames"] < 16:
        return
    tt = r["timesteps"] * float(dt)
    for j, name in ((0, "lower"), (1, "upper")):
        P = r["Px_halves"][:, j] / area
        if np.ptp(tt) > 0:
            coef = np.polyfit(tt - tt.mean(), P, 1)
            resid = P - np.polyval(coef, tt - tt.mean())
            br = reblock(resid, min_blocks)
            n_eff = max(float(br.n_eff), 2.0)
            se = float(np.sqrt(resid.var(ddof=2) / n_eff / ((tt - tt.mean()) ** 2).mean())) if n_eff > 2 else float("nan")
            scalars[f"dPx_dt_{name}_per_area"] = float(coef[0])
            scalars[f"dPx_dt_{name}_per_area_err"] = se
    extra["frames"]["Px_lower_per_area"] = r["Px_halves"][:, 0] / area
    extra["frames"]["Px_upper_per_area"] = r["Px_halves"][:, 1] / area
    if "dPx_dt_lower_per_area" in scalars:
        d, e = scalars["dPx_dt_lower_per_area"], scalars["dPx_dt_lower_per_area_err"]
        scalars["x_momentum_drift_significant"] = bool(abs(d) > 3 * e and abs(d) > 0.05 * abs(scalars["tau"]))


# scalars from timeseries.csv and the runner's columns they come from (lammps_inputs.timeseries.TS_CSV): wall
# stresses already per area, with this module's signs (compression positive; shear positive when transmitted
# from the moving wall)
TS_WALL_STRESSES = {"sigma_wall_bottom_ts": "sigma_bottom", "sigma_wall_top_ts": "sigma_top",
                    "tau_wall_bottom_ts": "tau_bottom", "tau_wall_top_ts": "tau_top"}


def _timeseries_scalars(ts_path: Path, window, min_blocks: int, scalars: dict, extra: dict) -> dict[str, Any]:
    """timeseries.csv: wall stresses over the production window, T_mean over the whole run (Haff fit)."""
    ts_info: dict[str, Any] = {"present": ts_path.exists()}
    if not ts_path.exists():
        return ts_info
    cols = read_timeseries(ts_path)
    if "t" not in cols:
        return ts_info
    t = cols["t"]
    extra["timeseries"] = {k.replace("/", "_"): v for k, v in cols.items()}
    sel = np.ones_like(t, bool) if window is None else (t >= window[0]) & (t <= window[1])
    series = {mine: cols[theirs][sel] for mine, theirs in TS_WALL_STRESSES.items() if theirs in cols}
    ts_info["wall_stress_columns"] = sorted(series)
    if len(series) == 4 and sel.sum() >= 16:
        _wall_stress_scalars(series, min_blocks, scalars)
    if "T_mean" in cols:
        scalars.update(haff_fit(t, cols["T_mean"]))
        ts_info["haff_source"] = "timeseries.csv T_mean (whole run)"
    return ts_info


def _wall_stress_scalars(series: dict, min_blocks: int, scalars: dict) -> None:
    series["sigma_wall_ts"] = 0.5 * (series["sigma_wall_bottom_ts"] + series["sigma_wall_top_ts"])
    series["tau_wall_ts"] = 0.5 * (series["tau_wall_bottom_ts"] + series["tau_wall_top_ts"])
    for k, x in series.items():
        br = reblock(x, min_blocks)
        scalars[k], scalars[k + "_err"] = float(br.value), float(br.err)
        scalars[k + "_n_eff"] = float(br.n_eff)
    scalars["tau_over_sigma_wall_ts"] = scalars["tau_wall_ts"] / scalars["sigma_wall_ts"]
    sb = StreamingBlocker(lambda m: np.array([m[0] / m[1]]))
    for a_, b_ in zip(series["tau_wall_ts"], series["sigma_wall_ts"]):
        sb.push(np.array([a_, b_]))
    br = sb.result(min_blocks)
    scalars["tau_over_sigma_wall_ts_err"] = float(br.err[0])


def _attrs(ri: RunInputs, an: CouetteProfile, kernel: str, flux: bool) -> dict[str, Any]:
    r = an.results
    conv = r["converged"]
    return {
        "H": ri.H,
        "n_slices": an.n,
        "slice_thickness": an.ds,
        "kernel": kernel,
        "energy_flux": ("q = kinetic sum_i w m |V|^2 V_y / 2 + collisional sum_c lambda f.(V_1 + V_2) l_y / 2, per slice "
                        "volume, V = v - u(y) with u(y) from a first pass (interpolated between slice mass centres); "
                        "glued spheres carry V = 0" if flux else "not computed (--flux)"),
        "contact_forces": ri.force_source,
        "contact_force_max_rel_deviation_from_dump": float(r["max_contact_force_deviation"]),
        "duplicate_contacts_dropped": int(r["duplicate_contacts_dropped"]),
        "n_frames": r["n_frames"],
        "n_eff_min": {k: float(np.nanmin(r["n_eff"][k])) for k in STANDARD},
        "blocking_converged": {k: bool(np.all(conv[k])) for k in STANDARD},
        "area": an.area,
        "box": an.box.tolist(),
        "window": list(ri.window) if ri.window is not None else "all dump frames",
        "run_status": ri.run.get("status", "unknown"),
        "lammps_version": ri.scene.get("lammps_version", "unknown"),
        "units": {**SCALAR_UNITS, "lengths": "d", "velocities": "V", "stress": "rho_p V^2", "temperature": "V^2",
                  "time": "d/V"},
        "scene": ri.scene,
        "stress_sign": "compression positive; sigma_xy = -P_xy > 0 for the shear transmitted from the moving top wall",
        "slip_definition": _derived.SLIP_DEFINITION,
        "slip_definition_slice": "u_slip_*, u_w_slice, nu_0_slice, T_0_slice: wall-adjacent slice (fit inside it)",
        "trapped_layer_definition": _derived.TRAPPED_DEFINITION,
        "T_definition": "fluctuations about the within-slice linear mean velocity (no shear bias)",
    }


def _provenance(ri: RunInputs, r: dict, ts_info: dict) -> dict[str, Any]:
    return {
        "generator": "granpost.profile.profile_run",
        "run_dir": str(ri.run_dir.resolve()),
        "atom_files": len(ri.atoms),
        "contact_files": len(ri.contacts),
        "first_timestep": int(r["timesteps"][0]),
        "last_timestep": int(r["timesteps"][-1]),
        "run_json": ri.run,
        "timeseries": ts_info,
        "granpost_commit": _git_commit(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def write_run_profile(run_dir, output, n_slices: int = 20, kernel: str = "sphere", progress: bool = False,
                      flux: bool = False) -> Path:
    prof, _ = profile_run(run_dir, n_slices=n_slices, kernel=kernel, progress=progress, flux=flux)
    return write_profile(output, prof)
