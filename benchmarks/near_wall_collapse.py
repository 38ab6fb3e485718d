"""Issue 14, question 2: why the near-wall slices of Fig. 6.5 sit above f1, and which definition collapses them.

    ./run python benchmarks/near_wall_collapse.py RUN_DIR [RUN_DIR ...] [--thickness 1 0.5 0.25]

RUN_DIR: a finished lammps_inputs run folder with production dumps (atoms + contacts).  Each run is
coarse-grained by granpost.profile.profile_run at slice thicknesses 1, 0.5, 0.25 d (same frames; block errors
from granpost).  The kinetic theory's normal stress is sigma = rho_p f1(nu, e) T (f1 = nu + 2(1+e) nu^2 g0,
theory.kinetic.functions, thesis 4.46), rho_p = 1.  Per slice printed:

* nu, T, the anisotropy T_xx/T, T_yy/T, T_zz/T;
* ``s/T``  = sigma/(rho_p T f1(nu)), sigma the gap mean of sigma_yy (Fig. 6.5's definition; 1 = collapse);
  its error is the block error of T (sigma's is common to all slices);
* ``sl/s`` = the slice's own sigma_yy over the gap mean (momentum balance: 1 in a steady gap);
* ``s/Tyy`` = sigma/(rho_p T_yy f1(nu)) (the normal-stress temperature T_yy instead of T);
* ``coll`` = (sigma_yy - rho_p nu T_yy)/(rho_p 2(1+e) nu^2 g0 T): the collisional part alone against the theory's
  (the kinetic part sigma_kin_yy = rho_p nu T_yy holds identically in the coarse-graining);
* for the 1-d slices, ``<f1>`` = the mass-weighted mean of f1(nu) T over the 0.25-d sub-slices divided by the
  1-d slice's T and f1(nu): the bias of evaluating f1 at a slice-averaged nu across a steep nu gradient
  (gradient averaging; 1 = no bias), and ``s/<f1>T`` = s/T divided by it (the collapse with the sub-slice f1).
* ``wall`` = the part of the slice's collisional stress carried by flowing-glued contacts (Babic line kernel
  along their branch, as granpost), over sigma; ``ff`` = (sigma - rho_p nu T_yy - wall part)/(2(1+e) nu^2 g0 T):
  the flow-flow collisional stress alone against the theory's (1-d slices only).
The baseline is the gap centre (slices away from the walls), where the collapse holds; near-wall rows are
compared with it.

After each run, the collapse test per definition (1-d wall slices): each definition's wall-slice value over its
own gap-centre value, minus 1 (0 = the wall slice sits on the centre's curve), with its error: Fig. 6.5's
``s/T``, ``s/Tyy``, the gradient-averaged ``s/<f1>T`` and the flow-flow collisional ``ff`` (against the centre's
``coll``); the Knudsen number ``Kn = lambda/d`` of the wall slice, lambda = 1/(6 sqrt2 nu g0) the Enskog mean free
path (a Knudsen layer is a few lambda thick); and the pocket test: the wall slice's nu, T and ``s/T`` from the
dumps (sphere-slab kernel, per frame) with all flowing spheres and with the spheres trapped in the pockets (centre
below y = 0 / above y = H) left out.  At the end, the RMS deviation of every definition over all wall slices.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from granpost.blocking import reblock
from granpost.dumpio import numbered_files
from granpost.fields import CouetteTrajectory
from granpost.kernels import segment_weights
from granpost.profile import profile_run
from lammps_inputs.formats import TYPE_FLOW
from theory.kinetic import functions
from benchmarks._figures import save_figure


def slice_ratios(F: dict, e: float) -> dict:
    """Per-slice normal stress against rho_p f1 T (thesis 4.46 with sigma = rho_p f1 T), three temperature choices."""
    nu, T, Tyy = F["nu"], F["T"], F["T_yy"]
    k = functions(np.clip(nu, 1e-6, 0.6), e)
    f1, g0 = k["f1"], k["g0"]
    s = float(np.mean(F["sigma_yy"]))
    return dict(nu=nu, T=T, ax=F["T_xx"] / T, ay=Tyy / T, az=F["T_zz"] / T, sT=s / (T * f1), sTyy=s / (Tyy * f1),
                sl=F["sigma_yy"] / s,
                coll=(s - nu * Tyy) / (2.0 * (1.0 + e) * nu ** 2 * g0 * T), f1=f1, y=F["y"])


def wall_contact_stress(run: Path, H: float, n: int) -> np.ndarray:
    """Per slice, time-averaged collisional sigma_yy carried by flowing-glued contacts (compression positive),
    and its block error."""
    edges = np.linspace(0.0, H, n + 1)
    traj = CouetteTrajectory(numbered_files(run / "dump", "atoms.*"), numbered_files(run / "dump", "contacts.*"))
    rows = []
    for fa, fc in traj:
        d, c = fa.data, fc.data
        area = (fa.box[0, 1] - fa.box[0, 0]) * (fa.box[2, 1] - fa.box[2, 0])
        if c.shape[0] == 0:
            rows.append(np.zeros(n))
            continue
        ids = d[:, 0].astype(np.int64)
        lut = np.full(int(max(ids.max(), c[:, :2].max())) + 1, -1, dtype=np.int64)
        lut[ids] = np.arange(ids.size)
        r1, r2 = lut[c[:, 0].astype(np.int64)], lut[c[:, 1].astype(np.int64)]
        t1, t2 = d[r1, 1].astype(int), d[r2, 1].astype(int)
        mix = (t1 == TYPE_FLOW) ^ (t2 == TYPE_FLOW)
        y1, y2 = d[r1[mix], 3], d[r2[mix], 3]
        lam = segment_weights(edges, y1, y2, d[r1[mix], 8])
        rows.append(lam @ (c[mix, 8] * (y1 - y2)) / (area * H / n))
    b = reblock(np.asarray(rows), min_blocks=4)
    return b.value, b.err


def gradient_bias(coarse: dict, fine: dict, e: float) -> np.ndarray:
    """Mass-weighted <f1(nu) T> over the fine sub-slices of each coarse slice / (f1(nu_coarse) T_coarse)."""
    m = fine["nu"].size // coarse["nu"].size
    kf = functions(np.clip(fine["nu"], 1e-6, 0.6), e)["f1"]
    w = fine["nu"].reshape(-1, m)
    num = (w * (kf * fine["T"]).reshape(-1, m)).sum(axis=1) / w.sum(axis=1)
    Tc = (w * fine["T"].reshape(-1, m)).sum(axis=1) / w.sum(axis=1)
    kc = functions(np.clip(coarse["nu"], 1e-6, 0.6), e)["f1"]
    return num / (kc * Tc)


def mean_free_path(nu: np.ndarray, e: float) -> np.ndarray:
    """Enskog mean free path lambda = 1/(6 sqrt2 nu g0) in diameters (sqrt2 pi n d^2 g0 = 6 sqrt2 nu g0 / d)."""
    g0 = functions(np.clip(nu, 1e-6, 0.6), e)["g0"]
    return 1.0 / (6.0 * np.sqrt(2.0) * nu * g0)


def slab_volume(y: np.ndarray, r: np.ndarray, a: float, b: float) -> np.ndarray:
    """Volume of each sphere (centre y, radius r) inside the slab a <= y' <= b (exact sphere-slab integral)."""
    lo, hi = np.clip(a - y, -r, r), np.clip(b - y, -r, r)
    F = lambda z: np.pi * (r ** 2 * z - z ** 3 / 3.0)  # noqa: E731
    return np.where(hi > lo, F(hi) - F(lo), 0.0)


