"""Chapter-5 figures of homogeneous shear with our DEM (symbols, summary.csv) and the theory (lines).

Figures (drawn when the summary holds the points they need): ``fig5_16`` f1, f2 against nu at e = 0.7, mu = 0
with the thesis, Carnahan-Starling and Torquato g0; ``fig5_17`` L (Eq. 5.40 from the DEM, 5.4 theory);
``fig5_18`` T/(d gd)^2 and p/(rho_p d^2 gd^2) for every e (mu = 0); ``fig5_19`` the same at e = 0.7 with the
L = 1 variant; ``fig5_20`` tau/p; ``fig5_21_23`` (mu = 0.1) and ``fig5_24`` (mu = 0.5): T, p, tau/p and L with
e_eff (Eq. 3.45, e_t = 1). Theory lines are for rigid spheres (f_r = 1); the theory at each point's own k_n is
drawn as a small cross. DEM f1, f2, L are divided by f_r (see granpost.homogeneous); T and p are as measured.
Open symbols: not steady; stars: ordered (Q6 flag).

    python -m granpost.homogeneous_plots summary.csv -o FIGDIR
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from theory.packing import NU_RCP

__all__ = ["theory_lines", "plot_all", "fig65_points"]


def theory_lines(e: float, mu: float, g0: str = "thesis", L_one: bool = False) -> dict:
    """Rigid-sphere homogeneous-shear theory against nu: f1, f2, L (5.4), T = f6, p = f1 f6, tau/p (5.37)."""
    from lammps_inputs.homogeneous import _material, effective_e
    from theory import kinetic as kin

    ee = effective_e(e, mu)
    m = _material(ee, mu)
    top = min(m.nu_s, NU_RCP) if g0 != "carnahan_starling" else NU_RCP
    nu = np.linspace(0.01, top - 0.01, 400)
    fn = kin.functions(nu, ee, m.nu_s, g0=g0)
    L = np.ones_like(nu) if L_one else kin.correlation_length_shear(nu, ee)
    f6 = L * fn["f2"] / fn["f3"]
    return dict(nu=nu, f1=fn["f1"], f2=fn["f2"], L=L, T=f6, p=fn["f1"] * f6, ratio=fn["f2"] / (fn["f1"] * np.sqrt(f6)),
                e_eff=ee)


def fig65_points(csv_path, e: float = 0.7, mu: float = 0.0) -> dict:
    """Fig. 6.5's ratios (6.26, 6.27) from homogeneous points: sigma_yy/(rho_p T) and tau/(rho_p d T^1/2 gd).

    As measured (no f_r division, like the Couette slices); fixed-concentration points of one e and mu only.
    Errors: relative block errors of the two factors in quadrature (their positive covariance is ignored, so
    this is an upper bound). Returns arrays nu, nu_err, sigma_over_T(_err), tau_over_sqrtT_du_dy(_err), f_r,
    status (empty arrays when the summary has no such point)."""
    df = _read(csv_path)
    d = df[(df["mode"] == "nu") & np.isclose(df["e"], e) & np.isclose(df["mu"], mu)].sort_values("nu")
    T, Te = d["T"].to_numpy(float), d["T_err"].to_numpy(float)
    s, se = d["sigma_yy"].to_numpy(float), d["sigma_yy_err"].to_numpy(float)
    t, te = d["sigma_xy"].to_numpy(float), d["sigma_xy_err"].to_numpy(float)
    sig = s / T
    tau = t / (np.sqrt(T) * d["gamma_dot"].to_numpy(float))
    return dict(nu=d["nu"].to_numpy(float), nu_err=d["nu_err"].to_numpy(float), sigma_over_T=sig,
                sigma_over_T_err=sig * np.hypot(se / s, Te / T), tau_over_sqrtT_du_dy=tau,
                tau_over_sqrtT_du_dy_err=tau * np.hypot(te / t, 0.5 * Te / T), f_r=d["f_r"].to_numpy(float),
                status=d["status"].to_numpy(str))


def _read(csv_path) -> dict:
    import pandas as pd

    return pd.read_csv(csv_path)


def _symbols(ax, df, col, err=None, label=None, color=None, th_col=None):
    """DEM points: filled = steady, open = not steady, star = ordered; optional theory-at-k_n crosses."""
    for status, mk, fill in (("steady", "o", True), ("not_steady", "o", False), ("ordered", "*", True)):
        d = df[df["status"] == status]
        if len(d) == 0:
            continue
        yerr = d[err] if err and err in d else None
        ax.errorbar(d["nu"], d[col], yerr=yerr, fmt=mk, color=color, mfc=color if fill else "none", ms=6,
                    label=label if status == "steady" else None, capsize=2)
    if th_col is not None and th_col in df:
        ax.plot(df["nu"], df[th_col], "x", color=color, ms=5)


def _panel(ax, df, es, mu, key, col, err, ylabel, log=True, th_col=None, L_one_e=None):
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis")
    for k, e in enumerate(es):
        c = cmap(k / max(1, len(es) - 1) * 0.85)
        th = theory_lines(e, mu)
        lab = f"e = {e:g}" + (f" (e_eff {th['e_eff']:.3f})" if mu > 0 else "")
        ax.plot(th["nu"], th[key], "-", color=c)
        if L_one_e is not None and np.isclose(e, L_one_e):
            ax.plot(th["nu"], theory_lines(e, mu, L_one=True)[key], ":", color=c, label="L = 1")
        _symbols(ax, df[np.isclose(df["e"], e)], col, err, lab, c, th_col)
    ax.set_xlabel("nu")
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale("log")
    ax.legend(fontsize=7)


def _fig(path, panels):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8))
    for ax, fn in zip(np.atleast_1d(axs), panels):
        fn(ax)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig5_16(df, out):
    d = df[np.isclose(df["e"], 0.7) & (df["mu"] == 0)]
    if len(d) == 0:
        return

    def panel(key, err, ylabel):
        def draw(ax):
            for g0, ls in (("thesis", "-"), ("carnahan_starling", "-."), ("torquato", ":")):
                th = theory_lines(0.7, 0.0, g0)
                ax.plot(th["nu"], th[key], ls, color="k", label=g0)
            _symbols(ax, d, key, err, "DEM (f_r-corrected)", "C3")
            ax.set_yscale("log")
            ax.set_xlabel("nu")
            ax.set_ylabel(ylabel)
            ax.legend(fontsize=7)
        return draw

    _fig(out / "fig5_16.png", [panel("f1", "f1_err", "p/(rho_p T f_r)  [f1]"),
                               panel("f2", "f2_err", "tau/(rho_p d T^1/2 gd f_r)  [f2]")])


def _fig_pressure(dp, out):
    """Fixed sigma_yy d/K: nu and tau/sigma against I (Fig. 5.10's axes; Fig. 5.15 for glass-like spheres, with the
    thesis's line at sigma d/K = 1e-8 beside ours at the DEM's sigma d/K and e_eff)."""
    from lammps_inputs.homogeneous import _material, effective_e
    from theory.simple_shear import mu_I

    if len(dp) == 0:
        return
    for (e, mu), d in dp.groupby(["e", "mu"]):
        m = _material(effective_e(e, mu), mu)
        groups = sorted({float(f"{x:.2g}") for x in d["sigma_dK"]})

        def draw(ax, key):
            for k, s in enumerate(groups):
                c = f"C{k}"
                nu = np.linspace(0.02, m.nu_s * (1 - 1e-4), 600)
                th = mu_I(nu, s, m)
                ok = np.isfinite(th["I"]) & (th["I"] > 0)
                ax.plot(th["I"][ok], (nu if key == "nu" else th["ratio"])[ok], "-", color=c, label=f"sigma d/K = {s:g}")
                dd = d[np.isclose(d["sigma_dK"], s, rtol=0.2)]
                ax.plot(dd["I"], dd["nu"] if key == "nu" else dd["tau_over_sigma_yy"], "o", color=c)
            if glass_like:
                _fig5_15_line(ax, key)
            ax.set_xscale("log")
            ax.set_xlabel("I = gd d (rho_p nu/sigma)^1/2")
            ax.set_ylabel("nu" if key == "nu" else "tau/sigma")
            ax.legend(fontsize=7)

        glass_like = bool(np.isclose(e, 0.6) and np.isclose(mu, 0.5))
        name = "fig5_15_glass" if glass_like else f"pressure_e{e:g}_mu{mu:g}"
        _fig(out / f"{name}.png", [lambda ax: draw(ax, "nu"), lambda ax: draw(ax, "ratio")])


def _fig5_15_line(ax, key):
    """The thesis's Fig. 5.15 line: glass spheres (theory.materials.glass, e = 0.6 as given), sigma d/K = 1e-8."""
    from theory.materials import glass
    from theory.simple_shear import mu_I

    nu = np.linspace(0.3, glass.nu_s * (1 - 1e-4), 600)
    th = mu_I(nu, 1e-8, glass)
    ok = np.isfinite(th["I"]) & (th["I"] > 0)
    ax.plot(th["I"][ok], (nu if key == "nu" else th["ratio"])[ok], "k--", label="Fig. 5.15: glass, e = 0.6, 1e-8")


