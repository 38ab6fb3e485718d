"""Is a certified steady state the run's end state? The protocol's profile (the production window [t0, t0 + P]
right after certification) against the last ``late`` d/V of the SAME run continued past it (e.g. its production
extended by raising ``t_production``; the runner resumes), with tau_int (stationary) errors, beside the null: every
later P-long window against the same late window.

    python -m benchmarks.late_window_check RUNDIR --t0 T_CERTIFIED --production P [--late 500] [-o out.txt]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks._protocol_table import FIELDS, compare, load, stationary_errors, window_profile, with_stationary_errors


def late_window_check(rundir: Path, t0: float, P: float, late: float) -> str:
    st, sc, s = load(rundir)
    t_end = float(s["t"][-1])
    if t_end - late < t0 + P:
        raise ValueError(f"{rundir}: the run ends at t = {t_end:.0f}; it needs t >= t0 + P + late = {t0 + P + late:.0f}")
    ste = stationary_errors(s, sc, t_end - late, t_end)
    lps = with_stationary_errors(window_profile(s, sc, t_end - late, t_end), ste, late)
    c = compare(with_stationary_errors(window_profile(s, sc, t0, t0 + P), ste, P), lps)
    null = [max(compare(with_stationary_errors(window_profile(s, sc, a, a + P), ste, P), lps)[k][0] for k in FIELDS)
            for a in np.arange(t0 + P, t_end - late - P + 1e-9, P)]
    lines = [f"{rundir}: certified at t = {t0:.0f}; protocol profile [{t0:.0f}, {t0 + P:.0f}] against the late window "
             f"[{t_end - late:.0f}, {t_end:.0f}] of the same run, tau_int errors",
             "  chi2/slice (max|z|): " + ", ".join(f"{k} {c[k][0]:.2f} ({c[k][1]:.1f})" for k in FIELDS),
             "  scalars (relative difference +- error): " + ", ".join(
                 f"{k} {c[k][0] * 100:+.1f} +- {c[k][1] * 100:.1f} %" for k in c if k not in FIELDS)]
    if null:
        lines.append(f"  null: max-field chi2/slice of the {len(null)} later {P:g}-d/V windows against the late window: "
                     f"median {np.median(null):.2f}, max {np.max(null):.2f}; the protocol's {max(c[k][0] for k in FIELDS):.2f}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rundir", type=Path)
    ap.add_argument("--t0", type=float, required=True, help="certification time (run.json transient_end), d/V")
    ap.add_argument("--production", type=float, required=True, help="the protocol's production length P, d/V")
    ap.add_argument("--late", type=float, default=500.0, help="late window length, d/V (default 500)")
    ap.add_argument("-o", "--out", type=Path)
    a = ap.parse_args(argv)
    text = late_window_check(a.rundir, a.t0, a.production, a.late)
    print(text)
    if a.out:
        a.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
