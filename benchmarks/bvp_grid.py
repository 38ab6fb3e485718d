"""Robustness benchmark of theory.couette.solve on a parameter grid, side by side with a plain solve_bvp.

Grid: e in {0.5,0.6,0.7,0.8,0.9,0.95,0.98,0.99} x psi in {pi/6,pi/5,pi/4,pi/3} x nu_bar in
{0.2,0.3,0.45,0.55,0.6} x H in {10,18,40} x wall in {richman, corrected}  (960 cases).

For every case:
* the solver either converges with its own checks passing (ODE and condition residuals <= 1e-6 relative,
  symmetry <= 1e-6, mass <= 1e-8, 0 < nu < nu_s) -- re-verified here from the returned checks and arrays --
  or refuses with a reason;
* the baseline (benchmarks/_baseline.py: physical variables, uniform guess, one solve_bvp call) is run on
  the same case and its solution, if any, is checked with the same physical_checks.
Printed: counts for both, the number of cases the solver refused although the baseline converged (must be 0),
agreement of sigma, tau between the two where both converged, refusal reasons, solver timing.

Usage: ./run python benchmarks/bvp_grid.py [--workers 2] [--quick] [--json out.json]
"""
from __future__ import annotations

import argparse
import collections
import itertools
import json
import multiprocessing as mp
import os
import sys
import time

import numpy as np


E = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99)
PSI = (("pi/6", np.pi / 6), ("pi/5", np.pi / 5), ("pi/4", np.pi / 4), ("pi/3", np.pi / 3))
NU = (0.2, 0.3, 0.45, 0.55, 0.6)
HS = (10.0, 18.0, 40.0)
WALLS = ("richman", "corrected")
LIMITS = {"ode_residual": 1e-6, "bc_residual": 1e-6, "symmetry_error": 1e-6, "mass_error": 1e-8}


def run_case(case):
    from benchmarks._baseline import baseline
    from theory import couette

    e, (pname, psi), nb, H, wall = case
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        s = couette.solve(e, psi, nb, H, wall)
        err = None
    except Exception as exc:  # noqa: BLE001 - an exception is a failure of the solver, record it
        s, err = None, repr(exc)
    t_solver, c_solver = time.perf_counter() - t0, time.process_time() - c0
    rec = {"e": e, "psi": pname, "nu_bar": nb, "H": H, "wall": wall, "t_solver": t_solver, "cpu_solver": c_solver}
    if s is None:
        rec.update(solver="exception", message=err)
    elif s.converged:
        c = s.checks
        ok = all(c[k] <= lim for k, lim in LIMITS.items())
        ok = ok and bool(np.all(s.nu > 0) and np.all(s.nu < 0.636)) and bool(np.all(s.T > 0))
        ok = ok and bool(np.all(np.isfinite(s.u)) and np.isfinite(s.sigma) and s.sigma > 0)
        rec.update(solver="converged" if ok else "garbage", message=s.message, sigma=s.sigma, tau=s.tau,
                   u_w=s.u_w, nu_0=s.nu_0, nu_max=float(np.max(s.nu)), mesh_error=c.get("mesh_error"),
                   ode=c["ode_residual"], bc=c["bc_residual"], mass=c["mass_error"], sym=c["symmetry_error"])
    else:
        rec.update(solver="refused", message=s.message)
    c0 = time.process_time()
    b = baseline(e, psi, nb, H, wall, tol=1e-7)
    rec["cpu_base"] = time.process_time() - c0
    rec.update(base=b["status"], base_passes=b["passes"], base_time=b["time"], base_message=b["message"][:200],
               base_failed_checks=b.get("failed_checks"), base_sigma=b.get("sigma"), base_tau=b.get("tau"))
    return rec


