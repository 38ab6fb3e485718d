"""DEM protocol: CPU to a certified steady profile (+ production) against its error, one axis at a time.

    python benchmarks/dem_protocol.py run   CASE [CASE ...]  [-o DIR]     # run (or resume) cases, one at a time
    python benchmarks/dem_protocol.py front -o DIR --base RUN --reference RUN --variants "RUN=label;..." [--settle R --front-production P --plot F]
    python benchmarks/dem_protocol.py combined FRONT.json [...] [--plot F]   # the fronts saved by 'front --save', one table
    python benchmarks/dem_protocol.py restitution    # two-body collisions per step (restitution recalibrated per t_c/dt)
    python benchmarks/dem_protocol.py table [-o DIR] [--reference NAME --equal-window A0,A1 [--plot F]] [--production 50] [--window 250] [--late 500]

A CASE is ``key=value`` pairs joined by commas, e.g. ``scene=pi5,e=0.9,init=theory,wall=corrected,fr=0.04,nc=50,
T=1000,seed=1``; keys: ``scene`` (``pi5``, ``pi3``: the thesis scene, N = 3132, H = 18, box 20 x 10, psi = pi/5 or
pi/3; ``pi5r``, ``pi3r``: the same gap and psi in a 10 x 5 box at the full scene's realized nu_bar), ``e``, ``init`` (``linear``, ``theory``, ``rest``), ``wall`` (theory wall model of the start and of the
stiffness choice: ``richman``, ``corrected``, ``neutral``), ``fr`` (fr_tol), ``kn`` (a fixed k_n: the hard
reference is ``kn=2e5``), ``nc`` (t_c/dt; restitution recalibrated for each step by ``lammps_inputs.contact``),
``T`` (run length in d/V), ``seed``; ``init=cont:RUN`` starts from the last dump of the finished run ``RUN``
(a directory name under the output folder; same scene and seed, another e: continuation in e);
``extend=RUN,T=...`` runs a copy of the finished run ``RUN`` on to ``T``; ``tag`` (optional) is appended to the
initial-state part of the name (two continuations of one e from different runs).  The axes of the issue: the stiffness ladder (``fr`` 0.005 ... 0.08 and the
``k_n/sigma`` floor, ``fr=0.5``), the step (``nc`` 50, 30, 20, 15), the initial state (``init``/``wall``).

Every case runs with a FIXED length ``T`` (``steady_check`` false, no dumps but two at the end): the protocol is
replayed on its time series afterwards (``lammps_inputs.steady.first_steady``), which gives from ONE run the
time the equivalence test first certifies steady (t_s), the protocol's production profile over
[t_s, t_s + production] and, when the run is long enough, the late window (last ``--late`` d/V) to compare it
with.  Runs are resumable (the runner's chunked restarts): kill and rerun the same command.

``table`` prints per case: k_n, dt, CPU s per d/V, t_s, CPU to t_s + production, the profile's chi^2/slice against
the reference case (nu, u, T), the relative errors of T_mean, tau/sigma and the wall slip u_w, and, for long
runs, the z of the protocol profile against the run's own late window.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from lammps_inputs import runner, scene

SCENES = {"pi5": {"psi": math.pi / 5, "N": 3132}, "pi3": {"psi": math.pi / 3, "N": 3132},
          "pi5r": {"psi": math.pi / 5, "Lx": 10.0, "Lz": 5.0},   # reduced box, the full scene's realized nu_bar
          "pi3r": {"psi": math.pi / 3, "Lx": 10.0, "Lz": 5.0}}
DEFAULTS = {"scene": "pi5", "e": "0.9", "init": "linear", "wall": "richman", "fr": "0.01", "kn": "", "nc": "50",
            "T": "800", "seed": "1", "extend": "", "tag": ""}


def parse_key_values(spec: str, defaults: dict) -> dict:
    """``key=value,...`` -> ``defaults`` updated with the given values; an unknown key is an error naming it."""
    c = dict(defaults)
    for part in filter(None, spec.split(",")):
        k, _, v = part.partition("=")
        if k not in defaults:
            raise ValueError(f"case key {k!r} unknown (allowed: {sorted(defaults)})")
        c[k] = v
    return c


def parse_case(spec: str) -> dict:
    """``key=value,...`` -> the full case (defaults filled in); an unknown key is an error naming it."""
    c = parse_key_values(spec, DEFAULTS)
    if c["scene"] not in SCENES:
        raise ValueError(f"case key 'scene' = {c['scene']!r}: allowed {sorted(SCENES)}")
    return c


def case_name(c: dict) -> str:
    stiff = f"kn{float(c['kn']):g}" if c["kn"] else f"fr{float(c['fr']):g}"
    init = c["init"] + (f"-{c['wall']}" if c["init"] == "theory" else "")
    if c["init"].startswith("cont:"):
        init = "cont-e" + c["init"][5:].split("_e")[1].split("_")[0]
    tag = f"-{c['tag']}" if c["tag"] else ""
    return f"{c['scene']}_e{float(c['e']):g}_{init}{tag}_{stiff}_nc{float(c['nc']):g}_T{float(c['T']):g}_s{c['seed']}"


def scene_geometry(name: str) -> dict:
    """psi, box and N or nu_bar of a named scene (a reduced box keeps the full scene's realized nu_bar)."""
    from benchmarks._scenes import density

    g = {"Lx": 20.0, "Lz": 10.0, **SCENES[name]}
    if "N" not in g:
        g.update(density(g["psi"], g["Lx"] * g["Lz"] / 200.0))
    return g


def scene_params(c: dict) -> dict:
    T = float(c["T"])
    return dict(e=float(c["e"]), H=18.0, **scene_geometry(c["scene"]),
                init="linear" if c["init"].startswith("cont:") else c["init"],
                theory_wall=c["wall"], seed=int(c["seed"]), kn=float(c["kn"]) if c["kn"] else None,
                fr_tol=float(c["fr"]), nc=float(c["nc"]), t_max=T, t_production=10.0, steady_window=100.0,
                steady_check=False, production_samples=2, chunk_time=50.0)


def continue_from(prev: Path, d: Path):
    """Continuation in e: replace the positions and velocities of every atom in ``d/data.couette`` (a linear start of
    the same scene and seed: same atoms, box and glued lattice) by the last production dump of the finished run
    ``prev`` (the top glued layer where the top wall had moved it; the deck moves it on from there)."""
    import gzip

    import numpy as np

    last = max((prev / "dump").glob("atoms.*.gz"), key=lambda f: int(f.name.split(".")[1]))
    with gzip.open(last, "rt") as fh:
        lines = fh.read().splitlines()
    cols = lines[8].split()[2:]
    a = np.array([r.split() for r in lines[9:]], dtype=float)
    a = a[np.argsort(a[:, cols.index("id")])]
    pos = {int(r[0]): r for r in a}
    txt = (d / "data.couette").read_text().splitlines()
    ia, iv = txt.index("Atoms # sphere"), txt.index("Velocities")
    ix, iy, iz = (cols.index(k) for k in "xyz")
    jx, jy, jz = (cols.index(k) for k in ("vx", "vy", "vz"))
    for i in range(ia + 2, iv - 1):
        f = txt[i].split()
        r = pos[int(f[0])]
        txt[i] = " ".join(f[:4] + [f"{r[ix]:.17g}", f"{r[iy]:.17g}", f"{r[iz]:.17g}"])
    for i in range(iv + 2, len(txt)):
        f = txt[i].split()
        if f:
            r = pos[int(f[0])]
            txt[i] = f"{f[0]} {r[jx]:.17g} {r[jy]:.17g} {r[jz]:.17g} 0 0 0"
    (d / "data.couette").write_text("\n".join(txt) + "\n")
    (d / "continued_from.txt").write_text(f"{prev}\n{last.name}\n")


def extend_run(src: Path, d: Path, T: float) -> dict:
    """A copy of the finished run ``src`` run on to ``T`` (its chunks kept: the same trajectory, longer): the run
    control's t_max raised and the transient reopened (``lammps_inputs.runcontrol``)."""
    import shutil

    if not d.exists():
        shutil.copytree(src, d, ignore=shutil.ignore_patterns("runner.log"))
        st = json.loads((d / "run.json").read_text())
        p = st.get("control") or {k: json.loads((d / "scene.json").read_text())["params"].get(k)
                                   for k in ("t_max", "t_production", "steady_window", "steady_tol", "dump_every")}
        st["control"] = p
        (d / "run.json").write_text(json.dumps(st))
    ctrl = json.loads((d / "run.json").read_text())["control"]
    return {"t_max": T, "steady_window": float(ctrl["steady_window"]) * (1 - 1e-9)}   # a criterion change reopens


def run_case(c: dict, out: Path) -> dict:
    d = out / case_name(c)
    control = None
    if c["extend"]:                            # run a finished run of this benchmark on to T
        d = out / (c["extend"] + f"_to{float(c['T']):g}")
        control = extend_run(out / c["extend"], d, float(c["T"]))
    if not (d / "scene.json").exists():
        if c["init"].startswith("cont:"):      # continuation from a finished run of this benchmark
            prev = out / c["init"][5:]
            if not (prev / "run.json").exists() or not json.loads((prev / "run.json").read_text()).get("finished"):
                raise ValueError(f"case key 'init' = {c['init']!r}: {prev} is not a finished run")
            scene.make_scene(dict(scene_params(c), init="linear"), d)
            continue_from(prev, d)
        else:
            scene.make_scene(scene_params(c), d)
    with open(d / "runner.log", "a") as logf:
        t0 = time.perf_counter()
        st = runner.run(d, log=lambda m: (logf.write(m + "\n"), logf.flush()), control=control)
    print(f"{d.name}: {st['status']}, {st['step']} steps, LAMMPS cpu {st['cpu_seconds']:.0f} s "
          f"(this call {time.perf_counter() - t0:.0f} s wall)", flush=True)
    return st


def restitution_per_step(e_values=(0.9, 0.8, 0.7), ncs=(50, 30, 20, 15), kn=935.6):
    """The step axis's restitution: real LAMMPS two-body collisions (benchmarks._collisions, the experiments of tests/test_restitution.py, 12
    onset phases per kind) with the dashpots recalibrated for each t_c/dt, and without the calibration."""
    from benchmarks._collisions import restitution_experiments as _run_collisions

    from lammps_inputs.contact import contact_model

    print(f"# restitution per step (k_n = {kn:g}; scale-free in k_n): phase-averaged e (12 phases) per collision kind, "
          f"calibrated / uncalibrated dashpot, and the phase scatter (sd) of the calibrated one")
    print("| e | t_c/dt | flow-flow | flow-glued still | flow-glued moving | flow-flat wall | phase sd |")
    print("|---|---|---|---|---|---|---|")
    for e in e_values:
        for nc in ncs:
            m, _ = _run_collisions(contact_model(e, kn=kn, nc=nc))
            r, _ = _run_collisions(contact_model(e, kn=kn, nc=nc, calibrate=False))
            cells = [f"{m[k].mean():.5f} / {r[k].mean():.5f}" for k in ("flow", "glued", "glued_moving", "wall")]
            print(f"| {e:g} | {nc:g} | " + " | ".join(cells) + f" | {max(v.std() for v in m.values()):.4f} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cmd", choices=["run", "table", "front", "combined", "restitution"])
    ap.add_argument("cases", nargs="*")
    ap.add_argument("-o", "--outdir", default="/work/scratch/protocol/runs")
    ap.add_argument("--reference", default=None)
    ap.add_argument("--production", type=float, default=50.0)
    ap.add_argument("--window", type=float, default=250.0)
    ap.add_argument("--late", type=float, default=500.0)
    ap.add_argument("--plot", default=None)
    ap.add_argument("--equal-window", default=None, help="a0,a1: every run against --reference on t = [a0, a1]")
    ap.add_argument("--pairs", default=None, help="RUN:a0:a1=RUN:a0:a1;...: windows of two runs compared")
    ap.add_argument("--trace", action="store_true", help="the slow mode per 100 d/V of every run")
    ap.add_argument("--validate-only", action="store_true", help="only the validation of the steady test (both tests)")
    ap.add_argument("--base", default=None, help="front: the run every variant was continued from")
    ap.add_argument("--variants", default="", help="front: RUN[@t0]=label;... (the first: today's default, continued; @t0: switched at t = t0)")
    ap.add_argument("--settle", type=float, default=50.0, help="front: re-relaxation R after the switch (d/V)")
    ap.add_argument("--front-production", type=float, default=350.0, help="front: production P after R (d/V)")
    ap.add_argument("--tau-from", default="500,1000", help="front: the base's stationary window for tau_int")
    ap.add_argument("--t-steady", type=float, default=2475.0,
                    help="front: first certification of the default protocol (long e = 0.9 run, d/V)")
    ap.add_argument("--reference-label", default="reference k_n = 2e5, t_c/50",
                    help="front: the reference's label (another run than the hard reference: say which)")
    ap.add_argument("--save", default=None, help="front: write its summary rows (JSON) for 'combined'")
    ap.add_argument("--group", default="", help="front: the scene / seed label of this front (seeds as '/s2')")
    a = ap.parse_args(argv)
    out = Path(a.outdir)
    out.mkdir(parents=True, exist_ok=True)
    if a.cmd == "run":
        for spec in a.cases:
            run_case(parse_case(spec), out)
    elif a.cmd == "front":
        from benchmarks import _protocol_front

        var = [v.split("=", 1) for v in filter(None, a.variants.split(";"))]
        labels = {k.partition("@")[0]: v for k, v in var} | {a.reference: a.reference_label}
        _protocol_front.front(out, a.base, a.reference, [v[0] for v in var], a.settle, a.front_production,
                              tuple(float(x) for x in a.tau_from.split(",")), a.t_steady, a.production,
                              default=var[0][0] if var else None, plot=a.plot, labels=labels, save=a.save,
                              group=a.group)
    elif a.cmd == "combined":
        from benchmarks import _protocol_front

        _protocol_front.combined(a.cases, plot=a.plot)
    elif a.cmd == "restitution":
        restitution_per_step()
    else:
        from benchmarks import _protocol_table

        _protocol_table.main(out, a)


if __name__ == "__main__":
    main()
