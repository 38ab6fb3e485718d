"""Run control of a LAMMPS run: how long and by which criterion it goes on, separate from the scene.

A scene (``scene.json``, ``in.couette``, ``data.couette``) is fixed by the keys that define the physics
(geometry, N/nu_bar, walls, initial state, seed, contact model). How long the run goes on and when it is
called steady (``RUN_CONTROL_KEYS``) come from ``run_control.json`` (``python -m lammps_inputs run
--control``) and may change between invocations. The runner then resumes from its last checkpoint;
:func:`reconcile` turns the saved state into the state the new run control asks for, never throwing a
completed chunk away:

- ``t_max``, ``t_production`` or a steady-criterion key changed on a run whose transient ended ``not_steady``
  (not frozen): the transient is *reopened*: the old production window becomes transient history (its dumps
  move to ``superseded/production.<i>/``), and the criterion is tested again after the next chunk with
  the new keys, up to the new ``t_max - t_production``;
- a criterion key changed on a run that ended steady (or Haff cooling): re-evaluated in the same way (the
  transient is reopened: the next chunk is tested with the new criterion);
- ``t_production`` raised on a finished run: its production is extended (more chunks with dumps);
  lowered: nothing to do (the window is longer than asked, state records it);
- ``dump_every`` changed on a run in or after production: the production window is run again from the
  checkpoint at its start (its old dumps move to ``superseded/``);
- products missing (``timeseries.csv``, ``production_profile.csv``, the production dumps; e.g. removed by
  Snakemake after a failed job): rebuilt from the chunks, or, for dumps, by running the production window
  again from the checkpoint at its start.

``state.json`` is the runner's state (never a Snakemake output, so Snakemake never deletes it); ``run.json``
is its copy, the declared product.
"""
from __future__ import annotations

import json
import math
import numbers
import shutil
from pathlib import Path

#: keys of run_control.json with (default, allowed range); the defaults are the scene generator's
RUN_CONTROL_KEYS = {
    "t_max": "maximum simulated time in d/V, > 0 (including the production window)",
    "t_production": "production window in d/V, 0 < t_production < t_max",
    "steady_window": "window of the steady criterion in d/V, 0 < steady_window <= t_max - t_production",
    "steady_tol": "relative tolerance of the steady criterion, 0 < steady_tol <= 1",
    "steady_relaxation": "relaxation bound of the steady criterion: 'upper', 'point' or 'none'",
    "dump_every": "steps between dumps, integer >= 1, or null (from the decorrelation time)",
}
CRITERION_KEYS = ("steady_window", "steady_tol", "steady_relaxation")
#: parameter keys of scene.json that do not define the scene: the run control, the layout and the runner's protocol
#: switches (every other validated parameter is scene identity, see :func:`same_scene`)
NOT_SCENE_KEYS = (*RUN_CONTROL_KEYS, "ranks", "threads", "production_samples", "steady_check")
STATE_FILE = "state.json"
CONTROL_FILE = "run_control.json"


def validate_control(control: dict, where: str = "run control") -> dict:
    """The run-control keys checked (ValueError naming the key and its range); unknown keys refused."""
    if not isinstance(control, dict):
        raise ValueError(f"{where}: not a JSON object")
    unknown = set(control) - set(RUN_CONTROL_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(RUN_CONTROL_KEYS)}")
    out = {}
    for k, v in control.items():
        if k == "dump_every" and v is None:
            out[k] = None
            continue
        if k == "steady_relaxation":
            if v not in ("upper", "point", "none"):
                raise ValueError(f"{where}: {k} = {v!r} is out of range ({RUN_CONTROL_KEYS[k]})")
            out[k] = v
            continue
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{where}: {k} = {v!r} is out of range ({RUN_CONTROL_KEYS[k]})")
        if k == "dump_every" and v != int(v):
            raise ValueError(f"{where}: {k} = {v!r} is not an integer ({RUN_CONTROL_KEYS[k]})")
        out[k] = int(v) if k == "dump_every" else float(v)
    if out.get("steady_tol", 0.5) > 1:
        raise ValueError(f"{where}: steady_tol = {out['steady_tol']!r} is out of range ({RUN_CONTROL_KEYS['steady_tol']})")
    return out


def read_control(path) -> dict:
    try:
        control = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"--control {path}: cannot read a JSON object ({exc})") from None
    return validate_control(control, where=f"--control {path}")


def same_scene(recorded: dict, params: dict) -> bool:
    """Whether case parameters ``params`` define the scene already built from ``recorded`` (scene.json "params"):
    every validated key but the run control, the layout, the protocol switches and the workflow's bookkeeping."""
    from .scene import PASS_THROUGH, validate_params

    a, b = validate_params(params), dict(recorded)
    keys = set(a) - set(NOT_SCENE_KEYS) - set(PASS_THROUGH)
    return all(k in b and a[k] == b[k] for k in keys)


def effective_params(scene_params: dict, control: dict | None) -> dict:
    """The run parameters: the scene's recorded ones, overridden by the run control."""
    p = dict(scene_params)
    p.update(control or {})
    if not p["t_production"] < p["t_max"]:
        raise ValueError(f"run control: t_production = {p['t_production']!r} must be smaller than t_max = "
                         f"{p['t_max']!r}")
    return p


def control_of(p: dict) -> dict:
    """The run control of parameters ``p``; a run made before ``steady_relaxation`` existed tested without it."""
    c = {k: p.get(k) for k in RUN_CONTROL_KEYS}
    c["steady_relaxation"] = c["steady_relaxation"] or "none"
    return c


