"""Speed vs accuracy of theory.couette.solve for a ladder of tolerances on representative cases.

For each case a reference is solved with 100x tighter tolerance than the default (1e-9; its own
doubled-mesh error estimate is printed); each rung's error is max|x - x_ref| / max|x_ref| over 401 points
for x in (nu, u, T).  Wall time (median of --repeat runs) and CPU time of the calling process are printed.
Note: solve() tightens its tolerance by itself (x10, down to 1e-10) when the residual self-checks are not
met, so the tolerance actually used is printed too.

Usage: ./run python benchmarks/bvp_speed_vs_error.py [--repeat 3]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np


from theory import couette  # noqa: E402

CASES = [
    ("thesis richman e=0.92", dict(e=0.92, psi=math.pi / 5, nu_bar=0.45, H=18.0, wall="richman")),
    ("thesis corrected e=0.7", dict(e=0.7, psi=math.pi / 5, nu_bar=0.45, H=18.0, wall="corrected")),
    ("corrected e=0.5 (near slip)", dict(e=0.5, psi=math.pi / 5, nu_bar=0.45, H=18.0, wall="corrected")),
    ("dense wide nu=0.6 H=40", dict(e=0.8, psi=math.pi / 4, nu_bar=0.6, H=40.0, wall="richman")),
    ("dilute nu=0.2 H=10", dict(e=0.6, psi=math.pi / 3, nu_bar=0.2, H=10.0, wall="corrected")),
    ("nearly elastic e=0.99", dict(e=0.99, psi=math.pi / 6, nu_bar=0.55, H=18.0, wall="richman")),
]
TOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
DEFAULT_TOL = 1e-7


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    y = None
    rows = []
    print(f"{'case':30s} {'tol':>7s} {'tol used':>8s} {'wall ms':>8s} {'cpu ms':>7s} {'err nu':>8s} {'err u':>8s} "
          f"{'err T':>8s}  status")
    for name, kw in CASES:
        ref = couette.solve(**kw, tol=DEFAULT_TOL / 100, max_nodes=100000)
        if not ref.converged:
            print(f"{name:30s} reference not converged: {ref.message}")
            continue
        y = np.linspace(0.0, kw["H"], 401)
        R = ref.sample(y)
        print(f"{name:30s} reference tol {DEFAULT_TOL / 100:g}: {ref.checks['n_nodes']} nodes, its doubled-mesh "
              f"error estimate {ref.checks['mesh_error']:.1e}")
        for tol in TOLS:
            walls, cpus, s = [], [], None
            for _ in range(a.repeat):
                t0, c0 = time.perf_counter(), time.process_time()
                s = couette.solve(**kw, tol=tol)
                walls.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
            wt, ct = float(np.median(walls)), float(np.median(cpus))
            if s.converged:
                S = s.sample(y)
                err = [float(np.max(np.abs(S[k] - R[k])) / np.max(np.abs(R[k]))) for k in ("nu", "u", "T")]
                st, used = "converged", f"{s.checks['tol_used']:.0e}"
            else:
                err, st, used = [float("nan")] * 3, "refused: " + s.message[:60], "-"
            rows.append((name, tol, wt, ct, err, s.converged))
            print(f"{'':30s} {tol:7.0e} {used:>8s} {wt * 1e3:8.1f} {ct * 1e3:7.1f} {err[0]:8.1e} {err[1]:8.1e} "
                  f"{err[2]:8.1e}  {st}")
    d = [r for r in rows if r[1] == DEFAULT_TOL]
    if d:
        wts = np.array([r[2] for r in d])
        cts = np.array([r[3] for r in d])
        emax = max(max(r[4]) for r in d)
        print(f"default tol {DEFAULT_TOL:g}: median wall {np.median(wts) * 1e3:.0f} ms "
              f"(cpu {np.median(cts) * 1e3:.0f} ms), "
              f"slowest wall {wts.max():.2f} s (cpu {cts.max():.2f} s), max error in nu,u,T {emax:.1e} "
              f"(targets: 50 ms, 2 s, 1e-5)")
    print(f"load average during the run: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
