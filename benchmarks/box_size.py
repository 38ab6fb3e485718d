"""Box-size check: are the default workflow's narrow-box profiles those of the thesis's 20 x 10 box?

    ./run python benchmarks/box_size.py [--e 0.8 --psi pi/5] [--t-production 400] [--t-max 1200]
        [--scale 1.0] [--slices 20] [--max-pull 3.5] [--p-chi2 0.01] [-o results/bench_box_size]
        [--table benchmarks/results/box_size.txt]

config.yaml runs H = 18, nu_bar = 0.45 in a 10 x 5 box (Lx x Lz, fitted to the lattice) instead of the thesis's
20 x 10. This runs ONE case of config.yaml (e, psi, H, nu_bar, init, seed and every dem key taken from
config.yaml merged over the schema defaults, exactly as the Snakefile builds case.json via lammps_inputs/cases.py)
twice, in the narrow box and in the thesis box, both at the same nu_bar, with the project's command lines
(docs/CONTRACTS.md): ``python -m lammps_inputs scene`` / ``run --ranks 1 --threads 1`` (steady detection, then
the production window; the two runs go in parallel), ``python -m granpost profile --slices S``.
``--t-production``/``--t-max`` override the config's values (quicker checks; the output says so);
``--scale s`` multiplies both boxes' Lx, Lz by s. Run folders: ``<outdir>/{narrow,thesis}_s<scale>``; a changed
case (any option) removes the old folder, so use another ``-o`` for another seed or production length.

Printed (and written to ``--table``): per field (nu, u, T, sigma_yy, sigma_xy) the pulls
z_i = (narrow_i - thesis_i)/sqrt(e_narrow_i^2 + e_thesis_i^2) over the slices: max |z|, chi2/dof = sum z^2 / n;
the scalars (u_w, tau/sigma, T_0, nu_0, ...) side by side with their errors and pull; per case N, realized
box, k_n, status, steady/production windows, LAMMPS CPU seconds and atom-steps/s.
Verdict: "agree within errors" when every field has chi2/dof below the (1 - p_chi2) quantile of chi2(n)/n
and max |z| < max_pull, and every scalar |z| < max_pull. Caveat printed with it: neighbouring slices are
correlated through the coarse-graining kernel and the block errors are themselves estimates, so chi2/dof is
only approximately chi2(n)/n distributed.

``--replica DIR`` (DIR = the ``-o`` of a finished call with another ``--seed``) adds that seed's box comparison
and the same-box comparisons seed A vs seed B (narrow vs narrow, thesis vs thesis): these calibrate the errors
(if same-box replicas fail the same criteria, the errors underestimate the run-to-run scatter and the box test
is inconclusive; the OVERALL line says which). Measured result: benchmarks/results/box_size.txt, from
``--table benchmarks/results/box_size.txt --replica results/bench_box_size_seed2`` after
``--seed 2 -o results/bench_box_size_seed2``.
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402

from lammps_inputs import cases as wf_cases  # noqa: E402  (lammps_inputs/cases.py: config -> case.json, as the Snakefile does)
from benchmarks.dem_cost import granpost_profile  # noqa: E402

FIELDS = ("nu", "u", "T", "sigma_yy", "sigma_xy")
SCALARS = ("u_w", "u_slip_bottom", "u_slip_top", "tau_over_sigma", "sigma", "tau", "T_0", "nu_0", "T_mean",
           "nu_mean")
BOXES = {"narrow": None, "thesis": (20.0, 10.0)}   # narrow: config.yaml's Lx, Lz


def config_case(a) -> tuple[dict, dict]:
    """The case's parameters exactly as the Snakefile writes case.json (config.yaml over the schema defaults)."""
    import yaml

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["e"] = [a.e]
    cfg["psi"] = [a.psi]
    cfg["scene"]["seeds"] = [a.seed]
    wf_cases.validate_config(cfg)
    if a.t_production is not None:
        cfg["dem"]["t_production"] = a.t_production
    if a.t_max is not None:
        cfg["dem"]["t_max"] = a.t_max
    if a.slices is not None:
        cfg["cg"]["slices"] = a.slices
    wf_cases._cross_checks(cfg)
    (params,) = wf_cases.cases(cfg).values()
    params.update(wf_cases.run_control(cfg), ranks=1, threads=1)   # recorded in scene.json (no --control)
    return cfg, params


