"""Which criterion keeps a run from being steady, and how often: the runner's steady test replayed on EVERY
window end of a finished run (not stopping at the first pass), per criterion the fraction of window ends at
which it fails.

A run that fails one criterion in a fraction of its windows while every other holds (e.g. the thesis's
"T fluctuations below 10 %" test on a stationary but strongly fluctuating flow near the cooling onset) is told
apart from one that drifts (``drift``, ``relaxation`` failing throughout).  Also printed: T_mean per 500 d/V
(a trend shows there) and the largest 100-d/V-block deviation of T_mean within each 500-d/V window (the
T_blocks value; tol 0.1).

    python -m benchmarks.steady_census RUNDIR [RUNDIR ...] [--from 1000] [--every 250] [-o out.txt]

RUNDIR: a run folder (…/<case>/run) with run.json, scene.json and its chunks.  Reads only.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from benchmarks._protocol_table import load
from lammps_inputs import deck as _deck, steady


def window_ends(t_end: float, t_from: float, every: float) -> np.ndarray:
    """The replay points: t_from + window, ... up to the run's end, ``every`` apart."""
    return np.arange(t_from, t_end + 1e-9, every)


def replay_all(st: dict, sc: dict, s: dict, t_from: float, every: float) -> list[tuple[float, list[str]]]:
    """(t_end, failing criteria) of the runner's steady test at every window end from ``t_from`` on."""
    c, dk = st["control"], sc["deck"]
    sw = (dk["slice_hi"] - dk["slice_lo"]) / dk["n_slices"]
    kw = dict(H=sc["H"], slice_y=_deck.slice_centres(sc["H"], dk["n_slices"]), slice_volume=sc["wall_area"] * sw,
              window=float(c["steady_window"]), production=float(c["t_production"]), tol=float(c["steady_tol"]),
              relaxation=None if c.get("steady_relaxation", "none") == "none" else c["steady_relaxation"])
    t = np.asarray(s["t"], float)
    series = [np.asarray(s[k]) for k in ("T_mean", "tau_bottom", "tau_top", "sigma_bottom", "sigma_top", "count", "ux")]
    out = []
    for tend in window_ends(float(t[-1]), t_from + kw["window"], every):
        m = t <= tend + 1e-12
        ev = steady.evaluate(t[m], *(x[m] for x in series), **kw)
        if ev["ready"]:
            out.append((float(tend), list(ev["failing"])))
    return out


def temperature_windows(s: dict, width: float = 500.0, n_blocks: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """T_mean per ``width`` window and the largest block-mean deviation in it (the T_blocks value)."""
    t, T = np.asarray(s["t"], float), np.asarray(s["T_mean"], float)
    means, dev = [], []
    for a in np.arange(t[0], t[-1] - width + 1e-9, width):
        w = T[(t > a) & (t <= a + width)]
        b = steady.block_means(w, n_blocks)
        means.append(w.mean())
        dev.append(np.max(np.abs(b - w.mean())) / w.mean())
    return np.array(means), np.array(dev)


def census(rundir: Path, t_from: float, every: float) -> str:
    st, sc, s = load(rundir)
    trace = replay_all(st, sc, s, t_from, every)
    names = sorted({f for _, fl in trace for f in fl})
    n = len(trace)
    Tm, dev = temperature_windows(s)
    name = rundir.parent.name if rundir.name == "run" else rundir.name
    lines = [f"{name}: status {st['status']}, t_end {s['t'][-1]:.0f} d/V, {n} window ends from "
             f"t = {t_from + float(st['control']['steady_window']):.0f} every {every:g} d/V; the whole test passes at "
             f"{sum(not fl for _, fl in trace)} of {n}"]
    lines.append("  fails (fraction of window ends): " + (", ".join(
        f"{k} {sum(k in fl for _, fl in trace) / n:.2f}" for k in names) if names else "none"))
    lines.append("  T_mean per 500 d/V (1e-4): " + " ".join(f"{x * 1e4:.3g}" for x in Tm))
    late = dev[1:] if len(dev) > 1 else dev
    lines.append(f"  T_blocks value per 500 d/V after the first: median {np.median(late):.3f}, max {late.max():.3f}, "
                 f"<= 0.1 in {np.mean(late <= 0.1):.2f} of {len(late)}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rundirs", nargs="+", type=Path)
    ap.add_argument("--from", dest="t_from", type=float, default=1000.0, help="first window start, d/V (default 1000)")
    ap.add_argument("--every", type=float, default=250.0, help="replay spacing, d/V (default 250)")
    ap.add_argument("-o", "--out", type=Path)
    a = ap.parse_args(argv)
    for d in a.rundirs:
        if not (d / "run.json").exists():
            ap.error(f"{d}: no run.json (give the run folder, …/<case>/run)")
    text = "\n".join(census(d, a.t_from, a.every) for d in a.rundirs)
    print(text)
    if a.out:
        a.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
