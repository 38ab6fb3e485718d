"""A Couette run directory from a case's parameters: validation, geometry, stiffness, deck, data, scene.json.

``make_scene(params, outdir)`` validates every parameter before anything is built (``ValueError`` naming
the key and its allowed range), then

1. builds the geometry (``lammps_inputs.geometry.build_geometry``): box fitted to the wall lattice,
   glued spheres, flowing spheres and their initial velocities;
2. chooses the stiffness (``lammps_inputs.contact.contact_model``): unless ``kn`` is given, the softest
   ``k_n`` with ``1 - f_r <= fr_tol`` everywhere on the profile the Couette theory predicts for this case
   (``theory.couette.solve``; ``f_r`` of Eq. 4.23-4.24 with the local ``nu`` and ``T``), and never below the
   floor ``k_n/sigma >= kn_over_sigma_min``.  If the theory does not converge, the contact model's floor
   is used and scene.json says so (``stiffness.note``);
3. writes ``data.couette``, ``in.couette`` (plain LAMMPS, runnable by hand) and ``scene.json``.

``init = "state"`` (a continuation, e.g. to a neighbouring e where the theory has no steady solution to start
from): the new scene is the final state of another run, ``state_from`` (a run folder), at its chunk
``state_chunk`` (default: its last completed chunk with a restart).  ``source_state`` reads ``restart/rst.K`` with
the wheel's LAMMPS (``read_restart`` in-process, no time step) and takes every atom's position (wrapped into the
box), velocity and angular velocity; the geometry (box, glued spheres, N, nu_bar) is the source's, and the keys
defining it (``STATE_MATCH_KEYS`` and N / nu_bar) must equal the source's (ValueError naming the key otherwise).
The top glued spheres are where the source's ``fix move`` had taken them, moving at V: the new run's ``fix move``
starts from there, so the wall motion is continuous.  The new run's clock starts at t = 0.  Allowed to differ: e,
k_n, nc and the run-control keys.  Stiffness: the source's k_n unless ``kn`` is given (the source's overlaps are
in equilibrium with it, and the stiffness rule needs the theory's profile, which need not exist at the new e);
dt = t_c/nc of the new e.  scene.json's ``state_source`` records the source (folder, chunk, step, time, e, k_n).
"""
from __future__ import annotations

import dataclasses
import json
import math
import numbers
import re
from pathlib import Path

import numpy as np

from theory.io import write_json_atomic

from . import deck as _deck
from .formats import SPHERE_DIAMETER, SPHERE_MASS, SPHERE_VOLUME, TOP_WALL_VELOCITY, TYPE_BOTTOM, TYPE_FLOW, TYPE_TOP

PI = math.pi

# key: (default, description of the allowed range) -- "REQUIRED" marks keys without default
SCENE_KEYS = {
    "e": ("REQUIRED", "restitution coefficient, 0 < e < 1"),
    "psi": ("REQUIRED", "wall bumpiness in rad, pi/6 <= psi <= pi/3 (hexagonal array: above pi/3 spheres fall through)"),
    "H": (18.0, "gap in d, 2 <= H <= 200"),
    "Lx": (20.0, "box length along x in d, >= 2"),
    "Lz": (10.0, "box width along z in d, >= 2"),
    "nu_bar": (None, "mean concentration, 0 < nu_bar <= 0.6 (exactly one of nu_bar and N)"),
    "N": (None, "number of flowing spheres, integer >= 1 (exactly one of nu_bar and N)"),
    "wall": ("hex", "'hex' or 'disordered'"),
    "init": ("rest", "'rest', 'linear', 'theory' or 'state' (the final state of another run, see state_from)"),
    "seed": (1, "integer >= 1"),
    "state_from": (None, "init = 'state' only (required there): the source run folder (its scene.json and "
                         "restart/rst.K), a path"),
    "state_chunk": (None, "init = 'state' only: the source's chunk K whose restart/rst.K is the start, integer >= 0, "
                          "or null (the source's last completed chunk)"),
}
DEM_KEYS = {
    "kn": (None, "normal stiffness > 0, or null (chosen from fr_tol and kn_over_sigma_min)"),
    "fr_tol": (0.01, "0 < fr_tol <= 0.5"),
    "kn_over_sigma_min": (1e5, ">= 1"),
    "nc": (50, "t_c/dt, 10 <= nc <= 1000"),
    "t_max": (3000.0, "maximum simulated time in d/V, > 0 (including production)"),
    "t_production": (500.0, "production window in d/V, 0 < t_production < t_max"),
    "dump_every": (None, "steps between dumps, integer >= 1, or null (from the decorrelation time)"),
    "steady_tol": (0.1, "relative tolerance of the steady criterion, 0 < steady_tol <= 1"),
    "steady_window": (200.0, "window of the steady criterion in d/V, 0 < steady_window < t_max"),
    "steady_relaxation": ("upper", "relaxation bound of the steady criterion (lammps_inputs.steady.relaxation_bound): "
                                   "'upper', 'point' or 'none'"),
    "ranks": (1, "MPI ranks, 1..4096"),
    "threads": (1, "OpenMP threads per rank, 1..256"),
    # keys of this package (not in the workflow schema); all optional
    "theory_wall": ("richman", "wall model of the theory used for the stiffness/initial profile: "
                                "'richman', 'corrected' or 'neutral'"),
    "chunk_time": (None, "simulated time per LAMMPS chunk (checkpoint interval) in d/V, > 0, or null (auto)"),
    "sample_time": (0.2, "sampling interval of the time series in d/V, > 0"),
    "n_slices": (None, "slices of the runner's local-temperature field, integer >= 4, or null (~1 d each)"),
    "production_samples": (50, "target number of dumps in the production window if dump_every is null, >= 2"),
    "steady_check": (True, "true: end the transient when the steady criterion holds; false: fixed-length transient "
                           "(t_max - t_production), the criterion is only reported (the thesis protocol)"),
}
PASS_THROUGH = {"psi_label", "case", "slices"}   # workflow bookkeeping, recorded but not used


