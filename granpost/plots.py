"""The thesis's Ch. 6 figures from our own runs.

``python -m granpost.plots case CASE_DIR -o profiles.png``
    nu, u, T against y: DEM with error bars, each theory wall model as lines (solid: scene nu_bar,
    dashed: mean nu of the DEM profile); a solution that did not converge is listed as
    "no steady solution: <message>" (Figs. 6.6, 6.8, 6.9, 6.10).
``python -m granpost.plots across compare.json... -o FIGDIR --fit fit.json``
    stress_ratio.png (Fig. 6.12), slip_velocity.png (Fig. 6.7a), slip_correction.png (Fig. 6.7b: our fit of
    exp(a - b e) with its 1-sigma band beside the thesis's a = 7.3, b = 8.6), collapse_f1_f2.png (Fig. 6.5,
    sigma/T and tau/(T^(1/2) u') against nu with theory f1, f2 from theory.kinetic) and
    temperature_time.png (Fig. 6.3, mean temperature against time, about the global and the local mean velocity).
The thesis-layout figures (fig6_3 ... fig6_12) are :mod:`granpost.chapter6`.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
from pathlib import Path

import numpy as np

from granpost import compare as C
from lammps_inputs.timeseries import read_timeseries
from theory.profiles import read_profile

WALL_COLORS = {"richman": "tab:red", "corrected": "tab:green", "neutral": "tab:blue"}
SRC_STYLE = {"scene": "-", "dem": "--"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _psi_text(c: dict) -> str:
    lab = c.get("psi_label")
    return f"psi={lab}" if lab else f"psi={c['psi']:.4g}"


def no_solution_lines(cmp: dict) -> list[str]:
    """'no steady solution: <message>' for each theory solution that did not converge."""
    return [f"{t['wall']} (nu_bar from {t['nu_bar_source']}): no steady solution: {t['message']}"
            for t in cmp["theory"].values() if not t["converged"]]


# ------------------------------------------------------------------------------------------------
def plot_case(case_dir, out, cmp: dict | None = None, *, dem_path=None, theory_paths=None):
    """nu, u, T profiles of one case: DEM (error bars) against every theory solution.

    The workflow passes the declared files (``cmp``, ``dem_path``, ``theory_paths``); without them the case
    folder's ``compare.json``, ``profiles.h5`` and ``theory_*.h5`` are read."""
    plt = _plt()
    case_dir = Path(case_dir)
    if cmp is None:
        cmp = json.loads((case_dir / "compare.json").read_text())
    dem = read_profile(dem_path or case_dir / "profiles.h5")
    theory = C.theory_files(case_dir) if theory_paths is None else C.theory_files_from(theory_paths)
    m = C.gap_mask(dem, cmp["H"])
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.8), sharey=True)
    labels = {"nu": r"$\nu$", "u": r"$u/V$", "T": r"$T/V^2$"}
    y = np.asarray(dem["y"], float)[m]
    for ax, f in zip(axes, C.FIELDS):
        err = dem.errors.get(f)
        ax.errorbar(np.asarray(dem[f])[m], y, xerr=None if err is None else np.asarray(err)[m], fmt="o",
                    ms=4, color="k", mfc="none", capsize=2, label=f"DEM ({cmp['status']})")
        for tf in theory:
            t = cmp["theory"].get(tf.label)
            if t is None or not t["converged"]:
                continue
            p = read_profile(tf.path)
            ax.plot(p[f], p["y"], SRC_STYLE[tf.nu_bar_source], color=WALL_COLORS.get(tf.wall, "tab:gray"),
                    label=f"{tf.wall}, nu_bar={t['nu_bar']:.3f} ({tf.nu_bar_source})")
        ax.set_xlabel(labels[f])
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"$y/d$")
    axes[0].axvline(0.49, color="0.6", ls=":", lw=1)
    drift = cmp["dem"].get("x_momentum_drift_significant") is True
    fig.suptitle(f"{cmp['case']}: e={cmp['e']:g}, {_psi_text(cmp)}, H={cmp['H']:g}, DEM {cmp['status']}"
                 + (" (x-momentum still drifting in the production window)" if drift else ""))
    handles, labs = axes[-1].get_legend_handles_labels()
    bad = no_solution_lines(cmp)
    fig.tight_layout(rect=(0, 0.1 + 0.03 * len(bad), 1, 1))
    fig.legend(handles, labs, loc="lower center", ncol=4, fontsize=7, frameon=False,
               bbox_to_anchor=(0.5, 0.03 * len(bad)))
    if bad:
        txt = "\n".join(textwrap.shorten(b, 170) for b in bad)
        fig.text(0.01, 0.005, txt, fontsize=7, color="tab:red", va="bottom")
    _save(fig, out)


def _save(fig, out):
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    _plt().close(fig)


