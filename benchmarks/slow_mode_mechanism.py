r"""Issue 14, question 4: why the theory's (and the DEM's) slow symmetric mode is 5-25x slower than heat conduction.

    ./run python benchmarks/slow_mode_mechanism.py [--walls corrected richman] [--n 201]

Cases: the slow-mode sweep's (benchmarks/slow_mode_sweep.py, slow_mode_sweep.txt): H = 18, psi = pi/5 at e = 0.7,
0.8, 0.9, 0.92, 0.98 and psi = pi/3 at e = 0.7, 0.8, 0.92, 0.98, each at the nu_bar that script used (the DEM's
[0, H] mean), corrected and Richman walls.

The mode and the candidate mechanisms (theory/isobaric.py for the derivations):

1. Plain conduction: t_D = H^2/(pi^2 D_T), D_T = f4 T^(1/2)/(3/2 nu), at the core (y = H/2) and with the gap mean
   of D_T (the issue's 100-500 d/V estimate).
2. Isobaric conduction (the temperature alone, the concentration slaved to uniform sigma, the x-momentum
   quasi-static): heat capacity c_p = 3/2 nu + f1^2/(nu f1,nu) instead of c_v = 3/2 nu (c_p/c_v = 1.7-3 here),
   Dirichlet walls ("iso c_p"); then every ingredient -- conduction along the isobar (the f5 term), advection,
   the local source dS/dT, the wall-velocity constraint, the model's wall conditions ("iso all").  With all of them
   this is the full linear problem without the x-momentum inertia; it checks the code (= the full operator with
   that inertia and the v u' advection switched off, column "no x-inertia").
3. Shear redistribution (the mode found): the full operator's capacity shares (left-right eigenvector weights of
   the nu, u, T rows of B; d ln lambda/d ln B_rows = -share) and its response to switching single terms off
   (capacity 3/2 nu -> 0; x-inertia x2; the stress's dependence on nu, T in the x-momentum balance off; the v u'
   advection off).  The reduced model: the uniform isobaric two-field (shear rate, temperature) mode at k = 2 pi/H
   (theory.isobaric.two_field, exact for a uniform state between neutral walls), evaluated with the steady state's
   core values (y = H/2) and with gap means of nu, T, u':

       lambda (nu g - u' P T) = -k^2 (eta g + tau_T T),     lambda c_p T = (a - k^2 kappa) T + S_g g,

   eta = f2 T^(1/2), tau_T = (d tau/dT)_(sigma, u') < 0, S_g = d(tau u' - Gamma)/du' > 0, a = (dS/dT)_(sigma, u'),
   kappa = T^(1/2)(f4 - f5 f1/f1,nu), P = dnu/dT along the isobar.  With the temperature quasi-static and without
   the advection term, lambda = -k^2 eta_k/nu, eta_k = eta + tau_T S_g/(k^2 kappa - a): the plain viscous time
   nu/(k^2 eta) times eta/eta_k.  The wall slip lowers the mode's wavenumber below 2 pi/H: k_eff of the full
   eigenvector (diagnostic) and k_vs, the wavenumber of plain momentum diffusion nu lambda du = (eta du')' with the
   slip law as the Robin condition du_w = (u_w/tau) dtau (predictive: the two-field mode at k_vs uses nothing of the
   full mode).
4. Composition of the full eigenvector: shares of |dnu/nu|, |du|, |dT/T| (as benchmarks/slow_mode.py), the share
   of int (dT/T)^2 in the central half, the height of the first node of dT, du at the wall over max |du|.
"""
from __future__ import annotations

import argparse
import math
import os
import time
import warnings

import numpy as np

from theory import couette
from theory.couette_problem import Kinetics
from theory.isobaric import (LEVELS, heat_capacities, slowest_symmetric, switched_slowest_symmetric, two_field,
                             viscous_slip_wavenumber)

H = 18.0
#: (psi label, psi, e, nu_bar) of benchmarks/results/slow_mode_sweep.txt (the DEM's [0, H] mean nu_bar, seed 1)
CASES = [("pi/5", math.pi / 5, 0.7, 0.4552), ("pi/5", math.pi / 5, 0.8, 0.4551), ("pi/5", math.pi / 5, 0.9, 0.4473),
         ("pi/5", math.pi / 5, 0.92, 0.4545), ("pi/5", math.pi / 5, 0.98, 0.4540),
         ("pi/3", math.pi / 3, 0.7, 0.4199), ("pi/3", math.pi / 3, 0.8, 0.4166), ("pi/3", math.pi / 3, 0.92, 0.4148),
         ("pi/3", math.pi / 3, 0.98, 0.4280)]