def _num(p, k, lo=None, hi=None, lo_open=False, hi_open=False, integer=False, allow_none=False):
    v = p.get(k)
    rng = SCENE_KEYS.get(k, DEM_KEYS.get(k, (None, "")))[1]
    if v is None:
        if allow_none:
            return None
        raise ValueError(f"parameter {k!r} is required ({rng})")
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise ValueError(f"parameter {k!r} = {v!r} is not a number ({rng})")
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"parameter {k!r} = {v!r} is not finite ({rng})")
    if integer:
        if v != int(v):
            raise ValueError(f"parameter {k!r} = {v!r} is not an integer ({rng})")
        v = int(v)
    bad = ((lo is not None and (v <= lo if lo_open else v < lo)) or
           (hi is not None and (v >= hi if hi_open else v > hi)))
    if bad:
        raise ValueError(f"parameter {k!r} = {v!r} is out of range ({rng})")
    return v


def _choice(p, k, allowed):
    v = p.get(k)
    if v not in allowed:
        raise ValueError(f"parameter {k!r} = {v!r} is not allowed ({SCENE_KEYS.get(k, DEM_KEYS.get(k))[1]})")
    return v


def validate_params(params: dict) -> dict:
    """Defaults filled, every key checked; returns the clean parameter dict (raises ValueError)."""
    if not isinstance(params, dict):
        raise ValueError("params must be a mapping of the case keys (docs/CONTRACTS.md)")
    unknown = set(params) - set(SCENE_KEYS) - set(DEM_KEYS) - PASS_THROUGH
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}; allowed: "
                         f"{sorted(set(SCENE_KEYS) | set(DEM_KEYS) | PASS_THROUGH)}")
    p = {}
    for k, (d, _) in {**SCENE_KEYS, **DEM_KEYS}.items():
        p[k] = params.get(k, None if d == "REQUIRED" else d)
    out = dict(p)
    out["e"] = _num(p, "e", 0.0, 1.0, lo_open=True, hi_open=True)
    out["psi"] = _num(p, "psi", PI / 6 - 1e-9, PI / 3 + 1e-9)
    out["H"] = _num(p, "H", 2.0, 200.0)
    out["Lx"] = _num(p, "Lx", 2.0)
    out["Lz"] = _num(p, "Lz", 2.0)
    if (p["nu_bar"] is None) == (p["N"] is None):
        raise ValueError(f"parameters 'nu_bar' / 'N': give exactly one of them (got nu_bar={p['nu_bar']!r}, "
                         f"N={p['N']!r}); {SCENE_KEYS['nu_bar'][1]}")
    out["nu_bar"] = _num(p, "nu_bar", 0.0, 0.6, lo_open=True, allow_none=True)
    out["N"] = _num(p, "N", 1, integer=True, allow_none=True)
    out["wall"] = _choice(p, "wall", ("hex", "disordered"))
    out["init"] = _choice(p, "init", ("rest", "linear", "theory", "state"))
    if out["init"] == "state":
        if not isinstance(p["state_from"], (str, Path)) or not str(p["state_from"]).strip():
            raise ValueError(f"parameter 'state_from' = {p['state_from']!r} is required with init = 'state' "
                             f"({SCENE_KEYS['state_from'][1]})")
        out["state_from"] = str(p["state_from"])
        out["state_chunk"] = _num(p, "state_chunk", 0, integer=True, allow_none=True)
    else:
        for k in ("state_from", "state_chunk"):
            if p[k] is not None:
                raise ValueError(f"parameter {k!r} = {p[k]!r} is only allowed with init = 'state' (got init = "
                                 f"{out['init']!r}; {SCENE_KEYS[k][1]})")
    out["seed"] = _num(p, "seed", 1, 2**31 - 1, integer=True)
    out["kn"] = _num(p, "kn", 0.0, lo_open=True, allow_none=True)
    out["fr_tol"] = _num(p, "fr_tol", 0.0, 0.5, lo_open=True)
    out["kn_over_sigma_min"] = _num(p, "kn_over_sigma_min", 1.0)
    out["nc"] = _num(p, "nc", 10, 1000)
    out["t_max"] = _num(p, "t_max", 0.0, lo_open=True)
    out["t_production"] = _num(p, "t_production", 0.0, out["t_max"], lo_open=True, hi_open=True)
    out["dump_every"] = _num(p, "dump_every", 1, integer=True, allow_none=True)
    out["steady_tol"] = _num(p, "steady_tol", 0.0, 1.0, lo_open=True)
    out["steady_window"] = _num(p, "steady_window", 0.0, out["t_max"], lo_open=True, hi_open=True)
    out["steady_relaxation"] = _choice(p, "steady_relaxation", ("upper", "point", "none"))
    out["ranks"] = _num(p, "ranks", 1, 4096, integer=True)
    out["threads"] = _num(p, "threads", 1, 256, integer=True)
    out["theory_wall"] = _choice(p, "theory_wall", ("richman", "corrected", "neutral"))
    out["chunk_time"] = _num(p, "chunk_time", 0.0, lo_open=True, allow_none=True)
    out["sample_time"] = _num(p, "sample_time", 0.0, lo_open=True)
    out["n_slices"] = _num(p, "n_slices", 4, 10000, integer=True, allow_none=True)
    out["production_samples"] = _num(p, "production_samples", 2, 10**6, integer=True)
    if not isinstance(p["steady_check"], bool):
        raise ValueError(f"parameter 'steady_check' = {p['steady_check']!r} is not a boolean "
                         f"({DEM_KEYS['steady_check'][1]})")
    for k in PASS_THROUGH:
        if k in params:
            out[k] = params[k]
    return out


