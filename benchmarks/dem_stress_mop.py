"""Slice stresses from every sample inside LAMMPS (method of planes) against granpost's snapshot stress.

    python benchmarks/dem_stress_mop.py run    [-o DIR]   # the small run (resumable), ~15 s of LAMMPS CPU
    python benchmarks/dem_stress_mop.py report [-o DIR]   # granpost on its dumps, and the comparison

Scene: the tests' small Couette scene (psi = pi/3, e = 0.95, H = 8, box ~5.2 x 6, nu_bar = 0.35, k_n = 1000),
linear start, fixed 200 d/V transient, 200 d/V production with a dump every 0.5 d/V (400 frames).  Both
estimators see the same production window:
- ``stress/mop/profile`` (``lammps_inputs.deck.stress_profile_lines``): kinetic + configurational momentum flux
  through the slice-boundary planes, evaluated once per sample interval (0.2 d/V), averaged in LAMMPS;
- granpost's branch-split (Babic) contact + kinetic stress per slice on the 400 dump snapshots.
In a steady Couette flow sigma_yy and sigma_xy are uniform across the gap and equal the walls' (momentum
balance); the walls' time series (every nc/5 steps) is the most precise reference.  Printed per slice/plane:
value and block error of each method and its deviation from the walls' mean in units of the combined error; and
each method's CPU (LAMMPS Modify share of the stress compute, granpost's CPU, dump writing).
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from lammps_inputs import deck, runner, scene

PARAMS = dict(e=0.95, psi=math.pi / 3, H=8.0, Lx=6.0, Lz=5.0, nu_bar=0.35, seed=3, kn=1000.0, init="linear",
              t_max=400.0, t_production=200.0, steady_window=50.0, steady_tol=0.2, chunk_time=25.0,
              steady_check=False, dump_every=None, production_samples=400)


def run(out: Path) -> dict:
    if not (out / "scene.json").exists():
        sc = scene.make_scene(PARAMS, out)
        # the method-of-planes stress is not in the default deck: add it after the slice averages
        d = sc["deck"]
        deck_txt = (out / "in.couette").read_text()
        anchor = "# ---- per-atom pair virial summed per slice"
        mop = deck.stress_profile_lines(d["slice_lo"], (d["slice_hi"] - d["slice_lo"]) / d["n_slices"],
                                        d["sample_every"], d["sample_every"])
        (out / "in.couette").write_text(deck_txt.replace(anchor, mop + "\n" + anchor, 1))
    with open(out / "runner.log", "a") as fh:
        return runner.run(out, log=lambda m: (fh.write(m + "\n"), fh.flush()))


def report(out: Path):
    from granpost.profile import profile_run

    st = json.loads((out / "run.json").read_text())
    sc = json.loads((out / "scene.json").read_text())
    s = runner.load_series(out, len(st["chunks"]), sc)
    t0 = st["production"]["t0"]
    sel = s["t"] > t0 + 1e-12
    mop = runner.mop_profile(s, sel, n_blocks=10)
    vir = runner.mop_profile(s, sel, n_blocks=10, source="vir")
    vir["y"] = s["mop_y"][:-1] + 0.5 * np.diff(s["mop_y"])      # slice centres (planes are the slice boundaries)
    pv = st["production_values"]
    wall = {"sigma_yy": 0.5 * (pv["sigma_bottom"] + pv["sigma_top"]),
            "sigma_yy_err": 0.5 * math.hypot(pv["sigma_bottom_err"], pv["sigma_top_err"]),
            "sigma_xy": 0.5 * (pv["tau_bottom"] + pv["tau_top"]),
            "sigma_xy_err": 0.5 * math.hypot(pv["tau_bottom_err"], pv["tau_top_err"])}
    c0 = time.process_time()
    prof, _ = profile_run(out, n_slices=sc["deck"]["n_slices"] - 1)
    gp_cpu = time.process_time() - c0
    print(f"# {out}: production t = [{t0:.0f}, {st['production']['t1']:.0f}], {st['production']['dump_steps'][2]} dumps; "
          f"walls: sigma_yy = {wall['sigma_yy']:.5g} +- {wall['sigma_yy_err']:.2g}, sigma_xy = {wall['sigma_xy']:.5g} "
          f"+- {wall['sigma_xy_err']:.2g}")
    for k in ("sigma_yy", "sigma_xy"):
        w, we = wall[k], wall[k + "_err"]
        print(f"\n{k}: method of planes (plane y) | per-atom virial (slice y) | granpost snapshots (slice y); "
              f"value +- error (rel. error), z vs walls")
        occ = (mop["y"] > 0.2) & (mop["y"] < sc["H"] - 0.2)
        for y, v, e in zip(mop["y"][occ], mop[k][occ], mop[k + "_err"][occ]):
            print(f"  MoP  y = {y:6.2f}: {v:.5g} +- {e:.2g} ({100 * e / abs(w):.1f} %), z = {(v - w) / math.hypot(e, we):+.1f}")
        vocc = (vir["y"] > 0.2) & (vir["y"] < sc["H"] - 0.2)
        for y, v, e in zip(vir["y"][vocc], vir[k][vocc], vir[k + "_err"][vocc]):
            print(f"  vir  y = {y:6.2f}: {v:.5g} +- {e:.2g} ({100 * e / abs(w):.1f} %), z = {(v - w) / math.hypot(e, we):+.1f}")
        g, ge, gy = prof.fields[k], prof.errors[k], prof.fields["y"] if "y" in prof.fields else prof.y
        for y, v, e in zip(gy, g, ge):
            print(f"  snap y = {y:6.2f}: {v:.5g} +- {e:.2g} ({100 * e / abs(w):.1f} %), z = {(v - w) / math.hypot(e, we):+.1f}")
        rm = np.median(mop[k + "_err"][occ]) / abs(w)
        rg = np.median(ge) / abs(w)
        rv = np.median(vir[k + "_err"][vocc]) / abs(w)
        print(f"  median relative error per slice: MoP {100 * rm:.2f} %, virial {100 * rv:.2f} %, snapshots {100 * rg:.2f} % "
              f"(walls {100 * we / abs(w):.2f} %)")
    print(f"\nCPU: granpost on {st['production']['dump_steps'][2]} dumps {gp_cpu:.1f} s; LAMMPS run {st['cpu_seconds']:.1f} s; "
          f"LAMMPS Modify share per chunk (stress computes, slices, wall forces, dumps): "
          + ", ".join(f"{m:.0f} %" for m in _modify_shares(out, st)))


def _modify_shares(out: Path, st: dict) -> list:
    import re

    shares = []
    for c in st["chunks"]:
        txt = (out / "chunks" / f"log.{c['k']}.lammps").read_text()
        m = re.search(r"^Modify\s*\|.*\|\s*([0-9.]+)\s*$", txt, re.M)
        if m:
            shares.append(float(m.group(1)))
    return shares


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cmd", choices=["run", "report"])
    ap.add_argument("-o", "--outdir", default="/work/scratch/protocol/stress_vir")
    a = ap.parse_args(argv)
    out = Path(a.outdir)
    if a.cmd == "run":
        st = run(out)
        print(f"{out}: {st['status']}, LAMMPS cpu {st['cpu_seconds']:.1f} s")
    else:
        report(out)


if __name__ == "__main__":
    main()
