"""Issue 14, question 4: the DEM's shape of the slow symmetric mode against the theory's slowest symmetric eigenvector.

    ./run python benchmarks/slow_mode_shape.py RUN_DIR [RUN_DIR ...] [--bin 100] [--t0 200] [--ref 1000]
        [--boot 200] [--plot F]

RUN_DIR: lammps_inputs run folders (scene.json, run.json, chunks/*.npz), or Chapter 6 case folders with run/ inside
and theory_*_nudem.h5 beside it (benchmarks/slow_mode_sweep.py's conventions; read only).

DEM pattern.  Per run the runner's per-sample slice series (lammps_inputs.runner.load_series: count -> nu, ux -> u,
T_slice -> T) are averaged in time bins of ``--bin`` d/V (benchmarks.relaxation.bin_series); the reference state q_ref(y)
is the mean of the last ``--ref`` d/V.  The relative deviations z = (nu/nu_ref - 1, u - u_ref, T/T_ref - 1) per slice
(3 x 19 columns) for t >= ``--t0`` (the faster symmetric modes, tau <= 50-130 d/V, have died out) are fitted by one
decaying pattern with a common time constant (:func:`common_tau_fit`, variable projection):

    z_j(t) = c_j + A_j exp(-(t - t0)/tau),

c_j, A_j linear per column at given tau, tau minimizing chi^2 with each column weighted by its bin-to-bin noise
(std of first differences / sqrt 2, blind to the slow trend).  A(y) is the DEM's mode shape (at t0).  Model-free
check (:func:`dominant_pattern`): SVD of the noise-whitened z over the same window, time means removed; its first
two singular values against the Marchenko-Pastur noise edge sqrt(n_bins) + sqrt(n_columns) (one pattern above the
edge, the second at or below it: one mode dominates; noise correlated across slices or in time lifts the edge), and
the cosine of the first singular vector with A; and what the pattern leaves: chi^2 per degree of freedom and the lag-1
autocorrelation of the residuals' leading component (:func:`residual_coherence`).
Errors: moving-block bootstrap of the fit's residual rows (blocks of twice the integrated autocorrelation time of the
residuals' leading component, >= 3 bins: the slow fluctuations the pattern leaves; ``--boot`` replicates; the whole fit
redone), and seed to seed in the summary (error = max(bootstrap, half the seed spread)).  The noise biases norms
up: the shares and the parity are debiased by the bootstrap variance (|A_f|^2 - sum var A_f); each overlap is given
as measured beside its noise ceiling sqrt(1 - sum var A/|A|^2) (the cosine an exact theory shape would reach).

Theory.  The slowest symmetric eigenvector of the linearized equations (theory.isobaric.switched_slowest_symmetric
with its defaults = theory.stability's full operator; twice-refined collocation mesh) of the steady solution at the
case's DEM [0, H] mean nu_bar (benchmarks.slow_mode_sweep.theory_nu_bar), corrected and Richman walls, mapped onto the
DEM slices by :func:`slice_mode` (the linearized slice averages the DEM measures: nu the slice's mean, u and T mass
weighted, over the slice's part within [0, H]).  Compared per run:

* overlap cos(A, P) in the relative units, total and per field (theory sign chosen so that the total is > 0);
* shares of the relative amplitude |dnu/nu|, |du|, |dT/T| (norms over the slices, as benchmarks/slow_mode.py over
  its nodes; the native-grid shares of benchmarks/slow_mode_mechanism.composition beside them);
* parity: the share of |A|^2 in the steady state's symmetry (nu, T even, u - 1/2 odd about H/2: du' even), all fields
  and u alone;
* the zero crossing of dT/T (symmetrized about H/2) from the wall, in y/H;
* the slip's part: du of the first slice over max |du|, and the amplitudes of slip, sigma_w, tau_w, T_mean per unit
  X amplitude (fixed-tau fits of the runner's observables, benchmarks.slow_mode_sweep.observable_series; theory from
  the eigenvector);
* tau of the pattern against tau_s and the observables' own single fits (slow_mode_sweep.relax_fit_errors) over the
  same window (do X, slip and the wall stresses relax together?).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from benchmarks._figures import save_figure
from benchmarks.relaxation import bin_series
from benchmarks.slow_mode_sweep import (_run_dir, observable_series, psi_label, relax_fit_errors,
                                        theory_nu_bar)
from lammps_inputs.formats import SPHERE_VOLUME
from lammps_inputs.runner import load_series

FIELDS = ("nu", "u", "T")
OBS = ("X", "slip", "sigma_w", "tau_w", "T_mean")
WALLS = ("corrected", "richman")
H = 18.0


# ----------------------------------------------------------------------------------------------------------------
# DEM series
# ----------------------------------------------------------------------------------------------------------------
def slice_series(path: Path, width: float) -> dict:
    """Bin means (bins x slices) of the slice nu, u, T and of the runner's observables (OBS) of one run."""
    run, case = _run_dir(path)
    sc = json.loads((run / "scene.json").read_text())
    n_chunks = 0
    while (run / "chunks" / f"data.{n_chunks}.npz").exists():
        n_chunks += 1
    S = load_series(run, n_chunks, sc)
    t = np.asarray(S["t"], float)
    dk = sc["deck"]
    ns = int(dk["n_slices"])
    w = (float(dk["slice_hi"]) - float(dk["slice_lo"])) / ns
    c = np.asarray(S["count"], float)
    raw = {"nu": c * SPHERE_VOLUME / (float(sc["wall_area"]) * w), "u": np.asarray(S["ux"], float),
           "T": np.asarray(S["T_slice"], float)}
    per, _ = observable_series(S, sc)
    out = {"scene": sc, "case": case, "run": run, "edges": float(dk["slice_lo"]) + w * np.arange(ns + 1)}
    for k, q in raw.items():
        cols = [bin_series(t, q[:, j], width) for j in range(ns)]
        out["t"] = cols[0][0]
        out[k] = np.array([b for _, b in cols]).T
    for k in OBS:
        out[k] = bin_series(t, per[k], width)[1]
    return out


