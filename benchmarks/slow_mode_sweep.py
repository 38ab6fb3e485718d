"""Issue 14, question 4: the slow mode's relaxation time against e, psi and the start, beside the theory's slowest modes.

    ./run python benchmarks/slow_mode_sweep.py RUN_DIR [RUN_DIR ...] [--bin 20] [--skip 100] [--plot F]
        [--cache DIR] [--theory-only]

RUN_DIR: lammps_inputs run folders (scene.json, run.json, chunks/*.npz; a Chapter 6 case folder with run/ inside and
theory_*_nudem.h5 beside it is accepted too).  Only the npz chunks that exist are read (run folders that are still
running must be copied first: this script never writes into a run folder).  Per run, from the runner's per-sample
series (lammps_inputs.runner.load_series), averaged in bins of ``--bin`` d/V:

* the observables of the runner's steady test (lammps_inputs.steady.tracked_quantities): ``T_mean``, the slip of the
  first slices (mean of both walls), the central-half mass fraction ``X`` (core fraction), the walls' mean shear and
  normal stresses ``tau_w``, ``sigma_w``; each fitted for t >= ``--skip`` with q(t) = q_inf + a exp(-(t - t_skip)/tau)
  (benchmarks.relaxation.relax_fit; the fit error inflated by the residuals' autocorrelation, as
  lammps_inputs.steady.relaxation_bound does).  A relaxation counts as *resolved* when the amplitude is > 3 errors,
  tau > 2 bins and tau < the fitted span; otherwise the total change over the fit span with its error is printed
  (a plug or a state that does not relax on this time scale);
* ``tau(400)``: the same fit from t = 400 (a second exponential, or a nonlinear approach, changes it);
* the antisymmetric amplitude ``dy_cm`` (centre of mass - H/2): its integrated autocorrelation time over the second
  half of the run (fluctuation-dissipation: the slowest antisymmetric mode's relaxation time where it is shorter
  than the run; a lower bound otherwise).

The theory's slowest linear modes (benchmarks.slow_mode.modes: the time-dependent 1-D equations of theory/stability.py
linearized about the steady solution; shift-invert Arnoldi, twice-refined grid) at the case's DEM [0, H] mean nu_bar
(question 6: the ``_nudem`` solution's own nu_bar when it lies beside the run, else the scene's nu_bar corrected for the
pocket content by +1.03 % at pi/5 and -5.44 % at pi/3, benchmarks/results/pocket_content.txt), for the corrected and
Richman walls; the modes are split by their parity under the reflection y -> H - y (nu, T even, u - 1/2 odd: the
steady state's symmetry): tau_s = the slowest symmetric mode (the one symmetric observables see), tau_a = the slowest
antisymmetric one (mass or momentum shifted towards one wall).  Ratio = tau_DEM / tau_s (corrected wall).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

from benchmarks._figures import save_figure
from benchmarks.relaxation import bin_series
from lammps_inputs.runner import load_series
from theory.stability import mode_parity
from lammps_inputs.steady import autocorr_time

OBSERVABLES = ("T_mean", "slip", "X", "tau_w", "sigma_w")
WALLS = ("corrected", "richman")
#: question 6 (benchmarks/results/pocket_content.txt): [0, H] mean / scene nu_bar - 1, where no _nudem solution exists
POCKET_SHIFT = {"pi/5": +0.0103, "pi/3": -0.0544}
THEORY_H = 18.0


def _run_dir(path: Path) -> tuple[Path, Path]:
    """(run folder, case folder): a Chapter 6 case folder holds its run in run/ (also when given the run/ itself)."""
    if (path / "run" / "scene.json").exists():
        return path / "run", path
    return (path, path.parent) if path.name == "run" else (path, path)


def psi_label(psi: float) -> str:
    for lab, v in (("pi/5", math.pi / 5), ("pi/3", math.pi / 3)):
        if abs(psi - v) < 1e-6:
            return lab
    return f"{psi:.4f}"


def binned_observables(path: Path, width: float, cache: Path | None) -> dict:
    """Bin means of the module docstring's observables (and dy_cm per sample for its ACF); cached as npz."""
    run, case = _run_dir(path)
    sc = json.loads((run / "scene.json").read_text())
    n_chunks = 0
    while (run / "chunks" / f"data.{n_chunks}.npz").exists():
        n_chunks += 1
    key = None
    if cache is not None:
        key = cache / f"{case.name}_{run.name}_{n_chunks}_{width:g}.npz"
        if key.exists():
            d = dict(np.load(key, allow_pickle=True))
            d["scene"] = sc
            return d
    S = load_series(run, n_chunks, sc)
    t = np.asarray(S["t"])
    per, dy_cm = observable_series(S, sc)
    out = {}
    for k, q in per.items():
        tb, out[k] = bin_series(t, q, width)
    out["t"] = tb
    out["dy_cm"] = dy_cm
    out["t_sample"] = t
    if key is not None:
        cache.mkdir(parents=True, exist_ok=True)
        np.savez(key, **out)
    out["scene"] = sc
    return out