def pocket_test(run: Path, H: float, e: float, sigma: float) -> list:
    """Per wall slice [0, 1], [H - 1, H]: (nu, T, s/T) with all flowing spheres and without the trapped ones
    (centre outside [0, H]); nu from sphere-slab volumes, T the volume-weighted velocity variance about the slice
    mean, per frame, averaged over frames."""
    traj = CouetteTrajectory(numbered_files(run / "dump", "atoms.*"), numbered_files(run / "dump", "contacts.*"))
    acc = {k: [] for k in ("bottom", "top")}
    for fa, _ in traj:
        d = fa.data[fa.data[:, 1].astype(int) == TYPE_FLOW]
        area = (fa.box[0, 1] - fa.box[0, 0]) * (fa.box[2, 1] - fa.box[2, 0])
        y, v, r = d[:, 3], d[:, 5:8], d[:, 8]
        for wall, (a, b) in (("bottom", (0.0, 1.0)), ("top", (H - 1.0, H))):
            w = slab_volume(y, r, a, b)
            row = []
            for keep in (np.ones(y.size, bool), (y >= 0.0) & (y <= H)):
                ww = w * keep
                u = (ww[:, None] * v).sum(axis=0) / ww.sum()
                row += [ww.sum() / area, (ww * ((v - u) ** 2).sum(axis=1)).sum() / (3.0 * ww.sum())]
            acc[wall].append(row)
    out = []
    for wall in ("bottom", "top"):
        nu_a, T_a, nu_f, T_f = np.mean(acc[wall], axis=0)
        sT = [sigma / (T * functions(np.array([nu]), e)["f1"][0]) for nu, T in ((nu_a, T_a), (nu_f, T_f))]
        out.append(dict(wall=wall, nu_all=nu_a, T_all=T_a, sT_all=sT[0], nu_free=nu_f, T_free=T_f, sT_free=sT[1]))
    return out


