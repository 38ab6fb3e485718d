"""Run a Couette scene with LAMMPS, chunk by chunk, to a steady state and through a production window.

Design: every chunk is one LAMMPS process running ``in.couette`` for ``chunk_steps`` steps, starting from
the previous chunk's restart file (chunk 0 from ``data.couette``) and writing its own restart at the end.
Each chunk therefore starts from a binary checkpoint, whether the run was interrupted or not, so a killed
run resumed from its last restart repeats exactly the chunks it lost and ends with the same result; all
decisions (steady or not, dump interval) are functions of completed chunks only.  ``run.json`` holds the
state; a finished run (status not "running") is left untouched by a rerun.

Phases:
- transient: chunks without dumps; after each, the steady test (``lammps_inputs.steady.evaluate``: no tracked
  drift times ``t_production`` larger than the production's own error on each of the last two windows of
  ``steady_window``, wall balance and symmetry on the last one) is applied; it ends when the test holds (status
  "steady"), when Haff cooling is detected ("haff_cooling": ``steady.haff_check`` -- T_mean fallen below 5 % of
  its maximum with log-log slope -2 +- 0.5 over the last half of the run, and the walls supplying at most 20 % of
  the dissipated power), or when ``t_max - t_production`` is reached ("not_steady"; a decaying run says in
  ``reason`` what the Haff check saw: slope, walls' share of the dissipation);
- production: ``t_production`` more with per-atom and contact dumps every ``dump_every`` steps; unless
  given, ``dump_every`` = the decorrelation time of the slice profiles (integrated autocorrelation time of
  the per-slice counts and mean velocities over the steady window), but at most
  ``t_production / production_samples`` so that the window holds at least ``production_samples`` dumps.

Outputs (besides LAMMPS's own): ``timeseries.csv`` (t, T_mean, wall forces per area, stresses, T_global, E_flow),
``production_profile.csv`` (slice averages of nu, u, T over the production window -- T without the within-slice
shear variance -- and the slice stresses sigma_yy, sigma_xy from the per-atom virial averaged inside LAMMPS every
``force_every`` steps, with block errors; ``granpost`` does the full coarse-graining from the dumps), ``run.json``
(with ``stiffness_check``: max(1 - f_r) and min(k_n/sigma) on the measured profile, and ``restart_overhead``).
"""
from __future__ import annotations

import ctypes
import json
import math
import resource
import signal
import subprocess
import time
from pathlib import Path

import numpy as np

from theory.io import atomic_path, write_json_atomic

from . import deck as _deck
from . import engine
from . import runcontrol as _control
from . import steady as _steady
from .formats import SPHERE_MASS, TOP_WALL_VELOCITY
from .slice_moments import linear_mean_fit
from .timeseries import write_timeseries

TOP_VELOCITY = TOP_WALL_VELOCITY  # the deck moves the top glued spheres at V = 1 (lammps_inputs.formats)


class LammpsError(RuntimeError):
    pass


def _pdeathsig():  # LAMMPS dies with the runner (a killed runner leaves no orphan writing into the run dir)
    try:
        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGKILL)
    except Exception:
        pass


def _real_lmp(cmd: list[str]) -> list[str]:
    """Replace the wheel's Python ``lmp`` wrapper (which spawns the binary as a child) with the binary itself,
    so that killing the runner's child really stops LAMMPS (no orphan writing into the run directory)."""
    import importlib.util

    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        return cmd
    real = Path(list(spec.submodule_search_locations)[0]) / "lmp"
    out = list(cmd)
    for i, c in enumerate(out):
        pc = Path(c)
        if pc.name == "lmp" and pc.is_file() and real.is_file() and pc.resolve() != real.resolve():
            with open(pc, "rb") as fh:
                if fh.read(2) == b"#!":
                    out[i] = str(real)
        if c == "-c" and i > 0 and "lammps.executable" in " ".join(out[i + 1:i + 2]) and real.is_file():
            out = out[:i - 1] + [str(real)] + out[i + 2:]
            break
    return out


def _g(x) -> str:
    return "n/a" if x is None else f"{x:.3g}"


def _split_rows(path: Path, ncol: int) -> tuple[list, list]:
    """A LAMMPS fix output file split into its data rows of ``ncol`` fields and its block headers (2-3 fields)."""
    heads, rows = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("#"):
                continue
            parts = line.split()
            if len(parts) == ncol:
                rows.append(parts)
            elif len(parts) in (2, 3):
                heads.append(float(parts[0]))
    return heads, rows


def _numeric_rows(path: Path, ncol: int) -> np.ndarray:
    """A ``fix ave/time`` scalar file: rows[n, ncol]."""
    return np.array(_split_rows(path, ncol)[1], dtype=float).reshape(-1, ncol)


def _vector_blocks(path: Path, ncol: int) -> tuple[np.ndarray, np.ndarray]:
    """A ``fix ave/chunk`` or ``fix ave/time mode vector`` file: (steps, rows[n_blocks, n_rows, ncol])."""
    heads, rows = _split_rows(path, ncol)
    arr = np.array(rows, dtype=float)
    return np.array(heads, dtype=np.int64), arr.reshape(len(heads), -1, ncol)


