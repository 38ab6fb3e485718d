"""Issue 14, question 6: how much flowing-sphere material sits in the wall pockets, and which nu_bar the theory gets.

    ./run python benchmarks/pocket_content.py RUN_DIR [RUN_DIR ...]

RUN_DIR is a finished lammps_inputs run folder (scene.json, run.json, dump/atoms.*.gz of the production window).
Per production frame, each flowing sphere (radius R, centre height y_c) contributes the exact volume of its cap
below y = 0 (bottom pockets) and above y = H (top pockets):  h = R - y_c clipped to [0, 2R],
V = pi h^2 (3R - h)/3.  Reported (block errors of the frame series, granpost.blocking.reblock):

* ``n_pocket``: pocket material per wall in sphere volumes (V_pocket / (pi/6)), bottom and top;
* ``fill``: V_pocket / (A delta_m), the fraction of the material-accessible pocket volume that is occupied
  (delta_m = lammps_inputs.geometry.hex_pocket_depth: volume per unit area below y = 0 that flowing material can
  reach); ``n_c<0``: spheres whose centre lies below y = 0 (above H);
* ``nu_[0,H]`` = (N pi/6 - V_bottom - V_top)/(A H): the mean concentration on [0, H] -- the mass the theory's
  constraint int_0^H nu dy = nu_bar H holds; identical to the DEM profile's mean nu (exact sphere-slab volumes,
  granpost.fields), which is printed beside it as a check when profiles.h5 sits next to the run;
* ``nu_bar scene`` = N pi/6 / (A (H + 2 delta_c)) (scene.json); the relative difference of the two, and the
  pocket content per area ``p`` for which the scene's definition would be exact (p* = nu_bar delta_c) --
  the "baseline" the measured content is compared with.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from granpost.blocking import reblock
from granpost.compare import dem_mean_nu
from granpost.dumpio import ATOM_COLUMNS, iter_dumps, numbered_files
from lammps_inputs.formats import SPHERE_VOLUME as SPHERE_VOL, TYPE_FLOW
from lammps_inputs.geometry import hex_centre_pocket_depth, hex_pocket_depth


def cap_volume_below(y_c: np.ndarray, R: np.ndarray, plane: float) -> np.ndarray:
    """Volume of each sphere (centre height y_c, radius R) below the plane y = plane (exact spherical cap)."""
    h = np.clip(plane - (y_c - R), 0.0, 2.0 * R)
    return math.pi * h * h * (3.0 * R - h) / 3.0


def pocket_series(run: Path):
    """Per production frame: bottom/top pocket volume, number of centres beyond the wall planes, N, area."""
    sc = json.loads((run / "scene.json").read_text())
    H = float(sc["H"])
    files = numbered_files(run / "dump", "atoms.*.gz")
    if not files:
        raise FileNotFoundError(f"{run}/dump: no atoms.*.gz production dumps")
    rows, area = [], None
    for fr in iter_dumps(files, ATOM_COLUMNS):
        flow = fr.col("type").astype(int) == TYPE_FLOW
        y, R = fr.col("y")[flow], fr.col("radius")[flow]
        area = (fr.box[0, 1] - fr.box[0, 0]) * (fr.box[2, 1] - fr.box[2, 0])
        Vb = cap_volume_below(y, R, 0.0).sum()
        Vt = cap_volume_below(-y, R, -H).sum()  # above y = H  <=>  below -H in -y
        vol = (4.0 / 3.0 * math.pi * R ** 3).sum()
        rows.append((fr.timestep, Vb, Vt, (y < 0).sum(), (y > H).sum(), vol))
    return sc, np.asarray(rows, float), area


def analyse(run: Path) -> dict:
    sc, S, area = pocket_series(run)
    H, psi, N = float(sc["H"]), float(sc["psi"]), int(sc["N"])
    if sc.get("wall", "hex") != "hex":
        raise ValueError(f"{run}: wall {sc.get('wall')!r}: delta_m is computed for hexagonal walls only")
    dm = hex_pocket_depth(round(psi, 15), n_grid=0.02)
    dc = hex_centre_pocket_depth(round(psi, 15))
    vol = S[:, 5]
    nuH = (vol - S[:, 1] - S[:, 2]) / (area * H)
    series = np.column_stack([S[:, 1] / SPHERE_VOL, S[:, 2] / SPHERE_VOL, S[:, 1] / (area * dm),
                              S[:, 2] / (area * dm), S[:, 3], S[:, 4], nuH])
    b = reblock(series, min_blocks=4)
    out = dict(run=run, e=sc["e"], psi=psi, N=N, H=H, area=area, frames=len(S), delta_m=dm, delta_c=dc,
               nu_bar=float(sc["nu_bar"]), val=b.value, err=b.err,
               p_star=float(sc["nu_bar"]) * dc)  # pocket volume per area for which the scene's nu_bar is exact
    prof = run.parent / "profiles.h5"
    out["nu_profile"] = math.nan
    if prof.exists():
        out["nu_profile"] = dem_mean_nu(prof, H)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    a = ap.parse_args(argv)
    print("# pocket content of finished DEM runs (production frames; +- block error of the frame series)")
    print("# n_pocket = pocket material in sphere volumes per wall; fill = V/(A delta_m); p = V/A per wall;")
    print("# p* = nu_bar delta_c: the pocket content per area that makes the scene's nu_bar the [0,H] mean")
    hdr = (f"{'run':48s} {'e':>5s} {'psi':>5s} {'N':>5s} {'H':>4s} {'fr':>3s} {'n_pocket bot':>14s} "
           f"{'n_pocket top':>14s} {'fill bot':>13s} {'fill top':>13s} {'n_c<0 b/t':>11s} {'p (d)':>15s} "
           f"{'p* (d)':>7s} {'nu_[0,H]':>17s} {'nu_bar scene':>12s} {'rel diff':>16s} {'nu profile':>10s}")
    print(hdr)
    for run in a.runs:
        r = analyse(run)
        v, s = r["val"], r["err"]
        p = 0.5 * (v[0] + v[1]) * SPHERE_VOL / r["area"]
        sp = 0.5 * math.hypot(s[0], s[1]) * SPHERE_VOL / r["area"]
        rel, srel = v[6] / r["nu_bar"] - 1.0, s[6] / r["nu_bar"]
        name = "/".join(run.parts[-3:]) if run.name == "run" else run.name
        print(f"{name[-48:]:48s} {r['e']:5.2f} {r['psi']:5.3f} {r['N']:5d} {r['H']:4.0f} {r['frames']:3d} "
              f"{v[0]:7.2f}+-{s[0]:5.2f} {v[1]:7.2f}+-{s[1]:5.2f} {v[2]:6.3f}+-{s[2]:5.3f} {v[3]:6.3f}+-{s[3]:5.3f} "
              f"{v[4]:5.1f}/{v[5]:5.1f} {p:7.4f}+-{sp:6.4f} {r['p_star']:7.4f} {v[6]:8.5f}+-{s[6]:7.5f} "
              f"{r['nu_bar']:12.5f} {100*rel:+7.2f}+-{100*srel:4.2f}% {r['nu_profile']:10.5f}")
        print(f"#   delta_m = {r['delta_m']:.4f}, delta_c = {r['delta_c']:.4f}, area = {r['area']:.3f}")


if __name__ == "__main__":
    main()