def tau_of(lam) -> float:
    """-1/Re(lambda) (d/V); negative: a growing mode."""
    return -1.0 / complex(lam).real


def composition(vec, y, sol):
    """Shares of |dnu/nu|, |du|, |dT/T|; share of int (dT/T)^2 in [H/4, 3H/4]; first zero of dT/T from the
    bottom wall; |du(0)|/max|du|."""
    n = y.size
    f = sol.sample(y)
    dnu, du, dT = vec[:n], vec[n:2 * n], vec[2 * n:3 * n]
    rel = [np.linalg.norm(dnu / f["nu"]), np.linalg.norm(du), np.linalg.norm(dT / f["T"])]
    tot = sum(rel)
    w = np.gradient(y)
    core = (y >= H / 4) & (y <= 3 * H / 4)
    r2 = (dT / f["T"]) ** 2 * w
    tz = dT / f["T"]
    sgn = np.sign(tz[0])
    cross = np.nonzero(np.sign(tz) != sgn)[0]
    y0 = float(y[cross[0]]) if cross.size else math.nan
    return [r / tot for r in rel], float(r2[core].sum() / r2.sum()), y0, float(abs(du[0]) / np.abs(du).max())


def gap_mean(a, y):
    return float(np.trapezoid(a, y) / (y[-1] - y[0]))