def relative_deviations(d: dict, ref: float) -> tuple[np.ndarray, dict]:
    """z (bins x 3 ns): nu/nu_ref - 1, u - u_ref, T/T_ref - 1 per slice; q_ref = mean of the last ``ref`` d/V."""
    late = d["t"] >= d["t"][-1] - ref
    qref = {k: d[k][late].mean(axis=0) for k in FIELDS + OBS}
    z = np.hstack([d["nu"] / qref["nu"] - 1.0, d["u"] - qref["u"], d["T"] / qref["T"] - 1.0])
    return z, qref


# ----------------------------------------------------------------------------------------------------------------
# pattern extraction
# ----------------------------------------------------------------------------------------------------------------
def noise_level(Z: np.ndarray) -> np.ndarray:
    """Per column the bin-to-bin noise: std of the first differences / sqrt 2 (a slow trend hardly enters)."""
    return np.maximum(np.std(np.diff(Z, axis=0), axis=0, ddof=1) / math.sqrt(2.0), 1e-300)


def _project(tt, Z, tau):
    G = np.column_stack([np.ones_like(tt), np.exp(-tt / tau)])
    coef, *_ = np.linalg.lstsq(G, Z, rcond=None)
    return coef, Z - G @ coef


def common_tau_fit(t: np.ndarray, Z: np.ndarray, sigma: np.ndarray, use: np.ndarray | None = None,
                   tau_range: tuple[float, float] | None = None) -> dict:
    """Z_j(t) = c_j + A_j exp(-(t - t[0])/tau), one tau for all columns (variable projection: c, A linear at given
    tau; tau minimizes sum over the ``use`` columns of (residual/sigma_j)^2, log-grid then bounded refinement).
    Columns outside ``use`` get their c, A at that tau without taking part in choosing it."""
    tt = np.asarray(t, float) - float(t[0])
    use = np.ones(Z.shape[1], bool) if use is None else np.asarray(use, bool)
    dt = float(np.mean(np.diff(tt)))
    lo, hi = tau_range or (0.5 * dt, 5.0 * max(tt[-1], dt))
    W = 1.0 / sigma[use]

    def chi2(ltau):
        return float(np.sum((_project(tt, Z[:, use], math.exp(ltau))[1] * W) ** 2))

    grid = np.linspace(math.log(lo), math.log(hi), 60)
    vals = [chi2(g) for g in grid]
    i = int(np.argmin(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    r = minimize_scalar(chi2, bounds=(a, b), method="bounded", options={"xatol": 1e-4})
    tau = math.exp(float(r.x))
    coef, res = _project(tt, Z, tau)
    chi0 = float(np.sum(((Z[:, use] - Z[:, use].mean(axis=0)) * W) ** 2))  # no decay at all
    dof = max(Z.shape[0] * int(use.sum()) - 2 * int(use.sum()) - 1, 1)
    return {"tau": tau, "c": coef[0], "A": coef[1], "resid": res, "chi2": float(r.fun), "chi2_flat": chi0,
            "chi2_dof": float(r.fun) / dof, "at_bound": bool(tau < 1.01 * lo or tau > 0.99 * hi)}


def residual_coherence(resid: np.ndarray, sigma: np.ndarray) -> float:
    """Lag-1 autocorrelation of the leading time series of the whitened residuals (SVD): ~0 when what the single
    pattern leaves is noise, large when a second slow pattern is left."""
    U, s, _ = np.linalg.svd(resid / sigma[None, :], full_matrices=False)
    a = U[:, 0] * s[0]
    a = a - a.mean()
    return float(np.sum(a[1:] * a[:-1]) / max(np.sum(a * a), 1e-300))


def bootstrap_block(resid: np.ndarray, sigma: np.ndarray) -> int:
    """Block length (bins) for :func:`block_bootstrap`: twice the integrated autocorrelation time of the whitened
    residuals' leading component (the slow fluctuations the single pattern leaves), at least 3 bins."""
    from lammps_inputs.steady import autocorr_time

    U, s, _ = np.linalg.svd(resid / sigma[None, :], full_matrices=False)
    return int(min(max(3, math.ceil(2.0 * autocorr_time(U[:, 0] * s[0], 1.0))), max(3, resid.shape[0] // 4)))


def block_bootstrap(t, Z, sigma, use, fit: dict, n_boot: int, block: int = 3, seed: int = 0) -> dict:
    """Moving-block bootstrap of the residual rows (time blocks of ``block`` bins keep the time correlation and the
    cross-slice one): Z* = fit + resampled residuals, refitted.  Returns the replicates' tau and A."""
    rng = np.random.default_rng(seed)
    tt = np.asarray(t, float) - float(t[0])
    model = fit["c"][None, :] + fit["A"][None, :] * np.exp(-tt / fit["tau"])[:, None]
    n = Z.shape[0]
    nb = int(math.ceil(n / block))
    taus, As = [], []
    for _ in range(n_boot):
        starts = rng.integers(0, n - block + 1, nb)
        idx = np.concatenate([np.arange(s, s + block) for s in starts])[:n]
        f = common_tau_fit(t, model + fit["resid"][idx], sigma, use)
        taus.append(f["tau"])
        As.append(f["A"])
    return {"tau": np.array(taus), "A": np.array(As)}


def dominant_pattern(Z: np.ndarray, sigma: np.ndarray) -> dict:
    """SVD of the noise-whitened matrix, each column's time mean removed (a separable pattern A_j g(t) keeps its A
    exactly, whatever g; no reference state enters): the first pattern (unwhitened, unit norm), the first two
    singular values over the Marchenko-Pastur edge sqrt(rows - 1) + sqrt(columns) of unit white noise, the first's
    variance share."""
    U, s, Vt = np.linalg.svd((Z - Z.mean(axis=0)) / sigma[None, :], full_matrices=False)
    edge = math.sqrt(Z.shape[0] - 1) + math.sqrt(Z.shape[1])
    v = Vt[0] * sigma
    return {"pattern": v / np.linalg.norm(v), "s1": float(s[0] / edge), "s2": float(s[1] / edge),
            "share1": float(s[0] ** 2 / np.sum(s ** 2)), "amp": U[:, 0] * s[0]}


# ----------------------------------------------------------------------------------------------------------------
# shape statistics (DEM pattern and mapped theory mode alike)
# ----------------------------------------------------------------------------------------------------------------
def split_fields(A: np.ndarray, ns: int) -> dict:
    return {f: A[i * ns:(i + 1) * ns] for i, f in enumerate(FIELDS)}


def mirror(A: np.ndarray, ns: int) -> np.ndarray:
    """The reflection y -> H - y of a pattern that keeps the steady state's symmetry (nu, T even, u - 1/2 odd)."""
    p = split_fields(A, ns)
    return np.concatenate([p["nu"][::-1], -p["u"][::-1], p["T"][::-1]])


def pattern_stats(A: np.ndarray, ns: int, yc: np.ndarray, counts: np.ndarray, var: np.ndarray | None = None) -> dict:
    """Shares of |dnu/nu|, |du|, |dT/T| (norms over the slices), symmetric share of |A|^2 (all fields; u alone), the
    zero crossing of the symmetrized dT/T from the wall (y/H), |du(first slice)|/max|du| of the symmetric part, dX
    (central-half mass fraction, weights ``counts``) and the slip 0.5 (du_first - du_last).  ``var``: per-entry noise
    variance of A; norms are then debiased (|A_f|^2 - sum var)."""
    var = np.zeros_like(A) if var is None else var
    p, v = split_fields(A, ns), split_fields(var, ns)
    norm = {f: math.sqrt(max(float(p[f] @ p[f] - v[f].sum()), 0.0)) for f in FIELDS}
    tot = sum(norm.values()) or 1.0
    R = mirror(A, ns)
    sym = 0.5 * (A + R)
    N = float(var.sum())
    even = (float(sym @ sym) - 0.5 * N) / max(float(A @ A) - N, 1e-300)
    us = 0.5 * (p["u"] - p["u"][::-1])
    even_u = (float(us @ us) - 0.5 * v["u"].sum()) / max(float(p["u"] @ p["u"]) - v["u"].sum(), 1e-300)
    Ts = 0.5 * (p["T"] + p["T"][::-1])
    half = ns // 2 + 1
    y0 = math.nan
    for i in range(half - 1):
        if np.sign(Ts[i + 1]) != np.sign(Ts[0]):
            y0 = float(yc[i] + (yc[i + 1] - yc[i]) * Ts[i] / (Ts[i] - Ts[i + 1])) / H
            break
    q4 = ns // 4
    M = counts.sum()
    dc = counts * p["nu"]
    X = counts[q4:ns - q4].sum() / M
    dX = float(dc[q4:ns - q4].sum() / M - X * dc.sum() / M)
    even, even_u = (float(np.clip(x, 0.0, 1.0)) for x in (even, even_u))  # debiased; noise can push them out
    return {"shares": {f: norm[f] / tot for f in FIELDS}, "even": even, "even_u": even_u, "T_zero": y0,
            "duw": float(abs(us[0]) / max(np.abs(us).max(), 1e-300)), "dX": dX,
            "dslip": float(0.5 * (p["u"][0] - p["u"][-1]))}


def overlaps(A: np.ndarray, P: np.ndarray, ns: int) -> dict:
    """cos(A, P), total and per field, with P's sign chosen so that the total is >= 0; also without the first slice
    at each wall (total and nu)."""
    sgn = 1.0 if A @ P >= 0 else -1.0
    P = sgn * P
    cos = lambda a, b: float(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300))  # noqa: E731
    pa, pp = split_fields(A, ns), split_fields(P, ns)
    inner = np.concatenate([np.arange(1, ns - 1) + i * ns for i in range(3)])  # without the wall slices
    return {"total": cos(A, P), **{f: cos(pa[f], pp[f]) for f in FIELDS}, "inner": cos(A[inner], P[inner]),
            "nu_inner": cos(pa["nu"][1:-1], pp["nu"][1:-1])}


# ----------------------------------------------------------------------------------------------------------------
# theory mode mapped onto the slices
# ----------------------------------------------------------------------------------------------------------------
def slice_mode(y, nu0, u0, T0, dnu, du, dT, edges, n_sub: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """The linearized slice averages of a perturbation (dnu, du, dT on the nodes y of [0, H]) as the DEM measures
    them: per slice (its part within [y0, yN]) N = <nu>, U = <nu u>/<nu>, Th = <nu T>/<nu>, so
    dN/N = <dnu>/<nu>, dU = (<dnu u + nu du> - U <dnu>)/<nu>, dTh/Th = (<dnu T + nu dT> - Th <dnu>)/<nu T>.
    Returns (3 ns relative pattern (dN/N, dU, dTh/Th), the slices' <nu> (for dX))."""
    lo_y, hi_y = float(y[0]), float(y[-1])
    Ns = []
    out = {"nu": [], "u": [], "T": []}
    for a, b in zip(edges[:-1], edges[1:]):
        a, b = max(a, lo_y), min(b, hi_y)
        s = a + (b - a) * (np.arange(n_sub) + 0.5) / n_sub  # midpoints: the mean is the slice average
        g = {k: np.interp(s, y, v) for k, v in (("nu", nu0), ("u", u0), ("T", T0), ("dnu", dnu), ("du", du),
                                                ("dT", dT))}
        m = lambda q: float(np.mean(q))  # noqa: E731
        N, dN = m(g["nu"]), m(g["dnu"])
        U = m(g["nu"] * g["u"]) / N
        Th = m(g["nu"] * g["T"]) / N
        out["nu"].append(dN / N)
        out["u"].append((m(g["dnu"] * g["u"] + g["nu"] * g["du"]) - U * dN) / N)
        out["T"].append((m(g["dnu"] * g["T"] + g["nu"] * g["dT"]) - Th * dN) / (N * Th))
        Ns.append(N)
    return np.concatenate([np.array(out[f]) for f in FIELDS]), np.array(Ns)


def theory_observables(sol, y, vec) -> dict:
    """Per unit eigenvector: d ln sigma (uniform at linear order; at H/2), d ln tau at the bottom wall, d ln T_mean
    (mass-weighted gap mean), the eigenvector's own slip du(0)."""
    from theory.couette_problem import Kinetics

    p = sol.parameters
    n = y.size
    f = sol.sample(y)
    dnu, du, dT = vec[:n], vec[n:2 * n], vec[2 * n:3 * n]
    kin = Kinetics(p["e"], nu_s=p["nu_s"], nu_m=p["nu_m"], g0=p["g0"])
    h = 1e-6
    k0, kp, km = kin(f["nu"]), kin(f["nu"] + h), kin(f["nu"] - h)
    d1 = (kp["f1"] - km["f1"]) / (2 * h)
    d2 = (kp["f2"] - km["f2"]) / (2 * h)
    c = n // 2
    dls = float((d1[c] * dnu[c] * f["T"][c] + k0["f1"][c] * dT[c]) / (k0["f1"][c] * f["T"][c]))
    g = np.gradient(f["u"], y, edge_order=2)
    dg = np.gradient(du, y, edge_order=2)
    dlt = float(d2[0] * dnu[0] / k0["f2"][0] + 0.5 * dT[0] / f["T"][0] + dg[0] / g[0])
    num = np.trapezoid(dnu * f["T"] + f["nu"] * dT, y)
    dlT = float(num / np.trapezoid(f["nu"] * f["T"], y) - np.trapezoid(dnu, y) / np.trapezoid(f["nu"], y))
    return {"sigma_w": dls, "tau_w": dlt, "T_mean": dlT}


def theory_mode(e: float, psi: float, nu_bar: float, wall: str, edges: np.ndarray) -> dict:
    """The slowest symmetric eigenvector at (e, psi, nu_bar), mapped onto the slices, with its statistics."""
    from benchmarks.slow_mode_mechanism import composition
    from theory import couette
    from theory.isobaric import switched_slowest_symmetric
    from theory.stability import discrete_operator

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = couette.solve(e, psi, nu_bar, H, wall)
    if not s.converged:
        return {"ok": False, "why": s.message[:60]}
    m = switched_slowest_symmetric(s, 2)
    y, vec = m["y"], m["vec"]
    res = discrete_operator(s, 2)[3]
    n = y.size
    f = s.sample(y)
    P, Ns = slice_mode(y, f["nu"], f["u"], f["T"], vec[:n], vec[n:2 * n], vec[2 * n:3 * n], edges)
    ns = edges.size - 1
    yc = 0.5 * (edges[1:] + edges[:-1])
    # the slices' mass in the DEM's convention (count over the full slice width: the in-gap mean times in-gap width /
    # width), so that dX weights the wall slices as the DEM's X does and the mapped mode conserves mass (sum dc = 0)
    w_in = np.minimum(edges[1:], y[-1]) - np.maximum(edges[:-1], y[0])
    counts = Ns * w_in / np.diff(edges)
    st = pattern_stats(P, ns, yc, counts)
    rel, core, y0, duw = composition(vec, y, s)
    ob = theory_observables(s, y, vec)
    # per unit X amplitude (the slice-mapped dX, as the DEM's)
    per_X = {"slip": st["dslip"] / st["dX"], **{k: v / st["dX"] for k, v in ob.items()},
             "slip_native": float(vec[n]) / st["dX"]}
    return {"ok": bool(res < 0.1), "residual": float(res), "tau_s": float(-1.0 / m["lam"].real), "P": P, "stats": st,
            "native": {"shares": dict(zip(FIELDS, rel)), "T_zero": y0 / H, "duw": duw, "core_T2": core},
            "per_X": per_X, "u_w": float(s.u_w), "sol": s, "y": y, "vec": vec, "N_slices": Ns,
            "counts": counts}


# ----------------------------------------------------------------------------------------------------------------
def analyse_run(path: Path, a, theory_cache: dict) -> dict:
    d = slice_series(path, a.bin)
    sc = d["scene"]
    ns = d["nu"].shape[1]
    edges = d["edges"]
    yc = 0.5 * (edges[1:] + edges[:-1])
    z, qref = relative_deviations(d, a.ref)
    obs = np.column_stack([d[k] / (qref[k] if k in ("sigma_w", "tau_w", "T_mean") else 1.0) for k in OBS])
    t = d["t"]
    m = t >= a.t0
    Z = np.hstack([z, obs])[m]
    tw = t[m]
    use = np.arange(Z.shape[1]) < 3 * ns
    sigma = noise_level(Z)
    fit = common_tau_fit(tw, Z, sigma, use)
    block = bootstrap_block(fit["resid"][:, use], sigma[use])
    boot = block_bootstrap(tw, Z, sigma, use, fit, a.boot, block)
    var = boot["A"].var(axis=0, ddof=1)
    A = fit["A"][:3 * ns]
    counts = qref["nu"]
    st = pattern_stats(A, ns, yc, counts, var[:3 * ns])
    bst = [pattern_stats(b[:3 * ns], ns, yc, counts, var[:3 * ns]) for b in boot["A"]]
    noise2 = float(var[:3 * ns].sum())
    snr = math.sqrt(max(float(A @ A) / max(noise2, 1e-300), 0.0))
    dom = dominant_pattern(Z[:, use], sigma[use])  # model-free: no exponential, no reference state
    coh = residual_coherence(fit["resid"][:, use], sigma[use])
    iA = np.arange(len(OBS)) + 3 * ns
    Xa = fit["A"][iA[0]]
    per_X = {k: fit["A"][i] / Xa for k, i in zip(OBS[1:], iA[1:])}
    per_X_b = {k: boot["A"][:, i] / boot["A"][:, iA[0]] for k, i in zip(OBS[1:], iA[1:])}
    single = {k: relax_fit_errors(tw, Z[:, i]) for k, i in zip(OBS, iA)}
    e, psi = float(sc["e"]), float(sc["psi"])
    nub, _ = theory_nu_bar(d["case"], sc)
    key = (round(e, 4), round(psi, 6), round(nub, 3))
    if key not in theory_cache:
        theory_cache[key] = {w: theory_mode(e, psi, nub, w, edges) for w in WALLS}
    th = theory_cache[key]
    comp = {}
    for w in WALLS:
        if not th[w].get("ok"):
            continue
        P = th[w]["P"]
        ov = overlaps(A, P, ns)
        ovb = [overlaps(b[:3 * ns], P, ns) for b in boot["A"]]
        ceil = {f: math.sqrt(max(1.0 - var[i * ns:(i + 1) * ns].sum()
                                 / max(float(A[i * ns:(i + 1) * ns] @ A[i * ns:(i + 1) * ns]), 1e-300), 0.0))
                for i, f in enumerate(FIELDS)}
        ceil["total"] = math.sqrt(max(1.0 - noise2 / max(float(A @ A), 1e-300), 0.0))
        comp[w] = {"cos": ov, "cos_err": {k: float(np.std([o[k] for o in ovb], ddof=1)) for k in ov}, "ceil": ceil}
    err = lambda key, sub=None: float(np.nanstd([b[key][sub] if sub else b[key] for b in bst], ddof=1))  # noqa: E731
    st_err = {"shares": {f: err("shares", f) for f in FIELDS}, **{k: err(k) for k in ("even", "even_u", "T_zero",
                                                                                        "duw", "dX", "dslip")}}
    tau_b = boot["tau"]
    resolved = bool(snr > 3 and not fit["at_bound"] and fit["tau"] < tw[-1] - tw[0])
    return dict(name=d["case"].name, e=e, psi=psi_label(psi), t_end=float(t[-1]), nu_bar=nub, ns=ns, yc=yc,
                A=A, var=var[:3 * ns], fit=fit, coherence=coh, block=block, tau_err=float(np.std(tau_b, ddof=1)), snr=snr, resolved=resolved,
                stats=st, stats_err=st_err, dom=dom, per_X=per_X,
                per_X_err={k: float(np.nanstd(v, ddof=1)) for k, v in per_X_b.items()}, single=single, theory=th,
                comp=comp, n_bins=int(m.sum()), span=float(tw[-1] - tw[0]), qref=qref, edges=edges,
                A_full=fit["A"], boot_A=boot["A"], scene=sc)


def _pm(v, e, f="{:.2f}"):
    return f"{f.format(v)}+-{f.format(e)}" if np.isfinite(v) else "-"


def print_runs(rows):
    print("\n## Per run: DEM pattern (common-tau fit from t0) against the theory's slowest symmetric mode "
          "(corrected wall; Richman in the summary)")
    print("# tau: the pattern's decay time +- block-bootstrap error; SNR = |A|/noise norm; chi2/n: weighted residual per "
          "degree of freedom (1: noise as estimated); rho1: lag-1 autocorrelation of the residuals' leading component "
          "(~0: one pattern leaves noise); blk: bootstrap block (bins: 2 x that component's autocorrelation time); SVD s1, s2: first two "
          "singular values of the whitened deviations over the noise edge (>1: above noise), cos(SVD, fit); "
          "shares nu/u/T (debiased); even: symmetric share of |A|^2 (all / u alone; debiased, clipped to [0, 1]); T0: zero of dT/T (y/H); "
          "du_w: |du first slice|/max|du|; cos: overlap with the theory (total, nu, u, T) [noise ceiling of total]")
    print(f"{'run':18s} {'e':>4s} {'t_end':>5s} {'bins':>4s} {'tau':>11s} {'tau_s c/r':>9s} {'SNR':>5s} "
          f"{'chi2/n':>6s} {'rho1':>5s} {'blk':>3s} {'s1':>5s} {'s2':>5s} {'cosSVD':>6s} | {'sh nu':>10s} {'sh u':>10s} {'sh T':>10s} {'even':>10s} "
          f"{'even_u':>10s} {'T0 y/H':>10s} {'du_w':>10s} | {'cos tot':>10s} {'ceil':>4s} {'cos nu':>10s} "
          f"{'cos u':>10s} {'cos T':>10s}")
    for r in rows:
        st, se, th = r["stats"], r["stats_err"], r["theory"]
        dom = r["dom"]
        cosd = abs(float(dom["pattern"] @ r["A"]) / np.linalg.norm(r["A"])) if dom else math.nan
        c = r["comp"].get("corrected")
        cc = (lambda k: _pm(c["cos"][k], c["cos_err"][k])) if c else (lambda k: "-")
        ts = "/".join(f"{th[w]['tau_s']:.0f}" if th[w].get("ok") else "nc" for w in WALLS)
        print(f"{r['name'][:18]:18s} {r['e']:4.2f} {r['t_end']:5.0f} {r['n_bins']:4d} "
              f"{r['fit']['tau']:5.0f}+-{r['tau_err']:<4.0f} {ts:>9s} {r['snr']:5.1f} "
              f"{r['fit']['chi2_dof']:6.2f} {r['coherence']:5.2f} {r['block']:3d} {dom['s1'] if dom else math.nan:5.2f} {dom['s2'] if dom else math.nan:5.2f} {cosd:6.2f} | "
              + " ".join(f"{_pm(st['shares'][f], se['shares'][f]):>10s}" for f in FIELDS)
              + f" {_pm(st['even'], se['even']):>10s} {_pm(st['even_u'], se['even_u']):>10s} "
              f"{_pm(st['T_zero'], se['T_zero']):>10s} {_pm(st['duw'], se['duw']):>10s} | {cc('total'):>10s} "
              f"{c['ceil']['total'] if c else math.nan:4.2f} {cc('nu'):>10s} {cc('u'):>10s} {cc('T'):>10s}"
              + ("" if r["resolved"] else "   (not resolved)"))


def print_theory(rows):
    print("\n## Theory's slowest symmetric mode per case (mapped onto the 19 slices; native: on its own nodes, "
          "benchmarks/slow_mode_mechanism.composition)")
    print(f"{'e':>4s} {'nu_bar':>6s} {'wall':9s} {'resid':>7s} {'tau_s':>6s} {'sh nu':>5s} {'sh u':>5s} "
          f"{'sh T':>5s} {'even_u':>6s} {'T0 y/H':>6s} {'du_w':>5s} | {'native nu/u/T':>14s} {'T0':>5s} {'du_w':>5s} "
          f"| per unit dX: {'slip':>6s} {'ln s_w':>7s} {'ln t_w':>7s} {'ln T_m':>7s}")
    seen = set()
    for r in rows:
        for w in WALLS:
            th = r["theory"][w]
            key = (r["e"], round(r["nu_bar"], 3), w)
            if key in seen or "P" not in th:
                continue
            seen.add(key)
            st, nv, px = th["stats"], th["native"], th["per_X"]
            print(f"{r['e']:4.2f} {r['nu_bar']:6.4f} {w:9s} {th['residual']:7.1e} {th['tau_s']:6.0f} "
                  + " ".join(f"{st['shares'][f]:5.2f}" for f in FIELDS)
                  + f" {st['even_u']:6.3f} {st['T_zero']:6.3f} {st['duw']:5.2f} | "
                  + "/".join(f"{nv['shares'][f]:.2f}" for f in FIELDS)
                  + f" {nv['T_zero']:5.3f} {nv['duw']:5.2f} |              {px['slip']:6.2f} {px['sigma_w']:7.2f} "
                  f"{px['tau_w']:7.2f} {px['T_mean']:7.2f}")


def print_observables(rows):
    print("\n## Observables: single fits over the same window (relax_fit_errors: tau +- err where resolved, else "
          "[change]) and amplitudes per unit X amplitude at the pattern's tau (+- bootstrap); theory (corrected)")
    print(f"{'run':18s} {'e':>4s} {'tau pattern':>11s} " + " ".join(f"{'tau ' + k:>15s}" for k in OBS)
          + " | " + " ".join(f"{'d' + k + '/dX':>14s}" for k in OBS[1:]) + " | theory " + " ".join(
              f"{k:>7s}" for k in OBS[1:]))
    for r in rows:
        th = r["theory"]["corrected"]
        cells = []
        for k in OBS:
            f = r["single"][k]
            cells.append(f"{f['tau']:6.0f}+-{f['tau_err']:<5.0f}" if f["resolved"] else f"[{f['change']:+.2g}]")
        px = th.get("per_X", {})
        print(f"{r['name'][:18]:18s} {r['e']:4.2f} {r['fit']['tau']:5.0f}+-{r['tau_err']:<4.0f} "
              + " ".join(f"{c:>15s}" for c in cells) + " | "
              + " ".join(f"{_pm(r['per_X'][k], r['per_X_err'][k]):>14s}" for k in OBS[1:]) + " | "
              + " ".join(f"{px.get(k, math.nan):7.2f}" for k in OBS[1:]))


def _seed_mean(vals):
    """(mean, max(formal/n^(1/2) combined, half the spread)) of (value, err) pairs."""
    v = [(x, s) for x, s in vals if np.isfinite(x)]
    if not v:
        return math.nan, math.nan
    x, s = np.array(v).T
    return float(x.mean()), max(float(math.sqrt((s ** 2).sum()) / len(x)), float(0.5 * (x.max() - x.min())))


def print_summary(rows):
    print("\n## Summary per e (resolved runs; mean over seeds, err = max(bootstrap, half the seed spread)) against the "
          "theory (corrected / Richman; cos nu, u, T, inner (all fields without the first slice at each wall), nu inner: "
          "corrected)")
    print(f"{'e':>4s} {'n':>1s} {'tau DEM':>11s} {'tau_s c/r':>9s} {'DEM/tau_s':>9s} | {'cos tot c':>10s} "
          f"{'cos tot r':>10s} {'ceil':>4s} {'cos nu':>10s} {'cos u':>10s} {'cos T':>10s} {'cos inner':>10s} "
          f"{'nu inner':>10s} | {'DEM sh nu/u/T':>24s} "
          f"{'th nu/u/T c':>14s} | {'even_u':>10s} | {'T0 DEM':>10s} {'T0 c/r':>9s} | {'du_w DEM':>10s} "
          f"{'du_w c/r':>9s} | {'dslip/dX':>11s} {'th c/r':>9s}")
    out = []
    for e in sorted({r["e"] for r in rows}):
        rs = [r for r in rows if r["e"] == e and r["resolved"]]
        if not rs:
            print(f"{e:4.2f} 0 no run resolves a decaying pattern (SNR > 3, tau inside the window)")
            continue
        g = lambda f: _seed_mean([f(r) for r in rs])  # noqa: E731
        tau = g(lambda r: (r["fit"]["tau"], r["tau_err"]))
        th = rs[0]["theory"]
        ts = [th[w]["tau_s"] if th[w].get("ok") else math.nan for w in WALLS]
        cos = {w: {k: g(lambda r: (r["comp"][w]["cos"][k], r["comp"][w]["cos_err"][k])) for k in
                   ("total",) + FIELDS + ("inner", "nu_inner")} for w in WALLS if all(w in r["comp"] for r in rs)}
        ceils = [r["comp"][w]["ceil"]["total"] for r in rs for w in WALLS[:1] if w in r["comp"]]
        ceil = float(np.mean(ceils)) if ceils else math.nan  # the corrected wall's theory may not converge (pi/3)
        sh = {f: g(lambda r: (r["stats"]["shares"][f], r["stats_err"]["shares"][f])) for f in FIELDS}
        ev = g(lambda r: (r["stats"]["even_u"], r["stats_err"]["even_u"]))
        t0 = g(lambda r: (r["stats"]["T_zero"], r["stats_err"]["T_zero"]))
        dw = g(lambda r: (r["stats"]["duw"], r["stats_err"]["duw"]))
        sx = g(lambda r: (r["per_X"]["slip"], r["per_X_err"]["slip"]))
        tst = [th[w]["stats"] for w in WALLS if th[w].get("ok")]
        if not tst:
            print(f"{e:4.2f} {len(rs):1d} {tau[0]:5.0f}+-{tau[1]:<4.0f} no converged theory mode at this case")
            continue
        c_, r_ = cos.get("corrected", {}), cos.get("richman", {})
        pc = lambda d, k: _pm(*d[k]) if k in d else "-"  # noqa: E731
        print(f"{e:4.2f} {len(rs):1d} {tau[0]:5.0f}+-{tau[1]:<4.0f} {ts[0]:4.0f}/{ts[1]:<4.0f} "
              f"{tau[0] / ts[0]:4.2f}/{tau[0] / ts[1]:4.2f} | {pc(c_, 'total'):>10s} {pc(r_, 'total'):>10s} "
              f"{ceil:4.2f} {pc(c_, 'nu'):>10s} {pc(c_, 'u'):>10s} {pc(c_, 'T'):>10s} {pc(c_, 'inner'):>10s} {pc(c_, 'nu_inner'):>10s} | "
              + "/".join(_pm(*sh[f]) for f in FIELDS) + " "
              + "/".join(f"{tst[0]['shares'][f]:.2f}" for f in FIELDS) + f" | {_pm(*ev):>10s} | "
              f"{_pm(*t0, '{:.3f}'):>10s} " + "/".join(f"{s['T_zero']:.2f}" for s in tst) + f" | {_pm(*dw):>10s} "
              + "/".join(f"{s['duw']:.2f}" for s in tst) + f" | {_pm(*sx):>11s} "
              + "/".join(f"{th[w]['per_X']['slip']:.2f}" for w in WALLS if th[w].get("ok")))
        out.append(dict(e=e, tau=tau, ts=ts, cos=cos, sh=sh, even_u=ev, T0=t0, duw=dw, slipX=sx))
    return out


def plot_shapes(rows, path: Path):
    """Per e (columns) the DEM patterns of both seeds (points, +- bootstrap) and the theory's mode (lines: corrected
    solid, Richman dashed) for dnu/nu, du, dT/T (rows), scaled to the DEM's least-squares amplitude."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    es = sorted({r["e"] for r in rows})
    fig, axs = plt.subplots(3, len(es), figsize=(3.6 * len(es), 8), sharex=True, squeeze=False)
    for j, e in enumerate(es):
        for k, r in enumerate([r for r in rows if r["e"] == e]):
            ns = r["ns"]
            A, sd = r["A"], np.sqrt(r["var"])
            y = r["yc"] / H
            for i, f in enumerate(FIELDS):
                sl = slice(i * ns, (i + 1) * ns)
                axs[i, j].errorbar(y, A[sl], yerr=sd[sl], fmt="os"[k % 2], ms=3, color=f"C{k}",
                                   label=f"DEM {r['name'][-2:]} (tau {r['fit']['tau']:.0f})")
                for w, ls in zip(WALLS, ("-", "--")):
                    th = r["theory"][w]
                    if not th.get("ok"):
                        continue
                    P = th["P"]
                    P = P * float(A @ P) / float(P @ P)
                    axs[i, j].plot(y, P[sl], ls, color=f"C{k}", lw=1)
        for i, f in enumerate(FIELDS):
            axs[i, j].axhline(0, color="0.7", lw=0.5)
            axs[i, j].set_ylabel({"nu": "dnu/nu", "u": "du", "T": "dT/T"}[f])
        axs[0, j].set_title(f"pi/5, e = {e:.2f}")
        axs[-1, j].set_xlabel("y/H")
        axs[0, j].legend(fontsize=7)
    save_figure(fig, path)


def fit_arguments(doc: str, argv=None) -> argparse.Namespace:
    """The command line of the mode-shape fit (runs, --bin, --t0, --ref, --boot, --plot), shared with
    benchmarks/slow_mode_wall.py, which runs the same fit; prints the fit's settings and the machine load."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--bin", type=float, default=100.0)
    ap.add_argument("--t0", type=float, default=200.0)
    ap.add_argument("--ref", type=float, default=1000.0)
    ap.add_argument("--boot", type=int, default=200)
    ap.add_argument("--plot", type=Path)
    a = ap.parse_args(argv)
    return a


def print_fit_settings(script: str, a: argparse.Namespace) -> None:
    print(f"# benchmarks/{script}: bins {a.bin:g} d/V, window t >= {a.t0:g}, reference = mean of the last "
          f"{a.ref:g} d/V, {a.boot} block-bootstrap replicates; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores (shared machine)")


def main(argv=None):
    a = fit_arguments(__doc__, argv)
    c0 = time.process_time()
    print_fit_settings("slow_mode_shape.py", a)
    cache, rows = {}, []
    for p in a.runs:
        rows.append(analyse_run(p, a, cache))
    print_runs(rows)
    print_theory(rows)
    print_observables(rows)
    print_summary(rows)
    if a.plot:
        plot_shapes(rows, a.plot)
    print(f"# CPU {time.process_time() - c0:.0f} s (analysis + theory)")


if __name__ == "__main__":
    main()
