"""Replay the steady criterion on finished (or stopped) runs: when would each version have called them steady?

    ./run python benchmarks/compaction.py RUN_DIR [RUN_DIR ...] [--window 100] [--tol 0.1] [--every 50]

For each run directory (lammps_inputs layout), the runner's own per-slice series is cut at t_end = window,
window + every, ... and ``lammps_inputs.steady.evaluate`` is applied as the runner would.  Printed per t_end:
the central-half mass fraction X, its compaction rate +- error over the compaction window (1e-4 per d/V; ``*``
marks a pass of the compaction criterion), and the first t_end at which all criteria but ``compaction`` pass
(the criterion before the compaction criterion was added) and at which all pass.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


import numpy as np  # noqa: E402

from lammps_inputs import deck as _deck, steady  # noqa: E402
from lammps_inputs.runner import load_series  # noqa: E402


def replay(d: Path, window: float, tol: float, every: float) -> dict:
    sc = json.loads((d / "scene.json").read_text())
    st = json.loads((d / "run.json").read_text())
    S = load_series(d, len(st["chunks"]), sc)
    t = np.asarray(S["t"])
    dk = sc["deck"]
    sw = (dk["slice_hi"] - dk["slice_lo"]) / dk["n_slices"]
    sy = _deck.slice_centres(sc["H"], dk["n_slices"])
    rows, first_old, first_new = [], None, None
    for tend in np.arange(window, t.max() + 1e-9, every):
        m = t <= tend
        ev = steady.evaluate(t[m], S["T_mean"][m], S["tau_bottom"][m], S["tau_top"][m], S["sigma_bottom"][m],
                             S["sigma_top"][m], S["count"][m], S["ux"][m], H=sc["H"], slice_y=sy,
                             slice_volume=sc["wall_area"] * sw, window=window, tol=tol)
        if not ev["ready"]:
            continue
        old = all(c["ok"] for k, c in ev["criteria"].items() if k != "compaction")
        first_old = tend if (old and first_old is None) else first_old
        first_new = tend if (ev["steady"] and first_new is None) else first_new
        v = ev["values"]
        if "compaction_rate" in v:
            rows.append((float(tend), v["core_fraction"], v["compaction_rate"], v["compaction_rate_err"],
                         bool(ev["criteria"]["compaction"]["ok"])))
    return {"t_end": float(t.max()), "first_old": first_old, "first_new": first_new, "rows": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--window", type=float, default=100.0)
    ap.add_argument("--tol", type=float, default=0.1)
    ap.add_argument("--every", type=float, default=50.0)
    a = ap.parse_args(argv)
    for d in map(Path, a.runs):
        r = replay(d, a.window, a.tol, a.every)
        print(f"{d}: run to t = {r['t_end']:.0f}; first steady without the compaction criterion at t = {r['first_old']}, "
              f"with it at t = {r['first_new']}")
        print("   " + " | ".join(f"{t:.0f}: X {x:.4f} {1e4 * rt:+.2f}+-{1e4 * e:.2f}{'*' if ok else ''}"
                                 for t, x, rt, e, ok in r["rows"]))


if __name__ == "__main__":
    main()
