"""Command lines of the Couette DEM package.

    python -m lammps_inputs scene --params case.json -o RUN_DIR [--replace]
    python -m lammps_inputs run RUN_DIR [--control run_control.json] [--ranks R] [--threads T] [--cores C]
                                        [--mpi LAUNCHER] [--t-max T]
    python -m lammps_inputs status RESULTS_DIR [--json]
    python -m lammps_inputs write-json --json '{...}' -o FILE      (the workflow's case.json / run_control.json)
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from theory.io import write_json_atomic


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lammps_inputs", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("scene", help="write data.couette, in.couette and scene.json for a case")
    a.add_argument("--params", required=True, help="JSON file with the case keys (docs/CONTRACTS.md)")
    a.add_argument("-o", "--outdir", required=True, help="run directory to create")
    a.add_argument("--replace", action="store_true",
                   help="if OUTDIR holds a scene of other scene keys, remove it (and its LAMMPS run) first; a scene of "
                        "the same scene keys is kept with its run (run-control keys never rebuild a scene)")
    b = sub.add_parser("run", help="run (or resume) LAMMPS to a steady state and through production")
    b.add_argument("rundir")
    b.add_argument("--control", help="run_control.json: t_max, t_production, steady_window, steady_tol, steady_relaxation, dump_every "
                                     "(default: the values recorded in scene.json); a change resumes the run")
    b.add_argument("--ranks", type=int, default=None, help="MPI ranks (default: the case's 'ranks')")
    b.add_argument("--threads", type=int, default=None, help="OpenMP threads per rank (default: the case's)")
    b.add_argument("--cores", type=int, default=None,
                   help="cores granted to this run: ranks x threads are fitted to them (never oversubscribed; "
                        "ignored with --mpi srun, where SLURM's allocation is the layout)")
    b.add_argument("--mpi", default=None, help="MPI launcher, e.g. 'srun' in a SLURM job; 'none' or not given: the wheel's mpiexec "
                                                "(for ranks > 1)")
    b.add_argument("--t-max", type=float, default=None, help="maximum simulated time in d/V (default: the control's)")
    c = sub.add_parser("status", help="progress of every case under a results folder (phase, t, failing steady "
                                      "criteria, CPU so far, ETA)")
    c.add_argument("results", nargs="?", default="results")
    c.add_argument("--json", action="store_true", help="print the table as JSON")
    w = sub.add_parser("write-json", help="write a JSON object given on the command line to a file")
    w.add_argument("--json", required=True, dest="text")
    w.add_argument("-o", "--output", required=True)
    return ap


def _scene(args) -> None:
    import shutil

    from .runcontrol import same_scene
    from .scene import make_scene

    try:
        params = json.loads(Path(args.params).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"--params {args.params}: cannot read a JSON object ({exc})") from None
    out = Path(args.outdir)
    if args.replace and (out / "scene.json").exists():
        old = json.loads((out / "scene.json").read_text())
        if same_scene(old.get("params", {}), params) and all((out / f).exists() for f in ("in.couette", "data.couette")):
            print(f"scene unchanged in {out} (same scene keys): kept, with its LAMMPS run")
            return
        shutil.rmtree(out)
        print(f"scene keys changed: the old scene and its LAMMPS run in {out} were removed")
    sc = make_scene(params, args.outdir)
    print(f"scene written to {args.outdir}: N = {sc['N']}, glued {sc['n_glued_bottom']} + "
          f"{sc['n_glued_top']}, box {sc['Lx']:.6g} x {sc['H'] + 2:.6g} x {sc['Lz']:.6g}, psi = "
          f"{sc['psi']:.6g}, nu_bar = {sc['nu_bar']:.4g}, k_n = {sc['kn']:.4g} ({sc['stiffness']['source']}), "
          f"dt = {sc['dt']:.4g}")
    for n in sc.get("notes", []):
        print("note:", n)


def _run(args) -> None:
    from .cases import fit_layout
    from .runcontrol import read_control
    from .runner import run

    control = read_control(args.control) if args.control else None
    ranks, threads = args.ranks, args.threads
    launcher = None if args.mpi in (None, "", "none") else args.mpi
    srun = bool(launcher) and Path(launcher.split()[0]).name == "srun"
    if args.cores is not None and not srun:
        ranks, threads = fit_layout(ranks or 1, threads or 1, args.cores)
        if (ranks, threads) != (args.ranks or 1, args.threads or 1):
            print(f"[runner] layout fitted to the {args.cores} granted cores: ranks {ranks} x threads {threads} "
                  f"(asked {args.ranks or 1} x {args.threads or 1})", flush=True)
    st = run(args.rundir, ranks=ranks, threads=threads, t_max=args.t_max, control=control,
             launcher=launcher if (srun or (ranks or 1) > 1) else None)
    print(f"status: {st['status']}")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.cmd == "scene":
            _scene(args)
        elif args.cmd == "run":
            _run(args)
        elif args.cmd == "status":
            from .status import main as status_main

            return status_main(args.results, as_json=args.json)
        else:
            obj = json.loads(args.text)
            if not isinstance(obj, dict):
                raise ValueError("--json: not a JSON object")
            write_json_atomic(args.output, obj, sort_keys=True)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
