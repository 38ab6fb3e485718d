"""Issue 14, question 4: the wall layer's part in the slow symmetric mode, DEM against the theory's eigenvector.

    ./run python benchmarks/slow_mode_wall.py RUN_DIR [RUN_DIR ...] [--bin 100] [--t0 200] [--ref 1000] [--boot 200]
        [--plot F]

RUN_DIR as in benchmarks/slow_mode_shape.py (read only; its fit, bootstrap and theory mode are reused:
slow_mode_shape.analyse_run).  Everything along the mode is given per unit amplitude of X (the central-half mass
fraction; > 0: mass into the core), DEM from the common-tau pattern A (+- its block bootstrap, every quantity
recomputed per replicate), theory from its slowest symmetric eigenvector (corrected / Richman wall).

What the theory's eigenvector says at the wall (derived from theory/stability.py's equations, the wall rows of the
BVP, thesis (6.15)/(6.29)).  The wall rows carry no time derivative (B = 0 there), so along the mode they hold in
their linearized form at every instant:

* slip law u_w = S(nu_0) (tau_0/sigma_0) T_0^(1/2), S = c h(nu_0) (c = sqrt(pi/2) Richman, exp(a - b e) corrected:
  the same d ln S/d nu for both walls), tau_0 = f2(nu_0) T_0^(1/2) u'_0, sigma_0 = f1(nu_0) T_0:

      d ln u_w = (d ln h/d nu - d ln f1/d nu)_0 dnu_0 - 1/2 dT_0/T_0 + d ln tau_0,
      d ln tau_0 = (d ln f2/d nu)_0 dnu_0 + 1/2 dT_0/T_0 + du'_0/u'_0;                                   (1)

* y-momentum 0 = -sigma' (quasi-static): d ln sigma is one number across the gap, the wall's included,

      d ln sigma = chi(nu) dnu/nu + dT/T  at every y,   chi = d ln f1/d ln nu;                               (2)

  "nearly isobaric" = the two terms nearly cancel in the core;
* the mass the mode moves: dX = -(mass change of the outer quarters)/M; the wall slices' share of that change.

(1) and (2) on the eigenvector's own nodal values are the known limit the code is checked against (they hold to the
Jacobian's difference error, the ``check`` columns, ~1e-6).  The DEM has no wall value: its first slice (centres in
[-0.5, 0.5] d, i.e. [0, 0.5] d in the gap at pi/5, where no centre sits below y = 0 and centres below y = 1/2 sit only
in the hollows between the glued spheres: accessible centre volume delta = the scene's pocket_depth_centre, 0.103 d per
unit area) stands for it, and the first layer (the first two slices, [0, 1.5] d: the centres of the layer touching the
wall peak near 0.6 d) as a second reading.  So the theory is also read the DEM way (its mode mapped on the slices,
benchmarks.slow_mode_shape.slice_mode, with the slices' mass in the DEM's count convention, and (1) fed with its
first-slice nu, T and the wall stresses): the difference between that and its nodal du(0) is what the substitution
costs, the calibration of the same test on the DEM.  Quantities:

* steady wall layer: the first slice's centre concentration over its in-gap part (count V/(A 0.5 d); also per
  accessible volume, count V/(A delta)) and the first layer's, against the theory's slice averages and its wall value
  nu(0); the Enskog mean free path lambda = 1/(6 sqrt2 nu g0) at nu(0); the theory's wall gradient lengths nu/|nu'|,
  T/|T'| at y = 0;
* along the mode: d ln nu_1/dX, d ln nu_L/dX and dnu_1/dX (the change of the first-slice excess over the theory),
  the first slices' share of the outer-quarter mass change, dslip/dX (first slice, as the runner's slip; and the first
  layer's mass-weighted velocity) and d ln u_w/dX against the slip law (1) fed with the DEM's own first-slice (or
  first-layer) nu, first-slice T and its measured wall shear stress (terms printed; and (1) with the measured sigma_w
  in place of f1(nu_1) T_1);
* pressure: the DEM's measured d ln sigma_w/dX against (2) on the DEM's own pattern, in the core (central half, mass
  weighted) and in the first slice, split into its chi dnu/nu and dT/T terms; chi of the theory's f1, and the DEM's own
  equation-of-state stiffness k = chi_DEM/chi read off its steady profile (:func:`profile_k`: at uniform sigma ln T =
  const - ln F(nu); k = 1 on the theory's own profile); (2) with chi_DEM = k chi;
* where the misfit lives: R = A - (least-squares multiple of the theory's mapped mode P); the share of |R|^2 in the six
  wall-slice entries (nu, u, T at both walls: 6 of the 57 entries) beside the noise's own share there (the bootstrap
  variance), and |R|^2 over the noise's sum (1: the misfit is noise).
"""
from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np

from benchmarks.slow_mode_shape import (OBS, WALLS, H, _pm, _seed_mean, analyse_run, fit_arguments,
                                        print_fit_settings, split_fields)
from theory.walls import richman_h

IX = {k: i for i, k in enumerate(OBS)}


# ----------------------------------------------------------------------------------------------------------------
# the theory's wall relations
# ----------------------------------------------------------------------------------------------------------------
def _kin(sol):
    from theory.couette_problem import Kinetics

    p = sol.parameters
    return Kinetics(p["e"], nu_s=p["nu_s"], nu_m=p["nu_m"], g0=p["g0"])


