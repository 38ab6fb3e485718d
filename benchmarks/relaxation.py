"""Issue 14, question 4 (part): relaxation time of the slow mode in long runs, against the thermal diffusion time.

    ./run python benchmarks/relaxation.py RUN_DIR [RUN_DIR ...] [--bin 20] [--skip 50]

RUN_DIR: a finished lammps_inputs run folder (scene.json, run.json, chunks/).  From the runner's own per-slice
series (lammps_inputs.runner.load_series: centre-binned slices of 1 d over [-1/2, H + 1/2]) and averaged in
bins of ``--bin`` d/V (>> the decorrelation time, so bins are nearly independent):

* X: mass fraction in the central half of the gap (slices ns//4 .. ns - ns//4, as the steady test's
  compaction criterion, lammps_inputs.steady);
* u_1: first-slice slip, (u_bottom slice + 1 - u_top slice)/2;  T_c: temperature of the central slices;
  nu_1: first-slice concentration (count pi/6 / (A * 1)).
Each is fitted for t >= ``--skip`` with q(t) = q_inf + (q_0 - q_inf) exp(-(t - t_skip)/tau_q) (scipy curve_fit;
errors from the bin residuals).  A linear fit's slope over the last third is printed too (a drift still going on).
Baseline: the theory's thermal diffusion time t_D = H^2/(pi^2 D_T), D_T = f4(nu_c) T_c^(1/2)/(3/2 nu_c)
(heat flux q = -f4 T^(1/2) T', thesis 4.45, at the measured core nu_c, T_c of the last bin).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

from lammps_inputs.formats import SPHERE_VOLUME as SPHERE_VOL
from lammps_inputs.runner import load_series
from theory.kinetic import functions
from benchmarks._figures import save_figure


def bin_series(t: np.ndarray, q: np.ndarray, width: float):
    """Means of q in consecutive time bins of ``width`` (complete bins only)."""
    k = np.floor((t - t[0]) / width).astype(int)
    nb = int(k.max())  # drop the last (incomplete) bin
    tb = np.array([t[k == i].mean() for i in range(nb)])
    qb = np.array([q[k == i].mean() for i in range(nb)])
    return tb, qb


def relax_fit(t: np.ndarray, q: np.ndarray):
    """Exponential approach q_inf + (q0 - q_inf) exp(-t/tau); returns (tau, err, q_inf, err) or nans."""
    t = t - t[0]
    f = lambda tt, qi, q0, tau: qi + (q0 - qi) * np.exp(-tt / tau)  # noqa: E731
    try:
        p, C = curve_fit(f, t, q, p0=(q[-1], q[0], max(t[-1] / 3.0, 1.0)), maxfev=20000)
        e = np.sqrt(np.diag(C))
        return p[2], e[2], p[0], e[0]
    except Exception:
        return (math.nan,) * 4


def observables(run: Path):
    sc = json.loads((run / "scene.json").read_text())
    st = json.loads((run / "run.json").read_text())
    S = load_series(run, len(st["chunks"]), sc)
    t, c, vx = np.asarray(S["t"]), np.asarray(S["count"], float), np.asarray(S["ux"], float)
    ns = c.shape[1]
    q = ns // 4
    X = c[:, q:ns - q].sum(axis=1) / c.sum(axis=1)
    u1 = 0.5 * (vx[:, 0] + 1.0 - vx[:, -1])
    core = slice(ns // 2 - 2, ns // 2 + 3)
    Ts = np.asarray(S["T_slice"], float) if "T_slice" in S else None
    if Ts is None:
        raise KeyError(f"{run}: load_series gives no per-slice temperature 'T_slices'")
    Tc = (c[:, core] * Ts[:, core]).sum(axis=1) / c[:, core].sum(axis=1)
    A = float(sc["wall_area"])
    nu1 = 0.5 * (c[:, 0] + c[:, -1]) * SPHERE_VOL / A
    nuc = c[:, core].mean(axis=1) * SPHERE_VOL / A
    return sc, st, t, dict(X=X, u1=u1, T_c=Tc, nu_1=nu1, nu_c=nuc)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--bin", type=float, default=20.0)
    ap.add_argument("--skip", type=float, default=50.0)
    ap.add_argument("--plot", type=Path, help="write a figure of X, u_1, T_c against t with the fits (png)")
    a = ap.parse_args(argv)
    curves = []
    print(f"# slow-mode relaxation; bins of {a.bin:g} d/V, fits from t = {a.skip:g}; +- fit errors")
    print(f"{'run':46s} {'e':>4s} {'init':>16s} {'t_end':>6s} {'obs':>5s} {'first':>9s} {'last':>9s} "
          f"{'q_inf':>17s} {'tau (d/V)':>16s} {'slope last 1/3 per 100':>24s} {'t_D (d/V)':>9s}")
    for run in a.runs:
        sc, st, t, obs = observables(run)
        m = t >= a.skip
        tb, _ = bin_series(t[m], obs["X"][m], a.bin)
        nu_c, T_c = None, None
        rows = {}
        for name, q in obs.items():
            _, qb = bin_series(t[m], q[m], a.bin)
            rows[name] = qb
        nu_c, T_c = rows["nu_c"][-1], rows["T_c"][-1]
        f4 = float(functions(np.array([nu_c]), float(sc["e"]))["f4"][0])
        tD = float(sc["H"]) ** 2 / (math.pi ** 2 * f4 * math.sqrt(T_c) / (1.5 * nu_c))
        label = run.parent.name if run.name == "run" else run.name
        for name in ("X", "u1", "T_c", "nu_1", "nu_c"):
            qb = rows[name]
            tau, dtau, qi, dqi = relax_fit(tb, qb)
            curves.append((label, sc["e"], sc["init"], name, tb, qb, tau, qi))
            n3 = len(tb) // 3
            pl, Cl = np.polyfit(tb[-n3:], qb[-n3:], 1, cov=True) if n3 >= 3 else (np.array([np.nan, 0]), np.zeros((2, 2)))
            print(f"{label[-46:]:46s} {sc['e']:4.2f} {sc['init']:>16s} {t[-1]:6.0f} {name:>5s} {qb[0]:9.4g} "
                  f"{qb[-1]:9.4g} {qi:9.4g}+-{dqi:6.2g} {tau:8.0f}+-{dtau:6.0f} "
                  f"{100*pl[0]:11.3g}+-{100*math.sqrt(max(Cl[0, 0], 0)):9.2g} {tD:9.0f}")
        print(f"#   core nu_c = {nu_c:.4f}, T_c = {T_c:.4g} (last bin), f4 = {f4:.4g}; steady status "
              f"{st.get('status')}, kn = {sc['kn']:g}")
    if a.plot:
        plot_relaxation(curves, a.plot)


def plot_relaxation(curves, path: Path):
    """X, u_1 and T_c against t per run, with the fitted exponential (dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ("X", "u1", "T_c")
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
    for k, (run, e, init, name, tb, qb, tau, qi) in enumerate(c for c in curves if c[3] in names):
        ax = axs[names.index(name)]
        line, = ax.plot(tb, qb, "o", ms=3, label=f"{run[:18]}: e = {e:g}, {init}")
        if math.isfinite(tau) and 0 < tau < 1e4:
            q0 = qb[0]
            tt = np.linspace(tb[0], tb[-1], 200)
            ax.plot(tt, qi + (q0 - qi) * np.exp(-(tt - tb[0]) / tau), "--", color=line.get_color(),
                    label=f"tau = {tau:.0f} d/V")
        ax.set_xlabel("t (d/V)")
        ax.set_ylabel({"X": "central-half mass fraction X", "u1": "first-slice slip u_1", "T_c": "core T"}[name])
    for ax in axs:
        ax.legend(fontsize=7)
    save_figure(fig, path)


if __name__ == "__main__":
    main()
