"""Thesis Chapter 6 from our own runs: one small HDF5 of every case, and from it alone the figures in the
thesis's layout (``fig6_3`` ... ``fig6_12``), ``summary.csv`` and ``fit_slip_correction.json``.

``python -m granpost.chapter6 collect CASE_DIR... [--combined-dir DIR] -o chapter6.h5``
    Seed cases of one scene (same e, psi, wall type) form a *group*.  A group of one seed uses
    ``CASE_DIR/profiles.h5`` (and ``profiles_fine.h5``, the same run at twice the slices); a group of
    several seeds uses ``DIR/<group>/profiles.h5`` (``python -m granpost combine``, replica-calibrated
    errors).  Theory solutions (``theory_*.h5``) come from the group's first seed; the time series
    (``t, T_mean, T_global``), the run status and the jointly blocked wall scalars from every seed.
``python -m granpost.chapter6 render chapter6.h5 -o OUTDIR``
    Figures, ``summary.csv`` and ``fit_slip_correction.json`` from the HDF5 alone (no run folder needed).
``python -m granpost.chapter6 provenance chapter6.h5 --config config.json -o provenance.json``

Missing cases (not in the configuration, or not run) are drawn as absent with a note, never made up.  The
temperature of Fig. 6.3: see :func:`fig6_3`.
"""
from __future__ import annotations

import argparse
import csv
import datetime as _dt
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from granpost import compare as C
from granpost.derived import SLIP_DEFINITION, TRAPPED_DEFINITION
from granpost.replicas import replica_factor

FORMAT = "granular-shear/chapter6"
FORMAT_VERSION = 1
PROFILE_FIELDS = ("nu", "u", "T", "du_dy", "sigma_yy", "sigma_xy")
FIG65_FIELDS = ("nu", "nu_err", "sigma_over_T", "sigma_over_T_err", "tau_over_sqrtT_du_dy",
                "tau_over_sqrtT_du_dy_err")
WALL_SCALARS = ("u_w", "u_w_bottom", "u_w_top", "u_w_slice", "nu_0", "T_0", "tau_over_sigma", "slip_ratio",
                "slip_ratio_raw", "h", "trapped_layer", "nu_mean", "T_mean", "sigma", "tau", "tau_over_sigma_wall_ts")
SEED_SCALARS = ("u_w", "tau_over_sigma", "slip_ratio", "trapped_layer", "nu_mean")
THEORY_FIELDS = ("y", "nu", "u", "T")
TS_COLUMNS = ("t", "T_mean", "T_global")
TS_POINTS = 400
FIGURES = tuple(f"fig6_{k}" for k in range(3, 13))
STEADY = "steady"
THESIS_A, THESIS_B = 7.3, 8.6
PI5, PI3 = math.pi / 5, math.pi / 3
# the thesis's choices of e for the theory lines of Figs. 6.6 and 6.9 (dashed, solid, dot-dashed)
THEORY_E = ((0.5, "--"), (0.7, "-"), (0.92, "-."))
# theory solution shown per figure: label of theory_<label>.h5
# theory drawn per figure: every model solved at the DEM profile's mean concentration on [0, H] (``_nudem``), the
# nu_bar the theory's mass constraint must use (issue 14, question 6: the pockets hold 1 % (pi/5) to 5 % (pi/3) of
# the scene's nu_bar); the a-priori solutions at the scene's nu_bar stay in chapter6.h5 and summary.csv
FIG_THEORY = {"fig6_6": "richman_nudem", "fig6_8": "calibrated_nudem", "fig6_9": "richman_nudem",
              "fig6_10": "neutral_nudem"}


# ------------------------------------------------------------------------------------------------
# collect: run folders -> chapter6.h5
# ------------------------------------------------------------------------------------------------
def _json(path) -> dict:
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else {}


def group_name(e: float, psi_label: str, wall: str = "hex") -> str:
    """File-name-safe name of a group of seed replicas: e<e>_psi<label>[_<wall>] (hex walls unnamed)."""
    lab = str(psi_label).replace("/", "").replace("*", "").replace(" ", "")
    return f"e{float(e):.3f}_psi{lab}" + ("" if wall in ("hex", None) else f"_{wall}")


def log_subsample(t, n: int = TS_POINTS) -> np.ndarray:
    """Indices of about ``n`` samples of an increasing time series, evenly spaced in log t (for log-log plots)."""
    t = np.asarray(t, float)
    pos = np.flatnonzero(t > 0)
    if pos.size <= n:
        return pos
    targets = np.geomspace(t[pos[0]], t[pos[-1]], n)
    return np.unique(pos[np.clip(np.searchsorted(t[pos], targets), 0, pos.size - 1)])


def write_table(g, name: str, columns: dict) -> None:
    """Columns of equal length as ONE 2-D float dataset ``name`` (rows = columns, attr ``columns``): few
    datasets keep the file small (HDF5 spends ~1-2 kB per dataset)."""
    cols = {k: np.asarray(v, float).ravel() for k, v in columns.items()}
    n = {v.size for v in cols.values()}
    if len(n) > 1:
        raise ValueError(f"table {name}: columns of different lengths {sorted(n)}")
    data = np.vstack(list(cols.values())) if cols else np.zeros((0, 0))
    ds = g.create_dataset(name, data=data, compression="gzip", compression_opts=6, shuffle=True) \
        if data.size >= 512 else g.create_dataset(name, data=data)
    ds.attrs["columns"] = json.dumps(list(cols))


def read_table(ds) -> dict:
    return {k: ds[i] for i, k in enumerate(json.loads(ds.attrs["columns"]))} if ds.shape[0] else {}


def run_status(case_dir: Path) -> tuple[str, str]:
    """(status, reason) of one seed: the finished run's run.json, else what lammps_inputs.status sees (running,
    not started), else the scene job's error (no scene: e.g. init 'theory' without a converged theory)."""
    from lammps_inputs.status import case_status

    run = _json(case_dir / "run" / "run.json")
    if run:
        return str(run.get("status", "unknown")), str(run.get("reason", ""))
    if (case_dir / "run" / "scene.json").exists():
        try:
            row = case_status(case_dir)
        except (KeyError, ValueError, TypeError) as exc:  # a scene.json without dt, a half-written state.json
            return "not run", f"lammps_inputs status: {exc!r}"
        t = f"t = {row['t']:.0f} / {row['t_max']:g}" if row.get("t") is not None and row.get("t_max") else ""
        return ("running" if row["t"] else "not run"), f"{row['phase']} {t}".strip()
    log = case_dir / "logs" / "scene.log"
    errs = [ln for ln in log.read_text(errors="replace").splitlines() if "error" in ln.lower()] if log.exists() else []
    return ("no scene", errs[-1].strip()[:300]) if errs else ("not run", "no scene yet")


def _seed_record(case_dir: Path) -> dict:
    """What one seed contributes: status, cost, time series, the jointly blocked wall scalars."""
    from lammps_inputs.timeseries import read_timeseries
    from theory.profiles import read_profile

    run = _json(case_dir / "run" / "run.json")
    scene = _json(case_dir / "run" / "scene.json")
    params = _json(case_dir / "case.json")
    status, reason = run_status(case_dir)
    outcome = (run.get("haff") or {}).get("outcome") if status != STEADY else None
    rec = dict(case=case_dir.name, seed=int(scene.get("seed", params.get("seed", 0))),
               status=status, reason=reason, outcome=outcome,
               cpu_seconds=C.cpu_seconds(run), wall_seconds=float(run.get("wall_seconds", float("nan"))),
               lammps_version=str(scene.get("lammps_version", "unknown")), scene=scene, params=params, ts={},
               init=str(scene.get("init", params.get("init", "unknown"))),
               t_max=float(run.get("t_max") or _json(case_dir / "run_control.json").get("t_max")
                           or (scene.get("params") or {}).get("t_max") or float("nan")))
    ts_path = case_dir / "run" / "timeseries.csv"
    if ts_path.exists():
        cols = read_timeseries(ts_path)
        if "t" in cols:
            idx = log_subsample(cols["t"])
            rec["ts"] = {k: cols[k][idx] for k in TS_COLUMNS if k in cols}
    rec["t_end"] = float(rec["ts"]["t"][-1]) if rec["ts"].get("t") is not None and len(rec["ts"]["t"]) else 0.0
    prof = case_dir / "profiles.h5"
    rec["scalars"] = {}
    if prof.exists():
        sc = read_profile(prof).scalars
        for k in SEED_SCALARS:
            rec["scalars"][k] = (float(sc.get(k, np.nan)), float(sc.get(k + "_err", np.nan)))
    return rec


def combined_fig65(seed_profiles) -> dict:
    """Fig. 6.5's per-slice ratios (each blocked as a ratio per seed) combined over seeds as granpost.replicas
    combines fields: the mean, block errors / sqrt(R) x max(1, F) with F from the seed scatter."""
    f65s = [p.extra.get("fig65", {}) for p in seed_profiles]
    if not f65s or not all("nu" in f for f in f65s):
        return {}
    out = {}
    R = len(f65s)
    for k in ("nu", "sigma_over_T", "tau_over_sqrtT_du_dy"):
        x = np.array([np.asarray(f[k], float) for f in f65s])
        e = np.array([np.asarray(f[k + "_err"], float) for f in f65s])
        F = replica_factor(x, e)[0] if R > 1 else 1.0
        out[k] = x.mean(axis=0)
        out[k + "_err"] = np.sqrt(np.mean(e ** 2, axis=0) / R) * (max(1.0, F) if np.isfinite(F) else 1.0)
    return out


def _write_profile_group(g, prof, fig65=None) -> None:
    cols = {}
    for k in ("y",) + PROFILE_FIELDS:
        if k in prof.fields:
            cols[k] = prof.fields[k]
        if k in prof.errors:
            cols[k + "_err"] = prof.errors[k]
    f65 = prof.extra.get("fig65") or fig65 or {}
    cols.update({"fig65_" + k: f65[k] for k in FIG65_FIELDS if k in f65})
    write_table(g, "slices", cols)
    sc = {}
    for k in WALL_SCALARS:
        for kk in (k, k + "_err"):
            if kk in prof.scalars:
                sc[kk] = float(prof.scalars[kk])
    g.attrs["scalars"] = json.dumps(sc)
    g.attrs["n_slices"] = int(np.asarray(prof.fields["y"]).size)
    for k in ("replicas", "replica_F"):
        if k in prof.attrs:
            g.attrs[k] = json.dumps(prof.attrs[k], default=float)


CALIBRATED_SUBDIR = "chapter6"  # CASE_DIR/chapter6/theory_calibrated.h5: the theory with our fitted (a, b)


def _write_theory(g, case_dir: Path) -> None:
    files = sorted(Path(case_dir).glob("theory_*.h5")) + sorted((Path(case_dir) / CALIBRATED_SUBDIR).glob("theory_*.h5"))
    for tf in files:
        _write_theory_file(g, tf.stem[len("theory_"):], tf)


def _write_theory_file(g, label: str, tf) -> None:
    """One theory solution (theory_<label>.h5, converged or a recorded failure) -> ``g/<label>``."""
    from theory.profiles import read_profile

    p = read_profile(tf)
    tg = g.create_group(label)
    ok = C.theory_converged(p)
    par = p.attrs.get("parameters") if isinstance(p.attrs.get("parameters"), dict) else {}
    meta = dict(converged=bool(ok), message=C.theory_message(p), wall=str(p.attrs.get("wall", label)),
                nu_bar=float(par.get("nu_bar", p.attrs.get("nu_bar", np.nan))),
                slip_a=float(par.get("slip_a", np.nan)), slip_b=float(par.get("slip_b", np.nan)))
    if ok:
        write_table(tg, "profile", {k: p[k] for k in THEORY_FIELDS})
        uw = C._scalar(p, "u_slip", "u_w", "u_slip_bottom")
        meta.update(sigma=C._scalar(p, "sigma"), tau=C._scalar(p, "tau"), u_w=uw,
                    nu_0=C._scalar(p, "nu_0"), T_0=C._scalar(p, "T_0"))
    tg.attrs["meta"] = json.dumps(meta)