def parse_chunk(rundir: Path, k: int, n_slices: int) -> dict:
    """Read chunk ``k``'s fix ave/time, ave/chunk (and stress/mop) files into arrays (and cache them as npz)."""
    ts = _numeric_rows(rundir / "chunks" / f"ts.{k}.txt", 1 + len(_deck.TS_COLUMNS))
    sl_step, sl = _vector_blocks(rundir / "chunks" / f"slices.{k}.txt", len(_deck.SLICE_COLUMNS))
    if sl.shape[1] != n_slices:
        raise ValueError(f"chunks/slices.{k}.txt: {sl.shape[1]} slices per block, scene.json says {n_slices}")
    out = {"ts_step": ts[:, 0].astype(np.int64), "ts": ts[:, 1:], "sl_step": sl_step}
    out.update({c: sl[:, :, i] for i, c in enumerate(_deck.SLICE_COLUMNS) if i >= 2})
    mop = rundir / "chunks" / f"mop.{k}.txt"
    if mop.exists():
        out["mop_step"], m = _vector_blocks(mop, len(_deck.MOP_COLUMNS))
        out.update({"mop_" + c: m[:, :, i] for i, c in enumerate(_deck.MOP_COLUMNS) if i >= 1})
    vir = rundir / "chunks" / f"virial.{k}.txt"
    if vir.exists():
        out["vir_step"], v = _vector_blocks(vir, len(_deck.VIRIAL_COLUMNS))
        out.update({"vir_" + c: v[:, :, i] for i, c in enumerate(_deck.VIRIAL_COLUMNS) if i >= 2})
    np.savez(rundir / "chunks" / f"data.{k}.npz", **out)
    return out