def _theory(p, nu_bar):
    """Couette theory of the case (dict with converged, message and, if converged, the profile)."""
    try:
        from theory import couette
    except Exception as exc:  # theory package not importable: say so, never silently
        return {"converged": False, "message": f"theory.couette not importable: {exc!r}"}
    try:
        sol = couette.solve(p["e"], p["psi"], nu_bar, p["H"], wall=p["theory_wall"])
    except Exception as exc:
        return {"converged": False, "message": f"theory.couette.solve raised {exc!r}"}
    out = {"converged": bool(sol.converged), "message": str(getattr(sol, "message", ""))}
    if sol.converged:
        out.update(y=np.asarray(sol.y, float), nu=np.asarray(sol.nu, float), u=np.asarray(sol.u, float),
                   T=np.asarray(sol.T, float), sigma=float(sol.sigma), tau=float(sol.tau))
    return out


def fr_on_profile(nu, T, kn):
    """min over the profile of f_r (Eq. 4.23-4.24, theory.kinetic.f_r_temperature with d = rho_p = 1)."""
    from theory import kinetic

    return float(np.min(kinetic.f_r_temperature(np.asarray(nu), np.asarray(T), float(kn), 1.0, 1.0)))


def auto_chunk_time(n_atoms: int, dt: float, steady_window: float) -> float:
    """Checkpoint interval: about 3e8 atom-steps per chunk (~12 s of CPU at 2.5e7 atom-steps/s), between 2 and
    50 d/V, and at most a quarter of the steady window (the criterion is tested after every chunk).  Each chunk
    pays a fixed ~0.12 s (LAMMPS start-up, restart read, setup; measured on the thesis scene) plus the runner's
    test: at 2e7 atom-steps per chunk that was 8.7 % of the run (benchmarks/chunk_overhead.py)."""
    steps = 3.0e8 / max(n_atoms, 1)
    return float(min(50.0, 0.25 * steady_window, max(2.0, steps * dt)))