def collect(case_dirs, out, combined_dir=None, with_theory: bool = True, partial: bool = False,
            series_only: bool = False) -> Path:
    """Seed case folders -> the shipped HDF5 (format :data:`FORMAT`); see the module docstring.  ``partial``:
    a case without its profile (not run, still running, seeds not yet combined) is kept with its status and
    drawn as absent, instead of stopping the collection.  ``series_only``: status and time series of every seed
    (finished or still running), no profiles, no theory (Fig. 6.3 from another run's starts: chapter6_linear.h5)."""
    import h5py

    groups: dict[str, list[dict]] = {}
    for d in map(Path, case_dirs):
        if (partial or series_only) and not (d / "run" / "scene.json").exists() and not (d / "case.json").exists():
            continue  # not even a case: nothing to say about it but its absence
        rec = _seed_record(d)
        sc, pa = rec["scene"], rec["params"]
        e = float(sc.get("e", pa.get("e")))
        name = group_name(e, pa.get("psi_label", f"{float(sc.get('psi', pa.get('psi'))):.4f}"),
                          sc.get("wall", pa.get("wall", "hex")))
        rec["dir"] = d
        groups.setdefault(name, []).append(rec)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".h5.tmp")
    with h5py.File(tmp, "w", libver="latest") as f:  # compact groups: about half the file size
        f.attrs.update(format=FORMAT, format_version=FORMAT_VERSION, slip_definition=SLIP_DEFINITION,
                       trapped_layer_definition=TRAPPED_DEFINITION,
                       created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))
        for name, recs in sorted(groups.items()):
            _write_group(f.create_group(f"cases/{name}"), name, sorted(recs, key=lambda r: r["seed"]), combined_dir,
                         with_theory and not series_only, partial, series_only)
    tmp.replace(out)
    return out


def combined_source(name: str, recs: list[dict], combined_dir=None) -> Path | None:
    """The folder holding the group's seed-combined profiles: ``combined_dir/<group>`` when given and present,
    else ``<results>/combined/<group>`` of the run the seed folders belong to (an extra case of another
    configuration, e.g. the disordered-wall seeds of Fig. 6.11); None when neither exists."""
    cands = ([Path(combined_dir) / name] if combined_dir is not None else []) + \
        [Path(r["dir"]).parent / "combined" / name for r in recs]
    return next((c for c in cands if (c / "profiles.h5").exists()), None)


def group_profiles(name: str, recs: list[dict], combined_dir, partial: bool = False):
    """(seeds used, {"profile": Profile, "profile_fine": Profile}, note) of a group of seed replicas.

    Strict (the full sweep): one seed -> its own profiles; several -> ``combined_dir/<group>/`` (granpost
    combine), which must exist.  ``partial`` (an unfinished or partly failed sweep): the seeds with a profile are
    used -- one seed alone, several from the combined file when it holds exactly that many replicas, else combined
    here by :func:`granpost.replicas.combine_replicas` (the same function); seeds without one are named in the note."""
    from granpost.replicas import combine_replicas
    from theory.profiles import read_profile

    kinds = (("profiles.h5", "profile"), ("profiles_fine.h5", "profile_fine"))
    if len(recs) == 1 or not partial:
        src = recs[0]["dir"] if len(recs) == 1 else combined_source(name, recs, combined_dir)
        if src is None:
            raise ValueError(f"group {name}: {len(recs)} seeds need --combined-dir with {name}/profiles.h5 "
                             f"(python -m granpost combine), or <results>/combined/{name}/ beside the seed folders")
        out = {g: read_profile(src / f) for f, g in kinds if (src / f).exists()}
        if "profile" not in out and not partial:
            raise FileNotFoundError(f"group {name}: {src / 'profiles.h5'} missing (collect --partial draws such a "
                                    f"case as absent)")
        return recs, out, ""
    used = [r for r in recs if (r["dir"] / "profiles.h5").exists()]
    note = "; ".join(f"seed {r['seed']} without a profile: {r['status']}" for r in recs
                     if not (r["dir"] / "profiles.h5").exists())
    if not used:
        return recs, {}, note
    if len(used) == 1:
        d = used[0]["dir"]
        return used, {g: read_profile(d / f) for f, g in kinds if (d / f).exists()}, note
    out = {}
    for f, g in kinds:
        comb = (combined_source(name, used, combined_dir) or Path("/nonexistent")) / f
        if comb.exists() and read_profile(comb).attrs.get("replicas") == len(used):
            out[g] = read_profile(comb)
        elif all((r["dir"] / f).exists() for r in used):
            out[g] = combine_replicas([read_profile(r["dir"] / f) for r in used])
    return used, out, note


def _write_group(g, name: str, recs: list[dict], combined_dir, with_theory: bool = True,
                 partial: bool = False, series_only: bool = False) -> None:
    from theory.profiles import read_profile

    all_recs = recs
    recs, profs, note = (recs, {}, "") if series_only else group_profiles(name, recs, combined_dir, partial)
    first = recs[0]
    sc, pa = first["scene"], first["params"]
    statuses = [r["status"] for r in recs]
    status = statuses[0] if len(set(statuses)) == 1 else "mixed: " + ", ".join(statuses)
    kept = {id(r) for r in recs}
    absent = [dict(seed=r["seed"], status=r["status"], reason=r["reason"]) for r in all_recs if id(r) not in kept]
    g.attrs.update(e=float(sc.get("e", pa.get("e"))), psi=float(sc.get("psi", pa.get("psi"))),
                   psi_label=str(pa.get("psi_label", "")), wall=str(sc.get("wall", pa.get("wall", "hex"))),
                   H=float(sc.get("H", pa.get("H", np.nan))), N=float(sc.get("N", np.nan)),
                   nu_bar=float(sc.get("nu_bar", np.nan)), Lx=float(sc.get("Lx", np.nan)),
                   Lz=float(sc.get("Lz", np.nan)), status=status,
                   seeds=json.dumps([r["seed"] for r in recs]), statuses=json.dumps(statuses),
                   reasons=json.dumps([r["reason"] for r in recs]),
                   decay_outcomes=json.dumps([r.get("outcome") for r in recs]),
                   cpu_seconds=json.dumps([r["cpu_seconds"] for r in recs]),
                   wall_seconds=json.dumps([r["wall_seconds"] for r in recs]),
                   lammps_version=first["lammps_version"],
                   seed_scalars=json.dumps([r["scalars"] for r in recs]),
                   absent_seeds=json.dumps(absent), seed_note=note, init=first["init"],
                   t_max=json.dumps([r["t_max"] for r in recs]), t_end=json.dumps([r["t_end"] for r in recs]))
    for gname, prof in profs.items():
        f65 = None
        if gname == "profile" and len(recs) > 1:  # granpost combine keeps no /extra: combine Fig. 6.5's here
            seeds = [r["dir"] / "profiles.h5" for r in recs]
            f65 = combined_fig65([read_profile(q) for q in seeds if q.exists()])
        _write_profile_group(g.create_group(gname), prof, f65)
    ts = g.create_group("timeseries")
    for r in recs:
        write_table(ts, f"s{r['seed']}", r["ts"])
    tg = g.create_group("theory")
    if with_theory:
        _write_theory(tg, first["dir"])


# ------------------------------------------------------------------------------------------------
# load: chapter6.h5 -> plain dicts
# ------------------------------------------------------------------------------------------------
def load(path) -> dict[str, dict]:
    """The shipped HDF5 as {group: case dict} (profile arrays, scalars, theory, time series, status)."""
    import h5py

    cases = {}
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{path}: not a {FORMAT} file (format attribute {f.attrs.get('format')!r})")
        for name, g in f.get("cases", {}).items():
            c = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
            for k in ("seeds", "statuses", "reasons", "cpu_seconds", "wall_seconds", "seed_scalars"):
                c[k] = json.loads(c[k])
            c["absent_seeds"] = json.loads(c.get("absent_seeds", "[]"))  # format 1 files before partial sweeps
            c["decay_outcomes"] = json.loads(c.get("decay_outcomes", "[]"))  # files before the decay outcome
            for k in ("t_max", "t_end"):  # files before the linear-start panels: unknown
                c[k] = json.loads(c.get(k, "[]")) or [float("nan")] * len(c["seeds"])
            c.setdefault("init", "unknown")
            c.setdefault("seed_note", "")
            c["name"] = name
            for gname in ("profile", "profile_fine"):
                if gname in g:
                    pg = g[gname]
                    c[gname] = read_table(pg["slices"])
                    c[gname]["scalars"] = json.loads(pg.attrs["scalars"])
                    c[gname]["replica_F"] = json.loads(pg.attrs["replica_F"]) if "replica_F" in pg.attrs else {}
            c["timeseries"] = {s: read_table(ts) for s, ts in g.get("timeseries", {}).items()}
            c["theory"] = {}
            for lab, tg in g.get("theory", {}).items():
                t = json.loads(tg.attrs["meta"])
                if "profile" in tg:
                    t.update(read_table(tg["profile"]))
                c["theory"][lab] = t
            cases[name] = c
    return cases


# ------------------------------------------------------------------------------------------------
# merge: shipped parts (an earlier sweep) + a new collection -> one chapter6.h5, the calibration redone
# ------------------------------------------------------------------------------------------------
CALIBRATED_LABELS = ("calibrated", "calibrated_nudem")  # theory solved with OUR fit: redone over the union
MERGE_KEYS = ("format", "format_version", "slip_definition", "trapped_layer_definition")  # parts must agree


SCENE_KEYS = ("H", "Lx", "Lz", "nu_bar")  # one scene per psi and wall type: parts must agree on it


def _read_part(q) -> tuple[dict, dict]:
    """(root attributes, {group: (e, psi, wall, scene attrs)}) of one chapter6.h5 part, errors naming the file."""
    import h5py

    if not Path(q).is_file() or not h5py.is_hdf5(q):
        raise ValueError(f"merge: {q} is not an HDF5 file (a chapter6.h5 of python -m granpost.chapter6 collect)")
    with h5py.File(q, "r") as f:
        a = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        if a.get("format") != FORMAT:
            raise ValueError(f"merge: {q}: not a {FORMAT} file (format attribute {a.get('format')!r})")
        groups = {n: (round(float(g.attrs["e"]), 6), round(float(g.attrs["psi"]), 6), str(g.attrs["wall"]),
                      {k: float(g.attrs[k]) for k in SCENE_KEYS if k in g.attrs})
                  for n, g in f.get("cases", {}).items()}
    return a, groups


def merge(parts, out, names=None, replace: bool = False) -> Path:
    """Several chapter6.h5 (the shipped sweep, an extension with more e, ...) -> one file.

    The parts must share :data:`MERGE_KEYS` (format, the definitions of u_w and Delta) and, per psi and wall type,
    the scene (:data:`SCENE_KEYS`); a group (e, psi, wall) in two parts is refused unless ``replace`` (then the last
    part's group is taken, the earlier one listed as superseded: merge does not pool seeds -- another seed of a
    shipped case needs a collect over all its seed folders).  The root attribute ``parts`` (JSON) lists per part its
    name (``names``, default its file name: it is shipped as parts/<name>), creation date, the groups taken from it
    (and those it lost), and the parts it was itself merged from."""
    import h5py

    parts = [Path(q) for q in parts]
    if not parts:
        raise ValueError("merge: no part given")
    labels = [q.name for q in parts] if names is None else [str(n) for n in names]
    if len(labels) != len(parts):
        raise ValueError(f"merge: {len(labels)} names for {len(parts)} parts")
    read = [_read_part(q) for q in parts]
    heads = [a for a, _ in read]
    for q, a in zip(parts[1:], heads[1:]):
        diff = [f"{k} ({a.get(k)!r} against {heads[0].get(k)!r})" for k in MERGE_KEYS
                if str(a.get(k)) != str(heads[0].get(k))]
        if diff:
            raise ValueError(f"merge: {q} differs from {parts[0]} in {'; '.join(diff)}: its numbers mean something "
                             f"else and cannot be merged")
    owner, key_of, scene_of = {}, {}, {}
    for i, (q, (_, groups)) in enumerate(zip(parts, read)):
        for n, (e, psi, wall, scene) in sorted(groups.items()):
            key = (e, psi, wall)
            if key in key_of and key_of[key] != n:
                raise ValueError(f"merge: {q} group {n} is the case e = {e:g}, psi = {psi:g}, wall {wall} of group "
                                 f"{key_of[key]} under another name: it would enter the fit twice")
            ref = scene_of.setdefault((psi, wall), (q, n, scene))
            bad = [f"{k} {scene[k]:g} against {ref[2][k]:g}" for k in SCENE_KEYS
                   if k in scene and k in ref[2] and not math.isclose(scene[k], ref[2][k], rel_tol=1e-6)]
            if bad:
                raise ValueError(f"merge: {q} group {n} has another scene than {ref[0]} group {ref[1]} ("
                                 f"{', '.join(bad)}): cases of one psi must share the scene")
            if n in owner and not replace:
                raise ValueError(f"merge: group {n} is in {parts[owner[n]]} and in {q}; merge does not pool seeds "
                                 f"(collect all seed folders of the case instead); --replace takes the later part's")
            if n in owner:
                print(f"granpost.chapter6 merge: group {n} of {parts[owner[n]]} replaced by {q}'s")
            owner[n], key_of[key] = i, n
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".h5.tmp")
    record = []
    with h5py.File(tmp, "w", libver="latest") as dst:
        dst.attrs.update({k: heads[0][k] for k in MERGE_KEYS if k in heads[0]})
        dst.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        cases = dst.create_group("cases")
        for i, (q, a, label) in enumerate(zip(parts, heads, labels)):
            with h5py.File(q, "r") as src:
                held = sorted(src.get("cases", {}))
                taken = [n for n in held if owner[n] == i]
                for n in taken:
                    src.copy(src[f"cases/{n}"], cases, name=n)
                    cases[n].attrs["part"] = label
            record.append(dict(file=label, created=str(a.get("created", "")), groups=taken,
                               superseded=[n for n in held if n not in taken],
                               merged_from=json.loads(a["parts"]) if "parts" in a else []))
        dst.attrs["parts"] = json.dumps(record)
    tmp.replace(out)
    return out


