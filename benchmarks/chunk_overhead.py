"""Restart overhead of the chunked runner: the same run with the old and the new automatic chunk length.

    python benchmarks/chunk_overhead.py [-o DIR] [--t 30]

Scene: the default workflow's case (psi = pi/5, e = 0.9, thesis box 20 x 10, H = 18, nu_bar = 0.45, linear start,
k_n from fr_tol = 0.01, dt = t_c/50), a fixed ``--t`` d/V run (2 d/V of it production, no steady test ending it, steady window t - 2 (so that the window/4 cap does not bind)),
once with chunks of 2e7 atom-steps (the old ``auto_chunk_time``) and once with the new default.  Overhead =
1 - (LAMMPS's own Loop time) / (wall time of the LAMMPS processes + the runner's own CPU between chunks): LAMMPS
start-up, restart read, setup, parsing and the steady test.  CPU seconds are given as well (the machine is shared:
wall times carry the load).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from lammps_inputs import runner, scene


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--outdir", default="/work/scratch/protocol/overhead")
    ap.add_argument("--t", type=float, default=80.0)
    a = ap.parse_args(argv)
    base = dict(e=0.9, psi=3.141592653589793 / 5, H=18.0, Lx=20.0, Lz=10.0, nu_bar=0.45, init="linear", seed=1,
                t_max=a.t, t_production=2.0, steady_window=a.t - 2.0, steady_check=False, dump_every=10 ** 8)
    for label in ("old", "new"):
        d = Path(a.outdir) / label
        if not (d / "scene.json").exists():
            sc = scene.make_scene(base, d)
            if label == "old":   # the old automatic chunk: 2e7 atom-steps, at least 2 d/V
                ct = min(50.0, 0.25 * base["steady_window"], max(2.0, 2.0e7 / sc["atoms"]["n_atoms"] * sc["dt"]))
                scene.make_scene(dict(base, chunk_time=ct), d)
        st = runner.run(d, log=lambda m: None)
        sc = json.loads((d / "scene.json").read_text())
        loop = sum(c["loop_wall"] for c in st["chunks"])
        print(f"{label}: chunk {sc['deck']['chunk_steps']} steps ({sc['deck']['chunk_steps'] * sc['dt']:.3g} d/V), "
              f"{len(st['chunks'])} chunks; LAMMPS wall {st['wall_seconds']:.1f} s (loop {loop:.1f} s), CPU "
              f"{st['cpu_seconds']:.1f} s, runner CPU {st.get('runner_cpu_seconds', 0):.2f} s; overhead "
              f"{100 * st['restart_overhead']:.1f} % (fixed cost per chunk "
              f"{(st['wall_seconds'] + st.get('runner_cpu_seconds', 0) - loop) / len(st['chunks']):.3f} s)", flush=True)


if __name__ == "__main__":
    main()
