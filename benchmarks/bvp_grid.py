"""Robustness benchmark of theory.couette.solve on a parameter grid, side by side with a plain solve_bvp.

Grid: g0 in {thesis, carnahan_starling, torquato} x e in {0.5,0.6,0.7,0.8,0.9,0.95,0.98,0.99} x psi in
{pi/6,pi/5,pi/4,pi/3} x nu_bar in {0.2,0.3,0.45,0.55,0.6} x H in {10,18,40} x wall in {richman, corrected}
(3 x 960 cases; ``--g0 thesis`` gives the original 960).

For every case:
* the solver either converges with its own checks passing (ODE and condition residuals <= 1e-6 relative,
  symmetry <= 1e-6, mass <= 1e-8, 0 < nu < nu_s) -- re-verified here from the returned checks and arrays --
  or refuses with a reason;
* the baseline (benchmarks/_baseline.py: physical variables, uniform guess, one solve_bvp call, same g0) is
  run on the same case and its solution, if any, is checked with the same physical_checks.
Printed per g0 and wall: counts for both, the number of cases the solver refused although the baseline
converged / passed its checks (must be 0), agreement of sigma, tau where both converged, refusal reasons,
timing (wall and CPU, solver and baseline, same run, with the load average).
``--compare A.json B.json``: do two runs' outcomes agree case by case (status, message, solves, sigma)?

Usage: ./run python benchmarks/bvp_grid.py [--workers 2] [--g0 thesis] [--quick] [--json out.json]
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
import warnings

import numpy as np

E = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99)
PSI = (("pi/6", np.pi / 6), ("pi/5", np.pi / 5), ("pi/4", np.pi / 4), ("pi/3", np.pi / 3))
NU = (0.2, 0.3, 0.45, 0.55, 0.6)
HS = (10.0, 18.0, 40.0)
WALLS = ("richman", "corrected")
G0S = ("thesis", "carnahan_starling", "torquato")
PROFILE_POINTS = 11  # heights 0, H/10, ..., H where nu and T are recorded per case
LIMITS = {"ode_residual": 1e-6, "bc_residual": 1e-6, "symmetry_error": 1e-6, "mass_error": 1e-8}


def run_case(case):
    from benchmarks._baseline import baseline
    from theory import couette
    from theory.packing import NU_RCP
    from theory.walls import SlipFitWarning

    g0, e, (pname, psi), nb, H, wall = case
    # the grid uses the thesis's pi/5 slip fit of the corrected wall at every psi on purpose (robustness, not
    # physics): its SlipFitWarning is silenced here
    warnings.simplefilter("ignore", SlipFitWarning)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        s = couette.solve(e, psi, nb, H, wall, g0=g0)
        err = None
    except Exception as exc:  # noqa: BLE001 - an exception is a failure of the solver, record it
        s, err = None, repr(exc)
    t_solver, c_solver = time.perf_counter() - t0, time.process_time() - c0
    rec = {"g0": g0, "e": e, "psi": pname, "nu_bar": nb, "H": H, "wall": wall, "t_solver": t_solver,
           "cpu_solver": c_solver}
    if s is None:
        rec.update(solver="exception", message=err)
    elif s.converged:
        c = s.checks
        ok = all(c[k] <= lim for k, lim in LIMITS.items())
        ok = ok and bool(np.all(s.nu > 0) and np.all(s.nu < NU_RCP)) and bool(np.all(s.T > 0))
        ok = ok and bool(np.all(np.isfinite(s.u)) and np.isfinite(s.sigma) and s.sigma > 0)
        rec.update(solver="converged" if ok else "garbage", message=s.message, sigma=s.sigma, tau=s.tau,
                   solves=s.iterations, n_nodes=c.get("n_nodes"), n_pieces=c.get("n_pieces"),
                   u_w=s.u_w, nu_0=s.nu_0, nu_max=float(np.max(s.nu)), mesh_error=c.get("mesh_error"),
                   ode=c["ode_residual"], bc=c["bc_residual"], mass=c["mass_error"], sym=c["symmetry_error"])
        d = s.sample(np.linspace(0.0, H, PROFILE_POINTS))  # for --compare-solutions
        rec.update(prof_nu=d["nu"].tolist(), prof_T=d["T"].tolist())
    else:
        rec.update(solver="refused", message=s.message, solves=s.iterations)
    c0 = time.process_time()
    b = baseline(e, psi, nb, H, wall, tol=1e-7, g0=g0)
    rec["cpu_base"] = time.process_time() - c0
    rec.update(base=b["status"], base_passes=b["passes"], base_time=b["time"], base_message=b["message"][:200],
               base_failed_checks=b.get("failed_checks"), base_sigma=b.get("sigma"), base_tau=b.get("tau"))
    return rec


def reason_class(msg):
    for key in ("physical failure", "numerical failure", "self-checks failed"):
        if key in msg:
            return key + ": " + msg.split(": ", 2)[1][:70]
    return msg[:60]


def outcome(r):
    """What must not depend on the machine's load: status, message, collocation solves, sigma."""
    return (r["solver"], r["message"], r.get("solves"), r.get("sigma"))


