"""Issue 14, question 1: the wall energy balance and slip, measured, against (6.15)-(6.19) under each reading.

    ./run python benchmarks/wall_energy.py run CASE [CASE ...] [-o DIR]   # one LAMMPS process at a time
    ./run python benchmarks/wall_energy.py table RUN_DIR [RUN_DIR ...]     # measured runs (with wallpower)
    ./run python benchmarks/wall_energy.py slip RUN_DIR [RUN_DIR ...]      # slip only, any finished run

A CASE is ``key=value`` pairs joined by commas: ``psi`` (pi5, pi3), ``e``, ``H`` (gap, d), ``T`` (run length, d/V),
``prod`` (production window, d/V), ``seed``, ``fr`` (fr_tol; 0.05 puts k_n at the k_n/sigma floor), ``start``
(``theory`` (the corrected-wall theory profile; Richman's at pi/3), ``linear``).  Box 20 x 10, nu_bar 0.45.

Why a run: the production dumps hold 0.2-1 flowing sphere in contact with a wall per frame (a contact lasts
t_c ~ 0.01-0.06 d/V), so 50 frames cannot resolve the wall dissipation (granpost.wall_energy on the thesis runs:
D = 9e-6 +- 5e-6).  The deck gets two dynamic groups (all / flowing atoms with centre y < 0.6: every flowing sphere
touching a bottom glued sphere has y <= 1/2) and ``compute pair/local p5 p6 p7`` (gran/hooke's normal relative
velocity v_n) on each and on the groups all and flow; ``compute reduce sumsq`` sums |v_n|^2 over the pairs
of each group, every ``EVERY`` steps (about two samples per contact).  The wall dissipation per wall area is

    D_bottom = m_eff gamma_n (S_[all, y<0.6] - S_[flow, y<0.6]) / A   (flow-glued pairs = all pairs minus flow-flow),
    D_top    = m_eff gamma_n (S_all - S_flow - (S_[all, y<0.6] - S_[flow, y<0.6])) / A,
    Gamma    = (m/2) gamma_n S_flow / A                              (every flow-flow pair: the bulk dissipation),

plus, where the scene has flat planes (pi/3), m gamma_n_wall sum(v_y^2) over the spheres touching them (the
fix's contact flag).  Check: in a steady state the top wall's work tau V = D_bottom + D_top + Gamma.

Compared, per wall (nu_0, T_0, u_w: the bulk profile extrapolated to the wall plane, granpost.derived; tau, sigma:
the wall-force time series over the production window):

* dissipation (6.19): c = D / ((1 - e) k(psi) sigma T_0^(1/2)), k = 2 (1 - cos psi)/sin^2 psi, against the
  printed sqrt(pi/2) = 1.2533 and the half-Maxwellian sqrt(2/pi) = 0.7979; also c' with (1 - e^2)/2 for (1 - e);
* slip (6.15): S = u_w sigma/(tau T_0^(1/2)) against sqrt(pi/2) h for the three bracket layouts of (6.16)
  (theory.walls.H_READINGS) and the corrected wall h exp(7.3 - 8.6 e) (6.29);
* flux: q_w = tau u_w - D (measured) against tau u_X - c (1 - e) k sigma T_0^(1/2) with u_X from each reading.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from benchmarks.dem_protocol import parse_key_values
from granpost.blocking import reblock
from granpost.profile import production_window, profile_run
from lammps_inputs import runner, scene
from theory import kinetic, walls

PSI = {"pi5": math.pi / 5, "pi3": math.pi / 3}
DEFAULTS = {"psi": "pi5", "e": "0.9", "H": "8", "T": "400", "prod": "300", "seed": "1", "fr": "0.05",
            "start": "theory"}
EVERY = 10          # steps between |v_n|^2 samples (the deck's force_every; t_c = 50 steps: ~5 samples per contact)
REGION_MARGIN = 0.6  # centre height below which (above H - which) a flowing sphere may touch a glued one (<= 0.5)
WALLPOWER = "wallpower"
SQRT_2_PI = math.sqrt(2.0 / math.pi)


def parse_case(spec: str) -> dict:
    """``key=value,...`` -> the full case; an unknown key or psi is an error naming it."""
    c = parse_key_values(spec, DEFAULTS)
    if c["psi"] not in PSI:
        raise ValueError(f"case key 'psi' = {c['psi']!r}: allowed {sorted(PSI)}")
    return c


def case_name(c: dict) -> str:
    return f"{c['psi']}_e{float(c['e']):g}_H{float(c['H']):g}_{c['start']}_fr{float(c['fr']):g}_T{float(c['T']):g}_s{c['seed']}"


def wallpower_lines(flat: bool, sample: int, every: int = EVERY, out: str = "chunks/" + WALLPOWER) -> str:
    """Deck lines: |v_n|^2 sums per pair class every ``every`` steps, and the flat-plane v_y^2 sums (fix
    wall/gran ``contacts`` flag), averaged per ``sample`` steps into ``out.${chunk}.txt``."""
    L = [f"# ---- wall-contact dissipation (benchmarks/wall_energy.py): sum of |v_n|^2 per pair class every {every} steps",
         f"region wpb block INF INF INF {REGION_MARGIN} INF INF units box"]
    names = []
    for g, par in (("wpba", "all"), ("wpbf", "flow")):
        L.append(f"group {g} dynamic {par} region wpb every {every}")
    for g in ("wpba", "wpbf", "all", "flow"):
        L += [f"compute vn{g} {g} pair/local p5 p6 p7 cutoff radius",
              f"compute s{g} all reduce sumsq c_vn{g}[1] c_vn{g}[2] c_vn{g}[3] inputs local",
              f"variable S{g} equal c_s{g}[1]+c_s{g}[2]+c_s{g}[3]"]
        names.append(f"v_S{g}")
    if flat:
        for side, fid in (("b", "wall_bottom"), ("t", "wall_top")):
            L += [f"variable fv{side} atom f_{fid}[1]*vy*vy", f"compute sf{side} flow reduce sum v_fv{side}"]
            names.append(f"c_sf{side}")
    L.append(f"fix wallpower all ave/time {every} {sample // every} {sample} {' '.join(names)} "
             f"file {out}.${{chunk}}.txt format \" %.12g\"")
    return "\n".join(L) + "\n\n"


def make_case(c: dict, d: Path) -> None:
    psi = PSI[c["psi"]]
    wall = "corrected" if c["psi"] == "pi5" else "richman"
    T, prod = float(c["T"]), float(c["prod"])
    p = dict(e=float(c["e"]), H=float(c["H"]), Lx=20.0, Lz=10.0, psi=psi, nu_bar=0.45, init=c["start"],
             theory_wall=wall, seed=int(c["seed"]), fr_tol=float(c["fr"]), nc=50.0, t_max=T, t_production=prod,
             steady_window=min(100.0, 0.5 * (T - prod)), steady_check=False, production_samples=100,
             chunk_time=min(100.0, T))
    sc = scene.make_scene(p, d)
    deck = (d / "in.couette").read_text()
    mark = "thermo_style"
    if sc["deck"]["sample_every"] % EVERY:
        raise ValueError(f"deck sample_every = {sc['deck']['sample_every']} is not a multiple of EVERY = {EVERY}")
    flat = (sc.get("flat_walls") or {}).get("needed", False)
    lines = wallpower_lines(flat, int(sc["deck"]["sample_every"]))
    (d / "in.couette").write_text(deck.replace(mark, lines + mark, 1))


def run_case(c: dict, out: Path) -> dict:
    d = out / case_name(c)
    if not (d / "scene.json").exists():
        make_case(c, d)
    with open(d / "runner.log", "a") as logf:
        t0 = time.perf_counter()
        st = runner.run(d, log=lambda m: (logf.write(m + "\n"), logf.flush()))
    print(f"{d.name}: {st['status']}, {st['step']} steps, LAMMPS cpu {st['cpu_seconds']:.0f} s "
          f"(this call {time.perf_counter() - t0:.0f} s wall)", flush=True)
    return st


def wallpower_series(run: Path, sc: dict, window) -> np.ndarray:
    """Rows (D_bottom, D_top, Gamma) per sample interval inside the production window, per unit wall area."""
    rows = []
    for f in sorted((run / "chunks").glob(f"{WALLPOWER}.*.txt"), key=lambda p: int(p.name.split(".")[1])):
        a = np.loadtxt(f, comments="#", ndmin=2)
        if a.size:
            rows.append(a)
    if not rows:
        raise FileNotFoundError(f"{run}/chunks: no {WALLPOWER}.*.txt (a run of this benchmark's deck)")
    a = np.concatenate(rows)
    _, i = np.unique(a[:, 0], return_index=True)
    a = a[i]
    t = a[:, 0] * float(sc["dt"])
    a = a[(t >= window[0]) & (t <= window[1])]
    con = sc["contact"]
    m, mg, gam, A = float(con["mass_flow"]), float(con["mass_glued"]), float(con["gamma_n"]), float(sc["wall_area"])
    meff = m * mg / (m + mg)
    Sb = a[:, 1] - a[:, 2]                # flow-glued pairs near the bottom wall
    Db = meff * gam * Sb / A
    Dt = meff * gam * (a[:, 3] - a[:, 4] - Sb) / A   # every flow-glued pair minus the bottom ones
    G = 0.5 * m * gam * a[:, 4] / A
    if a.shape[1] > 5:  # flat planes: m gamma_n_wall sum v_y^2
        gw = float(con["gamma_n_wall"])
        Db, Dt = Db + m * gw * a[:, 5] / A, Dt + m * gw * a[:, 6] / A
    return np.column_stack([Db, Dt, G])


def _k(psi: float) -> float:
    return 2.0 * (1.0 - math.cos(psi)) / math.sin(psi) ** 2


def wall_inputs(run: Path) -> tuple[dict, dict]:
    """scene.json and the per-wall profile scalars (value, error) of the production window (granpost)."""
    sc = json.loads((run / "scene.json").read_text())
    prof, _ = profile_run(run)
    s = prof.scalars
    out = {}
    for w in ("bottom", "top"):
        for k, src in (("u_w", f"u_w_{w}"), ("nu_0", f"nu_0_{w}"), ("T_0", f"T_0_{w}"),
                       ("tau", f"tau_wall_{w}_ts"), ("sigma", f"sigma_wall_{w}_ts")):
            out[(w, k)] = (float(s[src]), float(s.get(src + "_err", math.nan)))
    out["T_mean"] = (float(s.get("T_mean", math.nan)), float(s.get("T_mean_err", math.nan)))
    return sc, out


def slip_readings(nu0: float, e: float, psi: float) -> dict:
    """sqrt(pi/2) h for every reading of (6.16) and the corrected wall's h exp(7.3 - 8.6 e) at nu_0 (nan outside
    the kinetic theory's range 0 < nu_0 < 0.62, e.g. an extrapolation through a collapsed wall layer)."""
    if not (math.isfinite(nu0) and 0.0 < nu0 < 0.62):
        return {r: math.nan for r in walls.H_READINGS + ("corrected",)}
    k = kinetic.functions(np.asarray(nu0, float), e)
    out = {r: walls.SQRT_PI_2 * float(walls.richman_h(nu0, e, psi, k["f2"], k["g0"], r)) for r in walls.H_READINGS}
    a, b = walls.THESIS_SLIP_FIT["slip_a"], walls.THESIS_SLIP_FIT["slip_b"]
    out["corrected"] = float(walls.richman_h(nu0, e, psi, k["f2"], k["g0"])) * math.exp(a - b * e)
    return out


