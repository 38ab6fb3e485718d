"""Chapter-5 figures of the thesis computed from the theory alone (Figs. 5.3, 5.5-5.14).

Usage::

    python -m theory figures -o DIR [--only fig5_5 fig5_14] [--dpi 150]
    python -c 'import theory.figures as f; f.main(["-o", "/tmp/fig"])'

Every figure ``figN_M`` is written as ``DIR/figN_M.png`` plus ``DIR/figN_M.csv`` holding the plotted data
in long format (one row per point, a ``curve`` column naming the line). ``DIR/numbers.csv`` lists the
characteristic numbers (tau/sigma)_rlp, nu*, sigma*, and the extrema of the collisional stress ratio.

Parameters: steel preset (Section 5.1) for Figs. 5.3, 5.5-5.8, 5.11-5.14; frictionless preset
(e = 0.7, nu_s = 0.636) for Figs. 5.9-5.10. The thesis does not list the four normal stresses of
Figs. 5.5-5.10 except 10 Pa and 1e7 Pa; 10, 1e3, 1e5 and 1e7 Pa are used. The concentrations of
Fig. 5.11 and the stress ratios of Fig. 5.12 are likewise chosen around the named ones (0.595, nu*,
tan(phi), 0.26) and are listed in the legends and CSVs.
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from . import simple_shear as ss
from .io import atomic_write
from .materials import frictionless, steel_1mm

SIGMAS = (10.0, 1e3, 1e5, 1e7)                 # Pa, Figs. 5.5-5.10
STYLES = ("--", "-.", ":", "-")                # dashed = 10 Pa ... solid = 1e7 Pa (as the thesis's text)
GREY = "0.88"
DARK = "0.65"


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _write_csv(path: Path, rows: list[dict], comment: str = ""):
    """Write long-format rows (dicts with the same keys) to CSV atomically."""
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with atomic_write(path, newline="") as fh:
        if comment:
            for line in comment.strip().splitlines():
                fh.write(f"# {line}\n")
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, (float, np.floating)) else v) for k, v in r.items()})


def _rows(curve: str, **cols):
    n = len(next(iter(cols.values())))
    return [dict(curve=curve, **{k: float(np.asarray(v)[i]) for k, v in cols.items()}) for i in range(n)]


def _save(fig, out: Path, name: str, rows, comment):
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=fig.dpi)
    _write_csv(out / f"{name}.csv", rows, comment)
    _plt().close(fig)


def _sigma_label(s):
    return rf"$\sigma = 10^{{{int(round(np.log10(s)))}}}$ Pa"


def _split_dense(br):
    """Indices of the dense branch (above the concentration of maximum gdot) and of the dilute one."""
    i = int(np.nanargmax(br["gdot"]))
    return slice(i, None), slice(0, i + 1)


# ------------------------------------------------------------------------------------------ 5.3
def fig5_3(out, m=steel_1mm):
    """Phase diagram in the sigma-nu plane: nu_cs(sigma) (Eq. 5.20)."""
    plt = _plt()
    sig = np.geomspace(1e-2, 1e10, 600)
    ncs = ss.nu_cs(sig, m)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=130)
    ax.axvspan(0.58, m.nu_rlp, color=GREY, lw=0)
    ax.fill_betweenx(sig, m.nu_rlp, ncs, color=DARK, lw=0, alpha=0.6)
    ax.plot(ncs, sig, "k-", label=r"$\nu_{cs}$ (5.20)")
    ax.axvline(m.nu_rlp, color="k", ls=":", lw=0.8)
    ax.axvline(m.nu_s, color="k", ls="--", lw=0.8)
    ax.text(0.5 * (0.58 + m.nu_rlp), 1e2, "collisional", ha="center", fontsize=8)
    ax.text(0.6145, 1e-1, "no steady\nstate", fontsize=8, ha="center")
    ax.text(m.nu_rlp + 4e-4, 3e6, "collisional +\nquasi-static", fontsize=8, rotation=90)
    ax.set_yscale("log")
    ax.set_xlim(0.58, 0.625)
    ax.set_xlabel(r"$\nu$")
    ax.set_ylabel(r"$\sigma$ [Pa]")
    ax.set_title(r"Fig. 5.3: $\nu_{rlp}$ = %.3f (dotted), $\nu_s$ = %.3f (dashed)" % (m.nu_rlp, m.nu_s), fontsize=9)
    ax.legend(loc="center right", fontsize=8)
    _save(fig, out, "fig5_3", _rows("nu_cs", sigma_Pa=sig, nu_cs=ncs),
          "Fig. 5.3 phase diagram, steel preset: critical-state concentration nu_cs(sigma), Eq. 5.20")


# ------------------------------------------------------------------------------------------ 5.5 / 5.9
def _pressure_figure(out, name, m, title, xkey="gdot"):
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=130)
    rows = []
    rlp = ss.stress_ratio_rlp(m.e, m.nu_s, m.nu_rlp) if m.nu_rlp < m.nu_s else None
    xmin, xmax = (1e-4, 1e5) if xkey == "gdot" else (1e-6, 3.0)
    for s, ls in zip(SIGMAS, STYLES):
        br = ss.pressure_imposed_branch(s, m)
        dense, dil = _split_dense(br)
        lab = _sigma_label(s) if xkey == "gdot" else rf"$\sigma d/K = {s * m.d / m.K:.2g}$"
        for sl, lw, suffix in ((dense, 1.5, ""), (dil, 0.7, " (dilute branch)")):
            a.plot(br[xkey][sl], br["nu"][sl], "k", ls=ls, lw=lw, label=lab if not suffix else None)
            b.plot(br[xkey][sl], br["ratio"][sl], "k", ls=ls, lw=lw)
        rows += _rows(f"sigma={s:g}Pa", sigma_Pa=br["sigma"], sigma_dK=br["sigma"] * m.d / m.K, nu=br["nu"],
                      gdot_1_s=br["gdot"], I=br["I"], tau_over_sigma=br["ratio"], T_m2_s2=br["T"], f_r=br["f_r"])
    if m.nu_rlp < m.nu_s:
        a.axhspan(0, m.nu_rlp, color=GREY, lw=0, zorder=0)
        b.axhspan(rlp, 1, color=GREY, lw=0, zorder=0)
        b.axhline(m.tan_phi, color="k", lw=0.6, ls=(0, (1, 3)))
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xlim(xmin, xmax)
        ax.set_xlabel(r"$\dot\gamma$ [1/s]" if xkey == "gdot" else r"$I$")
    a.set_ylim(0.35 if m.nu_rlp < m.nu_s else 0.2, 0.64)
    b.set_ylim(*((0.2, 0.48) if m.nu_rlp < m.nu_s else (0.0, 0.8)))
    a.set_ylabel(r"$\nu$")
    b.set_ylabel(r"$\tau/\sigma$")
    a.legend(fontsize=8, loc="lower left")
    a.set_title(f"{title} (a)", fontsize=9)
    b.set_title(f"{title} (b); thin: dilute branch beyond max shear rate", fontsize=9)
    _save(fig, out, name, rows, f"{title}: pressure-imposed steady states, Eqs. 5.5, 5.31, 4.61; material {m.name}, e={m.e:.4f}")


def fig5_5(out):
    """Pressure-imposed flows of steel: nu and tau/sigma vs shear rate (Fig. 5.5)."""
    _pressure_figure(out, "fig5_5", steel_1mm, "Fig. 5.5 steel")


def fig5_8(out):
    """Pressure-imposed flows of steel vs inertial number (5.15) (Fig. 5.8)."""
    _pressure_figure(out, "fig5_8", steel_1mm, "Fig. 5.8 steel", xkey="I")


def fig5_9(out):
    """Frictionless spheres, e = 0.7, nu_s = 0.636, vs shear rate (Fig. 5.9)."""
    _pressure_figure(out, "fig5_9", frictionless, "Fig. 5.9 frictionless")


def fig5_10(out):
    """Frictionless spheres vs inertial number (Fig. 5.10)."""
    _pressure_figure(out, "fig5_10", frictionless, "Fig. 5.10 frictionless", xkey="I")


# ------------------------------------------------------------------------------------------ 5.6
def fig5_6(out, m=steel_1mm):
    """nu_cs vs sigma with the region nu* < nu < nu_cs, sigma > sigma* (Fig. 5.6)."""
    plt = _plt()
    sig = np.geomspace(1.0, 1e9, 600)
    ncs = ss.nu_cs(sig, m)
    ns = ss.nu_star(m.e, m.nu_s, m.tan_phi)
    sst = ss.sigma_star(m)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=130)
    sel = sig >= sst
    ax.fill_between(sig[sel], ns, ncs[sel], color=DARK, lw=0)
    ax.plot(sig, ncs, "k-", label=r"$\nu_{cs}$ (5.20)")
    ax.axhline(ns, color="k", ls="--", lw=0.8, label=rf"$\nu^*$ = {ns:.4f}")
    ax.axvline(sst, color="k", ls=":", lw=0.8, label=rf"$\sigma^*$ = {sst:.3g} Pa")
    ax.axhline(m.nu_rlp, color="0.4", ls="-.", lw=0.8, label=r"$\nu_{rlp}$")
    ax.axhline(m.nu_s, color="0.4", ls=(0, (5, 5)), lw=0.8, label=r"$\nu_s$")
    ax.set_xscale("log")
    ax.set_ylim(0.596, 0.62)
    ax.set_xlabel(r"$\sigma$ [Pa]")
    ax.set_ylabel(r"$\nu$")
    ax.set_title("Fig. 5.6: dark: non-monotonic tau/sigma(gdot)", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    rows = _rows("nu_cs", sigma_Pa=sig, nu=ncs) + [dict(curve="nu_star", sigma_Pa=float("nan"), nu=ns),
                                                   dict(curve="sigma_star", sigma_Pa=sst, nu=ns)]
    _save(fig, out, "fig5_6", rows, "Fig. 5.6: nu_cs(sigma) (5.20), nu* (5.25), sigma* (5.27); steel preset")


# ------------------------------------------------------------------------------------------ 5.7
def fig5_7(out, m=steel_1mm):
    """Fluidity gamma~ = gamma_1/t_m vs nu at the four sigma; imaginary above nu* (Fig. 5.7)."""
    plt = _plt()
    ns = ss.nu_star(m.e, m.nu_s, m.tan_phi)
    fig, ax = plt.subplots(figsize=(5.8, 4.2), dpi=130)
    rows = []
    for s, ls in zip(SIGMAS, STYLES):
        top = min(float(ss.nu_cs(s, m)), m.nu_s)
        nu = np.linspace(0.55, top, 1500, endpoint=False)[1:]
        fl = ss.fluidity(nu, s, m)
        g = fl["fluidity"]
        re = g.imag == 0
        mag = np.abs(g)
        ax.plot(nu[re], mag[re], "k", ls=ls, lw=1.4, label=_sigma_label(s))
        ax.plot(nu[~re], mag[~re], "r", ls=ls, lw=1.0)
        rows += _rows(f"sigma={s:g}Pa", nu=nu, fluidity_real_1_s=g.real, fluidity_imag_1_s=g.imag,
                      gamma1_real=fl["gamma1"].real, gamma1_imag=fl["gamma1"].imag, t_m_s=fl["t_m"])
    ax.axvspan(ns, m.nu_s, color=GREY, lw=0, zorder=0)
    ax.set_yscale("log")
    ax.set_xlim(0.55, m.nu_s)
    ax.set_xlabel(r"$\nu$")
    ax.set_ylabel(r"$|\tilde\gamma|$ [1/s]")
    ax.set_title(r"Fig. 5.7: black real, red imaginary fluidity (grey: $\nu>\nu^*$)", fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    _save(fig, out, "fig5_7", rows, "Fig. 5.7: fluidity gamma1/t_m (5.8a, 5.13), complex where nu > nu*; steel preset")


# ------------------------------------------------------------------------------------------ 5.11
def fig5_11(out, m=steel_1mm):
    """Concentration-imposed flows: tau/sigma and sigma vs shear rate (Eq. 5.29) (Fig. 5.11)."""
    plt = _plt()
    ns = ss.nu_star(m.e, m.nu_s, m.tan_phi)
    nus = [0.595, 0.600, 0.605, ns, 0.610, 0.615]
    styles = [":", "-.", "--", "-", (0, (5, 1)), (0, (3, 1, 1, 1))]
    gd = np.geomspace(1e-3, 1e4, 400)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=130)
    rows = []
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(nus)))
    for nu, ls, col in zip(nus, styles, colors):
        ci = ss.concentration_imposed(nu, gd, m)
        lab = rf"$\nu$ = {nu:.4f}" + (r" ($\nu^*$)" if nu == ns else "")
        col = "k" if nu == ns else col
        a.plot(gd, ci["ratio"], color=col, ls=ls, label=lab)
        b.plot(gd, ci["sigma"], color=col, ls=ls)
        rows += _rows(f"nu={nu:.6g}", nu=np.full_like(gd, nu), gdot_1_s=gd, sigma_Pa=ci["sigma"], tau_Pa=ci["tau"],
                      tau_over_sigma=ci["ratio"], f_r=ci["f_r"])
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xlabel(r"$\dot\gamma$ [1/s]")
    b.set_yscale("log")
    a.set_ylabel(r"$\tau/\sigma$")
    b.set_ylabel(r"$\sigma$ [Pa]")
    a.legend(fontsize=8)
    a.set_title("Fig. 5.11 (a) concentration-imposed", fontsize=9)
    b.set_title("Fig. 5.11 (b)", fontsize=9)
    _save(fig, out, "fig5_11", rows, "Fig. 5.11: concentration-imposed flows, Eqs. 5.5, 5.6, 5.29; steel preset")


# ------------------------------------------------------------------------------------------ 5.12 / 5.13
def fig5_12(out, m=steel_1mm):
    """Stress-ratio-imposed flows: nu and gdot vs sigma (Eqs. 5.30-5.33) (Fig. 5.12)."""
    plt = _plt()
    ns = ss.nu_star(m.e, m.nu_s, m.tan_phi)
    sst = ss.sigma_star(m)
    rlp = ss.stress_ratio_rlp(m.e, m.nu_s, m.nu_rlp)
    sig = np.geomspace(1.0, 1e9, 400)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=130)
    rows = []
    # tau/sigma = tan(phi): critical state (gdot = 0, nu = nu_cs) and nu = nu* for sigma > sigma*
    ncs = ss.nu_cs(sig, m)
    a.plot(sig, ncs, "k-", lw=1.6, label=rf"$\tau/\sigma=\tan\phi$ = {m.tan_phi}")
    s2 = sig[sig > sst]
    a.plot(s2, np.full_like(s2, ns), "k-", lw=1.6)
    from .kinetic import f0 as _f0
    F = ss._shear_functions(np.array([ns]), m)
    fr = ss._f_r_sigma(ns, s2, m, F)
    g2 = np.sqrt((s2 - m.K / m.d * _f0(ns, m.nu_rlp, m.nu_s, m.a)) / (m.rho_p * m.d ** 2 * F["f1"] * fr * F["f6"]))
    b.plot(s2, g2, "k-", lw=1.6, label=rf"$\tau/\sigma=\tan\phi$ ($\nu=\nu^*$)")
    rows += _rows("ratio=tan_phi,critical_state", sigma_Pa=sig, nu=ncs, gdot_1_s=np.zeros_like(sig))
    rows += _rows("ratio=tan_phi,nu_star", sigma_Pa=s2, nu=np.full_like(s2, ns), gdot_1_s=g2)
    for r, ls in ((0.25, "--"), (0.26, "-."), (0.28, ":"), (0.32, (0, (5, 1)))):
        sol = ss.stress_ratio_imposed(r, m)
        co = sol["coexistence"]
        lab = rf"$\tau/\sigma$ = {r}"
        if co["nu"].size:
            a.plot(co["sigma"], co["nu"], "k", ls=ls, label=lab)
            b.plot(co["sigma"], co["gdot"], "k", ls=ls, label=lab)
            lab = None
            rows += _rows(f"ratio={r},coexistence", sigma_Pa=co["sigma"], nu=co["nu"], gdot_1_s=co["gdot"])
        gdc = sol["collisional_gdot"](sig)
        for j, nuc in enumerate(sol["collisional_nu"]):
            a.plot(sig, np.full_like(sig, nuc), color="0.35", ls=ls, label=lab)
            b.plot(sig, gdc[j], color="0.35", ls=ls, label=lab)
            lab = None
            rows += _rows(f"ratio={r},collisional_{j}", sigma_Pa=sig, nu=np.full_like(sig, nuc), gdot_1_s=gdc[j])
    a.axhspan(0, m.nu_rlp, color=GREY, lw=0, zorder=0)
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xlim(1.0, 1e9)
        ax.set_xlabel(r"$\sigma$ [Pa]")
    b.set_yscale("log")
    b.set_ylim(1e-1, 1e7)
    a.set_ylim(0.58, 0.62)
    a.set_ylabel(r"$\nu$")
    b.set_ylabel(r"$\dot\gamma$ [1/s]")
    a.legend(fontsize=7, loc="lower right")
    a.set_title(rf"Fig. 5.12 (a) stress-ratio-imposed; $(\tau/\sigma)_{{rlp}}$ = {rlp:.3f}", fontsize=9)
    b.set_title("Fig. 5.12 (b); grey lines: collisional branch (5.32-5.33)", fontsize=9)
    _save(fig, out, "fig5_12", rows, "Fig. 5.12: stress-ratio-imposed flows, Eqs. 5.30-5.34; steel preset")


def fig5_13(out, m=steel_1mm, ratio=0.26):
    """tau/sigma = 0.26: nu and gdot vs sigma with points A, B and branches a, b, c (Fig. 5.13)."""
    plt = _plt()
    p = ss.stress_ratio_imposed_points(ratio, m)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=130)
    rows = []
    shown = p["sigma"] <= 1e9
    for key, col in (("branch_a", "tab:blue"), ("branch_b", "tab:green"), ("branch_c", "tab:red")):
        msk = p[key] & shown
        a.plot(p["sigma"][msk], p["nu"][msk], ".", ms=2, color=col, label=key.replace("_", " "))
        b.plot(p["sigma"][msk], p["gdot"][msk], ".", ms=2, color=col, label=key.replace("_", " "))
    lab = np.where(p["branch_a"], "a", np.where(p["branch_b"], "b", np.where(p["branch_c"], "c", "-")))
    for (nuA, sA, gA), nm in ((p["A"], "A"), (p["B"], "B")):
        a.plot(sA, nuA, "ko")
        a.annotate(nm, (sA, nuA), textcoords="offset points", xytext=(6, 4))
        b.plot(sA, gA, "ko")
        b.annotate(nm, (sA, gA), textcoords="offset points", xytext=(6, 4))
    for i in range(p["nu"].size):
        rows.append(dict(curve=f"ratio={ratio}", branch=str(lab[i]), sigma_Pa=float(p["sigma"][i]),
                         nu=float(p["nu"][i]), gdot_1_s=float(p["gdot"][i])))
    for nm in ("A", "B"):
        rows.append(dict(curve=f"point_{nm}", branch=nm, sigma_Pa=float(p[nm][1]), nu=float(p[nm][0]),
                         gdot_1_s=float(p[nm][2])))
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xlim(p["A"][1] / 3, 1e9)
        ax.set_xlabel(r"$\sigma$ [Pa]")
        ax.legend(fontsize=8, markerscale=4)
    b.set_yscale("log")
    b.set_ylim(p["B"][2] / 3, 3 * p["gdot"][shown].max())
    a.set_ylabel(r"$\nu$")
    b.set_ylabel(r"$\dot\gamma$ [1/s]")
    a.set_title(rf"Fig. 5.13 (a) $\tau/\sigma$ = {ratio}: A = min $\sigma$", fontsize=9)
    b.set_title(r"Fig. 5.13 (b): B = min $\dot\gamma$", fontsize=9)
    _save(fig, out, "fig5_13", rows, "Fig. 5.13: tau/sigma = 0.26, branches a, b, c between points A and B; steel preset")


# ------------------------------------------------------------------------------------------ 5.14
def fig5_14(out, m=steel_1mm):
    """Collisional stress ratio f2/(f1 f6^(1/2)) vs nu, extrema and three solutions (Eq. 5.32) (Fig. 5.14)."""
    plt = _plt()
    nu = np.linspace(0.005, m.nu_rlp, 1200)
    r = ss.stress_ratio_collisional(nu, m.e, m.nu_s)
    ext = ss.collisional_extrema(m.e, m.nu_s)
    mid = 0.5 * (ext["R_min"] + ext["R_max"])
    roots = ss.collisional_roots(mid, m.e, m.nu_s, m.nu_rlp)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=130)
    ax.plot(nu, r, "k-")
    ax.plot([ext["nu_min"], ext["nu_max"]], [ext["R_min"], ext["R_max"]], "ko", mfc="w")
    ax.annotate(f"min: nu = {ext['nu_min']:.3f}", (ext["nu_min"], ext["R_min"]), textcoords="offset points",
                xytext=(-20, -14), fontsize=8)
    ax.annotate(f"max: nu = {ext['nu_max']:.3f}", (ext["nu_max"], ext["R_max"]), textcoords="offset points",
                xytext=(-30, 8), fontsize=8)
    ax.axhline(mid, color="0.5", ls="--", lw=0.8)
    ax.plot(roots, np.full_like(roots, mid), "kx")
    ax.set_xlabel(r"$\nu$")
    ax.set_ylabel(r"$\tau/\sigma = f_2/(f_1 f_6^{1/2})$")
    ax.set_title(rf"Fig. 5.14: collisional regime, e = {m.e:.3f}, $\nu_s$ = {m.nu_s}", fontsize=9)
    rows = _rows("collisional", nu=nu, tau_over_sigma=r)
    rows += [dict(curve="minimum", nu=ext["nu_min"], tau_over_sigma=ext["R_min"]),
             dict(curve="maximum", nu=ext["nu_max"], tau_over_sigma=ext["R_max"])]
    rows += [dict(curve=f"root_{i}_of_ratio={mid:.6f}", nu=float(x), tau_over_sigma=mid) for i, x in enumerate(roots)]
    _save(fig, out, "fig5_14", rows, "Fig. 5.14: collisional stress ratio, Eq. 5.32 = 5.37; steel preset")


FIGURES = {"fig5_3": fig5_3, "fig5_5": fig5_5, "fig5_6": fig5_6, "fig5_7": fig5_7, "fig5_8": fig5_8,
           "fig5_9": fig5_9, "fig5_10": fig5_10, "fig5_11": fig5_11, "fig5_12": fig5_12,
           "fig5_13": fig5_13, "fig5_14": fig5_14}


def numbers(m=steel_1mm) -> dict:
    """Characteristic numbers of Section 5.2 for a material: (tau/sigma)_rlp, nu*, sigma*, extrema of (5.32)."""
    ext = ss.collisional_extrema(m.e, m.nu_s)
    return dict(material=m.name, e=m.e, tau_over_sigma_rlp=ss.stress_ratio_rlp(m.e, m.nu_s, m.nu_rlp),
                nu_star=ss.nu_star(m.e, m.nu_s, m.tan_phi), sigma_star_Pa=ss.sigma_star(m), **ext)


def main(argv=None) -> int:
    """CLI: draw the chapter-5 figures (PNG + CSV) into an output directory."""
    ap = argparse.ArgumentParser(prog="python -m theory figures", description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", required=True, help="output directory")
    ap.add_argument("--only", nargs="*", choices=sorted(FIGURES), help="subset of figures")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or list(FIGURES)
    for nm in names:
        FIGURES[nm](out)
        print(f"wrote {out / nm}.png and .csv")
    nb = numbers()
    _write_csv(out / "numbers.csv", [dict(quantity=k, value=v) for k, v in nb.items()],
               "Section 5.1-5.2 characteristic numbers, steel preset "
               "(published: tau/sigma_rlp 0.294, nu* 0.6074, extrema at nu 0.23 and 0.49)")
    print(", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in nb.items()))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