def slice_temperature(sl: dict) -> np.ndarray:
    """Local temperature per slice and sample without the within-slice shear variance: fluctuation about the mean
    velocity linear in height (``slice_moments.linear_mean_fit`` on the ``norm sample`` moments), times
    ``n/(n - 2)`` for the two fitted parameters (``n`` spheres in the slice at that instant); 0 where n < 3."""
    c = sl["count"]
    u, b, _, var_y = linear_mean_fit(np.ones_like(c), sl["y"], sl["yy"], np.stack([sl[k] for k in ("vx", "vy", "vz")], -1),
                                     np.stack([sl[k] for k in ("yvx", "yvy", "yvz")], -1), 1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        T = (sl["v2"] - (u * u).sum(-1) - (b * b).sum(-1) * var_y) / 3.0 * c / np.maximum(c - 2.0, 1.0)
    return np.where(c >= 3, T, 0.0)


def load_series(rundir: Path, n_chunks: int, scene: dict, cache: dict | None = None) -> dict:
    """The time series of chunks 0..n_chunks-1, joined by timestep (samples where both files have data).

    Each chunk's samples are turned into the series' quantities once (``chunk_series``: every quantity is a function
    of its own sample) and the chunks joined by step (``_Series``: each kind of sample de-duplicated on its own
    steps, the first chunk holding a step keeping it).  ``cache`` (a dict the caller keeps across calls, e.g. the
    runner between chunks): the chunks' quantities are kept in it, keyed by the file's path, modification time and
    size (a rewritten chunk is read again), and the joined series under "series": a call with more chunks appends
    the new ones to it, so that a call costs the new chunks only, not the run's length.  The arrays returned with a
    cache are read-only views of the series kept."""
    d = scene["deck"]
    A = scene["wall_area"]
    slice_volume = A * (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
    keys, parts = [], []
    for k in range(n_chunks):
        f = rundir / "chunks" / f"data.{k}.npz"
        try:
            fs, raw = f.stat(), None
        except FileNotFoundError:
            raw = parse_chunk(rundir, k, d["n_slices"])     # it writes f
            fs = f.stat()
        key = (str(f), fs.st_mtime_ns, fs.st_size, A, slice_volume)
        p = cache.get(key) if cache is not None else None
        if p is None:
            try:
                p = chunk_series(dict(np.load(f)) if raw is None else raw, A, slice_volume)
            except ValueError as e:
                raise ValueError(f"{rundir}: {e}") from None
            if cache is not None:
                cache[key] = p
        keys.append(key)
        parts.append(p)
    if not parts:
        return {}
    ser = cache.get("series") if cache is not None else None
    if ser is not None and ser.dt == scene["dt"] and ser.keys == keys[:len(ser.keys)]:
        try:
            ser = ser.extend(keys[len(ser.keys):], parts[len(ser.keys):])
        except BaseException:
            cache.pop("series", None)        # half extended: rebuilt by the next call
            raise
    else:
        ser = _Series(keys, parts, scene["dt"])
    if cache is not None:
        cache["series"] = ser
    return ser.series(readonly=cache is not None)


#: the series :func:`load_series` returns, in its order (``mop_*`` and ``vir_*`` follow when every chunk has them)
SERIES_KEYS = ("step", "t", "T_mean", "T_flow", "T_global", "E_flow", "bot_fx", "bot_fy", "top_fx", "top_fy",
               "tau_bottom", "tau_top", "sigma_bottom", "sigma_top", "bot_flat_fy", "top_flat_fy", "count", "ux",
               "T_slice")


def _ts_quantities(ts: np.ndarray, A: float) -> dict:
    """The quantities of the fix ave/time rows ``ts`` (one per sample, columns ``TS_COLUMNS``)."""
    col = {n: ts[:, i] for i, n in enumerate(_deck.TS_COLUMNS)}
    # force of the flow on each wall = on its glued spheres + on its flat plane (= - force of plane on flow)
    bfx = col["bot_glued_fx"] - col["bot_flat_fx"]
    bfy = col["bot_glued_fy"] - col["bot_flat_fy"]
    tfx = col["top_glued_fx"] - col["top_flat_fx"]
    tfy = col["top_glued_fy"] - col["top_flat_fy"]
    return {"T_flow": col["T_flow_lmp"] / SPHERE_MASS,
            "bot_fx": bfx / A, "bot_fy": bfy / A, "top_fx": tfx / A, "top_fy": tfy / A,
            # stresses: compression positive, shear positive when transmitted from the moving top wall
            "tau_bottom": bfx / A, "tau_top": -tfx / A, "sigma_bottom": -bfy / A, "sigma_top": tfy / A,
            "bot_flat_fy": -col["bot_flat_fy"] / A, "top_flat_fy": -col["top_flat_fy"] / A}


def _slice_quantities(sl: dict, A: float) -> dict:
    """The quantities of the fix ave/chunk samples ``sl`` (columns ``SLICE_COLUMNS[2:]``, [n_samples, n_slices])."""
    c = sl["count"]
    ntot = c.sum(axis=1)
    # local temperature per slice (granular units: <|V|^2>/3, shear variance removed), mass-weighted space average
    Ts = slice_temperature(sl)
    T_mean = (c * Ts).sum(axis=1) / np.maximum(ntot, 1)
    # kinetic energy of the flow per wall area, and the fluctuation about the *global* mean velocity (what the
    # thesis's misprinted T-bar formula intends: it counts the mean-flow profile as temperature)
    E_flow = 0.5 * SPHERE_MASS * (c * sl["v2"]).sum(axis=1) / A
    n1 = np.maximum(ntot, 1)
    vmean2 = sum(((c * sl[k]).sum(axis=1) / n1) ** 2 for k in ("vx", "vy", "vz"))
    T_global = ((c * sl["v2"]).sum(axis=1) / n1 - vmean2) / 3.0
    return {"T_mean": T_mean, "T_global": T_global, "E_flow": E_flow, "count": c,
            "ux": np.where(c > 0, sl["vx"], 0.0), "T_slice": Ts}


def _mop_quantities(p: dict) -> dict:
    """Method-of-planes stresses per sample (sigma_yy, sigma_xy = -P_xy, kinetic + configurational) and the plane
    heights."""
    return {"mop_coord": p["mop_coord"], "mop_sigma_yy": p["mop_kin_yy"] + p["mop_conf_yy"],
            "mop_sigma_xy": -(p["mop_kin_xy"] + p["mop_conf_xy"])}


def _virial_quantities(p: dict, slice_volume: float) -> dict:
    """Slice stresses (compression positive, sigma_xy = -P_xy) from the per-atom virial sums and velocity moments,
    averaged over each sample interval: ``P_ab = (m sum v_a v_b - sum w_ab)/V`` (u_y = 0 in a steady Couette flow,
    so no mean-flow term)."""
    return {"vir_sigma_yy": (SPHERE_MASS * p["vir_vyvy"] - p["vir_wyy"]) / slice_volume,
            "vir_sigma_xy": -(SPHERE_MASS * p["vir_vxvy"] - p["vir_wxy"]) / slice_volume}


def chunk_series(d: dict, A: float, slice_volume: float) -> dict:
    """One chunk's samples (``parse_chunk``'s arrays) turned into the quantities of :func:`load_series`, per source:
    {"ts", "sl", "mop", "vir"} -> (steps, {name: array per sample}) (``mop``/``vir`` None when the chunk lacks
    them).  Every quantity is a function of its own sample alone, so the series of a run is these, joined by step."""
    missing = [k for k in _deck.SLICE_COLUMNS[2:] if k not in d]
    if missing:
        raise ValueError(f"chunk data lack the slice columns {missing} (a run made before the deck wrote them: "
                         f"remake the scene)")
    return {"ts": (d["ts_step"], _ts_quantities(d["ts"], A)),
            "sl": (d["sl_step"], _slice_quantities({k: d[k] for k in _deck.SLICE_COLUMNS[2:]}, A)),
            "mop": (d["mop_step"], _mop_quantities(d)) if "mop_step" in d else None,
            "vir": (d["vir_step"], _virial_quantities(d, slice_volume)) if "vir_step" in d else None}


class _Grow:
    """An array growing along its first axis (capacity doubled when full): ``view()`` is its first ``n`` rows."""

    def __init__(self, x: np.ndarray):
        self.a, self.n = np.empty(x.shape, x.dtype), 0
        self.append(x)

    def append(self, x: np.ndarray):
        need = self.n + len(x)
        if need > len(self.a):
            b = np.empty((max(need, 2 * len(self.a)),) + self.a.shape[1:], self.a.dtype)
            b[:self.n] = self.a[:self.n]
            self.a = b
        self.a[self.n:need] = x
        self.n = need

    def view(self, readonly: bool = True) -> np.ndarray:
        v = self.a[:self.n]
        if readonly:
            v.flags.writeable = False
        return v


class _Source:
    """The samples of one kind (ts, slices, mop, virial) of a run: its steps, sorted and each once (the first
    chunk holding a step keeps its sample: a chunk's first ave/chunk sample repeats the previous chunk's last
    one), and the quantities per step."""

    def __init__(self, steps: np.ndarray, q: dict):
        self.steps, self.q = _Grow(steps), {k: _Grow(v) for k, v in q.items()}

    @classmethod
    def of(cls, parts: list) -> "_Source":
        """From the chunks' (steps, quantities) in chunk order (np.unique: sorted, first occurrence kept)."""
        steps, i = np.unique(np.concatenate([p[0] for p in parts]), return_index=True)
        return cls(steps, {k: np.concatenate([p[1][k] for p in parts])[i] for k in parts[0][1]})

    def new_rows(self, steps: np.ndarray):
        """Indices into a later chunk's ``steps`` of the samples it adds (first occurrence, sorted), or None when
        it holds a step before the last one held that is not held yet (it would not append)."""
        u, i = np.unique(steps, return_index=True)
        S = self.steps.view()
        if not len(S):
            return i
        old = u <= S[-1]
        if old.any():
            j = np.searchsorted(S, u[old])
            if not np.array_equal(S[j], u[old]):   # j <= len(S) - 1 here (u[old] <= S[-1])
                return None
        return i[~old]

    def append(self, steps: np.ndarray, q: dict, rows: np.ndarray):
        self.steps.append(steps[rows])
        for k, g in self.q.items():
            g.append(q[k][rows])


class _Series:
    """The joined series of chunks 0..n-1, grown chunk by chunk: the output of :func:`load_series` is a view of it.

    Each source is de-duplicated on its own steps; the series holds the steps both the ts and the slice samples
    have (np.intersect1d), the mop and virial samples taken at those steps (np.searchsorted: the first one at or
    after).  Steps only grow from chunk to chunk, so a new chunk adds rows after the last one: the steps joined
    already are those up to the smaller of the two sources' last steps (``self.joined``); a chunk that does not
    append (a step before a source's last one, not held yet) rebuilds the whole from the chunks' quantities."""

    def __init__(self, keys: list, parts: list, dt: float):
        self.keys, self.parts, self.dt = list(keys), list(parts), dt
        self.src = {"ts": _Source.of([p["ts"] for p in parts]), "sl": _Source.of([p["sl"] for p in parts])}
        for k in ("mop", "vir"):      # only when every chunk has them
            if all(p[k] is not None for p in parts):
                self.src[k] = _Source.of([p[k] for p in parts])
        self.out, self.joined = None, None
        self._join()

    def extend(self, keys: list, parts: list) -> "_Series":
        """This series with the later chunks ``parts`` (file keys ``keys``) appended, one by one (or rebuilt when
        one does not append: see the class)."""
        out = self
        for key, p in zip(keys, parts):
            out = out._extend_one(key, p)
        return out

    def _extend_one(self, key, p: dict) -> "_Series":
        rows = {}
        for name, src in self.src.items():
            if p[name] is None:          # mop / virial: kept only while every chunk has them
                continue
            rows[name] = src.new_rows(p[name][0])
            if rows[name] is None:
                return _Series(self.keys + [key], self.parts + [p], self.dt)
        for name in list(self.src):
            if name in rows:
                self.src[name].append(*p[name], rows[name])
            else:
                del self.src[name]
        self.keys.append(key)
        self.parts.append(p)
        self._join()
        return self

    def _join(self):
        ts, sl = self.src["ts"].steps.view(), self.src["sl"].steps.view()
        a0 = 0 if self.joined is None else int(np.searchsorted(ts, self.joined, "right"))
        b0 = 0 if self.joined is None else int(np.searchsorted(sl, self.joined, "right"))
        common, a, b = np.intersect1d(ts[a0:], sl[b0:], return_indices=True)
        a, b = a + a0, b + b0
        new = {"step": common, "t": common * self.dt}
        new.update({k: g.view()[a] for k, g in self.src["ts"].q.items()})
        new.update({k: g.view()[b] for k, g in self.src["sl"].q.items()})
        for name in ("mop", "vir"):
            if name in self.src:
                take = np.searchsorted(self.src[name].steps.view(), common)
                new.update({k: g.view()[take] for k, g in self.src[name].q.items()})
        if self.out is None:
            self.out = {k: _Grow(v) for k, v in new.items()}
        else:
            for k in list(self.out):
                if k in new:
                    self.out[k].append(new[k])
                else:
                    del self.out[k]
        if len(ts) and len(sl):
            self.joined = min(ts[-1], sl[-1])

    def series(self, readonly: bool = True) -> dict:
        v = {k: g.view(readonly) for k, g in self.out.items()}
        s = {k: v[k] for k in SERIES_KEYS}
        if "mop_coord" in v:
            s.update(mop_y=v["mop_coord"][0], mop_sigma_yy=v["mop_sigma_yy"], mop_sigma_xy=v["mop_sigma_xy"])
        if "vir_sigma_yy" in v:
            s.update(vir_sigma_yy=v["vir_sigma_yy"], vir_sigma_xy=v["vir_sigma_xy"])
        return s


def production_profile(s: dict, scene: dict, t0: float) -> dict:
    """Simple slice averages over samples with t > t0: nu, u (mass-weighted), T (from the local T)."""
    sel = s["t"] > t0 + 1e-12
    d = scene["deck"]
    w = (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
    y = _deck.slice_centres(scene["H"], d["n_slices"])
    c = s["count"][sel]
    n = c.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(n > 0, (c * s["ux"][sel]).sum(axis=0) / n, np.nan)
        T = np.where(n > 0, (c * s["T_slice"][sel]).sum(axis=0) / n, np.nan)
    nu = n / max(len(c), 1) * SPHERE_MASS / (scene["wall_area"] * w)
    return {"y": y, "nu": nu, "u": u, "T": T, "samples": int(sel.sum())}


def _loop_seconds(logf: Path) -> float:
    """LAMMPS's own 'Loop time' of a chunk (the time stepping, without start-up, restart read and setup)."""
    import re

    if not logf.exists():
        return float("nan")
    return float(sum(float(x) for x in re.findall(r"Loop time of ([0-9.eE+-]+)", logf.read_text())))


def stiffness_check(prof: dict, pv: dict, stress: dict | None, kn: float, fr_tol: float, kn_over_sigma_min: float) -> dict:
    """Stiffness on the MEASURED production profile: max(1 - f_r) over occupied slices (Eqs. 4.23-4.24 with the
    slice nu and T, ``theory.kinetic.f_r_temperature``) and min(k_n/sigma) with sigma the largest normal stress
    measured (the slice stress profile when present, else the walls'); flagged when outside the tolerance."""
    from theory import kinetic

    from theory.materials import NU_RCP

    nu, T = np.asarray(prof["nu"], float), np.asarray(prof["T"], float)
    ok = (nu > 1e-3) & np.isfinite(T) & (T > 0)
    # g0 diverges at random close packing: f_r -> 0 there (a slice at or above it is flagged with 1 - f_r = 1)
    below = nu[ok] < NU_RCP
    fr = np.zeros(int(ok.sum()))
    fr[below] = kinetic.f_r_temperature(nu[ok][below], T[ok][below], float(kn), 1.0, 1.0)
    sig = float(np.nanmax(stress["sigma_yy"][ok])) if stress else max(pv.get("sigma_bottom", np.nan), pv.get("sigma_top", np.nan))
    out = {"max_1_minus_fr": float(np.max(1.0 - fr)) if ok.any() else None,
           "max_1_minus_fr_y": float(np.asarray(prof["y"])[ok][np.argmax(1.0 - fr)]) if ok.any() else None,
           "min_kn_over_sigma": float(kn / sig) if sig > 0 else None,
           "sigma_source": "slice virial stress" if stress else "walls", "fr_tol": fr_tol,
           "kn_over_sigma_min": kn_over_sigma_min, "flags": []}
    if out["max_1_minus_fr"] is not None and out["max_1_minus_fr"] > fr_tol:
        out["flags"].append(f"max(1 - f_r) = {out['max_1_minus_fr']:.3g} at y = {out['max_1_minus_fr_y']:.3g} "
                            f"exceeds fr_tol = {fr_tol:g}")
    if out["min_kn_over_sigma"] is not None and out["min_kn_over_sigma"] < kn_over_sigma_min:
        out["flags"].append(f"min(k_n/sigma) = {out['min_kn_over_sigma']:.3g} below kn_over_sigma_min = "
                            f"{kn_over_sigma_min:g}")
    out["ok"] = not out["flags"]
    return out


def mop_profile(s: dict, sel: np.ndarray, n_blocks: int = 8, source: str = "mop") -> dict | None:
    """Production means and block errors of sigma_yy, sigma_xy per plane (``source`` "mop": method of planes, at
    the plane heights) or per slice ("vir": per-atom virial + kinetic part, at the slice centres)."""
    if source + "_sigma_yy" not in s or sel.sum() < 2 * n_blocks:
        return None
    out = {"y": np.asarray(s["mop_y"]) if source == "mop" else None}
    for k in ("sigma_yy", "sigma_xy"):
        b = _steady.block_means(s[f"{source}_{k}"][sel], n_blocks)
        out[k], out[k + "_err"] = b.mean(axis=0), b.std(axis=0, ddof=1) / np.sqrt(n_blocks)
    return out


class Runner:
    def __init__(self, rundir, ranks: int | None = None, threads: int | None = None, t_max: float | None = None,
                 log=None, control: dict | None = None, launcher: str | None = None):
        self.dir = Path(rundir).resolve()
        sj = self.dir / "scene.json"
        if not sj.exists():
            raise FileNotFoundError(f"{sj} not found: make the scene first (python -m lammps_inputs scene)")
        self.scene = json.loads(sj.read_text())
        # run length and criterion: the run control (run_control.json) over the scene's recorded values
        p = _control.effective_params(self.scene["params"], control)
        self.p = p
        self.launcher = launcher
        self.ranks = int(ranks or p.get("ranks") or 1)
        self.threads = int(threads or p.get("threads") or 1)
        if self.ranks < 1 or self.threads < 1:
            raise ValueError(f"ranks and threads must be >= 1 (got {self.ranks}, {self.threads})")
        self.t_max = float(t_max if t_max is not None else p["t_max"])
        if not self.t_max > p["t_production"]:
            raise ValueError(f"t_max = {self.t_max} must exceed t_production = {p['t_production']}")
        self.log = log or (lambda msg: print(msg, flush=True))
        self.state_path = self.dir / _control.STATE_FILE       # the state; run.json is its copy (the product)
        p["t_max"] = self.t_max
        # checkpoint interval: the scene's; an automatic one at most a quarter of the run control's steady window
        # (as scene.auto_chunk_time does for the scene's own window; the criterion is tested after every chunk)
        sample = int(self.scene["deck"]["sample_every"])
        self.chunk_steps = int(self.scene["deck"]["chunk_steps"])
        self._chunk_cache: dict = {}     # the chunks' series kept by load_series during this run (each read once)
        self._ts_written: dict = {}      # what write_timeseries wrote last (a chunk appends its rows to the file)
        if self.scene["params"].get("chunk_time") is None:
            quarter = int(0.25 * float(p["steady_window"]) / self.scene["dt"] / sample) * sample
            self.chunk_steps = max(sample, min(self.chunk_steps, quarter))
        # the run controls the loop uses (one place: the run control over the scene's values)
        self.c = {"t_max": self.t_max, "t_production": float(p["t_production"]),
                  "steady_window": float(p["steady_window"]), "steady_tol": float(p["steady_tol"]),
                  # a scene made before the key existed: the criterion it was made with (no relaxation bound)
                  "steady_relaxation": p.get("steady_relaxation") or "none"}
        if self.c["steady_window"] > self.t_max - self.c["t_production"]:
            raise ValueError(f"steady_window = {self.c['steady_window']} does not fit in t_max - t_production = "
                             f"{self.t_max - self.c['t_production']}")
        d, dt = self.scene["deck"], self.scene["dt"]
        self.prod_steps = int(math.ceil(self.c["t_production"] / dt / sample)) * sample
        self.trans_max = int(math.floor((self.t_max - self.c["t_production"]) / dt / sample)) * sample
        self.slice_w = (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
        self.slice_y = _deck.slice_centres(self.scene["H"], d["n_slices"])

    # ------------------------------------------------------------------ state
    def _load_state(self) -> dict:
        for f in (self.state_path, self.dir / "run.json"):     # run.json alone: a run of an older version
            if f.exists():
                st = json.loads(f.read_text())
                return _control.reconcile(st, self.p, self.dir, self.scene["dt"], self.log)
        return {"status": "running", "phase": "transient", "chunks": [], "step": 0, "finished": False,
                "t_max": self.t_max, "cpu_seconds": 0.0, "wall_seconds": 0.0, "atom_steps": 0,
                "control": _control.control_of(self.p)}

    def _save(self, st):
        st["t_max"] = self.t_max
        write_json_atomic(self.state_path, st, sort_keys=True)
        write_json_atomic(self.dir / "run.json", st, sort_keys=True)

    # ------------------------------------------------------------------ one chunk
    def _run_chunk(self, k: int, nsteps: int, dump_every: int) -> dict:
        rd = self.dir
        for sub in ("restart", "chunks", "dump"):
            (rd / sub).mkdir(exist_ok=True)
        restart_in = "none" if k == 0 else f"restart/rst.{k - 1}"
        if k > 0 and not (rd / restart_in).exists():
            raise LammpsError(f"checkpoint {rd / restart_in} missing: cannot resume chunk {k}")
        logf = rd / "chunks" / f"log.{k}.lammps"
        cmd = _real_lmp(engine.lmp_command(self.ranks, self.threads, launcher=self.launcher)) + [
            "-in", "in.couette", "-log", str(logf.relative_to(rd)), "-screen", "none", "-nocite",
            "-var", "chunk", str(k), "-var", "prev", str(k - 1), "-var", "nsteps", str(int(nsteps)),
            "-var", "dump_every", str(int(dump_every))]
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        w0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=rd, env=engine.lammps_env(self.threads), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, preexec_fn=_pdeathsig)
        wall = time.perf_counter() - w0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0 or not (rd / "restart" / f"rst.{k}").exists():
            tail = ""
            if logf.exists():
                tail = "".join(logf.read_text().splitlines(keepends=True)[-15:])
            raise LammpsError(f"LAMMPS failed in chunk {k} (exit code {proc.returncode}); log: {logf}\n"
                              f"{tail}{proc.stdout[-2000:] if proc.stdout else ''}")
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        parse_chunk(rd, k, self.scene["deck"]["n_slices"])
        return {"k": k, "steps": int(nsteps), "wall": wall, "cpu": cpu, "dump_every": int(dump_every),
                "loop_wall": _loop_seconds(logf)}

    # ------------------------------------------------------------------ main loop
    def run(self) -> dict:
        st = self._load_state()
        if st.get("finished"):
            self.log(f"[runner] {self.dir}: already finished ({st['status']}); nothing to do")
            return st
        self._log_start(st)
        while True:
            nxt = self._next_chunk(st)
            if nxt is None:
                return self._finish(st)
            if nxt == "end_transient":
                self._end_transient_at_t_max(st)
                continue
            phase_ran = st["phase"]
            r0 = resource.getrusage(resource.RUSAGE_SELF)
            info = self._run_chunk(len(st["chunks"]), *nxt)
            self._account(st, info)
            s = load_series(self.dir, len(st["chunks"]), self.scene, cache=self._chunk_cache)
            msg, remaining = self._after_transient_chunk(st, s) if phase_ran == "transient" else ("", None)
            write_timeseries(self.dir / "timeseries.csv", s, st["production"]["t0"] if "production" in st else None,
                             state=self._ts_written)
            r1 = resource.getrusage(resource.RUSAGE_SELF)
            st["runner_cpu_seconds"] = st.get("runner_cpu_seconds", 0.0) + (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            self._log_chunk(st, info, phase_ran, s, msg, remaining)
            self._save(st)

    def _log_start(self, st):
        sc, c = self.scene, self.c
        self.log(f"[runner] {self.dir}: N = {sc['N']} (+{sc['n_glued_bottom']}+{sc['n_glued_top']} glued), "
                 f"dt = {sc['dt']:.4g}, chunk = {self.chunk_steps} steps "
                 f"({self.chunk_steps * sc['dt']:.3g} d/V), t_max = {self.t_max:g}, steady window = "
                 f"{c['steady_window']:g}, production = {c['t_production']:g}; ranks {self.ranks} x threads "
                 f"{self.threads}; resuming at chunk {len(st['chunks'])} (t = {st['step'] * sc['dt']:.4g})")
        if c["steady_window"] < 4.0 * c["t_production"]:
            st["criterion_note"] = (f"steady_window = {c['steady_window']:g} < 4 t_production = {4 * c['t_production']:g}: "
                                    f"the drift test's own noise is sqrt(12) (P/W)^1.5 = "
                                    f"{12 ** 0.5 * (c['t_production'] / c['steady_window']) ** 1.5:.2f} production errors, "
                                    f"so even a stationary run rarely passes (benchmarks/results/steady_equivalence.txt)")
            self.log(f"[runner] warning: {st['criterion_note']}")

    def _next_chunk(self, st):
        """(nsteps, dump_every) of the next chunk; "end_transient" at t_max - t_production; None when done."""
        chunk = self.chunk_steps
        if st["phase"] == "transient":
            nsteps = min(chunk, self.trans_max - st["step"])
            return (nsteps, 0) if nsteps > 0 else "end_transient"
        nsteps = min(chunk, self.prod_steps - (st["step"] - st["production"]["step0"]))
        return (nsteps, st["production"]["dump_every"]) if nsteps > 0 else None

    def _account(self, st, info):
        st["chunks"].append(info)
        st["step"] += info["steps"]
        st["cpu_seconds"] += info["cpu"]
        st["wall_seconds"] += info["wall"]
        st["atom_steps"] += self.scene["atoms"]["n_atoms"] * info["steps"]
        st["atom_steps_per_s"] = st["atom_steps"] / max(st["wall_seconds"], 1e-9)
        loop = sum(c.get("loop_wall", float("nan")) for c in st["chunks"])
        # fraction of the wall time not spent time stepping: LAMMPS start-up, restart read, setup, and the
        # runner's own parsing and steady test between chunks
        st["restart_overhead"] = 1.0 - loop / (st["wall_seconds"] + st.get("runner_cpu_seconds", 0.0))

    def _end_transient_at_t_max(self, st):
        s = load_series(self.dir, len(st["chunks"]), self.scene, cache=self._chunk_cache) if st["chunks"] else None
        last = st.get("last_criterion") or {}
        status = "not_steady"
        if not self.p.get("steady_check", True):   # fixed-length protocol: report the criterion at its end
            status = ("steady" if last.get("steady") else
                      "haff_cooling" if st.get("haff", {}).get("haff") else "not_steady")
        self._end_transient(st, status, last, s)

    def _steady_test(self, s):
        sc = self.scene
        return _steady.evaluate(s["t"], s["T_mean"], s["tau_bottom"], s["tau_top"], s["sigma_bottom"],
                                s["sigma_top"], s["count"], s["ux"], H=sc["H"], slice_y=self.slice_y,
                                slice_volume=sc["wall_area"] * self.slice_w, window=self.c["steady_window"],
                                production=self.c["t_production"], tol=self.c["steady_tol"],
                                relaxation=None if self.c["steady_relaxation"] == "none" else self.c["steady_relaxation"])

    def _after_transient_chunk(self, st, s):
        """Steady test and Haff check after a transient chunk; ends the transient when one of them says so.
        Returns (log message, simulated time remaining at most)."""
        sc, dt = self.scene, self.scene["dt"]
        ev = self._steady_test(s)
        # power of the walls on the flow per area: the top wall moves at V = 1, the bottom one is at rest
        hf = _steady.haff_check(s["t"], s["T_mean"], s["E_flow"], s["tau_top"] * TOP_VELOCITY)
        hf["rate_theory"] = _steady.haff_rate_theory(sc["e"], sc["nu_bar"])
        st["last_criterion"] = {k: ev[k] for k in ("steady", "ready", "measure", "criteria", "window") if k in ev}
        if ev["ready"]:
            st["last_criterion"]["values"] = {k: v for k, v in ev["values"].items() if not isinstance(v, list)}
        st["haff"] = hf
        msg = _criterion_message(ev, hf)
        # frozen: flow at rest and unforced for a full sweep of the top wall (t >= Lx/V) -- the state is then
        # periodic in time and can never change (no gravity); nothing will ever move
        frozen = bool(st["step"] * dt >= sc["Lx"] and not np.any(s["T_mean"]) and not np.any(s["T_flow"])
                      and not any(np.any(s[c]) for c in ("bot_fx", "bot_fy", "top_fx", "top_fy")))
        end = ("not_steady" if frozen else None if not self.p.get("steady_check", True) else
               "steady" if ev["steady"] else "haff_cooling" if hf["haff"] else None)
        if frozen:
            st["frozen"] = True
        if end is not None:
            self._end_transient(st, end, ev, s)
            return msg, self.c["t_production"]
        return msg, (self.trans_max - st["step"]) * dt + self.c["t_production"]

    def _log_chunk(self, st, info, phase_ran, s, msg, remaining):
        dt, n_atoms = self.scene["dt"], self.scene["atoms"]["n_atoms"]
        if st["phase"] == "production":
            remaining = (self.prod_steps - (st["step"] - st["production"]["step0"])) * dt
        eta_label = "ETA (at most)" if st["phase"] == "transient" else "ETA"
        rate_t = info["steps"] * dt / max(info["wall"], 1e-9)   # simulated time per wall second
        self.log(f"[runner] chunk {info['k']} {phase_ran}: t = {st['step'] * dt:.4g} d/V, {info['steps'] / info['wall']:.0f} "
                 f"steps/s, {n_atoms * info['steps'] / info['wall']:.3g} atom-steps/s, T_mean = "
                 f"{s['T_mean'][-1]:.4g}; {msg}{'; ' if msg else ''}{eta_label} {remaining / rate_t:.0f} s")

    def _end_transient(self, st, status, ev, s):
        dt = self.scene["dt"]
        st["status_transient"] = status
        st["transient_end"] = st["step"] * dt
        st["reason"] = self._reason(st, status, ev, s)
        if ev is not None and ev.get("ready"):
            st["steady_window"] = ev["window"]
            st["criteria"] = ev["criteria"]
            if "values" in ev:
                st["criteria_values"] = {k: v for k, v in ev["values"].items() if not isinstance(v, list)}
        dump_every, why = self._dump_interval(st, s)
        st["phase"] = "production"
        st["production"] = {"step0": st["step"], "t0": st["step"] * dt, "dump_every": dump_every,
                            "dump_time": dump_every * dt, "why": why}
        self.log(f"[runner] transient ended: {status} at t = {st['step'] * dt:.4g}; production of "
                 f"{self.c['t_production']:g} d/V, dumps every {dump_every} steps ({dump_every * dt:.4g} d/V): {why}")

    def _reason(self, st, status, ev, s) -> str:
        if status == "steady":
            r = ("the steady test holds: no tracked drift times t_production exceeds the production's own error on "
                 "the last two windows; T blocks, wall balance and symmetry hold on the last window")
        elif status == "haff_cooling":
            h = st["haff"]
            r = h["description"] + (f"; T_mean^(-1/2) grows at {_g(h.get('rate'))} +- {_g(h.get('rate_err'))} "
                                    f"per d/V (kinetic theory at nu_bar, Carnahan-Starling g0: {_g(h.get('rate_theory'))})")
        else:
            failing = [k for k, c in (ev or {}).get("criteria", {}).items() if not c["ok"]]
            r = ("flow frozen (ended early)" if st.get("frozen") else "t_max - t_production reached") + \
                f"; failing criteria: {failing or 'window never filled'}"
            if s is not None and len(s["t"]) and float(np.max(np.abs(s["T_mean"]))) == 0.0:
                r += ("; the flow never moved (T_mean = 0 throughout: no flowing sphere within reach of "
                      "the moving wall at the start)")
            elif st.get("haff", {}).get("decaying"):
                r += "; " + st["haff"]["description"]
        if not self.p.get("steady_check", True):
            r = "fixed-length transient (steady_check false); criterion at its end: " + r
        return r

    def _dump_interval(self, st, s):
        """Steps between production dumps: given, or the decorrelation time of the slice profiles over the last
        steady window, capped at t_production / production_samples."""
        p, dt = self.p, self.scene["dt"]
        sample = int(self.scene["deck"]["sample_every"])
        if p.get("dump_every"):
            return int(p["dump_every"]), "given"
        tau = None
        if s is not None and len(s["t"]) > 8:
            sel = s["t"] >= s["t"][-1] - self.c["steady_window"]
            occ = s["count"][sel].mean(axis=0) >= 1
            tau = _steady.autocorr_time(np.hstack([s["count"][sel][:, occ], s["ux"][sel][:, occ]]), sample * dt)
        t_dec = tau if tau is not None else sample * dt
        cap = self.c["t_production"] / p["production_samples"]
        dump_every = max(1, int(round(min(max(t_dec, sample * dt), cap) / dt)))
        st["decorrelation_time"] = t_dec
        return dump_every, (f"decorrelation time {t_dec:.4g} d/V (integrated autocorrelation time of the per-slice "
                            f"counts and mean velocities over the last steady_window), capped at "
                            f"t_production/production_samples = {cap:.4g} d/V")

    def _finish(self, st):
        sc = self.scene
        s = load_series(self.dir, len(st["chunks"]), sc, cache=self._chunk_cache)
        t0 = st["production"]["t0"]
        write_timeseries(self.dir / "timeseries.csv", s, t0)     # the product: one atomic rewrite
        prof = production_profile(s, sc, t0)
        sel = s["t"] > t0 + 1e-12
        vir = mop_profile(s, sel, source="vir")
        _write_production_profile(self.dir / "production_profile.csv", prof, vir)
        nb = 8 if sel.sum() >= 16 else max(2, int(sel.sum()) // 2)
        pv = {}
        for k in ("T_mean", "tau_bottom", "tau_top", "sigma_bottom", "sigma_top"):
            if sel.sum() >= 4:
                pv[k], pv[k + "_err"] = _steady.mean_err(s[k][sel], nb)
        st["production_values"] = pv
        st["stiffness_check"] = stiffness_check(prof, pv, vir, sc["kn"], self.p["fr_tol"], self.p["kn_over_sigma_min"])
        st["production"]["t1"] = st["step"] * sc["dt"]
        st["production"]["window"] = [t0, st["step"] * sc["dt"]]
        dumps = sorted(int(f.name.split(".")[1]) for f in (self.dir / "dump").glob("atoms.*.gz"))
        st["production"]["dump_steps"] = [dumps[0], dumps[-1], len(dumps)] if dumps else []
        st["status"] = st["status_transient"]
        st["finished"] = True
        self._save(st)
        self.log(f"[runner] finished: {st['status']}; production t = [{t0:.4g}, {st['step'] * sc['dt']:.4g}], "
                 f"{len(dumps)} dumps; T_mean = {pv.get('T_mean', float('nan')):.4g} +- "
                 f"{pv.get('T_mean_err', float('nan')):.2g}; cpu {st['cpu_seconds']:.1f} s, "
                 f"{st['atom_steps_per_s']:.3g} atom-steps/s; restart overhead {100 * st['restart_overhead']:.1f} %; "
                 f"stiffness on the measured profile: {'; '.join(st['stiffness_check']['flags']) or 'within tolerance'}")
        return st


def _write_production_profile(path: Path, prof: dict, vir: dict | None):
    """production_profile.csv: y, nu, u, T per slice (and the slice stresses from the per-atom virial with their
    block errors, when the run has them)."""
    cols, names = [prof["y"], prof["nu"], prof["u"], prof["T"]], ["y", "nu", "u", "T"]
    if vir is not None:
        for k in ("sigma_yy", "sigma_xy"):
            cols += [vir[k], vir[k + "_err"]]
            names += [k, k + "_err"]
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.column_stack(cols), delimiter=",", header=",".join(names), comments="", fmt="%.8g")


def _criterion_message(ev: dict, hf: dict) -> str:
    if not ev["ready"]:
        return "steady measure: window not full yet"
    msg = f"steady measure {ev['measure']:.3g} (<=1 steady; failing: {','.join(ev.get('failing', [])) or '-'})"
    v = ev["values"]
    if v.get("drift"):
        msg += "; drift x t_production / error: " + " ".join(f"{k} {r[-1]:.2g}" if r else f"{k} -"
                                                            for k, r in v["drift"].items())
    if "compaction_z" in v:
        msg += (f"; core compaction {100 * v['compaction_rate']:+.2g} +- {100 * v['compaction_rate_err']:.1g}"
                f" per 100 d/V (z = {v['compaction_z']:+.1f})")
    if hf.get("slope") is not None:
        msg += (f"; Haff check: {hf['outcome']} (log-log slope {_g(hf['slope'])} +- {_g(hf['slope_err'])}, "
                f"walls' power fraction {_g(hf.get('wall_power_fraction'))})")
    return msg


def run(rundir, ranks=None, threads=None, t_max=None, log=None, control=None, launcher=None) -> dict:
    """Run (or resume) the Couette run in ``rundir``; returns the final run.json content. ``control``: the
    run-control keys (``lammps_inputs.runcontrol``) over the scene's; ``launcher``: MPI launcher (e.g. srun)."""
    return Runner(rundir, ranks=ranks, threads=threads, t_max=t_max, log=log, control=control,
                  launcher=launcher).run()
