"""Run a Couette scene with LAMMPS, chunk by chunk, to a steady state and through a production window.

Design: every chunk is one LAMMPS process running ``in.couette`` for ``chunk_steps`` steps, starting from
the previous chunk's restart file (chunk 0 from ``data.couette``) and writing its own restart at the end.
Each chunk therefore starts from a binary checkpoint, whether the run was interrupted or not, so a killed
run resumed from its last restart repeats exactly the chunks it lost and ends with the same result; all
decisions (steady or not, dump interval) are functions of completed chunks only.  ``run.json`` holds the
state; a finished run (status not "running") is left untouched by a rerun.

Phases:
- transient: chunks without dumps; after each, the steady criterion (``lammps_inputs.steady``) is tested
  on the last ``steady_window``; it ends when the criterion holds (status "steady"), when Haff cooling is
  detected ("haff_cooling": ``steady.haff_check`` -- T_mean fallen below 5 % of its maximum with log-log slope
  -2 +- 0.5 over the last half of the run, and the walls supplying at most 20 % of the dissipated power), or
  when ``t_max - t_production`` is reached ("not_steady"; a decaying run says in ``reason`` what the Haff check
  saw: slope, walls' share of the dissipation);
- production: ``t_production`` more with per-atom and contact dumps every ``dump_every`` steps; unless
  given, ``dump_every`` = the decorrelation time of the slice profiles (integrated autocorrelation time of
  the per-slice counts and mean velocities over the steady window), but at most
  ``t_production / production_samples`` so that the window holds at least ``production_samples`` dumps.

Outputs (besides LAMMPS's own): ``timeseries.csv`` (t, T_mean, wall forces per area, stresses, T_global, E_flow),
``production_profile.csv`` (simple slice averages of nu, u, T over the production window, a quick look;
``granpost`` does the real coarse-graining), ``run.json``.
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


def _numeric_rows(path: Path, ncol: int) -> np.ndarray:
    rows = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("#"):
                continue
            parts = line.split()
            if len(parts) == ncol:
                rows.append(parts)
    return np.array(rows, dtype=float).reshape(-1, ncol)


def parse_chunk(rundir: Path, k: int, n_slices: int) -> dict:
    """Read chunk ``k``'s fix ave/time and fix ave/chunk files into arrays (and cache them as npz)."""
    ts = _numeric_rows(rundir / "chunks" / f"ts.{k}.txt", 1 + len(_deck.TS_COLUMNS))
    # ave/chunk: a "step nchunks total" line then n_slices rows "chunk coord count vx vy vz v2"
    heads, rows = [], []
    with open(rundir / "chunks" / f"slices.{k}.txt") as fh:
        for line in fh:
            if line.startswith("#"):
                continue
            parts = line.split()
            if len(parts) == 3:
                heads.append(float(parts[0]))
            elif len(parts) == len(_deck.SLICE_COLUMNS):
                rows.append(parts)
    sl = np.array(rows, dtype=float).reshape(len(heads), n_slices, len(_deck.SLICE_COLUMNS))
    out = {"ts_step": ts[:, 0].astype(np.int64), "ts": ts[:, 1:], "sl_step": np.array(heads, dtype=np.int64),
           "count": sl[:, :, 2], "vx": sl[:, :, 3], "vy": sl[:, :, 4], "vz": sl[:, :, 5], "v2": sl[:, :, 6]}
    np.savez(rundir / "chunks" / f"data.{k}.npz", **out)
    return out