def observable_series(S: dict, sc: dict) -> tuple[dict, np.ndarray]:
    """Per sample of the runner's series ``S`` (load_series) of the scene ``sc``: the module docstring's
    observables {name: array} and the centre-of-mass offset dy_cm = y_cm - H/2."""
    c, vx = np.asarray(S["count"], float), np.asarray(S["ux"], float)
    ns = c.shape[1]
    lo, hi = float(sc["deck"]["slice_lo"]), float(sc["deck"]["slice_hi"])
    yc = lo + (np.arange(ns) + 0.5) * (hi - lo) / ns
    occ = np.nonzero(c.mean(axis=0) >= 1.0)[0]
    q4 = ns // 4
    M = np.maximum(c.sum(axis=1), 1e-300)
    per = {
        "T_mean": np.asarray(S["T_mean"], float),
        "slip": 0.5 * (vx[:, occ[0]] + 1.0 - vx[:, occ[-1]]),
        "X": c[:, q4:ns - q4].sum(axis=1) / M,
        "tau_w": 0.5 * (np.asarray(S["tau_bottom"]) + np.asarray(S["tau_top"])),
        "sigma_w": 0.5 * (np.asarray(S["sigma_bottom"]) + np.asarray(S["sigma_top"])),
    }
    return per, (c * yc).sum(axis=1) / M - 0.5 * float(sc["H"])


def relax_fit_errors(t: np.ndarray, q: np.ndarray) -> dict:
    """q_inf + a exp(-(t - t0)/tau) by least squares; errors from the residuals, inflated by their integrated
    autocorrelation time (bins are not independent when slow fluctuations exist)."""
    t = t - t[0]
    f = lambda tt, qi, a, tau: qi + a * np.exp(-tt / tau)  # noqa: E731
    span = float(t[-1])
    dt = float(np.mean(np.diff(t)))
    best = None
    for tau0 in (span / 10, span / 3, span):
        try:
            p, C = curve_fit(f, t, q, p0=(q[-1], q[0] - q[-1], tau0), maxfev=20000)
        except (RuntimeError, ValueError):
            continue
        r = q - f(t, *p)
        if best is None or (r @ r) < best[2]:
            best = (p, C, float(r @ r), r)
    # total change over the span from a straight line (the fallback when no exponential is resolved)
    a_l, b_l = np.polyfit(t, q, 1)
    r_l = q - (a_l * t + b_l)
    inflate_l = max(1.0, 2.0 * autocorr_time(r_l, dt) / dt)
    se_l = np.std(r_l) * math.sqrt(inflate_l / len(t)) / max(np.std(t), 1e-300)
    res = {"change": float(a_l * span), "change_err": float(se_l * span), "span": span, "q_end": float(q[-5:].mean())}
    if best is None or not np.all(np.isfinite(best[1])):
        return {**res, "tau": math.nan, "tau_err": math.nan, "amp": math.nan, "amp_err": math.nan,
                "q_inf": math.nan, "resolved": False}
    p, C, _, r = best
    infl = max(1.0, 2.0 * autocorr_time(r, dt) / dt)
    e = np.sqrt(np.diag(C) * infl)
    tau, amp = float(p[2]), float(p[1])
    resolved = bool(abs(amp) > 3 * e[1] and 2 * dt < tau < span and e[2] < tau)
    return {**res, "tau": tau, "tau_err": float(e[2]), "amp": amp, "amp_err": float(e[1]), "q_inf": float(p[0]),
            "q_inf_err": float(e[0]), "resolved": resolved}


def acf_time(x: np.ndarray, dt: float) -> float:
    """Integrated autocorrelation time of a series (initial positive sequence), after removing a linear trend."""
    tt = np.arange(len(x)) * dt
    a, b = np.polyfit(tt, x, 1)
    return float(autocorr_time(x - (a * tt + b), dt))


