"""Issue 14, question 3: the onset of homogeneous cooling at low e -- energy-balance detector per time window.

    ./run python benchmarks/cooling_onset.py RUN_DIR [RUN_DIR ...] [--window 500] [--theory]
    ./run python benchmarks/cooling_onset.py --run OUT_DIR --case CASE_JSON --e 0.35 [--T 2000]  # make + run
    ./run python benchmarks/cooling_onset.py --run OUT_DIR --case CASE_JSON --e 0.15 --T 1e4 --init state \
        --from SOURCE_RUN_DIR [--chunk K]      # continuation of SOURCE's state (chunk K, default its last) at e

    ./run python benchmarks/cooling_onset.py --stability --psi 1.0472 --nu-bar 0.44 --es 0.2 0.35 0.5 0.6
    ./run python benchmarks/cooling_onset.py --approach RUN_DIR --target-u1 0.468 --target-T 2.68e-6 \
        --slope-err 0.38 [--fit-from 200] [--bin 100] [--late 1000]

``--approach``: how far a linear start is from the theory start's state, by extrapolation: fits of the exponential
approach y = y_inf + dy exp(-(t - t_a)/tau) to the first-slice slip u_1(t), to ln T_mean(t) and to the core shear
g_c(t) (core_shear; approach_fit, bin
means, errors from the residuals inflated for their lag-1 correlation), the time at which each fit reaches the
theory start's late value (reach_time; inf when the fitted asymptote misses it) and the time at which the fitted
ln T_mean's slope over the last ``--late`` d/V rises to -2 ``--slope-err``, i.e. when --onset's criterion would stop
calling the run decaying (not_decaying_time); quantiles over parameter draws from the fit's covariance.

``--stability``: the theory's side of the onset at each e (H = 18): the steady solution's slip u_w and bulk shear
1 - 2 u_w for both walls (theory.couette; the corrected wall with its pi/5 fit), and the largest growth rate of the
linearized time-dependent equations (theory.stability.growth_rate: two grids, Richardson, verdict).

``--run``: a linear start of the sweep case ``CASE_JSON`` (a workflow case.json: the thesis scene, its nu_bar, box,
fr_tol, k_n/sigma floor, theory wall; k_n chosen from that theory's profile as in the sweep) at restitution ``--e``,
fixed length ``--T`` d/V, no steady test, chunks of 50 d/V (resumable: rerun the same command); the same run control
as benchmarks/dem_protocol.py's cases.  ``--init state --from RUN_DIR [--chunk K]``: a continuation (scene init
"state", lammps_inputs.scene): the new run starts at t = 0 from every atom's position and velocity at the end of the
source's chunk K (default its last completed one), in the source's geometry (the case's must be the same), with the
source's k_n and the new e; for the e where the theory has no steady solution to start from (pi/3 below e ~ 0.19).

RUN_DIR: a lammps_inputs run folder (the sweep's e = 0.2, 0.5, 0.6 cases, theory start; benchmarks/dem_protocol.py's
linear starts).  From the runner's series (lammps_inputs.runner.load_series) in consecutive windows of ``--window``
d/V, the runner's own detector (lammps_inputs.steady.haff_check, fit over the whole window): the log-log slope of
T_mean(t) (Haff cooling: -2; steady: 0), the walls' power P = tau_top V against the dissipation D = P - dE/dt
(P/D = 1: the walls feed the whole dissipation, a sheared state; P/D -> 0: walls idle, free cooling), and the
outcome (not_decaying / wall_fed_decay / free_cooling_not_haff / haff_cooling).  Also per window: T_mean, the
first-slice slip u_1 = (u_b + 1 - u_t)/2 and the mid-gap velocity (1/2 for a plug moving with the mean of the two
walls), and the shape of the flow: the core shear rate ``g_c`` (slope of u over |y - H/2| <= 4.5; 1/H = uniform
shear, 0 = plug), the mean-flow kinetic energy per mass ``<u^2>`` (1/3 uniform shear, 1/4 plug: its change is a part
of dE/dt, so P/D < 1 in a window can be the mean flow slowing, not idle walls), the first slice's ``nu_1`` and the
mid-gap slice's ``T_c``.  ``--onset``: per run the same detector over its last ``--late`` d/V (one fit), and per
initial state the bracket of the onset: the largest e whose late T_mean decays (wall_fed_decay, free cooling or Haff:
log-log slope + 2 errors < 0) below the smallest e whose does not (not_decaying: steady shear, or at least no
resolved decay), onset = their midpoint +- half their distance; a classification not monotonic in e is reported so,
not bracketed.  ``--theory``: the corrected-wall (6.29) and Richman theory's wall slip u_w at each (e, psi) with the
scene's nu_bar, H (theory.couette; the workflow's defaults), for the "slip -> 1/2" comparison.
"""
from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np

from lammps_inputs.runner import load_series
from lammps_inputs.steady import fit_line, haff_check, haff_rate_theory, mean_err
from lammps_inputs.formats import SPHERE_VOLUME, TOP_WALL_VELOCITY


def run_series(run: Path):
    """(scene, run.json, series, t, first-slice slip u_1 = (u_bottom slice + 1 - u_top slice)/2) of a run folder."""
    sc = json.loads((run / "scene.json").read_text())
    st = json.loads((run / "run.json").read_text())
    S = load_series(run, len(st["chunks"]), sc)
    vx = np.asarray(S["ux"], float)
    return sc, st, S, np.asarray(S["t"]), 0.5 * (vx[:, 0] + 1.0 - vx[:, -1])