def parts_of(h5) -> list[dict]:
    """The ``parts`` record of a merged chapter6.h5 (:func:`merge`); [] for a single collection."""
    import h5py

    with h5py.File(h5, "r") as f:
        return json.loads(f.attrs["parts"]) if "parts" in f.attrs else []


def recalibrate(h5, dissipation_prefactor=None, g0: str = "thesis", log_dir=None, workers: int | None = None) -> dict:
    """Re-solve every group's calibrated theory (:data:`CALIBRATED_LABELS`: the corrected wall with OUR fitted a, b)
    with the fit over all groups of ``h5`` (after :func:`merge` the union's fit differs from each part's), at the
    nu_bar each solution had (the scene's, or the DEM's mean on [0, H]); written into ``h5`` in place.  The solves
    run ``workers`` at a time (default: the cores).  Returns the fit document."""
    import tempfile
    from concurrent.futures import ThreadPoolExecutor

    import h5py

    cases = load(h5)
    fits = fit_slip_correction(cases)
    jobs = [(name, lab, float(c["theory"][lab]["nu_bar"]), c) for name, c in sorted(cases.items())
            for lab in CALIBRATED_LABELS if lab in c["theory"]]
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(log_dir) if log_dir else Path(tmp)
        logs.mkdir(parents=True, exist_ok=True)

        def solve(job):
            name, lab, nu_bar, c = job
            scene = Path(tmp) / f"{name}_{lab}.json"
            scene.write_text(json.dumps(dict(e=float(c["e"]), psi=float(c["psi"]), H=float(c["H"]), nu_bar=nu_bar)))
            out, log = Path(tmp) / f"{name}_{lab}.h5", logs / f"recalibrate_{name}_{lab}.log"
            a, b, msg = fit_parameters(fits, c["psi"])
            if math.isfinite(a) and math.isfinite(b):
                return C.solve_theory_case(scene, "corrected", out, log, slip_a=a, slip_b=b,
                                           dissipation_prefactor=dissipation_prefactor, g0=g0)
            log.write_text(f"not converged: no calibrated slip correction: {msg}\n")
            return C.record_theory_failure(out, log, "granpost.chapter6 fit: no (a, b)", wall="calibrated",
                                           nu_bar=nu_bar)

        with ThreadPoolExecutor(workers or _cpu_count()) as ex:
            done = list(ex.map(solve, jobs))
        with h5py.File(h5, "r+") as f:
            for (name, lab, _, _), tf in zip(jobs, done):
                tg = f[f"cases/{name}/theory"]
                del tg[lab]
                _write_theory_file(tg, lab, tf)
            f.attrs["calibration"] = json.dumps({k: dict(a=v["a"], b=v["b"], cases=v["cases"])
                                                 for k, v in fits["fits"].items()})
    _repack(h5)  # deleted datasets leave their space in the file
    return fits


def _repack(h5) -> None:
    """Rewrite ``h5`` compactly (HDF5 keeps the space of deleted objects)."""
    import h5py

    h5 = Path(h5)
    tmp = h5.with_suffix(".repack.tmp")
    with h5py.File(h5, "r") as src, h5py.File(tmp, "w", libver="latest") as dst:
        dst.attrs.update(dict(src.attrs))
        for k in src:
            src.copy(src[k], dst, name=k)
    tmp.replace(h5)


def calibration_mismatches(cases: dict, fits: dict, rtol: float = 1e-9) -> list[str]:
    """Groups whose calibrated theory (:data:`CALIBRATED_LABELS`) was solved with another (a, b) than the fit of
    their psi over ``cases`` (e.g. a merge without --recalibrate): their Fig. 6.8 / 6.12 lines would contradict
    fit_slip_correction.json."""
    bad = []
    for name, c in sorted(cases.items()):
        a, b, _ = fit_parameters(fits, c["psi"])
        for lab in CALIBRATED_LABELS:
            t = c["theory"].get(lab)
            if not t or not math.isfinite(a) or not math.isfinite(t.get("slip_a", float("nan"))):
                continue
            if not (math.isclose(t["slip_a"], a, rel_tol=rtol) and math.isclose(t["slip_b"], b, rel_tol=rtol)):
                bad.append(f"{name}/{lab}: solved with a = {t['slip_a']:.6g}, b = {t['slip_b']:.6g}, the fit gives "
                           f"a = {a:.6g}, b = {b:.6g}")
    return bad


# ------------------------------------------------------------------------------------------------
# numbers: per-case table, the slip-correction fit
# ------------------------------------------------------------------------------------------------
THESIS_E = (0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98)


def select(cases: dict, psi: float, wall: str = "hex") -> list[dict]:
    """Cases at bumpiness ``psi`` (and wall type), sorted by e."""
    out = [c for c in cases.values() if abs(float(c["psi"]) - psi) < 1e-6 and c["wall"] == wall]
    return sorted(out, key=lambda c: c["e"])


def find(cases: dict, e: float, psi: float, wall: str = "hex") -> dict | None:
    return next((c for c in select(cases, psi, wall) if abs(c["e"] - e) < 1e-6), None)


def scalar(c: dict, key: str, prof: str = "profile") -> tuple[float, float]:
    """(value, standard error) of a wall scalar of a case's profile; nan if absent."""
    sc = c.get(prof, {}).get("scalars", {})
    return float(sc.get(key, np.nan)), float(sc.get(key + "_err", np.nan))


def replica_calibrated(cs: list[dict], key: str, steady_seeds: bool = False) -> tuple[np.ndarray, np.ndarray, dict]:
    """Values and errors of ``key`` for cases ``cs`` with the errors calibrated on the seed scatter pooled over
    the cases of >= 2 seeds (as :func:`granpost.replicas.replica_factor`: chi2 = sum_i sum_r (x_ri - m_i)^2 /
    mean_r e_ri^2, dof = sum_i (R_i - 1), F = sqrt(chi2/dof)); value_i = m_i, err_i = sqrt(mean_r e_ri^2 / R_i)
    max(1, F) -- a case left with one seed (the other not run or failed) keeps its block error x max(1, F).
    ``steady_seeds``: only the seeds whose run ended steady (a mixed group: its steady seed alone)."""
    per = []
    for c in cs:
        st = c.get("statuses") or [c["status"]] * len(c["seed_scalars"])
        ss = np.array([s[key] for s, t in zip(c["seed_scalars"], st) if key in s and (not steady_seeds or t == STEADY)],
                      float).reshape(-1, 2)
        ss = ss[np.isfinite(ss).all(axis=1)]
        per.append(ss if ss.size else np.array([scalar(c, key)], float))
    chi2, dof = 0.0, 0
    for ss in per:
        e2 = float(np.mean(ss[:, 1] ** 2))
        if ss.shape[0] >= 2 and e2 > 0:
            chi2 += float(np.sum((ss[:, 0] - ss[:, 0].mean()) ** 2)) / e2
            dof += ss.shape[0] - 1
    F = math.sqrt(chi2 / dof) if dof else float("nan")
    infl = max(1.0, F) if math.isfinite(F) else 1.0
    vals = np.array([ss[:, 0].mean() for ss in per], float)
    errs = np.array([math.sqrt(np.mean(ss[:, 1] ** 2) / ss.shape[0]) * infl for ss in per], float)
    R = sorted({ss.shape[0] for ss in per})
    info = {"replicas": R, "F": F, "chi2": chi2 if dof else float("nan"), "dof": dof}
    info["error_model"] = (
        f"seed replicas: block errors / sqrt(R) x max(1, F), F = {F:.3g} from the seed scatter pooled over "
        f"{sum(ss.shape[0] >= 2 for ss in per)} cases of >= 2 seeds ({dof} dof); R per case {R}" if dof else
        "block errors of the jointly blocked ratio (no case with two seeds to calibrate them on)")
    return vals, errs, info


def fit_slip_correction(cases: dict) -> dict:
    """Fig. 6.7b / (6.29): ln R = a - b e over the steady cases of each psi, R = u_w sigma/(T_0^1/2 tau h)."""
    from scipy import stats

    out = {"thesis": {"a": THESIS_A, "b": THESIS_B}, "slip_definition": SLIP_DEFINITION,
           "method": ("weighted least squares on ln R = a - b e, weights (R/err)^2, steady seeds only (a group with one "
                      "steady and one non-steady seed enters with its steady seed); cov from the "
                      "stated (replica-calibrated) errors, cov_scaled = cov chi2/dof; cov_used = cov_scaled if "
                      "chi2/dof > 1 else cov (never shrunk); dof = n - 2"), "fits": {}}
    for psi in sorted({round(float(c["psi"]), 9) for c in cases.values() if c["wall"] == "hex"}):
        cs = select(cases, psi)
        use = [c for c in cs if "profile" in c and STEADY in (c.get("statuses") or [c["status"]])]  # mixed: steady seeds
        R, Rerr, info = replica_calibrated(use, "slip_ratio", steady_seeds=True)
        ok = np.isfinite(R) & (R > 0) & np.isfinite(Rerr)  # ln R: R <= 0 (u_w < 0) or undefined R cannot enter
        bad = {c["name"]: f"{c['status']}, R = {r:.3g} (not > 0 / undefined)" for c, r, k in zip(use, R, ok) if not k}
        use, R, Rerr = [c for c, k in zip(use, ok) if k], R[ok], Rerr[ok]
        fit = C.fit_exp_linear([c["e"] for c in use], R, Rerr)
        dof = fit["dof"]
        scaled = dof > 0 and math.isfinite(fit["chi2"]) and fit["chi2"] > dof
        fit.update(cov_used="cov_scaled" if scaled else "cov", errors=info,
                   p_value=float(stats.chi2.sf(fit["chi2"], dof)) if dof > 0 else float("nan"),
                   t68=float(stats.t.ppf(0.8413, dof)) if dof > 0 else float("nan"),
                   psi=psi, psi_label=cs[0]["psi_label"] if cs else "", e=[c["e"] for c in use],
                   R=R.tolist(), R_err=Rerr.tolist(), cases=[c["name"] for c in use],
                   seeds_used={c["name"]: [sd for sd, t in zip(c["seeds"], c.get("statuses") or [c["status"]])
                                           if t == STEADY] for c in use},
                   excluded={c["name"]: bad.get(c["name"], c["status"]) for c in cs
                             if c["name"] not in {u["name"] for u in use}})
        if math.isfinite(fit["a"]):
            cov = np.asarray(fit[fit["cov_used"]], float)
            d = np.array([fit["a"] - THESIS_A, fit["b"] - THESIS_B])
            try:
                m2 = float(d @ np.linalg.solve(cov, d))
                fit["thesis_mahalanobis2"], fit["thesis_p_value"] = m2, float(stats.chi2.sf(m2, 2))
            except np.linalg.LinAlgError:
                pass
        out["fits"][f"{psi:.6f}"] = fit
    return out