def _supersede_dumps(rundir: Path, st: dict, why: str, log) -> None:
    dump = rundir / "dump"
    files = sorted(dump.glob("*")) if dump.is_dir() else []
    i = len(st.get("superseded", []))
    if files:
        dest = rundir / "superseded" / f"production.{i}"
        dest.mkdir(parents=True, exist_ok=True)
        for f in files:
            shutil.move(str(f), dest / f.name)
    st.setdefault("superseded", []).append({"why": why, "production": st.get("production"), "dumps": len(files),
                                            "status": st.get("status_transient")})
    log(f"[runner] {why}: {len(files)} dump files of the old production window moved to superseded/production.{i}")


def _reopen_transient(rundir: Path, st: dict, why: str, log) -> None:
    """Make the finished (or producing) run transient again; all chunks are kept as its history."""
    _supersede_dumps(rundir, st, why, log)
    for k in ("production", "status_transient", "transient_end", "reason", "production_values", "criteria",
              "criteria_values", "steady_window", "frozen"):
        st.pop(k, None)
    st.update(status="running", phase="transient", finished=False)
    log(f"[runner] transient reopened at t = {st['step']:d} steps: {why}")


def _rewind_production(rundir: Path, st: dict, why: str, log) -> None:
    """Run the production window again from the checkpoint at its start (transient chunks kept)."""
    step0 = st["production"]["step0"]
    keep, step = [], 0
    for c in st["chunks"]:
        if step >= step0:
            break
        keep.append(c)
        step += c["steps"]
    _supersede_dumps(rundir, st, why, log)
    st["chunks"] = keep
    st["step"] = step
    for k in ("production_values",):
        st.pop(k, None)
    for k in ("t1", "window", "dump_steps"):
        st["production"].pop(k, None)
    st.update(status="running", phase="production", finished=False)
    log(f"[runner] production rewound to its start (chunk {len(keep)}, step {step}): {why}")


def _production_dumps(rundir: Path) -> int:
    d = rundir / "dump"
    return len(list(d.glob("atoms.*"))) if d.is_dir() else 0


def reconcile(st: dict, p: dict, rundir, dt: float, log=print) -> dict:
    """The saved run state ``st`` brought in line with the run parameters ``p`` (see the module docstring).
    Records the run control it now follows in ``st["control"]``."""
    rundir = Path(rundir)
    new = control_of(p)
    old = control_of(st.get("control") or new)
    changed = sorted(k for k in new if old.get(k) != new[k])
    if changed:
        log(f"[runner] run control changed: " + ", ".join(f"{k} {old.get(k)!r} -> {new[k]!r}" for k in changed))
    in_production = "production" in st and st["step"] > st["production"]["step0"]
    if st.get("finished"):
        status = st.get("status_transient")
        crit = [k for k in changed if k in CRITERION_KEYS]
        # more time helps only if the transient may now go beyond where the run already is
        longer = new["t_max"] > (old.get("t_max") or 0) and st["step"] * dt < new["t_max"] - new["t_production"]
        if status == "not_steady" and not st.get("frozen") and (longer or crit or "t_production" in changed):
            _reopen_transient(rundir, st, f"not steady before; {', '.join(changed)} changed", log)
        elif crit and status in ("steady", "haff_cooling"):
            _reopen_transient(rundir, st, f"steady criterion changed ({', '.join(crit)}): re-evaluated", log)
        elif "dump_every" in changed:
            _rewind_production(rundir, st, "dump_every changed", log)
        elif "t_production" in changed and new["t_production"] > old["t_production"]:
            st.update(status="running", phase="production", finished=False)
            for k in ("t1", "window", "dump_steps"):
                st["production"].pop(k, None)
            log(f"[runner] production extended to t_production = {new['t_production']:g}")
        elif _production_dumps(rundir) == 0 and st.get("production", {}).get("step0", 0) < st["step"]:
            _rewind_production(rundir, st, "production dumps missing", log)
        elif not all((rundir / f).exists() for f in ("timeseries.csv", "production_profile.csv")):
            st.update(finished=False)           # the runner's loop rewrites them at once (production done)
            log("[runner] products missing: rewritten from the chunks")
    elif in_production and ("dump_every" in changed or _production_dumps(rundir) == 0):
        _rewind_production(rundir, st, "dump_every changed" if "dump_every" in changed else
                           "production dumps missing", log)
    _sweep_stale_dumps(rundir, st, log)
    st["control"] = new
    return st


def _dump_step(f: Path) -> int | None:
    try:
        return int(f.name.split(".")[1])
    except (IndexError, ValueError):
        return None


def _sweep_stale_dumps(rundir: Path, st: dict, log) -> None:
    """Dumps that do not belong to the current production window (e.g. an old window Snakemake restored after a
    failed rerun) move to superseded/, so that the profiles never mix two windows."""
    d = rundir / "dump"
    if not d.is_dir():
        return
    step0 = st["production"]["step0"] if st.get("phase") == "production" and "production" in st else None
    stale = [f for f in d.iterdir() if step0 is None or (_dump_step(f) is not None and _dump_step(f) < step0)]
    if stale:
        dest = rundir / "superseded" / f"stale.{len(st.get('superseded', []))}"
        dest.mkdir(parents=True, exist_ok=True)
        for f in stale:
            shutil.move(str(f), dest / f.name)
        st.setdefault("superseded", []).append({"why": "dumps outside the current production window",
                                                "dumps": len(stale), "status": st.get("status_transient")})
        log(f"[runner] {len(stale)} dump files outside the current production window moved to {dest.name}")