def theory_nu_bar(case: Path, sc: dict) -> tuple[float, str]:
    """The DEM's [0, H] mean nu_bar: from the case's _nudem solution, else the scene's corrected for the pockets."""
    import h5py

    for wall in WALLS:
        f = case / f"theory_{wall}_nudem.h5"
        if f.exists():
            with h5py.File(f, "r") as h:
                return float(json.loads(h.attrs["parameters"])["nu_bar"]), "_nudem"
    lab = psi_label(float(sc["psi"]))
    return float(sc["nu_bar"]) * (1.0 + POCKET_SHIFT.get(lab, 0.0)), "scene+pockets"


def theory_slowest(e: float, psi: float, nu_bar: float, wall: str) -> dict:
    """Slowest symmetric and antisymmetric linear modes (tau in d/V) of the steady solution at (e, psi, nu_bar)."""
    from benchmarks.slow_mode import modes
    from theory import couette

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = couette.solve(e, psi, nu_bar, THEORY_H, wall)
    if not s.converged:
        return {"ok": False, "why": s.message[:60]}
    lam, V, y, res = modes(s, 2, 16)
    # the grid must carry the steady solution (steady residual, benchmarks/slow_mode.py) for the modes to mean anything
    out = {"ok": bool(res < 0.1), "u_w": float(s.u_w), "residual": float(res), "tau_s": math.nan, "tau_a": math.nan,
           "why": f"steady residual {res:.2g} on the grid" if res >= 0.1 else ""}
    for i in range(lam.size):
        key = "tau_s" if mode_parity(V[:, i], y, s) == "+" else "tau_a"
        if math.isnan(out[key]):
            out[key] = float(-1.0 / lam[i].real)
    return out


def _fmt_tau(r: dict) -> str:
    if r["resolved"]:
        return f"{r['tau']:6.0f}+-{r['tau_err']:<5.0f}"
    return f"[d {r['change']:+.2g}+-{r['change_err']:.1g}]"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="*", type=Path)
    ap.add_argument("--bin", type=float, default=20.0)
    ap.add_argument("--skip", type=float, default=100.0)
    ap.add_argument("--late-skip", type=float, default=400.0)
    ap.add_argument("--cache", type=Path)
    ap.add_argument("--plot", type=Path)
    ap.add_argument("--labels", type=str, default="", help="comma-separated start labels per run (default scene init)")
    a = ap.parse_args(argv)
    c0 = time.process_time()
    print(f"# benchmarks/slow_mode_sweep.py: bins {a.bin:g} d/V, fits from t = {a.skip:g} (tau(400): from "
          f"{a.late_skip:g}); load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (shared machine)")
    print("# per observable: tau +- err (d/V) where resolved (amplitude > 3 err, 2 bins < tau < span), else [d change"
          " over the span +- err]; theory: corrected / Richman wall, slowest symmetric tau_s and antisymmetric tau_a")
    labels = a.labels.split(",") if a.labels else []
    theory_cache, rows = {}, []
    for k, path in enumerate(a.runs):
        d = binned_observables(path, a.bin, a.cache)
        sc = d["scene"]
        run, case = _run_dir(path)
        e, psi = float(sc["e"]), float(sc["psi"])
        nub, src = theory_nu_bar(case, sc)
        tk = (round(e, 4), round(psi, 6), round(nub, 3))
        if tk not in theory_cache:
            theory_cache[tk] = {w: theory_slowest(e, psi, nub, w) for w in WALLS}
        th = theory_cache[tk]
        t = d["t"]
        fits, late = {}, {}
        for name in OBSERVABLES:
            m = t >= a.skip
            fits[name] = relax_fit_errors(t[m], d[name][m])
            ml = t >= a.late_skip
            late[name] = relax_fit_errors(t[ml], d[name][ml]) if ml.sum() > 10 else None
        ts = d["t_sample"]
        half = ts >= 0.5 * ts[-1]
        acf = acf_time(d["dy_cm"][half], float(np.mean(np.diff(ts))))
        label = labels[k] if k < len(labels) else str(sc["init"])
        rx = (json.loads((run / "run.json").read_text()).get("criteria_values") or {}).get("relaxation_tau") or {}
        end = {n: (float(d[n][-10:].mean()), float(d[n][-10:].std(ddof=1) / math.sqrt(10))) for n in OBSERVABLES}
        first = {n: float(d[n][t >= a.skip][:5].mean()) for n in OBSERVABLES}
        rows.append(dict(name=case.name, e=e, psi=psi_label(psi), start=label,
                         t_end=float(ts[-1]), kn=float(sc["kn"]), N=int(sc["N"]), nu_bar=nub, nu_src=src, fits=fits,
                         late=late, acf=acf, end=end, first=first, runner_tau=rx, theory=th, span_a=float(ts[-1] - ts[half][0])))
    print_table(rows)
    print_summary(rows)
    print_end_states(rows)
    if a.plot:
        plot_tau(rows, a.plot)
    print(f"# CPU {time.process_time() - c0:.0f} s (analysis + theory)")