def log_derivs(kin, e: float, psi: float, nu: float, h: float = 1e-6) -> dict:
    """d ln h/d nu (Richman's h (6.16), the nu dependence of both walls' slip coefficient), d ln f1/d nu, d ln f2/d nu
    at ``nu`` (central differences), chi = nu d ln f1/d nu and g0."""
    nus = np.array([nu - h, nu, nu + h])
    k = kin(nus)
    hh = richman_h(nus, e, psi, k["f2"], k["g0"])
    d = lambda a: float((math.log(a[2]) - math.log(a[0])) / (2 * h))  # noqa: E731
    return {"lnh": d(hh), "lnf1": d(k["f1"]), "lnf2": d(k["f2"]), "chi": float(nu) * d(k["f1"]),
            "g0": float(k["g0"][1])}


def slip_law(dd: dict, dnu0: float, dlnT0: float, dlntau0: float) -> dict:
    """(1): d ln u_w from the wall's dnu_0, d ln T_0 and d ln tau_0, with its three terms."""
    t = {"nu": (dd["lnh"] - dd["lnf1"]) * dnu0, "T": -0.5 * dlnT0, "tau": dlntau0}
    return {"total": sum(t.values()), **t}


def slip_law_stress(dd: dict, dnu0: float, dlnT0: float, dlntau0: float, dlnsigma0: float) -> dict:
    """(1) with the wall stresses as measured: d ln u_w = (d ln h/d nu) dnu_0 + 1/2 dT_0/T_0 + d ln tau_0 - d ln sigma_0
    (equal to :func:`slip_law` when sigma_0 = f1(nu_0) T_0, as in the theory)."""
    t = {"nu": dd["lnh"] * dnu0, "T": 0.5 * dlnT0, "tau": dlntau0, "sigma": -dlnsigma0}
    return {"total": sum(t.values()), **t}


def eos(chi: float, dlnnu: float, dlnT: float) -> dict:
    """(2): d ln sigma = chi dnu/nu + dT/T with its two terms."""
    return {"total": chi * dlnnu + dlnT, "nu": chi * dlnnu, "T": dlnT}


def theory_slices(sol, edges: np.ndarray, n_sub: int = 40) -> dict:
    """The theory's steady state read the DEM way, per slice over its in-gap part: nu in the DEM's convention (the
    in-gap mean times in-gap width / slice width, as a count per full slice gives), the mass-weighted u and T."""
    y = np.unique(np.asarray(sol.y, float))
    f = sol.sample(y)
    out = {"nu": [], "u": [], "T": []}
    for a, b in zip(edges[:-1], edges[1:]):
        lo, hi = max(a, 0.0), min(b, H)
        s = lo + (hi - lo) * (np.arange(n_sub) + 0.5) / n_sub
        nu = np.interp(s, y, f["nu"])
        out["nu"].append(nu.mean() * (hi - lo) / (b - a))
        out["u"].append(float(np.mean(nu * np.interp(s, y, f["u"])) / nu.mean()))
        out["T"].append(float(np.mean(nu * np.interp(s, y, f["T"])) / nu.mean()))
    return {k: np.array(v) for k, v in out.items()}


