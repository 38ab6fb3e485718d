"""CPU cost of a steady Couette profile: the thesis protocol against the project's choices, with seed replicas.

    ./run python benchmarks/dem_cost.py [--e 0.9 --psi pi/5] [--scale 1] [--seeds 1,2] [--t-fixed 700]
        [--t-max 1200] [--t-production 200] [--window 100] [--tol 0.1] [--only A|B|C] [-o results/bench_cost]

A (thesis protocol): k_n = 2e5, dt = t_c/50, a fixed-length transient (``--t-fixed`` - ``--t-production``,
   no steady detection; the criterion is evaluated only for the record), then the production window with
   dumps every ``--thesis-dump-every`` steps.
B (project): k_n = the softest with 1 - f_r <= 0.01 on the theory's profile (floor k_n/sigma >= 1e5),
   dt = t_c/50, transient ended by the steady criterion (at most ``--t-max`` - ``--t-production``), the same
   production length with dumps every decorrelation time (lammps_inputs.runner).
C (optional, ``--with-c``): B's k_n and output interval on A's fixed time window.
D (optional, ``--with-d``): as C with a looser f_r tolerance ``--d-fr-tol`` (softer k_n): how soft may it be?
Scene: the thesis's (N = 3132, 20 x 10, H = 18) scaled by ``--scale`` in Lx, Lz (same realized nu_bar), linear
initial state.  Every protocol is run once per seed in ``--seeds`` (run directory OUT/s<seed>/<label>); the runs
are independent processes, so two can be started side by side with ``--only`` and ``--seeds``; a last call
without ``--only`` (nothing left to run) prints the comparison.

Errors.  granpost's block errors of one run miss slow collective modes whose correlation time is comparable
with the production window (seed replicas of one scene disagree beyond them).  So the errors used here are
calibrated on the replicas with granpost.replicas (``python -m granpost combine``): per protocol P, the replica
chi^2 of its R seeds over the slices gives F_P, the factor by which block errors underestimate the run-to-run
scatter, and the error of the replica mean is the block error / sqrt(R) times max(1, F_P).  Then, per field,
z = (m_A - m_B) / sqrt(err_A^2 + err_B^2) over the slices, its chi^2 / n_slices and the chance p of a chi^2
at least that large if the two protocols give the same profile.
CPU = LAMMPS child-process CPU seconds (run.json) + granpost CPU, summed over seeds.
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402

from lammps_inputs import runner, scene  # noqa: E402
from benchmarks._scenes import density, parse_psi  # noqa: E402,F401

FIELDS = ("nu", "u", "T")


def granpost_profile(d: Path, slices: int):
    out = d / "profiles.h5"
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    if not out.exists():
        r = subprocess.run([sys.executable, "-m", "granpost", "profile", str(d), "-o", str(out), "--slices",
                            str(slices), "--no-progress"], cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"granpost profile failed for {d}:\n{r.stderr[-3000:]}")
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    from theory.profiles import read_profile

    return read_profile(out), (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), time.perf_counter() - t0


def run_one(d: Path, params: dict, threads: int, slices: int) -> dict:
    """Make (once), run (resuming) and profile one run; its summary is kept in d/bench.json."""
    if (d / "bench.json").exists():
        return json.loads((d / "bench.json").read_text())
    if not (d / "scene.json").exists():
        scene.make_scene(params, d)
    with open(d / "runner.log", "a") as logf:
        st = runner.run(d, threads=threads, log=lambda m: (logf.write(m + "\n"), logf.flush()))
    sc = json.loads((d / "scene.json").read_text())
    prof, cpu_post, _ = granpost_profile(d, slices)
    sim_t = st["step"] * sc["dt"]
    res = {"kn": sc["kn"], "dt": sc["dt"], "N": sc["N"], "status": st["status"],
           "transient_end": st["transient_end"], "t_total": sim_t, "cpu_lammps": st["cpu_seconds"],
           "wall_lammps": st["wall_seconds"], "cpu_post": cpu_post, "atom_steps_per_s": st["atom_steps_per_s"],
           "cpu_per_dV": st["cpu_seconds"] / sim_t, "dumps": st["production"].get("dump_steps"),
           "dump_every": st["production"]["dump_every"], "reason": st.get("reason"),
           "T_mean": prof.scalars.get("T_mean"), "T_mean_err": prof.scalars.get("T_mean_err")}
    (d / "bench.json").write_text(json.dumps(res, indent=2))
    return res


def evolution(d: Path, every: float = 50.0) -> dict:
    """Slow-mode diagnostics from the runner's per-slice series, in windows of ``every`` d/V: the core
    concentration contrast (count of the 4 middle slices over the mean count), the slip of both walls
    (u of the bottom slice, 1 - u of the top one) and 1e3 T_mean; and their least-squares trends over the
    production window (per 100 d/V, with standard errors from the window means)."""
    sc = json.loads((d / "scene.json").read_text())
    st = json.loads((d / "run.json").read_text())
    S = runner.load_series(d, len(st["chunks"]), sc)
    t, c, ux = np.asarray(S["t"]), np.asarray(S["count"], dtype=float), np.asarray(S["ux"])
    n = c.shape[1]
    mid = slice(n // 2 - 2, n // 2 + 2)
    rows = []
    for t0 in np.arange(0.0, t.max(), every):
        m = (t >= t0) & (t < t0 + every)
        if m.sum() < 2:
            continue
        rows.append((t0 + every / 2, c[m][:, mid].mean() / c[m].mean(), ux[m][:, 0].mean(),
                     1.0 - ux[m][:, -1].mean(), 1e3 * np.asarray(S["T_mean"])[m].mean()))
    rows = np.array(rows)
    p0 = st.get("production", {}).get("t0", st.get("transient_end"))
    prod = rows[rows[:, 0] >= p0] if p0 is not None else rows[:0]
    trends = {}
    for j, k in enumerate(("core_contrast", "slip_bottom", "slip_top", "T_mean_x1e3"), 1):
        if len(prod) >= 3:
            A = np.vstack([prod[:, 0] - prod[:, 0].mean(), np.ones(len(prod))]).T
            coef, res, *_ = np.linalg.lstsq(A, prod[:, j], rcond=None)
            dof = len(prod) - 2
            s2 = float(res[0]) / dof if len(res) and dof > 0 else float("nan")
            se = np.sqrt(s2 / np.sum(A[:, 0] ** 2))
            trends[k] = (100 * float(coef[0]), 100 * float(se))
    return {"rows": rows.tolist(), "trends": trends}


def replica_mean(dirs: list[Path]) -> dict:
    """Replica mean of each field with block errors calibrated on the seed scatter (granpost.replicas)."""
    from granpost.replicas import combine_replicas
    from theory.profiles import read_profile

    profs = [read_profile(d / "profiles.h5") for d in dirs]
    if len(profs) == 1:   # one seed: block errors only (no calibration possible)
        p = profs[0]
        out = {k: {"mean": p.fields[k].tolist(), "block_err": p.errors[k].tolist(), "err": p.errors[k].tolist(),
                   "F": float("nan"), "replica_chi2": float("nan"), "replica_dof": 0} for k in FIELDS}
        out["T_mean"] = {"mean": p.scalars["T_mean"], "err": p.scalars["T_mean_err"]}
        out["R"] = 1
        return out
    c = combine_replicas(profs)
    R = len(profs)
    block = {k: np.sqrt(np.mean([p.errors[k] ** 2 for p in profs], axis=0) / R) for k in FIELDS}
    out = {k: {"mean": c.fields[k].tolist(), "block_err": block[k].tolist(), "err": c.errors[k].tolist(),
               "F": c.attrs["replica_F"][k], "replica_chi2": c.attrs["replica_chi2"][k],
               "replica_dof": c.attrs["replica_dof"][k]} for k in FIELDS}
    out["T_mean"] = {"mean": c.scalars["T_mean"], "err": c.scalars["T_mean_err"]}
    out["R"] = R
    return out


def compare(MA: dict, MB: dict, la: str, lb: str) -> dict:
    from scipy.stats import chi2 as chi2dist

    print(f"\nprofile difference z = ({la} - {lb}) / sqrt(err_{la}^2 + err_{lb}^2), errors calibrated on seed replicas:")
    summ = {}
    for k in FIELDS:
        va, ea = np.asarray(MA[k]["mean"]), np.asarray(MA[k]["err"])
        vb, eb = np.asarray(MB[k]["mean"]), np.asarray(MB[k]["err"])
        z = (va - vb) / np.sqrt(ea ** 2 + eb ** 2)
        z = z[np.isfinite(z)]
        c2 = float(np.sum(z ** 2))
        p = float(chi2dist.sf(c2, len(z)))
        za = (va - vb) / np.sqrt(np.asarray(MA[k]["block_err"]) ** 2 + np.asarray(MB[k]["block_err"]) ** 2)
        za = za[np.isfinite(za)]
        summ[k] = {"max_abs_z": float(np.max(np.abs(z))), "chi2_per_slice": c2 / len(z), "p": p,
                   "n": len(z), "max_abs_diff": float(np.nanmax(np.abs(va - vb))),
                   "max_abs_z_block_errors_only": float(np.max(np.abs(za))),
                   "F": {la: MA[k]["F"], lb: MB[k]["F"]}}
        print(f"  {k}: chi2/n = {c2 / len(z):.2f} over n = {len(z)} slices (p = {p:.3g}), max|z| = {summ[k]['max_abs_z']:.2f}, "
              f"max|{la}-{lb}| = {summ[k]['max_abs_diff']:.3g}; replica factor F: {la} {MA[k]['F']:.2f}, {lb} "
              f"{MB[k]['F']:.2f}; with block errors alone max|z| = {summ[k]['max_abs_z_block_errors_only']:.1f}")
    return summ


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--e", type=float, default=0.9)
    ap.add_argument("--psi", default="pi/5")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--seeds", default="1,2", help="comma-separated seeds (one run per protocol and seed)")
    ap.add_argument("--t-fixed", type=float, default=700.0, help="A: total simulated time (fixed)")
    ap.add_argument("--t-max", type=float, default=1200.0, help="B: maximum simulated time")
    ap.add_argument("--t-production", type=float, default=200.0)
    ap.add_argument("--window", type=float, default=100.0)
    ap.add_argument("--tol", type=float, default=0.1)
    ap.add_argument("--thesis-kn", type=float, default=2e5)
    ap.add_argument("--thesis-dump-every", type=int, default=1000)
    ap.add_argument("--t-fixed-projection", type=float, default=1000.0)
    ap.add_argument("--slices", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--only", choices=["A", "B", "C", "D"], default=None)
    ap.add_argument("--with-c", action="store_true", help="also run C")
    ap.add_argument("--with-d", action="store_true", help="also run D")
    ap.add_argument("--d-fr-tol", type=float, default=0.04, help="D: tolerance on 1 - f_r")
    ap.add_argument("-o", "--outdir", default="results/bench_cost")
    a = ap.parse_args(argv)
    psi = parse_psi(a.psi)
    out = Path(a.outdir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = [int(s) for s in a.seeds.split(",")]
    labels = [lab for lab in ("A", "B", "C", "D") if (a.only == lab) or (a.only is None and (
        lab in "AB" or (lab == "C" and a.with_c) or (lab == "D" and a.with_d)))]
    res: dict[str, list[dict]] = {}
    for lab in labels:
        for seed in seeds:
            base = dict(e=a.e, psi=psi, H=18.0, Lx=20.0 * a.scale, Lz=10.0 * a.scale, **density(psi, a.scale),
                        init="linear", seed=seed, t_production=a.t_production, steady_window=a.window,
                        steady_tol=a.tol, threads=a.threads)
            params = {"A": dict(base, kn=a.thesis_kn, t_max=a.t_fixed, steady_check=False, dump_every=a.thesis_dump_every),
                      "B": dict(base, kn=None, t_max=a.t_max, steady_check=True, dump_every=None),
                      "C": dict(base, kn=None, t_max=a.t_fixed, steady_check=False, dump_every=None),
                      "D": dict(base, kn=None, fr_tol=a.d_fr_tol, t_max=a.t_fixed, steady_check=False,
                                dump_every=None)}[lab]
            r = run_one(out / f"s{seed}" / lab, params, a.threads, a.slices)
            res.setdefault(lab, []).append(r)
            print(f"{lab} seed {seed}: kn={r['kn']:.4g} dt={r['dt']:.4g} N={r['N']} status={r['status']} transient "
                  f"{r['transient_end']:.1f} d/V, total {r['t_total']:.1f} d/V; LAMMPS cpu {r['cpu_lammps']:.0f} s "
                  f"({r['cpu_per_dV']:.3g} s per d/V), {r['atom_steps_per_s']:.3g} atom-steps/s; dumps every "
                  f"{r['dump_every']} steps ({r['dumps']}); granpost cpu {r['cpu_post']:.0f} s; "
                  f"T_mean {r['T_mean']:.5g} +- {r['T_mean_err']:.2g}", flush=True)
    if a.only is not None:
        return
    summary: dict = {"args": vars(a)}
    means = {lab: replica_mean([out / f"s{seed}" / lab for seed in seeds]) for lab in res}
    for lab, M in means.items():
        print(f"{lab}: {M['R']} replicas; replica factor F (seed scatter / block errors): "
              + ", ".join(f"{k} {M[k]['F']:.2f} (chi2 {M[k]['replica_chi2']:.1f}/{M[k]['replica_dof']})"
                          for k in FIELDS))
        print(f"   T_mean = {M['T_mean']['mean']:.5g} +- {M['T_mean']['err']:.2g} (larger of block and replica error)")
    summary["means"] = means
    print("\nslow mode (runner per-slice series, 50 d/V windows): t: core contrast / bottom slip / top slip / 1e3 T_mean")
    evo = {}
    for lab in res:
        for seed in seeds:
            ev = evolution(out / f"s{seed}" / lab)
            evo[f"{lab}_s{seed}"] = ev
            print(f"  {lab} seed {seed}: " + "  ".join(f"{r[0]:.0f}: {r[1]:.3f}/{r[2]:.3f}/{r[3]:.3f}/{r[4]:.3f}"
                                                     for r in ev["rows"]))
            print("      trend over the production window, per 100 d/V: " + ", ".join(
                f"{k} {v[0]:+.4f} +- {v[1]:.4f}" for k, v in ev["trends"].items()))
    summary["evolution"] = evo
    for la, lb in (("A", "B"), ("A", "C"), ("A", "D")):
        if la in res and lb in res:
            summ = compare(means[la], means[lb], la, lb)
            cA = sum(r["cpu_lammps"] + r["cpu_post"] for r in res[la])
            cB = sum(r["cpu_lammps"] + r["cpu_post"] for r in res[lb])
            print(f"CPU (LAMMPS + granpost, all seeds): {la} {cA:.0f} s, {lb} {cB:.0f} s, ratio {la}/{lb} = {cA / cB:.2f} (as run)")
            summary[f"{la}{lb}"] = {"z": summ, f"cpu_{la}": cA, f"cpu_{lb}": cB, "ratio": cA / cB}
            if (la, lb) == ("A", "B"):
                A = res["A"]
                proj = sum(r["cpu_per_dV"] * (a.t_fixed_projection + a.t_production) + r["cpu_post"] for r in A)
                print(f"projection (not run): A with a fixed {a.t_fixed_projection:g} d/V transient at its measured "
                      f"CPU per d/V: {proj:.0f} s, ratio {proj / cB:.1f}")
                summary["AB"].update(projection_A=proj, projection_ratio=proj / cB)
    (out / "results.json").write_text(json.dumps({"runs": res, "summary": summary}, indent=2))


if __name__ == "__main__":
    main()