#: smallest gap (in d) between a flowing sphere resting in a pocket of the hexagonal glued layer and the flat
#: wall behind it for which the flat-wall fixes are left out (soft-sphere overlaps are < 1e-2 at k_n/sigma >= 1e5)
FLAT_WALL_CLEARANCE = 0.05


def flat_walls_needed(geom) -> dict:
    """Whether a flowing sphere can touch the flat walls at y = -1, H + 1 (geometry of Section 6.2).

    In a hexagonal layer of spacing s with centres at y = -1/2, the deepest flowing centre sits above a triangular
    hole, at horizontal distance s/sqrt(3) from three glued centres, at height -1/2 + sqrt(1 - s^2/3); its gap to
    the flat wall is sqrt(1 - s^2/3), which closes at psi = pi/3.  Disordered layers have larger holes: the walls
    are always kept there.  Without the fixes an escaping sphere would be lost, which LAMMPS stops with an error
    (``thermo_modify lost error``), so leaving them out can never pass silently.
    """
    if getattr(geom, "wall", "hex") != "hex":
        return {"needed": True, "why": f"wall = {geom.wall!r}: holes of a random layer may admit a flowing sphere"}
    gap = float(np.sqrt(max(0.0, 1.0 - geom.s ** 2 / 3.0)))
    needed = gap < FLAT_WALL_CLEARANCE
    why = (f"smallest gap between a flowing sphere in a pocket and the flat wall = sqrt(1 - s^2/3) = {gap:.4g} "
           + ("< " if needed else ">= ") + f"{FLAT_WALL_CLEARANCE:g}: flat-wall fixes "
           + ("included" if needed else "left out (unreachable; they cost ~40 % of a step)"))
    return {"needed": bool(needed), "gap": gap, "why": why}