def fit_from_runs(case_dirs, combined_dir=None, partial: bool = False) -> dict:
    """:func:`fit_slip_correction` straight from the case folders (the DEM only; for the calibrated theory)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        h5 = collect(case_dirs, Path(tmp) / "dem.h5", combined_dir, with_theory=False, partial=partial)
        return fit_slip_correction(load(h5))


def fit_parameters(fit_doc: dict, psi: float) -> tuple[float, float, str]:
    """(a, b, message) of the fit at ``psi`` from a fit_slip_correction.json document; nan if none."""
    fit = fit_doc.get("fits", {}).get(f"{round(float(psi), 9):.6f}")
    if not fit:
        return float("nan"), float("nan"), f"no steady case at psi = {float(psi):.6f} to fit"
    return float(fit["a"]), float(fit["b"]), str(fit.get("message", ""))


SUMMARY_COLUMNS = [
    "group", "e", "psi", "psi_label", "wall_type", "seeds", "status", "decay_outcome", "theory", "converged", "message",
    "nu_bar_theory", "rms_nu", "rms_nu_err", "rms_u", "rms_u_err", "rms_T", "rms_T_err", "u_w_dem", "u_w_dem_err", "u_w_fine_dem", "u_w_fine_dem_err",
    "u_w_slice_dem", "u_w_theory", "tau_over_sigma_dem", "tau_over_sigma_dem_err", "tau_over_sigma_wall_ts_dem",
    "tau_over_sigma_wall_ts_dem_err", "tau_over_sigma_theory",
    "slip_ratio_dem", "slip_ratio_dem_err", "nu_0_dem", "T_0_dem", "nu_mean_dem", "trapped_layer_dem",
    "trapped_layer_dem_err", "replica_F_u", "cpu_seconds", "absent_seeds",
]


def summary_rows(cases: dict) -> list[dict]:
    """One row per case and theory solution: RMS of DEM - theory relative to the DEM range, wall scalars."""
    rows = []
    for name, c in sorted(cases.items(), key=lambda kv: (kv[1]["psi"], kv[1]["wall"], kv[1]["e"])):
        p = c.get("profile", {})
        base = dict(group=name, e=c["e"], psi=c["psi"], psi_label=c["psi_label"], wall_type=c["wall"],
                    seeds=" ".join(map(str, c["seeds"])), status=c["status"], decay_outcome=decay_text(c),
                    cpu_seconds=float(np.nansum(c["cpu_seconds"])),
                    replica_F_u=p.get("replica_F", {}).get("u", ""),
                    absent_seeds="; ".join(f"{a['seed']}: {a['status']}" for a in c.get("absent_seeds", [])))
        for key, col in (("u_w", "u_w_dem"), ("tau_over_sigma", "tau_over_sigma_dem"),
                         ("tau_over_sigma_wall_ts", "tau_over_sigma_wall_ts_dem"),
                         ("slip_ratio", "slip_ratio_dem"), ("trapped_layer", "trapped_layer_dem")):
            base[col], base[col + "_err"] = scalar(c, key)
        base["u_w_fine_dem"], base["u_w_fine_dem_err"] = scalar(c, "u_w", "profile_fine")
        for key in ("u_w_slice", "nu_0", "T_0", "nu_mean"):
            base[key + "_dem"] = scalar(c, key)[0]
        m = (p["y"] >= 0) & (p["y"] <= c["H"]) if "y" in p else None
        for lab, t in sorted(c["theory"].items()) or [("", None)]:
            r = dict(base, theory=lab)
            if t is not None:
                r.update(converged=t["converged"], message=t["message"], nu_bar_theory=t["nu_bar"])
            if t is not None and t["converged"] and m is not None:
                for f in ("nu", "u", "T"):
                    r["rms_" + f] = C.rms_relative(p["y"][m], p[f][m], t["y"], t[f])
                    if f + "_err" in p:
                        r["rms_" + f + "_err"] = C.rms_relative_error(p["y"][m], p[f][m], p[f + "_err"][m], t["y"], t[f])
                ts = t["tau"] / t["sigma"] if t.get("sigma") else float("nan")
                r.update(u_w_theory=t["u_w"], tau_over_sigma_theory=ts)
            rows.append(r)
    return rows


def write_summary(cases: dict, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=SUMMARY_COLUMNS, restval="")
        w.writeheader()
        for r in summary_rows(cases):
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


def _pm(v, e, fmt=".3g") -> str:
    if not math.isfinite(v):
        return "--"
    return f"{v:{fmt}} +- {e:.2g}" if math.isfinite(e) else f"{v:{fmt}}"


def markdown(cases: dict, fits: dict, linear: bool = False) -> str:
    """results.md: per psi a table per case (DEM against each wall model) and the calibrated (a, b) beside the
    thesis's; the figures below.  Every number is the one in summary.csv / fit_slip_correction.json."""
    rows = summary_rows(cases)
    labels = sorted({r["theory"] for r in rows if r["theory"]})
    out = ["# Thesis Chapter 6 from our DEM", "",
           f"u_w: {SLIP_DEFINITION}.", f"Delta: {TRAPPED_DEFINITION}.",
           "Errors: blocked (each ratio as a whole) and, with several seeds, calibrated on the seed scatter. "
           "rms_*: RMS of DEM - theory over the DEM slices, relative to the DEM field's range.", ""]
    for psi in sorted({round(float(c["psi"]), 9) for c in cases.values()}):
        out += [f"## psi = {_psi_name(psi)}", "",
                "| e | wall | seeds | status | u_w (cg / fine slices) | tau/sigma | R (Fig. 6.7b) | Delta | "
                + " | ".join(f"{lab}: rms nu, u, T; tau/sigma" for lab in labels) + " |",
                "|" + "---|" * (8 + len(labels))]
        for c in sorted([c for c in cases.values() if abs(c["psi"] - psi) < 1e-6], key=lambda c: (c["wall"], c["e"])):
            rs = {r["theory"]: r for r in rows if r["group"] == c["name"]}
            cells = [f"{c['e']:g}", c["wall"], " ".join(map(str, c["seeds"])), status_text(c),
                     f"{_pm(*scalar(c, 'u_w'))} / {_pm(*scalar(c, 'u_w', 'profile_fine'))}",
                     _pm(*scalar(c, "tau_over_sigma")), _pm(*scalar(c, "slip_ratio")), _pm(*scalar(c, "trapped_layer"))]
            for lab in labels:
                r = rs.get(lab, {})
                if r.get("converged") is True and "rms_nu" in r:
                    cells.append(f"{r['rms_nu']:.2g}, {r['rms_u']:.2g}, {r['rms_T']:.2g}; {r['tau_over_sigma_theory']:.3g}")
                else:
                    cells.append("no solution" if r else "--")
            out.append("| " + " | ".join(cells) + " |")
        if f"{psi:.6f}" in fits["fits"]:
            out += ["", f"Slip correction (6.29), ln R = a - b e: {readme_fit(fits, psi)}.", ""]
    out += ["## Figures", ""] + [f"![{k}]({k}.png)" for k in FIGURES + ((LINEAR_FIGURE,) if linear else ())]
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------------------------------------
# README section: the per-case table, the calibrated (a, b), the headline figures
# ------------------------------------------------------------------------------------------------
README_BEGIN = "<!-- chapter6:begin (generated: python -m granpost.chapter6 readme --ship DIR --splice README.md) -->"
README_END = "<!-- chapter6:end -->"
# wall models in the README table (all of them, also at the DEM mean nu, are in summary.csv)
README_MODELS = (("richman_nudem", "Richman (6.15)"), ("corrected_nudem", "thesis's correction (6.29)"),
                 ("calibrated_nudem", "our calibrated (6.29)"), ("neutral_nudem", "u_w = Q_w = 0"))
HEADLINE = ("fig6_7", "fig6_8", "fig6_10", "fig6_12")


def _model_cell(r: dict) -> str:
    if not r:
        return "--"
    if r.get("converged") is not True or "rms_nu" not in r:
        return "no solution"
    rms = " / ".join(f"{r['rms_' + f]:.2g}" + (f"±{r['rms_' + f + '_err']:.1g}" if math.isfinite(
        r.get("rms_" + f + "_err", float("nan"))) else "") for f in ("nu", "u", "T"))
    return f"{rms}; {r['u_w_theory']:.3g}; {r['tau_over_sigma_theory']:.3g}"


def readme_table(cases: dict, psi: float) -> list[str]:
    """Markdown rows of one psi: DEM u_w, tau/sigma (errors), status; per wall model rms nu/u/T, u_w, tau/sigma."""
    rows = summary_rows(cases)
    out = ["| e | wall | seeds | status | DEM u_w (twice the slices) | DEM tau/sigma | "
           + " | ".join(f"{name}: rms nu / u / T; u_w; tau/sigma" for _, name in README_MODELS) + " |",
           "|" + "---|" * (6 + len(README_MODELS))]
    for c in sorted([c for c in cases.values() if abs(c["psi"] - psi) < 1e-6], key=lambda c: (c["wall"], c["e"])):
        rs = {r["theory"]: r for r in rows if r["group"] == c["name"]}
        cells = [f"{c['e']:g}", c["wall"], " ".join(map(str, c["seeds"])) or "--",
                 status_text(c).replace("|", "/"),
                 f"{_pm(*scalar(c, 'u_w'))} ({_pm(*scalar(c, 'u_w', 'profile_fine'))})", _pm(*scalar(c, "tau_over_sigma"))]
        out.append("| " + " | ".join(cells + [_model_cell(rs.get(lab, {})) for lab, _ in README_MODELS]) + " |")
    return out


def readme_fit(fits: dict, psi: float) -> str:
    """One line: our (a, b) with errors, covariance, chi2/dof and cases beside the thesis's 7.3, 8.6."""
    f = fits["fits"].get(f"{psi:.6f}")
    if not f:
        return "no case"
    if not math.isfinite(f["a"]):
        return (f"no fit ({f['message']}; steady cases: {', '.join(f['cases']) or 'none'}). "
                f"Thesis: a = {THESIS_A}, b = {THESIS_B}")
    cov = np.asarray(f[f["cov_used"]], float)
    sa, sb = math.sqrt(max(cov[0, 0], 0)), math.sqrt(max(cov[1, 1], 0))
    rho = cov[0, 1] / (sa * sb) if sa * sb > 0 else float("nan")
    gof = (f"chi2 = {f['chi2']:.3g} on {f['dof']} dof (p = {f['p_value']:.2g})" if f["dof"] > 0 else
           f"{f['n']} points for 2 parameters: no goodness of fit, errors from the stated errors only")
    vs = (f"; the thesis's (7.3, 8.6) is at Mahalanobis^2 = {f['thesis_mahalanobis2']:.3g} "
          f"(p = {f['thesis_p_value']:.2g})" if "thesis_mahalanobis2" in f else "")
    return (f"a = {f['a']:.3g} +- {sa:.2g}, b = {f['b']:.3g} +- {sb:.2g}, cov = [[{cov[0, 0]:.3g}, {cov[0, 1]:.3g}], "
            f"[{cov[0, 1]:.3g}, {cov[1, 1]:.3g}]] (corr {rho:.3f}, {f['cov_used']}), {gof}; from the steady cases "
            f"e = {', '.join(f'{e:g}' for e in f['e'])}; errors: {f['errors']['error_model']}{vs}. "
            f"Thesis: a = {THESIS_A}, b = {THESIS_B}")


def readme_section(cases: dict, fits: dict, link: str, prov: dict | None = None) -> str:
    """The README's Chapter 6 section (between :data:`README_BEGIN` / :data:`README_END`); ``link`` is the ship
    folder relative to the README.  Every number is the one in summary.csv / fit_slip_correction.json."""
    prov = prov or {}
    psis = sorted({round(float(c["psi"]), 9) for c in cases.values()})
    n_steady = {psi: [c["e"] for c in select(cases, psi) if c["status"] == STEADY] for psi in psis}
    head = [README_BEGIN, "", f"Shipped in [`{link}/`]({link}/) (commit `{str(prov.get('commit', '?'))[:10]}`"
            + (" + uncommitted changes" if prov.get("dirty") else "") + f", {prov.get('date', '?')}; "
            f"{len(cases)} cases, LAMMPS {', '.join(prov.get('lammps_version', [])) or '?'}, "
            f"{prov.get('lammps_cpu_seconds_total', float('nan')) / 3600:.2f} CPU h, "
            f"{prov.get('lammps_wall_seconds_total', float('nan')) / 3600:.2f} h wall summed over runs)"
            + ("; merged from " + ", ".join(f"`parts/{q['file']}` ({len(q['groups'])} groups, collected "
                                            f"{q['created'][:10]})" for q in prov["parts"])
               + " by `granpost.chapter6 merge`, the calibrated theory re-solved with the fit over all of them"
               if prov.get("parts") else "") + ".", "",
            "Steady cases: " + "; ".join(f"psi = {_psi_name(p)}: {len(v)} (e = {', '.join(f'{e:g}' for e in v) or '-'})"
                                         for p, v in n_steady.items()) + ". "
            "Per wall model, solved at the DEM profile's mean concentration on [0, H] (the nu_bar the theory's mass "
            "constraint must use: README, question 6): RMS of DEM - theory over the DEM slices relative to the DEM "
            "field's range (nu / u / T; ± its statistical error from the DEM errors, first order), the theory's u_w "
            "and tau/sigma; DEM errors: blocked as whole ratios, "
            "seed-calibrated with two seeds. All models, also at the scene's nu_bar (the a-priori prediction), and "
            "the wall scalars: summary.csv.", ""]
    body = []
    for psi in psis:
        body += [f"**psi = {_psi_name(psi)}**", ""] + readme_table(cases, psi) + [
            "", f"Slip correction (6.29) ln R = a - b e at psi = {_psi_name(psi)}: {readme_fit(fits, psi)}.", ""]
    lin = prov.get("linear_start")
    allfigs, headline = (FIGURES + (LINEAR_FIGURE,), (LINEAR_FIGURE,) + HEADLINE) if lin else (FIGURES, HEADLINE)
    if lin:
        body += [f"Fig. 6.3 from the linear start ([{LINEAR_FIGURE}]({link}/{LINEAR_FIGURE}.png), numbers in "
                 f"[{LINEAR_TABLE}]({link}/{LINEAR_TABLE}); reduced lateral box, one seed, "
                 f"{lin['lammps_cpu_seconds_total']:.0f} LAMMPS CPU s): "
                 + "; ".join(f"{n} {c['status']}" for n, c in lin["cases"].items()) + ".", ""]
    figs = [f"![{k}]({link}/{k}.png)" for k in headline]
    body += ["Figures: " + ", ".join(f"[{k}]({link}/{k}.png)" for k in allfigs) + ".", ""] + figs + ["", README_END]
    return "\n".join(head + body) + "\n"


