"""Benchmark of granpost's coarse-graining: particle-frames per second from dump files, side by side with

  (a) the raw read of the same files (decompress + parse every frame, nothing else): the I/O limit;
  (b) a straightforward MDAnalysis per-frame loop (Universe over the atom dumps, ``np.loadtxt`` for the
      contact dumps, plain Python loops over particles, contacts and slices computing the same sums:
      sphere-slab volumes, mass, momentum, second moments, contact stress split along the branch vector);

and the peak memory of the end-to-end run for two trajectory lengths (child processes: ``ru_maxrss`` and
the ``tracemalloc`` peak), which must not grow with the number of frames (granpost keeps O(log n) blocking
state plus a few floats per frame for the per-frame time series: space-averaged T, half-gap momenta).

    ./run python benchmarks/coarse_grain.py [RUN_DIR] [--baseline-frames 8] [--slices 20]

Without RUN_DIR a thesis-size scene (N = 3132, 20 x 10, H = 18, psi = pi/5, e = 0.7, soft k_n = 2000) is made
with the project's scene generator and run briefly (about a minute of CPU) into a temporary folder.
Times are CPU seconds of this process (``time.process_time``; the machine is shared), wall seconds beside.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402

from granpost.dumpio import iter_dump, numbered_files, read_raw  # noqa: E402

CASE = {"e": 0.7, "psi": math.pi / 5, "H": 18.0, "Lx": 20.0, "Lz": 10.0, "N": 3132, "init": "linear", "seed": 1,
        "kn": 2000.0, "nc": 50, "t_max": 60.0, "t_production": 30.0, "steady_window": 20.0, "steady_tol": 0.3,
        "dump_every": 100, "sample_time": 0.2, "ranks": 1, "threads": 1}


def make_run(folder: Path) -> Path:
    (folder / "case.json").write_text(json.dumps(CASE))
    rd = folder / "R"
    for cmd in (["scene", "--params", str(folder / "case.json"), "-o", str(rd)], ["run", str(rd)]):
        subprocess.run([sys.executable, "-m", "lammps_inputs", *cmd], check=True, cwd=ROOT,
                       stdout=subprocess.DEVNULL)
    return rd


def subset_run(src: Path, dst: Path, n_frames: int) -> Path:
    """A run directory with the first n_frames dump files of src (symlinks), scene.json and the deck."""
    (dst / "dump").mkdir(parents=True, exist_ok=True)
    for name in ("scene.json", "in.couette"):
        if (src / name).exists():
            os.symlink((src / name).resolve(), dst / name)
    for pat in ("atoms.*", "contacts.*"):
        for p in numbered_files(src / "dump", pat)[:n_frames]:
            os.symlink(p.resolve(), dst / "dump" / p.name)
    return dst


def timed(fn, *a, **k):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn(*a, **k)
    return out, time.process_time() - c0, time.perf_counter() - w0


# ------------------------------------------------------------------ (b) the naive MDAnalysis loop
def _cap_below(b, y, R):
    """Fraction of a sphere (centre y, radius R) below the plane at height b."""
    t = (b - y) / R
    if t <= -1:
        return 0.0
    if t >= 1:
        return 1.0
    return 0.5 + 0.75 * t - 0.25 * t ** 3


def mda_naive(atom_files, contact_files, H, n_slices):
    import warnings

    import MDAnalysis as mda

    warnings.filterwarnings("ignore")
    ds = H / n_slices
    ylo = next(iter_dump(atom_files[0])).box[1, 0]  # MDAnalysis shifts positions by the box corner
    u = mda.Universe(str(atom_files[0]), [str(p) for p in atom_files], topology_format="LAMMPSDUMP",
                     format="LAMMPSDUMP", lammps_coordinate_convention="unscaled", additional_columns=["radius"])
    area = None
    nu = np.zeros(n_slices)
    mom = np.zeros((n_slices, 3))
    mass = np.zeros(n_slices)
    vv = np.zeros((n_slices, 3, 3))
    cst = np.zeros((n_slices, 3, 3))
    types = u.atoms.types
    rows = 0
    for ts, cf in zip(u.trajectory, contact_files):
        pos = u.atoms.positions
        vel = u.atoms.velocities
        rad = ts.data["radius"]
        if area is None:
            area = ts.dimensions[0] * ts.dimensions[2]
        rows += len(pos)
        for i in range(len(pos)):
            if types[i] != "1":
                continue
            y = pos[i, 1] + ylo
            R = rad[i]
            m = math.pi * 4 / 3 * R ** 3
            for k in range(n_slices):
                w = _cap_below((k + 1) * ds, y, R) - _cap_below(k * ds, y, R)
                if w > 0:
                    nu[k] += w * m
                    mass[k] += w * m
                    for a in range(3):
                        mom[k, a] += w * m * vel[i, a]
                        for b in range(3):
                            vv[k, a, b] += w * m * vel[i, a] * vel[i, b]
        c = np.loadtxt(cf, skiprows=9, ndmin=2)
        for row in c:
            dy = row[5]
            # branch segment from y1 to y1 - dy: fraction inside each slice (ids are 1..n, sorted by id)
            i1 = int(row[0]) - 1
            y1 = pos[i1, 1] + ylo
            lo, hi = min(y1, y1 - dy), max(y1, y1 - dy)
            for k in range(n_slices):
                a_, b_ = k * ds, (k + 1) * ds
                if hi - lo < 1e-12:
                    frac = 1.0 if a_ <= lo < b_ else 0.0
                else:
                    frac = max(0.0, min(hi, b_) - max(lo, a_)) / (hi - lo)
                if frac > 0:
                    for a in range(3):
                        for b in range(3):
                            cst[k, a, b] += row[7 + a] * row[4 + b] * frac
    n = len(u.trajectory)
    vs = area * ds
    ubar = mom / mass[:, None]
    T = (np.einsum("kaa->k", vv) / mass - (ubar ** 2).sum(1)) / 3
    sig_yy = (vv[:, 1, 1] - mass * ubar[:, 1] ** 2 + cst[:, 1, 1]) / vs / n
    return {"nu": nu / vs / n, "T": T, "sigma_yy": sig_yy}, rows


# ------------------------------------------------------------------ child: memory of one end-to-end run
def child(run_dir: str, slices: int) -> None:
    import tracemalloc

    from granpost.profile import profile_run

    tracemalloc.start()
    prof, an = profile_run(run_dir, n_slices=slices)
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(json.dumps({"frames": an.n_frames, "tracemalloc_peak_MB": peak / 2 ** 20,
                      "maxrss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir", nargs="?")
    ap.add_argument("--baseline-frames", type=int, default=8)
    ap.add_argument("--slices", type=int, default=20)
    ap.add_argument("--_child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._child:
        child(args._child, args.slices)
        return 0
    import warnings

    warnings.filterwarnings("ignore")
    from granpost.profile import profile_run

    tmp = tempfile.TemporaryDirectory(prefix="gp_bench_")
    if args.run_dir:
        rd = Path(args.run_dir)
    else:
        print("making a thesis-size run with lammps_inputs (about a minute) ...", flush=True)
        rd = make_run(Path(tmp.name))
    scene = json.loads((rd / "scene.json").read_text())
    atoms = numbered_files(rd / "dump", "atoms.*")
    contacts = numbered_files(rd / "dump", "contacts.*")
    nf = len(atoms)
    rows_per_frame = next(iter_dump(atoms[0])).data.shape[0]
    n_contacts = read_raw(contacts[:20])[1] / min(20, nf)
    print(f"run: {rd}  frames = {nf}, atoms/frame = {rows_per_frame} (N = {scene['N']} flowing), "
          f"~{n_contacts:.0f} contacts/frame, {args.slices} slices")
    pf = nf * rows_per_frame

    # warm the page cache, then (a) raw read of atoms + contacts
    read_raw(atoms), read_raw(contacts)
    (_, cpu_raw, wall_raw) = timed(lambda: (read_raw(atoms), read_raw(contacts)))
    # end to end
    (prof, an), cpu_gp, wall_gp = timed(profile_run, rd, n_slices=args.slices)
    # (b) the naive MDAnalysis loop on the first frames
    nb = min(args.baseline_frames, nf)
    (base, rows_b), cpu_b, wall_b = timed(mda_naive, atoms[:nb], contacts[:nb], scene["H"], args.slices)
    # cross-check the baseline computes the same nu (first frames vs all: same scene, loose)
    sub = Path(tmp.name) / "sub_base"
    p_b, _ = profile_run(subset_run(rd, sub, nb), n_slices=args.slices)
    nu_dev = float(np.max(np.abs(base["nu"] - p_b["nu"])))

    rate = lambda n, c: n / c  # noqa: E731
    r_raw, r_gp, r_b = rate(pf, cpu_raw), rate(pf, cpu_gp), rate(nb * rows_per_frame, cpu_b)
    print()
    print(f"{'method':52s} {'frames':>7s} {'CPU s':>8s} {'wall s':>8s} {'particle-frames/s (CPU)':>24s}")
    print(f"{'(a) raw read: decompress + parse atoms + contacts':52s} {nf:7d} {cpu_raw:8.2f} {wall_raw:8.2f} {r_raw:24.3g}")
    print(f"{'granpost end-to-end (profile_run, all fields+errors)':52s} {nf:7d} {cpu_gp:8.2f} {wall_gp:8.2f} {r_gp:24.3g}")
    print(f"{'(b) naive MDAnalysis per-frame loop':52s} {nb:7d} {cpu_b:8.2f} {wall_b:8.2f} {r_b:24.3g}")
    print(f"granpost / baseline = {r_gp / r_b:.1f}x (target >= 10x);  raw read / granpost = {r_raw / r_gp:.2f}x "
          f"(target <= 3x);  baseline nu agrees with granpost to {nu_dev:.1e}")

    # memory for two trajectory lengths, each in a fresh process
    print()
    print(f"{'peak memory, end-to-end':30s} {'frames':>7s} {'tracemalloc peak MB':>20s} {'ru_maxrss MB':>13s}")
    mem = []
    for n in (max(2, nf // 4), nf):
        d = subset_run(rd, Path(tmp.name) / f"sub_{n}", n)  # same files apart from the number of frames
        out = subprocess.run([sys.executable, __file__, "--_child", str(d), "--slices", str(args.slices)],
                             capture_output=True, text=True, check=True)
        m = json.loads(out.stdout.strip().splitlines()[-1])
        mem.append(m)
        print(f"{'':30s} {m['frames']:7d} {m['tracemalloc_peak_MB']:20.2f} {m['maxrss_MB']:13.1f}")
    print(f"tracemalloc peak ratio (x{mem[1]['frames'] / mem[0]['frames']:.0f} frames): "
          f"{mem[1]['tracemalloc_peak_MB'] / mem[0]['tracemalloc_peak_MB']:.2f}")
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