def collapse_by_definition(res1: dict, e: float, bias, wall, wall_err, H: float) -> dict:
    """Per definition: wall-slice value / gap-centre value - 1 at the two 1-d wall slices, with errors."""
    F, E, R = res1["F"], res1["err"], res1["R"]
    nu, T = F["nu"], F["T"]
    sg = float(np.mean(F["sigma_yy"]))
    g0 = functions(np.clip(nu, 1e-6, 0.6), e)["g0"]
    den = 2.0 * (1.0 + e) * nu ** 2 * g0 * T
    ff = (sg - nu * F["T_yy"] - (wall if wall is not None else 0.0)) / den
    ff_err = np.hypot((wall_err if wall_err is not None else 0.0) / den, ff * E["T"] / T)
    defs = {"s/T": (R["sT"], R["sT"] * E["T"] / T), "s/Tyy": (R["sTyy"], R["sTyy"] * E["T_yy"] / F["T_yy"]),
            "ff": (ff, ff_err)}
    if bias is not None:
        defs["s/<f1>T"] = (R["sT"] / bias, R["sT"] * E["T"] / T / bias)
    centre = np.abs(R["y"] - 0.5 * H) <= 2.0
    out = {}
    for k, (v, dv) in defs.items():
        c = float(np.mean(v[centre]))
        out[k] = [(v[i] / c - 1.0, dv[i] / c) for i in (0, v.size - 1)]
    out["Kn"] = [(float(mean_free_path(nu[i:i + 1], e)[0]), 0.0) for i in (0, nu.size - 1)]
    out["Kn_centre"] = float(np.mean(mean_free_path(nu[centre], e)))
    return out


