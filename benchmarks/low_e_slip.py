"""Low restitution at small bumpiness: the steady Couette solutions near perfect slip and their linear stability.

Cases: e in {0.2, 0.25, 0.3, 0.35, 0.4, 0.45} x wall in {richman, corrected}, psi = pi/5, nu_bar = 0.45, H = 18
(the thesis's DEM at psi = pi/5, e = 0.2 ends in homogeneous cooling, Fig. 6.3a).  For each: whether a steady
solution is returned (no threshold refusal), its slip u_w, bulk shear 1 - 2 u_w and near-perfect-slip flag; the
residuals of its own equations when substituted back (physical_checks: (6.7)-(6.10) printed forms, the six
conditions, mass), and independently here the global energy balance (tau x wall speed = bulk dissipation +
both walls' dissipation); the largest growth rate of the linearized time-dependent equations (theory.stability)
on the collocation nodes and on twice as many, with the steady residual on those grids.

``--dem [ROOT]``: beside the theory (both walls, slip, bulk shear, growth rate) the Chapter 6 sweep's DEM at
e = 0.2, 0.5, 0.6, psi = pi/5 and pi/3 (ROOT/<case>/run/run.json, read only): steady (the runner's steady
criteria met), cooling (not steady and T falling: the runner's Haff analysis finds T decaying) or not steady;
unfinished runs are reported as pending.

Usage: nice -n 10 ./run python benchmarks/low_e_slip.py [--dem /work/sweep/results]
(output: benchmarks/results/low_e_slip.txt)
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from theory import couette, kinetic
from theory.walls import Wall

ES = (0.2, 0.25, 0.3, 0.35, 0.4, 0.45)
WALLS = ("richman", "corrected")
PSI, NU_BAR, H = math.pi / 5, 0.45, 18.0
DEM_E = (0.2, 0.5, 0.6)
DEM_PSI = (("pi5", math.pi / 5), ("pi3", math.pi / 3))
SWEEP_RESULTS = "/work/sweep/results"


def energy_balance_error(s):
    """|int Gamma dy + 2 D_w sigma T_0^(1/2) - tau| / tau on 20001 points (L from kinetic.correlation_length)."""
    e = s.parameters["e"]
    y = np.linspace(0.0, H, 20001)
    f = s.sample(y)
    k = kinetic.functions(f["nu"], e)
    L = kinetic.correlation_length(f["nu"], f["T"], f["du_dy"], e)
    bulk = np.trapezoid(k["f3"] * f["T"] ** 1.5 / L, y)
    w = Wall(s.parameters["wall"], e, PSI)
    walls = w.dissipation_coefficient * s.sigma * (math.sqrt(f["T"][0]) + math.sqrt(f["T"][-1]))
    return abs(bulk + walls - s.tau) / s.tau


def main():
    print(f"Couette at psi = pi/5, nu_bar = {NU_BAR}, H = {H}: low e, both walls; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (shared machine)")
    hdr = (f"{'wall':9s} {'e':>5s} {'status':10s} {'u_w':>8s} {'1-2u_w':>9s} {'flag':>5s} {'ode res':>8s} "
           f"{'bc res':>8s} {'mass':>8s} {'energy':>8s} {'mesh err':>8s} | {'growth':>10s} {'coarse':>10s} "
           f"{'nodes':>5s} {'steady res':>10s} | {'cpu s':>6s}")
    print(hdr)
    print("-" * len(hdr))
    for wall in WALLS:
        for e in ES:
            c0 = time.process_time()
            s = couette.solve(e, PSI, NU_BAR, H, wall, stability=True)
            cpu = time.process_time() - c0
            if not s.converged:
                print(f"{wall:9s} {e:5.2f} {s.failure_kind:10s} {s.message[:150]}")
                continue
            c, st = s.checks, s.stability
            g = st.get("growth_rate", float("nan"))
            print(f"{wall:9s} {e:5.2f} {'converged':10s} {s.u_w:8.5f} {s.bulk_shear:9.2e} "
                  f"{'yes' if s.near_perfect_slip else 'no':>5s} {c['ode_residual']:8.1e} {c['bc_residual']:8.1e} "
                  f"{c['mass_error']:8.1e} {energy_balance_error(s):8.1e} {c['mesh_error']:8.1e} | "
                  f"{g:10.3e} {st.get('growth_rate_coarse', float('nan')):10.3e} {st.get('nodes', 0):5d} "
                  f"{st.get('steady_residual', float('nan')):10.2e} | {cpu:6.2f}")
    print("growth rate in V/d (largest real part of the spectrum; > 0 = linearly unstable); 'coarse' on the")
    print("collocation nodes, 'growth' on twice as many; steady res = max residual of the steady solution in the")
    print("discrete time-dependent equations on the finer grid, relative to the stress and production scales.")


def dem_verdict(run: dict) -> str:
    """steady / cooling (T falling) / not steady, with the runner's own numbers, from a finished run.json."""
    if run.get("status") == "steady":
        return "steady"
    h = run.get("haff") or {}
    if h.get("decaying"):
        return (f"cooling (T falling: T_mean at {h.get('T_over_Tmax', float('nan')):.3g} of its max, log-log slope "
                f"{h.get('slope', float('nan')):.2f} +- {h.get('slope_err', float('nan')):.2f}, {h.get('outcome', '?')})")
    return f"not steady (T not falling; failing: {','.join(k for k, v in run.get('criteria', {}).items() if not v.get('ok'))})"


def _theory_row(e, psi, wall):
    s = couette.solve(e, psi, NU_BAR, H, wall, stability=True)
    if not s.converged:
        return f"{wall}: {s.failure_kind} failure"
    return (f"{wall}: u_w {s.u_w:.4f}, 1-2u_w {s.bulk_shear:.2e}, growth {s.growth_rate:.2e} "
            f"+- {s.stability.get('resolution_change', float('nan')):.1e} V/d")


def dem_table(root):
    """The DEM's outcome at low e beside the theory's slip and growth rate (same e, psi, nu_bar, H)."""
    import warnings

    from theory.walls import SlipFitWarning

    warnings.simplefilter("ignore", SlipFitWarning)  # the corrected wall at pi/3 uses the pi/5 fit: said below
    print(f"DEM (Chapter 6 sweep, {root}) beside the theory, nu_bar = {NU_BAR}, H = {H}; corrected wall at pi/3 "
          "with the thesis's pi/5 slip fit")
    for e in DEM_E:
        for label, psi in DEM_PSI:
            theory = "; ".join(_theory_row(e, psi, w) for w in WALLS)
            print(f"e = {e:.2f}, psi = {label}: theory {theory}")
            for seed in (1, 2):
                case = f"e{e:.3f}_psi{label}_s{seed}"
                rj = Path(root) / case / "run" / "run.json"
                run = json.loads(rj.read_text()) if rj.exists() else {}
                verdict = dem_verdict(run) if run.get("finished") else "pending (not finished)"
                print(f"    DEM {case}: {verdict}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dem", nargs="?", const=SWEEP_RESULTS, default=None, help="DEM sweep results root")
    a = ap.parse_args()
    dem_table(a.dem) if a.dem else main()
