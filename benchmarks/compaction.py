"""Replay the steady test on finished (or stopped) runs: when would it have called them steady, and why not?

    python benchmarks/compaction.py RUN_DIR [RUN_DIR ...] [--production 50] [--window 200] [--tol 0.1] [--every 25]

For each run directory (lammps_inputs layout), the runner's own per-slice series is cut at t_end = 2 window,
2 window + every, ... and ``lammps_inputs.steady.evaluate`` is applied as the runner would (equivalence drift
test on the last two windows against a production of ``--production``).  Printed per t_end: the central-half
mass fraction X, its rate +- error over the two windows (1e-4 per d/V), the largest drift ratio
``|rate| P / err_P`` per tracked quantity (``*`` marks a pass of the whole test), and the first t_end at which
all criteria but ``drift`` pass and at which all pass.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


import numpy as np  # noqa: E402

from lammps_inputs import deck as _deck, steady  # noqa: E402
from lammps_inputs.runner import load_series  # noqa: E402


def replay(d: Path, window: float, production: float, tol: float, every: float) -> dict:
    sc = json.loads((d / "scene.json").read_text())
    st = json.loads((d / "run.json").read_text())
    S = load_series(d, len(st["chunks"]), sc)
    t = np.asarray(S["t"])
    dk = sc["deck"]
    sw = (dk["slice_hi"] - dk["slice_lo"]) / dk["n_slices"]
    sy = _deck.slice_centres(sc["H"], dk["n_slices"])
    rows, first_other, first_all = [], None, None
    for tend in np.arange(2 * window, t.max() + 1e-9, every):
        m = t <= tend + 1e-12
        ev = steady.evaluate(t[m], S["T_mean"][m], S["tau_bottom"][m], S["tau_top"][m], S["sigma_bottom"][m],
                             S["sigma_top"][m], S["count"][m], S["ux"][m], H=sc["H"], slice_y=sy,
                             slice_volume=sc["wall_area"] * sw, window=window, production=production, tol=tol)
        if not ev["ready"] or "compaction_rate" not in ev["values"]:
            continue
        other = all(c["ok"] for k, c in ev["criteria"].items() if k != "drift")
        first_other = tend if (other and first_other is None) else first_other
        first_all = tend if (ev["steady"] and first_all is None) else first_all
        v = ev["values"]
        rows.append((float(tend), v["core_fraction"], v["compaction_rate"], v["compaction_rate_err"],
                     {k: max(r) for k, r in v["drift"].items()}, bool(ev["steady"])))
    return {"t_end": float(t.max()), "first_other": first_other, "first_all": first_all, "rows": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--window", type=float, default=200.0)
    ap.add_argument("--production", type=float, default=50.0)
    ap.add_argument("--tol", type=float, default=0.1)
    ap.add_argument("--every", type=float, default=25.0)
    a = ap.parse_args(argv)
    for d in map(Path, a.runs):
        r = replay(d, a.window, a.production, a.tol, a.every)
        print(f"{d.name}: run to t = {r['t_end']:.0f}; W = {a.window:g}, P = {a.production:g}: every criterion but the "
              f"drift test first holds at t = {r['first_other']}, all (steady) at t = {r['first_all']}")
        for t, x, rt, e, dr, ok in r["rows"]:
            print(f"   {t:5.0f}: X {x:.4f} {1e4 * rt:+.2f}+-{1e4 * e:.2f}  drift x P / err_P: "
                  + " ".join(f"{k} {v:.2f}" for k, v in dr.items()) + (" *" if ok else ""))


if __name__ == "__main__":
    main()
