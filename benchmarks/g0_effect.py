"""How much the choice of g0 (thesis (4.28)-(4.29), Carnahan-Starling (4.26), Torquato (4.27)) moves the thesis
Couette case: nu_bar = 0.45, H = 18, psi = pi/5, e in {0.7, 0.8, 0.92}, each wall.

Printed per case and g0: sigma, tau/sigma, u_w, nu at the wall and at mid-gap, T at the wall, and against the
thesis g0 the largest differences max|d nu|, max|d u|, max|d T|/max T over the gap; Torquato's solutions that
cross nu_f = 0.49 are solved as two-piece problems (pieces column) with their mesh-refinement error.

Usage: nice -n 10 ./run python benchmarks/g0_effect.py     (output: benchmarks/results/g0_effect.txt)
"""
from __future__ import annotations

import math

import numpy as np

from theory import couette

G0S = ("thesis", "carnahan_starling", "torquato")


def main():
    y = np.linspace(0.0, 18.0, 721)
    hdr = (f"{'wall':9s} {'e':>4s} {'g0':17s} {'sigma':>9s} {'tau/sig':>8s} {'u_w':>7s} {'nu_0':>6s} {'nu_mid':>6s} "
           f"{'T_0':>9s} | {'max|dnu|':>8s} {'max|du|':>8s} {'max|dT|/T':>9s} | {'pieces':>6s} {'mesh err':>8s}")
    print(hdr)
    print("-" * len(hdr))
    for wall in ("richman", "corrected"):
        for e in (0.7, 0.8, 0.92):
            ref = None
            for g0 in G0S:
                s = couette.solve(e, math.pi / 5, 0.45, 18.0, wall, g0=g0, stability=False)
                if not s.converged:
                    print(f"{wall:9s} {e:4.2f} {g0:17s} {s.message[:120]}")
                    continue
                f = s.sample(y)
                ref = f if g0 == "thesis" else ref
                d = ("", "", "") if ref is None else (
                    np.max(np.abs(f["nu"] - ref["nu"])), np.max(np.abs(f["u"] - ref["u"])),
                    np.max(np.abs(f["T"] - ref["T"])) / np.max(ref["T"]))
                ds = " ".join(f"{x:8.4f}" if x != "" else f"{'-':>8s}" for x in d[:2]) + (
                    f" {d[2]:9.4f}" if d[2] != "" else f" {'-':>9s}")
                print(f"{wall:9s} {e:4.2f} {g0:17s} {s.sigma:9.3e} {s.tau / s.sigma:8.4f} {s.u_w:7.4f} {s.nu_0:6.3f} "
                      f"{f['nu'][360]:6.3f} {s.T_0:9.3e} | {ds} | {s.checks.get('n_pieces', 1):6d} "
                      f"{s.checks['mesh_error']:8.1e}")


if __name__ == "__main__":
    main()