def _by_psi(cmps):
    g: dict[float, list[dict]] = {}
    for c in cmps:
        g.setdefault(round(c["psi"], 9), []).append(c)
    return {k: sorted(v, key=lambda c: c["e"]) for k, v in sorted(g.items())}


def _theory_vs_e(ax, cs, key, marker_psi):
    """Theory values of ``key`` against e, one marker series per wall model and nu_bar source."""
    series: dict[tuple, list] = {}
    for c in cs:
        for t in c["theory"].values():
            series.setdefault((t["wall"], t["nu_bar_source"]), []).append(
                (c["e"], t.get(key, float("nan")) if t["converged"] else float("nan")))
    for (wall, src), pts in sorted(series.items()):
        pts = np.array(pts, float)
        ok = np.isfinite(pts[:, 1])
        ax.plot(pts[ok, 0], pts[ok, 1], marker_psi, ls=SRC_STYLE[src], color=WALL_COLORS.get(wall, "tab:gray"),
                mfc="none" if src == "dem" else None, alpha=0.8, label=f"theory {wall} ({src} nu_bar)")
        if np.any(~ok):
            ax.plot(pts[~ok, 0], np.zeros(np.sum(~ok)), "x", color=WALL_COLORS.get(wall, "tab:gray"),
                    label=f"theory {wall} ({src}): no steady solution")


def plot_vs_e(cmps, out, dem_key, theory_key, ylabel, title):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    markers = ["s", "D", "^", "v", "o"]
    for i, (psi, cs) in enumerate(_by_psi(cmps).items()):
        e = [c["e"] for c in cs]
        v = [c["dem"][dem_key] for c in cs]
        ev = [c["dem"].get(dem_key + "_err", float("nan")) for c in cs]
        ax.errorbar(e, v, yerr=np.nan_to_num(ev), fmt="o", color="k", mfc="k" if i == 0 else "none",
                    capsize=3, label=f"DEM {_psi_text(cs[0])}")
        _theory_vs_e(ax, cs, theory_key, markers[i % len(markers)])
    ax.set_xlabel("e")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    _save(fig, out)