def print_collapse(name: str, col: dict, pockets: list, tally: dict):
    print(f"# collapse by definition ({name}): wall slice / gap centre - 1 (bottom, top); Kn = lambda/d "
          f"(centre {col['Kn_centre']:.3f})")
    for k, v in col.items():
        if k == "Kn_centre":
            continue
        if k == "Kn":
            print(f"#   {'Kn':8s} " + "   ".join(f"{x:.3f}" for x, _ in v))
            continue
        print(f"#   {k:8s} " + "   ".join(f"{x:+.3f} +- {dx:.3f}" for x, dx in v))
        tally.setdefault(k, []).extend(x for x, _ in v)
    for p in pockets:
        print(f"#   pockets {p['wall']:6s}: all flowing spheres nu {p['nu_all']:.4f} T {p['T_all']:.4e} s/T "
              f"{p['sT_all']:.3f}; trapped ones left out nu {p['nu_free']:.4f} T {p['T_free']:.4e} s/T "
              f"{p['sT_free']:.3f} ({p['sT_free'] / p['sT_all'] - 1:+.3f})")
        tally.setdefault("pocket shift of s/T", []).append(p["sT_free"] / p["sT_all"] - 1.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--thickness", nargs="+", type=float, default=[1.0, 0.5, 0.25])
    ap.add_argument("--rows", type=int, default=3, help="slices printed next to each wall (per 1 d)")
    ap.add_argument("--plot", type=Path, help="figure of sigma/(f1 T) and nu against y per thickness (first run)")
    a = ap.parse_args(argv)
    first = None
    tally: dict = {}
    for run in a.runs:
        sc = json.loads((run / "scene.json").read_text())
        e, H = float(sc["e"]), float(sc["H"])
        res = {}
        for th in a.thickness:
            n = int(round(H / th))
            _, an = profile_run(run, n_slices=n)
            F = an.results["fields"]
            res[th] = dict(F=F, err=an.results["errors"], R=slice_ratios(F, e), n_frames=an.results["n_frames"])
        print(f"# {run}: e = {e}, psi = {sc['psi']:.4f}, N = {sc['N']}, H = {H:g}, "
              f"frames = {res[a.thickness[0]]['n_frames']}; sigma_yy (gap mean, 1 d) = "
              f"{res[a.thickness[0]]['F']['sigma_yy'].mean():.5g}")
        first = first or (run, e, res)
        wall, wall_err = wall_contact_stress(run, H, int(round(H))) if 1.0 in res else (None, None)
        bias = None
        if 1.0 in res and min(a.thickness) < 1.0:
            bias = gradient_bias(res[1.0]["F"], res[min(a.thickness)]["F"], e)
        print(f"{'ds':>5s} {'y':>6s} {'nu':>14s} {'T':>9s} {'Txx/T':>6s} {'Tyy/T':>6s} {'Tzz/T':>6s} {'f1':>6s} "
              f"{'s/T':>13s} {'sl/s':>11s} {'s/Tyy':>6s} {'coll':>6s} {'<f1>':>6s} {'s/<f1>T':>7s} {'wall':>12s} {'ff':>6s}")
        for th in a.thickness:
            R, E = res[th]["R"], res[th]["err"]
            n = R["nu"].size
            per = max(1, int(round(a.rows / th)))
            centre = np.abs(R["y"] - 0.5 * H) <= 2.0
            idx = list(range(per)) + [-1] + list(range(n - per, n))
            for i in idx:
                if i == -1:  # gap-centre baseline (mean over |y - H/2| <= 2)
                    c = {k: float(np.mean(v[centre])) for k, v in R.items() if k != "y"}
                    print(f"{th:5.2f} {'centre':>6s} {c['nu']:8.4f}{'':6s} {c['T']:9.3e} {c['ax']:6.3f} {c['ay']:6.3f} "
                          f"{c['az']:6.3f} {c['f1']:6.3f} {c['sT']:6.3f}{'':7s} {c['sl']:6.3f}{'':5s} {c['sTyy']:6.3f} "
                          f"{c['coll']:6.3f}")
                    continue
                serr = R["sT"][i] * E["T"][i] / res[th]["F"]["T"][i]
                slerr = E["sigma_yy"][i] / np.mean(res[th]["F"]["sigma_yy"])
                b = ""
                if bias is not None and th == 1.0:
                    F1 = res[th]["F"]
                    sg = float(np.mean(F1["sigma_yy"]))
                    g0 = functions(np.clip(F1["nu"][i:i + 1], 1e-6, 0.6), e)["g0"][0]
                    ff = (sg - F1["nu"][i] * F1["T_yy"][i] - wall[i]) / (2 * (1 + e) * F1["nu"][i] ** 2 * g0 * F1["T"][i])
                    b = f"{bias[i]:6.3f} {R['sT'][i] / bias[i]:7.3f} {wall[i] / sg:5.3f}+-{wall_err[i] / sg:5.3f} {ff:6.3f}"
                print(f"{th:5.2f} {R['y'][i]:6.3f} {R['nu'][i]:7.4f}+-{E['nu'][i]:.3f} {R['T'][i]:9.3e} "
                      f"{R['ax'][i]:6.3f} {R['ay'][i]:6.3f} {R['az'][i]:6.3f} {R['f1'][i]:6.3f} "
                      f"{R['sT'][i]:6.3f}+-{serr:.3f} {R['sl'][i]:5.2f}+-{slerr:4.2f} {R['sTyy'][i]:6.3f} {R['coll'][i]:6.3f} {b}")
        if 1.0 in res:
            col = collapse_by_definition(res[1.0], e, bias, wall, wall_err, H)
            pk = pocket_test(run, H, e, float(np.mean(res[1.0]["F"]["sigma_yy"])))
            print_collapse(run.parent.name if run.name == "run" else run.name, col, pk, tally)
        print()
    if tally:
        print("# RMS over all wall slices of all runs (0 = collapse onto the gap centre):")
        for k, v in tally.items():
            print(f"#   {k:20s} RMS {np.sqrt(np.mean(np.square(v))):.3f}, range {min(v):+.3f} .. {max(v):+.3f} "
                  f"({len(v)} slices)")
    if a.plot and first:
        plot_collapse(*first, a.plot)


def plot_collapse(run: Path, e: float, res: dict, path: Path):
    """sigma/(f1 T) (top) and nu (bottom) against y for each slice thickness: the layering near the walls."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for th, r in sorted(res.items(), reverse=True):
        R = r["R"]
        a1.plot(R["y"], R["sT"], "o-", ms=3, lw=1, label=f"slices {th:g} d")
        a2.plot(R["y"], R["nu"], "o-", ms=3, lw=1, label=f"slices {th:g} d")
    a1.axhline(1.0, color="k", lw=0.8)
    a1.set_yscale("log")
    a1.set_ylabel("sigma / (f1(nu) T)")
    a2.set_ylabel("nu")
    a2.set_xlabel("y (d)")
    a1.set_title(f"{run.parent.name if run.name == 'run' else run.name}: e = {e:g}", fontsize=9)
    a1.legend(fontsize=7)
    save_figure(fig, path)


if __name__ == "__main__":
    main()