def readme(ship_dir, splice=None, link: str | None = None) -> str:
    """The README section from a ship folder (chapter6.h5, fit_slip_correction.json, provenance.json); with
    ``splice``, written into that file between the markers (appended with them if absent)."""
    import os

    ship_dir = Path(ship_dir)
    cases = load(ship_dir / "chapter6.h5")
    fits = json.loads((ship_dir / "fit_slip_correction.json").read_text())
    prov = _json(ship_dir / "provenance.json")
    if link is None:
        base = Path(splice).resolve().parent if splice else Path.cwd()
        link = os.path.relpath(ship_dir.resolve(), base)
    text = readme_section(cases, fits, link, prov)
    if splice:
        path = Path(splice)
        old = path.read_text() if path.exists() else ""
        if README_BEGIN in old and README_END in old:
            new = old[:old.index(README_BEGIN)] + text.rstrip("\n") + old[old.index(README_END) + len(README_END):]
        elif README_BEGIN in old or README_END in old:
            raise ValueError(f"{path}: only one of the markers {README_BEGIN!r} / {README_END!r}")
        else:
            new = old.rstrip("\n") + "\n\n## Thesis Chapter 6 from our DEM\n\n" + text
        path.write_text(new)
    return text


# ------------------------------------------------------------------------------------------------
# figures in the thesis's layout
# ------------------------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


MARKERS = {0.2: "v", 0.5: "o", 0.6: "s", 0.65: "<", 0.7: "D", 0.75: ">", 0.8: "^", 0.85: "h", 0.9: "p",
           0.92: "P", 0.98: "X"}


def _color(e: float):
    """One colour per e, the same in every figure: the sweep's e values (:data:`MARKERS`) evenly spaced along
    viridis by rank (0.65 and 0.7 as far apart as 0.2 and 0.5), other e interpolated between them."""
    es = sorted(MARKERS)
    return _plt().get_cmap("viridis")(float(np.interp(float(e), es, np.linspace(0.0, 0.95, len(es)))))


def _marker(e: float) -> str:
    return next((m for k, m in MARKERS.items() if abs(k - e) < 1e-6), "o")


def _psi_name(psi: float) -> str:
    return {round(PI5, 6): "pi/5", round(PI3, 6): "pi/3"}.get(round(psi, 6), f"{psi:.4g}")


def decay_text(c: dict) -> str:
    """What the energy-balance detector saw in the seeds that are not steady (lammps_inputs.steady.haff_check):
    e.g. 'wall-fed decay' or 'wall-fed decay / not decaying'; '' when steady or not recorded."""
    seen = [o for o in c.get("decay_outcomes", []) if o]
    return " / ".join(dict.fromkeys(o.replace("_", " ").replace("wall fed", "wall-fed") for o in seen))


def status_text(c: dict) -> str:
    """The case's status with the seeds left out of it (partial sweep): 'steady; seed 2 without a profile: running';
    a not-steady case says what the energy-balance detector saw: 'not_steady (wall-fed decay)'."""
    dec = decay_text(c)
    return c["status"] + (f" ({dec})" if dec else "") + (f"; {c['seed_note']}" if c.get("seed_note") else "")


def _label(c: dict) -> str:
    st = c["status"]
    return f"e={c['e']:g}" + ("" if st == STEADY else f" [{st}]")


def missing_note(cs: list[dict], psi: float, wanted=THESIS_E, what: str = "") -> str:
    """'absent: e = ...' for the thesis's e values without a profile here (not configured, not run, running)."""
    have = {round(c["e"], 6) for c in cs if "profile" in c}
    miss = [e for e in wanted if round(e, 6) not in have]
    why = {round(c["e"], 6): c["status"] for c in cs if "profile" not in c}
    items = [f"{e:g}" + (f" ({why[round(e, 6)]})" if round(e, 6) in why else "") for e in miss]
    return f"{what}psi={_psi_name(psi)} absent (not in this run, or no profile yet): e = {', '.join(items)}" if miss else ""


def _notes(fig, notes) -> None:
    notes = [n for n in notes if n]
    if notes:
        fig.text(0.01, 0.0, "\n".join(notes), fontsize=7, color="tab:red", va="top")


def _legend(ax, **kw) -> None:
    """A legend if anything is labelled, else a centred 'no cases' note (an absent panel stays visibly empty)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)
    else:
        ax.text(0.5, 0.5, "no cases in this run", transform=ax.transAxes, ha="center", color="tab:red")


def _save(fig, out) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100, bbox_inches="tight")
    _plt().close(fig)
    return out


def _profile_axes(plt, n=3):
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 4.6), sharey=True)
    return fig, axes


def _draw_profile(ax, p: dict, f: str, H: float, **kw):
    m = (p["y"] >= 0) & (p["y"] <= H)
    err = p.get(f + "_err")
    ax.errorbar(p[f][m], p["y"][m], xerr=None if err is None else np.nan_to_num(err[m]), capsize=2, ms=4,
                ls="none", **kw)


FIELD_LABELS = {"nu": r"$\nu$", "u": r"$u/V$", "T": r"$T/V^2$", "du_dy": r"$u'\,d/V$"}


def fig_profiles(cases: dict, psi: float, theory: str, out, theory_e=None, title: str = "") -> Path:
    """Figs. 6.6, 6.8-6.10: nu, u, T of every e at ``psi`` (symbols, error bars) with theory ``theory``
    (lines; for ``theory_e`` only, with the thesis's dashed / solid / dot-dashed styles)."""
    plt = _plt()
    cs = select(cases, psi)
    fig, axes = _profile_axes(plt)
    notes = [missing_note(cs, psi)]
    for c in cs:
        if "profile" not in c:
            continue
        col = _color(c["e"])
        for ax, f in zip(axes, ("nu", "u", "T")):
            filled = c["status"] == STEADY
            _draw_profile(ax, c["profile"], f, c["H"], marker=_marker(c["e"]), color=col,
                          mfc=col if filled else "none", label=_label(c) if f == "nu" else None)
        styles = dict(theory_e) if theory_e else None
        if styles is not None and not any(abs(c["e"] - k) < 1e-6 for k in styles):
            continue
        ls = "-" if styles is None else next(v for k, v in styles.items() if abs(c["e"] - k) < 1e-6)
        t = c["theory"].get(theory)
        if t is None:
            notes.append(f"e={c['e']:g}: no theory '{theory}' solution in this run")
        elif not t["converged"]:
            notes.append(f"e={c['e']:g}: theory '{theory}': no steady solution: {t['message'][:120]}")
        else:
            for ax, f in zip(axes, ("nu", "u", "T")):
                ax.plot(t[f], t["y"], ls, color=col, lw=1.3, label=f"theory e={c['e']:g}" if f == "nu" else None)
    if theory_e:
        for e, _ in theory_e:
            if find(cases, e, psi) is None:
                notes.append(f"theory line for e={e:g} absent: no case at e={e:g}, psi={_psi_name(psi)}")
    for ax, f in zip(axes, ("nu", "u", "T")):
        ax.set_xlabel(FIELD_LABELS[f])
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"$y/d$")
    _legend(axes[0], fontsize=6, loc="best")
    fig.suptitle(title)
    _notes(fig, notes)
    return _save(fig, out)


def _draw_temperature_series(ax, c: dict, label: str) -> None:
    """Both temperature definitions of every seed of case ``c`` (solid T_global, dashed T_mean), log-log, and the
    slope -2 guide of a Haff-cooling case."""
    for s, ts in sorted(c["timeseries"].items()):
        if "t" not in ts:
            continue
        for k, ls in (("T_global", "-"), ("T_mean", "--")):
            if k in ts:
                ok = (ts["t"] > 0) & (ts[k] > 0)
                lab = f"{label} {s}" if k == "T_global" else None
                ax.plot(ts["t"][ok], ts[k][ok], ls, color=_color(c["e"]), lw=1, label=lab)
    if c["status"] == "haff_cooling" and c["timeseries"]:
        ts = next(iter(c["timeseries"].values()))
        t1 = float(ts["t"][-1])
        tt = np.geomspace(t1 / 10, t1, 10)
        ax.plot(tt, ts["T_mean"][-1] * (tt / t1) ** -2.0, "k:", lw=1, label="slope -2 (Haff)")


def _temperature_axes(ax, psi: float, tag: str) -> None:
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$tV/d$")
    ax.set_ylabel(r"$\bar T/V^2$")
    ax.set_title(f"({tag}) psi={_psi_name(psi)}")
    ax.grid(alpha=0.3, which="both")
    _legend(ax, fontsize=6)