def _fig5_25(df, out):
    """sigma d/K against gd d (rho_p d/K)^(1/2) at fixed nu (points with >= 2 stiffnesses), theory (5.5a) lines."""
    from lammps_inputs.homogeneous import _material, effective_e
    from theory.simple_shear import concentration_imposed

    for (e, mu), d in df.groupby(["e", "mu"]):
        groups = [(nu, g) for nu, g in d.groupby(d["nu"].round(3)) if g["kn"].nunique() >= 2]
        if not groups:
            continue
        m = _material(effective_e(e, mu), mu)

        def draw(ax):
            x = np.geomspace(1e-4, 1.0, 200)
            for k, (nu, g) in enumerate(groups):
                c = f"C{k}"
                if nu < m.nu_s:
                    th = concentration_imposed(np.full_like(x, nu), x, m)        # K = d = rho_p = 1: sigma d/K
                    ax.plot(x, th["sigma"], "-", color=c)
                ax.plot(1 / np.sqrt(g["kn"]), g["p"] / g["kn"], "o", color=c, label=f"nu = {nu:g}")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("gd d (rho_p d/K)^1/2")
            ax.set_ylabel("p d/K")
            ax.legend(fontsize=7)

        _fig(out / f"fig5_25_e{e:g}_mu{mu:g}.png", [draw])


