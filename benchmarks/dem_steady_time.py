"""Time to steady state of the thesis Couette scene, per initial state, with the project's runner.

    ./run python benchmarks/dem_steady_time.py [--cases "0.92,pi/5;0.7,pi/3"] [--inits rest,linear]
        [--scale 1.0] [--t-max 1500] [--window 100] [--threads 1] [-o results/bench_steady]

Scene: thesis (Section 6.2.2) N = 3132 flowing spheres, box 20 x 10 (fitted to the hexagonal lattice), H = 18;
``--scale s`` multiplies Lx and Lz by s, keeping the full scene's realized nu_bar and H, for a cheaper, reduced run.
k_n from the f_r tolerance of the theory's profile (floor k_n/sigma >= 1e5), dt = t_c/50, steady criterion of
``lammps_inputs.steady`` on a window of ``--window`` d/V; a short production (``--t-production``) follows.
Prints, per case and initial state: status, steady window [t0, t1] (t1 = detection time), the wall-clock
and CPU time of LAMMPS, atom-steps/s, and T_mean / stresses on the steady window.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


from lammps_inputs import runner, scene  # noqa: E402
from benchmarks._scenes import density, parse_psi  # noqa: E402,F401




def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="0.92,pi/5;0.7,pi/3", help="'e,psi;e,psi;...'")
    ap.add_argument("--inits", default="rest,linear")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--t-max", type=float, default=1500.0)
    ap.add_argument("--t-production", type=float, default=20.0)
    ap.add_argument("--window", type=float, default=100.0)
    ap.add_argument("--tol", type=float, default=0.1)
    ap.add_argument("--kn", type=float, default=None, help="fixed k_n (default: from the f_r tolerance)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-o", "--outdir", default="results/bench_steady")
    a = ap.parse_args(argv)
    out = Path(a.outdir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for case in a.cases.split(";"):
        e_s, psi_s = case.split(",")
        e, psi = float(e_s), parse_psi(psi_s)
        for init in a.inits.split(","):
            name = f"e{e:g}_psi{psi_s.replace('/', '_')}_{init}_s{a.scale:g}"
            d = out / name
            params = dict(e=e, psi=psi, H=18.0, Lx=20.0 * a.scale, Lz=10.0 * a.scale, **density(psi, a.scale), init=init, seed=a.seed, kn=a.kn, t_max=a.t_max,
                          t_production=a.t_production, steady_window=a.window, steady_tol=a.tol, threads=a.threads)
            if not (d / "scene.json").exists():
                scene.make_scene(params, d)
            sc = json.loads((d / "scene.json").read_text())
            logf = open(d / "runner.log", "a")
            t0 = time.perf_counter()
            st = runner.run(d, threads=a.threads, t_max=a.t_max, log=lambda m: (logf.write(m + "\n"), logf.flush()))
            logf.close()
            w = st.get("steady_window") or [None, None]
            vals = st.get("criteria_values", {})
            row = {"case": name, "e": e, "psi": psi, "init": init, "N": sc["N"], "kn": sc["kn"], "dt": sc["dt"],
                   "status": st["status"], "t0": w[0], "t1": w[1], "transient_end": st.get("transient_end"),
                   "wall_s": st["wall_seconds"], "cpu_s": st["cpu_seconds"], "atom_steps_per_s": st["atom_steps_per_s"],
                   "T_mean": vals.get("T_mean"), "tau": vals.get("tau"), "sigma": vals.get("sigma"),
                   "reason": st.get("reason"), "this_call_s": time.perf_counter() - t0}
            rows.append(row)
            (out / "results.json").write_text(json.dumps(rows, indent=2))
            print(f"{name}: N={sc['N']} kn={sc['kn']:.4g} dt={sc['dt']:.4g} status={st['status']} "
                  f"steady window=[{w[0] if w[0] is None else round(w[0], 1)}, {w[1] if w[1] is None else round(w[1], 1)}] "
                  f"transient_end={st.get('transient_end'):.1f} cpu={st['cpu_seconds']:.0f}s wall={st['wall_seconds']:.0f}s "
                  f"{st['atom_steps_per_s']:.3g} atom-steps/s T_mean={vals.get('T_mean')} tau={vals.get('tau')} "
                  f"sigma={vals.get('sigma')}", flush=True)
            if st["status"] != "steady":
                print(f"   reason: {st.get('reason')}", flush=True)
    print("\n| case | N | k_n | status | steady window t0..t1 (d/V) | CPU s | atom-steps/s | T_mean |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        win = f"{r['t0']:.0f}..{r['t1']:.0f}" if r["t0"] is not None else "-"
        print(f"| {r['case']} | {r['N']} | {r['kn']:.3g} | {r['status']} | {win} | {r['cpu_s']:.0f} | "
              f"{r['atom_steps_per_s']:.3g} | {r['T_mean'] if r['T_mean'] is None else round(r['T_mean'], 5)} |")


if __name__ == "__main__":
    main()