def print_table(rows):
    head = (f"{'run':34s} {'psi':4s} {'e':>4s} {'start':10s} {'t_end':>5s} {'nu_bar':>6s} "
            + " ".join(f"{n:>17s}" for n in OBSERVABLES) + f" {'tau(400) X, T':>13s} {'runner X/slip':>13s} {'ACF dy':>6s} | "
            f"{'tau_s cor/ric':>13s} {'tau_a cor/ric':>15s} {'u_w cor':>7s} | ratio tau_DEM/tau_s(cor) per obs")
    print(head)
    for r in rows:
        f, th = r["fits"], r["theory"]
        c, ri = th["corrected"], th["richman"]
        ts = lambda w, k: f"{w[k]:.0f}" if w.get("ok") else "nc"  # noqa: E731
        late = "/".join(f"{r['late'][n]['tau']:.0f}" if r["late"][n] and r["late"][n]["resolved"] else "-"
                        for n in ("X", "T_mean"))
        rt = r["runner_tau"]
        runner = "/".join(f"{rt[k]:.0f}" if rt.get(k) else "-" for k in ("core_fraction", "slip"))
        ratios = " ".join(f"{f[n]['tau'] / c['tau_s']:.2f}" if f[n]["resolved"] and c.get("ok") else "-"
                          for n in OBSERVABLES)
        print(f"{r['name'][:34]:34s} {r['psi']:4s} {r['e']:4.2f} {r['start'][:10]:10s} {r['t_end']:5.0f} "
              f"{r['nu_bar']:6.4f} " + " ".join(f"{_fmt_tau(f[n]):>17s}" for n in OBSERVABLES)
              + f" {late:>13s} {runner:>13s} {r['acf']:6.0f} | {ts(c, 'tau_s'):>6s}/{ts(ri, 'tau_s'):<6s} "
              f"{ts(c, 'tau_a'):>7s}/{ts(ri, 'tau_a'):<7s} {c.get('u_w', math.nan):7.3f} | {ratios}")


def print_end_states(rows):
    """Where each start ends: the last 200 d/V (10 bins) mean +- standard error, and the fitted q_inf of X, slip."""
    print("# end states: mean of the last 200 d/V (+- standard error of the bins); q_inf: the fit's asymptote "
          "(resolved fits only); X, slip at t_skip: mean of the first 5 bins of the fit (how far the start was); "
          "starts of one case side by side show which reach the same state")
    print(f"{'run':34s} {'psi':4s} {'e':>4s} {'start':10s} {'t_end':>5s} {'T_mean':>17s} {'slip':>15s} {'X':>15s} "
          f"{'tau_w':>17s} {'sigma_w':>17s} {'X_inf':>15s} {'slip_inf':>15s} {'X, slip at t_skip':>17s}")
    for r in sorted(rows, key=lambda r: (r["psi"] != "pi/5", r["e"], r["start"])):
        cells = []
        for n in OBSERVABLES:
            q = r["end"][n]
            cells.append(f"{q[0]:.4g}+-{q[1]:.2g}")
        inf = []
        for n in ("X", "slip"):
            f = r["fits"][n]
            inf.append(f"{f['q_inf']:.4f}+-{f.get('q_inf_err', math.nan):.1g}" if f["resolved"] else "-")
        print(f"{r['name'][:34]:34s} {r['psi']:4s} {r['e']:4.2f} {r['start'][:10]:10s} {r['t_end']:5.0f} "
              + " ".join(f"{c:>17s}" if i in (0, 3, 4) else f"{c:>15s}" for i, c in enumerate(cells))
              + f" {inf[0]:>15s} {inf[1]:>15s} {r['first']['X']:8.4f} {r['first']['slip']:8.4f}")


def combine_seeds(fits: list) -> tuple[float, float, int]:
    """Mean of the resolved tau of one observable over seeds; error max(formal, half the seed spread)."""
    v = [(f["tau"], f["tau_err"]) for f in fits if f["resolved"]]
    if not v:
        return math.nan, math.nan, 0
    t, s = np.array(v).T
    formal = float(math.sqrt((s ** 2).sum()) / len(t))
    return float(t.mean()), max(formal, float(0.5 * (t.max() - t.min()))), len(t)


