"""``python -m lammps_inputs status RESULTS``: progress of every LAMMPS run under a results folder.

Per case (a folder holding ``run/``): phase, simulated time t, the steady criteria failing at the last test,
LAMMPS CPU seconds so far and the ETA (wall time left at the run's own rate so far; in the transient an upper
bound: the run may become steady earlier). Read from the runner's files only: ``run/state.json`` (or
``run.json``), ``run/scene.json`` and the case's ``run_control.json``; nothing is started or changed.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from .runcontrol import CONTROL_FILE, STATE_FILE


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _failing(st: dict) -> str:
    last = st.get("last_criterion") or {}
    if st.get("finished") and st.get("criteria"):
        crit = st["criteria"]
    elif last.get("ready"):
        crit = last.get("criteria") or {}
    else:
        return "window not full" if st.get("phase") == "transient" and not st.get("finished") else "-"
    bad = [k for k, c in crit.items() if isinstance(c, dict) and not c.get("ok", True)]
    return ",".join(bad) or "none"


def case_status(case_dir) -> dict:
    """One row of the status table (a dict; ``eta_s`` None when finished or unknown)."""
    case_dir = Path(case_dir)
    run = case_dir / "run"
    row = {"case": case_dir.name, "phase": "no scene yet", "t": None, "t_max": None, "failing": "-",
           "cpu_s": 0.0, "eta_s": None, "updated_s_ago": None}
    scene = _read(run / "scene.json")
    if scene is None:
        return row
    control = _read(case_dir / CONTROL_FILE) or {}
    p = dict(scene.get("params", {}), **control)
    row["t_max"] = p.get("t_max")
    path = run / STATE_FILE if (run / STATE_FILE).exists() else run / "run.json"
    st = _read(path)
    if st is None:
        row["phase"] = "scene ready, not started"
        return row
    dt = float(scene["dt"])
    t = st.get("step", 0) * dt
    row.update(t=t, cpu_s=float(st.get("cpu_seconds", 0.0)), failing=_failing(st),
               updated_s_ago=time.time() - path.stat().st_mtime)
    if st.get("finished"):
        row["phase"] = f"finished: {st.get('status')}"
        return row
    row["phase"] = st.get("phase", "transient")
    wall = float(st.get("wall_seconds", 0.0))
    if t > 0 and wall > 0 and p.get("t_max") is not None:
        if row["phase"] == "production":
            left = st["production"]["t0"] + float(p["t_production"]) - t
        else:
            left = float(p["t_max"]) - t                         # at most: the rest of the transient + production
            row["phase"] = "transient (ETA at most)"
        row["eta_s"] = max(0.0, left) * wall / t
    return row


def _hms(s) -> str:
    if s is None:
        return "-"
    s = int(round(s))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


def table(results) -> list[dict]:
    results = Path(results)
    dirs = sorted(d for d in results.iterdir() if (d / "run").is_dir() or (d / "case.json").exists()) \
        if results.is_dir() else []
    return [case_status(d) for d in dirs]


def main(results, as_json: bool = False) -> int:
    rows = table(results)
    if as_json:
        print(json.dumps(rows, indent=2))
        return 0
    if not rows:
        print(f"no cases under {results} yet (the workflow writes <results>/<case>/run/)")
        return 0
    head = f"{'case':<24} {'phase':<26} {'t / t_max':>14} {'failing steady criteria':<28} {'CPU':>9} {'ETA':>9}"
    print(head)
    for r in rows:
        tt = "-" if r["t"] is None else f"{r['t']:.0f} / {r['t_max']:g}"
        print(f"{r['case']:<24} {r['phase']:<26} {tt:>14} {r['failing']:<28} {_hms(r['cpu_s']):>9} "
              f"{_hms(r['eta_s']):>9}")
    print(f"(from {results}/<case>/run/state.json; LAMMPS log per case: {results}/<case>/logs/lammps.log)")
    return 0
