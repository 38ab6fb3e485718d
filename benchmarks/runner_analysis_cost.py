"""The chunked runner's analysis between two chunks, old against new code, at 1e4 / 3e4 / 5e4 d/V of history.

    python benchmarks/runner_analysis_cost.py RUN_COPY [--at 10000 30000 50000] [--old 53b20d8] [-o FILE]
    python benchmarks/runner_analysis_cost.py --check RUN_COPY [RUN_COPY ...] [-o FILE]

``--check``: the exactness check alone, on each run: the new ``load_series`` grown chunk by chunk with the cache,
and without it, against the old one at the first three, the middle, the last but one and the last chunk count.

``RUN_COPY``: a COPY of a long run folder (its ``chunks/data.*.npz`` and ``scene.json``; the script writes
``timeseries.csv`` files into a scratch folder beside it, never into the run).  After each chunk the runner reads
the series (``load_series``), applies the steady test (``steady.evaluate``) and the Haff check
(``steady.haff_check``) and writes ``timeseries.csv``.  Timed here, in CPU seconds (``time.process_time``; the
machine is shared), for the chunk that brings the history to each ``--at`` time, with the chunk files before it
already read (as in a running runner):

- old: ``load_series`` of commit ``--old`` (loaded from git: it concatenates every chunk's raw samples and derives
  every quantity over the whole history at each call, the chunk files cached) and ``write_timeseries`` rewriting
  the whole file;
- new: ``load_series`` with the runner's cache (each chunk's quantities derived once, the joined series kept and
  the new chunk appended) and ``write_timeseries`` appending the new rows.

Checked on the way: the two series equal (every key, dtype, array), the appended file equal byte for byte to a full
rewrite.  ``steady.evaluate`` and ``haff_check`` are the same code in both (their numbers must not change): timed
once per history length.  Each timing is the median over ``--repeat`` consecutive chunks (evaluate also its range: its cost follows the
factorization of its FFT lengths, which change with every chunk).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np

from lammps_inputs import deck, runcontrol, runner, steady
from lammps_inputs.timeseries import write_timeseries

ROOT = Path(__file__).resolve().parents[1]


def _module_at(rev: str, name: str):
    """``lammps_inputs/<name>.py`` at git revision ``rev`` as a module of the package (its relative imports work)."""
    src = subprocess.run(["git", "show", f"{rev}:lammps_inputs/{name}.py"], cwd=ROOT, check=True, capture_output=True,
                         text=True).stdout
    mod = types.ModuleType(f"lammps_inputs._{name}_{rev}")
    mod.__package__ = "lammps_inputs"
    mod.__file__ = f"{rev}:lammps_inputs/{name}.py"
    sys.modules[mod.__name__] = mod
    exec(compile(src, mod.__file__, "exec"), mod.__dict__)
    return mod


def old_runner(rev: str):
    """The runner module at ``rev``, with the ``write_timeseries`` of that revision."""
    mod = _module_at(rev, "runner")
    mod.write_timeseries = _module_at(rev, "timeseries").write_timeseries
    return mod


def _cpu(f, *a, **k):
    c0 = time.process_time()
    out = f(*a, **k)
    return time.process_time() - c0, out


def _same(a: dict, b: dict) -> bool:
    return list(a) == list(b) and all(a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]) for k in a)


def _criteria(s: dict, sc: dict):
    """The runner's steady test and Haff check on the series (Runner._steady_test, _after_transient_chunk)."""
    p = runcontrol.effective_params(sc["params"], None)
    d = sc["deck"]
    w = (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
    rel = p.get("steady_relaxation") or "none"
    c_ev, ev = _cpu(steady.evaluate, s["t"], s["T_mean"], s["tau_bottom"], s["tau_top"], s["sigma_bottom"],
                    s["sigma_top"], s["count"], s["ux"], H=sc["H"], slice_y=deck.slice_centres(sc["H"], d["n_slices"]),
                    slice_volume=sc["wall_area"] * w, window=float(p["steady_window"]),
                    production=float(p["t_production"]), tol=float(p["steady_tol"]),
                    relaxation=None if rel == "none" else rel)
    c_hf, _ = _cpu(steady.haff_check, s["t"], s["T_mean"], s["E_flow"], s["tau_top"] * runner.TOP_VELOCITY)
    return c_ev, c_hf


def measure(rundir: Path, at: list[float], old_rev: str, repeat: int, scratch: Path) -> list[dict]:
    old = old_runner(old_rev)
    sc = json.loads((rundir / "scene.json").read_text())
    n_all = len(list((rundir / "chunks").glob("data.*.npz")))
    t_end = [float(np.load(rundir / "chunks" / f"data.{k}.npz")["ts_step"][-1]) * sc["dt"] for k in range(n_all)]
    scratch.mkdir(parents=True, exist_ok=True)
    rows = []
    for T in at:
        # the chunks that bring the history to T (the run's last ones when it ends before T + repeat chunks)
        n0 = min(int(np.searchsorted(t_end, T)), n_all - repeat - 1)
        if n0 < 1:
            print(f"# {rundir.name}: {n_all} chunks: too short for {repeat} chunks from t = {T:g}")
            continue
        c_old, c_new = {}, {}
        old_cache, new_cache, state = {}, {}, {}
        old.load_series(rundir, n0, sc, cache=old_cache)          # the chunk files before: read already
        s = runner.load_series(rundir, n0, sc, cache=new_cache)
        f_old, f_new, f_full = scratch / "old.csv", scratch / "new.csv", scratch / "full.csv"
        write_timeseries(f_new, s, None, state=state)
        same = appended_ok = True
        for n in range(n0 + 1, n0 + 1 + repeat):
            dt, s_old = _cpu(old.load_series, rundir, n, sc, cache=old_cache)
            c_old.setdefault("load", []).append(dt)
            dt, _ = _cpu(old.write_timeseries, f_old, s_old, None)
            c_old.setdefault("write", []).append(dt)
            dt, s = _cpu(runner.load_series, rundir, n, sc, cache=new_cache)
            c_new.setdefault("load", []).append(dt)
            dt, _ = _cpu(write_timeseries, f_new, s, None, state=state)
            c_new.setdefault("write", []).append(dt)
            same &= _same(s_old, s)
            write_timeseries(f_full, s, None)
            appended_ok &= f_new.read_bytes() == f_full.read_bytes() == f_old.read_bytes()
            for k, v in zip(("evaluate", "haff"), _criteria(s, sc)):
                c_new.setdefault(k, []).append(v)
        med = lambda x: float(np.median(x))  # noqa: E731
        rows.append({"t": t_end[n0], "samples": len(s["t"]), "old_load": med(c_old["load"]),
                     "old_write": med(c_old["write"]), "new_load": med(c_new["load"]), "new_write": med(c_new["write"]),
                     "evaluate": med(c_new["evaluate"]), "evaluate_range": (min(c_new["evaluate"]), max(c_new["evaluate"])),
                     "haff": med(c_new["haff"]), "identical": same, "appended_ok": appended_ok,
                     "chunk_time": t_end[n0] - t_end[n0 - 1]})
        print(f"# t = {t_end[n0]:.0f}: series identical {same}, appended file = full rewrite {appended_ok}", flush=True)
    return rows


def check(rundir: Path, old) -> str:
    """The new series (with the cache, grown chunk by chunk; and without it) against the old one at a few prefixes."""
    sc = json.loads((rundir / "scene.json").read_text())
    n = len(list((rundir / "chunks").glob("data.*.npz")))
    at = sorted({1, 2, 3, n // 2, n - 1, n} - {0})
    cache, ok = {}, True
    for m in range(1, n + 1):
        s = runner.load_series(rundir, m, sc, cache=cache)
        if m in at:
            ref = old.load_series(rundir, m, sc)
            ok &= _same(ref, s)
    ok &= _same(ref, runner.load_series(rundir, n, sc))
    return (f"  {rundir.name}: {n} chunks, {len(s['t'])} samples, {len(s)} series (virial: {'vir_sigma_yy' in s}, "
            f"mop: {'mop_y' in s}): identical {ok} at {at} chunks (cache, grown chunk by chunk) and at {n} without the cache")


def _largest_prime_factor(n: int) -> int:
    p, d = 1, 2
    while d * d <= n:
        while n % d == 0:
            p, n = max(p, d), n // d
        d += 1
    return max(p, n)


def fft_spread(n_hist: int, per_chunk: int, n_lengths: int = 40) -> str:
    """CPU of the relaxation bound's autocorrelation FFT pair (``steady.autocorr_time``: rfft and irfft at length
    2n, n = 3/4 of the history) at ``n_lengths`` consecutive chunk ends: pocketfft's cost follows the largest prime
    factor of 2n (Bluestein's algorithm beyond small primes), so evaluate's cost jumps from chunk to chunk."""
    x = np.random.default_rng(0).standard_normal(int(0.75 * n_hist) + n_lengths * per_chunk)
    res = []
    for n in range(int(0.75 * n_hist), int(0.75 * n_hist) + n_lengths * per_chunk, per_chunk):
        c, _ = _cpu(steady.autocorr_time, x[:n], 1.0)
        res.append((c, _largest_prime_factor(2 * n), n))
    res.sort()
    q = lambda r: f"{r[0]:.3f} s (n = {r[2]}, 2n's largest prime factor {r[1]})"  # noqa: E731
    return (f"# steady.autocorr_time on {n_lengths} lengths n one chunk ({per_chunk} samples) apart from "
            f"{int(0.75 * n_hist)} (3/4 of {n_hist} samples; the relaxation bound calls it once per tracked column, "
            f"8 per evaluate): fastest {q(res[0])}, median {q(res[len(res) // 2])}, slowest {q(res[-1])}")


def table(rows: list[dict], rundir: Path, repeat: int, old_rev: str) -> str:
    lines = [f"# {rundir} ({old_rev} against the working tree), CPU s per chunk (median over {repeat} consecutive "
             f"chunks; t: the history after the first of them); evaluate + haff_check are the same code in both (range over the "
             f"chunks: the relaxation bound's FFT length changes with every chunk)",
             f"# {'t [d/V]':>8} {'samples':>8} | {'old load':>8} {'old write':>9} | {'new load':>8} {'new write':>9} | "
             f"{'evaluate':>8} {'(min-max)':>11} {'haff':>6} | {'old total':>9} {'new total':>9} | identical"]
    for r in rows:
        o = r["old_load"] + r["old_write"] + r["evaluate"] + r["haff"]
        n = r["new_load"] + r["new_write"] + r["evaluate"] + r["haff"]
        lines.append(f"  {r['t']:8.0f} {r['samples']:8d} | {r['old_load']:8.3f} {r['old_write']:9.3f} | "
                     f"{r['new_load']:8.4f} {r['new_write']:9.4f} | {r['evaluate']:8.3f} {r['evaluate_range'][0]:5.3f}-{r['evaluate_range'][1]:5.3f} "
                     f"{r['haff']:6.3f} | "
                     f"{o:9.3f} {n:9.3f} | {r['identical'] and r['appended_ok']}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, nargs="+", help="a COPY of a long run folder (chunks/data.*.npz, scene.json)")
    ap.add_argument("--check", action="store_true", help="only the exactness check, on every run given")
    ap.add_argument("--at", type=float, nargs="+", default=[1e4, 3e4, 5e4])
    ap.add_argument("--old", default="53b20d8", help="git revision of the old runner.py")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("-o", "--out", type=Path, help="also write the table (with the machine load) to this file")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    if a.check:
        old = old_runner(a.old)
        txt = "\n".join([f"# new load_series against {a.old}'s (np.array_equal, keys, dtypes)"] +
                         [check(r.resolve(), old) for r in a.run])
        print(txt)
        if a.out:
            a.out.write_text(txt + "\n")
        return
    a.run = a.run[0]
    rows = measure(a.run.resolve(), a.at, a.old, a.repeat, a.run.resolve().parent / f"{a.run.name}_analysis_cost")
    txt = table(rows, a.run.resolve(), a.repeat, a.old)
    if rows:
        txt += "\n" + fft_spread(rows[-1]["samples"], int(round(rows[-1]["samples"] / rows[-1]["t"] * rows[-1]["chunk_time"])))
    load1 = os.getloadavg()
    txt += (f"\n# machine load (1/5/15 min) at start {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, at end "
            f"{load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} (2 cores)")
    print(txt)
    if a.out:
        a.out.write_text(txt + "\n")


if __name__ == "__main__":
    main()