def print_summary(rows):
    """Per (psi, e, start): per observable the seed mean of the resolved tau, their median, the theory's modes."""
    print("# summary per case and start: per observable the mean of the resolved fits over seeds (n = seeds resolved; "
          "err = max(formal, half the seed spread)); median over observables; plug: end slip > 0.4 (bulk shear "
          "1 - 2 slip < 0.2)")
    print(f"{'psi':4s} {'e':>4s} {'start':10s} {'state':7s} " + " ".join(f"{n:>14s}" for n in OBSERVABLES)
          + f" {'median':>7s} | {'tau_s cor':>9s} {'tau_s ric':>9s} {'med/cor':>7s} {'med/ric':>7s} "
          f"{'tau_a cor':>9s} {'tau_a ric':>9s} {'ACF dy':>6s}")
    keys = sorted({(r["psi"], r["e"], r["start"]) for r in rows}, key=lambda k: (k[0] != "pi/5", k[1], k[2]))
    out = []
    for key in keys:
        rs = [r for r in rows if (r["psi"], r["e"], r["start"]) == key]
        per = {n: combine_seeds([r["fits"][n] for r in rs]) for n in OBSERVABLES}
        good = [v[0] for v in per.values() if v[2]]
        med = float(np.median(good)) if good else math.nan
        th = rs[0]["theory"]
        g = lambda w, k: th[w][k] if th[w].get("ok") else math.nan  # noqa: E731
        plug = np.mean([r["fits"]["slip"]["q_end"] for r in rs]) > 0.4
        cells = " ".join(f"{v[0]:6.0f}+-{v[1]:<4.0f}{v[2]}" if v[2] else f"{'-':>14s}" for v in per.values())
        acf = np.mean([r["acf"] for r in rs])
        print(f"{key[0]:4s} {key[1]:4.2f} {key[2][:10]:10s} {'plug' if plug else 'sheared':7s} {cells} {med:7.0f} | "
              f"{g('corrected', 'tau_s'):9.0f} {g('richman', 'tau_s'):9.0f} {med / g('corrected', 'tau_s'):7.2f} "
              f"{med / g('richman', 'tau_s'):7.2f} {g('corrected', 'tau_a'):9.3g} {g('richman', 'tau_a'):9.3g} "
              f"{acf:6.0f}")
        out.append(dict(key=key, per=per, median=med, plug=bool(plug), theory=th))
    return out


def plot_tau(rows, path: Path):
    """tau against e per psi: DEM fits per observable (filled: sheared states, theory start; open red: linear /
    continuation / rest starts; grey: plugs, end slip > 0.4), the theory's slowest symmetric (solid) and
    antisymmetric (dashed) modes for both walls (where the grid carries the steady solution)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    marks = dict(T_mean="o", slip="s", X="^", tau_w="v", sigma_w="D")
    fig, axs = plt.subplots(1, 2, figsize=(14, 6.2), sharey=True)
    for ax, lab in zip(axs, ("pi/5", "pi/3")):
        rs = [r for r in rows if r["psi"] == lab]
        th = {}
        for r in rs:
            th.setdefault(r["e"], r["theory"])
        es = sorted(th)
        for wall, col in (("corrected", "k"), ("richman", "0.6")):
            for key, ls in (("tau_s", "-"), ("tau_a", "--")):
                ee = [e for e in es if th[e][wall].get("ok") and th[e][wall][key] > 0]
                ax.plot(ee, [th[e][wall][key] for e in ee], ls, color=col, lw=1.5,
                        label=f"theory {wall}, slowest {'symmetric' if key == 'tau_s' else 'antisymmetric'}")
        done = set()
        for r in rs:
            plug = r["fits"]["slip"]["q_end"] > 0.4
            kind = "plug" if plug else ("theory start" if r["start"].startswith("theory") else "other starts")
            for j, (n, mk) in enumerate(marks.items()):
                f = r["fits"][n]
                if not f["resolved"]:
                    continue
                style = {"theory start": dict(color=f"C{j}"), "other starts": dict(color="C3", mfc="none"),
                         "plug": dict(color="0.5", mfc="none")}[kind]
                lbl = f"DEM {n}" if kind == "theory start" else f"DEM {kind}"
                ax.errorbar(r["e"] + 0.005 * (j - 2), f["tau"], yerr=f["tau_err"], fmt=mk, ms=5, capsize=2,
                            label=None if lbl in done else lbl, **style)
                done.add(lbl)
        ax.set_yscale("log")
        ax.set_ylim(30, 3e5)
        ax.set_xlabel("e")
        ax.set_title(f"psi = {lab}: relaxation time of the slow mode (DEM fits, theory modes)")
        ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    axs[0].set_ylabel("tau (d/V)")
    save_figure(fig, path)


if __name__ == "__main__":
    main()