def prepare(d: Path, params: dict) -> None:
    """case.json + scene; a changed case.json removes the old run folder (no stale checkpoint is resumed)."""
    case = d / "case.json"
    if case.exists() and json.loads(case.read_text()) != json.loads(json.dumps(params, sort_keys=True)):
        shutil.rmtree(d)
    if not (d / "run" / "scene.json").exists():
        wf_cases.write_case_json(params, case)
        r = subprocess.run([sys.executable, "-m", "lammps_inputs", "scene", "--params", str(case), "-o",
                            str(d / "run")], cwd=ROOT, capture_output=True, text=True)
        (d / "scene.log").write_text(r.stdout + r.stderr)
        if r.returncode != 0:
            raise RuntimeError(f"scene failed for {d}:\n{r.stderr[-3000:]}")


def run_all(dirs: dict[str, Path]) -> dict[str, dict]:
    """Run (or resume) the runs in parallel, ranks = threads = 1 each; returns each run.json."""
    procs = {}
    for lab, d in dirs.items():
        st = d / "run" / "run.json"
        if st.exists() and json.loads(st.read_text()).get("finished"):
            continue
        log = open(d / "runner.log", "a")
        procs[lab] = (subprocess.Popen([sys.executable, "-m", "lammps_inputs", "run", str(d / "run"), "--ranks", "1",
                                        "--threads", "1"], cwd=ROOT, stdout=log, stderr=subprocess.STDOUT), log)
        print(f"[box_size] {lab}: LAMMPS started (pid {procs[lab][0].pid}, log {d / 'runner.log'})", flush=True)
    for lab, (p, log) in procs.items():
        rc = p.wait()
        log.close()
        if rc != 0:
            raise RuntimeError(f"runner failed for {lab} (exit {rc}), see {dirs[lab] / 'runner.log'}")
    return {lab: json.loads((d / "run" / "run.json").read_text()) for lab, d in dirs.items()}


def pulls(A, B, k):
    va, ea = np.asarray(A.fields[k], float), np.asarray(A.errors.get(k, np.full_like(A.fields[k], np.nan)), float)
    vb, eb = np.asarray(B.fields[k], float), np.asarray(B.errors.get(k, np.full_like(B.fields[k], np.nan)), float)
    z = (va - vb) / np.sqrt(ea ** 2 + eb ** 2)
    return z[np.isfinite(z)], np.nanmax(np.abs(va - vb))


def header(a, cfg, cfg0, base) -> list[str]:
    dem = cfg["dem"]
    L = [f"Box-size benchmark (benchmarks/box_size.py), {time.strftime('%Y-%m-%d %H:%M %Z')}",
         f"case: e = {base['e']:g}, psi = {a.psi} ({base['psi']:.5g} rad), H = {base['H']:g}, nu_bar = {base['nu_bar']}, "
         f"init = {base['init']}, wall = {base['wall']}, seed = {base['seed']}; dem keys from config.yaml over the schema "
         f"defaults: kn = {dem['kn']}, fr_tol = {dem['fr_tol']}, kn/sigma >= {dem['kn_over_sigma_min']:g}, nc = {dem['nc']}, "
         f"steady_window = {dem['steady_window']:g}, steady_tol = {dem['steady_tol']:g}, t_max = {dem['t_max']:g}, "
         f"t_production = {dem['t_production']:g}, dump_every = {dem['dump_every']}; ranks = threads = 1; "
         f"granpost --slices {base['slices']}; box scale {a.scale:g}"]
    for k in ("t_production", "t_max"):
        if dem[k] != cfg0["dem"][k]:
            L.append(f"NOTE: {k} = {dem[k]:g} d/V, not config.yaml's {cfg0['dem'][k]:g} d/V (shortened for the time "
                     f"budget of this machine); errors are correspondingly larger than in a default workflow run.")
    if a.scale != 1.0:
        L.append(f"NOTE: both boxes scaled by {a.scale:g} (quick check, not the configured boxes).")
    return L


