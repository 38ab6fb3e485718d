"""Homogeneous simple shear (Lees-Edwards) sweeps: the 12-point nu sweep at e = 0.7, mu = 0, and speed against error.

Runs every point (nice'd, one LAMMPS at a time, resumable: finished points are skipped) under RUNS, measures it with
granpost.homogeneous, prints the DEM-vs-theory table (f1, f2, L, T, p, tau/p per nu) and the error of T and p against
the production strain (the same runs, production windows truncated to 5, 10, 20 strain units: the baseline is the
full window), and writes summary.csv there. Usage:

    python -m benchmarks.homogeneous_sweep RUNS [--set nu|mu0.1|mu0.5|pressure|...] [--production 20] [--jobs 2]
        [--no-run] [--also FINISHED_DIR ...]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

NU_SWEEP = (0.05, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.53, 0.56, 0.58, 0.60, 0.62)
# the two densest points need longer windows for 2 % on p (error ~ window^-1/2, measured at 5/10/20 strain units)
PRODUCTION = {0.60: 25.0, 0.62: 40.0}
SEVERAL_E_NU = (0.1, 0.2, 0.3, 0.4, 0.5, 0.56)
# e = 0.7 data: 5 strain units of production give T, p errors <= 1.7 % up to nu = 0.53 and 1.0 / 1.9 % at 0.56
SHORT = {nu: dict(strain_transient=10.0 if nu <= 0.2 else 6.0, strain_production=8.0) for nu in SEVERAL_E_NU}
SETS = {
    "nu": [dict(e=0.7, mu=0.0, nu=nu, **({"strain_production": PRODUCTION[nu]} if nu in PRODUCTION else {}))
           for nu in NU_SWEEP],
    "mu0.1": [dict(e=0.7, mu=0.1, nu=nu) for nu in (0.1, 0.3, 0.5, 0.56)],
    "mu0.5": [dict(e=0.7, mu=0.5, nu=nu) for nu in (0.1, 0.3, 0.5, 0.56)],
    # fixed sigma_yy d/K = s at gamma_dot = 1: I ~ (nu/(s k_n))^(1/2), so k_n = 0.55/(s I^2) sets the inertial number
    "pressure": sorted([dict(mode="pressure", e=0.7, mu=0.0, nu=0.5, sigma_dK=s, kn=round(0.55 / (s * I * I), -1))
                        for s, Is in ((1e-3, (0.5, 0.2, 0.1)), (1e-4, (0.5, 0.2, 0.1)), (1e-5, (0.5,)))
                        for I in Is], key=lambda p: p["kn"]),        # cheapest first
    # Fig. 5.25: sigma d/K against gd d (rho_p d/K)^(1/2) = k_n^(-1/2) at fixed nu, collisional to soft regime
    "soft": [dict(e=0.7, mu=0.5, nu=nu, kn=kn) for nu in (0.5, 0.55, 0.58) for kn in (3e2, 3e3, 3e4)],
    # (sigma_yy settles within 3 strain units: the stiffest point runs 6 + 8)
    "glass": [dict(mode="pressure", e=0.6, mu=0.5, nu=0.5, sigma_dK=1e-4, kn=round(0.55 / (1e-4 * I * I), -1),
                   strain_transient=10.0 if I > 0.1 else 6.0, strain_production=12.0 if I > 0.1 else 8.0)
              for I in (0.5, 0.2, 0.1)],
    # Figs. 5.17-5.20 at several e: short runs sized from the e = 0.7 error-against-strain data (<= 60 CPU s each)
    **{f"e{e:g}": [dict(e=e, mu=0.0, nu=nu, **SHORT[nu]) for nu in SEVERAL_E_NU] for e in (0.5, 0.9)},
    # the dilute points that drifted by 7-11 % over 8 strain units, continued to 28 (same run folders)
    "dilute_long": [dict(e=e, mu=0.0, nu=nu, strain_transient=SHORT[nu]["strain_transient"], strain_production=28.0)
                    for e, nu in ((0.5, 0.1), (0.9, 0.1), (0.9, 0.2), (0.9, 0.3))],
    # seed replicas of three e = 0.7 points with the sweep's own strains (seed 1 is the sweep's run)
    "replicas": [dict(e=0.7, mu=0.0, nu=nu, seed=s) for nu, seeds in ((0.2, (2, 3)), (0.4, (2, 3)), (0.53, (2,)))
                 for s in seeds],
    # more seeds for the per-band replica calibration (granpost.homogeneous.replica_calibration): dilute and dense
    "replicas2": [dict(e=0.7, mu=0.0, nu=nu, seed=s) for nu, seeds in ((0.05, (2, 3)), (0.1, (2, 3)), (0.3, (2, 3)),
                                                                       (0.45, (2, 3)), (0.5, (2,))) for s in seeds],
    # Fig. 5.25 at mu = 0.1: collisional to soft at three nu below nu_s = 0.613
    "soft_mu0.1": [dict(e=0.7, mu=0.1, nu=nu, kn=kn, strain_transient=8.0, strain_production=12.0)
                   for nu in (0.5, 0.58) for kn in (3e2, 3e3, 3e4)],
}


def _name(pt: dict) -> str:
    if pt.get("mode") != "pressure" and pt.get("kn"):
        return f"nu_e{pt['e']:g}_mu{pt['mu']:g}_nu{pt['nu']:g}_kn{pt['kn']:g}"
    if pt.get("mode") == "pressure":
        return f"pressure_e{pt['e']:g}_mu{pt['mu']:g}_s{pt['sigma_dK']:g}_kn{pt['kn']:g}"
    seed = f"_seed{pt['seed']}" if pt.get("seed", 1) != 1 else ""
    return f"{pt.get('mode', 'nu')}_e{pt['e']:g}_mu{pt['mu']:g}_nu{pt['nu']:g}{seed}"


def _run_one(args):
    """One point in its own process (LAMMPS in-process, one core): (dir, state, CPU s of this call)."""
    from lammps_inputs.homogeneous import run_point

    d, params = args
    t0 = time.process_time()
    st = run_point(d, params, log=lambda s: None)
    return d, st, time.process_time() - t0


def expected_cost(pt: dict, common: dict) -> float:
    """Relative CPU of a point for scheduling: ~ strain x k_n^(1/2) x collision rate (grows steeply with nu)."""
    strain = pt.get("strain_transient", common.get("strain_transient", 10.0)) + \
        pt.get("strain_production", common.get("strain_production", 20.0))
    return strain * (1.0 + 60.0 * pt["nu"] ** 4) / max(0.64 - pt["nu"], 0.01)


def run_set(runs: Path, points: list[dict], common: dict, jobs: int = 1, log=print) -> list[Path]:
    """Every point run (resumable); with jobs > 1 in a process pool, most expensive first (longest-processing-
    time order, so the densest point does not start last). Returns the run folders in the order of `points`."""
    work = [(runs / _name(pt), dict(common, **pt)) for pt in points]
    order = sorted(range(len(work)), key=lambda i: -expected_cost(points[i], common)) if jobs > 1 else \
        range(len(work))

    def report(d, st, cpu):
        log(f"{d.name}: cpu {st['cpu_seconds']:.1f} s (this call {cpu:.1f} s), wall {st['wall_seconds']:.1f} s, "
            f"strain {st['strain']:.1f}")

    if jobs <= 1:
        for i in order:
            report(*_run_one(work[i]))
    else:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(jobs, maxtasksperchild=1) as pool:
            for res in pool.imap_unordered(_run_one, [work[i] for i in order]):
                report(*res)
    return [d for d, _ in work]


def truncated_errors(d: Path, windows=(5.0, 10.0, 20.0, 40.0)) -> list[tuple]:
    """(window, rel err T, rel err p, T, p) on production windows truncated to the first `window` strain units."""
    from granpost.homogeneous import blocked_scalars, series

    point = json.loads((d / "point.json").read_text())
    ser = series(np.load(d / "samples.npz")["samples"], point)
    out = []
    for w in windows:
        keep = ser["strain"] <= ser["strain"][0] + w
        if keep.sum() < 16 or w > ser["strain"][-1] - ser["strain"][0] + 1e-6:
            continue
        sc = blocked_scalars({k: v[keep] for k, v in ser.items()}, point)
        out.append((w, sc["T"][1] / sc["T"][0], sc["p"][1] / sc["p"][0], sc["T"][0], sc["p"][0]))
    return out


def markdown_table(rows: list[dict]) -> str:
    """nu | f1 | f2 | L | T | p | tau/p: DEM +- error, theory, deviation in % (and in errors); Q6, status, seeds R,
    CPU (per seed: the mean over seeds)."""
    def cell(r, k, th):
        v, e, t = r[k], r[k + "_err"], r[th]
        dev = 100 * (v / t - 1)
        return f"{v:.4g} ± {e:.2g} / {t:.4g} ({dev:+.1f} %, {(v - t) / e:+.0f}σ)"
    head = ("| nu | k_n | f_r | f1 DEM / th | f2 DEM / th | L DEM / th | T DEM / th | p DEM / th | tau/p DEM / th "
            "| Q6 | status | R | CPU s |\n|" + "---|" * 13)
    lines = [head]
    for r in rows:
        lines.append(f"| {r['nu']:.2f} | {r['kn']:.3g} | {r['f_r']:.3f} | {cell(r, 'f1', 'f1_th')} | "
                     f"{cell(r, 'f2', 'f2_th')} | {cell(r, 'L', 'L_th')} | {cell(r, 'T', 'T_th')} | "
                     f"{cell(r, 'p', 'p_th')} | {cell(r, 'tau_over_p', 'tau_over_p_th')} | {r['q6']:.3f} | "
                     f"{r['status']} | {int(r['replicas'])} | {r['cpu_seconds']:.0f} |")
    return "\n".join(lines)


def replica_table(rows: list[dict], keys=("T", "p", "tau_over_p", "f1", "f2", "L")) -> str:
    """Seed replicas of one point: per quantity the replica scatter (std over seeds, R - 1 dof) against the mean
    block error, and F = (chi2/dof)^1/2 of granpost.replicas (F ~ 1: block errors are honest)."""
    from granpost.replicas import replica_factor

    groups: dict = {}
    for r in rows:
        groups.setdefault((r["e"], r["mu"], round(r["nu"], 3), r["kn"]), []).append(r)
    out = ["e, mu, nu, R | per quantity: mean, replica std (%), mean block err (%), F"]
    for (e, mu, nu, _), g in sorted(groups.items()):
        if len(g) < 2:
            continue
        cells = []
        for k in keys:
            x = np.array([[r[k]] for r in g], float)
            er = np.array([[r[k + "_err"]] for r in g], float)
            F = replica_factor(x, er)[0]
            m = x.mean()
            cells.append(f"{k} {m:.4g}: std {100 * x.std(ddof=1) / m:.2f} %, block {100 * np.sqrt(np.mean(er ** 2)) / m:.2f} %,"
                         f" F {F:.2f}")
        out.append(f"{e:.2f} {mu:.2f} {nu:.3f} R={len(g)} | " + "; ".join(cells))
    return "\n".join(out)


def main(argv=None) -> int:
    from benchmarks.homogeneous_summary import error_ranges
    from granpost.homogeneous import (REPLICA_SEEDS_FILE, calibrate_errors, calibration_table, measure_point,
                                      read_summary, replica_calibration, summary_row, write_point_h5,
                                      write_summary)

    ap = argparse.ArgumentParser()
    ap.add_argument("runs")
    ap.add_argument("--set", default="nu", choices=sorted(SETS))
    ap.add_argument("--production", type=float, default=20.0)
    ap.add_argument("--transient", type=float, default=10.0)
    ap.add_argument("--kn-max", type=float, default=2e6)
    ap.add_argument("--no-truncation", action="store_true")
    ap.add_argument("--jobs", type=int, default=1, help="LAMMPS processes at once (one core each; default 1)")
    ap.add_argument("--no-run", action="store_true", help="no LAMMPS: measure the set's finished folders only "
                    "(an interrupted set)")
    ap.add_argument("--also", nargs="*", default=[], help="finished run folders measured with this set (e.g. the "
                    "seed-1 runs of the replicas)")
    a = ap.parse_args(argv)
    runs = Path(a.runs)
    common = dict(strain_transient=a.transient, strain_production=a.production, kn_max=a.kn_max,
                  frame_strain=0.5, chunk_strain=10.0)
    t_wall = time.perf_counter()
    if a.no_run:
        done = lambda d: (d / "state.json").is_file() and json.loads((d / "state.json").read_text()).get("finished")
        todo = [runs / _name(pt) for pt in SETS[a.set]]
        print("not finished (left out): " + (", ".join(d.name for d in todo if not done(d)) or "none"))
        dirs = [d for d in todo if done(d)] + [Path(d) for d in a.also]
    else:
        dirs = run_set(runs, SETS[a.set], common, jobs=a.jobs) + [Path(d) for d in a.also]
    t_wall = time.perf_counter() - t_wall
    rows = []
    for d in dirs:
        m = measure_point(d)
        write_point_h5(m, d / "point.h5")
        rows.append(summary_row(m))
    cal = replica_calibration(rows + read_summary(REPLICA_SEEDS_FILE))
    calibrated = calibrate_errors(rows, cal)
    write_summary(calibrated, runs / f"summary_{a.set}.csv")
    print(f"\nset {a.set}: e, mu, nu, kn, f_r(DEM T), T (+-), T_th, p (+-), p_th, tau/p, th | f1, f1_th | f2, f2_th |"
          " L, L_th | Q6 | D/(tau gd) | status | CPU s")
    for r in rows:
        print(f"{r['e']:.2f} {r['mu']:.2f} {r['nu']:.3f} {r['kn']:9.3g} {r['f_r']:.3f} | {r['T']:.4g} +- {r['T_err']:.2g}"
              f" {r['T_th']:.4g} | {r['p']:.4g} +- {r['p_err']:.2g} {r['p_th']:.4g} | {r['tau_over_p']:.4f} "
              f"{r['tau_over_p_th']:.4f} | {r['f1']:.4g} +- {r['f1_err']:.2g} {r['f1_th']:.4g} | {r['f2']:.4g} +- "
              f"{r['f2_err']:.2g} {r['f2_th']:.4g} | {r['L']:.3f} +- {r['L_err']:.2g} {r['L_th']:.3f} | {r['q6']:.3f} | "
              f"{r['D_over_tau_gd']:.3f} +- {r['D_over_tau_gd_err']:.2g} | {r['status']} | {r['cpu_seconds']:.0f}")
    print("\nREADME table (DEM f_r-corrected vs rigid theory, thesis g0; dev = DEM/theory - 1)")
    print(markdown_table(rows))
    tot = sum(r["cpu_seconds"] for r in rows)
    print(f"total LAMMPS+driver CPU {tot:.0f} s for {len(rows)} points; this invocation {t_wall:.0f} s wall with "
          f"--jobs {a.jobs} (os.getloadavg at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())})")
    print("\nerrors as printed above are block errors; replica-calibrated (granpost.homogeneous.calibrate_errors, "
          f"seeds combined, calibration from the set and {REPLICA_SEEDS_FILE.name}):\n" + calibration_table(cal)
          + "\n" + error_ranges(calibrated))
    if any(r["replicas"] == 1 for r in rows) and a.set.startswith("replicas"):
        print("\nseed replicas against block errors (same strains; seed 1 from --also)")
        print(replica_table(rows))
    print("\nspeed against error: production strain window -> relative error of T, p (block errors)")
    for d, r in zip(dirs, rows):
        te = truncated_errors(d)
        st = json.loads((d / "state.json").read_text())
        cpu_per_strain = r["cpu_seconds"] / st["strain"]
        print(f"nu {r['nu']:.3f}: CPU {cpu_per_strain:.2f} s per strain unit; " + "; ".join(
            f"{w:g}: T {100 * eT:.2f} %, p {100 * ep:.2f} %" for w, eT, ep, _, _ in te))
    return 0


if __name__ == "__main__":
    sys.exit(main())