def fig6_3(cases: dict, out) -> Path:
    """Fig. 6.3 (a) pi/5, (b) pi/3: mean temperature against time, log-log, every e.

    Two definitions, drawn together: solid ``T_global`` = fluctuations about the *global* mean velocity of all
    flowing spheres (counts the mean-flow profile: a linear start holds 1/36 of it at t = 0); dashed ``T_mean``
    = mass-weighted average of the local temperature (fluctuations about the local mean velocity).  The thesis
    plotted the global one: it says the linear start has "a higher value of the initial space-averaged granular
    temperature" than the rest start (true only if the initial shear profile counts), its printed formula
    subtracts the square of a global velocity sum, and its pi/5 curves fall with time (the shear profile
    flattening into slip / plug) while its pi/3 curves rise from the linear start (no slip: the linear profile
    stays and the thermal part grows on top of it); the local definition rises from ~0 in both.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    notes = []
    for ax, psi, tag in zip(axes, (PI5, PI3), "ab"):
        cs = select(cases, psi)
        notes.append(missing_note(cs, psi, what=f"({tag}) "))
        for c in cs:
            _draw_temperature_series(ax, c, _label(c))
        _temperature_axes(ax, psi, tag)
    fig.suptitle("Fig. 6.3: solid = about the global mean velocity (the thesis's T-bar); "
                 "dashed = about the local mean velocity", fontsize=9)
    _notes(fig, notes)
    return _save(fig, out)


# ------------------------------------------------------------------------------------------------
# Fig. 6.3 from the linear start (another run's cases: chapter6_linear.h5, time series and status only)
# ------------------------------------------------------------------------------------------------
LINEAR_FIGURE = "fig6_3_linear"
LINEAR_H5 = "chapter6_linear.h5"
LINEAR_TABLE = "linear_start.csv"
# T_global of the linear start before any collision: u = V y/H uniform in y, no thermal part: var(u)/3 = (1/12)/3
LINEAR_T0_GLOBAL = 1.0 / 36.0
FULL_LATE_WINDOW = 500.0  # d/V: the theory-start sweep's late mean drawn beside the linear panels
LINEAR_COLUMNS = ["group", "e", "psi", "psi_label", "Lx", "Lz", "N", "nu_bar", "status", "t_end", "t_max",
                  "T_global_first", "T_mean_first", "T_global_late", "T_mean_late", "slope_T_global_late",
                  "slope_T_mean_late", "full_T_global_late", "full_T_mean_late", "full_status", "cpu_seconds"]


def linear_start_cases(cases: dict) -> dict:
    """The cases of a chapter6_linear.h5, checked: every one a linear start with a time series of both
    temperature definitions (a theory-start file is not Fig. 6.3's linear panels: an error naming the cases)."""
    if not cases:
        raise ValueError("linear-start panels: the file holds no case")
    bad = {n: c.get("init") for n, c in cases.items() if c.get("init") != "linear"}
    if bad:
        raise ValueError(f"linear-start panels: cases not started linear (scene init must be 'linear'): {bad}")
    for n, c in cases.items():
        for s, ts in c["timeseries"].items():
            miss = [k for k in TS_COLUMNS if k not in ts]
            if miss:
                raise ValueError(f"linear-start panels: case {n} seed {s}: time series without {miss}")
    return cases


def _late(t, x, frac: float = 0.2) -> tuple[float, float]:
    """(mean of x over the last ``frac`` of the run's time, log-log slope of x(t) over its second half)."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    ok = (t > 0) & (x > 0)
    t, x = t[ok], x[ok]
    if t.size < 4:
        return float("nan"), float("nan")
    late = t >= (1 - frac) * t[-1]
    half = t >= 0.5 * t[-1]
    slope = float(np.polyfit(np.log(t[half]), np.log(x[half]), 1)[0]) if half.sum() >= 3 else float("nan")
    return float(np.mean(x[late])), slope


def linear_status(c: dict) -> str:
    """'running, t = 800 / 1500', 'not_steady (wall-fed decay), t = 1500' ... of a linear-start case."""
    t_end = float(np.nanmax(c["t_end"])) if c.get("t_end") else float("nan")
    t_max = float(np.nanmax(c["t_max"])) if c.get("t_max") else float("nan")
    if c["status"] in ("running", "not run"):
        return f"{c['status']}, t = {t_end:.0f} / {t_max:g}"
    return f"{status_text(c)}, t = {t_end:.0f}"


def _full_late(c: dict | None) -> tuple[float, float, float]:
    """(t_mid, T_global, T_mean) of a full-box case over its last FULL_LATE_WINDOW d/V (seeds pooled)."""
    if c is None or not c["timeseries"]:
        return float("nan"), float("nan"), float("nan")
    tg, tm, tt = [], [], []
    for ts in c["timeseries"].values():
        m = ts["t"] >= ts["t"][-1] - FULL_LATE_WINDOW
        tg.append(ts["T_global"][m])
        tm.append(ts["T_mean"][m])
        tt.append(ts["t"][m])
    return float(np.mean(np.concatenate(tt))), float(np.mean(np.concatenate(tg))), float(np.mean(np.concatenate(tm)))


def linear_start_table(cases: dict, full: dict | None = None) -> list[dict]:
    """Per linear-start case (sorted by psi, e): status, T_global and T_mean at the first sample and over the last
    20 % of the run, their log-log slopes over its second half, and beside them the theory-start sweep's
    (``full``: its chapter6.h5 cases) means over its last 500 d/V."""
    rows = []
    for c in sorted(linear_start_cases(cases).values(), key=lambda c: (c["psi"], c["e"])):
        ts = next(iter(c["timeseries"].values()), {})
        r = dict(group=c["name"], e=c["e"], psi=c["psi"], psi_label=c["psi_label"], Lx=c["Lx"], Lz=c["Lz"],
                 N=c["N"], nu_bar=c["nu_bar"], status=linear_status(c), t_end=float(np.nanmax(c["t_end"])),
                 t_max=float(np.nanmax(c["t_max"])), cpu_seconds=float(np.nansum(c["cpu_seconds"])))
        for k in ("T_global", "T_mean"):
            r[k + "_first"] = float(ts[k][0]) if ts.get(k) is not None and len(ts[k]) else float("nan")
            r[k + "_late"], r["slope_" + k + "_late"] = _late(ts.get("t", []), ts.get(k, []))
        fc = find(full, c["e"], c["psi"]) if full else None
        _, r["full_T_global_late"], r["full_T_mean_late"] = _full_late(fc)
        r["full_status"] = fc["status"] if fc else ""
        rows.append(r)
    return rows


def write_linear_table(rows: list[dict], path) -> Path:
    path = Path(path)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=LINEAR_COLUMNS, restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


def fig6_3_linear(cases: dict, out, full: dict | None = None) -> Path:
    """Fig. 6.3 (a) pi/5, (b) pi/3 from the LINEAR start (the thesis's start for this figure): both temperature
    definitions of every e (solid T_global, the thesis's; dashed T_mean), each labelled with its run status; the
    linear profile's T_global(0) = 1/36; stars: the theory-start sweep (``full``) over its last 500 d/V."""
    cases = linear_start_cases(cases)
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    notes = []
    for ax, psi, tag in zip(axes, (PI5, PI3), "ab"):
        cs = [c for c in select(cases, psi) if c["timeseries"]]
        have = {round(c["e"], 6) for c in cs}
        miss = [f"{e:g}" for e in THESIS_E if round(e, 6) not in have]
        if miss:
            notes.append(f"({tag}) psi={_psi_name(psi)}: no linear-start series for e = {', '.join(miss)}")
        for c in cs:
            _draw_temperature_series(ax, c, f"e={c['e']:g} [{linear_status(c)}]")
            tm, tg, tl = _full_late(find(full, c["e"], psi) if full else None)
            if math.isfinite(tm):
                ax.plot([tm], [tg], "*", color=_color(c["e"]), ms=9, mec="k", mew=0.5)
                ax.plot([tm], [tl], "*", color=_color(c["e"]), ms=9, mfc="none")
        if not cs:
            ax.text(0.5, 0.4, "no linear-start run in this file", transform=ax.transAxes, ha="center", color="tab:red")
        ax.axhline(LINEAR_T0_GLOBAL, color="0.5", ls=":", lw=1, label="T_global of the linear profile at t = 0 (1/36)")
        if full:
            ax.plot([], [], "*", color="0.4", ms=9, label="full 20x10 box, theory start, last 500 d/V "
                                                          "(filled: global, open: local)")
        _temperature_axes(ax, psi, tag)
        if cs:
            c0 = cs[0]
            notes.append(f"({tag}) reduced lateral box {c0['Lx']:.2f} x {c0['Lz']:.2f} (N = {c0['N']:.0f}, nu_bar = "
                         f"{c0['nu_bar']:.4f}, H = {c0['H']:g}; thesis 20 x 10, N = 3132), one seed: T-bar is a gap "
                         f"average, the smaller box makes it noisier; stars: the full box's late means to compare")
    fig.suptitle("Fig. 6.3 from the linear start: solid = about the global mean velocity (the thesis's T-bar); "
                 "dashed = about the local mean velocity", fontsize=9)
    _notes(fig, notes)
    return _save(fig, out)


def fig6_4(cases: dict, out, e: float = 0.8, psi: float = PI5) -> Path:
    """Fig. 6.4: nu, u, T, u' at 20 (open circles) and 40 (crosses) slices, e = 0.8, pi/5; nu = 0.49 line."""
    plt = _plt()
    fig, axes = _profile_axes(plt, 4)
    c = find(cases, e, psi)
    notes = []
    if c is None or "profile" not in c:
        notes.append(f"e={e:g}, psi={_psi_name(psi)} absent (not in this run)")
    else:
        for key, kw in (("profile", dict(marker="o", mfc="none", color="k")),
                        ("profile_fine", dict(marker="x", color="tab:red"))):
            p = c.get(key)
            if p is None:
                notes.append("the twice-finer slicing is absent (no profiles_fine.h5)")
                continue
            for ax, f in zip(axes, ("nu", "u", "T", "du_dy")):
                _draw_profile(ax, p, f, c["H"], label=f"{p['y'].size} slices" if f == "nu" else None, **kw)
        fig.suptitle(f"Fig. 6.4: e={e:g}, psi={_psi_name(psi)}, H={c['H']:g}, nu_bar={c['nu_bar']:.3f}, "
                     f"DEM {c['status']}")
    axes[0].axvline(0.49, color="0.4", ls="--", lw=1, label=r"$\nu=0.49$")
    for ax, f in zip(axes, ("nu", "u", "T", "du_dy")):
        ax.set_xlabel(FIELD_LABELS[f])
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"$y/d$")
    _legend(axes[0], fontsize=7)
    _notes(fig, notes)
    return _save(fig, out)


def _draw_homogeneous_fig65(a1, a2, summary, e: float) -> str:
    """Homogeneous-shear DEM points of ``summary`` (granpost.homogeneous summary.csv) on Fig. 6.5's axes (red
    circles, open if not steady); returns the note for an absent set ('' when drawn)."""
    absent = ("homogeneous-shear DEM points (thesis: Mitarai & Nakanishi, Chialvo & Sundaresan) absent: "
              "no such runs in this result set")
    if summary is None or not Path(summary).exists():
        return absent
    from granpost.homogeneous_plots import fig65_points

    h = fig65_points(summary, e)
    if len(h["nu"]) == 0:
        return absent + f" (none at e={e:g}, mu=0 in {Path(summary).name})"
    for ax, k in ((a1, "sigma_over_T"), (a2, "tau_over_sqrtT_du_dy")):
        for steady in (True, False):
            m = (h["status"] == STEADY) == steady
            ax.errorbar(h["nu"][m], h[k][m], yerr=h[k + "_err"][m], xerr=h["nu_err"][m], fmt="o", ms=5, capsize=2,
                        color="tab:red", mfc="tab:red" if steady else "none",
                        label=("homogeneous DEM (Lees-Edwards)" + ("" if steady else " [not steady]")) if m.any()
                        else None)
    return ""


def fig6_5(cases: dict, out, e: float = 0.7, g0: str = "thesis", homogeneous=None) -> Path:
    """Fig. 6.5: sigma/T (6.26) and tau/(T^1/2 u') (6.27) per slice against nu, e = 0.7, pi/5 (squares) and
    pi/3 (diamonds), with f1 (4.46), f2 (4.47) of theory.kinetic; optionally the homogeneous-shear points of the
    ``homogeneous`` summary.csv (granpost.homogeneous) beside them."""
    from theory import kinetic

    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.6))
    notes = [_draw_homogeneous_fig65(a1, a2, homogeneous, e)]
    for psi, mk in ((PI5, "s"), (PI3, "D")):
        c = find(cases, e, psi)
        if c is None or "profile" not in c or "fig65_nu" not in c["profile"]:
            notes.append(f"e={e:g}, psi={_psi_name(psi)} absent (not in this run)")
            continue
        p = c["profile"]
        nu = p["fig65_nu"]
        for ax, k in ((a1, "sigma_over_T"), (a2, "tau_over_sqrtT_du_dy")):
            v, ev = p["fig65_" + k], p["fig65_" + k + "_err"]
            ok = np.isfinite(v) & (np.abs(ev) < 0.5 * np.abs(v))  # u' ~ 0 mid-gap makes (6.27) meaningless
            ax.errorbar(nu[ok], v[ok], yerr=ev[ok], fmt=mk, mfc="none", ms=5, capsize=2, color="k",
                        label=f"DEM psi={_psi_name(psi)} [{c['status']}]")
    nn = np.linspace(0.05, 0.6, 200)
    k = kinetic.functions(nn, e, g0=g0)
    a1.plot(nn, k["f1"], "k-", label=f"f1 (4.46), g0 {g0}")
    a2.plot(nn, k["f2"], "k-", label=f"f2 (4.47), g0 {g0}")
    for ax, yl in ((a1, r"$\sigma/T$"), (a2, r"$\tau/(T^{1/2}u')$")):
        ax.set_yscale("log")
        ax.set_xlabel(r"$\nu$")
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3, which="both")
        _legend(ax, fontsize=7)
    fig.suptitle(f"Fig. 6.5: e={e:g}")
    _notes(fig, notes)
    return _save(fig, out)


def _scatter_vs_e(ax, cs: list[dict], key: str, prof: str = "profile", filled: bool = True, marker="o",
                  color="k", label="DEM", de: float = 0.0):
    """Scalar ``key`` against e with error bars; non-steady cases open and annotated with their status.  Returns a
    note naming the cases with a profile but no finite value (e.g. R without Richman's h: nu_0 out of range)."""
    undefined = []
    for c in cs:
        v, ev = scalar(c, key, prof)
        if not math.isfinite(v):
            if prof in c:
                undefined.append(f"e={c['e']:g} [{c['status']}]")
            continue
        st = c["status"] == STEADY
        ax.errorbar([c["e"] + de], [v], yerr=[0 if not math.isfinite(ev) else ev], fmt=marker, color=color,
                    mfc=color if (filled and st) else "none", capsize=3, ms=6,
                    label=label if c is cs[0] else None)
        if not st:
            ax.annotate(c["status"], (c["e"], v), fontsize=6, xytext=(4, 4), textcoords="offset points")
    return f"{key} ({prof}) not defined for: {', '.join(undefined)}" if undefined else ""


