"""DEM against theory, per case and across cases (thesis Ch. 6.3).

Per case (``python -m granpost.compare case CASE_DIR -o compare.json``) the DEM profile
``CASE_DIR/profiles.h5`` is compared with every theory solution ``CASE_DIR/theory_<wall>.h5`` (at the
scene's nu_bar) and ``CASE_DIR/theory_<wall>_nudem.h5`` (at the mean concentration of the DEM profile):

* RMS differences of nu, u/V and T between DEM and theory, each relative to the range (max - min) of the
  DEM field (the theory interpolated onto the DEM slice centres inside the theory's y-range);
* slip velocity u_w, stress ratio tau/sigma of DEM (with standard errors) and of theory;
* the slip-correction ratio R = u_w sigma / (T_0^(1/2) tau h(nu_0)) of Fig. 6.7b, with Richman's h (6.16)
  from :func:`theory.walls.richman_h` evaluated at the DEM wall concentration nu_0.

Across cases (``summary``) the per-case results become ``summary.csv`` (one row per case and theory
solution); :func:`fit_slip_correction` fits ln R = a - b e by weighted least squares.

A theory solution that did not converge is kept as a record (``converged=False`` + ``message``), never an
error: :func:`record_theory_failure` writes one when the theory command itself failed.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from theory.io import atomic_write, write_json_atomic
from theory.profiles import Profile, read_profile, write_profile

FIELDS = ("nu", "u", "T")
NUDEM_SUFFIX = "_nudem"


# ------------------------------------------------------------------------------------------------
# basic numerics
# ------------------------------------------------------------------------------------------------
def _dem_minus_theory(y_dem, f_dem, y_th, f_th):
    """(mask of the finite DEM points inside the theory's y-range, DEM - theory there) for the RMS measures."""
    y_dem, f_dem = np.asarray(y_dem, float), np.asarray(f_dem, float)
    y_th, f_th = np.asarray(y_th, float), np.asarray(f_th, float)
    order = np.argsort(y_th)
    y_th, f_th = y_th[order], f_th[order]
    tol = 1e-9 * max(1.0, float(np.ptp(y_th)) if y_th.size else 1.0)
    m = np.isfinite(f_dem) & (y_dem >= y_th[0] - tol) & (y_dem <= y_th[-1] + tol) if y_th.size else np.zeros_like(y_dem, bool)
    return m, (f_dem[m] - np.interp(y_dem[m], y_th, f_th) if np.any(m) else np.zeros(0))


def rms_relative(y_dem, f_dem, y_th, f_th) -> float:
    """RMS of (DEM - theory) over the DEM points inside the theory's y-range, divided by the DEM range.

    Returns 0 for identical profiles (also constant ones), inf if the DEM field is constant but the
    theory differs, nan if no DEM point lies inside the theory's y-range.
    """
    m, d = _dem_minus_theory(y_dem, f_dem, y_th, f_th)
    if not np.any(m):
        return float("nan")
    rms = float(np.sqrt(np.mean(d**2)))
    rng = float(np.ptp(np.asarray(f_dem, float)[m]))
    if rms == 0.0:
        return 0.0
    return rms / rng if rng > 0 else float("inf")


def rms_relative_error(y_dem, f_dem, f_err, y_th, f_th) -> float:
    """Statistical error of :func:`rms_relative` from the DEM slice errors, to first order (delta method,
    the theory exact, the range held fixed): sqrt(sum d_i^2 err_i^2) / (n rms range^2).  Where the RMS is
    itself of the size of the errors (DEM within errors of the theory) it is a lower bound."""
    m, d = _dem_minus_theory(y_dem, f_dem, y_th, f_th)
    if not np.any(m):
        return float("nan")
    err = np.asarray(f_err, float)[m]
    rng = float(np.ptp(np.asarray(f_dem, float)[m]))
    rms = float(np.sqrt(np.mean(d**2)))
    if rms == 0.0 or rng <= 0.0:
        return float(np.sqrt(np.mean(err**2))) / rng if rng > 0 else float("nan")
    return float(np.sqrt(np.sum(d**2 * err**2)) / (d.size * rms * rng))


def fit_exp_linear(e, R, R_err=None) -> dict:
    """Fit R = exp(a - b e) by weighted least squares on ln R.

    Weights 1/s_i^2 with s_i = R_err_i / R_i (the standard error of ln R_i). Returns a, b, their
    covariance ``cov`` (from the stated errors), ``cov_scaled`` (multiplied by chi2/dof, the usual
    estimate when the errors are only relative), chi2, dof and n. Points with R <= 0 or non-finite
    values are dropped. Without errors (or with any zero error) all weights are 1 and ``cov`` is the
    residual-scaled covariance.
    """
    e = np.asarray(e, float)
    R = np.asarray(R, float)
    s = None if R_err is None else np.asarray(R_err, float) / np.where(R > 0, R, np.nan)
    ok = np.isfinite(e) & np.isfinite(R) & (R > 0)
    if s is not None:
        ok &= np.isfinite(s)
    e, R = e[ok], R[ok]
    n = int(e.size)
    if n < 2 or np.ptp(e) == 0:
        return dict(a=float("nan"), b=float("nan"), cov=[[float("nan")] * 2] * 2,
                    cov_scaled=[[float("nan")] * 2] * 2, chi2=float("nan"), dof=n - 2, n=n,
                    weighted=False, message=f"need >= 2 distinct e with R > 0 (have {n})")
    weighted = s is not None and bool(np.all(s[ok] > 0))
    w = 1.0 / s[ok] ** 2 if weighted else np.ones(n)
    X = np.column_stack([np.ones(n), -e])  # ln R = a * 1 + b * (-e)
    y = np.log(R)
    A = X.T @ (w[:, None] * X)
    cov = np.linalg.inv(A)
    a, b = cov @ (X.T @ (w * y))
    res = y - (a - b * e)
    chi2 = float(np.sum(w * res**2))
    dof = n - 2
    scale = chi2 / dof if dof > 0 else float("nan")
    cov_scaled = cov * scale
    if not weighted:
        cov = cov_scaled
    return dict(a=float(a), b=float(b), cov=cov.tolist(), cov_scaled=cov_scaled.tolist(), chi2=chi2,
                dof=dof, n=n, weighted=weighted, message="ok")


def fit_band(fit: dict, e, use_scaled: bool = False):
    """exp(a - b e) and its 1-sigma band [lo, hi] from the parameter covariance (delta method on ln R)."""
    e = np.asarray(e, float)
    cov = np.asarray(fit["cov_scaled" if use_scaled else "cov"], float)
    mid = fit["a"] - fit["b"] * e
    # var(a - b e) = Caa - 2 e Cab + e^2 Cbb
    var = cov[0, 0] - 2 * e * cov[0, 1] + e**2 * cov[1, 1]
    sd = np.sqrt(np.maximum(var, 0.0))
    return np.exp(mid), np.exp(mid - sd), np.exp(mid + sd)


# ------------------------------------------------------------------------------------------------
# reading profiles
# ------------------------------------------------------------------------------------------------
def _prof(p) -> Profile:
    return p if isinstance(p, Profile) else read_profile(p)


def _scalar(p: Profile, *names, default=float("nan")):
    for n in names:
        if n in p.scalars:
            try:
                return float(p.scalars[n])
            except (TypeError, ValueError):
                pass
    return default


def gap_mask(p: Profile, H: float | None = None):
    """Slices whose centre lies in the gap 0 <= y <= H (H from the profile's attrs/scalars if not given)."""
    y = np.asarray(p["y"], float)
    if H is None:
        H = p.attrs.get("H", p.scalars.get("H"))
        if isinstance(H, dict) or H is None:
            H = None
    if H is None:
        return np.ones_like(y, bool)
    return (y >= 0.0) & (y <= float(H))


def dem_mean_nu(p, H: float | None = None) -> float:
    """Mean concentration of a DEM profile over the gap 0 <= y <= H (slice-width weighted)."""
    p = _prof(p)
    y = np.asarray(p["y"], float)
    nu = np.asarray(p["nu"], float)
    if "y_edges" in p.extra.get("slices", {}):
        edges = np.asarray(p.extra["slices"]["y_edges"], float)
        w = np.diff(edges)
    elif y.size > 1:
        mid = 0.5 * (y[1:] + y[:-1])
        edges = np.concatenate([[y[0] - (mid[0] - y[0])], mid, [y[-1] + (y[-1] - mid[-1])]])
        w = np.diff(edges)
    else:
        w = np.ones_like(y)
    m = gap_mask(p, H) & np.isfinite(nu)
    return float(np.sum(nu[m] * w[m]) / np.sum(w[m]))


def theory_converged(p: Profile) -> bool:
    c = p.attrs.get("converged", p.scalars.get("converged", True))
    if isinstance(c, str):
        return c.lower() in ("true", "1", "yes")
    return bool(c) and p["y"].size > 0


def theory_message(p: Profile) -> str:
    return str(p.attrs.get("message", p.scalars.get("message", "")))


def record_theory_failure(out, log, cmd: str, returncode: int | None = None, **attrs) -> Path:
    """Keep a failed theory solve as a record: converged=False and the reason (last lines of its log).

    ``python -m theory couette`` exits with status 2 and prints "not converged: <message>" when the solver
    finds no (self-consistent) steady solution; that message is recorded as it is. Any other failure is
    recorded as "theory command failed (exit N): <last log line>", so a crash is not mistaken for physics.
    If the theory command already wrote a readable profile to ``out`` it is kept as it is.
    """
    out = Path(out)
    if out.exists():
        try:
            read_profile(out)
            return out
        except Exception:
            out.unlink()
    lines = [ln.strip() for ln in Path(log).read_text(errors="replace").splitlines() if ln.strip()] if Path(log).exists() else []
    reason = lines[-1] if lines else "no output"
    if reason.startswith("not converged:"):
        msg = reason[len("not converged:"):].strip()
        kind = "not_converged"
    else:
        code = "" if returncode is None else f" (exit {returncode})"
        msg = f"theory command failed{code}: {reason}"
        kind = "error"
    empty = np.zeros(0)
    prof = Profile(source="theory", fields={"y": empty, "nu": empty, "u": empty, "T": empty},
                   attrs=dict(attrs, converged=False, message=msg, failure=kind, command=cmd,
                              returncode=-1 if returncode is None else int(returncode),
                              log_tail="\n".join(lines[-20:])),
                   provenance={"generator": "granpost.compare.record_theory_failure", "command": cmd})
    write_profile(out, prof)
    return out


# ------------------------------------------------------------------------------------------------
# quantities of a DEM profile
# ------------------------------------------------------------------------------------------------
def _mean_field(p: Profile, name: str, mask):
    v = np.asarray(p[name], float)[mask]
    ev = np.asarray(p.errors.get(name, np.full(np.shape(p[name]), np.nan)), float)[mask]
    n = max(int(np.sum(np.isfinite(v))), 1)
    return float(np.nanmean(v)), float(np.sqrt(np.nansum(ev**2)) / n)


def dem_wall_quantities(p, H: float | None = None) -> dict:
    """sigma, tau (wall values from /scalars, else gap averages of sigma_yy, sigma_xy), slip, nu_0, T_0."""
    p = _prof(p)
    m = gap_mask(p, H)
    out = {}
    for key, field_name in (("sigma", "sigma_yy"), ("tau", "sigma_xy")):
        v, ev = _scalar(p, key), _scalar(p, key + "_err")
        if not math.isfinite(v) and field_name in p.fields:
            v, ev = _mean_field(p, field_name, m)
        out[key], out[key + "_err"] = v, ev
    sig, tau = out["sigma"], out["tau"]
    out["tau_over_sigma"] = tau / sig if sig else float("nan")
    out["tau_over_sigma_err"] = abs(out["tau_over_sigma"]) * math.sqrt(
        _rel(out["tau_err"], tau) ** 2 + _rel(out["sigma_err"], sig) ** 2)
    if math.isfinite(_scalar(p, "tau_over_sigma_err")):  # blocked as a ratio (granpost.derived): preferred
        out["tau_over_sigma"], out["tau_over_sigma_err"] = _scalar(p, "tau_over_sigma"), _scalar(p, "tau_over_sigma_err")
    ub, ut = _scalar(p, "u_slip_bottom"), _scalar(p, "u_slip_top")
    eb, et = _scalar(p, "u_slip_bottom_err"), _scalar(p, "u_slip_top_err")
    uw = _scalar(p, "u_slip", "u_w")
    euw = _scalar(p, "u_slip_err", "u_w_err")
    if not math.isfinite(uw) and math.isfinite(ub) and math.isfinite(ut):
        uw, euw = 0.5 * (ub + ut), 0.5 * math.sqrt(eb**2 + et**2)
    out.update(u_w=uw, u_w_err=euw, u_slip_bottom=ub, u_slip_top=ut, u_slip_bottom_err=eb, u_slip_top_err=et)
    for k in ("nu_0", "T_0"):
        out[k], out[k + "_err"] = _scalar(p, k), _scalar(p, k + "_err")
    out["nu_mean"] = dem_mean_nu(p, H)
    # trapped-particle layer (6.30), as computed by the coarse-graining (nan if it did not)
    out["trapped_layer"], out["trapped_layer_err"] = _scalar(p, "trapped_layer"), _scalar(p, "trapped_layer_err")
    # the coarse-graining's test of the mean flow's steadiness over the production window (x-momentum drift
    # of the lower half-gap significant): "" if it was not computed
    drift = p.scalars.get("x_momentum_drift_significant")
    out["x_momentum_drift_significant"] = "" if drift is None else bool(drift)
    return out


def _rel(err, v):
    return abs(err / v) if (v and math.isfinite(err)) else 0.0


def richman_h(nu0: float, e: float, psi: float, g0: str = "thesis") -> float:
    """Richman's h (6.16) at wall concentration nu0 -- from theory.walls / theory.kinetic, not re-derived."""
    from theory import kinetic, walls

    k = kinetic.functions(np.asarray(nu0, float), e, g0=g0)
    return float(walls.richman_h(nu0, e, psi, k["f2"], k["g0"]))


def slip_correction_ratio(q: dict, e: float, psi: float, g0: str = "thesis") -> tuple[float, float, float]:
    """R = u_w sigma / (T_0^(1/2) tau h(nu_0)) of Fig. 6.7b with its standard error; returns (R, R_err, h)."""
    try:
        h = richman_h(q["nu_0"], e, psi, g0)
    except Exception:
        return float("nan"), float("nan"), float("nan")
    uw, sig, tau, T0 = q["u_w"], q["sigma"], q["tau"], q["T_0"]
    if not all(map(math.isfinite, (uw, sig, tau, T0, h))) or T0 <= 0 or tau == 0:
        return float("nan"), float("nan"), h
    R = uw * sig / (math.sqrt(T0) * tau * h)
    # error in h from the error of nu_0 (finite difference through the theory's h)
    dh = 0.0
    enu = q.get("nu_0_err", float("nan"))
    if math.isfinite(enu) and enu > 0:
        try:
            dh = abs(richman_h(q["nu_0"] + enu, e, psi, g0) - richman_h(q["nu_0"] - enu, e, psi, g0)) / 2
        except Exception:
            dh = 0.0
    rel = math.sqrt(_rel(q["u_w_err"], uw) ** 2 + _rel(q["sigma_err"], sig) ** 2
                    + (0.5 * _rel(q["T_0_err"], T0)) ** 2 + _rel(q["tau_err"], tau) ** 2 + _rel(dh, h) ** 2)
    return R, abs(R) * rel, h


# ------------------------------------------------------------------------------------------------
# one case
# ------------------------------------------------------------------------------------------------
@dataclass
class TheoryFile:
    label: str
    wall: str
    nu_bar_source: str  # "scene" | "dem"
    path: Path


def theory_files(case_dir) -> list[TheoryFile]:
    """The theory files of a case folder, found by name (the workflow passes its declared files instead:
    :func:`theory_files_from`)."""
    return theory_files_from(sorted(Path(case_dir).glob("theory_*.h5")))


def theory_files_from(paths) -> list[TheoryFile]:
    """TheoryFile records of the given ``theory_<label>.h5`` paths, in the order given."""
    out = []
    for f in map(Path, paths):
        if not (f.name.startswith("theory_") and f.suffix == ".h5"):
            raise ValueError(f"theory file {f}: name must be theory_<wall>[{NUDEM_SUFFIX}].h5")
        label = f.stem[len("theory_"):]
        src = "dem" if label.endswith(NUDEM_SUFFIX) else "scene"
        wall = label[: -len(NUDEM_SUFFIX)] if src == "dem" else label
        out.append(TheoryFile(label, wall, src, f))
    return out


def _json_or_empty(path) -> dict:
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else {}


def cpu_seconds(run: dict) -> float:
    return float(run["cpu_seconds"]) if "cpu_seconds" in run else float("nan")  # run.json (lammps_inputs.runner)


def compare_case(case_dir, g0: str = "thesis", *, dem=None, scene=None, run=None, params=None,
                 theory=None) -> dict:
    """Everything the summary and the plots need about one case (JSON-serialisable).

    Each input file defaults to its place in ``case_dir`` (``theory``: every ``theory_*.h5`` there); the
    workflow passes each one explicitly, so that only its declared inputs are read."""
    case_dir = Path(case_dir)
    params = _json_or_empty(params or case_dir / "case.json")
    scene = _json_or_empty(scene or case_dir / "run" / "scene.json")
    run = _json_or_empty(run or case_dir / "run" / "run.json")
    e = float(scene.get("e", params.get("e")))
    psi = float(scene.get("psi", params.get("psi")))
    H = float(scene.get("H", params.get("H")))
    dem = read_profile(dem or case_dir / "profiles.h5")
    q = dem_wall_quantities(dem, H)
    R, R_err, h = slip_correction_ratio(q, e, psi, g0)
    if g0 == "thesis" and math.isfinite(_scalar(dem, "slip_ratio_err")):  # blocked as a whole (granpost.derived)
        R, R_err, h = _scalar(dem, "slip_ratio"), _scalar(dem, "slip_ratio_err"), _scalar(dem, "h")
    q.update(slip_ratio=R, slip_ratio_err=R_err, h=h)
    m = gap_mask(dem, H)
    out = dict(case=case_dir.name, case_dir=str(case_dir), e=e, psi=psi, psi_label=params.get("psi_label"),
               seed=params.get("seed", scene.get("seed")), H=H, nu_bar_scene=scene.get("nu_bar"),
               N=scene.get("N"), status=run.get("status", "unknown"), run_reason=str(run.get("reason", "")), cpu_seconds=cpu_seconds(run), dem=q,
               stiffness=run.get("stiffness_check", {}), theory={})
    yd = np.asarray(dem["y"], float)[m]
    for tf in (theory_files(case_dir) if theory is None else theory_files_from(theory)):
        p = read_profile(tf.path)
        rec = dict(label=tf.label, wall=tf.wall, nu_bar_source=tf.nu_bar_source, converged=theory_converged(p),
                   message=theory_message(p))
        par = p.attrs.get("parameters") if isinstance(p.attrs.get("parameters"), dict) else {}
        rec["nu_bar"] = float(par.get("nu_bar", p.attrs.get("nu_bar", float("nan"))))
        if rec["converged"]:
            for f in FIELDS:
                rec[f"rms_{f}"] = rms_relative(yd, np.asarray(dem[f], float)[m], p["y"], p[f])
            sig, tau = _scalar(p, "sigma"), _scalar(p, "tau")
            uw = _scalar(p, "u_slip", "u_w", "u_slip_bottom")
            if not math.isfinite(uw):
                uw = float(p["u"][np.argmin(p["y"])])
            rec.update(sigma=sig, tau=tau, tau_over_sigma=tau / sig if sig else float("nan"), u_w=uw,
                       nu_0=_scalar(p, "nu_0"), T_0=_scalar(p, "T_0"))
        out["theory"][tf.label] = rec
    return out


# ------------------------------------------------------------------------------------------------
# across cases
# ------------------------------------------------------------------------------------------------
SUMMARY_COLUMNS = [
    "case", "e", "psi", "seed", "status", "wall", "nu_bar_source", "nu_bar", "converged", "message",
    "rms_nu", "rms_u", "rms_T", "u_w_dem", "u_w_dem_err", "u_w_theory", "tau_over_sigma_dem",
    "tau_over_sigma_dem_err", "tau_over_sigma_theory", "sigma_over_tau_dem", "sigma_over_tau_theory",
    "slip_ratio_dem", "slip_ratio_dem_err", "nu_mean_dem", "trapped_layer_dem", "trapped_layer_dem_err",
    "x_momentum_drift_significant", "max_1_minus_fr", "min_kn_over_sigma", "stiffness_ok", "cpu_seconds",
    "run_reason",
]


def _stiffness_columns(chk: dict) -> dict:
    """max(1 - f_r), min(k_n/sigma) on the measured profile and whether both are within tolerance (run.json's
    ``stiffness_check``, lammps_inputs.runner.stiffness_check); blank for a run without it."""
    if not chk:
        return dict(max_1_minus_fr="", min_kn_over_sigma="", stiffness_ok="")
    return dict(max_1_minus_fr=chk.get("max_1_minus_fr", ""), min_kn_over_sigma=chk.get("min_kn_over_sigma", ""),
                stiffness_ok=chk.get("ok", ""))


def summary_rows(comparisons: list[dict]) -> list[dict]:
    rows = []
    for c in comparisons:
        d = c["dem"]
        base = dict(case=c["case"], e=c["e"], psi=c["psi"], seed=c["seed"], status=c["status"],
                    u_w_dem=d["u_w"], u_w_dem_err=d["u_w_err"], tau_over_sigma_dem=d["tau_over_sigma"],
                    tau_over_sigma_dem_err=d["tau_over_sigma_err"],
                    sigma_over_tau_dem=(1 / d["tau_over_sigma"]) if d["tau_over_sigma"] else float("nan"),
                    slip_ratio_dem=d["slip_ratio"], slip_ratio_dem_err=d["slip_ratio_err"],
                    nu_mean_dem=d["nu_mean"], trapped_layer_dem=d.get("trapped_layer", float("nan")),
                    trapped_layer_dem_err=d.get("trapped_layer_err", float("nan")), cpu_seconds=c["cpu_seconds"],
                    run_reason=c.get("run_reason", ""), **_stiffness_columns(c.get("stiffness", {})),
                    x_momentum_drift_significant=d.get("x_momentum_drift_significant", ""))
        if not c["theory"]:
            rows.append(dict(base, wall="", nu_bar_source="", converged="", message="no theory solution"))
        for t in c["theory"].values():
            r = dict(base, wall=t["wall"], nu_bar_source=t["nu_bar_source"], nu_bar=t["nu_bar"],
                     converged=t["converged"], message=t["message"])
            if t["converged"]:
                ts = t["tau_over_sigma"]
                r.update(rms_nu=t["rms_nu"], rms_u=t["rms_u"], rms_T=t["rms_T"], u_w_theory=t["u_w"],
                         tau_over_sigma_theory=ts, sigma_over_tau_theory=(1 / ts) if ts else float("nan"))
            rows.append(r)
    return rows


def write_summary(comparisons: list[dict], path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=SUMMARY_COLUMNS, restval="")
        w.writeheader()
        for r in summary_rows(comparisons):
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


STEADY = ("steady",)


def fit_slip_correction(comparisons: list[dict]) -> dict:
    """Per psi, fit ln R = a - b e over the steady cases (R from :func:`slip_correction_ratio`)."""
    groups: dict[float, list[dict]] = {}
    for c in comparisons:
        groups.setdefault(round(c["psi"], 9), []).append(c)
    out = {}
    for psi, cs in sorted(groups.items()):
        use = [c for c in cs if c["status"] in STEADY]
        fit = fit_exp_linear([c["e"] for c in use], [c["dem"]["slip_ratio"] for c in use],
                             [c["dem"]["slip_ratio_err"] for c in use])
        fit.update(psi=psi, psi_label=cs[0].get("psi_label"), cases=[c["case"] for c in use],
                   excluded=[c["case"] for c in cs if c not in use])
        out[f"{psi:.6f}"] = fit
    return out


def _dump(obj, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, obj)


def solve_theory_case(scene_path, wall: str, out, log, *, dem=None, slip_a=7.3, slip_b=8.6,
                      dissipation_prefactor=None, g0: str = "thesis") -> Path:
    """Theory of one case at the scene's realized e, psi, H (scene.json): at the scene's nu_bar, or, given the DEM
    profile ``dem``, at its mean concentration over the gap. Runs ``python -m theory couette`` (its output to
    ``log``); a failure (no steady solution, solver error) is recorded by :func:`record_theory_failure`."""
    import subprocess

    sc = json.loads(Path(scene_path).read_text())
    nu_bar, source = (float(sc["nu_bar"]), "scene") if dem is None else (dem_mean_nu(dem, float(sc["H"])), "dem")
    argv = [sys.executable, "-m", "theory", "couette", "--e", repr(float(sc["e"])), "--psi", repr(float(sc["psi"])),
            "--nu-bar", repr(nu_bar), "--H", repr(float(sc["H"])), "--wall", wall]
    if wall == "corrected":
        argv += ["--slip-a", repr(float(slip_a)), "--slip-b", repr(float(slip_b))]
    if dissipation_prefactor is not None:
        argv += ["--dissipation-prefactor", repr(float(dissipation_prefactor))]
    argv += ["--g0", g0, "-o", str(out)]
    cmd = " ".join(argv[1:])
    with open(log, "w") as fh:
        rc = subprocess.run(argv, stdout=fh, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        record_theory_failure(out, log, "python " + cmd, returncode=rc, wall=wall, nu_bar=nu_bar,
                              nu_bar_source=source)
    return Path(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m granpost.compare", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("case", help="compare one case -> compare.json (every input file named on the command line)")
    a.add_argument("case_dir", help="the case folder (its name is the case; files not given below are read from it)")
    a.add_argument("-o", "--output", required=True)
    a.add_argument("--g0", default="thesis", help="radial distribution function used for Richman's h")
    a.add_argument("--dem", help="DEM profile (default CASE_DIR/profiles.h5)")
    a.add_argument("--scene", help="scene.json (default CASE_DIR/run/scene.json)")
    a.add_argument("--run", help="run.json of the LAMMPS run (default CASE_DIR/run/run.json)")
    a.add_argument("--case-params", help="case.json (default CASE_DIR/case.json)")
    a.add_argument("--theory", nargs="*", default=None,
                   help="theory_<label>.h5 files to compare (default: every theory_*.h5 in CASE_DIR)")
    b = sub.add_parser("summary", help="compare.json files -> summary.csv")
    b.add_argument("inputs", nargs="+")
    b.add_argument("-o", "--output", required=True)
    c = sub.add_parser("nu-mean", help="print the mean concentration of a DEM profile over the gap")
    c.add_argument("profile")
    t = sub.add_parser("theory", help="theory of a case at the scene's (or the DEM profile's) nu_bar -> theory.h5; "
                                      "a failure is recorded, not raised")
    t.add_argument("--scene", required=True, help="scene.json: realized e, psi, H and nu_bar")
    t.add_argument("--dem", help="DEM profile: solve at its mean concentration instead of the scene's nu_bar")
    t.add_argument("--wall", required=True, choices=("richman", "corrected", "neutral"))
    t.add_argument("--slip-a", type=float, default=7.3)
    t.add_argument("--slip-b", type=float, default=8.6)
    t.add_argument("--dissipation-prefactor", type=float, default=None)
    t.add_argument("--g0", default="thesis")
    t.add_argument("--log", required=True, help="log of the theory command (its last line is the failure reason)")
    t.add_argument("-o", "--output", required=True)
    args = ap.parse_args(argv)
    if args.cmd == "case":
        _dump(compare_case(args.case_dir, g0=args.g0, dem=args.dem, scene=args.scene, run=args.run,
                           params=args.case_params, theory=args.theory), args.output)
    elif args.cmd == "summary":
        write_summary([json.loads(Path(f).read_text()) for f in args.inputs], args.output)
    elif args.cmd == "nu-mean":
        print(repr(dem_mean_nu(args.profile)))
    elif args.cmd == "theory":
        solve_theory_case(args.scene, args.wall, args.output, args.log, dem=args.dem, slip_a=args.slip_a,
                          slip_b=args.slip_b, dissipation_prefactor=args.dissipation_prefactor, g0=args.g0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
