"""Fig. 6.5 with the homogeneous-shear DEM beside the Couette slices: does the bulk rheology of the Couette core
match homogeneous shear at the same nu?

For every Couette slice of the e = 0.7 cases of a chapter6.h5 (granpost.chapter6) the homogeneous points of a
summary.csv (granpost.homogeneous, fixed concentration, mu = 0, same e) are interpolated to the slice's nu
(log-linear between the neighbouring points, their errors likewise) and compared with the slice's sigma/T (6.26)
and tau/(T^1/2 u') (6.27); f1, f2 of the theory (rigid, thesis g0) are printed beside. The baseline is the
theory line (f_r = 1): both DEMs are compared with it and with each other. Writes fig6_5 with both sets.

    python -m benchmarks.homogeneous_fig65 CHAPTER6_H5 SUMMARY_CSV [-o FIG.png] [--e 0.7]
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def interpolate_log(x, xs, ys, es):
    """log-linear interpolation of ys(xs) and of its relative error at x (nan outside the range of xs)."""
    o = np.argsort(xs)
    xs, ly, le = xs[o], np.log(ys[o]), es[o] / ys[o]
    inside = (x >= xs[0]) & (x <= xs[-1])
    y = np.where(inside, np.exp(np.interp(x, xs, ly)), np.nan)
    return y, y * np.interp(x, xs, le)


def compare(cases: dict, summary, e: float) -> list[dict]:
    """One row per Couette slice (both psi): slice ratios, the homogeneous values at its nu, the theory."""
    from granpost.chapter6 import PI3, PI5, _psi_name, find
    from granpost.homogeneous_plots import fig65_points
    from theory import kinetic

    h = fig65_points(summary, e)
    ok = h["status"] == "steady"
    rows = []
    for psi in (PI5, PI3):
        c = find(cases, e, psi)
        if c is None or "profile" not in c or "fig65_nu" not in c["profile"]:
            continue
        p = c["profile"]
        nu = np.asarray(p["fig65_nu"], float)
        th = kinetic.functions(nu, e, g0="thesis")
        for k, f in (("sigma_over_T", "f1"), ("tau_over_sqrtT_du_dy", "f2")):
            hv, he = interpolate_log(nu, h["nu"][ok], h[k][ok], h[k + "_err"][ok])
            v, ev = np.asarray(p["fig65_" + k], float), np.asarray(p["fig65_" + k + "_err"], float)
            for i in range(len(nu)):
                rows.append(dict(psi=_psi_name(psi), status=c["status"], quantity=k, nu=nu[i], slice=v[i],
                                 slice_err=ev[i], homog=hv[i], homog_err=he[i], theory=th[f][i]))
    return rows


def main(argv=None) -> int:
    from granpost.chapter6 import fig6_5, load

    ap = argparse.ArgumentParser()
    ap.add_argument("h5")
    ap.add_argument("summary")
    ap.add_argument("-o", default=None)
    ap.add_argument("--e", type=float, default=0.7)
    a = ap.parse_args(argv)
    cases = load(a.h5)
    rows = compare(cases, a.summary, a.e)
    print(f"Fig. 6.5, e = {a.e:g}: Couette slices (chapter6.h5) against homogeneous shear at the same nu "
          "(summary.csv, log-interpolated) and the rigid theory (thesis g0)")
    print("psi   status      quantity              nu     slice +- err      homog +- err     slice/homog  "
          "slice/theory homog/theory")
    for r in rows:
        rel = r["slice"] / r["homog"]
        rel_e = rel * np.hypot(r["slice_err"] / r["slice"], r["homog_err"] / r["homog"])
        print(f"{r['psi']:5s} {r['status']:11s} {r['quantity']:21s} {r['nu']:.3f}  {r['slice']:7.4g} +- "
              f"{r['slice_err']:.2g}  {r['homog']:7.4g} +- {r['homog_err']:.2g}  {rel:6.3f} +- {rel_e:.3f}  "
              f"{r['slice'] / r['theory']:6.3f}     {r['homog'] / r['theory']:6.3f}")
    for q in ("sigma_over_T", "tau_over_sqrtT_du_dy"):
        sel = [r for r in rows if r["quantity"] == q and np.isfinite(r["homog"])]
        if not sel:
            continue
        rel = np.array([r["slice"] / r["homog"] for r in sel])
        w = 1 / (rel ** 2 * np.array([(r["slice_err"] / r["slice"]) ** 2 + (r["homog_err"] / r["homog"]) ** 2
                                      for r in sel]))
        m = np.sum(w * rel) / np.sum(w)
        chi2 = np.sum(w * (rel - m) ** 2) / max(1, len(sel) - 1)
        print(f"{q}: {len(sel)} slices in the homogeneous nu range, weighted mean slice/homog = {m:.3f} +- "
              f"{np.sqrt(1 / np.sum(w)):.3f} (reduced chi2 about it {chi2:.2f})")
    if a.o:
        print(f"# figure: {fig6_5(cases, a.o, e=a.e, homogeneous=a.summary)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