def fig6_7(cases: dict, fits: dict, out, psi: float = PI5) -> Path:
    """Fig. 6.7 (a) slip velocity (6.13) against e, 20 and twice-finer slices; (b) R = u_w sigma /
    (T_0^1/2 tau h) (6.28)/(6.16) with our fit exp(a - b e) and its 1-sigma band, and the thesis's (6.29)."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    cs = select(cases, psi)
    _scatter_vs_e(a, cs, "u_w", label="DEM (6.13), cg slices")
    _scatter_vs_e(a, [c for c in cs if "profile_fine" in c], "u_w", "profile_fine", marker="x", color="tab:red",
                  label="DEM, twice the slices (drawn at e + 0.006)", de=0.006)
    a.axhline(0.5, color="0.5", ls=":", lw=1, label="perfect slip")
    a.set_xlabel("e")
    a.set_ylabel(r"$u_w/V$")
    a.set_title(f"(a) psi={_psi_name(psi)}")
    fit = fits["fits"].get(f"{psi:.6f}")
    fitted = set(fit["cases"]) if fit else set()
    undef = _scatter_vs_e(b, [c for c in cs if c["name"] not in fitted], "slip_ratio", label="DEM, not fitted (status)")
    if fitted:
        b.errorbar(fit["e"], fit["R"], yerr=fit["R_err"], fmt="o", color="k", capsize=3, ms=6,
                   label="DEM, steady seeds (fitted; errors seed-calibrated)")
    ee = np.linspace(0.15, 1.0, 200)
    if fit and math.isfinite(fit["a"]):
        mid, lo, hi = C.fit_band(fit, ee, use_scaled=fit["cov_used"] == "cov_scaled")
        cov = np.asarray(fit[fit["cov_used"]], float)
        b.plot(ee, mid, "-", color="tab:green",
               label=f"fit: a={fit['a']:.2f}+-{math.sqrt(cov[0, 0]):.2f}, b={fit['b']:.2f}+-"
                     f"{math.sqrt(cov[1, 1]):.2f} (n={fit['n']}, dof={fit['dof']})")
        b.fill_between(ee, lo, hi, color="tab:green", alpha=0.2)
    else:
        b.text(0.02, 0.04, f"no fit: {fit.get('message') if fit else 'no cases'}", transform=b.transAxes,
               fontsize=7, color="tab:red")
    b.plot(ee, np.exp(THESIS_A - THESIS_B * ee), "k--", label=f"thesis (6.29): a={THESIS_A}, b={THESIS_B}")
    b.set_yscale("log")
    b.set_xlabel("e")
    b.set_ylabel(r"$u_w\sigma/(T_0^{1/2}\tau h)$")
    b.set_title(f"(b) psi={_psi_name(psi)}, steady cases fitted")
    for ax in (a, b):
        ax.grid(alpha=0.3, which="both")
        _legend(ax, fontsize=7)
    _notes(fig, [missing_note(cs, psi), "(b) " + undef if undef else ""])
    return _save(fig, out)


def fig6_11(cases: dict, out, e: float = 0.7, psi: float = PI3) -> Path:
    """Fig. 6.11 (a-c) nu, u, T with ordered (hex, circles) and disordered (diamonds) walls at e = 0.7,
    pi/3; (d) trapped-layer thickness (6.30) against e at pi/3."""
    plt = _plt()
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.6))
    notes = []
    for wall, mk, name in (("hex", "o", "ordered"), ("disordered", "D", "disordered")):
        c = find(cases, e, psi, wall)
        if c is None or "profile" not in c:
            why = "not in this run" if c is None else f"no profile: {status_text(c)}"
            notes.append(f"{name} wall at e={e:g}, psi={_psi_name(psi)} absent ({why})")
            continue
        for ax, f in zip(axes[:3], ("nu", "u", "T")):
            _draw_profile(ax, c["profile"], f, c["H"], marker=mk, mfc="none", color="k",
                          label=f"{name} [{c['status']}]" if f == "nu" else None)
    for ax, f in zip(axes[:3], ("nu", "u", "T")):
        ax.set_xlabel(FIELD_LABELS[f])
        ax.set_ylabel(r"$y/d$")
        ax.grid(alpha=0.3)
    _legend(axes[0], fontsize=7)
    cs = select(cases, psi)
    _scatter_vs_e(axes[3], cs, "trapped_layer", label="DEM (6.30)")
    axes[3].set_xlabel("e")
    axes[3].set_ylabel(r"$\Delta/d$")
    axes[3].grid(alpha=0.3)
    axes[3].set_title(f"(d) psi={_psi_name(psi)}")
    _legend(axes[3], fontsize=7)
    notes.append(missing_note(cs, psi, what="(d) "))
    fig.suptitle(f"Fig. 6.11: e={e:g}, psi={_psi_name(psi)}")
    _notes(fig, notes)
    return _save(fig, out)


def fig6_12(cases: dict, out) -> Path:
    """Fig. 6.12: tau/sigma against e: DEM pi/5 (filled circles), pi/3 (open circles) -- the gap averages of the
    slice stresses, blocked as a ratio; crosses: the walls' forces of the runner's time series (a denser sample
    of the same window, a check); theory with the modified conditions: pi/5 calibrated slip (6.29) + (6.19)
    (filled squares), pi/3 u_w = q_w = 0 (open)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.6, 4.8))
    notes = []
    for psi, filled, col, th in ((PI5, True, "k", ("calibrated_nudem", "corrected_nudem")),
                                 (PI3, False, "tab:orange", ("neutral_nudem",))):
        cs = select(cases, psi)
        _scatter_vs_e(ax, cs, "tau_over_sigma", filled=filled, color=col,
                      label=f"DEM psi={_psi_name(psi)} ({'filled' if filled else 'open'}; non-steady open, labelled)")
        _scatter_vs_e(ax, cs, "tau_over_sigma_wall_ts", marker="x", color=col, de=0.006,
                      label=f"DEM psi={_psi_name(psi)}, wall forces of timeseries.csv (at e + 0.006)")
        pts = {}
        for c in cs:
            # the first converged solution in the order of preference (ours, then the thesis's coefficients)
            for k in th:
                t = c["theory"].get(k)
                if t is not None and t["converged"] and t.get("sigma"):
                    pts.setdefault(k, []).append((c["e"], t["tau"] / t["sigma"]))
                    break
                if t is not None:
                    notes.append(f"theory '{k}' e={c['e']:g} psi={_psi_name(psi)}: {t['message'][:100]}")
        for k, v in pts.items():
            v = np.array(v)
            ax.plot(v[:, 0], v[:, 1], "s", color="tab:blue" if filled else "tab:cyan",
                    mfc=("tab:blue" if filled else "none"), label=f"theory psi={_psi_name(psi)} ({k})")
        notes.append(missing_note(cs, psi))
    ax.set_xlabel("e")
    ax.set_ylabel(r"$\tau/\sigma$")
    ax.grid(alpha=0.3)
    _legend(ax, fontsize=7)
    ax.set_title("Fig. 6.12: stress ratio")
    _notes(fig, notes)
    return _save(fig, out)


def render_linear(linear_h5, outdir, cases: dict | None = None) -> Path:
    """fig6_3_linear.png and linear_start.csv from a chapter6_linear.h5 (``cases``: the theory-start sweep's, drawn
    beside it as its late means)."""
    lin = load(linear_h5)
    write_linear_table(linear_start_table(lin, cases), Path(outdir) / LINEAR_TABLE)
    return fig6_3_linear(lin, Path(outdir) / f"{LINEAR_FIGURE}.png", cases)


