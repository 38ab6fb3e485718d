"""The runner's series as ``lammps_inputs.runner.load_series`` computed it before it kept each chunk's quantities
(commit 53b20d8, verbatim but for the imports): every call concatenates every chunk's raw samples, de-duplicates
and joins them, and derives every quantity over the whole history.  The reference the incremental series is tested
against (tests/test_runner_series.py) and timed against (benchmarks/runner_analysis_cost.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lammps_inputs import deck as _deck
from lammps_inputs.formats import SPHERE_MASS
from lammps_inputs.runner import parse_chunk, slice_temperature


def load_series_reference(rundir: Path, n_chunks: int, scene: dict, cache: dict | None = None) -> dict:
    """The time series of chunks 0..n_chunks-1, joined by timestep (samples where both files have data).
    ``cache`` (a dict the caller keeps across calls, e.g. the runner between chunks): chunk files already read
    are taken from it, keyed by their path, modification time and size (a rewritten chunk is read again)."""
    parts = []
    for k in range(n_chunks):
        f = rundir / "chunks" / f"data.{k}.npz"
        if f.exists():
            fs = f.stat()
            key = (str(f), fs.st_mtime_ns, fs.st_size)
            d = cache.get(key) if cache is not None else None
            if d is None:
                d = dict(np.load(f))
                if cache is not None:
                    cache[key] = d
        else:
            d = parse_chunk(rundir, k, scene["deck"]["n_slices"])
        parts.append(d)
    if not parts:
        return {}
    ts_step = np.concatenate([p["ts_step"] for p in parts])
    ts = np.concatenate([p["ts"] for p in parts])
    sl_step = np.concatenate([p["sl_step"] for p in parts])
    keys = _deck.SLICE_COLUMNS[2:]
    missing = [k for k in keys if k not in parts[0]]
    if missing:
        raise ValueError(f"{rundir}: chunk data lack the slice columns {missing} (a run made before the deck wrote "
                         f"them: remake the scene)")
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
    # local temperature per slice (granular units: <|V|^2>/3, shear variance removed), mass-weighted space average
    Ts = slice_temperature(sl)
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
        "count": c, "ux": np.where(c > 0, sl["vx"], 0.0), "T_slice": Ts, **_mop_series(parts, common),
        **_virial_series(parts, common, A * (scene["deck"]["slice_hi"] - scene["deck"]["slice_lo"]) / scene["deck"]["n_slices"]),
    }


def _virial_series(parts: list, steps: np.ndarray, slice_volume: float) -> dict:
    """Slice stresses (compression positive, sigma_xy = -P_xy) from the per-atom virial sums and velocity moments,
    averaged over each sample interval: ``P_ab = (m sum v_a v_b - sum w_ab)/V`` (u_y = 0 in a steady Couette flow,
    so no mean-flow term), or {} for a run without them."""
    if not all("vir_step" in p for p in parts):
        return {}
    st = np.concatenate([p["vir_step"] for p in parts])
    _, i = np.unique(st, return_index=True)
    take = np.searchsorted(st[i], steps)
    g = {k: np.concatenate([p[k] for p in parts])[i][take] for k in parts[0] if k.startswith("vir_") and k != "vir_step"}
    return {"vir_sigma_yy": (SPHERE_MASS * g["vir_vyvy"] - g["vir_wyy"]) / slice_volume,
            "vir_sigma_xy": -(SPHERE_MASS * g["vir_vxvy"] - g["vir_wxy"]) / slice_volume}


def _mop_series(parts: list, steps: np.ndarray) -> dict:
    """Method-of-planes stresses at the sample steps (sigma_yy, sigma_xy = -P_xy, kinetic + configurational),
    or {} for a run without them."""
    if not all("mop_step" in p for p in parts):
        return {}
    st = np.concatenate([p["mop_step"] for p in parts])
    _, i = np.unique(st, return_index=True)
    take = np.searchsorted(st[i], steps)
    g = {k: np.concatenate([p[k] for p in parts])[i][take] for k in parts[0] if k.startswith("mop_")}
    return {"mop_y": g["mop_coord"][0], "mop_sigma_yy": g["mop_kin_yy"] + g["mop_conf_yy"],
            "mop_sigma_xy": -(g["mop_kin_xy"] + g["mop_conf_xy"])}

