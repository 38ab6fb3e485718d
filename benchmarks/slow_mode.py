"""Issue 14, question 4: the DEM's slow relaxation against the slowest linear modes of the theory.

    ./run python benchmarks/slow_mode.py [--refine 2] [--modes 6]

For each case the steady Couette solution (theory.couette) is linearized in time (theory.stability.discrete_operator:
the time-dependent 1-D mass, x-momentum and fluctuation-energy balances, y-momentum without inertia, the same wall
conditions) and the modes nearest zero of J x = lambda B x are computed with their eigenvectors (shift-invert
Arnoldi, as theory.stability._spectrum does for the eigenvalues).  Per mode: tau = -1/Re(lambda) in d/V, its
parity about H/2 (+ symmetric: dnu(y) = dnu(H - y); - antisymmetric), the share of the relative perturbation
carried by nu, u, T, and dX/|dnu|: the change of the central mass fraction X = int_{H/4}^{3H/4} nu dy / int nu dy
per unit max |dnu| (the DEM observable of benchmarks/relaxation.py; 0 for antisymmetric modes at linear order).

Compared with the DEM relaxation times of benchmarks/results/relaxation.txt (pi/5, thesis scene, nu_bar of the
gap [0, H] as question 6 settled, k_n at the k_n/sigma floor) and the thermal diffusion time H^2/(pi^2 D_T).
"""
from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import scipy.sparse.linalg as sla

from theory import couette
from theory.stability import discrete_operator

# (psi label, psi, e, nu_bar on [0, H] of the DEM scene, DEM: {observable: (tau, err)} from relaxation.txt)
CASES = [
    ("pi/5", math.pi / 5, 0.9, 0.4473, {"X": (594, 31), "u1": (582, 95), "T_c": (498, 23), "nu_1": (443, 32),
                                         "nu_c": (579, 43)}),
    ("pi/5", math.pi / 5, 0.8, 0.4473, {}),
    ("pi/5", math.pi / 5, 0.7, 0.4478, {}),
    ("pi/3", math.pi / 3, 0.7, 0.4161, {}),
]
H = 18.0


def modes(sol, refine: int, k: int):
    """Eigenvalues (rightmost first) and eigenvectors of the linearized equations about ``sol``."""
    J, B, y, res = discrete_operator(sol, refine)
    s0 = 0.02 / H
    lu = sla.splu((J - s0 * B).tocsc())
    op = sla.LinearOperator(J.shape, matvec=lambda x: lu.solve(B @ x), dtype=float)
    mu, V = sla.eigs(op, k=k, which="LM", tol=1e-10, maxiter=5000)
    keep = np.abs(mu) > 1e-12
    lam = s0 + 1.0 / mu[keep]
    V = V[:, keep]
    order = np.argsort(-lam.real)
    return lam[order], V[:, order], y, res


def describe(vec, y, sol):
    """Parity, field shares and dX/max|dnu| of one eigenvector (real part, phase-aligned)."""
    n = y.size
    v = vec * np.exp(-1j * np.angle(vec[np.argmax(np.abs(vec))]))
    v = v.real
    f = sol.sample(y)
    dnu, du, dT = v[:n], v[n:2 * n], v[2 * n:3 * n]
    rel = [np.linalg.norm(dnu / f["nu"]), np.linalg.norm(du), np.linalg.norm(dT / f["T"])]
    tot = sum(rel) or 1.0
    flip = np.interp(H - y, y, dnu)
    sym = np.linalg.norm(dnu + flip) - np.linalg.norm(dnu - flip)
    parity = "+" if sym > 0 else "-"
    w = np.gradient(y)
    core = (y >= H / 4) & (y <= 3 * H / 4)
    M = float((f["nu"] * w).sum())
    X = float((f["nu"][core] * w[core]).sum()) / M
    dX = float((dnu[core] * w[core]).sum()) / M - X * float((dnu * w).sum()) / M
    return parity, [r / tot for r in rel], dX / max(np.abs(dnu).max(), 1e-300)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--refine", type=int, default=2)
    ap.add_argument("--modes", type=int, default=6)
    a = ap.parse_args(argv)
    print(f"# benchmarks/slow_mode.py --refine {a.refine}: H = {H}, load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores (shared machine)")
    print("# tau = -1/Re(lambda) (d/V); parity of dnu about H/2; shares of |dnu/nu|, |du|, |dT/T|; dX = change of the "
          "central mass fraction per unit max|dnu|")
    print(f"{'psi':5s} {'e':>5s} {'nu_bar':>6s} {'wall':9s} {'u_w':>6s} {'mode':>4s} {'tau (d/V)':>10s} {'Im':>8s} "
          f"{'par':>3s} {'nu':>5s} {'u':>5s} {'T':>5s} {'dX':>8s} {'tau coarse':>10s} | DEM tau (relaxation.txt)")
    for lab, psi, e, nub, dem in CASES:
        for wall in ("corrected", "richman"):
            c0 = time.process_time()
            s = couette.solve(e, psi, nub, H, wall)
            if not s.converged:
                print(f"{lab:5s} {e:5.2f} {nub:6.4f} {wall:9s} not converged: {s.message[:100]}")
                continue
            lam, V, y, res = modes(s, a.refine, 16)
            lam1, _, _, _ = modes(s, 1, 16)
            demtxt = ", ".join(f"{k} {v[0]}+-{v[1]}" for k, v in dem.items()) or "-"
            for i in range(min(a.modes, lam.size)):
                par, sh, dX = describe(V[:, i], y, s)
                tc = -1.0 / lam1[i].real if i < lam1.size else math.nan
                print(f"{lab:5s} {e:5.2f} {nub:6.4f} {wall:9s} {s.u_w:6.4f} {i:4d} {-1.0 / lam[i].real:10.1f} "
                      f"{lam[i].imag:8.1e} {par:>3s} {sh[0]:5.2f} {sh[1]:5.2f} {sh[2]:5.2f} {dX:8.4f} {tc:10.1f} | "
                      f"{demtxt if i == 0 else ''}")
            print(f"#   steady residual on the grid {res:.1e}, {y.size} nodes, CPU {time.process_time() - c0:.1f} s")


if __name__ == "__main__":
    main()