def theory_wall(th: dict, edges: np.ndarray, e: float, psi: float) -> dict:
    """The wall quantities of the theory's mode (benchmarks.slow_mode_shape.theory_mode output), per unit dX of its
    slice-mapped pattern, nodal and read the DEM way; with the checks of (1) and (2) on the nodal values."""
    from theory.stability import _deriv3

    s, y, vec, P = th["sol"], th["y"], th["vec"], th["P"]
    n, ns = y.size, edges.size - 1
    f = s.sample(y)
    kin = _kin(s)
    dnu, du, dT = vec[:n], vec[n:2 * n], vec[2 * n:3 * n]
    dX = th["stats"]["dX"]
    g = _deriv3(f["u"][:, None], y)[:, 0]
    dg = _deriv3(du[:, None], y)[:, 0]
    k0 = kin(f["nu"])
    dd = log_derivs(kin, e, psi, float(f["nu"][0]))
    dlntau0 = dd["lnf2"] * dnu[0] + 0.5 * dT[0] / f["T"][0] + dg[0] / g[0]
    uw = float(f["u"][0])
    law = slip_law(dd, dnu[0], dT[0] / f["T"][0], dlntau0)
    c = n // 2
    chi = f["nu"] * k0["f1nu"] / k0["f1"]
    e_c = eos(float(chi[c]), dnu[c] / f["nu"][c], dT[c] / f["T"][c])
    e_w = eos(float(chi[0]), dnu[0] / f["nu"][0], dT[0] / f["T"][0])
    dls = chi * dnu / f["nu"] + dT / f["T"]  # (2) at every node: uniform
    # read the DEM way: first slice's relative nu, T and the slice-mapped slip; the wall stresses of the mode
    p = split_fields(P, ns)
    Ns = th["N_slices"]
    dd1 = log_derivs(kin, e, psi, float(Ns[0]))
    law_sl = slip_law(dd1, Ns[0] * p["nu"][0], p["T"][0], th["per_X"]["tau_w"] * dX)
    q4 = ns // 4
    dc = th["counts"] * p["nu"]
    outer = np.r_[np.arange(q4), np.arange(ns - q4, ns)]
    per = lambda v: float(v) / dX  # noqa: E731
    nu_L, dlnnu_L = wall_layer(th["counts"], p["nu"], edges)
    ts = theory_slices(s, edges)
    cnt = th["counts"]
    core = np.arange(q4, ns - q4)
    wts = cnt[core] / cnt[core].sum()
    nu_in = cnt * np.diff(edges) / np.array([in_gap_width(edges, i) for i in range(ns)])
    k_in = kin(nu_in)
    chi_sl = nu_in * k_in["f1nu"] / k_in["f1"]
    return {
        "dslip_L": per(layer_du(cnt, ts["u"], p["nu"], p["u"])), "chi_core_sl": float(wts @ chi_sl[core]),
        "k_profile": profile_k(kin, nu_in[core], ts["T"][core])[0], "dlnnu_core": per(wts @ p["nu"][core]),
        "nu0": float(f["nu"][0]), "nu1": float(Ns[0]), "T0": float(f["T"][0]), "u_w": uw,
        "T1_over_Tc": float(f["T"][0] / f["T"][c]),
        "l_nu": float(f["nu"][0] / max(abs(np.gradient(f["nu"], y)[0]), 1e-300)),
        "l_T": float(f["T"][0] / max(abs(np.gradient(f["T"], y)[0]), 1e-300)),
        "lam0": 1.0 / (6 * math.sqrt(2) * float(f["nu"][0]) * dd["g0"]),
        "Kn_T": 1.0 / (6 * math.sqrt(2) * float(f["nu"][0]) * dd["g0"]) / float(
            f["T"][0] / max(abs(np.gradient(f["T"], y)[0]), 1e-300)),
        "dlnnu1": per(p["nu"][0]), "dlnnu0": per(dnu[0] / f["nu"][0]), "dnu1": per(Ns[0] * p["nu"][0]),
        "dnu0": per(dnu[0]), "wall_mass_share": float((dc[0] + dc[-1]) / dc[outer].sum()),
        "dslip_slice": th["per_X"]["slip"], "dslip_node": per(du[0]), "dlnuw_node": per(du[0] / uw),
        "dlnT0": per(dT[0] / f["T"][0]), "dlnT1": per(p["T"][0]), "dlntau0": per(dlntau0),
        "law_node": {k: per(v) for k, v in law.items()}, "law_slice": {k: per(v) for k, v in law_sl.items()},
        "dlnuw_slice": th["per_X"]["slip"] / float(ts["u"][0]), "slip_slice": float(ts["u"][0]), "nu_layer": nu_L, "dlnnu_layer": per(dlnnu_L),
        "check_slip": float(law["total"] / (du[0] / uw) - 1.0),
        "check_sigma": float((dls.max() - dls.min()) / max(abs(dls[c]), 1e-300)),
        "dlnsigma": th["per_X"]["sigma_w"], "eos_core": {k: per(v) for k, v in e_c.items()},
        "eos_wall": {k: per(v) for k, v in e_w.items()}, "chi_core": float(chi[c]), "chi_wall": float(chi[0]),
    }


# ----------------------------------------------------------------------------------------------------------------
# the DEM's wall quantities from the pattern (one replicate at a time)
# ----------------------------------------------------------------------------------------------------------------
def in_gap_width(edges: np.ndarray, i: int) -> float:
    return float(min(edges[i + 1], H) - max(edges[i], 0.0))