def render(h5, outdir, g0: str = "thesis", homogeneous=None, linear=None) -> dict:
    """Every figure, summary.csv, fit_slip_correction.json and results.md from the shipped HDF5 alone (and, given
    ``linear`` = a chapter6_linear.h5, Fig. 6.3 from the linear start with its table)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    cases = load(h5)
    fits = fit_slip_correction(cases)
    C._dump(fits, outdir / "fit_slip_correction.json")
    write_summary(cases, outdir / "summary.csv")
    (outdir / "results.md").write_text(markdown(cases, fits, linear=linear is not None))
    made = {
        "fig6_3": fig6_3(cases, outdir / "fig6_3.png"),
        "fig6_4": fig6_4(cases, outdir / "fig6_4.png"),
        "fig6_5": fig6_5(cases, outdir / "fig6_5.png", g0=g0, homogeneous=homogeneous),
        "fig6_6": fig_profiles(cases, PI5, FIG_THEORY["fig6_6"], outdir / "fig6_6.png", THEORY_E,
                               "Fig. 6.6: psi=pi/5, theory with Richman's slip (6.15)"),
        "fig6_7": fig6_7(cases, fits, outdir / "fig6_7.png"),
        "fig6_8": fig_profiles(cases, PI5, FIG_THEORY["fig6_8"], outdir / "fig6_8.png", None,
                               "Fig. 6.8: psi=pi/5, theory with our calibrated slip correction (6.29)"),
        "fig6_9": fig_profiles(cases, PI3, FIG_THEORY["fig6_9"], outdir / "fig6_9.png", THEORY_E,
                               "Fig. 6.9: psi=pi/3, theory with (6.15) + (6.19)"),
        "fig6_10": fig_profiles(cases, PI3, FIG_THEORY["fig6_10"], outdir / "fig6_10.png", None,
                                "Fig. 6.10: psi=pi/3, theory with u_w = q_w = 0 at the DEM mean nu"),
        "fig6_11": fig6_11(cases, outdir / "fig6_11.png"),
        "fig6_12": fig6_12(cases, outdir / "fig6_12.png"),
    }
    if linear is not None:
        made[LINEAR_FIGURE] = render_linear(linear, outdir, cases)
    return {"fits": fits, "figures": {k: str(v) for k, v in made.items()}}


# ------------------------------------------------------------------------------------------------
# provenance
# ------------------------------------------------------------------------------------------------
def _git(*args) -> str:
    try:
        return subprocess.run(["git", *args], cwd=Path(__file__).parent, capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _dirty(exclude=None) -> bool:
    """Uncommitted changes in the repository, outside ``exclude`` (the ship folder being written, when it is in the
    repository: its own files are the output, not a change of the code that made them)."""
    import os

    spec = [":/"]
    top = _git("rev-parse", "--show-toplevel")
    if exclude is not None and top:
        rel = os.path.relpath(Path(exclude).resolve(), Path(top).resolve())
        if not rel.startswith(".."):
            spec.append(f":(top,exclude){rel}")
    return bool(_git("status", "--porcelain", "--", *spec))


def provenance(h5, config: dict | None = None, exclude=None) -> dict:
    """Commit, configuration, date, LAMMPS CPU and wall time per case and in total, LAMMPS version; ``dirty``:
    uncommitted changes outside ``exclude`` (:func:`_dirty`)."""
    import platform

    cases = load(h5)
    parts = parts_of(h5)
    for q in parts:  # each part's own provenance (commit, config, CPU), shipped beside it as parts/<name>.json
        q["provenance"] = _json(Path(h5).parent / "parts" / (Path(q["file"]).stem + ".json")) or None
    per = {n: dict(seeds=c["seeds"], status=c["status"], statuses=c["statuses"], cpu_seconds=c["cpu_seconds"],
                   wall_seconds=c["wall_seconds"], absent_seeds=c["absent_seeds"]) for n, c in sorted(cases.items())}
    cpu = float(np.nansum([np.nansum(c["cpu_seconds"]) for c in cases.values()]))
    wall = float(np.nansum([np.nansum(c["wall_seconds"]) for c in cases.values()]))
    return dict(commit=_git("rev-parse", "HEAD") or "unknown", dirty=_dirty(exclude),
                date=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), config=config or {},
                parts=parts,
                lammps_version=sorted({c["lammps_version"] for c in cases.values()}),
                lammps_cpu_seconds_total=cpu, lammps_wall_seconds_total=wall, cases=per,
                host=dict(machine=platform.machine(), python=platform.python_version(), cpus=_cpu_count()),
                slip_definition=SLIP_DEFINITION, trapped_layer_definition=TRAPPED_DEFINITION)


def theory_calibrated(fit_json, scene_json, out, log, dissipation_prefactor=None, g0: str = "thesis",
                      dem=None) -> Path:
    """The theory of one case with the slip correction (6.29) at our fitted a, b of its psi (Fig. 6.8), at the
    scene's nu_bar or, given the DEM profile ``dem``, at its mean concentration on [0, H] (``_nudem``); no fit at
    that psi, or no steady solution, is recorded as converged=False with the reason (never an error)."""
    sc = json.loads(Path(scene_json).read_text())
    a, b, msg = fit_parameters(json.loads(Path(fit_json).read_text()), sc["psi"])
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    if math.isfinite(a) and math.isfinite(b):
        return C.solve_theory_case(scene_json, "corrected", out, log, dem=dem, slip_a=a, slip_b=b,
                                   dissipation_prefactor=dissipation_prefactor, g0=g0)
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    Path(log).write_text(f"not converged: no calibrated slip correction: {msg}\n")
    nu_bar, source = (sc["nu_bar"], "scene") if dem is None else (C.dem_mean_nu(dem, float(sc["H"])), "dem")
    return C.record_theory_failure(out, log, "granpost.chapter6 fit: no (a, b)", wall="calibrated",
                                   nu_bar=nu_bar, nu_bar_source=source)


def ship(h5, outdir, config: dict | None = None, g0: str = "thesis", homogeneous=None, linear=None,
         part: tuple[str, str] | None = None) -> dict:
    """The shipped results in ``outdir``: a copy of ``h5``, everything :func:`render` makes from it, provenance.json
    (and a copy of the ``homogeneous`` summary.csv as homogeneous_summary.csv, drawn in Fig. 6.5; of the ``linear``
    chapter6_linear.h5, drawn as Fig. 6.3 from the linear start -- without ``linear``, one shipped there before is
    kept and redrawn against the new sweep).  ``part = (name, own_h5)``: this configuration's own collection, kept
    as parts/<name>.h5 with its provenance parts/<name>.json (what a later extension merges onto).  Refused when the
    calibrated theory in ``h5`` was solved with another (a, b) than its fit (:func:`calibration_mismatches`)."""
    import shutil

    outdir = Path(outdir)
    cases = load(h5)
    bad = calibration_mismatches(cases, fit_slip_correction(cases))
    if bad:
        raise ValueError(f"{h5}: calibrated theory not solved with the fit it is shipped with (python -m "
                         f"granpost.chapter6 merge ... recalibrates): " + "; ".join(bad[:4]))
    shipped = {Path(q["file"]).stem for q in parts_of(h5)} | ({part[0]} if part else set())
    dropped = sorted(q.name for q in (outdir / "parts").glob("*.h5") if q.stem not in shipped)
    if dropped:
        raise ValueError(f"{outdir}/parts holds {', '.join(dropped)}, which {h5} does not contain: shipping it would "
                         f"drop their groups from {outdir}/chapter6.h5; list them in chapter6_parts (or remove them)")
    outdir.mkdir(parents=True, exist_ok=True)
    if part is not None:
        name, own = part
        (outdir / "parts").mkdir(exist_ok=True)
        if Path(own).resolve() != (outdir / "parts" / f"{name}.h5").resolve():
            shutil.copyfile(own, outdir / "parts" / f"{name}.h5")
        C._dump(provenance(own, config, exclude=outdir), outdir / "parts" / f"{name}.json")
    dest = outdir / "chapter6.h5"
    if Path(h5).resolve() != dest.resolve():
        shutil.copyfile(h5, dest)
    shipped_h = outdir / "homogeneous_summary.csv"
    if homogeneous is None and shipped_h.exists():  # homogeneous points shipped before (another run): kept, redrawn
        homogeneous = shipped_h
    if homogeneous is not None:
        if Path(homogeneous).resolve() != shipped_h.resolve():
            shutil.copyfile(homogeneous, shipped_h)
        homogeneous = shipped_h
    if linear is None and (outdir / LINEAR_H5).exists():  # linear starts shipped before (other runs): kept, redrawn
        print(f"granpost.chapter6 ship: keeping the shipped {outdir / LINEAR_H5} (Fig. 6.3 from the linear start)")
        linear = outdir / LINEAR_H5
    if linear is not None:
        if Path(linear).resolve() != (outdir / LINEAR_H5).resolve():
            shutil.copyfile(linear, outdir / LINEAR_H5)
        linear = outdir / LINEAR_H5
    res = render(dest, outdir, g0=g0, homogeneous=homogeneous, linear=linear)
    prov = provenance(dest, config, exclude=outdir)
    if linear is not None:
        prov["linear_start"] = provenance_linear(linear)
    C._dump(prov, outdir / "provenance.json")
    return res


def ship_linear(linear_h5, outdir) -> Path:
    """Add Fig. 6.3 from the linear start to an existing ship folder (its chapter6.h5 unchanged): a copy of
    ``linear_h5``, fig6_3_linear.png + linear_start.csv, results.md with the figure, provenance.json's
    ``linear_start`` entry (its other entries kept)."""
    import shutil

    outdir = Path(outdir)
    dest = outdir / LINEAR_H5
    if Path(linear_h5).resolve() != dest.resolve():
        shutil.copyfile(linear_h5, dest)
    cases = load(outdir / "chapter6.h5")
    png = render_linear(dest, outdir, cases)
    (outdir / "results.md").write_text(markdown(cases, fit_slip_correction(cases), linear=True))
    prov = _json(outdir / "provenance.json")
    prov["linear_start"] = provenance_linear(dest)
    C._dump(prov, outdir / "provenance.json")
    return png


def provenance_linear(linear_h5) -> dict:
    """The linear-start runs of Fig. 6.3: per case status, t reached, LAMMPS CPU s; their total."""
    lin = load(linear_h5)
    per = {n: dict(status=linear_status(c), init=c["init"], seeds=c["seeds"], cpu_seconds=c["cpu_seconds"],
                   t_end=c["t_end"], t_max=c["t_max"], Lx=c["Lx"], Lz=c["Lz"], N=c["N"]) for n, c in sorted(lin.items())}
    return dict(file=LINEAR_H5, cases=per, lammps_cpu_seconds_total=float(np.nansum(
        [np.nansum(c["cpu_seconds"]) for c in lin.values()])))


def _cpu_count() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 0)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m granpost.chapter6", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("collect", help="case folders -> chapter6.h5")
    a.add_argument("case_dirs", nargs="+")
    a.add_argument("--combined-dir", help="folder with <group>/profiles.h5 of seed-combined groups")
    a.add_argument("--partial", action="store_true", help="keep cases without a profile (drawn as absent)")
    a.add_argument("--series-only", action="store_true", help="status and time series only (finished or running "
                                                              "runs; no profile, no theory): chapter6_linear.h5")
    a.add_argument("-o", "--output", required=True)
    b = sub.add_parser("render", help="chapter6.h5 -> figures, summary.csv, fit_slip_correction.json")
    b.add_argument("h5")
    b.add_argument("-o", "--outdir", required=True)
    b.add_argument("--g0", default="thesis")
    b.add_argument("--homogeneous", help="homogeneous-shear summary.csv: its points are drawn in Fig. 6.5")
    b.add_argument("--linear-start", help="chapter6_linear.h5 (collect --series-only of linear-start runs): "
                                          "fig6_3_linear.png, linear_start.csv")
    f = sub.add_parser("fit", help="case folders -> fit_slip_correction.json (DEM only, before any theory)")
    f.add_argument("case_dirs", nargs="+")
    f.add_argument("--combined-dir")
    f.add_argument("--partial", action="store_true", help="as collect --partial (seeds without a profile left out)")
    f.add_argument("-o", "--output", required=True)
    t = sub.add_parser("theory-calibrated", help="theory with OUR fitted slip correction (wall corrected, a, b of the "
                                                 "case's psi) -> theory.h5; a missing fit or failed solve is recorded")
    t.add_argument("--fit", required=True, help="fit_slip_correction.json (python -m granpost.chapter6 fit)")
    t.add_argument("--scene", required=True)
    t.add_argument("--dem", help="DEM profiles.h5: solve at its mean concentration on [0, H] (default: scene nu_bar)")
    t.add_argument("--dissipation-prefactor", type=float, default=None)
    t.add_argument("--g0", default="thesis")
    t.add_argument("--log", required=True)
    t.add_argument("-o", "--output", required=True)
    sh = sub.add_parser("ship", help="chapter6.h5 -> OUTDIR: the h5, figures, summary, fit, results.md, provenance")
    sh.add_argument("h5")
    sh.add_argument("-o", "--outdir", required=True)
    sh.add_argument("--g0", default="thesis")
    sh.add_argument("--homogeneous", help="homogeneous-shear summary.csv: its points are drawn in Fig. 6.5")
    sh.add_argument("--config-json", default="{}", help="the workflow configuration (JSON text)")
    sh.add_argument("--linear-start", help="chapter6_linear.h5: shipped, drawn as fig6_3_linear.png")
    sh.add_argument("--part", nargs=2, metavar=("NAME", "OWN_H5"), help="this configuration's own collection, "
                    "shipped as parts/NAME.h5 + parts/NAME.json (what an extension merges onto)")
    r = sub.add_parser("readme", help="ship folder -> the README's Chapter 6 section (printed; --splice: written "
                                      "into README.md between its markers)")
    r.add_argument("--ship", required=True, help="folder with chapter6.h5, fit_slip_correction.json, provenance.json")
    r.add_argument("--splice", help="README file to write the section into (between the chapter6 markers)")
    r.add_argument("--link", help="the ship folder as linked from the README (default: relative to it)")
    sl = sub.add_parser("ship-linear", help="chapter6_linear.h5 -> an existing ship folder: fig6_3_linear.png, "
                                            "linear_start.csv, results.md, provenance.json's linear_start")
    sl.add_argument("linear_h5")
    sl.add_argument("-o", "--outdir", required=True, help="the ship folder (with its chapter6.h5)")
    p = sub.add_parser("provenance", help="chapter6.h5 (+ config JSON) -> provenance.json")
    p.add_argument("h5")
    p.add_argument("--config", help="the workflow configuration as JSON")
    p.add_argument("-o", "--output", required=True)
    m = sub.add_parser("merge", help="chapter6.h5 parts (e.g. the shipped sweep + an extension) -> one chapter6.h5; "
                                     "a group in several parts is taken from the last")
    m.add_argument("parts", nargs="+")
    m.add_argument("-o", "--output", required=True)
    m.add_argument("--names", nargs="+", help="the parts' names (as shipped: parts/<name>); default their file names")
    m.add_argument("--no-recalibrate", dest="recalibrate", action="store_false", help="keep each part's calibrated "
                   "theory (default: re-solved with the slip fit over the merged groups, ~1 s per solve; ship refuses "
                   "a file whose calibrated theory contradicts its fit)")
    m.add_argument("--replace", action="store_true", help="a group in several parts: take the last part's (default: "
                   "refused; merge does not pool seeds)")
    m.add_argument("--workers", type=int, default=None, help="theory solves at a time (default: the cores)")
    m.add_argument("--dissipation-prefactor", type=float, default=None)
    m.add_argument("--g0", default="thesis")
    m.add_argument("--log-dir", help="keep the re-solves' logs here")
    return ap


def main(argv=None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    try:
        if args.cmd == "collect":
            print(collect(args.case_dirs, args.output, args.combined_dir, partial=args.partial,
                          series_only=args.series_only))
        elif args.cmd == "fit":
            C._dump(fit_from_runs(args.case_dirs, args.combined_dir, args.partial), args.output)
        elif args.cmd == "theory-calibrated":
            theory_calibrated(args.fit, args.scene, args.output, args.log, args.dissipation_prefactor, args.g0,
                              dem=args.dem)
        elif args.cmd == "ship":
            ship(args.h5, args.outdir, json.loads(args.config_json), g0=args.g0, homogeneous=args.homogeneous,
                 linear=args.linear_start, part=tuple(args.part) if args.part else None)
        elif args.cmd == "merge":
            print(merge(args.parts, args.output, args.names, replace=args.replace))
            if args.recalibrate:
                fits = recalibrate(args.output, args.dissipation_prefactor, args.g0, args.log_dir, args.workers)
                for k, f in sorted(fits["fits"].items()):
                    print(f"psi = {float(k):.4f}: a = {f['a']:.4g}, b = {f['b']:.4g} from {', '.join(f['cases'])}")
        elif args.cmd == "ship-linear":
            print(ship_linear(args.linear_h5, args.outdir))
        elif args.cmd == "readme":
            print(readme(args.ship, args.splice, args.link), end="")
        elif args.cmd == "render":
            res = render(args.h5, args.outdir, g0=args.g0, homogeneous=args.homogeneous, linear=args.linear_start)
            print("\n".join(res["figures"].values()))
        else:
            cfg = json.loads(Path(args.config).read_text()) if args.config else None
            C._dump(provenance(args.h5, cfg), args.output)
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"granpost.chapter6 {args.cmd}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