def make_scene(params: dict, outdir) -> dict:
    """Validate ``params``, build the scene in ``outdir`` and return the scene dict (also scene.json)."""
    p = validate_params(params)
    from .geometry import build_geometry

    outdir = Path(outdir)
    if p["init"] == "state":
        if outdir.resolve() == Path(p["state_from"]).resolve():
            raise ValueError(f"parameter 'state_from' = {p['state_from']!r} is the new scene's own folder: a "
                             f"continuation needs a folder of its own (it would overwrite its source's scene)")
        src = source_state(p)                      # every check before anything is written
        outdir.mkdir(parents=True, exist_ok=True)
        return _make_state_scene(p, src, outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    gkw = dict(psi=p["psi"], H=p["H"], Lx=p["Lx"], Lz=p["Lz"], nu_bar=p["nu_bar"], N=p["N"], wall=p["wall"],
               seed=p["seed"])
    geom = build_geometry(init="rest" if p["init"] == "theory" else p["init"], **gkw)
    nu_bar = float(geom.nu_bar)
    th = _theory(p, nu_bar) if (p["kn"] is None or p["init"] == "theory") else {"converged": False,
                                                                               "message": "not needed (kn given)"}
    contact, stiff = _stiffness(p, th, notes)
    if p["init"] == "theory":
        if not th["converged"]:
            raise ValueError(f"parameter 'init' = 'theory' needs a converged theory profile, but the theory "
                             f"for this case did not converge: {th['message']}")
        geom = build_geometry(init="theory", profile={"y": th["y"], "nu": th["nu"], "u": th["u"], "T": th["T"]},
                              **gkw)
    if p["init"] == "rest":
        _note_unreachable_rest(geom, p["H"], notes)
    deck, counts, flat = _write_deck(p, geom, contact, nu_bar, outdir)
    scene = _scene_record(p, geom, contact, stiff, deck, counts, flat, nu_bar, notes)
    write_json_atomic(outdir / "scene.json", scene, sort_keys=True, nonfinite_to_null=True)
    return scene


# ----------------------------------------------------------------------------------------------
# init = "state": the continuation of another run's final state
# ----------------------------------------------------------------------------------------------
#: parameters that define the geometry: with init = "state" they must equal the source's (nu_bar / N: the same N)
STATE_MATCH_KEYS = ("psi", "H", "Lx", "Lz", "wall", "seed")
_ARRAY_FIELDS = ("pos_flow", "vel_flow", "pos_bottom", "pos_top", "notes")
_RESTART_RE = re.compile(r"^rst\.(\d+)$")


def _mismatch(key, value, src_value, src_dir) -> ValueError:
    return ValueError(f"parameter {key!r} = {value!r} differs from the source run's {src_value!r} ({src_dir}/scene.json): "
                      f"init = 'state' keeps the source's geometry, so {', '.join(STATE_MATCH_KEYS)} and N (or a "
                      f"nu_bar giving the source's N) must match; allowed to differ: e, kn, nc and the run-control / "
                      f"contact keys")


def source_chunks(src_dir: Path) -> list[int]:
    """Completed chunks of a run folder that have their restart: the chunks in state.json (the runner's record of
    finished chunks) with ``restart/rst.K`` present; without state.json, every ``restart/rst.K``."""
    have = sorted(int(m.group(1)) for f in (src_dir / "restart").glob("rst.*") if (m := _RESTART_RE.match(f.name)))
    stf = src_dir / "state.json"
    if not stf.is_file():
        return have
    done = {int(c["k"]) for c in json.loads(stf.read_text()).get("chunks", [])}
    return [k for k in have if k in done]


def read_restart_atoms(path) -> dict:
    """Atoms of a LAMMPS restart file, sorted by id (in-process LAMMPS of the wheel: ``read_restart`` only, no run):
    id, type, x, v, omega, radius, rmass, and the restart's step, time and box."""
    from . import engine

    lmp = engine.lammps()
    try:
        lmp.command(f'read_restart "{Path(path)}"')
        o = np.argsort(np.asarray(lmp.numpy.extract_atom("id")))
        out = {k: np.array(lmp.numpy.extract_atom(k))[o] for k in ("id", "type", "x", "v", "omega", "radius", "rmass")}
        lo, hi = lmp.extract_box()[:2]
        out.update(step=int(lmp.extract_global("ntimestep")), time=float(lmp.get_thermo("time")),
                   dt=float(lmp.extract_global("dt")), box_lo=np.asarray(lo, float), box_hi=np.asarray(hi, float))
    finally:
        lmp.close()
    return out


def _check_state_match(p: dict, ssc: dict, src_dir: Path) -> None:
    """ValueError naming the first geometry key of ``p`` that differs from the source scene ``ssc``."""
    sp, gd = ssc.get("params", {}), ssc.get("geometry", {})
    for k in STATE_MATCH_KEYS:
        a, b = p[k], sp.get(k)
        same = (a == b) if isinstance(a, str) or k == "seed" else (
            b is not None and math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12))
        if not same:
            raise _mismatch(k, a, b, src_dir)
    n_src = int(ssc["N"])
    if p["N"] is not None and p["N"] != n_src:
        raise _mismatch("N", p["N"], n_src, src_dir)
    if p["nu_bar"] is not None:
        n_req = int(round(p["nu_bar"] * float(gd["accessible_volume"]) / SPHERE_VOLUME))
        if n_req != n_src:
            raise ValueError(f"parameter 'nu_bar' = {p['nu_bar']!r} gives N = {n_req} in the source's accessible "
                             f"volume {float(gd['accessible_volume']):.6g}, but the source run ({src_dir}) has N = "
                             f"{n_src} (nu_bar {float(ssc['nu_bar']):.6g}): init = 'state' keeps the source's N")


def _state_chunk(p: dict, src_dir: Path) -> int:
    """The source chunk of an init = "state" start: ``state_chunk``, checked, or the last completed one."""
    done = source_chunks(src_dir)
    k = p["state_chunk"]
    if k is None:
        if not done:
            raise ValueError(f"parameter 'state_from' = {p['state_from']!r}: the source has no completed chunk with "
                             f"a restart (restart/rst.K listed in state.json)")
        k = done[-1]
    elif k not in done:
        have = f"{done[0]}..{done[-1]} ({len(done)} of them)" if done else "none"
        raise ValueError(f"parameter 'state_chunk' = {k!r}: the source {src_dir} has no completed chunk {k} with "
                         f"restart/rst.{k} (completed chunks with a restart: {have})")
    return k