def compare_runs(pa, pb):
    with open(pa) as fa, open(pb) as fb:
        A, B = json.load(fa), json.load(fb)
    key = lambda r: (r["g0"], r["e"], r["psi"], r["nu_bar"], r["H"], r["wall"])  # noqa: E731
    A, B = {key(r): r for r in A}, {key(r): r for r in B}
    common = [k for k in B if k in A]
    diff = [k for k in common if outcome(A[k]) != outcome(B[k])]
    print(f"outcomes compared case by case (status, message, collocation solves, sigma bit for bit): {len(common)} "
          f"cases in both runs, {len(diff)} differ")
    for k in diff[:10]:
        print("   ", k, outcome(A[k]), outcome(B[k]))
    return 0 if not diff and common else 1


def _load_records(path):
    """Records of a --json output (a list) or of a JSON-lines file (one record per line)."""
    with open(path) as fh:
        text = fh.read()
    return json.loads(text) if text.lstrip().startswith("[") else [json.loads(x) for x in text.splitlines() if x]


def compare_solutions(pa, pb):
    """Max change of the solutions (u_w; nu, T on PROFILE_POINTS heights, relative) between two runs, per g0."""
    key = lambda r: (r["g0"], r["e"], r["psi"], r["nu_bar"], r["H"], r["wall"])  # noqa: E731
    A = {key(r): r for r in _load_records(pa) if "prof_nu" in r}
    B = {key(r): r for r in _load_records(pb) if "prof_nu" in r}
    print(f"solutions compared: {pa} vs {pb}")
    for g0 in G0S + ("all",):
        ks = [k for k in B if k in A and g0 in ("all", k[0])]
        if not ks:
            continue
        du = max(abs(A[k]["u_w"] - B[k]["u_w"]) for k in ks)
        rel = lambda f: max(float(np.max(np.abs(np.array(A[k][f]) - B[k][f]) / np.max(np.abs(B[k][f]))))  # noqa: E731
                            for k in ks)
        print(f"   g0 = {g0:18s} {len(ks):5d} cases in both: max |u_w change| {du:.1e}, max relative change of nu "
              f"{rel('prof_nu'):.1e}, of T {rel('prof_T'):.1e}")
    return 0


def table(recs):
    hdr = f"{'g0':18s} {'wall':10s} {'cases':>5s} | {'solver: conv':>12s} {'refused':>7s} {'garbage':>7s} {'exc':>4s} | " \
          f"{'baseline: conv':>14s} {'passes':>6s} | {'refused&base conv':>17s} {'refused&base passes':>19s} | " \
          f"{'solver ms wall/cpu':>18s} {'base ms wall/cpu':>16s}"
    print(hdr)
    print("-" * len(hdr))
    groups = [(g, w) for g in G0S for w in WALLS + ("all",)] + [("all", "all")]
    for g0, wall in groups:
        rr = [r for r in recs if g0 in ("all", r["g0"]) and wall in ("all", r["wall"])]
        if not rr:
            continue
        c = collections.Counter(r["solver"] for r in rr)
        bc = sum(r["base"] == "converged" for r in rr)
        bp = sum(bool(r["base_passes"]) for r in rr)
        bad = sum(r["solver"] != "converged" and r["base"] == "converged" for r in rr)
        badp = sum(r["solver"] != "converged" and bool(r["base_passes"]) for r in rr)
        ms = lambda k: np.median([r[k] for r in rr]) * 1e3  # noqa: E731
        print(f"{g0:18s} {wall:10s} {len(rr):5d} | {c['converged']:12d} {c['refused']:7d} {c['garbage']:7d} "
              f"{c['exception']:4d} | {bc:14d} {bp:6d} | {bad:17d} {badp:19d} | "
              f"{ms('t_solver'):8.0f} /{ms('cpu_solver'):7.0f} {ms('base_time'):7.0f} /{ms('cpu_base'):6.0f}")