def _rel(*pairs) -> float:
    return math.sqrt(sum((e / v) ** 2 for v, e in pairs if v))


def energy_rows(run: Path) -> list[dict]:
    """One row per wall of a measured run: D, c, S, q and the theory's values under each reading."""
    sc, w = wall_inputs(run)
    st = json.loads((run / "run.json").read_text())
    window = production_window(st)
    S = wallpower_series(run, sc, window)
    b = reblock(S, min_blocks=8)
    e, psi = float(sc["e"]), float(sc["psi"])
    rows = []
    tau_top = w[("top", "tau")]
    closure = (b.value.sum() / (tau_top[0] * 1.0), math.hypot(math.sqrt((b.err ** 2).sum()) / b.value.sum(),
                                                             tau_top[1] / tau_top[0]))
    for i, wall in enumerate(("bottom", "top")):
        (uw, uwe), (nu0, nu0e), (T0, T0e) = w[(wall, "u_w")], w[(wall, "nu_0")], w[(wall, "T_0")]
        (tau, taue), (sig, sige) = w[(wall, "tau")], w[(wall, "sigma")]
        D, De = float(b.value[i]), float(b.err[i])
        base = _k(psi) * sig * math.sqrt(T0)
        c = D / ((1.0 - e) * base)
        ce = c * _rel((D, De), (sig, sige), (T0, 0.5 * T0e))
        c2 = D / (0.5 * (1.0 - e * e) * base)
        Sm = uw * sig / (tau * math.sqrt(T0))
        Se = abs(Sm) * _rel((uw, uwe), (sig, sige), (tau, taue), (T0, 0.5 * T0e))
        q = tau * uw - D
        qe = math.hypot(q and tau * uw * _rel((uw, uwe), (tau, taue)), De)
        rd = slip_readings(nu0, e, psi)
        qth = {(r, name): tau * Sr * (tau / sig) * math.sqrt(T0) - pref * (1.0 - e) * base
               for r, Sr in rd.items() for name, pref in (("pi/2", walls.SQRT_PI_2), ("2/pi", SQRT_2_PI))}
        rows.append(dict(run=run, wall=wall, e=e, psi=psi, nu0=nu0, T0=T0, tau=tau, sigma=sig, u_w=uw, u_we=uwe,
                         D=D, De=De, c=c, ce=ce, c2=c2, S=Sm, Se=Se, S_th=rd, q=q, qe=qe, q_th=qth,
                         Gamma=float(b.value[2]), closure=closure, frames=len(S),
                         window=window, cpu=float(st.get("cpu_seconds", math.nan))))
    return rows