def source_state(p: dict) -> dict:
    """The source of an init = "state" scene, checked (ValueError naming the parameter): the source's scene.json,
    its geometry rebuilt with the atoms of ``restart/rst.K`` (positions wrapped into the box, velocities, angular
    velocities) and the record of where it came from (scene.json's ``state_source``)."""
    from .geometry import Geometry

    src_dir = Path(p["state_from"])
    scj = src_dir / "scene.json"
    if not scj.is_file():
        raise ValueError(f"parameter 'state_from' = {p['state_from']!r}: no scene.json in {src_dir} (a lammps_inputs "
                         f"run folder is needed; {SCENE_KEYS['state_from'][1]})")
    ssc = json.loads(scj.read_text())
    sp, gd = ssc.get("params", {}), ssc.get("geometry", {})
    _check_state_match(p, ssc, src_dir)
    k = _state_chunk(p, src_dir)
    rst = src_dir / "restart" / f"rst.{k}"
    a = read_restart_atoms(rst)
    counts = ssc["atoms"]
    n = int(counts["n_atoms"])
    if len(a["id"]) != n or not np.array_equal(a["id"], np.arange(1, n + 1)):
        raise ValueError(f"parameter 'state_from': {rst} holds {len(a['id'])} atoms, not the ids 1..{n} of the "
                         f"source's scene.json")
    sel = {}
    for name, t in (("flow", TYPE_FLOW), ("bottom", TYPE_BOTTOM), ("top", TYPE_TOP)):
        i0, i1 = counts[f"ids_{name}"]
        sel[name] = slice(i0 - 1, i1)
        if not np.all(a["type"][sel[name]] == t):
            raise ValueError(f"parameter 'state_from': atoms {i0}..{i1} of {rst} are not all of type {t} ({name})")
    (xlo, xhi), (zlo, zhi) = (float(gd["xlo"]), float(gd["xhi"])), (float(gd["zlo"]), float(gd["zhi"]))
    x = np.array(a["x"], float)
    x[:, 0] = xlo + np.mod(x[:, 0] - xlo, xhi - xlo)
    x[:, 2] = zlo + np.mod(x[:, 2] - zlo, zhi - zlo)
    v = np.array(a["v"], float)
    H = float(ssc["H"])
    wall_dev = max(float(np.max(np.abs(x[sel["bottom"], 1] + 0.5))), float(np.max(np.abs(x[sel["top"], 1] - H - 0.5))),
                   float(np.max(np.abs(v[sel["bottom"]]))),
                   float(np.max(np.abs(v[sel["top"]] - np.array([TOP_WALL_VELOCITY, 0.0, 0.0])))))
    if wall_dev > 1e-9:
        raise ValueError(f"parameter 'state_from': the glued spheres of {rst} are off their walls (largest deviation "
                         f"{wall_dev:.3g} from y = -0.5 / H + 0.5, v = 0 / (V, 0, 0))")
    kw = {f.name: gd[f.name] for f in dataclasses.fields(Geometry) if f.name not in _ARRAY_FIELDS}
    if kw["pocket_depth_material"] is None:
        kw["pocket_depth_material"] = math.nan
    t_src = float(a["step"]) * float(ssc["dt"])
    note = (f"state start: atoms of {rst.resolve()} (source e = {float(ssc['e']):g}, chunk {k}, t = {t_src:.6g} d/V); "
            f"top glued spheres shifted by the source's wall motion")
    kw.update(init="state", pos_flow=x[sel["flow"]], vel_flow=v[sel["flow"]], pos_bottom=x[sel["bottom"]],
              pos_top=x[sel["top"]], notes=tuple(gd.get("notes", [])) + (note,))
    record = {"path": str(src_dir.resolve()), "chunk": int(k), "restart": str(rst.resolve()), "step": a["step"],
              "time": t_src, "time_lammps": a["time"], "e": float(ssc["e"]), "kn": float(ssc["kn"]),
              "dt": float(ssc["dt"]), "nc": sp.get("nc"), "init": ssc.get("init"), "N": int(ssc["N"]),
              "max_abs_omega": float(np.max(np.abs(a["omega"]))),
              "origin": ssc.get("state_source"),
              "definition": "the new run starts at t = 0 from the positions, velocities and angular velocities of "
                            "every atom of the source's restart/rst.K (end of its chunk K, at the source's time "
                            "'time' = step x dt); 'origin': the source's own state_source (a chain of continuations)"}
    return {"geometry": Geometry(**kw), "omega_flow": np.array(a["omega"], float)[sel["flow"]], "scene": ssc,
            "record": record}