def case_rows(lab, psi, e, nub, wall, n):
    c0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = couette.solve(e, psi, nub, H, wall)
    if not s.converged:
        return None, f"{lab} {e} {wall}: not converged ({s.message[:60]})"
    kin = Kinetics(e, nu_s=s.parameters["nu_s"], nu_m=s.parameters["nu_m"], g0=s.parameters["g0"])
    yy = np.linspace(0.0, H, 721)
    f = s.sample(yy)
    k = kin(f["nu"])
    DT = k["f4"] * np.sqrt(f["T"]) / (1.5 * f["nu"])
    c = yy.size // 2
    full = switched_slowest_symmetric(s, 2)
    r = {"lab": lab, "e": e, "nub": nub, "wall": wall, "u_w": s.u_w, "nu_c": f["nu"][c], "T_c": f["T"][c],
         "full": tau_of(full["lam"]), "shares": full["shares"],
         "tD_core": H * H / (math.pi ** 2 * DT[c]), "tD_mean": H * H / (math.pi ** 2 * gap_mean(DT, yy)),
         "cpcv_core": float(heat_capacities(f["nu"][c], e)["ratio"]),
         "cpcv_mean": gap_mean(heat_capacities(f["nu"], e)["ratio"], yy)}
    r["iso_cp"] = tau_of(slowest_symmetric(s, n, **LEVELS["isobaric c_p"])[0])
    r["iso_all"] = tau_of(slowest_symmetric(s, n, **LEVELS["+ wall conditions"])[0])
    r["noX"] = tau_of(switched_slowest_symmetric(s, 2, inertia_u=1e-9, advect_u=0.0)["lam"])
    r["noCT"] = tau_of(switched_slowest_symmetric(s, 2, capacity_T=1e-9)["lam"])
    r["X2"] = tau_of(switched_slowest_symmetric(s, 2, inertia_u=2.0)["lam"])
    r["nofb"] = tau_of(switched_slowest_symmetric(s, 2, stress_feedback=False)["lam"])
    r["noadv"] = tau_of(switched_slowest_symmetric(s, 2, advect_u=0.0)["lam"])
    kk = 2 * math.pi / H
    g = s.tau / (k["f2"] * np.sqrt(f["T"]))  # the quasi-static shear rate (tau uniform)
    for tag, (nu_, T_, g_) in (("c", (f["nu"][c], f["T"][c], g[c])),
                               ("m", (gap_mean(f["nu"], yy), gap_mean(f["T"], yy), gap_mean(g, yy)))):
        tf = two_field(kin, nu_, T_, g_, kk)
        r[f"visc_{tag}"] = tau_of(tf["lam_viscous"])
        r[f"qs_{tag}"] = tau_of(tf["lam_quasistatic"])
        r[f"tf_{tag}"] = tau_of(tf["lam"])
        r[f"etak_{tag}"] = tf["eta_k"] / tf["eta"]
        r[f"cond2_{tag}"] = tau_of(tf["lam_conduction"])
        r[f"Hb_{tag}"] = tf["H_band"]
    r["comp"] = composition(full["vec"], full["y"], s)
    # the mode's own wavenumber: k_eff^2 = int du'^2 / int du^2 of the full eigenvector (2 pi/H for sin(2 pi y/H),
    # no slip; pi/H for cos(pi y/H), free slip), and the two-field mode at it (core values)
    yv, n_ = full["y"], full["y"].size
    du = full["vec"][n_:2 * n_]
    dup = np.gradient(du, yv)
    r["keff"] = math.sqrt(np.trapezoid(dup ** 2, yv) / np.trapezoid(du ** 2, yv))
    r["tf_keff"] = tau_of(two_field(kin, f["nu"][c], f["T"][c], g[c], r["keff"])["lam"])
    # predictive: the wavenumber of plain momentum diffusion with the slip law (theory.isobaric.viscous_slip_wavenumber)
    r["kvs"] = viscous_slip_wavenumber(s, 401)["k_eff"]
    r["tf_kvs"] = tau_of(two_field(kin, f["nu"][c], f["T"][c], g[c], r["kvs"])["lam"])
    r["cpu"] = time.process_time() - c0
    return r, ""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--walls", nargs="+", default=["corrected", "richman"])
    ap.add_argument("--n", type=int, default=201, help="nodes of the isobaric-conduction models' uniform grid")
    a = ap.parse_args(argv)
    c0 = time.process_time()
    print(f"# benchmarks/slow_mode_mechanism.py: H = {H}, isobaric models on {a.n} uniform nodes, full operator on the "
          f"twice-refined collocation mesh; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    rows, notes = [], []
    for wall in a.walls:
        for lab, psi, e, nub in CASES:
            r, note = case_rows(lab, psi, e, nub, wall, a.n)
            if r is None:
                notes.append(note)
            else:
                rows.append(r)
    print("\n## Table 1: time scales (d/V) of the slowest symmetric mode and its candidate mechanisms")
    print("# full: the theory's slowest symmetric mode (= tau_s of slow_mode_sweep.txt); t_D core / mean: "
          "H^2/(pi^2 D_T) "
          "with D_T at y = H/2 / the gap mean of D_T; c_p/c_v core / gap mean; iso c_p: isobaric conduction, Dirichlet "
          "walls; iso all: isobaric T model with every ingredient (x-momentum quasi-static); no x-inertia: the full "
          "operator without nu Du/Dt (must equal iso all); visc: nu/(k^2 eta) at k = 2 pi/H; qs: nu/(k^2 eta_k) "
          "(temperature quasi-static); 2f: the two-field mode; _c core values, _m gap means; ratios full/x; "
          "H_band: the gap "
          "above which the uniform core state would band (eta_k = 0); k_eff: the full eigenvector's own wavenumber "
          "(int du'^2/int du^2)^(1/2), and the two-field mode (core values) at it; k_vs: the same wavenumber of plain "
          "momentum diffusion eta = f2 T^(1/2) with the slip law as a Robin condition (predictive), and the two-field "
          "mode at it")
    hdr = (f"{'psi':4s} {'e':>4s} {'nu_bar':>6s} {'wall':9s} {'u_w':>6s} {'nu_c':>5s} {'T_c':>8s} | {'full':>6s} | "
           f"{'t_D core':>8s} {'t_D mean':>8s} {'full/tD':>7s} | {'cp/cv c':>7s} {'cp/cv m':>7s} {'iso c_p':>7s} "
           f"{'iso all':>7s} {'no x-in':>7s} | {'visc_c':>6s} {'eta_k/eta c':>11s} {'qs_c':>6s} {'2f_c':>6s} "
           f"{'full/2f_c':>9s} {'H_band c':>8s} | {'visc_m':>6s} {'eta_k/eta m':>11s} {'2f_m':>6s} {'full/2f_m':>9s} | "
           f"{'k_eff H/2pi':>11s} {'2f_c(k_eff)':>11s} {'full/2f':>7s} | {'k_vs H/2pi':>10s} {'2f_c(k_vs)':>10s} "
           f"{'full/2f':>7s}")
    print(hdr)
    for r in rows:
        print(f"{r['lab']:4s} {r['e']:4.2f} {r['nub']:6.4f} {r['wall']:9s} {r['u_w']:6.4f} {r['nu_c']:5.3f} "
              f"{r['T_c']:8.2e} | {r['full']:6.0f} | {r['tD_core']:8.0f} {r['tD_mean']:8.0f} "
              f"{r['full'] / r['tD_core']:7.1f} | {r['cpcv_core']:7.2f} {r['cpcv_mean']:7.2f} {r['iso_cp']:7.0f} "
              f"{r['iso_all']:7.0f} {r['noX']:7.0f} | {r['visc_c']:6.0f} {r['etak_c']:11.3f} {r['qs_c']:6.0f} "
              f"{r['tf_c']:6.0f} {r['full'] / r['tf_c']:9.2f} {r['Hb_c']:8.1f} | {r['visc_m']:6.0f} "
              f"{r['etak_m']:11.3f} "
              f"{r['tf_m']:6.0f} {r['full'] / r['tf_m']:9.2f} | {r['keff'] * H / (2 * math.pi):11.2f} "
              f"{r['tf_keff']:11.0f} {r['full'] / r['tf_keff']:7.2f} | {r['kvs'] * H / (2 * math.pi):10.2f} "
              f"{r['tf_kvs']:10.0f} {r['full'] / r['tf_kvs']:7.2f}")
    print("\n## Table 2: the full operator's slowest symmetric mode with single terms changed (tau in d/V), its "
          "capacity shares and its eigenvector")
    print("# c_T -> 0: heat capacity 3/2 nu -> 0; x-inertia x2; no stress fb: tau = f2(nu0) T0^(1/2) u' in the "
          "x-momentum balance; no v u': the advection of the steady shear off; shares: -d ln lambda/d ln B of the nu, "
          "u, T rows; eigenvector: shares of |dnu/nu|, |du|, |dT/T|, share of int (dT/T)^2 in [H/4, 3H/4], first zero "
          "of dT/T (y/H), |du(0)|/max|du|")
    print(f"{'psi':4s} {'e':>4s} {'wall':9s} {'full':>6s} {'c_T->0':>6s} {'x-in x2':>7s} {'no fb':>6s} "
          f"{'no vu':>6s} | {'B nu':>5s} {'B u':>5s} {'B T':>5s} | {'|dnu|':>5s} {'|du|':>5s} {'|dT|':>5s} "
          f"{'core':>5s} {'node':>5s} {'du_w':>5s} | {'CPU s':>5s}")
    for r in rows:
        sh, (rel, core, y0, duw) = r["shares"], r["comp"]
        print(f"{r['lab']:4s} {r['e']:4.2f} {r['wall']:9s} {r['full']:6.0f} {r['noCT']:6.0f} {r['X2']:7.0f} "
              f"{r['nofb']:6.0f} {r['noadv']:6.0f} | {sh['nu']:5.2f} {sh['u']:5.2f} {sh['T']:5.2f} | "
              f"{rel[0]:5.2f} {rel[1]:5.2f} {rel[2]:5.2f} {core:5.2f} {y0 / H:5.2f} {duw:5.2f} | {r['cpu']:5.1f}")
    for note in notes:
        print("# " + note)
    # summary of the ratios
    for name, key in (("t_D core", "tD_core"), ("iso all (T alone)", "iso_all"), ("2f core", "tf_c"),
                      ("2f gap mean", "tf_m"), ("2f core at k_eff", "tf_keff"), ("2f core at k_vs", "tf_kvs"),
                      ("visc core", "visc_c")):
        q = np.array([r["full"] / r[key] for r in rows])
        print(f"# full/{name}: median {np.median(q):.2f}, range {q.min():.2f}-{q.max():.2f} over {q.size} cases")
    for name, f in (("full/(c_T -> 0)", lambda r: r["full"] / r["noCT"]),
                    ("(x-inertia x2)/full", lambda r: r["X2"] / r["full"]),
                    ("full/(no stress feedback)", lambda r: r["full"] / r["nofb"]),
                    ("full/(no v u')", lambda r: r["full"] / r["noadv"]),
                    ("eta/eta_k core", lambda r: 1.0 / r["etak_c"]),
                    ("k_eff H/2pi", lambda r: r["keff"] * H / (2 * math.pi)),
                    ("k_vs/k_eff", lambda r: r["kvs"] / r["keff"]),
                    ("capacity share u", lambda r: r["shares"]["u"]),
                    ("capacity share nu", lambda r: r["shares"]["nu"]),
                    ("capacity share T", lambda r: r["shares"]["T"]), ("c_p/c_v core", lambda r: r["cpcv_core"])):
        q = np.array([f(r) for r in rows])
        print(f"# {name}: median {np.median(q):.2f}, range {q.min():.2f}-{q.max():.2f}")
    print(f"# CPU {time.process_time() - c0:.0f} s")


if __name__ == "__main__":
    main()