def dem_wall_one(Af: np.ndarray, qref: dict, edges: np.ndarray, kin, e: float, psi: float, P=None) -> dict:
    """The wall quantities of one DEM pattern ``Af`` (3 ns slice entries dnu/nu, du, dT/T, then the OBS amplitudes
    X, slip, sigma_w/sigma_ref, tau_w/tau_ref, T_mean/T_ref), per unit X amplitude.  Wall-slice values are the
    symmetric mean of both walls (nu, T even, du odd).  ``P``: the theory's mapped pattern for the misfit split."""
    ns = edges.size - 1
    p = split_fields(Af[:3 * ns], ns)
    dX = float(Af[3 * ns + IX["X"]])
    w = edges[1] - edges[0]
    nu_sl = np.asarray(qref["nu"], float)
    nu1 = 0.5 * (nu_sl[0] * w / in_gap_width(edges, 0) + nu_sl[-1] * w / in_gap_width(edges, ns - 1))
    dlnnu1 = 0.5 * (p["nu"][0] + p["nu"][-1])
    dlnT1 = 0.5 * (p["T"][0] + p["T"][-1])
    dslip = float(Af[3 * ns + IX["slip"]])
    dlnsig = float(Af[3 * ns + IX["sigma_w"]])
    dlntau = float(Af[3 * ns + IX["tau_w"]])
    slip_ref = float(qref["slip"])
    dd = log_derivs(kin, e, psi, nu1)
    law = slip_law(dd, nu1 * dlnnu1, dlnT1, dlntau)
    law_s = slip_law_stress(dd, nu1 * dlnnu1, dlnT1, dlntau, dlnsig)
    k = kin(np.clip(nu_sl * w / np.array([in_gap_width(edges, i) for i in range(ns)]), 1e-6, None))
    nu_in = nu_sl * w / np.array([in_gap_width(edges, i) for i in range(ns)])
    chi = nu_in * k["f1nu"] / k["f1"]
    q4 = ns // 4
    core = np.arange(q4, ns - q4)
    wts = nu_sl[core] / nu_sl[core].sum()
    e_core = {"nu": float(wts @ (chi[core] * p["nu"][core])), "T": float(wts @ p["T"][core])}
    e_core["total"] = e_core["nu"] + e_core["T"]
    chi1 = 0.5 * (chi[0] + chi[-1])
    e_wall = eos(chi1, dlnnu1, dlnT1)
    k_d, k_de = profile_k(kin, nu_in[core], np.asarray(qref["T"], float)[core])
    e_core_d = {"nu": k_d * e_core["nu"], "T": e_core["T"]}
    e_core_d["total"] = e_core_d["nu"] + e_core_d["T"]
    nuL_chi = wall_layer(nu_sl, p["nu"], edges)
    ddL = log_derivs(kin, e, psi, nuL_chi[0])
    law_L = slip_law(ddL, nuL_chi[0] * nuL_chi[1], dlnT1, dlntau)
    dc = nu_sl * p["nu"]
    outer = np.r_[np.arange(q4), np.arange(ns - q4, ns)]
    nu_L, dlnnu_L = wall_layer(nu_sl, p["nu"], edges)
    duL = layer_du(nu_sl, np.asarray(qref["u"], float), p["nu"], p["u"])
    inner = np.arange(2, ns - 2)
    k_i, k_ie = profile_k(kin, nu_in[inner], np.asarray(qref["T"], float)[inner])
    e_inner_d = {"nu": k_i * e_core["nu"], "T": e_core["T"]}
    e_inner_d["total"] = e_inner_d["nu"] + e_inner_d["T"]
    out = {"nu1": nu1, "slip": slip_ref, "lam1": 1.0 / (6 * math.sqrt(2) * nu1 * dd["g0"]),
           "T1_over_Tc": float(0.5 * (qref["T"][0] + qref["T"][-1]) / qref["T"][ns // 2]),
           "dlnnu1": dlnnu1 / dX, "dnu1": nu1 * dlnnu1 / dX, "wall_mass_share": float((dc[0] + dc[-1]) / dc[outer].sum()),
           "dslip": dslip / dX, "dlnuw": dslip / slip_ref / dX, "dlnT1": dlnT1 / dX, "dlntau": dlntau / dX,
           "law": {kk: v / dX for kk, v in law.items()}, "law_s": {kk: v / dX for kk, v in law_s.items()},
           "dlnsigma": dlnsig / dX, "nu_layer": float(nu_L), "dlnnu_layer": float(dlnnu_L / dX),
           "nu2": float(0.5 * (nu_sl[1] + nu_sl[-2])), "dslip_L": duL / dX,
           "eos_inner_dem": {kk: v / dX for kk, v in e_inner_d.items()},
           "k_inner_dem": k_i, "k_inner_dem_err": k_ie, "dlnnu_core": float(wts @ p["nu"][core]) / dX,
           "eos_core": {kk: v / dX for kk, v in e_core.items()}, "eos_wall": {kk: v / dX for kk, v in e_wall.items()},
           "chi_core_th": float(wts @ chi[core]), "k_dem": k_d, "k_dem_err": k_de,
           "eos_core_dem": {kk: v / dX for kk, v in e_core_d.items()}, "law_L": {kk: v / dX for kk, v in law_L.items()}}
    # what the core's (nu, T) change with the DEM's own EOS leaves of the wall stress change; what the slip law leaves
    out["sig_minus_eos"] = out["dlnsigma"] - out["eos_core_dem"]["total"]
    out["uw_minus_law"] = out["dlnuw"] - out["law"]["total"]
    if P is not None:
        A = Af[:3 * ns]
        out["_R"] = A - P * float(A @ P) / float(P @ P)
    return out


def profile_k(kin, nu: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """How stiff the DEM's own equation of state is against the theory's f1, from its steady profile: where sigma is
    uniform (y-momentum) and a local equation of state sigma = F(nu) T holds, ln T = const - ln F(nu) across the
    slices; with F = f1^k locally (chi_DEM = k chi), the slope of ln T on ln f1(nu) is -k.  k = 1 for the theory's own
    profile (to the slice averaging).  Returns (k, its least-squares error)."""
    x, y = np.log(kin(np.asarray(nu, float))["f1"]), np.log(T)
    G = np.column_stack([np.ones_like(x), x])
    c, *_ = np.linalg.lstsq(G, y, rcond=None)
    r = y - G @ c
    s2 = float(r @ r) / max(x.size - 2, 1)
    cov = s2 * np.linalg.inv(G.T @ G)
    return float(-c[1]), float(math.sqrt(cov[1, 1]))


def layer_du(m: np.ndarray, u: np.ndarray, dlnm: np.ndarray, du: np.ndarray, n: int = 2) -> float:
    """The linearized change of the mass-weighted velocity of the first ``n`` slices, U_L = sum m u/sum m, symmetric
    mean of both walls (bottom U_L, top 1 - U_L): dU_L = sum m (du + (u - U_L) dln m)/sum m."""
    ns = m.size
    out = []
    for idx, sgn in ((np.arange(n), 1.0), (ns - 1 - np.arange(n), -1.0)):
        M = float(m[idx].sum())
        U = float(m[idx] @ u[idx]) / M
        out.append(sgn * float(m[idx] @ (du[idx] + (u[idx] - U) * dlnm[idx])) / M)
    return 0.5 * (out[0] + out[1])


def wall_layer(nu_sl: np.ndarray, dlnnu: np.ndarray, edges: np.ndarray, n: int = 2) -> tuple[float, float]:
    """The first ``n`` slices at each wall together (in-gap [0, 1.5] d for n = 2: the first layer of spheres, whose
    centres peak near y = 0.6 d): mean concentration over the in-gap part and its relative change (both walls)."""
    ns = edges.size - 1
    w = np.diff(edges)
    idx = (np.arange(n), ns - 1 - np.arange(n))
    m = [float(np.sum(nu_sl[i] * w[i])) for i in idx]
    L = [sum(in_gap_width(edges, j) for j in i) for i in idx]
    dm = [float(np.sum(nu_sl[i] * w[i] * dlnnu[i])) for i in idx]
    return 0.5 * (m[0] / L[0] + m[1] / L[1]), 0.5 * (dm[0] / m[0] + dm[1] / m[1])


WALL_ENTRIES = lambda ns: np.array([0, ns - 1, ns, 2 * ns - 1, 2 * ns, 3 * ns - 1])  # noqa: E731


def misfit_share(R: np.ndarray, var: np.ndarray, ns: int) -> tuple[float, float, float]:
    """Share of |R|^2 in the wall-slice entries; the noise's own share of the wall entries (what a misfit that is
    only noise would give); |R|^2 / sum var (~1: the misfit is noise)."""
    iw = WALL_ENTRIES(ns)
    return float(R[iw] @ R[iw] / (R @ R)), float(var[iw].sum() / var.sum()), float(R @ R / var.sum())


def _flat(d: dict, prefix="") -> dict:
    out = {}
    for k, v in d.items():
        if k.startswith("_"):
            continue
        if isinstance(v, dict):
            out.update(_flat(v, prefix + k + "."))
        else:
            out[prefix + k] = float(v)
    return out


def dem_wall(r: dict) -> dict:
    """dem_wall_one on the fitted pattern and on every bootstrap replicate: values and bootstrap errors (flat
    keys 'law.total' etc.), the misfit share against the corrected wall's mode."""
    th = r["theory"].get("corrected", {})
    sol = th.get("sol") if th.get("ok") else None
    from theory.couette_problem import Kinetics

    kin = _kin(sol) if sol is not None else Kinetics(r["e"])
    psi = float(r["scene"]["psi"])
    P = th.get("P") if sol is not None else None
    v = dem_wall_one(r["A_full"], r["qref"], r["edges"], kin, r["e"], psi, P)
    bs = [_flat(dem_wall_one(b, r["qref"], r["edges"], kin, r["e"], psi)) for b in r["boot_A"]]
    flat = _flat(v)
    err = {k: float(np.nanstd([b[k] for b in bs], ddof=1)) for k in flat}
    delta = r["scene"].get("geometry", {}).get("pocket_depth_centre")
    if delta:  # the first slice's centres per accessible volume (centres below y = 1/2 only in the wall's hollows)
        ns_, w_ = r["ns"], float(r["edges"][1] - r["edges"][0])
        nq = np.asarray(r["qref"]["nu"], float)
        flat["nu1_acc"], err["nu1_acc"] = 0.5 * (nq[0] + nq[ns_ - 1]) * w_ / float(delta), 0.0
        flat["delta"], err["delta"] = float(delta), 0.0
    ns = r["ns"]
    if P is not None:
        var = r["var"]
        share, null, over = misfit_share(v["_R"], var, ns)
        shares = []
        for b in r["boot_A"]:
            A = b[:3 * ns]
            shares.append(misfit_share(A - P * float(A @ P) / float(P @ P), var, ns)[0])
        flat["misfit_wall"], err["misfit_wall"] = share, float(np.nanstd(shares, ddof=1))
        flat["misfit_null"], err["misfit_null"] = null, 0.0
        flat["misfit_over_noise"], err["misfit_over_noise"] = over, 0.0
    return {"v": flat, "err": err}


# ----------------------------------------------------------------------------------------------------------------
def analyse(paths, a) -> list[dict]:
    cache, rows = {}, []
    for p in paths:
        r = analyse_run(p, a, cache)
        r["wall"] = dem_wall(r)
        psi = float(r["scene"]["psi"])
        r["th_wall"] = {w: theory_wall(r["theory"][w], r["edges"], r["e"], psi)
                        for w in WALLS if r["theory"][w].get("ok")}
        rows.append(r)
    return rows


def _tw(r, key, sub=None):
    out = []
    for w in WALLS:
        t = r["th_wall"].get(w)
        out.append(math.nan if t is None else (t[key][sub] if sub else t[key]))
    return "/".join(f"{x:.2f}" for x in out)


def print_theory(rows):
    print("\n## Theory's mode at the wall (per unit dX; corrected / Richman). Nodal values; 'slice': read the DEM way "
          "(first slice [0, 0.5] d). check slip: (1) on the nodal values / the eigenvector's du(0)/u_w - 1; check sigma: "
          "spread of (2) across the nodes / its value at H/2")
    print(f"{'e':>4s} {'wall':9s} {'nu(0)':>6s} {'nu_1':>6s} {'T0/Tc':>6s} {'u_w':>6s} {'l_nu':>5s} {'l_T':>5s} "
          f"{'lam0':>5s} | {'dln nu0':>7s} {'dln nu1':>7s} {'dnu0':>7s} {'dnu1':>7s} {'wall m':>6s} | {'dslip0':>6s} "
          f"{'dslip1':>6s} {'dlnuw0':>6s} {'law0':>6s} {'check':>8s} {'lawsl':>6s} {'dlnuw1':>6s} | "
          f"{'dln s':>6s} {'chi dnu':>7s} {'dT/T':>6s} {'check':>8s}")
    seen = set()
    for r in rows:
        for w in WALLS:
            t = r["th_wall"].get(w)
            if t is None or (r["e"], w) in seen:
                continue
            seen.add((r["e"], w))
            print(f"{r['e']:4.2f} {w:9s} {t['nu0']:6.3f} {t['nu1']:6.3f} {t['T1_over_Tc']:6.2f} {t['u_w']:6.3f} "
                  f"{t['l_nu']:5.2f} {t['l_T']:5.2f} {t['lam0']:5.3f} | {t['dlnnu0']:7.2f} {t['dlnnu1']:7.2f} "
                  f"{t['dnu0']:7.3f} {t['dnu1']:7.3f} {t['wall_mass_share']:6.2f} | {t['dslip_node']:6.2f} "
                  f"{t['dslip_slice']:6.2f} {t['dlnuw_node']:6.2f} {t['law_node']['total']:6.2f} {t['check_slip']:8.1e} "
                  f"{t['law_slice']['total']:6.2f} {t['dlnuw_slice']:6.2f} | {t['dlnsigma']:6.2f} "
                  f"{t['eos_core']['nu']:7.2f} {t['eos_core']['T']:6.2f} {t['check_sigma']:8.1e}")


def print_runs(rows):
    print("\n## Per run, DEM (+- bootstrap) beside the theory (corrected/Richman; slice = read the DEM way). Steady: "
          "first-slice centre nu over [0, 0.5] d, T_1/T_centre, slip, lambda_1; along the mode per unit dX; wall slices' "
          "share of the outer-quarter mass change ('wall m'); nu_2: second slice [0.5, 1.5] d; L: the first layer, both "
          "slices, [0, 1.5] d")
    print(f"{'run':18s} {'e':>4s} {'res':>3s} | {'nu_1':>6s} {'th nu_1 c/r':>11s} {'th nu(0)':>9s} {'T1/Tc':>5s} "
          f"{'th':>9s} {'slip':>5s} {'th u_w':>11s} {'lam1':>5s} | {'dln nu_1':>11s} {'th sl':>11s} {'dnu_1':>11s} "
          f"{'th sl':>11s} {'wall m':>10s} {'th':>9s} | {'dln T_1':>11s} {'th sl':>11s} | {'nu_2':>5s} {'nu_L':>5s} "
          f"{'th nu_L':>9s} {'dln nu_L':>11s} {'th':>11s}")
    for r in rows:
        v, s = r["wall"]["v"], r["wall"]["err"]
        pm = lambda k, f="{:.2f}": _pm(v[k], s[k], f)  # noqa: E731
        print(f"{r['name'][:18]:18s} {r['e']:4.2f} {'y' if r['resolved'] else 'n':>3s} | {v['nu1']:6.3f} "
              f"{_tw(r, 'nu1'):>11s} {_tw(r, 'nu0'):>9s} {v['T1_over_Tc']:5.2f} {_tw(r, 'T1_over_Tc'):>9s} "
              f"{v['slip']:5.3f} {_tw(r, 'u_w'):>11s} {v['lam1']:5.3f} | {pm('dlnnu1'):>11s} {_tw(r, 'dlnnu1'):>11s} "
              f"{pm('dnu1', '{:.3f}'):>11s} {_tw(r, 'dnu1'):>11s} {pm('wall_mass_share'):>10s} "
              f"{_tw(r, 'wall_mass_share'):>9s} | {pm('dlnT1'):>11s} {_tw(r, 'dlnT1'):>11s} | {v['nu2']:5.3f} "
              f"{v['nu_layer']:5.3f} {_tw(r, 'nu_layer'):>9s} {pm('dlnnu_layer'):>11s} {_tw(r, 'dlnnu_layer'):>11s}")
    print("\n## Per run: the slip along the mode and the slip law (1) fed with the DEM's own first-slice nu, T and its "
          "wall shear stress (terms: nu, -T/2, tau; law(1b): with the measured sigma_w instead of f1(nu_1) T_1); the "
          "wall normal stress against (2) on the DEM's pattern (core: central half, mass weighted; wall: first slice); "
          "misfit wall: share of |A - P|^2 (P: least-squares multiple of the corrected mode) in the 6 wall-slice "
          "entries, null: the noise's share there, R2/N: |A - P|^2 over the noise's sum var (1: misfit = noise)")
    print(f"{'run':18s} {'e':>4s} | {'dslip':>11s} {'th sl c/r':>9s} {'ratio':>5s} {'d ln u_w':>11s} "
          f"{'law (1)':>11s} {'law nu':>11s} {'law -T/2':>11s} {'law tau':>11s} {'th sl':>11s} {'law(1b)':>11s} | {'dln sig_w':>11s} "
          f"{'EOS core':>11s} {'chi dnu':>11s} {'dT/T':>11s} {'EOS wall':>11s} {'th':>11s} | {'misfit wall':>11s} "
          f"{'null':>4s} {'R2/N':>5s}")
    for r in rows:
        v, s = r["wall"]["v"], r["wall"]["err"]
        pm = lambda k: _pm(v[k], s[k])  # noqa: E731
        thc = r["th_wall"].get("corrected", {})
        ratio = v["dslip"] / thc["dslip_slice"] if thc else math.nan
        print(f"{r['name'][:18]:18s} {r['e']:4.2f} | {pm('dslip'):>11s} {_tw(r, 'dslip_slice'):>9s} {ratio:5.2f} "
              f"{pm('dlnuw'):>11s} {pm('law.total'):>11s} {pm('law.nu'):>11s} {pm('law.T'):>11s} {pm('law.tau'):>11s} "
              f"{_tw(r, 'dlnuw_slice'):>11s} {pm('law_s.total'):>11s} | {pm('dlnsigma'):>11s} {pm('eos_core.total'):>11s} "
              f"{pm('eos_core.nu'):>11s} {pm('eos_core.T'):>11s} {pm('eos_wall.total'):>11s} {_tw(r, 'dlnsigma'):>11s} | "
              f"{pm('misfit_wall') if 'misfit_wall' in v else '-':>11s} {v.get('misfit_null', math.nan):4.2f} "
              f"{v.get('misfit_over_noise', math.nan):5.1f}")


SUMMARY_KEYS = ("nu1", "lam1", "nu1_acc", "nu2", "nu_layer", "dlnnu_layer", "dlnnu1", "dnu1", "wall_mass_share", "dlnT1",
                "dslip", "dslip_L", "dlnuw", "law.total", "law.nu", "law.T", "law.tau", "law_s.total", "law_L.total",
                "dlnsigma", "eos_core.total", "eos_core.nu", "eos_core.T", "eos_wall.total", "eos_core_dem.total",
                "chi_core_th", "k_dem", "k_inner_dem", "dlnnu_core", "delta", "eos_inner_dem.total", "misfit_wall",
                "misfit_over_noise", "sig_minus_eos", "uw_minus_law")


def summary(rows) -> list[dict]:
    out = []
    for e in sorted({r["e"] for r in rows}):
        rs = [r for r in rows if r["e"] == e and r["resolved"]]
        if not rs:
            out.append({"e": e, "n": 0})
            continue
        g = {k: _seed_mean([(r["wall"]["v"][k], r["wall"]["err"][k]) for r in rs if k in r["wall"]["v"]])
             for k in SUMMARY_KEYS}
        out.append({"e": e, "n": len(rs), "g": g, "th": rs[0]["th_wall"],
                    "k_err": "/".join(f"{r['wall']['v']['k_dem_err']:.2f}" for r in rs),
                    "null": float(np.mean([r["wall"]["v"].get("misfit_null", math.nan) for r in rs]))})
    return out


def print_summary(summ):
    print("\n## Summary per e (resolved runs; mean over seeds, err = max(bootstrap, half the seed spread)); theory "
          "corrected/Richman. Along the mode: per unit dX (mass into the core)")
    for s in summ:
        if not s["n"]:
            print(f"e = {s['e']:.2f}: no run resolves a decaying pattern")
            continue
        g, th = s["g"], s["th"]
        t = lambda key, sub=None: "/".join(  # noqa: E731
            f"{(th[w][key][sub] if sub else th[w][key]):.2f}" if w in th else "-" for w in WALLS)
        pm = lambda k, f="{:.2f}": _pm(*g[k], f)  # noqa: E731
        thc = th.get("corrected", {})
        rat = lambda k, tk: g[k][0] / thc.get(tk, math.nan)  # noqa: E731
        print(f"e = {s['e']:.2f} ({s['n']} runs):")
        print(f"  (a) wall layer, steady: first slice (centres in [0, 0.5] d: the wall's hollows) nu_1 "
              f"{pm('nu1', '{:.3f}')} against the theory's slice mean {t('nu1')} (wall value nu(0) {t('nu0')}): "
              f"{g['nu1'][0] - thc.get('nu1', math.nan):+.3f}; per accessible centre volume (delta = "
              f"{g['delta'][0]:.3f} d) {pm('nu1_acc', '{:.3f}')}; second slice "
              f"{pm('nu2', '{:.3f}')}; first layer [0, 1.5] d {pm('nu_layer', '{:.3f}')} (theory {t('nu_layer')}: "
              f"{g['nu_layer'][0] - thc.get('nu_layer', math.nan):+.3f}); Knudsen number at the wall lambda/(T/|T'|): "
              f"theory {t('Kn_T')} (lambda(nu(0)) {t('lam0')} d, T/|T'| {t('l_T')} d), with the DEM's first-slice lambda "
              f"{g['lam1'][0]:.2f} d: {g['lam1'][0] / thc.get('l_T', math.nan):.2f}")
        print(f"      along the mode: d ln nu_1/dX {pm('dlnnu1')} (theory slice {t('dlnnu1')}, node {t('dlnnu0')}; "
              f"DEM/theory {rat('dlnnu1', 'dlnnu1'):.2f}); first layer d ln nu_L/dX {pm('dlnnu_layer')} (theory "
              f"{t('dlnnu_layer')}; {rat('dlnnu_layer', 'dlnnu_layer'):.2f}); the first-slice excess changes by "
              f"{g['dnu1'][0] - thc.get('dnu1', math.nan):+.3f} per unit dX (dnu_1/dX {pm('dnu1', '{:.3f}')}, theory "
              f"{t('dnu1')}); first slices' share of the outer-quarter mass change {pm('wall_mass_share')} (theory "
              f"{t('wall_mass_share')}); d ln T_1/dX {pm('dlnT1')} (theory {t('dlnT1')})")
        print(f"  (a) slip: dslip/dX (first slice) {pm('dslip')} (theory slice {t('dslip_slice')}, node "
              f"{t('dslip_node')}; DEM/theory {rat('dslip', 'dslip_slice'):.2f}); first layer's mass-weighted slip "
              f"{pm('dslip_L')} (theory {t('dslip_L')}; {rat('dslip_L', 'dslip_L'):.2f}); d ln u_w/dX {pm('dlnuw')} "
              f"(theory slice {t('dlnuw_slice')}, node {t('dlnuw_node')})")
        print(f"      slip law (1) fed with the DEM's wall layer: first-slice nu, T, measured tau_w {pm('law.total')} "
              f"(= nu {pm('law.nu')} + T {pm('law.T')} + tau {pm('law.tau')}); with the measured sigma_w "
              f"{pm('law_s.total')}; with the first layer's nu_L {pm('law_L.total')}; the theory's own law read the "
              f"DEM way {t('law_slice', 'total')} (its nodal du(0)/u_w {t('dlnuw_node')}); measured minus law (1), first slice: "
              f"{pm('uw_minus_law')}")
        print(f"  (a) pressure: d ln sigma_w/dX {pm('dlnsigma')} (theory {t('dlnsigma')}); (2) with the theory's f1 on "
              f"the DEM's core {pm('eos_core.total')} (= chi dnu/nu {pm('eos_core.nu')} + dT/T {pm('eos_core.T')}; "
              f"theory {t('eos_core', 'nu')} + {t('eos_core', 'T')}), on its first slice {pm('eos_wall.total')}")
        print(f"      the core's EOS: chi of the theory's f1 at the DEM's core nu {pm('chi_core_th')}; the DEM's own "
              f"stiffness k = chi_DEM/chi (steady profile: slope of ln T on ln f1(nu), central half) {pm('k_dem')} "
              f"(fit errors {s['k_err']}; slices 3-17: {pm('k_inner_dem')}; the theory's own profile gives "
              f"{t('k_profile')}); (2) with chi_DEM = k chi on its core {pm('eos_core_dem.total')} (slices 3-17's k: "
              f"{pm('eos_inner_dem.total')}); measured minus that (central-half k) {pm('sig_minus_eos')}; core mean "
              f"d ln nu/dX {pm('dlnnu_core')} (theory {t('dlnnu_core')})")
        print(f"  (a) misfit (DEM pattern minus the corrected mode): wall-slice entries {pm('misfit_wall')} of |R|^2 "
              f"(6 of 57 entries; the noise's share there {s['null']:.2f}); |R|^2/noise "
              f"{g['misfit_over_noise'][0]:.1f}")


def plot(rows, summ, path: Path):
    """Per e (resolved, seed means): the slip's, the slip law's, the wall normal stress's and the wall layer's
    density change per unit dX, DEM (filled) against the theory (open: corrected squares, Richman triangles)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks._figures import save_figure

    es = [s for s in summ if s["n"]]
    x = np.array([s["e"] for s in es])
    fig, axs = plt.subplots(2, 2, figsize=(10, 7.5))
    panels = (
        (axs[0, 0], "dslip/dX", (("dslip", "DEM first slice", "o"), ("dslip_L", "DEM first layer", "s")),
         (("dslip_slice", "first slice"), ("dslip_L", "first layer"))),
        (axs[0, 1], "d ln u_w/dX", (("dlnuw", "DEM measured", "o"), ("law.total", "law (1), DEM nu_1", "v"),
                                    ("law_L.total", "law (1), DEM nu_L", "^"), ("law_s.total", "law (1b), DEM sigma_w", "D")),
         (("dlnuw_slice", "first slice"),)),
        (axs[1, 0], "d ln sigma_w/dX", (("dlnsigma", "DEM measured", "o"), ("eos_core.total", "(2) f1 on DEM core", "v"),
                                        ("eos_core_dem.total", "(2) k f1 on DEM core", "D")),
         (("dlnsigma", ""),)),
        (axs[1, 1], "d ln nu/dX", (("dlnnu1", "DEM first slice", "o"), ("dlnnu_layer", "DEM first layer", "s")),
         (("dlnnu1", "first slice"), ("dlnnu_layer", "first layer"))),
    )
    for a_, lab, dem, thk in panels:
        for j_, (k, name, mk) in enumerate(dem):
            y_ = np.array([s["g"][k] for s in es])
            a_.errorbar(x + 0.006 * (j_ - 1), y_[:, 0], yerr=y_[:, 1], fmt=mk, color=f"C{j_}", label=name)
        for w, mk in zip(WALLS, ("s", "^")):
            for j_, (k, name) in enumerate(thk):
                a_.plot(x + 0.012, [s["th"][w][k] if w in s["th"] else np.nan for s in es], mk, mfc="none",
                        color=f"C{j_}" if len(thk) > 1 else "k", ms=8, label=f"theory {w} {name}".strip())
        a_.axhline(0, color="0.7", lw=0.5)
        a_.set_xlabel("e")
        a_.set_ylabel(lab)
        a_.legend(fontsize=6)
    fig.suptitle("slow symmetric mode at the wall, pi/5 (per unit dX, mass into the core)")
    save_figure(fig, path)


def main(argv=None):
    a = fit_arguments(__doc__, argv)
    c0 = time.process_time()
    print_fit_settings("slow_mode_wall.py", a)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = analyse(a.runs, a)
    print_theory(rows)
    print_runs(rows)
    summ = summary(rows)
    print_summary(summ)
    if a.plot:
        plot(rows, summ, a.plot)
    print(f"# CPU {time.process_time() - c0:.0f} s (analysis + theory)")


if __name__ == "__main__":
    main()
