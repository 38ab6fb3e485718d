"""``python -m granpost profile RUN_DIR -o profiles.h5 [--slices 20] [--kernel sphere|point] [--flux]``
``python -m granpost compare ...`` (dispatched to :func:`granpost.compare.main`) and
``python -m granpost combine P1.h5 P2.h5 -o out.h5`` (seed replicas, :mod:`granpost.replicas`)."""
from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "compare":
        from granpost.compare import main as compare_main  # lazy: owned by the workflow helper

        return int(compare_main(argv[1:]) or 0)
    if argv and argv[0] == "combine":
        from granpost.replicas import main as combine_main

        return int(combine_main(argv[1:]) or 0)
    ap = argparse.ArgumentParser(prog="python -m granpost", description="Coarse-grain LAMMPS Couette dumps.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("profile", help="RUN_DIR -> DEM profile file (theory.profiles schema)")
    p.add_argument("run_dir")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--slices", type=int, default=20, help="number of slices over the gap H (default 20)")
    p.add_argument("--kernel", choices=("sphere", "point"), default="sphere",
                   help="particle kernel: sphere (Babic, exact sphere-slab volumes; default) or point (centres)")
    p.add_argument("--flux", action="store_true", help="also the fluctuating energy flux q (a second pass)")
    p.add_argument("--no-progress", action="store_true", help="no tqdm progress bar")
    sub.add_parser("compare", help="DEM vs theory (see python -m granpost compare --help)")
    sub.add_parser("combine", help="seed replicas -> one profile with replica-calibrated errors "
                                   "(see python -m granpost combine --help)")
    args = ap.parse_args(argv)
    if args.cmd == "profile":
        from granpost.dumpio import DumpFormatError
        from granpost.profile import write_run_profile

        try:
            out = write_run_profile(args.run_dir, args.output, n_slices=args.slices, kernel=args.kernel,
                                    progress=(not args.no_progress) and sys.stderr.isatty(), flux=args.flux)
        except (DumpFormatError, FileNotFoundError, ValueError) as exc:
            print(f"granpost profile: error: {exc}", file=sys.stderr)
            return 2
        print(out)
        return 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