def plot_all(csv_path, outdir) -> list[Path]:
    """Every figure the summary supports, PNG, into outdir; returns the written paths."""
    df = _read(csv_path)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    if "mode" in df:
        _fig_pressure(df[df["mode"] == "pressure"], out)
        df = df[df["mode"] == "nu"]
    _fig5_16(df, out)
    _fig5_25(df, out)
    for mu, name in ((0.0, "mu0"), (0.1, "fig5_21_23"), (0.5, "fig5_24")):
        d = df[np.isclose(df["mu"], mu)]
        if len(d) == 0:
            continue
        es = sorted(d["e"].unique())
        panels = [lambda ax, d=d, es=es, mu=mu: _panel(ax, d, es, mu, "T", "T", "T_err", "T/(d gd)^2", th_col="T_th"),
                  lambda ax, d=d, es=es, mu=mu: _panel(ax, d, es, mu, "p", "p", "p_err", "p/(rho_p d^2 gd^2)",
                                                       th_col="p_th"),
                  lambda ax, d=d, es=es, mu=mu: _panel(ax, d, es, mu, "ratio", "tau_over_p", "tau_over_p_err",
                                                       "tau/p", log=False, th_col="tau_over_p_th", L_one_e=0.7),
                  lambda ax, d=d, es=es, mu=mu: _panel(ax, d, es, mu, "L", "L", "L_err", "L/d (5.40 / 5.4)",
                                                       log=True)]
        if mu == 0:
            _fig(out / "fig5_18.png", panels[:2])
            _fig(out / "fig5_20.png", panels[2:3])
            _fig(out / "fig5_17.png", panels[3:4])
            e07 = d[np.isclose(d["e"], 0.7)]
            if len(e07):
                _fig(out / "fig5_19.png", [
                    lambda ax: _panel(ax, e07, [0.7], 0.0, "T", "T", "T_err", "T/(d gd)^2", L_one_e=0.7),
                    lambda ax: _panel(ax, e07, [0.7], 0.0, "p", "p", "p_err", "p/(rho_p d^2 gd^2)", L_one_e=0.7)])
        else:
            _fig(out / f"{name}.png", panels)
    return sorted(out.glob("*.png"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m granpost.homogeneous_plots")
    ap.add_argument("summary")
    ap.add_argument("-o", required=True)
    a = ap.parse_args(argv)
    for p in plot_all(a.summary, a.o):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
