"""Command line of the theory package.

    python -m theory couette --e 0.7 --psi 0.6283 --nu-bar 0.45 --H 18 --wall corrected \\
        [--slip-a 7.3 --slip-b 8.6 --dissipation-prefactor X --g0 thesis --tol 1e-7] -o theory.h5
    python -m theory figures -o DIR        (chapter-5 figures; dispatches to theory.figures.main)

``couette`` writes the solution as a theory profile (theory.profiles schema) whenever the solver returns a
steady solution with its self-checks passing -- also one near perfect slip, exit status 0; the profile's
attributes ``near_perfect_slip`` (bool), ``bulk_shear`` (1 - 2 u_w), ``growth_rate`` (largest linear-stability
growth rate in V/d, computed for near-slip solutions, NaN otherwise) and ``status`` say which.  Without a
solution it writes nothing, prints the solver's message ("numerical failure: ..." or "physical failure: ...")
to stderr and exits with status 2 (invalid input: status 1 with the ValueError text).
"""
from __future__ import annotations

import argparse
import json
import math
import sys


def _couette(argv) -> int:
    from theory import couette
    from theory.packing import NU_RCP
    from theory.walls import SQRT_PI_2, WALL_MODELS

    ap = argparse.ArgumentParser(prog="python -m theory couette",
                                 description="Solve the Couette BVP of thesis Ch. 6.1 and write a theory profile.")
    ap.add_argument("--e", type=float, required=True, help="coefficient of restitution, (0, 1]")
    ap.add_argument("--psi", type=float, required=True, help="bumpiness angle [rad], (0, pi/2)")
    ap.add_argument("--nu-bar", type=float, required=True, help="mean concentration, (0, nu_s)")
    ap.add_argument("--H", type=float, default=18.0, help="gap in particle diameters (default 18)")
    ap.add_argument("--wall", choices=WALL_MODELS, default="richman")
    ap.add_argument("--slip-a", type=float, default=None, help="a of (6.29) (corrected wall; default the pi/5 fit 7.3)")
    ap.add_argument("--slip-b", type=float, default=None, help="b of (6.29) (corrected wall; default the pi/5 fit 8.6)")
    ap.add_argument("--dissipation-prefactor", type=float, default=SQRT_PI_2,
                    help="prefactor of the wall dissipation in (6.19) (printed sqrt(pi/2))")
    ap.add_argument("--g0", default="thesis", help="radial distribution function: thesis|carnahan_starling|torquato")
    ap.add_argument("--nu-s", type=float, default=NU_RCP)
    ap.add_argument("--tol", type=float, default=1e-7)
    ap.add_argument("-o", "--output", required=True, help="output HDF5 profile")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    try:
        s = couette.solve(a.e, a.psi, a.nu_bar, a.H, a.wall, slip_a=a.slip_a, slip_b=a.slip_b,
                          dissipation_prefactor=a.dissipation_prefactor, g0=a.g0, nu_s=a.nu_s, tol=a.tol)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if not s.converged:
        print(f"not converged: {s.message}", file=sys.stderr)
        return 2
    s.write(a.output)
    if not a.quiet:
        c = {k: v for k, v in s.checks.items() if isinstance(v, (int, float)) and math.isfinite(v)}
        print(json.dumps({"output": a.output, "message": s.message, "sigma": s.sigma, "tau": s.tau,
                          "u_slip": s.u_w, "nu_0": s.nu_0, "T_0": s.T_0, "bulk_shear": s.bulk_shear,
                          "near_perfect_slip": s.near_perfect_slip, "growth_rate": s.growth_rate, "checks": c},
                         indent=1))
    return 0


def _figures(argv) -> int:
    from theory import figures  # written by the chapter-5 helper; imported only when asked for

    r = figures.main(argv)
    return int(r or 0)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    cmds = {"couette": _couette, "figures": _figures}
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in cmds:
        print(__doc__, file=sys.stderr if argv and argv[0] not in ("-h", "--help") else sys.stdout)
        return 0 if argv and argv[0] in ("-h", "--help") else 1
    return cmds[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