def _make_state_scene(p: dict, src: dict, outdir: Path) -> dict:
    """The scene of an init = "state" start (``source_state`` checked it): the source's geometry and atoms, the new
    e. k_n: the source's unless ``kn`` is given, dt = t_c/nc at the new e (contact_model)."""
    from .contact import contact_model

    geom, ssc = src["geometry"], src["scene"]
    notes: list[str] = []
    kn_src = float(ssc["kn"])
    kn = kn_src if p["kn"] is None else p["kn"]
    contact = contact_model(p["e"], kn=kn, nc=p["nc"], fr_tol=p["fr_tol"], kn_over_sigma_min=p["kn_over_sigma_min"])
    stiff = {"source": "state source (k_n of the source run)" if p["kn"] is None else "given", "kn": float(contact.kn),
             "kn_source": kn_src, "theory_wall": p["theory_wall"], "theory_converged": False,
             "theory_message": "not used (init = 'state': the stiffness of the source run)",
             "why": str(getattr(contact, "why", ""))}
    if not math.isclose(float(contact.kn), kn_src, rel_tol=1e-12):
        notes.append(f"k_n = {contact.kn:g} differs from the source's {kn_src:g}: the source's overlaps carry "
                     f"{contact.kn / kn_src:.4g} times their elastic energy at t = 0")
    notes.append(f"dt = {contact.dt:.6g} (t_c/{p['nc']:g} at e = {p['e']:g}) against the source's {float(ssc['dt']):.6g}")
    deck, counts, flat = _write_deck(p, geom, contact, float(geom.nu_bar), outdir, omega_flow=src["omega_flow"])
    scene = _scene_record(p, geom, contact, stiff, deck, counts, flat, float(geom.nu_bar), notes)
    scene["state_source"] = src["record"]
    write_json_atomic(outdir / "scene.json", scene, sort_keys=True, nonfinite_to_null=True)
    return scene


def _stiffness(p: dict, th: dict, notes: list) -> tuple:
    """The contact model: k_n given, or from the theory's profile (f_r tolerance and k_n/sigma floor), or the
    contact model's floor when the theory has no solution; and the record of how it was chosen."""
    from .contact import contact_model

    ckw = dict(nc=p["nc"], fr_tol=p["fr_tol"], kn_over_sigma_min=p["kn_over_sigma_min"])
    stiff = {"theory_wall": p["theory_wall"], "theory_converged": th["converged"], "theory_message": th["message"]}
    if p["kn"] is not None:
        contact = contact_model(p["e"], kn=p["kn"], **ckw)
        stiff["source"] = "given"
    elif th["converged"]:
        nu_t, T_t = th["nu"], th["T"]
        contact = contact_model(p["e"], kn=None, sigma=th["sigma"], profile={"nu": nu_t, "T": T_t}, **ckw)
        stiff.update(source="theory f_r tolerance + k_n/sigma floor", sigma_theory=th["sigma"], tau_theory=th["tau"],
                     min_fr=fr_on_profile(nu_t, T_t, contact.kn))
    else:
        contact = contact_model(p["e"], kn=None, **ckw)
        note = (f"theory did not converge ({th['message']}); no profile and no sigma for the stiffness choice: "
                f"k_n falls back to the contact model's default ({contact.kn:g}, the thesis value)")
        notes.append(note)
        stiff.update(source="floor (theory not converged)", note=note)
    stiff.update(kn=float(contact.kn), why=str(getattr(contact, "why", "")))
    if p["kn"] is None and th["converged"]:
        stiff["kn_over_sigma"] = float(contact.kn) / th["sigma"] if th["sigma"] > 0 else None
    return contact, stiff


def _note_unreachable_rest(geom, H: float, notes: list) -> None:
    pf = np.asarray(geom.pos_flow, float).reshape(-1, 3)
    if len(pf) and pf[:, 1].max() <= H - 0.5 + 1e-9:
        notes.append(f"init = 'rest' with every flowing centre at y <= H - 0.5 (max {pf[:, 1].max():.4g}): no "
                     f"flowing sphere is within reach of the moving glued spheres (centres at y = H + 0.5) and "
                     f"there is no gravity, so nothing will ever move (the runner will report not_steady)")


