"""Pass rates of the steady test's drift part (``steady.drift_equivalence``) on synthetic series of known drift.

    python benchmarks/steady_equivalence.py [--trials 400] [--tau 2] [--production 100]

AR(1) noise of integrated autocorrelation time ``tau`` (unit variance, sampled every 0.2 d/V) plus a linear drift
``D``; the drift is given as ``k = D P / err_P``, the bias it puts into a production of length ``P`` in units of the
production mean's own error (``err_P = sqrt(2 tau / P)``).  The test passes a column when ``|rate| P <= err_P`` on
each of 2 consecutive windows of length ``W``.  Printed per ``W/P`` and ``k``: the pass rate of one column and of 8
independent columns (the number of tracked columns in the runner: T, tau, sigma, 2 slips, core fraction, 2 momenta).
``k = 0`` is the rate at which a truly steady run passes one evaluation; ``k >= 1.5`` passing is a false positive
(the production would be biased by more than 1.5 of its errors).  Theory of the rate noise:
``rho = e_rate P / err_P = sqrt(12) (P/W)^1.5``.
"""
from __future__ import annotations

import argparse

import numpy as np

from lammps_inputs import steady


def ar1(rng, n: int, dt: float, tau: float, cols: int) -> np.ndarray:
    """Unit-variance AR(1) series with integrated autocorrelation time tau: phi = (2 tau/dt - 1)/(2 tau/dt + 1)."""
    phi = (2 * tau / dt - 1) / (2 * tau / dt + 1)
    x = np.empty((n, cols))
    x[0] = rng.standard_normal(cols)
    e = rng.standard_normal((n, cols)) * np.sqrt(1 - phi * phi)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def pass_rate(w_over_p: float, k: float, *, trials: int, tau: float, production: float, cols: int, seed: int = 0,
              dt: float = 0.2) -> float:
    rng = np.random.default_rng(seed)
    W = w_over_p * production
    n = int(round(2 * W / dt))
    t = np.arange(n) * dt
    D = k * np.sqrt(2 * tau / production) / production
    ok = 0
    for _ in range(trials):
        x = ar1(rng, n, dt, tau, cols) + D * t[:, None]
        ok += steady.drift_equivalence(t, {"q": x}, window=W, production=production)["ok"]
    return ok / trials


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=400)
    ap.add_argument("--tau", type=float, default=2.0)
    ap.add_argument("--production", type=float, default=100.0)
    a = ap.parse_args(argv)
    ks = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)
    print(f"# AR(1), tau_int = {a.tau:g} d/V, P = {a.production:g} d/V, {a.trials} trials per cell, 2 windows")
    print("| W/P | rho (theory) | columns | " + " | ".join(f"k = {k:g}" for k in ks) + " |")
    print("|---|---|---|" + "---|" * len(ks))
    for wp in (2.0, 3.0, 4.0, 5.0):
        rho = np.sqrt(12) * wp ** -1.5
        for cols in (1, 8):
            rates = [pass_rate(wp, k, trials=a.trials if cols == 1 else a.trials // 4, tau=a.tau,
                               production=a.production, cols=cols) for k in ks]
            print(f"| {wp:g} | {rho:.2f} | {cols} | " + " | ".join(f"{r:.3f}" for r in rates) + " |", flush=True)


if __name__ == "__main__":
    main()