def runs_table(rows) -> list[str]:
    """rows: (label, requested (Lx, Lz), scene.json, run.json, granpost CPU s or None)."""
    L = ["| run | requested Lx x Lz | realized Lx x Lz | N flowing | nu_bar | k_n | dt | status | steady window | "
         "production | LAMMPS CPU s | LAMMPS wall s | atom-steps/s | granpost CPU s |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for lab, req, sc, st, pc in rows:
        w = [float("nan") if v is None else v for v in (st.get("steady_window") or [None, None])]
        prd = {k: (float("nan") if v is None else v) for k, v in (st.get("production") or {}).items()}
        L.append(f"| {lab} | {req[0]:g} x {req[1]:g} | {sc['Lx']:.4g} x {sc['Lz']:.4g} | {sc['N']} | "
                 f"{sc['nu_bar']:.4f} | {sc['kn']:.4g} | {sc['dt']:.4g} | {st['status']} | {w[0]:.0f}..{w[1]:.0f} | "
                 f"{prd.get('t0', float('nan')):.0f}..{prd.get('t1', float('nan')):.0f} | {st['cpu_seconds']:.0f} | "
                 f"{st['wall_seconds']:.0f} | {st['atom_steps_per_s']:.3g} | {'-' if pc is None else f'{pc:.0f}'} |")
    return L


def compare(a, A, B, la: str, lb: str) -> tuple[list[str], bool, list[str], dict]:
    """Field and scalar pulls of profile A (label la) against B (lb); returns lines, ok, failed names, chi2/dof."""
    from scipy import stats

    if not np.allclose(A.fields["y"], B.fields["y"]):
        raise RuntimeError("the two profiles have different slice centres")
    L = [f"Profiles, {len(A.fields['y'])} slices: pulls z = ({la} - {lb})/sqrt(e_{la}^2 + e_{lb}^2)",
         "| field | n | max abs diff | max abs z | mean z | chi2/dof | chi2/dof limit (p = %g) | ok |" % a.p_chi2,
         "|---|---|---|---|---|---|---|---|"]
    ok_all, fails, chi = True, [], {}
    for k in FIELDS:
        z, dmax = pulls(A, B, k)
        n = len(z)
        c = float(np.sum(z ** 2) / n) if n else float("nan")
        lim = float(stats.chi2.ppf(1 - a.p_chi2, n) / n) if n else float("nan")
        ok = n > 0 and c < lim and float(np.max(np.abs(z))) < a.max_pull
        ok_all &= ok
        chi[k] = c
        if not ok:
            fails.append(k)
        L.append(f"| {k} | {n} | {dmax:.3g} | {np.max(np.abs(z)) if n else float('nan'):.2f} | "
                 f"{np.mean(z) if n else float('nan'):+.2f} | {c:.2f} | {lim:.2f} | {'yes' if ok else 'NO'} |")
    L += ["", "Scalars (granpost /scalars, +- block errors)", f"| scalar | {la} | {lb} | z | ok |", "|---|---|---|---|---|"]
    for k in SCALARS:
        va, vb = A.scalars.get(k), B.scalars.get(k)
        if va is None or vb is None:
            continue
        ea, eb = A.scalars.get(k + "_err", float("nan")), B.scalars.get(k + "_err", float("nan"))
        e = math.hypot(ea, eb)
        z = (va - vb) / e if math.isfinite(e) and e > 0 else float("nan")
        tested = k in ("u_w", "tau_over_sigma", "T_0", "nu_0")
        ok = (abs(z) < a.max_pull) if math.isfinite(z) else False
        if tested:
            ok_all &= ok
            if not ok:
                fails.append(k)
        L.append(f"| {k} | {va:.5g} +- {ea:.2g} | {vb:.5g} +- {eb:.2g} | {z:+.2f} | "
                 f"{('yes' if ok else 'NO') if tested else '(not tested)'} |")
    L.append("(nu_mean, T_mean, sigma, tau and the per-wall slips are shown, not tested: nu_mean is set by N over each "
             "realized box volume after the lattice fit, so its pull measures the realization, not the flow)")
    return L, ok_all, fails, chi


def criteria_line(a) -> str:
    return (f"criteria: every field chi2/dof < chi2_(1-{a.p_chi2:g})(n)/n and max|z| < {a.max_pull:g}; scalars u_w, "
            f"tau_over_sigma, T_0, nu_0 |z| < {a.max_pull:g}. Caveat: neighbouring slices are correlated by the kernel "
            f"and the errors are block estimates, so chi2/dof is only approximately chi2(n)/n distributed.")


def box_verdict(ok, fails, scenes, runs, tag="") -> str:
    steady = all(st["status"] == "steady" for st in runs.values())
    n, t = scenes["narrow"], scenes["thesis"]
    if ok:
        return (f"VERDICT{tag}: the narrow box ({n['Lx']:.4g} x {n['Lz']:.4g}) and the thesis box ({t['Lx']:.4g} x "
                f"{t['Lz']:.4g}) profiles AGREE within their errors{'' if steady else ' (but not all runs steady)'}.")
    return (f"VERDICT{tag}: the narrow box and the thesis box profiles DO NOT agree within their errors (failed: "
            f"{', '.join(fails)}){'' if steady else ' (not all runs steady)'}.")


def build_table(a, cfg, cfg0, base, params, scenes, runs, profs, post_cpu) -> tuple[str, bool]:
    """The printed table and the verdict (True: agree within errors)."""
    L = header(a, cfg, cfg0, base) + [""]
    L += runs_table([(lab, (params[lab]["Lx"], params[lab]["Lz"]), scenes[lab], runs[lab], post_cpu.get(lab))
                     for lab in scenes])
    lines, ok, fails, _ = compare(a, profs["narrow"], profs["thesis"], "narrow", "thesis")
    L += [""] + lines + ["", criteria_line(a)]
    if not all(st["status"] == "steady" for st in runs.values()):
        L.append("NOTE: not every run met the steady criterion (see status): the comparison is of labelled not_steady data.")
    L.append(box_verdict(ok, fails, scenes, runs))
    return "\n".join(L) + "\n", ok


def replica_section(a, params, scenes, runs, profs, rep_dir: Path, ok_box: bool) -> str:
    """Same comparison for a replica (another seed, same boxes, finished by an earlier call with -o rep_dir), and
    the same-box replica differences, which calibrate the errors the box test relies on."""
    rdirs = {lab: rep_dir / f"{lab}_s{a.scale:g}" / "run" for lab in BOXES}
    rc = {lab: json.loads((d.parent / "case.json").read_text()) for lab, d in rdirs.items()}
    for lab in BOXES:
        mine = {k: v for k, v in params[lab].items() if k not in ("seed", "case")}
        theirs = {k: v for k, v in rc[lab].items() if k not in ("seed", "case")}
        if json.loads(json.dumps(mine)) != theirs:
            raise RuntimeError(f"--replica {rep_dir}: {lab} case differs from this one in more than the seed")
        if not json.loads((rdirs[lab] / "run.json").read_text()).get("finished"):
            raise RuntimeError(f"--replica {rep_dir}: the {lab} run is not finished (run it first with -o {rep_dir})")
    from theory.profiles import read_profile

    rs = {lab: json.loads((d / "scene.json").read_text()) for lab, d in rdirs.items()}
    rr = {lab: json.loads((d / "run.json").read_text()) for lab, d in rdirs.items()}
    rp = {lab: read_profile(d / "profiles.h5") for lab, d in rdirs.items()}
    s1, s2 = params["narrow"]["seed"], rc["narrow"]["seed"]
    L = ["", f"=== Replica: seed {s2} (run folder {rep_dir}), same boxes and settings ===", ""]
    L += runs_table([(f"{lab} seed {s2}", (params[lab]["Lx"], params[lab]["Lz"]), rs[lab], rr[lab], None)
                     for lab in BOXES])
    lines, ok2, fails2, chi_box2 = compare(a, rp["narrow"], rp["thesis"], "narrow", "thesis")
    L += [""] + lines + ["", box_verdict(ok2, fails2, rs, rr, tag=f" (seed {s2})")]
    chi_rep, ok_rep = {}, {}
    for lab in BOXES:
        lines, okr, failr, chi_rep[lab] = compare(a, profs[lab], rp[lab], f"{lab}_seed{s1}", f"{lab}_seed{s2}")
        ok_rep[lab] = okr
        L += ["", f"=== Error calibration: {lab} box, seed {s1} against seed {s2} (same box: any failure is run-to-run "
                  f"scatter beyond the stated errors) ===", ""] + lines
        L.append(f"REPLICA {lab}: seeds {s1} and {s2} {'agree' if okr else 'DO NOT agree'} within their errors"
                 f"{'' if okr else ' (failed: ' + ', '.join(failr) + ')'}.")
    _, _, _, chi_box1 = compare(a, profs["narrow"], profs["thesis"], "narrow", "thesis")
    L += ["", "chi2/dof summary | " + " | ".join(FIELDS) + " |", "|---|" + "---|" * len(FIELDS)]
    for name, c in ((f"narrow vs thesis, seed {s1}", chi_box1), (f"narrow vs thesis, seed {s2}", chi_box2),
                    (f"narrow seed {s1} vs seed {s2}", chi_rep["narrow"]), (f"thesis seed {s1} vs seed {s2}", chi_rep["thesis"])):
        L.append(f"| {name} | " + " | ".join(f"{c[k]:.2f}" for k in FIELDS) + " |")
    if all(ok_rep.values()):
        overall = ("the errors pass the replica calibration, so the box verdicts above stand: "
                   + ("AGREE" if ok_box and ok2 else "the boxes DIFFER"))
    else:
        overall = ("INCONCLUSIVE: same-box replicas already fail the criteria, i.e. the block errors of granpost "
                   "underestimate the run-to-run scatter of these 400 d/V runs; the box comparison can neither show "
                   "the profiles unchanged nor show a box effect with these errors. Compare the box chi2/dof with "
                   "the replica chi2/dof in the summary above")
    L.append(f"OVERALL (box test with error calibration): {overall}.")
    return "\n".join(L) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--e", type=float, default=0.8)
    ap.add_argument("--psi", default="pi/5")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--t-production", type=float, default=None, help="d/V (default: config.yaml's)")
    ap.add_argument("--t-max", type=float, default=None, help="d/V (default: config.yaml's)")
    ap.add_argument("--slices", type=int, default=None, help="granpost slices (default: config cg.slices = 20)")
    ap.add_argument("--scale", type=float, default=1.0, help="multiply both boxes' Lx, Lz (quick checks)")
    ap.add_argument("--max-pull", type=float, default=3.5)
    ap.add_argument("--p-chi2", type=float, default=0.01)
    ap.add_argument("-o", "--outdir", default="results/bench_box_size")
    ap.add_argument("--replica", default=None,
                    help="outdir of a finished call with another --seed (same other options): also compare its boxes "
                         "and the same-box replicas (error calibration)")
    ap.add_argument("--table", default=None, help="also write the table here (e.g. benchmarks/results/box_size.txt)")
    a = ap.parse_args(argv)
    cfg, base = config_case(a)
    cfg0, _ = config_case(argparse.Namespace(**{**vars(a), "t_production": None, "t_max": None, "slices": None}))
    out = (ROOT / a.outdir) if not Path(a.outdir).is_absolute() else Path(a.outdir)
    boxes = {lab: (base["Lx"], base["Lz"]) if b is None else b for lab, b in BOXES.items()}
    dirs, params = {}, {}
    for lab, (Lx, Lz) in boxes.items():
        p = dict(base, Lx=Lx * a.scale, Lz=Lz * a.scale, case=f"{base['case']}_{lab}")
        d = out / f"{lab}_s{a.scale:g}"
        prepare(d, p)
        dirs[lab], params[lab] = d, p
    t_start = time.time()
    runs = run_all(dirs)
    wall_this_call = time.time() - t_start
    scenes = {lab: json.loads((d / "run" / "scene.json").read_text()) for lab, d in dirs.items()}
    profs, post_cpu = {}, {}
    for lab, d in dirs.items():
        profs[lab], post_cpu[lab], _ = granpost_profile(d / "run", base["slices"])

    text, _ = build_table(a, cfg, cfg0, base, params, scenes, runs, profs, post_cpu)
    if a.replica:
        rep = (ROOT / a.replica) if not Path(a.replica).is_absolute() else Path(a.replica)
        text += replica_section(a, params, scenes, runs, profs, rep, _)
    print(text, end="")
    res = {"runs": runs, "scenes": {k: {kk: v[kk] for kk in ("N", "Lx", "Lz", "nu_bar", "kn", "dt")} for k, v in scenes.items()},
           "table": text, "wall_seconds_this_call": wall_this_call}
    (out / "results.json").write_text(json.dumps(res, indent=2, default=str))
    if a.table:
        tp = Path(a.table)
        tp.parent.mkdir(parents=True, exist_ok=True)
        tp.write_text(text)


if __name__ == "__main__":
    main()