def print_energy(rows: list[dict]) -> None:
    print("# per wall: D = wall-contact dissipation per area (dashpot power, time-averaged every "
          f"{EVERY} steps over the production window, +- block error);")
    print("# c = D/((1-e) k sigma T0^1/2) [printed sqrt(pi/2) = 1.2533, half-Maxwellian sqrt(2/pi) = 0.7979]; "
          "c' = the same with (1-e^2)/2;")
    print("# S = u_w sigma/(tau T0^1/2) [Richman sqrt(pi/2) h: printed / bounded / inner reading; corrected h e^(7.3-8.6e)];")
    print("# q = tau u_w - D (measured, > 0: the wall feeds fluctuation energy) against tau u_X - c (1-e) k sigma T0^1/2;")
    print("# closure = (D_bot + D_top + Gamma)/(tau_top V): 1 in a steady state")
    hdr = (f"{'run':34s} {'wall':6s} {'e':>5s} {'psi':>5s} {'nu0':>6s} {'T0':>9s} {'tau/sig':>7s} {'u_w':>14s} "
           f"{'D':>20s} {'c':>14s} {'c_':>6s} {'S':>13s} {'S_print':>7s} {'S_bnd':>6s} {'S_inner':>7s} {'S_corr':>7s} "
           f"{'q':>20s} {'q pr/pi2':>9s} {'q pr/2pi':>9s} {'q in/pi2':>9s} {'q in/2pi':>9s} {'closure':>13s}")
    print(hdr)
    for r in rows:
        th, qt = r["S_th"], r["q_th"]
        print(f"{r['run'].name[:34]:34s} {r['wall']:6s} {r['e']:5.2f} {r['psi']:5.3f} {r['nu0']:6.3f} {r['T0']:9.3e} "
              f"{r['tau'] / r['sigma']:7.4f} {r['u_w']:7.4f}+-{r['u_we']:5.4f} {r['D']:9.3e}+-{r['De']:8.2e} "
              f"{r['c']:6.3f}+-{r['ce']:5.3f} {r['c2']:6.3f} {r['S']:6.3f}+-{r['Se']:5.3f} {th['printed']:7.3f} "
              f"{th['bounded']:6.3f} {th['inner']:7.3f} {th['corrected']:7.3f} {r['q']:9.2e}+-{r['qe']:8.2e} "
              f"{qt[('printed', 'pi/2')]:9.2e} {qt[('printed', '2/pi')]:9.2e} {qt[('inner', 'pi/2')]:9.2e} "
              f"{qt[('inner', '2/pi')]:9.2e} {r['closure'][0]:6.3f}+-{r['closure'][1]:5.3f}")


