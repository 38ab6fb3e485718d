"""Slip velocity against slice thickness: the thesis's definition (granpost.derived, (6.13): the bulk profile at
the wall plane) beside the baseline, the wall-adjacent slice's own linear fit (the former definition).

    ./run python benchmarks/slip_slices.py RUN_DIR [--slices 20 40 80] [-o benchmarks/results/slip_slices.txt]

RUN_DIR: a finished LAMMPS run folder (scene.json, run.json, dump/).  The committed tables come from two
thesis-scene runs made with the workflow (20 x 10 box, H = 18, linear start, one seed): e = 0.8, pi/5, N = 3132,
t_max 500, production [300, 500] d/V; e = 0.7, pi/3, nu_bar = 0.44, t_max 400, production [250, 400]; 50 frames
each; both not steady by then (header of each table).  Every slicing reads the
same frames, so the differences between slicings are far below the statistical error if the definition is
slice-independent; the baseline shows what a slice-dependent definition does on the same data.  CPU seconds of
this process (the machine is shared).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from granpost.derived import SLIP_DEFINITION
from granpost.profile import profile_run

ROWS = (("u_w", "u_w (6.13), bulk line at the wall"), ("u_w_slice", "u_w baseline: wall-slice fit"),
        ("nu_0", "nu_0 (bulk line, overlap-weighted)"), ("T_0", "T_0 (bulk line, overlap-weighted)"),
        ("slip_ratio", "R = u_w sigma/(T_0^1/2 tau h)"), ("tau_over_sigma", "tau/sigma"))


def measure(run_dir: Path, slices) -> dict:
    out = {}
    for n in slices:
        t0 = time.process_time()
        p, _ = profile_run(run_dir, n_slices=n)
        out[n] = {k: (float(p.scalars[k]), float(p.scalars[k + "_err"])) for k, _ in ROWS}
        out[n]["cpu"] = time.process_time() - t0
        out[n]["ds"] = float(p.scalars["H"]) / n
    return out


def _head(n: int, ds: float) -> str:
    h = f"{n} slices ({ds:.3g} d)"
    return f"{h:>24s}"


def table(run_dir: Path, res: dict) -> str:
    scene = json.loads((run_dir / "scene.json").read_text())
    run = json.loads((run_dir / "run.json").read_text())
    ns = sorted(res)
    lines = [f"run: N = {scene.get('N')}, {scene.get('Lx', 0):.4g} x {scene.get('Lz', 0):.4g} box, H = {scene.get('H')}, "
             f"e = {scene.get('e')}, psi = {scene.get('psi', 0):.5f}, status {run.get('status')}, production "
             f"{[round(v, 1) for v in run.get('production', {}).get('window', [])]}, frames "
             f"{run.get('production', {}).get('dump_steps', ['?'] * 3)[2]}",
             f"definition: {SLIP_DEFINITION}", "",
             f"{'quantity':40s}" + "".join(_head(n, res[n]["ds"]) for n in ns) + f"{'max spread / err':>18s}"]
    for k, lab in ROWS:
        vals = np.array([res[n][k][0] for n in ns])
        errs = np.array([res[n][k][1] for n in ns])
        cells = "".join(f"{f'{v:.5g} +- {e:.2g}':>24s}" for v, e in zip(vals, errs))
        lines.append(f"{lab:40s}{cells}{np.ptp(vals) / np.nanmax(errs):18.2f}")
    lines.append(f"{'CPU s (coarse-graining, shared machine)':40s}" + "".join(f"{res[n]['cpu']:24.1f}" for n in ns))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--slices", type=int, nargs="+", default=[20, 40, 80])
    ap.add_argument("-o", "--output")
    a = ap.parse_args(argv)
    rd = Path(a.run_dir)
    txt = table(rd, measure(rd, a.slices))
    print(txt)
    if a.output:
        Path(a.output).write_text(txt + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