def windows(run: Path, width: float):
    """(scene, run.json, rows of :func:`window_rows`) of a run folder."""
    sc, st, S, t, u1 = run_series(run)
    return sc, st, window_rows(sc, S, t, u1, width)


def window_rows(sc: dict, S: dict, t, u1, width: float) -> list[dict]:
    """Per window of ``width`` d/V: haff_check, T_mean, u_1, mid-gap u, core shear, <u^2>, wall-slice nu, core T."""
    c, vx = np.asarray(S["count"], float), np.asarray(S["ux"], float)
    ns = c.shape[1]
    umid = vx[:, ns // 2]
    P = np.asarray(S["tau_top"]) * TOP_WALL_VELOCITY
    H = float(sc["H"])
    lo, hi = float(sc["deck"]["slice_lo"]), float(sc["deck"]["slice_hi"])
    yc = lo + (np.arange(ns) + 0.5) * (hi - lo) / ns
    core = np.abs(yc - 0.5 * H) <= 4.5
    nu = c * SPHERE_VOLUME / (float(sc["wall_area"]) * (hi - lo) / ns)
    Ts = np.asarray(S["T_slice"], float)
    rows = []
    t0 = 0.0
    while t0 + 0.9 * width <= t[-1]:  # the last window may be up to 10 % short
        m = (t >= t0) & (t < t0 + width)
        if m.sum() >= 20:
            h = haff_check(t[m], np.asarray(S["T_mean"])[m], np.asarray(S["E_flow"])[m], P[m], t_min=0.0,
                           fit_from=0.0)
            u, cm = vx[m].mean(axis=0), c[m].mean(axis=0)
            rows.append(dict(t0=t0, t1=t0 + width, T=float(np.mean(np.asarray(S["T_mean"])[m])),
                             u1=float(u1[m].mean()), umid=float(umid[m].mean()), h=h,
                             g_c=float(np.polyfit(yc[core], u[core], 1)[0]), u2=float((cm * u * u).sum() / cm.sum()),
                             nu1=float(nu[m, 0].mean()), Tc=float(Ts[m, ns // 2].mean())))
        t0 += width
    return rows


DECAYING = ("wall_fed_decay", "free_cooling_not_haff", "haff_cooling")


def late_verdict(run: Path, late: float) -> dict:
    """haff_check over the run's last ``late`` d/V and the flow's shape there (first-slice slip, core shear)."""
    sc, st, S, t, u1 = run_series(run)
    rows = window_rows(sc, S, t, u1, late)
    m = t >= t[-1] - late
    h = haff_check(t[m], np.asarray(S["T_mean"])[m], np.asarray(S["E_flow"])[m],
                   np.asarray(S["tau_top"])[m] * TOP_WALL_VELOCITY, t_min=0.0, fit_from=0.0)
    return dict(e=float(sc["e"]), psi=float(sc["psi"]), init=str(sc["init"]), t0=float(t[m][0]), t1=float(t[-1]),
                h=h, u1_first=float(u1[t < 100].mean()), u1_late=float(u1[m].mean()),
                g_c=rows[-1]["g_c"] if rows else math.nan, T_late=float(np.mean(np.asarray(S["T_mean"])[m])),
                decaying=h["outcome"] in DECAYING)


def onset_bracket(verdicts: list[dict]) -> str:
    """'onset = 0.625 +- 0.025 (decays at e <= 0.6, not at e >= 0.65)' from the late verdicts of one start; runs at
    one e (seeds) that disagree, or a run whose verdict is undetermined (decaying None), make that e 'mixed', which
    the bracket spans: it runs from the largest e at which every run decays to the smallest e at which none does."""
    by_e: dict[float, list] = {}
    for r in verdicts:
        by_e.setdefault(round(r["e"], 6), []).append(r["decaying"])
    dec = sorted(e for e, v in by_e.items() if all(x is True for x in v))
    steady = sorted(e for e, v in by_e.items() if all(x is False for x in v))
    mixed = sorted(e for e in by_e if e not in dec and e not in steady)
    lists = (f"decaying at e = {dec or '-'}, not decaying at e = {steady or '-'}"
             + (f", mixed or undetermined at e = {mixed}" if mixed else ""))
    if not dec or not steady:
        return f"not bracketed: {lists}"
    lo, hi = max(dec), min(steady)
    if lo > hi or any(not lo < m < hi for m in mixed):
        return f"not monotonic in e: {lists}"
    out = f"onset = {0.5 * (lo + hi):.3g} +- {0.5 * (hi - lo):.2g} (late T decays at e <= {lo:g}, not at e >= {hi:g}"
    return out + (f"; mixed or undetermined at e = {', '.join(f'{m:g}' for m in mixed)})" if mixed else ")")


def common_slope(verdicts: list[dict]) -> dict:
    """Are the late slopes of one start's runs one slope?  Their inverse-variance weighted mean, its error, chi2 of
    the runs about it and its dof, and the probability of a chi2 at least that large (scipy.stats.chi2.sf).  A
    common slope resolved below zero with chi2/dof ~ 1 says every run decays at the same rate, so a split of the
    --onset verdicts (slope + 2 errors < 0 or not) between them is noise, not an onset."""
    from scipy.stats import chi2 as chi2_dist

    s = np.array([r["h"]["slope"] for r in verdicts], float)
    w = 1.0 / np.array([r["h"]["slope_err"] for r in verdicts], float) ** 2
    m = float((w * s).sum() / w.sum())
    c2 = float((w * (s - m) ** 2).sum())
    dof = len(s) - 1
    return dict(mean=m, err=float(w.sum() ** -0.5), chi2=c2, dof=dof,
                p=float(chi2_dist.sf(c2, dof)) if dof > 0 else float("nan"))


def plot_onset(runs, out: Path, bin_width: float = 25.0) -> None:
    """T_mean(t) (log-log) and the first-slice slip u_1(t) of every run, solid linear / dashed theory start, one
    colour per e (bins of ``bin_width`` d/V)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6))
    es = [float(json.loads((r / "scene.json").read_text())["e"]) for r in runs]
    e_lo, e_span = min(es), max(max(es) - min(es), 1e-9)
    for run in runs:
        sc, st, S, t, u1 = run_series(run)
        k = np.floor(t / bin_width).astype(int)
        n = np.bincount(k)
        ok = n > 0
        tb, Tb, ub = (np.bincount(k, w)[ok] / n[ok] for w in (t, np.asarray(S["T_mean"]), u1))
        col = plt.get_cmap("viridis")(0.85 * (float(sc["e"]) - e_lo) / e_span)   # one colour per e over the runs' range
        ls = "-" if sc["init"] == "linear" else "--"
        lab = f"e={float(sc['e']):g} {sc['init']}"
        a.plot(tb, Tb, ls, color=col, label=lab)
        b.plot(tb, ub, ls, color=col, label=lab)
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_ylabel(r"$T_{mean}/V^2$")
    b.set_ylabel(r"first-slice slip $u_1/V$")
    b.axhline(0.5, color="0.5", ls=":", lw=1)
    for ax in (a, b):
        ax.set_xlabel(r"$tV/d$")
        ax.grid(alpha=0.3, which="both")
    b.legend(fontsize=7, ncol=2)
    fig.suptitle("cooling onset at psi = pi/5, reduced scene (10 x 5 box): solid linear start, dashed theory start",
                 fontsize=9)
    fig.savefig(out, dpi=100, bbox_inches="tight")


def print_onset(runs, late: float) -> None:
    print(f"# onset per initial state: haff_check over each run's last {late:g} d/V (slope of log T_mean against log t, "
          f"walls' power / dissipation), first-slice slip u_1 at t < 100 and late, core shear g_c of the last window")
    print(f"{'run':34s} {'e':>5s} {'init':>7s} {'late window':>11s} {'T_mean':>9s} {'slope':>14s} {'P/D':>13s} "
          f"{'u_1(0)':>6s} {'u_1':>6s} {'g_c':>7s} outcome")
    by = {}
    for run in runs:
        r = late_verdict(run, late)
        h = r["h"]
        name = run.parent.name if run.name == "run" else run.name
        print(f"{name[:34]:34s} {r['e']:5.2f} {r['init']:>7s} {r['t0']:5.0f}-{r['t1']:5.0f} {r['T_late']:9.3e} "
              f"{h['slope']:6.2f}+-{h['slope_err']:5.2f} {h['wall_power_fraction']:6.3f}+-"
              f"{h['wall_power_fraction_err']:5.3f} {r['u1_first']:6.3f} {r['u1_late']:6.3f} {r['g_c']:7.4f} "
              f"{h['outcome']}")
        by.setdefault(r["init"], []).append(r)
    for init, v in sorted(by.items()):
        print(f"#   {init} start: {onset_bracket(v)}")
        if len(v) > 1:
            c = common_slope(v)
            es = ", ".join(f"{r['e']:g}" for r in sorted(v, key=lambda r: r["e"]))
            print(f"#   {init} start, common late slope (weighted mean over e = {es}): {c['mean']:.3f} +- "
                  f"{c['err']:.3f}, chi2 {c['chi2']:.1f} / {c['dof']} dof (p = {c['p']:.2g})")


def haff_rates(t, T, frac: float = 0.5) -> dict:
    """Haff rate r = d(T_mean^-1/2)/dt over the late window [frac t_end, t_end] and over the one before it,
    [frac^2 t_end, frac t_end] (Haff's law T = T0/(1 + r t T0^1/2)^2 is a line in T^-1/2): windows of equal share of
    ln t.  For T ~ t^-a the persistence p = r_late/r_early is 2^(a/2 - 1): 1 for Haff's a = 2, above 1 for a steeper
    decay (often an approach still under way), and it falls towards 0 once the windows lie beyond an approach to a
    floor (only resolved when the approach time is below ~t_end/8).  Errors: lammps_inputs.steady.fit_line
    (residuals, autocorrelation), p's propagated from both.  Verdicts: unresolved (late r - 2 err <= 0, but its
    2-error band also holds a resolved early rate: the late window cannot tell a floor from the decay going on;
    undetermined); not_decaying (late r - 2 err <= 0);
    fluctuating (T rose over the early window, r_early + 2 err < 0, then fell: undetermined); levelling (the early
    rate resolved and the late one below half of it by 2 errors of the difference); else power_law_decay (no floor
    reached within the run)."""
    t, T = np.asarray(t, float), np.asarray(T, float)
    out = {}
    for name, lo, hi in (("late", frac * t[-1], t[-1]), ("early", frac * frac * t[-1], frac * t[-1])):
        m = (t >= lo) & (t <= hi) & (T > 0)
        if m.sum() < 20:
            raise ValueError(f"haff_rates: {m.sum()} samples in [{lo:.0f}, {hi:.0f}] d/V, need >= 20")
        r, _, err = fit_line(t[m], T[m] ** -0.5, float(np.mean(np.diff(t[m]))))
        out[name], out[name + "_err"], out[name + "_window"] = r, err, (float(t[m][0]), float(t[m][-1]))
    p = out["late"] / out["early"]
    out["persistence"] = p
    out["persistence_err"] = abs(p) * float(np.hypot(out["late_err"] / out["late"], out["early_err"] / out["early"]))
    halved = out["late"] - 0.5 * out["early"] + 2.0 * float(np.hypot(out["late_err"], 0.5 * out["early_err"])) < 0.0
    early_resolved = out["early"] - 2.0 * out["early_err"] > 0.0
    if out["late"] - 2.0 * out["late_err"] <= 0.0 and early_resolved and out["late"] + 2.0 * out["late_err"] >= out["early"]:
        out["verdict"] = "unresolved"            # the late rate's noise spans both 0 and the early rate
    elif out["late"] - 2.0 * out["late_err"] <= 0.0:
        out["verdict"] = "not_decaying"          # no resolved rise of T^-1/2 over the late window
    elif out["early"] + 2.0 * out["early_err"] < 0.0:
        out["verdict"] = "fluctuating"           # T rose before it fell: undetermined
    elif early_resolved and halved:
        out["verdict"] = "levelling"             # the rate more than halves within a doubling of t: a floor ahead
    else:
        out["verdict"] = "power_law_decay"       # the rate persists: no floor within the run
    return out


def plot_rates(rows: list[dict], out: Path, bin_width: float = 250.0) -> None:
    """Left: T_mean^-1/2 against t per run (a line for Haff's law, flat at a floor), solid linear / dashed theory
    start, one colour per e; right: the late rate r against e per (psi, start) with its error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks._figures import save_figure

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6))
    es = sorted({r["e"] for r in rows})
    cmap = plt.get_cmap("viridis")
    col = {e: cmap(0.9 * i / max(len(es) - 1, 1)) for i, e in enumerate(es)}
    for r in rows:
        k = np.floor(r["t"] / bin_width).astype(int)
        n = np.bincount(k)
        ok = n > 0
        tb, Tb = (np.bincount(k, w)[ok] / n[ok] for w in (r["t"], r["T"]))
        ls = "-" if r["init"] == "linear" else "--"
        a.plot(tb, Tb ** -0.5, ls, color=col[r["e"]], lw=1.2,
               label=f"e={r['e']:g} {r['init']}{' ' + r['tag'] if r['tag'] else ''}")
    a.set_xlabel(r"$tV/d$")
    a.set_yscale("log")
    a.set_ylabel(r"$(T_{mean}/V^2)^{-1/2}$ (log scale: flat at a floor, rising without one)")
    a.legend(fontsize=6, ncol=2)
    mk = {"linear": "o", "theory": "s", "state": "^"}
    for (psi, init) in sorted({(r["psi"], r["init"]) for r in rows}):
        v = [r for r in rows if (r["psi"], r["init"]) == (psi, init)]
        b.errorbar([r["e"] for r in v], [r["late"] for r in v], yerr=[2 * r["late_err"] for r in v], fmt=mk[init],
                   capsize=3, ls="none", label=f"psi = {psi:.3f}, {init} start (2 errors)")
    b.axhline(0.0, color="0.5", lw=1)
    b.set_xlabel("e")
    b.set_ylabel(r"late Haff rate $d(T^{-1/2})/dt$ over the late window (1/d)")
    b.legend(fontsize=7)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    save_figure(fig, out)


def print_rates(runs, frac: float, plot: Path | None = None) -> None:
    """Per run: haff_rates, the uniform-gas Haff rate at the scene's e and nu_bar, the late T_mean, slip and P/D; per
    start the onset bracket of 'power_law_decay' against the rest (onset_bracket)."""
    print(f"# Haff-rate persistence per run: r = d(T_mean^-1/2)/dt (1/d) over [{frac:g} t_end, t_end] (late) and "
          f"[{frac * frac:g} t_end, {frac:g} t_end] (early); p = late/early (T ~ t^-a: p = 2^(a/2-1), 1 for Haff's a = 2, > 1 steeper, "
          f"e.g. an approach under way; -> 0: levelling); r_H = uniform-gas Haff rate at the scene's e, nu_bar (lammps_inputs.steady."
          f"haff_rate_theory); verdict: unresolved (late r - 2 err <= 0, but late r + 2 err >= a resolved early r: undetermined, 'mixed' in the bracket), not_decaying (late r - 2 err <= 0), fluctuating (early r + 2 err < 0: T rose, then fell; "
          f"undetermined, 'mixed' in the bracket), levelling (early r resolved, late r below half of it by 2 errors), "
          f"power_law_decay (no floor within the run); slope: haff_check's log-log slope of T_mean over the late window; P/D of haff_check over the late window; T_th: the corrected-wall theory's steady gap-mean T at the scene's e, psi, nu_bar, H (theory_T_mean); load average {os.getloadavg()[0]:.1f}")
    print(f"{'run':30s} {'e':>5s} {'init':>7s} {'t_end':>6s} {'T_late (8 blocks)':>19s} {'r_early':>17s} {'r_late':>17s} "
          f"{'p':>12s} {'r_late/r_H':>10s} {'P/D':>12s} {'u_1':>6s} {'T_th':>9s} {'slope':>11s} verdict")
    rows, T_th = [], {}
    for run in runs:
        sc, st, S, t, u1 = run_series(run)
        T = np.asarray(S["T_mean"], float)
        r = haff_rates(t, T, frac)
        m = t >= frac * t[-1]
        h = haff_check(t[m], T[m], np.asarray(S["E_flow"])[m], np.asarray(S["tau_top"])[m] * TOP_WALL_VELOCITY,
                       t_min=0.0, fit_from=0.0)
        rH = haff_rate_theory(float(sc["e"]), float(sc["nu_bar"]))
        key_th = (float(sc["e"]), float(sc["psi"]), float(sc["nu_bar"]), float(sc["H"]))
        if key_th not in T_th:
            T_th[key_th] = theory_T_mean(*key_th)
        name = run.parent.name if run.name == "run" else run.name
        Tl, Tl_err = mean_err(T[m], 8)
        print(f"{name[:30]:30s} {float(sc['e']):5.2f} {sc['init']:>7s} {t[-1]:6.0f} {Tl:9.3e}+-{Tl_err:8.2e} "
              f"{r['early']:8.5f}+-{r['early_err']:7.5f} {r['late']:8.5f}+-{r['late_err']:7.5f} "
              f"{r['persistence']:5.2f}+-{r['persistence_err']:5.2f} {r['late'] / rH:10.2e} "
              f"{h['wall_power_fraction']:5.2f}+-{h['wall_power_fraction_err']:5.2f} {u1[m].mean():6.3f} "
              f"{T_th[key_th]:9.3e} {h['slope']:6.2f}+-{h['slope_err']:4.2f} {r['verdict']}")
        dec = None if r["verdict"] in ("fluctuating", "unresolved") else r["verdict"] == "power_law_decay"   # None: undetermined
        rows.append(dict(e=float(sc["e"]), psi=round(float(sc["psi"]), 4), init=str(sc["init"]), t=t, T=T,
                         late=r["late"], late_err=r["late_err"], decaying=dec,
                         tag=name.rsplit("_", 1)[-1] if name.rsplit("_", 1)[-1].startswith("s") else ""))
    for psi, init in sorted({(x["psi"], x["init"]) for x in rows}):
        v = [x for x in rows if (x["psi"], x["init"]) == (psi, init)]
        print(f"#   psi = {psi:.4f}, {init} start, power-law decay: {onset_bracket(v)}")
    if plot:
        plot_rates(rows, plot)


def approach_fit(t, y, bin_width: float = 100.0) -> dict:
    """Least-squares fit of an exponential approach y(t) = y_inf + dy exp(-(t - t_a)/tau) to the bin means of y
    (bins of ``bin_width`` d/V; t_a = the first bin's centre, dy = y(t_a) - y_inf).  Unweighted, the covariance
    scaled by the residual variance (bins are treated as independent) and then inflated by (1 + r)/(1 - r), r the
    lag-1 autocorrelation of the residuals (clipped to [0, 0.95]), for bins that are not.  Returns the parameters
    y_inf, dy, tau, their covariance ``cov`` (that order), the errors, t_a, the last bin's centre t_b, chi2/dof."""
    from scipy.optimize import curve_fit

    t, y = np.asarray(t, float), np.asarray(y, float)
    k = np.floor((t - t[0]) / bin_width).astype(int)
    n = np.bincount(k)
    ok = n >= max(2, int(0.5 * np.median(n[n > 0])))   # drop a short last bin
    tb, yb = (np.bincount(k, w)[ok] / n[ok] for w in (t, y))
    if len(tb) < 5:
        raise ValueError(f"approach_fit: {len(tb)} bins of {bin_width:g} d/V, need >= 5")
    ta = tb[0]

    def f(x, y_inf, dy, tau):
        return y_inf + dy * np.exp(-(x - ta) / tau)

    span = tb[-1] - ta
    p0 = (yb[-1], yb[0] - yb[-1], 0.5 * span)
    p, cov = curve_fit(f, tb, yb, p0=p0, bounds=([-np.inf, -np.inf, 1e-3 * span], [np.inf, np.inf, 1e3 * span]),
                       maxfev=20000)
    res = yb - f(tb, *p)
    r = float(np.corrcoef(res[:-1], res[1:])[0, 1]) if len(res) > 3 else 0.0
    r = min(max(r, 0.0), 0.95) if np.isfinite(r) else 0.0
    cov = cov * (1 + r) / (1 - r)
    err = np.sqrt(np.diag(cov))
    return dict(y_inf=float(p[0]), dy=float(p[1]), tau=float(p[2]), cov=cov, y_inf_err=float(err[0]),
                dy_err=float(err[1]), tau_err=float(err[2]), t_a=float(ta), t_b=float(tb[-1]), n_bins=int(len(tb)),
                r1=r, chi2_dof=float((res ** 2).sum() / max(len(tb) - 3, 1)))


def _draws(fit: dict, n: int, seed: int) -> np.ndarray:
    """``n`` parameter draws (y_inf, dy, tau) from the fit's normal approximation; tau kept > 0."""
    rng = np.random.default_rng(seed)
    d = rng.multivariate_normal([fit["y_inf"], fit["dy"], fit["tau"]], fit["cov"], size=n)
    d[:, 2] = np.maximum(d[:, 2], 1e-9)
    return d


def _quantiles(x: np.ndarray) -> dict:
    """Median and 16/84 % points of ``x`` (inf allowed: a draw that never gets there), and the inf fraction."""
    s = np.sort(x)
    q = {f"q{int(100 * a)}": float(s[min(int(a * len(s)), len(s) - 1)]) for a in (0.16, 0.5, 0.84)}
    q["never"] = float(np.mean(~np.isfinite(x)))
    return q


def reach_time(fit: dict, target: float, n_draw: int = 4000, seed: int = 0) -> dict:
    """Time at which the fitted approach reaches ``target``: t_a - tau ln((target - y_inf)/dy) when that ratio is in
    (0, 1) (the target lies between y(t_a) and the asymptote), inf when the asymptote falls short of it; t_a when the
    target was passed before t_a.  Best fit and the quantiles over parameter draws from its covariance."""
    d = _draws(fit, n_draw, seed)
    best = np.array([[fit["y_inf"], fit["dy"], fit["tau"]]])

    def tt(P):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = (target - P[:, 0]) / P[:, 1]
            out = np.where(ratio >= 1.0, fit["t_a"], fit["t_a"] - P[:, 2] * np.log(ratio))
        return np.where(ratio > 0.0, out, np.inf)

    return dict(best=float(tt(best)[0]), **_quantiles(tt(d)))


def not_decaying_time(fit: dict, slope_err: float, window: float = 1000.0, t_start: float | None = None,
                      t_max: float = 1e6, n_draw: int = 4000, seed: int = 0) -> dict:
    """For a fit of ln T_mean: the first t >= ``t_start`` (default: the last fitted bin) at which the model's log-log
    slope over the detector's window [t - window, t], (ln T(t) - ln T(t - window)) / ln(t / (t - window)), reaches
    -2 ``slope_err`` -- i.e. when --onset's criterion (slope + 2 errors < 0 = decaying) would stop calling the run
    decaying, given a late-window slope error ``slope_err``.  inf if not before ``t_max``.  Best fit and quantiles."""
    t0 = fit["t_b"] if t_start is None else t_start
    g = np.geomspace(max(t0, window * 1.001), t_max, 1500)

    @np.errstate(over="ignore", invalid="ignore")
    def first(P):
        y_inf, dy, tau = (P[:, i][:, None] for i in range(3))
        lnT = lambda x: y_inf + dy * np.exp(-(x - fit["t_a"]) / tau)  # noqa: E731
        s = (lnT(g) - lnT(g - window)) / np.log(g / (g - window))
        ok = s >= -2.0 * slope_err
        # the model slope only tends to 0 at late t: the first grid point from which it stays above the threshold
        last_bad = np.where(~ok, np.arange(len(g))[None, :], -1).max(axis=1)
        return np.where(last_bad + 1 < len(g), g[np.minimum(last_bad + 1, len(g) - 1)], np.inf)

    best = first(np.array([[fit["y_inf"], fit["dy"], fit["tau"]]]))[0]
    return dict(best=float(best), **_quantiles(first(_draws(fit, n_draw, seed))))


def core_shear(S: dict, sc: dict) -> np.ndarray:
    """Per sample the core shear rate g_c: slope of the slice velocity u over the slices with |y - H/2| <= 4.5 (as in
    windows(); 1/H = uniform shear, 0 = plug)."""
    vx = np.asarray(S["ux"], float)
    ns = vx.shape[1]
    lo, hi = float(sc["deck"]["slice_lo"]), float(sc["deck"]["slice_hi"])
    yc = lo + (np.arange(ns) + 0.5) * (hi - lo) / ns
    core = np.abs(yc - 0.5 * float(sc["H"])) <= 4.5
    return np.polyfit(yc[core], vx[:, core].T, 1)[0]


def print_approach(runs, target_u1: float, target_T: float, slope_err: float, fit_from: float, bin_width: float,
                   window: float, target_gc: float = 0.001) -> None:
    """Per run: exponential fits of the first-slice slip u_1(t), of ln T_mean(t) and of the core shear g_c(t) from
    ``fit_from`` d/V, their asymptotes against the theory start's late values, and the extrapolated times
    (reach_time, not_decaying_time)."""
    print(f"# approach of the linear start to the theory start's state: y = y_inf + dy exp(-(t - t_a)/tau) fitted to "
          f"{bin_width:g}-d/V bin means from t = {fit_from:g} (benchmarks/cooling_onset.py approach_fit; errors from "
          f"the residuals, inflated for their lag-1 correlation r1); targets (the theory start's late values): u_1 = "
          f"{target_u1:g}, T_mean = {target_T:.3g}, core shear g_c = {target_gc:g}; t_nd: when the model's slope over the last {window:g} d/V reaches "
          f"-2 x {slope_err:g} (the theory start's late slope error), i.e. --onset would stop calling it decaying; "
          f"times as best [16 %, 84 %] of 4000 parameter draws, 'never' = fraction of draws whose asymptote misses")
    print(f"{'run':28s} {'e':>5s} {'t_end':>6s} {'qty':>6s} {'now':>9s} {'y_inf':>20s} {'tau':>16s} {'r1':>5s} "
          f"{'t_reach':>28s} {'t_nd':>26s}")
    for run in runs:
        sc, st, S, t, u1 = run_series(run)
        m = t >= fit_from
        name = (run.parent.name if run.name == "run" else run.name)[:28]
        fmt = lambda q, x: "never" if not np.isfinite(x) else f"{x:.0f}"  # noqa: E731
        for qty, y, tgt, tr in (("u_1", u1, target_u1, lambda v: v), ("T_mean", np.log(np.asarray(S["T_mean"])),
                                                                        math.log(target_T), math.exp),
                                ("g_c", core_shear(S, sc), target_gc, lambda v: v)):
            fit = approach_fit(t[m], y[m], bin_width)
            now = y[t >= t[-1] - bin_width].mean()
            rt = reach_time(fit, tgt)
            rt_s = f"{fmt(0, rt['best'])} [{fmt(0, rt['q16'])}, {fmt(0, rt['q84'])}] n{rt['never']:.2f}"
            if qty == "T_mean":
                nd = not_decaying_time(fit, slope_err, window)
                nd_s = f"{fmt(0, nd['best'])} [{fmt(0, nd['q16'])}, {fmt(0, nd['q84'])}] n{nd['never']:.2f}"
                yi = (f"{tr(fit['y_inf']):.3g} (x/ {math.exp(fit['y_inf_err']):.2f})" if fit["y_inf_err"] < 20
                      else f"{tr(fit['y_inf']):.3g} (unbounded)")
            else:
                nd_s = "-"
                yi = f"{fit['y_inf']:.4f} +- {fit['y_inf_err']:.4f}"
            print(f"{name:28s} {float(sc['e']):5.2f} {t[-1]:6.0f} {qty:>6s} {tr(now):9.3g} {yi:>20s} "
                  f"{fit['tau']:7.0f}+-{fit['tau_err']:7.0f} {fit['r1']:5.2f} {rt_s:>28s} {nd_s:>26s}")


def theory_T_mean(e: float, psi: float, nu_bar: float, H: float, wall: str = "corrected") -> float:
    """Mass-weighted gap mean of T of the theory's steady solution (theory.couette; nan if it does not converge):
    the steady temperature the theory gives the state whose DEM floor --rates measures."""
    import warnings

    from theory import couette

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = couette.solve(e, psi, nu_bar, H, wall)
    if not s.converged:
        return math.nan
    return float(np.trapezoid(s.nu * s.T, s.y) / np.trapezoid(s.nu, s.y))


def theory_slip(e: float, psi: float, nu_bar: float, H: float) -> dict:
    from theory import couette

    out = {}
    for wall in ("corrected", "richman"):
        try:
            s = couette.solve(e, psi, nu_bar, H, wall)
            out[wall] = s.u_w if s.converged else math.nan
        except Exception:  # noqa: BLE001 - a failed solve is reported as nan
            out[wall] = math.nan
    return out


def run_start(out: Path, case_json: Path, e: float, T: float, init: str = "linear", state_from: Path | None = None,
              state_chunk: int | None = None) -> dict:
    """Make (once) and run the ``init`` start (linear, the theory profile of the case's theory_wall, or the state of
    the run ``state_from`` at its chunk ``state_chunk``, default its last, with the source's k_n) of ``--run``."""
    from lammps_inputs import runner, scene

    if not (out / "scene.json").exists():
        c = json.loads(case_json.read_text())
        p = {k: c[k] for k in ("H", "Lx", "Lz", "nu_bar", "N", "psi", "wall", "seed", "kn", "fr_tol",
                               "kn_over_sigma_min", "nc", "theory_wall")}
        p.update(e=e, init=init, t_max=T, t_production=10.0, steady_window=100.0, steady_check=False,
                 production_samples=2, chunk_time=50.0)
        if init == "state":
            p.update(state_from=None if state_from is None else str(state_from), state_chunk=state_chunk)
        scene.make_scene(p, out)
    with open(out / "runner.log", "a") as logf:
        st = runner.run(out, log=lambda m: (logf.write(m + "\n"), logf.flush()))
    print(f"{out.name}: {st['status']}, {st['step']} steps, LAMMPS cpu {st['cpu_seconds']:.0f} s", flush=True)
    return st


def theory_onset(es, psi: float, nu_bar: float, H: float = 18.0):
    """Per e and wall: u_w, 1 - 2 u_w and theory.stability.growth_rate's leading rate, error and verdict."""
    import time
    import warnings

    from theory import couette
    from theory.stability import growth_rate

    print(f"# theory at psi = {psi:.4f}, nu_bar = {nu_bar:g}, H = {H:g}: slip and linear stability (V/d)")
    print(f"{'e':>5s} {'wall':9s} {'u_w':>7s} {'1-2u_w':>8s} {'growth':>10s} {'err':>9s} {'coarse':>10s} "
          f"{'transl':>6s} {'verdict':12s} CPU s")
    for e in es:
        for wall in ("corrected", "richman"):
            c0 = time.process_time()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                s = couette.solve(e, psi, nu_bar, H, wall)
                if not s.converged:
                    print(f"{e:5.2f} {wall:9s} not converged: {s.message[:90]}")
                    continue
                g = growth_rate(s)
            print(f"{e:5.2f} {wall:9s} {s.u_w:7.4f} {1 - 2 * s.u_w:8.2e} {g['growth_rate']:10.2e} {g['error']:9.1e} "
                  f"{g['growth_rate_coarse']:10.2e} {g['translation_fraction']:6.3f} {g['verdict']:12s} "
                  f"{time.process_time() - c0:.0f}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="*", type=Path)
    ap.add_argument("--run", type=Path, help="make and run a linear start in this folder (module docstring)")
    ap.add_argument("--case", type=Path, help="--run: the workflow case.json whose scene is run")
    ap.add_argument("--e", type=float, help="--run: restitution")
    ap.add_argument("--T", type=float, default=2000.0, help="--run: run length (d/V)")
    ap.add_argument("--init", default="linear", choices=("linear", "theory", "state"),
                    help="--run: initial state (theory: the case's theory_wall profile, as the sweep starts; state: the "
                         "final state of the run --from, a continuation to the new --e)")
    ap.add_argument("--from", dest="state_from", type=Path,
                    help="--run --init state: the source run folder (its geometry must be the case's)")
    ap.add_argument("--chunk", type=int, help="--run --init state: the source's chunk K (restart/rst.K; default its last)")
    ap.add_argument("--stability", action="store_true", help="the theory's slip and linear stability per e")
    ap.add_argument("--psi", type=float, default=math.pi / 3)
    ap.add_argument("--nu-bar", type=float, default=0.44)
    ap.add_argument("--es", type=float, nargs="+", default=[0.2, 0.35, 0.5, 0.6])
    ap.add_argument("--window", type=float, default=500.0)
    ap.add_argument("--theory", action="store_true")
    ap.add_argument("--onset", action="store_true", help="late verdict per run and the onset bracket per start")
    ap.add_argument("--late", type=float, default=1000.0, help="--onset: the late fit window (d/V)")
    ap.add_argument("--plot", type=Path, help="--onset: T_mean(t) and u_1(t) of the runs as a PNG; --rates: T_mean^-1/2(t) and the late rates")
    ap.add_argument("--rates", action="store_true",
                    help="Haff-rate persistence per run over windows of equal share of ln t (print_rates)")
    ap.add_argument("--frac", type=float, default=0.5, help="--rates: the late window is [frac t_end, t_end]")
    ap.add_argument("--approach", action="store_true",
                    help="exponential fits of u_1(t), ln T_mean(t) and their extrapolated times (print_approach)")
    ap.add_argument("--target-u1", type=float, help="--approach: the theory start's late first-slice slip")
    ap.add_argument("--target-T", type=float, help="--approach: the theory start's late T_mean")
    ap.add_argument("--slope-err", type=float, help="--approach: the theory start's late-window slope error")
    ap.add_argument("--fit-from", type=float, default=200.0, help="--approach: start of the fit (d/V)")
    ap.add_argument("--bin", type=float, default=100.0, help="--approach: bin width (d/V)")
    ap.add_argument("--target-gc", type=float, default=0.001,
                    help="--approach: core shear counted as a plug (the theory starts' late g_c <= 0.0001; 1/H = 0.056)")
    a = ap.parse_args(argv)
    if a.approach:
        if None in (a.target_u1, a.target_T, a.slope_err):
            ap.error("--approach needs --target-u1, --target-T and --slope-err")
        print_approach(a.runs, a.target_u1, a.target_T, a.slope_err, a.fit_from, a.bin, a.late, a.target_gc)
        return
    if a.stability:
        theory_onset(a.es, a.psi, a.nu_bar)
        return
    if a.run:
        if a.case is None or a.e is None:
            ap.error("--run needs --case CASE_JSON and --e")
        if (a.init == "state") != (a.state_from is not None) or (a.chunk is not None and a.init != "state"):
            ap.error("--init state needs --from RUN_DIR (and only it takes --from / --chunk)")
        run_start(a.run, a.case, a.e, a.T, a.init, a.state_from, a.chunk)
        return
    if a.rates:
        if not 0.0 < a.frac < 1.0:
            ap.error(f"--frac must lie in (0, 1) (got {a.frac:g})")
        print_rates(a.runs, a.frac, a.plot)
        return
    if a.onset:
        print_onset(a.runs, a.late)
        if a.plot:
            plot_onset(a.runs, a.plot)
        return
    print(f"# cooling-onset detector (lammps_inputs.steady.haff_check) per window of {a.window:g} d/V; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'run':34s} {'e':>5s} {'psi':>5s} {'init':>7s} {'window':>11s} {'T_mean':>9s} {'slope':>14s} "
          f"{'P/D':>13s} {'u_1':>6s} {'u_mid':>6s} {'g_c':>7s} {'<u^2>':>6s} {'nu_1':>6s} {'T_c':>8s} outcome")
    for run in a.runs:
        sc, st, rows = windows(run, a.window)
        name = run.parent.name if run.name == "run" else run.name
        for r in rows:
            h = r["h"]
            frac = h.get("wall_power_fraction", math.nan)
            ferr = h.get("wall_power_fraction_err", math.nan)
            print(f"{name[:34]:34s} {sc['e']:5.2f} {sc['psi']:5.3f} {sc['init']:>7s} {r['t0']:5.0f}-{r['t1']:5.0f} "
                  f"{r['T']:9.3e} {h['slope']:6.2f}+-{h['slope_err']:5.2f} {frac:6.3f}+-{ferr:5.3f} {r['u1']:6.3f} "
                  f"{r['umid']:6.3f} {r['g_c']:7.4f} {r['u2']:6.4f} {r['nu1']:6.3f} {r['Tc']:8.2e} {h['outcome']}")
        if a.theory:
            th = theory_slip(float(sc["e"]), float(sc["psi"]), float(sc["nu_bar"]), float(sc["H"]))
            print(f"#   theory u_w at e = {sc['e']:g}, psi = {sc['psi']:.4f}, nu_bar = {sc['nu_bar']:.4f}, H = "
                  f"{sc['H']:g}: corrected {th['corrected']:.4f}, richman {th['richman']:.4f}; run status "
                  f"{st.get('status')}, t = {rows[-1]['t1'] if rows else 0:.0f}")


if __name__ == "__main__":
    main()
