"""Pass rates of the steady test's drift part (``steady.drift_equivalence``) on synthetic series of known drift,
and false positives of the test on slow exponential approaches (``--relax``, with and without
``steady.relaxation_bound``).

    python benchmarks/steady_equivalence.py [--trials 400] [--tau 2] [--production 100]
    python benchmarks/steady_equivalence.py --relax [--trials 30] [--production 50] [--window 250]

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


def first_pass(t, x, *, production: float, window: float, every: float, relaxation) -> float | None:
    """The runner's replay on one column: first t_end (every ``every`` from 2 windows on) at which the two-window
    drift test (and, with ``relaxation`` = "ratio" or "ratio_point", that value of ``steady.relaxation_bound`` with
    tau_min = window, <= 1) passes."""
    for t_end in np.arange(2 * window, t[-1] + 1e-9, every):
        m = t <= t_end + 1e-9
        if not steady.drift_equivalence(t[m], {"q": x[m]}, window=window, production=production)["ok"]:
            continue
        if relaxation and steady.relaxation_bound(t[m], x[m], production=production, tau_min=window)[relaxation] > 1:
            continue
        return float(t_end)
    return None


TEST_NAMES = {"": "window only", "ratio_point": "+ relax, point", "ratio": "+ relax, upper"}


def relax_table(trials: int, production: float, window: float, t_max: float = 3000.0, every: float = 50.0,
                dt: float = 1.0):
    """False positives on q = A0 exp(-t/tau) + AR(1) noise: the first pass t_s of the replayed test (every ``every``
    d/V up to ``t_max``) and the true bias of the production [t_s, t_s + P], ``R = A0 exp(-t_s/tau) (tau/P)
    (1 - exp(-P/tau))``, in units of the production mean's true error ``err_P = sqrt(2 tau_int/P)``; a false
    positive is a pass with ``|R| > err_P`` (and, second figure, ``> 1.5 err_P``).  ``A0`` in units of err_P (the
    DEM's tracked quantities change by 4-7 err_P between the first 100 d/V and the last 500 of the 2500 d/V e = 0.9
    run); the noise's tau_int 2 d/V (T_mean, stresses) and 20 d/V (slip, core fraction, momenta: 6-58 d/V)."""
    t = np.arange(1, int(t_max / dt) + 1) * dt
    print(f"# slow exponential approach + AR(1) noise, P = {production:g}, W = {window:g} d/V, replay every {every:g} "
          f"d/V to t_max = {t_max:g}, {trials} trials per cell; the relaxation fit from t_end/4, tau in [W, 3/4 t_end]")
    print("| tau_int | tau (d/V) | A0 / err_P | test | certified by t_max | median t_s | false positive "
          "|R| > err_P | > 1.5 err_P |")
    print("|---|---|---|---|---|---|---|---|")
    for tint in (2.0, 20.0):
        errP = np.sqrt(2 * tint / production)
        for tau in (100.0, 300.0, 600.0, 1000.0, 0.0):
            for A0 in ((5.0, 30.0) if tau else (0.0,)):
                for relax in ("", "ratio_point", "ratio"):
                    rng = np.random.default_rng(7)
                    ts_all, fp1, fp15 = [], 0, 0
                    for _ in range(trials):
                        x = ar1(rng, len(t), dt, tint, 1)[:, 0] + (A0 * errP * np.exp(-t / tau) if tau else 0.0)
                        ts = first_pass(t, x, production=production, window=window, every=every, relaxation=relax)
                        if ts is None:
                            continue
                        ts_all.append(ts)
                        R = A0 * errP * np.exp(-ts / tau) * tau / production * (1 - np.exp(-production / tau)) if tau else 0
                        fp1 += abs(R) > errP
                        fp15 += abs(R) > 1.5 * errP
                    n = len(ts_all)
                    print(f"| {tint:g} | {tau:g} | {A0:g} | {TEST_NAMES[relax]} | "
                          f"{n / trials:.2f} | {np.median(ts_all) if n else float('nan'):.0f} | {fp1 / trials:.2f} | "
                          f"{fp15 / trials:.2f} |", flush=True)


def stationary_relax_table(trials: int, production: float, window: float, dt: float = 1.0):
    """Pass rate of ``steady.relaxation_bound`` alone on stationary AR(1) series (tau_int 2 d/V) against the
    history length t_end: one column, and 8 independent columns (the runner's tracked columns) all passing."""
    print(f"# stationary AR(1) (tau_int 2 d/V): pass rate of the relaxation bound per evaluation, P = {production:g}, "
          f"tau_min = W = {window:g}, {trials} trials (8 columns: {trials // 4} trials)")
    print("| t_end | upper, 1 column | upper, 8 columns | point, 1 column | point, 8 columns |")
    print("|---|---|---|---|---|")
    rng = np.random.default_rng(3)
    for t_end in (700.0, 1000.0, 1500.0, 2000.0, 3000.0):
        t = np.arange(1, int(t_end / dt) + 1) * dt
        cells = []
        for cols, n in ((1, trials), (8, trials // 4)):
            ok = np.zeros(2)
            for _ in range(n):
                r = [steady.relaxation_bound(t, c, production=production, tau_min=window)
                     for c in ar1(rng, len(t), dt, 2.0, cols).T]
                ok += [all(x["ratio"] <= 1 for x in r), all(x["ratio_point"] <= 1 for x in r)]
            cells.append(ok / n)
        print(f"| {t_end:g} | {cells[0][0]:.2f} | {cells[1][0]:.2f} | {cells[0][1]:.2f} | {cells[1][1]:.2f} |", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=400)
    ap.add_argument("--tau", type=float, default=2.0)
    ap.add_argument("--production", type=float, default=100.0)
    ap.add_argument("--window", type=float, default=250.0)
    ap.add_argument("--relax", action="store_true")
    a = ap.parse_args(argv)
    if a.relax:
        stationary_relax_table(4 * a.trials, a.production, a.window)
        print()
        relax_table(a.trials, a.production, a.window)
        return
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