def slip_rows(run: Path) -> list[dict]:
    """Slip ratio per wall of any finished run (no wallpower needed)."""
    sc, w = wall_inputs(run)
    e, psi = float(sc["e"]), float(sc["psi"])
    rows = []
    for wall in ("bottom", "top"):
        (uw, uwe), (nu0, _), (T0, T0e) = w[(wall, "u_w")], w[(wall, "nu_0")], w[(wall, "T_0")]
        (tau, taue), (sig, sige) = w[(wall, "tau")], w[(wall, "sigma")]
        Sm = uw * sig / (tau * math.sqrt(T0))
        Se = abs(Sm) * _rel((uw, uwe), (sig, sige), (tau, taue), (T0, 0.5 * T0e))
        rows.append(dict(run=run, wall=wall, e=e, psi=psi, nu0=nu0, T0=T0, u_w=uw, S=Sm, Se=Se,
                         S_th=slip_readings(nu0, e, psi)))
    return rows


def print_slip(rows: list[dict]) -> None:
    print("# S = u_w sigma/(tau T0^1/2) measured (nu0, T0, u_w: bulk profile extrapolated to the wall plane; tau, sigma:"
          " wall-force time series) against sqrt(pi/2) h of each reading of (6.16) and the corrected wall (6.29)")
    print(f"{'run':44s} {'wall':6s} {'e':>5s} {'psi':>5s} {'nu0':>6s} {'T0':>9s} {'u_w':>7s} {'S':>14s} "
          f"{'printed':>8s} {'bounded':>8s} {'inner':>8s} {'corrected':>9s} {'S/printed':>9s} {'S/inner':>8s}")
    for r in rows:
        th = r["S_th"]
        name = "/".join(r["run"].parts[-3:-1]) if r["run"].name == "run" else r["run"].name
        print(f"{name[-44:]:44s} {r['wall']:6s} {r['e']:5.2f} {r['psi']:5.3f} {r['nu0']:6.3f} {r['T0']:9.3e} "
              f"{r['u_w']:7.4f} {r['S']:7.3f}+-{r['Se']:5.3f} {th['printed']:8.3f} {th['bounded']:8.3f} "
              f"{th['inner']:8.3f} {th['corrected']:9.3f} {r['S'] / th['printed']:9.3f} {r['S'] / th['inner']:8.3f}")


