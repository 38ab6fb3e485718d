"""CPU cost of a steady Couette profile: the thesis protocol against the project's choices.

    ./run python benchmarks/dem_cost.py [--e 0.9 --psi pi/3] [--scale 0.5] [--t-fixed 200] [--t-max 200]
        [--t-production 50] [--window 60] [--tol 0.15] [--thesis-dump-every 1000] [-o results/bench_cost]

A (thesis protocol): k_n = 2e5, dt = t_c/50, a fixed-length transient (``--t-fixed`` - ``--t-production``,
   no steady detection; the criterion is evaluated only for the record), then the production window with
   dumps every ``--thesis-dump-every`` steps.
B (project): k_n = the softest with 1 - f_r <= 0.01 on the theory's profile (floor k_n/sigma >= 1e5),
   dt = t_c/50, transient ended by the steady criterion (at most ``--t-max`` - ``--t-production``), the same
   production length with dumps every decorrelation time (lammps_inputs.runner).
Both: the thesis scene (N = 3132, 20 x 10, H = 18) scaled by ``--scale`` in Lx, Lz (same realized nu_bar as the full scene), linear
initial state, same seed.  Profiles: ``python -m granpost profile RUN --slices S`` (Babic sphere kernel,
block-averaged errors); the difference of nu, u, T in units of the combined error, z = (A - B)/sqrt(eA^2+eB^2).
CPU = LAMMPS child-process CPU seconds (run.json) + granpost CPU.  Also printed: A's CPU projected to a
fixed transient of ``--t-fixed-projection`` d/V at its measured CPU per d/V (flagged as a projection).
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
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from lammps_inputs import runner, scene  # noqa: E402
from benchmarks._scenes import density, parse_psi  # noqa: E402,F401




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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--e", type=float, default=0.9)
    ap.add_argument("--psi", default="pi/3")
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--t-fixed", type=float, default=200.0, help="A: total simulated time (fixed)")
    ap.add_argument("--t-max", type=float, default=200.0, help="B: maximum simulated time")
    ap.add_argument("--t-production", type=float, default=50.0)
    ap.add_argument("--window", type=float, default=60.0)
    ap.add_argument("--tol", type=float, default=0.15)
    ap.add_argument("--thesis-kn", type=float, default=2e5)
    ap.add_argument("--thesis-dump-every", type=int, default=1000)
    ap.add_argument("--t-fixed-projection", type=float, default=1000.0)
    ap.add_argument("--slices", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", choices=["A", "B", "C"], default=None)
    ap.add_argument("--no-c", action="store_true", help="skip run C")
    ap.add_argument("-o", "--outdir", default="results/bench_cost")
    a = ap.parse_args(argv)
    psi = parse_psi(a.psi)
    out = Path(a.outdir)
    out.mkdir(parents=True, exist_ok=True)
    base = dict(e=a.e, psi=psi, H=18.0, Lx=20.0 * a.scale, Lz=10.0 * a.scale, **density(psi, a.scale),
                init="linear", seed=a.seed, t_production=a.t_production, steady_window=a.window, steady_tol=a.tol,
                threads=a.threads)
    setups = {
        "A": dict(base, kn=a.thesis_kn, t_max=a.t_fixed, steady_check=False, dump_every=a.thesis_dump_every),
        "B": dict(base, kn=None, t_max=a.t_max, steady_check=True, dump_every=None),
        # C: the project's k_n and output interval on A's fixed time window (isolates the stiffness choice
        # from the steady detection when the flow is still drifting slowly)
        "C": dict(base, kn=None, t_max=a.t_fixed, steady_check=False, dump_every=None),
    }
    res = {}
    for lab, params in setups.items():
        if (a.only and lab != a.only) or (lab == "C" and a.no_c):
            continue
        d = out / lab
        if not (d / "scene.json").exists():
            scene.make_scene(params, d)
        logf = open(d / "runner.log", "a")
        st = runner.run(d, threads=a.threads, log=lambda m: (logf.write(m + "\n"), logf.flush()))
        logf.close()
        sc = json.loads((d / "scene.json").read_text())
        prof, cpu_post, wall_post = granpost_profile(d, a.slices)
        sim_t = st["step"] * sc["dt"]
        res[lab] = {"kn": sc["kn"], "dt": sc["dt"], "N": sc["N"], "status": st["status"],
                    "transient_end": st["transient_end"], "t_total": sim_t, "cpu_lammps": st["cpu_seconds"],
                    "wall_lammps": st["wall_seconds"], "cpu_post": cpu_post, "atom_steps_per_s": st["atom_steps_per_s"],
                    "cpu_per_dV": st["cpu_seconds"] / sim_t, "dumps": st["production"].get("dump_steps"),
                    "dump_every": st["production"]["dump_every"], "reason": st.get("reason"),
                    "T_mean": prof.scalars.get("T_mean"), "T_mean_err": prof.scalars.get("T_mean_err")}
        res[lab]["profile"] = {k: (np.asarray(prof.fields[k]).tolist(), np.asarray(prof.errors.get(k, np.full_like(
            prof.fields[k], np.nan))).tolist()) for k in ("y", "nu", "u", "T")}
        print(f"{lab}: kn={sc['kn']:.4g} dt={sc['dt']:.4g} N={sc['N']} status={st['status']} transient "
              f"{st['transient_end']:.1f} d/V, total {sim_t:.1f} d/V; LAMMPS cpu {st['cpu_seconds']:.0f} s "
              f"({st['cpu_seconds'] / sim_t:.3g} s per d/V), {st['atom_steps_per_s']:.3g} atom-steps/s; dumps every "
              f"{st['production']['dump_every']} steps ({st['production'].get('dump_steps')}); granpost cpu "
              f"{cpu_post:.0f} s", flush=True)
        (out / "results.json").write_text(json.dumps(res, indent=2))
    def compare(X, Y, lx, ly):
        print(f"\nprofile difference z = ({lx} - {ly})/sqrt(e{lx}^2 + e{ly}^2) over the slices:")
        summ = {}
        for k in ("nu", "u", "T"):
            va, ea = map(np.asarray, X["profile"][k])
            vb, eb = map(np.asarray, Y["profile"][k])
            z = (va - vb) / np.sqrt(ea ** 2 + eb ** 2)
            z = z[np.isfinite(z)]
            summ[k] = {"max_abs_z": float(np.max(np.abs(z))), "rms_z": float(np.sqrt(np.mean(z ** 2))),
                       "frac_abs_z_lt_2": float(np.mean(np.abs(z) < 2)), "max_abs_diff": float(np.nanmax(np.abs(va - vb)))}
            print(f"  {k}: max|z| = {summ[k]['max_abs_z']:.2f}, rms z = {summ[k]['rms_z']:.2f}, "
                  f"|z|<2 in {100 * summ[k]['frac_abs_z_lt_2']:.0f} % of slices, max|{lx}-{ly}| = {summ[k]['max_abs_diff']:.3g}")
        return summ

    if "A" in res and "C" in res:
        res["summary_AC"] = {"z": compare(res["A"], res["C"], "A", "C")}
        print(f"T_mean: A {res['A']['T_mean']:.5g} +- {res['A']['T_mean_err']:.2g}, C {res['C']['T_mean']:.5g} +- "
              f"{res['C']['T_mean_err']:.2g}; CPU A/C = {(res['A']['cpu_lammps'] + res['A']['cpu_post']) / (res['C']['cpu_lammps'] + res['C']['cpu_post']):.2f}")
        (out / "results.json").write_text(json.dumps(res, indent=2))
    if "A" in res and "B" in res:
        A, B = res["A"], res["B"]
        summ = compare(A, B, "A", "B")
        cA = A["cpu_lammps"] + A["cpu_post"]
        cB = B["cpu_lammps"] + B["cpu_post"]
        proj = A["cpu_per_dV"] * (a.t_fixed_projection + a.t_production) + A["cpu_post"]
        print(f"\nCPU (LAMMPS + granpost): A {cA:.0f} s, B {cB:.0f} s, ratio A/B = {cA / cB:.2f} (as run)")
        print(f"projection (not run): A with a fixed {a.t_fixed_projection:g} d/V transient at its measured "
              f"{A['cpu_per_dV']:.3g} s/d/V: {proj:.0f} s, ratio {proj / cB:.1f}")
        print(f"T_mean: A {A['T_mean']:.5g} +- {A['T_mean_err']:.2g}, B {B['T_mean']:.5g} +- {B['T_mean_err']:.2g}")
        res["summary"] = {"z": summ, "cpu_A": cA, "cpu_B": cB, "ratio": cA / cB, "projection_A": proj,
                          "projection_ratio": proj / cB}
        (out / "results.json").write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
