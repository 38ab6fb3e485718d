"""Issue 14, question 5: where a rest start goes -- a second steady state or a long transient (its lifetime).

    ./run python benchmarks/rest_start.py REST_RUN [--reference RUN ...] [--bin 100] [--plot F]
    ./run python benchmarks/rest_start.py --run OUT_DIR [--e 0.9 --kn 1126 --Lx 10 --Lz 5 --T 3000]   # make + run
              [--wall hex|disordered --seed 1]

``--run``: a rest start of the thesis gap (H = 18, psi = pi/5) in a box Lx x Lz at the full thesis scene's realized
nu_bar (benchmarks._scenes.density), k_n = ``--kn`` (default 1126: the protocol runs' soft stiffness at e = 0.9;
713 at e = 0.7), fixed length T,
chunks of 100 d/V (resumable: rerun the same command; a larger ``--T`` on a finished folder continues it, its
end-of-run production dumps moving to superseded/).  ``--wall``: the glued layers, ``hex`` (default, the thesis's
lattice) or ``disordered`` (lammps_inputs.geometry: random non-overlapping glued spheres at the lattice's count density,
at pi/5 a compressed hard-disk liquid; seeded by ``--seed``, which also seeds the flow's initial positions).  Both use
the same nu_bar, N (pi/6)/V_acc with the centre pocket depth measured on the scene's own layers, so a disordered
scene (deeper random pockets, delta_c ~ 0.112 against the lattice's 0.103) gets the sphere or two more that fill
them; the slab concentration differs by ~0.1 %.

REST_RUN, RUN: lammps_inputs run folders (benchmarks/dem_protocol.py; scene.json, run.json, chunks/).  From the
runner's per-slice series (lammps_inputs.runner.load_series: centre-binned slices of 1 d over [-1/2, H + 1/2]),
averaged over bins of ``--bin`` d/V, per bin:

* asymmetry: ``dy_cm`` = centre of mass of the flowing spheres - H/2 (d; < 0: mass on the bottom wall);
  ``A_nu`` = (mass in the lower half - upper half)/total; ``u_mid`` - 1/2 (the mid-gap velocity's offset);
  slip of each wall's first slice (``u_b`` = u(slice 0), ``u_t`` = 1 - u(last slice)); ``tau_b``, ``tau_t`` the
  two walls' shear stresses and their ratio of bin means ``tau_b/t`` (1 in a steady state);
* symmetric observables as benchmarks/relaxation.py: central-half mass fraction ``X``, core ``T_c``, ``T_mean``.

The asymmetry ``dy_cm`` is fitted with dy_cm(t) = a exp(-t/tau_asym) from t >= ``--skip`` (its lifetime);
the reference runs (linear / theory starts of the same case) give the symmetric state's late values.  The
theory's slowest linear modes (benchmarks/results/slow_mode.txt) set the scale: an antisymmetric mode with
tau_0 ~ 6e4 d/V at e = 0.9 (pi/5), the next antisymmetric one ~ 120 d/V.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

from benchmarks._figures import save_figure
from benchmarks.relaxation import bin_series
from lammps_inputs.formats import SPHERE_VOLUME as SPHERE_VOL
from lammps_inputs.runner import load_series


def asymmetry_series(run: Path) -> tuple[dict, np.ndarray, dict, np.ndarray]:
    """Per sample: the asymmetry and symmetric observables of the module docstring; also the slice centres."""
    sc = json.loads((run / "scene.json").read_text())
    st = json.loads((run / "run.json").read_text())
    S = load_series(run, len(st["chunks"]), sc)
    t, c, vx = np.asarray(S["t"]), np.asarray(S["count"], float), np.asarray(S["ux"], float)
    H, ns = float(sc["H"]), c.shape[1]
    lo, hi = float(sc["deck"]["slice_lo"]), float(sc["deck"]["slice_hi"])
    yc = lo + (np.arange(ns) + 0.5) * (hi - lo) / ns
    M = c.sum(axis=1)
    lower, upper = yc < 0.5 * H - 1e-9, yc > 0.5 * H + 1e-9  # a slice centred on H/2 counts for neither half
    q = ns // 4
    Ts = np.asarray(S["T_slice"], float)
    core = slice(ns // 2 - 2, ns // 2 + 3)
    mid = [int(np.argmin(np.abs(yc - 0.5 * H)))]
    obs = dict(dy_cm=(c * yc).sum(axis=1) / M - 0.5 * H,
               A_nu=(c[:, lower].sum(axis=1) - c[:, upper].sum(axis=1)) / M,
               u_mid=(c[:, mid] * vx[:, mid]).sum(axis=1) / np.maximum(c[:, mid].sum(axis=1), 1) - 0.5,
               u_b=vx[:, 0], u_t=1.0 - vx[:, -1],
               tau_b=np.asarray(S["tau_bottom"]), tau_t=np.asarray(S["tau_top"]),
               X=c[:, q:ns - q].sum(axis=1) / M,
               T_c=(c[:, core] * Ts[:, core]).sum(axis=1) / c[:, core].sum(axis=1),
               T_mean=np.asarray(S["T_mean"]))
    nu = c * SPHERE_VOL / (float(sc["wall_area"]) * (hi - lo) / ns)
    return sc, t, obs, (yc, nu)


def decay_fit(t: np.ndarray, a: np.ndarray):
    """a(t) = a0 exp(-(t - t0)/tau): (tau, err, a0) or nans (a fit of a decaying |a| only)."""
    f = lambda tt, a0, tau: a0 * np.exp(-(tt - t[0]) / tau)  # noqa: E731
    try:
        p, C = curve_fit(f, t, a, p0=(a[0], max(t[-1] - t[0], 1.0)), maxfev=20000)
        return float(p[1]), float(math.sqrt(C[1, 1])), float(p[0])
    except Exception:
        return math.nan, math.nan, math.nan


def rate_lifetime(sc, run: Path, skip: float) -> tuple[float, float]:
    """Lifetime from the mean decay rate of dy_cm over t >= ``skip`` at full sample resolution:
    tau = -<dy_cm>/(d dy_cm/dt), the rate's error from the residuals' autocorrelation (steady.fit_line); robust
    where the run covers a small part of one lifetime (the exponential fit's tau is then poorly bounded)."""
    from lammps_inputs.steady import fit_line

    _, t, obs, _ = asymmetry_series(run)
    m = t >= skip
    tt, y = t[m] - t[m][0], obs["dy_cm"][m]
    rate, _, err = fit_line(tt, y, float(np.mean(np.diff(tt))))
    mean = float(y.mean())
    tau = -mean / rate if rate else math.inf
    dtau = abs(tau) * err / abs(rate) if rate else math.inf
    print(f"# asymmetry dy_cm over t = {t[m][0]:.0f}-{t[-1]:.0f}: mean {mean:.4g} d, rate {rate:.3g} +- {err:.2g} d per "
          f"d/V -> tau_asym = -mean/rate = {tau:.0f} +- {dtau:.0f} d/V (1-sigma interval of the rate: "
          f"{-mean / (rate - err) if rate - err else math.inf:.0f} .. {-mean / (rate + err) if rate + err else math.inf:.0f})")
    return tau, dtau


def window_rates(run: Path, windows: str) -> None:
    """Per window "a-b" (d/V): the mean decay rate of dy_cm (-> tau = -mean/rate) and of the mid-gap velocity offset
    u_mid (-> the time to reach the symmetric u_mid = 0 at that rate), steady.fit_line errors; the walls' shear
    stress ratio (of the window means), T_mean and the two slips averaged over the window."""
    from lammps_inputs.steady import fit_line

    _, t, obs, _ = asymmetry_series(run)
    for w in windows.split(","):
        a, b = (float(v) for v in w.split("-"))
        m = (t >= a) & (t <= b)
        if m.sum() < 100 or t[m][-1] < b - 200:
            continue
        tt = t[m] - t[m][0]
        out = []
        for k in ("dy_cm", "u_mid"):
            y = obs[k][m]
            r, _, e = fit_line(tt, y, float(np.mean(np.diff(tt))))
            tail = (f"tau = -mean/rate = {-y.mean() / r:.3g} +- {abs(y.mean() / r) * e / abs(r):.2g}" if k == "dy_cm"
                    else f"time to u_mid = 0 at this rate {-y.mean() / r:.3g} d/V")
            out.append(f"{k}: mean {y.mean():.4f}, rate {r:.3g} +- {e:.2g} per d/V -> {tail}")
        tb, tt_ = obs["tau_b"][m], obs["tau_t"][m]
        out.append(f"tau_b/tau_t = {tb.mean() / tt_.mean():.3f} (ratio of the window means), T_mean "
                   f"{obs['T_mean'][m].mean():.3g}, slips u_b {obs['u_b'][m].mean():.4f}, u_t {obs['u_t'][m].mean():.4f}")
        print(f"# {run.name} t = {a:.0f}-{b:.0f}: " + "; ".join(out))


def order_by_layer(run: Path, width: float = 3.0) -> None:
    """Ten Wolde solid-like fraction and mean local q6 (granpost.homogeneous.q6_order, its bond cutoff) of the flowing
    spheres in each production dump, per layer of ``width`` d across the gap (the y boundary is made far, so no
    bond crosses the walls)."""
    from granpost.dumpio import iter_dumps, numbered_files
    from granpost.homogeneous import q6_order

    for fr in iter_dumps(numbered_files(run / "dump", "atoms.*.gz")):
        x = fr.cols(["x", "y", "z"])[fr.col("type") == 1]
        box = np.asarray(fr.box, float)
        hi = box[:, 1].copy()
        hi[1] = box[1, 0] + 10.0 * (box[1, 1] - box[1, 0])
        r = q6_order(dict(x=x, boxlo=box[:, 0], boxhi=hi, xy=0.0, xz=0.0, yz=0.0), per_sphere=True)
        edges = np.arange(0.0, float(x[:, 1].max()) + width, width)
        layers = [(a, b, (x[:, 1] >= a) & (x[:, 1] < b)) for a, b in zip(edges[:-1], edges[1:])]
        print(f"# order, {run.name}/{Path(fr.path).name}: solid-like {r['solid_fraction']:.3f}, Q6 {r['Q6']:.3f}, <q6> "
              f"{r['q6_local']:.3f}; per layer y (d): " + ", ".join(
                  f"{a:.0f}-{b:.0f}: {r['solid'][m].mean():.2f} ({m.sum()})" for a, b, m in layers if m.any()))


def table(run: Path, width: float, label: str):
    sc, t, obs, (yc, nu) = asymmetry_series(run)
    names = list(obs)
    tb, _ = bin_series(t, obs["X"], width)
    B = {k: bin_series(t, v, width)[1] for k, v in obs.items()}
    B["tau_b/t"] = B["tau_b"] / B["tau_t"]  # ratio of bin means (a per-sample ratio is dominated by noise)
    names.append("tau_b/t")
    print(f"# {label}: {run.name}  (e = {sc['e']:g}, psi = {sc['psi']:.4f}, wall {sc.get('wall', 'hex')}, init {sc['init']}, "
          f"k_n = {sc['kn']:g}, N = {sc.get('N', '?')}, nu_bar = {sc.get('nu_bar', math.nan):.4f}, "
          f"t_end = {t[-1]:.0f}, bins of {width:g} d/V)")
    print(f"{'t':>6s} " + " ".join(f"{k:>10s}" for k in names))
    for i in range(tb.size):
        print(f"{tb[i]:6.0f} " + " ".join(f"{B[k][i]:10.4g}" for k in names))
    nub = np.array([bin_series(t, nu[:, j], width)[1] for j in range(nu.shape[1])]).T
    return sc, tb, B, yc, nub


def rest_params(e: float, Lx: float, Lz: float, T: float, kn: float = 1126.0, wall: str = "hex", seed: int = 1) -> dict:
    """Scene parameters (lammps_inputs.scene) of the rest start of ``--run``: psi = pi/5, H = 18, the full thesis
    scene's nu_bar (benchmarks._scenes.density) whatever the wall."""
    from benchmarks._scenes import density

    psi = math.pi / 5
    return dict(e=e, H=18.0, Lx=Lx, Lz=Lz, psi=psi, init="rest", theory_wall="richman", seed=seed, kn=kn, nc=50.0,
                t_max=T, t_production=10.0, steady_window=100.0, steady_check=False, production_samples=2,
                chunk_time=100.0, wall=wall, **density(psi, (Lx * Lz) / 200.0))


def run_rest(out: Path, e: float, Lx: float, Lz: float, T: float, kn: float = 1126.0, wall: str = "hex",
             seed: int = 1) -> dict:
    """Make (once) and run the rest-start scene of ``--run``; a folder holding another wall or seed is refused."""
    from lammps_inputs import runner, scene

    if not (out / "scene.json").exists():
        scene.make_scene(rest_params(e, Lx, Lz, T, kn, wall, seed), out)
    sc = json.loads((out / "scene.json").read_text())
    if sc["wall"] != wall or int(sc["seed"]) != seed:
        raise ValueError(f"{out} holds a scene with wall {sc['wall']!r}, seed {sc['seed']} (asked {wall!r}, {seed})")
    with open(out / "runner.log", "a") as logf:
        st = runner.run(out, t_max=T, log=lambda m: (logf.write(m + "\n"), logf.flush()))
    print(f"{out.name}: {st['status']}, {st['step']} steps, LAMMPS cpu {st['cpu_seconds']:.0f} s", flush=True)
    return st


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rest", type=Path, nargs="?")
    ap.add_argument("--run", type=Path, help="make and run a rest start in this folder (see the module docstring)")
    ap.add_argument("--e", type=float, default=0.9)
    ap.add_argument("--kn", type=float, default=1126.0)
    ap.add_argument("--Lx", type=float, default=10.0)
    ap.add_argument("--Lz", type=float, default=5.0)
    ap.add_argument("--T", type=float, default=3000.0)
    ap.add_argument("--wall", choices=("hex", "disordered"), default="hex", help="glued layers of --run")
    ap.add_argument("--seed", type=int, default=1, help="scene seed of --run (walls if disordered, initial positions)")
    ap.add_argument("--reference", type=Path, nargs="*", default=[])
    ap.add_argument("--bin", type=float, default=100.0)
    ap.add_argument("--skip", type=float, default=200.0)
    ap.add_argument("--plot", type=Path)
    ap.add_argument("--order", action="store_true", help="solid-like fraction per layer in the production dumps")
    ap.add_argument("--windows", default="", help='rates of dy_cm and u_mid per window, e.g. "500-3000,3000-6000"')
    a = ap.parse_args(argv)
    if a.run:
        run_rest(a.run, a.e, a.Lx, a.Lz, a.T, a.kn, a.wall, a.seed)
        return
    sc, tb, B, yc, nub = table(a.rest, a.bin, "rest start")
    m = tb >= a.skip
    tau, dtau, a0 = decay_fit(tb[m], B["dy_cm"][m])
    print(f"# asymmetry dy_cm: fit a0 exp(-(t - {tb[m][0]:.0f})/tau) for t >= {a.skip:g}: a0 = {a0:.4g} d, "
          f"tau_asym = {tau:.0f} +- {dtau:.0f} d/V")
    rate_lifetime(sc, a.rest, a.skip)
    if a.order:
        for r in [a.rest, *a.reference]:
            order_by_layer(r)
    if a.windows:
        window_rates(a.rest, a.windows)
    refs = []
    for r in a.reference:
        refs.append(table(r, a.bin, "reference"))
    if a.plot:
        plot(tb, B, yc, nub, refs, a.plot, tau, a0, tb[m][0] if m.any() else 0.0)


def plot(tb, B, yc, nub, refs, path: Path, tau, a0, t0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    picks = [i for i in range(tb.size) if i in (0, 2, 5, 10, 20, tb.size - 1)]
    for i in picks:
        axs[0].plot(yc, nub[i], label=f"rest, t = {tb[i]:.0f}")
    for sc_r, tb_r, B_r, yc_r, nub_r in refs:
        axs[0].plot(yc_r, nub_r[-1], "k--", lw=1, label=f"{sc_r['init']} start, t = {tb_r[-1]:.0f}")
    axs[0].set_xlabel("y (d)")
    axs[0].set_ylabel("nu (slices of 1 d)")
    axs[0].legend(fontsize=7)
    axs[1].plot(tb, B["dy_cm"], "o-", ms=3, label="rest start")
    if math.isfinite(tau):
        tt = np.linspace(t0, tb[-1], 200)
        axs[1].plot(tt, a0 * np.exp(-(tt - t0) / tau), "--", label=f"fit tau = {tau:.0f} d/V")
    for sc_r, tb_r, B_r, *_ in refs:
        axs[1].plot(tb_r, B_r["dy_cm"], "s-", ms=3, label=f"{sc_r['init']} start")
    axs[1].set_xlabel("t (d/V)")
    axs[1].set_ylabel("centre of mass - H/2 (d)")
    axs[1].legend(fontsize=7)
    for k, mk in (("X", "o"), ("u_b", "^"), ("u_t", "v")):
        axs[2].plot(tb, B[k], mk + "-", ms=3, label=f"rest: {k}")
    for sc_r, tb_r, B_r, *_ in refs:
        axs[2].plot(tb_r, B_r["X"], "k--", lw=1, label=f"{sc_r['init']}: X")
    axs[2].set_xlabel("t (d/V)")
    axs[2].legend(fontsize=7)
    save_figure(fig, path)


if __name__ == "__main__":
    main()
