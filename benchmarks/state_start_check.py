"""A continuation start (scene init "state") at the SAME e must continue its source: the check on a real run.

    ./run python benchmarks/state_start_check.py SOURCE_RUN --chunk K --out DIR [--T 100] [--window 50]

Makes (once) in DIR a scene with the source's parameters but ``init = "state"`` from the source's chunk K (same e,
k_n, nc, so the same contact model and dt), runs it ``--T`` d/V (chunks of the source's length) and prints

* sample by sample, the relative difference of T_mean (the runner's mass-weighted local temperature) between the
  continuation at lag t and the source at t_K + t, where the source has samples there: the same state, forces and
  dashpots give the same trajectory up to roundoff (the atoms sit in another order in memory), which the flow's
  chaos amplifies at its own rate;
* T_mean over the continuation's first ``--window`` d/V against the source's ``--window`` d/V before t_K and,
  where it has them, after t_K, with block errors (8 blocks) and the difference in combined errors.

SOURCE_RUN is only read (scene.json, state.json, restart/rst.K, chunks/): give a copy of a run another process
may still extend.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from lammps_inputs import runner, scene
from lammps_inputs.steady import mean_err


def series(d: Path):
    sc = json.loads((d / "scene.json").read_text())
    st = json.loads((d / "state.json").read_text())
    return sc, st, runner.load_series(d, len(st["chunks"]), sc)


def make_and_run(src: Path, k: int, out: Path, T: float) -> None:
    if not (out / "scene.json").exists():
        sp = json.loads((src / "scene.json").read_text())["params"]
        p = {key: v for key, v in sp.items() if key not in ("init", "state_from", "state_chunk")}
        src_sc = json.loads((src / "scene.json").read_text())
        p.update(init="state", state_from=str(src), state_chunk=k, kn=float(src_sc["kn"]), t_max=T,
                 t_production=min(10.0, 0.1 * T), steady_window=0.5 * T, steady_check=False, production_samples=2,
                 chunk_time=float(src_sc["deck"]["chunk_time"]))
        scene.make_scene(p, out)
    runner.run(out, log=lambda m: None)


def report(src: Path, out: Path, window: float) -> None:
    ssc, sst, S = series(src)
    csc, cst, C = series(out)
    ss = csc["state_source"]
    t0 = ss["time"]
    print(f"# source {ss['path']} chunk {ss['chunk']} (t_K = {t0:.6g} d/V, e = {ss['e']:g}, k_n = {ss['kn']:.6g}); "
          f"continuation {out}: e = {csc['e']:g}, k_n = {csc['kn']:.6g}, dt = {csc['dt']:.6g} (source {ssc['dt']:.6g}); "
          f"N = {csc['N']}; continuation LAMMPS CPU {cst['cpu_seconds']:.1f} s to t = {C['t'][-1]:.5g}")
    i0 = int(np.searchsorted(S["t"], t0 + 1e-9))
    n = min(len(C["t"]), len(S["t"]) - i0)
    if n > 0:
        lag_ok = np.allclose(C["t"][:n] + t0, S["t"][i0:i0 + n], rtol=1e-12, atol=1e-9)
        rel = np.abs(C["T_mean"][:n] / S["T_mean"][i0:i0 + n] - 1.0)
        print(f"# sample by sample over the {n} common samples (times aligned: {lag_ok}): lag, |T_cont/T_source - 1|")
        for lag in (0.2, 1, 2, 5, 10, 20, 50, 100, 200):
            j = int(np.searchsorted(C["t"][:n], lag))
            if j < n:
                print(f"  {C['t'][j]:8.2f} {rel[j]:10.2e}")
        print(f"  largest over all {n}: {rel.max():.2e}")
    m_c, e_c = mean_err(C["T_mean"][C["t"] <= window], 8)
    print(f"# T_mean over windows of {window:g} d/V (8 block means)")
    print(f"  continuation [0, {window:g}]: {m_c:.5e} +- {e_c:.2e}")
    for lo, hi in ((t0 - window, t0), (t0, t0 + window)):
        w = (S["t"] > lo) & (S["t"] <= hi)
        if w.sum() < 16 or S["t"][w][-1] < hi - 1.0:
            print(f"  source [{lo:.6g}, {hi:.6g}]: not covered by the source")
            continue
        m_s, e_s = mean_err(S["T_mean"][w], 8)
        print(f"  source [{lo:.6g}, {hi:.6g}]: {m_s:.5e} +- {e_s:.2e}; continuation - source = "
              f"{(m_c - m_s) / math.hypot(e_c, e_s):+.2f} combined errors")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("source", type=Path)
    ap.add_argument("--chunk", type=int, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--T", type=float, default=100.0)
    ap.add_argument("--window", type=float, default=50.0)
    a = ap.parse_args(argv)
    make_and_run(a.source, a.chunk, a.out, a.T)
    report(a.source, a.out, a.window)


if __name__ == "__main__":
    main()
