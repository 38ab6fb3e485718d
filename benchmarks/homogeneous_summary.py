"""Every measured homogeneous point -> the shipped summary (replica-calibrated errors), its figures and the README's
DEM-vs-theory table at e = 0.7, mu = 0.

Reads point.h5 files (``python -m granpost.homogeneous point``), pools the seed replicas among them with the
shipped per-seed file (``granpost.homogeneous.REPLICA_SEEDS_FILE``) into the per-band replica factors, combines
seeds and calibrates every error (``granpost.homogeneous.calibrate_errors``), writes summary.csv and the figures,
and prints: the calibration (F per band and quantity with its 68 % interval), the e = 0.7, mu = 0 table with the
calibrated errors (deviations in calibrated errors) beside the same table with the raw block errors as the
baseline, and per set the largest relative T and p errors, calibrated and raw, and the ordered-state (Q6) table.
No LAMMPS. Usage:

    python -m benchmarks.homogeneous_summary P1.h5 ... -o SUMMARY.csv [--figures DIR] [--seeds-out SEEDS.csv]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


def raw_rows(rows: list[dict]) -> list[dict]:
    """The same rows with the raw (block) errors in the *_err columns: the baseline of the calibration."""
    from granpost.homogeneous import CALIBRATED

    return [dict(r, **{q + "_err": r[q + "_err_block"] for q in CALIBRATED}) for r in rows]


def error_ranges(rows: list[dict]) -> str:
    """Per (mode, e, mu): max relative error of T and p, calibrated and raw (block), and the factors applied."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["mode"], r["e"], r["mu"]), []).append(r)
    out = ["mode e mu (points, seeds): max rel err T, p calibrated | raw block | T_err/T_err_block range"]
    for (mode, e, mu), g in sorted(groups.items()):
        rel = lambda k, suf: max(r[k + suf] / abs(r[k]) for r in g)
        f = [r["T_err"] / r["T_err_block"] for r in g if r["T_err_block"] > 0]
        out.append(f"{mode} {e:g} {mu:g} ({len(g)}, {sum(int(r['replicas']) for r in g)}): T {100 * rel('T', '_err'):.2f} %, "
                   f"p {100 * rel('p', '_err'):.2f} % | T {100 * rel('T', '_err_block'):.2f} %, "
                   f"p {100 * rel('p', '_err_block'):.2f} % | {min(f):.2f}-{max(f):.2f}")
    return "\n".join(out)


def order_table(rows: list[dict]) -> str:
    """Ordered states: per (mode, e, mu) the Q6 range, the largest Q6 and solid-like fraction with their nu, and
    the points flagged 'ordered' (global Q6 > max(ORDER_Q6, 4/sqrt(bonds)); fcc 0.575, random ~1/sqrt(bonds))."""
    from granpost.homogeneous import ORDER_Q6

    groups: dict = {}
    for r in rows:
        groups.setdefault((r["mode"], r["e"], r["mu"]), []).append(r)
    out = [f"mode e mu (points; nu range): Q6 range | max Q6 at nu | max solid-like fraction at nu | flagged "
           f"(Q6 > {ORDER_Q6:g} or 4/sqrt(bonds))"]
    for (mode, e, mu), g in sorted(groups.items()):
        q = max(g, key=lambda r: r["q6"])
        s = max(g, key=lambda r: r["solid_fraction"])
        flagged = [f"{r['nu']:.3f}" for r in g if r["status"] == "ordered"]
        out.append(f"{mode} {e:g} {mu:g} ({len(g)}; {min(r['nu'] for r in g):.3f}-{max(r['nu'] for r in g):.3f}): "
                   f"{min(r['q6'] for r in g):.3f}-{q['q6']:.3f} | {q['q6']:.3f} at {q['nu']:.3f} | "
                   f"{s['solid_fraction']:.4f} at {s['nu']:.3f} | {', '.join(flagged) or 'none'}")
    return "\n".join(out)


def main(argv=None) -> int:
    from benchmarks.homogeneous_sweep import markdown_table
    from granpost.homogeneous import (REPLICA_SEEDS_FILE, calibrate_errors, calibration_table, read_point_h5,
                                      read_summary, replica_calibration, write_summary)

    ap = argparse.ArgumentParser()
    ap.add_argument("points", nargs="+")
    ap.add_argument("-o", required=True)
    ap.add_argument("--figures", default=None)
    ap.add_argument("--seeds-out", default=None, help="write the per-seed rows of the multi-seed points here")
    ap.add_argument("--calibration", default=str(REPLICA_SEEDS_FILE), help="'none': the points' own seeds only")
    a = ap.parse_args(argv)
    t0 = time.process_time()
    rows = [read_point_h5(p) for p in a.points]
    extra = [] if a.calibration == "none" else read_summary(a.calibration)
    cal = replica_calibration(rows + extra)
    out = calibrate_errors(rows, cal)
    write_summary(out, a.o)
    if a.seeds_out:
        from granpost.homogeneous import _groups

        write_summary([r for g in _groups(rows) if len(g) > 1 for r in g], a.seeds_out)
    print(f"{len(rows)} point files -> {len(out)} points in {a.o}; calibration: the points' seeds"
          + ("" if a.calibration == "none" else f" and {a.calibration}"))
    print("\nreplica calibration (granpost.homogeneous.replica_calibration)\n" + calibration_table(cal))
    print("\n" + error_ranges(out))
    print("\nordered states (Steinhardt Q6, granpost.homogeneous.q6_order)\n" + order_table(out))
    e07 = sorted((r for r in out if r["mode"] == "nu" and np.isclose(r["e"], 0.7) and r["mu"] == 0),
                 key=lambda r: r["nu"])
    print("\nREADME table, e = 0.7, mu = 0, calibrated errors (deviations in calibrated errors; 'R' = seeds)")
    print(markdown_table(e07))
    print("\nbaseline: the same table with the raw block errors")
    print(markdown_table(raw_rows(e07)))
    if a.figures:
        from granpost.homogeneous_plots import plot_all

        figs = plot_all(a.o, a.figures)
        print(f"\n{len(figs)} figures in {a.figures}: " + ", ".join(p.name for p in figs))
    print(f"\n(no LAMMPS; {time.process_time() - t0:.1f} CPU s for measuring, calibrating and drawing)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