def plot_slip_correction(cmps, fits: dict, out, thesis_a=7.3, thesis_b=8.6):
    """Fig. 6.7b: R = u_w sigma/(T_0^(1/2) tau h) against e, our fit exp(a - b e) +- 1 sigma, the thesis's."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ee = np.linspace(min(c["e"] for c in cmps) - 0.05, max(c["e"] for c in cmps) + 0.05, 200)
    colors = ["tab:purple", "tab:orange", "tab:cyan", "tab:olive"]
    for i, (psi, cs) in enumerate(_by_psi(cmps).items()):
        col = colors[i % len(colors)]
        e = np.array([c["e"] for c in cs])
        R = np.array([c["dem"]["slip_ratio"] for c in cs], float)
        Re = np.array([c["dem"]["slip_ratio_err"] for c in cs], float)
        steady = np.array([c["status"] in C.STEADY for c in cs])
        ax.errorbar(e[steady], R[steady], yerr=np.nan_to_num(Re[steady]), fmt="o", color=col, capsize=3,
                    label=f"DEM {_psi_text(cs[0])}")
        if np.any(~steady):
            ax.errorbar(e[~steady], R[~steady], yerr=np.nan_to_num(Re[~steady]), fmt="o", mfc="none", color=col,
                        capsize=3, label=f"DEM {_psi_text(cs[0])}, not steady (not fitted)")
        fit = fits.get(f"{psi:.6f}")
        if fit and math.isfinite(fit["a"]):
            use_scaled = not fit.get("weighted", False)
            mid, lo, hi = C.fit_band(fit, ee, use_scaled=use_scaled)
            cov = np.asarray(fit["cov_scaled" if use_scaled else "cov"])
            sa, sb = math.sqrt(max(cov[0, 0], 0)), math.sqrt(max(cov[1, 1], 0))
            ax.plot(ee, mid, "-", color=col,
                    label=f"fit exp(a - b e): a={fit['a']:.2f}+-{sa:.2f}, b={fit['b']:.2f}+-{sb:.2f} (n={fit['n']})")
            ax.fill_between(ee, lo, hi, color=col, alpha=0.2)
        elif fit:
            ax.text(0.02, 0.02 + 0.05 * i, f"{_psi_text(cs[0])}: no fit ({fit.get('message')})",
                    transform=ax.transAxes, fontsize=7)
    ax.plot(ee, np.exp(thesis_a - thesis_b * ee), "k--", label=f"thesis (6.29): a={thesis_a}, b={thesis_b}")
    ax.set_yscale("log")
    ax.set_xlabel("e")
    ax.set_ylabel(r"$u_w\sigma/(T_0^{1/2}\tau h)$")
    ax.set_title("slip correction (thesis Fig. 6.7b)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    _save(fig, out)


def local_f1_f2(dem, H=None):
    """Per slice: nu, sigma_yy/T, sigma_xy/(T^(1/2) du/dy) and their standard errors (Eqs. 6.26-6.27).

    If the coarse-graining stored these ratios itself (``/extra/fig65``, with errors from reblocking the
    ratio time series, which accounts for the correlation of numerator and denominator) they are used;
    otherwise they are formed from the profile fields with independent-error propagation.
    """
    f65 = dem.extra.get("fig65", {})
    if {"nu", "sigma_over_T", "tau_over_sqrtT_du_dy"} <= set(f65):
        g = lambda k: np.asarray(f65[k], float)  # noqa: E731
        z = np.zeros_like(g("nu"))
        return dict(nu=g("nu"), f1=g("sigma_over_T"), f1_err=g("sigma_over_T_err") if "sigma_over_T_err" in f65 else z,
                    f2=g("tau_over_sqrtT_du_dy"),
                    f2_err=g("tau_over_sqrtT_du_dy_err") if "tau_over_sqrtT_du_dy_err" in f65 else z)
    m = C.gap_mask(dem, H)
    nu = np.asarray(dem["nu"], float)[m]
    T = np.asarray(dem["T"], float)[m]
    s = np.asarray(dem["sigma_yy"], float)[m]
    tau = np.asarray(dem["sigma_xy"], float)[m]
    y = np.asarray(dem["y"], float)[m]
    du = np.asarray(dem["du_dy"], float)[m] if "du_dy" in dem.fields else np.gradient(np.asarray(dem["u"], float)[m], y)

    def err(name, n):
        e = dem.errors.get(name)
        return np.asarray(e, float)[m] if e is not None else np.zeros(n)

    n = nu.size
    eT, es, et = err("T", n), err("sigma_yy", n), err("sigma_xy", n)
    edu = err("du_dy", n)
    with np.errstate(divide="ignore", invalid="ignore"):
        f1 = s / T
        f2 = tau / (np.sqrt(T) * du)
        e1 = np.abs(f1) * np.sqrt((es / s) ** 2 + (eT / T) ** 2)
        e2 = np.abs(f2) * np.sqrt((et / tau) ** 2 + (0.5 * eT / T) ** 2 + (edu / du) ** 2)
    return dict(nu=nu, f1=f1, f1_err=e1, f2=f2, f2_err=e2, du_dy=du)


def plot_collapse(cmps, out, g0="thesis"):
    """Fig. 6.5: sigma/T and tau/(T^(1/2) u') against nu (DEM slices) with theory f1, f2 at each e."""
    from theory import kinetic

    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    es = sorted({c["e"] for c in cmps})
    cmap = plt.get_cmap("viridis")
    markers = ["s", "D", "^", "v"]
    psis = list(_by_psi(cmps))
    nu_max, nu_min = 0.05, 0.6
    for c in cmps:
        dem = read_profile(Path(c["case_dir"]) / "profiles.h5")
        d = local_f1_f2(dem, c["H"])
        col = cmap(es.index(c["e"]) / max(len(es) - 1, 1))
        mk = markers[psis.index(round(c["psi"], 9)) % len(markers)]
        # u' ~ 0 (plug or noisy mid-gap slices) makes tau/(T^1/2 u') meaningless: keep |rel. error| < 50 %
        ok1 = np.isfinite(d["f1"])
        ok2 = np.isfinite(d["f2"]) & (np.abs(d["f2_err"]) < 0.5 * np.abs(d["f2"]))
        lab = f"DEM e={c['e']:g}, {_psi_text(c)}"
        a1.errorbar(d["nu"][ok1], d["f1"][ok1], yerr=np.nan_to_num(d["f1_err"][ok1]), fmt=mk, ms=4, mfc="none",
                    color=col, capsize=2, label=lab)
        a2.errorbar(d["nu"][ok2], d["f2"][ok2], yerr=np.nan_to_num(d["f2_err"][ok2]), fmt=mk, ms=4, mfc="none",
                    color=col, capsize=2, label=lab)
        if np.any(ok1):
            nu_max = max(nu_max, float(np.nanmax(d["nu"][ok1])))
            nu_min = min(nu_min, float(np.nanmin(d["nu"][ok1])))
    nn = np.linspace(max(0.01, min(nu_min, nu_max) - 0.15), min(0.62, nu_max + 0.03), 300)
    for e in es:
        k = kinetic.functions(nn, e, g0=g0)
        col = cmap(es.index(e) / max(len(es) - 1, 1))
        a1.plot(nn, k["f1"], "-", color=col, label=f"theory f1 (4.46), e={e:g}")
        a2.plot(nn, k["f2"], "-", color=col, label=f"theory f2 (4.47), e={e:g}")
    for ax, yl in ((a1, r"$\sigma/T$"), (a2, r"$\tau/(T^{1/2}u')$")):
        ax.set_yscale("log")
        ax.set_xlabel(r"$\nu$")
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    fig.suptitle(f"collapse on the kinetic functions (thesis Fig. 6.5), g0={g0}")
    _save(fig, out)


def plot_temperature_time(cmps, out):
    """Fig. 6.3: space-averaged temperature against time, one panel per psi, log-log, Haff slope -2."""
    plt = _plt()
    groups = _by_psi(cmps)
    fig, axes = plt.subplots(1, len(groups), figsize=(6.2 * len(groups), 4.8), squeeze=False)
    for ax, (psi, cs) in zip(axes[0], groups.items()):
        tmax = 0.0
        for c in cs:
            f = Path(c["case_dir"]) / "run" / "timeseries.csv"
            if not f.exists():
                continue
            ts = read_timeseries(f)
            if "t" not in ts or "T_mean" not in ts:
                continue
            ok = (ts["t"] > 0) & (ts["T_mean"] > 0)
            line, = ax.plot(ts["t"][ok], ts["T_mean"][ok], "--", lw=1, label=f"e={c['e']:g} ({c['status']})")
            if "T_global" in ts:  # about the global mean velocity: the thesis's T-bar (granpost.chapter6.fig6_3)
                okg = (ts["t"] > 0) & (ts["T_global"] > 0)
                ax.plot(ts["t"][okg], ts["T_global"][okg], "-", lw=1, color=line.get_color())
            if ok.any():
                tmax = max(tmax, float(ts["t"][ok].max()))
                if c["status"] == "haff_cooling":
                    t = ts["t"][ok]
                    T = ts["T_mean"][ok]
                    tt = np.geomspace(max(t[len(t) // 2], 1.0), t[-1], 20)
                    ax.plot(tt, T[-1] * (tt / t[-1]) ** -2.0, "k:", lw=1, label="Haff's law slope -2")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$tV/d$")
        ax.set_ylabel(r"$\bar T/V^2$")
        ax.set_title(f"{_psi_text(cs[0])} (thesis Fig. 6.3): solid about the global mean velocity (thesis), "
                     "dashed about the local one", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    _save(fig, out)


def plot_across(cmps, outdir, fit_out=None, thesis_a=7.3, thesis_b=8.6, g0="thesis") -> dict:
    outdir = Path(outdir)
    fits = C.fit_slip_correction(cmps)
    fits_doc = {"thesis": {"a": thesis_a, "b": thesis_b},
                "method": "weighted least squares on ln R = a - b e, weights 1/(R_err/R)^2, steady cases only",
                "fits": fits}
    if fit_out:
        C._dump(fits_doc, fit_out)
    plot_vs_e(cmps, outdir / "stress_ratio.png", "tau_over_sigma", "tau_over_sigma", r"$\tau/\sigma$",
              "stress ratio (thesis Fig. 6.12)")
    plot_vs_e(cmps, outdir / "slip_velocity.png", "u_w", "u_w", r"$u_w/V$", "slip velocity (thesis Fig. 6.7a)")
    plot_slip_correction(cmps, fits, outdir / "slip_correction.png", thesis_a, thesis_b)
    plot_collapse(cmps, outdir / "collapse_f1_f2.png", g0=g0)
    plot_temperature_time(cmps, outdir / "temperature_time.png")
    return fits_doc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m granpost.plots", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("case", help="profiles of one case")
    a.add_argument("case_dir", help="case folder (its files are read where no explicit input is given)")
    a.add_argument("-o", "--output", required=True)
    a.add_argument("--compare", help="compare.json of the case")
    a.add_argument("--dem", help="profiles.h5 of the case")
    a.add_argument("--theory", nargs="*", help="theory_<label>.h5 files to draw (default: the folder's)")
    b = sub.add_parser("across", help="figures across cases from compare.json files")
    b.add_argument("inputs", nargs="+")
    b.add_argument("-o", "--outdir", required=True)
    b.add_argument("--fit", help="write the slip-correction fit (JSON) here")
    b.add_argument("--thesis-a", type=float, default=7.3)
    b.add_argument("--thesis-b", type=float, default=8.6)
    b.add_argument("--g0", default="thesis")
    args = ap.parse_args(argv)
    if args.cmd == "case":
        cmp = json.loads(Path(args.compare).read_text()) if args.compare else None
        plot_case(args.case_dir, args.output, cmp, dem_path=args.dem, theory_paths=args.theory)
    else:
        cmps = [json.loads(Path(f).read_text()) for f in args.inputs]
        plot_across(cmps, args.outdir, args.fit, args.thesis_a, args.thesis_b, g0=args.g0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