def reason_class(msg):
    for key in ("perfect slip", "dense core", "wall layer empties", "self-checks failed", "no physical cause",
                "elastic"):
        if key in msg:
            return key
    return msg[:60]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="a 1-in-8 subsample of the grid")
    ap.add_argument("--json", default=None, help="write per-case records here")
    a = ap.parse_args(argv)
    workers = max(1, min(2, a.workers))
    cases = list(itertools.product(E, PSI, NU, HS, WALLS))
    if a.quick:
        cases = cases[::7]
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(workers) as pool:
        recs = pool.map(run_case, cases, chunksize=1)
    wall_clock = time.perf_counter() - t0
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(recs, fh, indent=1, default=float)

    print(f"Couette BVP grid: {len(cases)} cases, {workers} workers, {wall_clock:.0f} s wall clock")
    hdr = f"{'wall':10s} {'cases':>5s} | {'solver: conv':>12s} {'refused':>7s} {'garbage':>7s} {'exc':>4s} | " \
          f"{'baseline: conv':>14s} {'passes checks':>13s} {'failed':>6s} | {'refused&base conv':>17s}"
    print(hdr)
    print("-" * len(hdr))
    tot = collections.Counter()
    for wall in WALLS + ("all",):
        rr = [r for r in recs if wall in ("all", r["wall"])]
        c = collections.Counter(r["solver"] for r in rr)
        bc = sum(r["base"] == "converged" for r in rr)
        bp = sum(bool(r["base_passes"]) for r in rr)
        bad = sum(r["solver"] != "converged" and r["base"] == "converged" for r in rr)
        print(f"{wall:10s} {len(rr):5d} | {c['converged']:12d} {c['refused']:7d} {c['garbage']:7d} "
              f"{c['exception']:4d} | {bc:14d} {bp:13d} {len(rr) - bc:6d} | {bad:17d}")
        if wall == "all":
            tot = c
    both = [r for r in recs if r["solver"] == "converged" and r["base"] == "converged"]
    if both:
        ds = max(abs(r["sigma"] / r["base_sigma"] - 1) for r in both)
        dt = max(abs(r["tau"] / r["base_tau"] - 1) for r in both)
        print(f"where both converged ({len(both)} cases): max |sigma/sigma_base - 1| = {ds:.2e}, "
              f"max |tau/tau_base - 1| = {dt:.2e}")
    bad = [r for r in recs if r["solver"] != "converged" and r["base"] == "converged"]
    print(f"cases refused by the solver on which the baseline converged: {len(bad)} (must be 0)")
    for r in bad[:20]:
        print("   ", {k: r[k] for k in ("e", "psi", "nu_bar", "H", "wall")}, r["message"][:150])
    print("baseline failures by cause:")
    bcause = collections.Counter()
    for r in recs:
        if r["base"] != "converged":
            m = r["base_message"]
            bcause["iterate left 0<nu<nu_s (ValueError)" if "outside the allowed range" in m else m[:70]] += 1
        elif not r["base_passes"]:
            bcause["converged but fails checks: " + ",".join(x.split(" ")[0] for x in r["base_failed_checks"])] += 1
    for k, v in bcause.most_common():
        print(f"   {v:5d}  {k}")
    print("solver refusals by reason:")
    for k, v in collections.Counter(reason_class(r["message"]) for r in recs
                                    if r["solver"] != "converged").most_common():
        print(f"   {v:5d}  {k}")
    for key in ("perfect slip", "no physical cause", "dense core", "self-checks failed"):
        ex = [r for r in recs if r["solver"] != "converged" and key in r["message"]]
        if ex:
            r = ex[0]
            print(f"   example ({key}): e={r['e']} psi={r['psi']} nu_bar={r['nu_bar']} H={r['H']} {r['wall']}: "
                  f"{r['message'][:400]}")
    ts = np.array([r["t_solver"] for r in recs])
    tc = np.array([r["t_solver"] for r in recs if r["solver"] == "converged"])
    tb = np.array([r["base_time"] for r in recs])
    print(f"solver time per case: median {np.median(ts) * 1e3:.0f} ms, 90% {np.percentile(ts, 90) * 1e3:.0f} ms, "
          f"max {ts.max():.2f} s (converged only: median {np.median(tc) * 1e3 if tc.size else float('nan'):.0f} ms); "
          f"baseline median {np.median(tb) * 1e3:.0f} ms, max {tb.max():.2f} s")
    cs, cb = np.array([r["cpu_solver"] for r in recs]), np.array([r["cpu_base"] for r in recs])
    print(f"solver CPU time per case: median {np.median(cs) * 1e3:.0f} ms, 90% {np.percentile(cs, 90) * 1e3:.0f} ms, "
          f"max {cs.max():.2f} s; baseline CPU median {np.median(cb) * 1e3:.0f} ms, max {cb.max():.2f} s; "
          f"load average at the end {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("messages:", dict(collections.Counter(r["message"] for r in recs if r["solver"] == "converged")))
    if tc.size:
        me = np.array([r["mesh_error"] for r in recs if r["solver"] == "converged"])
        print(f"mesh-refinement error estimate (converged): median {np.median(me):.1e}, max {me.max():.1e}")
    print(f"by nu_bar (solver converged / baseline converged):")
    for nb in NU:
        rr = [r for r in recs if r["nu_bar"] == nb]
        print(f"   nu_bar={nb}: {sum(r['solver'] == 'converged' for r in rr)}/{len(rr)}   "
              f"{sum(r['base'] == 'converged' for r in rr)}/{len(rr)}")
    return 0 if (tot["garbage"] == 0 and tot["exception"] == 0 and not bad) else 1


if __name__ == "__main__":
    sys.exit(main())