def _write_deck(p: dict, geom, contact, nu_bar: float, outdir: Path, omega_flow=None) -> tuple[dict, dict, dict]:
    """Write data.couette and in.couette; returns the deck settings (scene.json's ``deck``), the atom counts and
    whether the flat walls are included."""
    from .contact import interaction_commands

    dt = float(contact.dt)
    n_slices = p["n_slices"] or _deck.default_n_slices(p["H"])
    force_every = max(1, int(round(p["nc"] / 5.0)))
    sample_every = _deck.sample_steps(dt, p["sample_time"], force_every)
    (xlo, xhi), _, (zlo, zhi) = _deck._box(geom)
    n_atoms = len(np.atleast_2d(geom.pos_flow)) + len(np.atleast_2d(geom.pos_bottom)) + len(np.atleast_2d(geom.pos_top))
    chunk_time = p["chunk_time"] or auto_chunk_time(n_atoms, dt, p["steady_window"])
    chunk_steps = max(sample_every, int(round(chunk_time / dt / sample_every)) * sample_every)
    counts = _deck.write_data(outdir / "data.couette", geom, float(contact.rho_glued), omega_flow=omega_flow)
    flat = flat_walls_needed(geom)
    lines = interaction_commands(contact, p["H"], top_velocity=TOP_WALL_VELOCITY, flat_walls=flat["needed"])
    if isinstance(lines, str):
        lines = lines.splitlines()
    header = (f"# e = {p['e']}, psi = {p['psi']:.10g}, H = {p['H']:g}, N = {counts['n_flow']}, nu_bar = {nu_bar:.6g}, "
              f"k_n = {contact.kn:.6g}, dt = {dt:.6g} (t_c/{p['nc']:g})")
    text = _deck.deck_text(interaction_lines=list(lines), H=p["H"], box=geom.box, n_slices=n_slices,
                           sample_every=sample_every, default_nsteps=chunk_steps, dt=dt,
                           wall_area=(xhi - xlo) * (zhi - zlo), header=header, force_every=force_every)
    (outdir / "in.couette").write_text(text)
    deck = {"n_slices": n_slices, "force_every": force_every, "slice_lo": -0.5, "slice_hi": p["H"] + 0.5,
            "sample_every": sample_every, "sample_time": sample_every * dt, "chunk_steps": chunk_steps,
            "chunk_time": chunk_steps * dt,
            "T_mean_definition": "T_mean = sum_s n_s T_s / N: mass-weighted average over slices of the local "
                                 "temperature T_s = (<|v|^2>_s - |<v>_s|^2)/3 (instantaneous, per sample)",
            "wall_force_definition": "force of the flowing spheres on each wall (glued spheres + flat plane), "
                                     "averaged over each sample interval; per area = / wall_area"}
    return deck, counts, flat


def _scene_record(p, geom, contact, stiff, deck, counts, flat, nu_bar, notes) -> dict:
    """The content of scene.json (docs/CONTRACTS.md)."""
    from . import engine

    (xlo, xhi), (ylo, yhi), (zlo, zhi) = _deck._box(geom)
    gd = geom.as_dict() if hasattr(geom, "as_dict") else {}
    cd = contact.as_dict() if hasattr(contact, "as_dict") else {k: getattr(contact, k) for k in
                                                                 ("kn", "gamma", "t_c", "dt") if hasattr(contact, k)}
    glued_density = float(contact.rho_glued)
    return {
        "params": p,
        "e": p["e"], "psi": float(geom.psi), "psi_requested": p["psi"], "H": p["H"], "wall": p["wall"],
        "init": p["init"], "seed": p["seed"],
        "N": counts["n_flow"], "n_glued_bottom": counts["n_bottom"], "n_glued_top": counts["n_top"],
        "nu_bar": nu_bar,
        "nu_bar_definition": gd.get("nu_bar_definition", ""),
        "box": {"xlo": xlo, "xhi": xhi, "ylo": ylo, "yhi": yhi, "zlo": zlo, "zhi": zhi},
        "Lx": xhi - xlo, "Lz": zhi - zlo, "wall_area": (xhi - xlo) * (zhi - zlo),
        "geometry": gd,
        "contact": cd,
        "kn": float(contact.kn), "gamma_n": float(contact.gamma_n),
        "gamma_n_wall": float(contact.gamma_n_wall),
        "t_c": float(contact.t_c), "dt": float(contact.dt), "glued_density": glued_density,
        "stiffness": stiff,
        "flat_walls": flat,
        "atom_types": {str(TYPE_FLOW): "flowing", str(TYPE_BOTTOM): "bottom glued", str(TYPE_TOP): "top glued"},
        "masses": {"flowing": SPHERE_MASS, "glued": SPHERE_MASS * glued_density},
        "diameter": SPHERE_DIAMETER,
        "atoms": counts,
        "deck": deck,
        "lammps_version": engine.version(),
        "notes": notes,
    }