def load_series(rundir: Path, n_chunks: int, scene: dict) -> dict:
    """The time series of chunks 0..n_chunks-1, joined by timestep (samples where both files have data)."""
    parts = []
    for k in range(n_chunks):
        f = rundir / "chunks" / f"data.{k}.npz"
        if f.exists():
            d = dict(np.load(f))
        else:
            d = parse_chunk(rundir, k, scene["deck"]["n_slices"])
        parts.append(d)
    if not parts:
        return {}
    ts_step = np.concatenate([p["ts_step"] for p in parts])
    ts = np.concatenate([p["ts"] for p in parts])
    sl_step = np.concatenate([p["sl_step"] for p in parts])
    keys = ("count", "vx", "vy", "vz", "v2")
    sl = {k: np.concatenate([p[k] for p in parts]) for k in keys}
    # de-duplicate (a chunk's first ave/chunk sample repeats the previous chunk's last one)
    _, i_ts = np.unique(ts_step, return_index=True)
    _, i_sl = np.unique(sl_step, return_index=True)
    ts_step, ts = ts_step[i_ts], ts[i_ts]
    sl_step = sl_step[i_sl]
    sl = {k: v[i_sl] for k, v in sl.items()}
    common, a, b = np.intersect1d(ts_step, sl_step, return_indices=True)
    ts = ts[a]
    sl = {k: v[b] for k, v in sl.items()}
    dt = scene["dt"]
    A = scene["wall_area"]
    c = sl["count"]
    ntot = c.sum(axis=1)
    # local temperature per slice (granular units: <|V|^2>/3), then the mass-weighted space average
    with np.errstate(invalid="ignore", divide="ignore"):
        Ts = np.where(c > 0, (sl["v2"] - sl["vx"] ** 2 - sl["vy"] ** 2 - sl["vz"] ** 2) / 3.0, 0.0)
    T_mean = (c * Ts).sum(axis=1) / np.maximum(ntot, 1)
    # kinetic energy of the flow per wall area, and the fluctuation about the *global* mean velocity (what the
    # thesis's misprinted T-bar formula intends: it counts the mean-flow profile as temperature)
    E_flow = 0.5 * SPHERE_MASS * (c * sl["v2"]).sum(axis=1) / A
    n1 = np.maximum(ntot, 1)
    vmean2 = sum(((c * sl[k]).sum(axis=1) / n1) ** 2 for k in ("vx", "vy", "vz"))
    T_global = ((c * sl["v2"]).sum(axis=1) / n1 - vmean2) / 3.0
    col = {n: ts[:, i] for i, n in enumerate(_deck.TS_COLUMNS)}
    # force of the flow on each wall = on its glued spheres + on its flat plane (= - force of plane on flow)
    bfx = col["bot_glued_fx"] - col["bot_flat_fx"]
    bfy = col["bot_glued_fy"] - col["bot_flat_fy"]
    tfx = col["top_glued_fx"] - col["top_flat_fx"]
    tfy = col["top_glued_fy"] - col["top_flat_fy"]
    return {
        "step": common, "t": common * dt, "T_mean": T_mean, "T_flow": col["T_flow_lmp"] / SPHERE_MASS,
        "T_global": T_global, "E_flow": E_flow,
        "bot_fx": bfx / A, "bot_fy": bfy / A, "top_fx": tfx / A, "top_fy": tfy / A,
        # stresses: compression positive, shear positive when transmitted from the moving top wall
        "tau_bottom": bfx / A, "tau_top": -tfx / A, "sigma_bottom": -bfy / A, "sigma_top": tfy / A,
        "bot_flat_fy": -col["bot_flat_fy"] / A, "top_flat_fy": -col["top_flat_fy"] / A,
        "count": c, "ux": np.where(c > 0, sl["vx"], 0.0), "T_slice": Ts,
    }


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
        if self.scene["params"].get("chunk_time") is None:
            quarter = int(0.25 * float(p["steady_window"]) / self.scene["dt"] / sample) * sample
            self.chunk_steps = max(sample, min(self.chunk_steps, quarter))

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
        return {"k": k, "steps": int(nsteps), "wall": wall, "cpu": cpu, "dump_every": int(dump_every)}

    # ------------------------------------------------------------------ main loop
    def run(self) -> dict:
        st = self._load_state()
        if st.get("finished"):
            self.log(f"[runner] {self.dir}: already finished ({st['status']}); nothing to do")
            return st
        sc, p = self.scene, self.p
        dt = sc["dt"]
        n_atoms = sc["atoms"]["n_atoms"]
        chunk = self.chunk_steps
        sample = int(sc["deck"]["sample_every"])
        prod_steps = int(math.ceil(p["t_production"] / dt / sample)) * sample
        trans_max = int(math.floor((self.t_max - p["t_production"]) / dt / sample)) * sample
        window = float(p["steady_window"])
        if window > self.t_max - p["t_production"]:
            raise ValueError(f"steady_window = {window} does not fit in t_max - t_production = "
                             f"{self.t_max - p['t_production']}")
        d = sc["deck"]
        slice_w = (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
        slice_y = _deck.slice_centres(sc["H"], d["n_slices"])
        self.log(f"[runner] {self.dir}: N = {sc['N']} (+{sc['n_glued_bottom']}+{sc['n_glued_top']} glued), "
                 f"dt = {dt:.4g}, chunk = {chunk} steps ({chunk * dt:.3g} d/V), t_max = {self.t_max:g}, "
                 f"steady window = {window:g}, production = {p['t_production']:g}; ranks {self.ranks} x "
                 f"threads {self.threads}; resuming at chunk {len(st['chunks'])} (t = {st['step'] * dt:.4g})")
        while True:
            k = len(st["chunks"])
            if st["phase"] == "transient":
                nsteps = min(chunk, trans_max - st["step"])
                if nsteps <= 0:
                    s = load_series(self.dir, len(st["chunks"]), sc) if st["chunks"] else None
                    last = st.get("last_criterion") or {}
                    status = "not_steady"
                    if not p.get("steady_check", True):   # fixed-length protocol: report the criterion at its end
                        status = ("steady" if last.get("steady") else
                                  "haff_cooling" if st.get("haff", {}).get("haff") else "not_steady")
                    self._end_transient(st, status, last, s)
                    continue
                info = self._run_chunk(k, nsteps, 0)
            else:
                done = st["step"] - st["production"]["step0"]
                nsteps = min(chunk, prod_steps - done)
                if nsteps <= 0:
                    return self._finish(st)
                info = self._run_chunk(k, nsteps, st["production"]["dump_every"])
            st["chunks"].append(info)
            st["step"] += info["steps"]
            st["cpu_seconds"] += info["cpu"]
            st["wall_seconds"] += info["wall"]
            st["atom_steps"] += n_atoms * info["steps"]
            st["atom_steps_per_s"] = st["atom_steps"] / max(st["wall_seconds"], 1e-9)
            t_now = st["step"] * dt
            phase_ran = st["phase"]
            s = load_series(self.dir, len(st["chunks"]), sc)
            msg = ""
            if st["phase"] == "transient":
                ev = _steady.evaluate(s["t"], s["T_mean"], s["tau_bottom"], s["tau_top"], s["sigma_bottom"],
                                      s["sigma_top"], s["count"], s["ux"], H=sc["H"], slice_y=slice_y,
                                      slice_volume=sc["wall_area"] * slice_w, window=window, tol=p["steady_tol"])
                # power of the walls on the flow per area: the top wall moves at V = 1, the bottom one is at rest
                hf = _steady.haff_check(s["t"], s["T_mean"], s["E_flow"], s["tau_top"] * TOP_VELOCITY)
                hf["rate_theory"] = _steady.haff_rate_theory(sc["e"], sc["nu_bar"])
                st["last_criterion"] = {k2: ev[k2] for k2 in ("steady", "ready", "measure", "criteria", "window")
                                        if k2 in ev}
                if ev["ready"]:
                    st["last_criterion"]["values"] = {k2: v for k2, v in ev["values"].items() if not isinstance(v, list)}
                st["haff"] = hf
                msg = (f"steady measure {ev['measure']:.3g} (<=1 steady; failing: {','.join(ev.get('failing', [])) or '-'})"
                       if ev["ready"] else "steady measure: window not full yet")
                if ev["ready"] and "compaction_z" in ev["values"]:
                    v = ev["values"]
                    msg += (f"; core compaction {100 * v['compaction_rate']:+.2g} +- {100 * v['compaction_rate_err']:.1g}"
                            f" per 100 d/V (z = {v['compaction_z']:+.1f})")
                if hf.get("slope") is not None:
                    msg += (f"; Haff check: {hf['outcome']} (log-log slope {_g(hf['slope'])} +- {_g(hf['slope_err'])}, "
                            f"walls' power fraction {_g(hf.get('wall_power_fraction'))})")
                remaining = (trans_max - st["step"]) * dt + p["t_production"]
                # frozen: flow at rest and unforced for a full sweep of the top wall (t >= Lx/V) -- the state is
                # then periodic in time and can never change (no gravity); nothing will ever move
                frozen = bool(t_now >= sc["Lx"] and not np.any(s["T_mean"]) and not np.any(s["T_flow"])
                              and not any(np.any(s[c]) for c in ("bot_fx", "bot_fy", "top_fx", "top_fy")))
                if frozen:
                    st["frozen"] = True
                    self._end_transient(st, "not_steady", ev, s)
                    remaining = p["t_production"]
                elif not p.get("steady_check", True):
                    pass
                elif ev["steady"]:
                    self._end_transient(st, "steady", ev, s)
                    remaining = p["t_production"]
                elif hf["haff"]:
                    self._end_transient(st, "haff_cooling", ev, s)
                    remaining = p["t_production"]
                eta_label = "ETA (at most)" if st["phase"] == "transient" else "ETA"
            else:
                remaining = (prod_steps - (st["step"] - st["production"]["step0"])) * dt
                eta_label = "ETA"
            rate_t = info["steps"] * dt / max(info["wall"], 1e-9)   # simulated time per wall second
            self.log(f"[runner] chunk {k} {phase_ran}: t = {t_now:.4g} d/V, {info['steps'] / info['wall']:.0f} "
                     f"steps/s, {n_atoms * info['steps'] / info['wall']:.3g} atom-steps/s, T_mean = "
                     f"{s['T_mean'][-1]:.4g}; {msg}{'; ' if msg else ''}{eta_label} {remaining / rate_t:.0f} s")
            write_timeseries(self.dir / "timeseries.csv", s,
                             st["production"]["t0"] if "production" in st else None)
            self._save(st)

    def _end_transient(self, st, status, ev, s):
        sc, p = self.scene, self.p
        dt = sc["dt"]
        st["status_transient"] = status
        st["transient_end"] = st["step"] * dt
        if status == "steady":
            st["reason"] = "all steady criteria hold on the last steady_window"
        elif status == "haff_cooling":
            h = st["haff"]
            st["reason"] = h["description"] + (f"; T_mean^(-1/2) grows at {_g(h.get('rate'))} +- {_g(h.get('rate_err'))} "
                                               f"per d/V (kinetic theory at nu_bar, Carnahan-Starling g0: "
                                               f"{_g(h.get('rate_theory'))})")
        else:
            failing = [k for k, c in (ev or {}).get("criteria", {}).items() if not c["ok"]]
            st["reason"] = ("flow frozen (ended early)" if st.get("frozen") else "t_max - t_production reached") + \
                f"; failing criteria: {failing or 'window never filled'}"
            if s is not None and len(s["t"]) and float(np.max(np.abs(s["T_mean"]))) == 0.0:
                st["reason"] += ("; the flow never moved (T_mean = 0 throughout: no flowing sphere within reach of "
                                 "the moving wall at the start)")
            elif st.get("haff", {}).get("decaying"):
                st["reason"] += "; " + st["haff"]["description"]
        if ev is not None and ev.get("ready"):
            st["steady_window"] = ev["window"]
            st["criteria"] = ev["criteria"]
            if "values" in ev:
                st["criteria_values"] = {k: v for k, v in ev["values"].items() if not isinstance(v, list)}
        if not p.get("steady_check", True):
            st["reason"] = "fixed-length transient (steady_check false); criterion at its end: " + st["reason"]
        sample = int(sc["deck"]["sample_every"])
        if p.get("dump_every"):
            dump_every, why = int(p["dump_every"]), "given"
        else:
            tau = None
            if s is not None and len(s["t"]) > 8:
                w0 = s["t"][-1] - float(p["steady_window"])
                sel = s["t"] >= w0
                occ = s["count"][sel].mean(axis=0) >= 1
                x = np.hstack([s["count"][sel][:, occ], s["ux"][sel][:, occ]])
                tau = _steady.autocorr_time(x, sample * dt)
            t_dec = tau if tau is not None else sample * dt
            t_dump = min(max(t_dec, sample * dt), p["t_production"] / p["production_samples"])
            dump_every = max(1, int(round(t_dump / dt)))
            why = (f"decorrelation time {t_dec:.4g} d/V (integrated autocorrelation time of the per-slice counts "
                   f"and mean velocities over the last steady_window), capped at t_production/production_samples = "
                   f"{p['t_production'] / p['production_samples']:.4g} d/V")
            st["decorrelation_time"] = t_dec
        st["phase"] = "production"
        st["production"] = {"step0": st["step"], "t0": st["step"] * dt, "dump_every": dump_every,
                            "dump_time": dump_every * dt, "why": why}
        self.log(f"[runner] transient ended: {status} at t = {st['step'] * dt:.4g}; production of "
                 f"{p['t_production']:g} d/V, dumps every {dump_every} steps ({dump_every * dt:.4g} d/V): {why}")

    def _finish(self, st):
        sc = self.scene
        s = load_series(self.dir, len(st["chunks"]), sc)
        t0 = st["production"]["t0"]
        write_timeseries(self.dir / "timeseries.csv", s, t0)
        prof = production_profile(s, sc, t0)
        with atomic_path(self.dir / "production_profile.csv") as tmp:
            np.savetxt(tmp, np.column_stack([prof["y"], prof["nu"], prof["u"], prof["T"]]), delimiter=",",
                       header="y,nu,u,T", comments="", fmt="%.8g")
        sel = s["t"] > t0 + 1e-12
        nb = 8 if sel.sum() >= 16 else max(2, int(sel.sum()) // 2)
        pv = {}
        for k in ("T_mean", "tau_bottom", "tau_top", "sigma_bottom", "sigma_top"):
            if sel.sum() >= 4:
                m, e = _steady.mean_err(s[k][sel], nb)
                pv[k] = m
                pv[k + "_err"] = e
        st["production_values"] = pv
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
                 f"{st['atom_steps_per_s']:.3g} atom-steps/s")
        return st


def run(rundir, ranks=None, threads=None, t_max=None, log=None, control=None, launcher=None) -> dict:
    """Run (or resume) the Couette run in ``rundir``; returns the final run.json content. ``control``: the
    run-control keys (``lammps_inputs.runcontrol``) over the scene's; ``launcher``: MPI launcher (e.g. srun)."""
    return Runner(rundir, ranks=ranks, threads=threads, t_max=t_max, log=log, control=control,
                  launcher=launcher).run()