def details(recs):
    both = [r for r in recs if r["solver"] == "converged" and r["base"] == "converged"]
    if both:
        ds = max(abs(r["sigma"] / r["base_sigma"] - 1) for r in both)
        dt = max(abs(r["tau"] / r["base_tau"] - 1) for r in both)
        print(f"where both converged ({len(both)} cases): max |sigma/sigma_base - 1| = {ds:.2e}, "
              f"max |tau/tau_base - 1| = {dt:.2e}")
    bad = [r for r in recs if r["solver"] != "converged" and r["base"] == "converged"]
    print(f"cases refused by the solver on which the baseline converged: {len(bad)} (must be 0)")
    for r in bad[:20]:
        print("   ", {k: r[k] for k in ("g0", "e", "psi", "nu_bar", "H", "wall")}, r["message"][:150])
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
    print("messages:", dict(collections.Counter(r["message"].split(";")[0] for r in recs if r["solver"] == "converged")))
    me = np.array([r["mesh_error"] for r in recs if r["solver"] == "converged"])
    if me.size:
        print(f"mesh-refinement error estimate (converged): median {me.size and np.median(me):.1e}, max {me.max():.1e}")
    tq = [r for r in recs if r["solver"] == "converged" and r.get("n_pieces", 1) > 1]
    if tq:
        print(f"solutions crossing nu_f = 0.49 with Torquato's g0, solved as a multipoint problem: {len(tq)}; "
              f"their mesh-refinement error estimate: max {max(r['mesh_error'] for r in tq):.1e}")
    print("by nu_bar (solver converged / baseline converged):")
    for nb in NU:
        rr = [r for r in recs if r["nu_bar"] == nb]
        print(f"   nu_bar={nb}: {sum(r['solver'] == 'converged' for r in rr)}/{len(rr)}   "
              f"{sum(r['base'] == 'converged' for r in rr)}/{len(rr)}")


def timing(recs):
    for g0 in G0S + ("all",):
        rr = [r for r in recs if g0 in ("all", r["g0"])]
        if not rr:
            continue
        ts, cs = np.array([r["t_solver"] for r in rr]), np.array([r["cpu_solver"] for r in rr])
        tb, cb = np.array([r["base_time"] for r in rr]), np.array([r["cpu_base"] for r in rr])
        print(f"time per case, g0 = {g0} ({len(rr)} cases): solver median {np.median(ts) * 1e3:.0f} ms wall / "
              f"{np.median(cs) * 1e3:.0f} ms CPU, 90% {np.percentile(ts, 90) * 1e3:.0f} / "
              f"{np.percentile(cs, 90) * 1e3:.0f} ms, max {ts.max():.2f} / {cs.max():.2f} s; baseline median "
              f"{np.median(tb) * 1e3:.0f} ms wall / {np.median(cb) * 1e3:.0f} ms CPU, 90% {np.percentile(tb, 90) * 1e3:.0f}"
              f" / {np.percentile(cb, 90) * 1e3:.0f} ms, max {tb.max():.2f} / {cb.max():.2f} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--g0", choices=G0S, action="append", help="restrict the g0 axis (repeatable)")
    ap.add_argument("--quick", action="store_true", help="a 1-in-7 subsample of the grid")
    ap.add_argument("--json", default=None, help="write per-case records here")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two --json outputs and exit")
    ap.add_argument("--compare-solutions", nargs=2, metavar=("A", "B"),
                    help="max change of u_w, nu, T between two runs' records (--json or JSON lines) and exit")
    a = ap.parse_args(argv)
    if a.compare:
        return compare_runs(*a.compare)
    if a.compare_solutions:
        return compare_solutions(*a.compare_solutions)
    workers = max(1, min(2, a.workers))
    cases = list(itertools.product(tuple(a.g0 or G0S), E, PSI, NU, HS, WALLS))
    if a.quick:
        cases = cases[::7]
    t0, l0 = time.perf_counter(), os.getloadavg()[0]
    with mp.get_context("fork").Pool(workers) as pool:
        recs = pool.map(run_case, cases, chunksize=1)
    wall_clock = time.perf_counter() - t0
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(recs, fh, indent=1, default=float)
    print(f"Couette BVP grid: {len(cases)} cases, {workers} workers, {wall_clock:.0f} s wall clock; load average "
          f"{l0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end on {os.cpu_count()} cores (shared machine)")
    table(recs)
    details(recs)
    timing(recs)
    tot = collections.Counter(r["solver"] for r in recs)
    bad = sum(r["solver"] != "converged" and r["base"] == "converged" for r in recs)
    return 0 if (tot["garbage"] == 0 and tot["exception"] == 0 and not bad) else 1


if __name__ == "__main__":
    sys.exit(main())
