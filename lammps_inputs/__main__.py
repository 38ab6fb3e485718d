"""Command lines of the Couette DEM package.

    python -m lammps_inputs scene --params case.json -o RUN_DIR
    python -m lammps_inputs run RUN_DIR [--ranks R] [--threads T] [--t-max T]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lammps_inputs", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("scene", help="write data.couette, in.couette and scene.json for a case")
    a.add_argument("--params", required=True, help="JSON file with the case keys (docs/CONTRACTS.md)")
    a.add_argument("-o", "--outdir", required=True, help="run directory to create")
    b = sub.add_parser("run", help="run (or resume) LAMMPS to a steady state and through production")
    b.add_argument("rundir")
    b.add_argument("--ranks", type=int, default=None, help="MPI ranks (default: the case's 'ranks')")
    b.add_argument("--threads", type=int, default=None, help="OpenMP threads per rank (default: the case's)")
    b.add_argument("--t-max", type=float, default=None, help="maximum simulated time in d/V (default: the case's)")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "scene":
            from .scene import make_scene

            try:
                params = json.loads(Path(args.params).read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise ValueError(f"--params {args.params}: cannot read a JSON object ({exc})") from None
            sc = make_scene(params, args.outdir)
            print(f"scene written to {args.outdir}: N = {sc['N']}, glued {sc['n_glued_bottom']} + "
                  f"{sc['n_glued_top']}, box {sc['Lx']:.6g} x {sc['H'] + 2:.6g} x {sc['Lz']:.6g}, psi = "
                  f"{sc['psi']:.6g}, nu_bar = {sc['nu_bar']:.4g}, k_n = {sc['kn']:.4g} ({sc['stiffness']['source']}), "
                  f"dt = {sc['dt']:.4g}")
            for n in sc.get("notes", []):
                print("note:", n)
        else:
            from .runner import run

            st = run(args.rundir, ranks=args.ranks, threads=args.threads, t_max=args.t_max)
            print(f"status: {st['status']}")
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