def print_prefactor_fit(rows: list[dict]) -> None:
    """Per psi: the weighted mean c over walls and cases, its chi^2/dof (one constant prefactor?), and per e."""
    print("# dissipation prefactor c per psi (weighted mean over walls and cases; chi2/dof tests one constant c)")
    for psi in sorted({r["psi"] for r in rows}):
        rr = [r for r in rows if r["psi"] == psi]
        c, w = np.array([r["c"] for r in rr]), np.array([r["ce"] for r in rr]) ** -2.0
        m = float((c * w).sum() / w.sum())
        chi = float(((c - m) ** 2 * w).sum() / max(len(c) - 1, 1))
        per_e = ", ".join(f"e = {e:g}: {np.mean([r['c'] for r in rr if r['e'] == e]):.3f}"
                          for e in sorted({r['e'] for r in rr}))
        print(f"#   psi = {psi:.4f}: c = {m:.3f} +- {w.sum() ** -0.5:.3f} (chi2/dof {chi:.1f}, {len(c)} walls); {per_e}")


def plot_energy(rows: list[dict], slip_runs, path: Path) -> None:
    """c against e (both psi) with the two candidate prefactors; S/S_printed against e (also slip-only runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks._figures import save_figure

    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    mk = {round(math.pi / 5, 4): ("o", "pi/5"), round(math.pi / 3, 4): ("s", "pi/3")}
    for r in rows:
        m, lab = mk.get(round(r["psi"], 4), ("x", f"{r['psi']:.3f}"))
        axs[0].errorbar(r["e"], r["c"], r["ce"], fmt=m, color="C0" if lab == "pi/5" else "C3", ms=5)
    for v, name in ((walls.SQRT_PI_2, "sqrt(pi/2) (printed)"), (SQRT_2_PI, "sqrt(2/pi)")):
        axs[0].axhline(v, ls="--", color="k" if "printed" in name else "0.5", lw=1, label=name)
    axs[0].plot([], [], "o", color="C0", label="DEM, pi/5 (H = 8)")
    axs[0].plot([], [], "s", color="C3", label="DEM, pi/3 (H = 8)")
    axs[0].set_xlabel("e")
    axs[0].set_ylabel("c = D / ((1-e) k(psi) sigma T0^1/2)")
    axs[0].legend(fontsize=7)
    srows = rows + [r for run in slip_runs for r in slip_rows(Path(run))]
    for r in srows:
        m, lab = mk.get(round(r["psi"], 4), ("x", ""))
        if math.isfinite(r["S_th"]["printed"]):
            axs[1].errorbar(r["e"], r["S"] / r["S_th"]["printed"], r["Se"] / r["S_th"]["printed"], fmt=m,
                            color="C0" if lab == "pi/5" else "C3", ms=5, alpha=0.8)
    ee = np.linspace(0.65, 1.0, 50)
    a, b = walls.THESIS_SLIP_FIT["slip_a"], walls.THESIS_SLIP_FIT["slip_b"]
    axs[1].plot(ee, np.exp(a - b * ee) / walls.SQRT_PI_2, "k:", label="corrected (6.29) / Richman printed")
    axs[1].axhline(1.0, color="k", lw=1, ls="--", label="Richman, printed (6.16)")
    axs[1].axhline(float(np.mean([r["S_th"]["inner"] / r["S_th"]["printed"] for r in rows])), color="0.5", lw=1,
                   ls="--", label="Richman, inner reading")
    axs[1].set_xlabel("e")
    axs[1].set_ylabel("S / (sqrt(pi/2) h_printed)")
    axs[1].legend(fontsize=7)
    save_figure(fig, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cmd", choices=["run", "table", "slip"])
    ap.add_argument("items", nargs="+")
    ap.add_argument("-o", "--outdir", default="/work/scratch/s2-physics/wall_energy")
    ap.add_argument("--plot", type=Path, help="table: figure of c and S against e (png)")
    ap.add_argument("--slip-runs", nargs="*", default=[], help="table --plot: more finished runs for the slip panel")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        out = Path(a.outdir)
        out.mkdir(parents=True, exist_ok=True)
        for spec in a.items:
            run_case(parse_case(spec), out)
    elif a.cmd == "table":
        rows = [r for run in a.items for r in energy_rows(Path(run))]
        print_energy(rows)
        print_prefactor_fit(rows)
        if a.plot:
            plot_energy(rows, a.slip_runs, a.plot)
    else:
        print_slip([r for run in a.items for r in slip_rows(Path(run))])


if __name__ == "__main__":
    main()
