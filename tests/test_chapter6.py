"""Thesis Ch. 6 wall quantities (granpost.derived) and figures/shipped results (granpost.chapter6).

The shipped-results test regenerates every figure, summary.csv and the fit from the shipped HDF5 alone (no
LAMMPS, no run folder) and checks the numbers against the shipped ones: on tests/data/chapter6_smoke/ (made
from a real smoke-scene run: both psi, two seeds per case, combined by granpost combine) and on
docs/results/thesis/ once the thesis sweep has been shipped there.
"""
from __future__ import annotations

import csv
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from granpost import chapter6 as C6
from granpost import derived as D
from granpost.blocking import reblock
from granpost.dumpio import numbered_files
from granpost.fields import CouetteProfile, CouetteTrajectory
from synthetic_runs import atoms_array, no_contacts, write_run

ROOT = Path(__file__).resolve().parents[1]
# the committed fixture always; the shipped thesis results once they exist; any other ship folders named in
# CHAPTER6_SHIPPED (os.pathsep-separated), e.g. a partial ship of the running sweep before it is committed
_EXTRA = [Path(p) for p in os.environ.get("CHAPTER6_SHIPPED", "").split(os.pathsep) if p]
SHIPPED = [ROOT / "tests/data/chapter6_smoke"] + [p for p in (ROOT / "docs/results/thesis", *_EXTRA)
                                                  if (p / "chapter6.h5").exists()]


# ------------------------------------------------------------------------------------------------ derived
def slice_averages(f, edges, n_sub=2000):
    """Exact-enough slice averages of f(y) (midpoint rule on n_sub sub-intervals per slice)."""
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        y = a + (np.arange(n_sub) + 0.5) * (b - a) / n_sub
        out.append(f(y).mean())
    return np.array(out)


@pytest.mark.parametrize("use_edges", [False, True])
def test_wall_value_exact_for_a_linear_profile_at_both_walls(use_edges):
    H = 18.0
    edges = np.linspace(0, H, 21)
    y = 0.5 * (edges[1:] + edges[:-1])
    f = 0.3 + 0.01 * y
    kw = {"edges": edges} if use_edges else {}
    assert D.wall_value(y, f, 0.0, **kw) == pytest.approx(0.30, abs=1e-12)
    assert D.wall_value(y, f, H, **kw) == pytest.approx(0.48, abs=1e-12)
    # too few slices in the window: nan, never an extrapolation from one point
    assert math.isnan(D.wall_value(np.array([0.5, 9.0]), np.array([1.0, 2.0]), 0.0))


def test_wall_value_does_not_depend_on_slice_thickness():
    """A bulk line u = 0.1 + 0.02 y plus a first-layer structure confined to y < 0.8 (the pocket layer):
    (6.13) gives the bulk line's u(0) = 0.1 at 20, 40, 80 slices over H = 18, while the wall-adjacent slice
    (the former definition's input) changes with the thickness."""
    H = 18.0

    def u(y):
        return 0.1 + 0.02 * y - 0.08 * np.clip(1 - y / 0.8, 0, None) ** 2

    first = []
    for n in (20, 40, 80):
        edges = np.linspace(0, H, n + 1)
        ua = slice_averages(u, edges)
        y = 0.5 * (edges[1:] + edges[:-1])
        assert D.wall_value(y, ua, 0.0) == pytest.approx(0.1, abs=1e-9)
        assert D.wall_value(y, ua, 0.0, edges=edges) == pytest.approx(0.1, abs=1e-9)
        first.append(ua[0])
    assert max(first) - min(first) > 0.01  # the test can fail: a wall-slice value moves with the slicing


def test_trapped_layer_is_the_printed_6_30():
    # N/(2 Lx Lz) (1 - nu_DEM/nu_bar): 3132/(2*200) * (1 - 0.42/0.44)
    assert D.trapped_layer(3132, 200.0, 0.42, 0.44) == pytest.approx(3132 / 400 * (1 - 0.42 / 0.44), rel=1e-14)
    assert D.trapped_layer(3132, 200.0, 0.44, 0.44) == 0.0


def _symmetric_slip_run(run_dir, n_frames=64, H=10.0, Lx=6.0, Lz=6.0, seed=7, scene=None):
    """Synthetic dumps: u = c + (1 - 2c) y/H with c random per frame (u_w = c at both walls), no contacts."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(0.05, 0.25, n_frames)
    y0 = rng.uniform(0.5, H - 0.5, 600)
    frames = []
    for k, ck in enumerate(c):
        v = np.zeros((y0.size, 3))
        v[:, 0] = ck + (1 - 2 * ck) * y0 / H
        frames.append((1000 * (k + 1), atoms_array(y0, v=v, Lx=Lx, Lz=Lz, rng=rng), no_contacts()))
    write_run(run_dir, frames, H, Lx, Lz, scene_extra={"e": 0.8, "psi": math.pi / 5, "seed": seed, "wall": "hex",
                                                      "nu_bar": 0.3, "N": 600, **(scene or {})})
    return c


def test_slip_is_blocked_jointly_over_both_walls(tmp_path):
    """Frames with the symmetric linear profile u = c + (1 - 2c) y/H, c random per frame: u_w = c at both walls
    in every frame.  The blocked error of u_w must be the blocked error of c itself (the two walls are fully
    correlated); independent propagation of the two wall errors would give 1/sqrt(2) of it."""
    H = 10.0
    c = _symmetric_slip_run(tmp_path, H=H)
    tr = CouetteTrajectory(numbered_files(tmp_path / "dump", "atoms.*"), numbered_files(tmp_path / "dump", "contacts.*"))
    est = D.block_estimator({"e": 0.8, "psi": math.pi / 5})
    r = CouetteProfile(tr, H=H, n_slices=20, derived=est).run().results
    s, se = r["scalars"], r["scalar_errors"]
    ref = reblock(c)
    assert s["u_w"] == pytest.approx(c.mean(), abs=1e-9)
    assert s["u_w_bottom"] == pytest.approx(c.mean(), abs=1e-9) and s["u_w_top"] == pytest.approx(c.mean(), abs=1e-9)
    assert se["u_w"] == pytest.approx(float(ref.err), rel=1e-6)
    independent = 0.5 * math.hypot(se["u_w_bottom"], se["u_w_top"])
    assert se["u_w"] > 1.3 * independent


# ------------------------------------------------------------------------------------------------ chapter6
def test_collect_keeps_the_profile_and_the_status_of_a_run_folder(tmp_path):
    """A case folder (synthetic dumps through granpost profile) -> chapter6.h5 -> load: the jointly blocked
    scalars, the profile, the time series and the run status come back unchanged; no theory is no theory."""
    from granpost.profile import write_run_profile

    case = tmp_path / "e0.800_psipi5_s7"
    run = case / "run"
    c = _symmetric_slip_run(run)
    (run / "run.json").write_text(json.dumps({"status": "steady", "cpu_seconds": 12.5, "wall_seconds": 20.0}))
    t = np.arange(1, 1001) * 0.5
    (run / "timeseries.csv").write_text("t,T_mean,T_global\n" + "\n".join(f"{a},{1e-3},{2e-2}" for a in t) + "\n")
    (case / "case.json").write_text(json.dumps({"e": 0.8, "psi": math.pi / 5, "psi_label": "pi/5", "seed": 7}))
    write_run_profile(run, case / "profiles.h5", n_slices=20)
    h5 = C6.collect([case], tmp_path / "chapter6.h5")
    cc = C6.load(h5)["e0.800_psipi5"]
    assert cc["status"] == "steady" and cc["seeds"] == [7] and cc["cpu_seconds"] == [12.5]
    assert C6.scalar(cc, "u_w")[0] == pytest.approx(c.mean(), abs=1e-9)
    assert C6.scalar(cc, "u_w")[1] == pytest.approx(float(reblock(c).err), rel=1e-6)
    assert cc["profile"]["y"].size == 20 and "profile_fine" not in cc and cc["theory"] == {}
    ts = cc["timeseries"]["s7"]
    assert 100 <= ts["t"].size <= C6.TS_POINTS and ts["t"][-1] == 500.0 and np.all(ts["T_global"] == 2e-2)
    with pytest.raises(FileNotFoundError, match="profiles.h5"):
        (case / "profiles.h5").unlink()
        C6.collect([case], tmp_path / "x.h5")
    cc = C6.load(C6.collect([case], tmp_path / "x.h5", partial=True))["e0.800_psipi5"]
    assert "profile" not in cc and "e = 0.2, 0.5, 0.6, 0.7, 0.8 (steady)" in C6.missing_note([cc], C6.PI5)


def _case(e, psi, status="steady", R=None, Rerr=0.1, seeds=None):
    sc = {} if R is None else {"slip_ratio": R, "slip_ratio_err": Rerr}
    seeds = seeds or [{}]
    statuses = status if isinstance(status, list) else [status] * len(seeds)
    st = statuses[0] if len(set(statuses)) == 1 else "mixed: " + ", ".join(statuses)
    return dict(name=f"e{e}_psi{psi:.3f}", e=e, psi=psi, psi_label="", wall="hex", status=st, statuses=statuses,
                seeds=list(range(1, len(seeds) + 1)), profile={"scalars": sc}, seed_scalars=seeds, theory={})


def test_fit_recovers_a_b_and_excludes_non_steady():
    es = [0.5, 0.6, 0.7, 0.8, 0.92]
    cases = {f"c{e}": _case(e, C6.PI5, R=math.exp(7.3 - 8.6 * e), Rerr=0.05 * math.exp(7.3 - 8.6 * e)) for e in es}
    cases["bad"] = _case(0.98, C6.PI5, status="not_steady", R=100.0)
    fit = C6.fit_slip_correction(cases)["fits"][f"{C6.PI5:.6f}"]
    assert fit["a"] == pytest.approx(7.3, abs=1e-9) and fit["b"] == pytest.approx(8.6, abs=1e-9)
    assert fit["dof"] == 3 and fit["cov_used"] == "cov"  # chi2 = 0: errors not shrunk
    assert fit["excluded"] == {"e0.98_psi0.628": "not_steady"}
    assert fit["thesis_mahalanobis2"] == pytest.approx(0.0, abs=1e-12)


def test_replica_calibration_pools_the_seed_scatter():
    """Two seeds per case that differ by exactly 2 block errors: chi2/dof = 2 per case -> F = sqrt(2)."""
    cs = []
    for e in (0.6, 0.7, 0.8):
        seeds = [{"slip_ratio": (1.0 + s * 0.1, 0.1 / math.sqrt(2))} for s in (-1, 1)]
        cs.append(_case(e, C6.PI5, R=1.0, seeds=seeds))
    vals, errs, info = C6.replica_calibrated(cs, "slip_ratio")
    # m = 1, e2 = 0.005; chi2 per case = 2 * 0.1^2 / 0.005 = 4 with R - 1 = 1 dof -> F = 2
    assert info["F"] == pytest.approx(2.0, rel=1e-12) and info["dof"] == 3
    np.testing.assert_allclose(vals, 1.0)
    np.testing.assert_allclose(errs, math.sqrt(0.005 / 2) * 2.0)


def test_missing_cases_are_named():
    cs = [_case(0.7, C6.PI5), _case(0.92, C6.PI5, status="running")]
    del cs[1]["profile"]
    note = C6.missing_note(cs, C6.PI5)
    assert "0.92 (running)" in note and "0.2" in note and "0.7," not in note


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _num(v):
    try:
        return float(v)
    except ValueError:
        return v


@pytest.mark.parametrize("shipped", SHIPPED, ids=[p.name for p in SHIPPED])
def test_figures_regenerate_from_shipped_hdf5_alone(tmp_path, shipped):
    h5 = tmp_path / "chapter6.h5"
    shutil.copy(shipped / "chapter6.h5", h5)  # nothing else: no run folder, no theory files, no LAMMPS
    hom = shipped / "homogeneous_summary.csv"  # the shipped homogeneous points Fig. 6.5 draws, when shipped
    lin = shipped / C6.LINEAR_H5  # Fig. 6.3 from the linear start, when shipped
    res = C6.render(h5, tmp_path / "out", homogeneous=hom if hom.exists() else None,
                    linear=lin if lin.exists() else None)
    for fig in C6.FIGURES + ((C6.LINEAR_FIGURE,) if lin.exists() else ()):
        png = tmp_path / "out" / f"{fig}.png"
        assert png.stat().st_size > 10_000, fig
        if (shipped / f"{fig}.png").exists():  # the shipped picture itself (same data, same drawing)
            import matplotlib.image as mpimg

            a, b = mpimg.imread(png), mpimg.imread(shipped / f"{fig}.png")
            assert a.shape == b.shape and np.mean(np.abs(a - b)) < 0.01, fig
    new, old = _read_csv(tmp_path / "out" / "summary.csv"), _read_csv(shipped / "summary.csv")
    assert len(new) == len(old) > 0
    for rn, ro in zip(new, old):
        for k in C6.SUMMARY_COLUMNS:
            a, b = _num(rn[k]), _num(ro[k])
            if isinstance(a, float) and isinstance(b, float):
                assert a == pytest.approx(b, rel=1e-5, abs=1e-12, nan_ok=True), (rn["group"], rn["theory"], k)
            else:
                assert a == b, (rn["group"], k)
    assert (tmp_path / "out" / "results.md").read_text() == (shipped / "results.md").read_text()
    fit_old = json.loads((shipped / "fit_slip_correction.json").read_text())
    for key, f in res["fits"]["fits"].items():
        fo = fit_old["fits"][key]
        assert f["cases"] == fo["cases"] and f["excluded"] == fo["excluded"]
        for k in ("a", "b", "chi2"):
            assert f[k] == pytest.approx(fo[k], rel=1e-9, nan_ok=True)
        np.testing.assert_allclose(np.asarray(f["cov"], float), np.asarray(fo["cov"], float), rtol=1e-9)


def test_shipped_fixture_is_a_real_replica_run():
    """The committed fixture holds what the figures need: both psi, 2 seeds combined, time series with both
    temperature definitions, theory solutions, twice-finer profiles."""
    fx = ROOT / "tests/data/chapter6_smoke/chapter6.h5"
    cases = C6.load(fx)
    assert {round(c["psi"], 6) for c in cases.values()} == {round(C6.PI5, 6), round(C6.PI3, 6)}
    for c in cases.values():
        assert len(c["seeds"]) == 2 and set(c["profile"]["replica_F"]) >= {"nu", "u", "T"}
        assert "profile_fine" in c and c["profile_fine"]["y"].size == 2 * c["profile"]["y"].size
        assert np.isfinite(c["profile"]["fig65_sigma_over_T"]).all()  # Fig. 6.5 data survive the seed combination
        for ts in c["timeseries"].values():
            assert {"t", "T_mean", "T_global"} <= set(ts)
        assert {"richman", "neutral_nudem", "calibrated", "calibrated_nudem"} <= set(c["theory"])
        assert set(C6.FIG_THEORY.values()) | {m for m, _ in C6.README_MODELS} <= set(c["theory"])
    assert fx.stat().st_size < 1_000_000


def test_ship_dag_combines_seeds_when_there_are_several(tmp_path):
    """Dry run of `ship`: one combine job per group and profile kind when scene.seeds has 2 seeds, none with 1."""
    import subprocess
    import sys

    import yaml

    def dag(seeds, fails=False, **extra):
        cfg = yaml.safe_load((ROOT / "tests/smoke.yaml").read_text())
        cfg["scene"]["seeds"] = seeds
        cfg.update(extra)
        cfg["psi"] = ["pi/5", "pi/3"]
        cfg["ship_dir"] = str(tmp_path / "ship")
        f = tmp_path / f"cfg{len(seeds)}{len(extra)}.yaml"
        f.write_text(yaml.safe_dump(cfg))
        r = subprocess.run([str(Path(sys.executable).parent / "snakemake"), "-s", str(ROOT / "Snakefile"), "-n",
                            "--cores", "2", "ship", "--directory", str(tmp_path), "--configfile", str(f)],
                           capture_output=True, text=True, timeout=300)
        if fails:
            assert r.returncode != 0
            return r.stdout + r.stderr
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        counts = {}
        for line in r.stdout.splitlines():
            parts = line.split()
            if len(parts) == 2 and parts[1].isdigit():
                counts[parts[0]] = int(parts[1])
        return counts

    two, one = dag([1, 2]), dag([1])
    assert two["combine_seeds"] == 2 * 2 * 2  # 4 groups x (profiles, profiles_fine)
    assert two["profiles_fine"] == 8 and two["theory_calibrated"] == 8 and two["ship"] == 1
    assert two["theory_calibrated_dem"] == 8
    assert "combine_seeds" not in one and one["profiles_fine"] == 4
    # a sweep cut short (here: nothing finished): ship from the finished cases only, no LAMMPS job in the DAG
    none = dag([1, 2], chapter6_finished_only=True)
    assert none["ship"] == 1 and none["chapter6_collect"] == 1 and "lammps" not in none and "combine_seeds" not in none
    # Fig. 6.3 from another run's linear starts (chapter6_linear_start): one series-only collect job feeds ship
    lin = tmp_path / "linear" / "e0.500_psipi5_s1"
    lin.mkdir(parents=True)
    (lin / "case.json").write_text("{}")
    with_lin = dag([1], chapter6_linear_start=str(tmp_path / "linear"))
    assert with_lin["chapter6_linear"] == 1 and with_lin["ship"] == 1 and "chapter6_linear" not in one
    # extending a shipped sweep (chapter6_parts): one merge job feeds chapter6 / ship; its own part is refused
    fixture = ROOT / "tests/data/chapter6_smoke/chapter6.h5"
    part = tmp_path / "ship" / "parts" / "base.h5"
    part.parent.mkdir(parents=True)
    shutil.copy(fixture, part)
    with_parts = dag([1], chapter6_parts=[str(part)])
    assert with_parts["chapter6_merge"] == 1 and with_parts["ship"] == 1 and "chapter6_merge" not in one
    assert "is this configuration's own part" in dag([1], fails=True, chapter6_parts=[str(part)], chapter6_part="base")
    assert "is not in" in dag([1], fails=True, chapter6_parts=[str(fixture)])


def _seed_case(root, seed, status="steady", profile=True, state=False, e=0.8, psi_label="pi/5", wall="hex"):
    """A seed case folder of one scene (default e = 0.8, pi/5): synthetic dumps, and as asked a finished run.json +
    its profile, or a running one (state.json only, as the runner leaves it mid-run)."""
    from granpost.profile import write_run_profile

    psi = {"pi/5": math.pi / 5, "pi/3": math.pi / 3}[psi_label]
    case = root / f"e{e:.3f}_psi{psi_label.replace('/', '')}_s{seed}"
    run = case / "run"
    _symmetric_slip_run(run, seed=seed, scene={"e": e, "psi": psi, "wall": wall})
    (case / "case.json").write_text(json.dumps({"e": e, "psi": psi, "psi_label": psi_label, "seed": seed,
                                                "wall": wall}))
    if state:
        (run / "state.json").write_text(json.dumps({"status": "running", "phase": "transient", "step": 250_000,
                                                    "finished": False, "cpu_seconds": 30.0}))
        (case / "run_control.json").write_text(json.dumps({"t_max": 3000}))
    else:
        (run / "run.json").write_text(json.dumps({"status": status, "finished": True, "cpu_seconds": 10.0 * seed,
                                                  "wall_seconds": 15.0}))
    if profile:
        write_run_profile(run, case / "profiles.h5", n_slices=20)
    return case


def test_partial_sweep_uses_the_finished_seed_and_names_the_others(tmp_path):
    """A sweep cut short: seed 1 finished, seed 2 still running, seed 3's scene failed (init 'theory' without a
    converged theory).  Strict collect refuses the group; --partial keeps seed 1's own profile and errors (not a
    combination with nothing), names seeds 2 and 3 with their status, and the fit's replica calibration of a
    1-seed case is its block error."""
    s1 = _seed_case(tmp_path, 1)
    s2 = _seed_case(tmp_path, 2, profile=False, state=True)
    s3 = tmp_path / "e0.800_psipi5_s3"
    (s3 / "logs").mkdir(parents=True)
    (s3 / "case.json").write_text(json.dumps({"e": 0.8, "psi": math.pi / 5, "psi_label": "pi/5", "seed": 3}))
    (s3 / "logs" / "scene.log").write_text("Traceback ...\nerror: parameter 'init' = 'theory' needs a converged "
                                          "theory profile\n")
    with pytest.raises(ValueError, match="--combined-dir"):
        C6.collect([s1, s2, s3], tmp_path / "strict.h5")
    cc = C6.load(C6.collect([s1, s2, s3], tmp_path / "p.h5", partial=True))["e0.800_psipi5"]
    one = C6.load(C6.collect([s1], tmp_path / "one.h5"))["e0.800_psipi5"]
    assert cc["seeds"] == [1] and cc["status"] == "steady" and cc["cpu_seconds"] == [10.0]
    assert [(a["seed"], a["status"]) for a in cc["absent_seeds"]] == [(2, "running"), (3, "no scene")]
    assert "t = 250" in cc["absent_seeds"][0]["reason"] and "converged theory" in cc["absent_seeds"][1]["reason"]
    assert C6.scalar(cc, "u_w") == C6.scalar(one, "u_w")
    np.testing.assert_array_equal(cc["profile"]["u_err"], one["profile"]["u_err"])
    vals, errs, info = C6.replica_calibrated([cc], "u_w")
    assert vals[0] == C6.scalar(one, "u_w")[0] and errs[0] == pytest.approx(C6.scalar(one, "u_w")[1], rel=1e-12)
    assert info["dof"] == 0 and "no case with two seeds" in info["error_model"]
    assert "seed 2 without a profile: running" in C6.status_text(cc)


def test_partial_sweep_combines_two_finished_seeds_without_the_combined_file(tmp_path):
    """Two finished seeds and no combine job run yet: --partial combines them with granpost.replicas itself --
    the same numbers as `python -m granpost combine` -- and a third, running seed is left out."""
    from granpost.replicas import main as combine_main
    from theory.profiles import read_profile

    cs = [_seed_case(tmp_path, s) for s in (1, 2)] + [_seed_case(tmp_path, 3, profile=False, state=True)]
    cc = C6.load(C6.collect(cs, tmp_path / "p.h5", partial=True))["e0.800_psipi5"]
    assert cc["seeds"] == [1, 2] and [a["seed"] for a in cc["absent_seeds"]] == [3]
    assert combine_main([str(c / "profiles.h5") for c in cs[:2]] + ["-o", str(tmp_path / "comb.h5")]) == 0
    ref = read_profile(tmp_path / "comb.h5")
    np.testing.assert_allclose(cc["profile"]["u"], ref.fields["u"], rtol=1e-12)
    np.testing.assert_allclose(cc["profile"]["u_err"], ref.errors["u"], rtol=1e-12)
    assert set(cc["profile"]["replica_F"]) >= {"nu", "u", "T"}


def test_extra_case_seeds_use_the_combined_folder_of_their_own_run(tmp_path):
    """Seeds of another configuration's run (Fig. 6.11's disordered walls, passed as chapter6_extra_cases) are
    combined in <their results>/combined/<group>/; strict collect finds them there when the sweep's --combined-dir
    lacks the group, with the numbers of that file, and still refuses when neither holds it."""
    from granpost.replicas import main as combine_main
    from theory.profiles import read_profile

    other = tmp_path / "disordered"
    cs = [_seed_case(other, s, e=0.7, psi_label="pi/3", wall="disordered") for s in (1, 2)]
    with pytest.raises(ValueError, match="combined"):
        C6.collect(cs, tmp_path / "strict.h5", combined_dir=tmp_path / "sweep_combined")
    comb = other / "combined" / "e0.700_psipi3_disordered"
    comb.mkdir(parents=True)
    assert combine_main([str(c / "profiles.h5") for c in cs] + ["-o", str(comb / "profiles.h5")]) == 0
    cc = C6.load(C6.collect(cs, tmp_path / "p.h5", combined_dir=tmp_path / "sweep_combined"))
    ref = read_profile(comb / "profiles.h5")
    got = cc["e0.700_psipi3_disordered"]
    assert got["seeds"] == [1, 2] and got["wall"] == "disordered"
    np.testing.assert_allclose(got["profile"]["u_err"], ref.errors["u"], rtol=1e-12)


def test_replica_calibration_with_unequal_seed_counts():
    """Cases of 2 seeds calibrate F; a case left with one seed gets its block error x max(1, F)."""
    two = [_case(e, C6.PI5, R=1.0, seeds=[{"slip_ratio": (1.0 + s * 0.1, 0.1 / math.sqrt(2))} for s in (-1, 1)])
           for e in (0.6, 0.7)]
    single = _case(0.8, C6.PI5, R=1.2, seeds=[{"slip_ratio": (1.2, 0.03)}])
    vals, errs, info = C6.replica_calibrated(two + [single], "slip_ratio")
    assert info["F"] == pytest.approx(2.0, rel=1e-12) and info["dof"] == 2 and info["replicas"] == [1, 2]
    np.testing.assert_allclose(vals, [1.0, 1.0, 1.2])
    np.testing.assert_allclose(errs, [math.sqrt(0.005 / 2) * 2.0] * 2 + [0.03 * 2.0])


def test_readme_section_is_spliced_between_its_markers(tmp_path):
    """The README generator on the committed fixture: one table row per case with the shipped DEM numbers, the fit
    line beside the thesis's (7.3, 8.6), the headline figures; splicing replaces only the marked section and is
    idempotent, a README without markers gets the section appended."""
    ship = tmp_path / "ship"
    shutil.copytree(ROOT / "tests/data/chapter6_smoke", ship)
    cases = C6.load(ship / "chapter6.h5")
    text = C6.readme(ship, link="docs/results/thesis")
    assert text.startswith(C6.README_BEGIN) and text.rstrip().endswith(C6.README_END)
    rows = [ln for ln in text.splitlines() if ln.startswith("| 0.")]
    assert len(rows) == len(cases)
    c = cases["e0.700_psipi5"]
    assert any(C6._pm(*C6.scalar(c, "u_w")) in r and C6._pm(*C6.scalar(c, "tau_over_sigma")) in r for r in rows)
    assert text.count("Thesis: a = 7.3, b = 8.6") == 2 and "![fig6_7](docs/results/thesis/fig6_7.png)" in text
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n\n{C6.README_BEGIN}\nold table\n{C6.README_END}\n\nafter\n")
    C6.readme(ship, splice=readme)
    once = readme.read_text()
    assert "old table" not in once and once.startswith("# x\n\nbefore\n\n") and once.endswith("\n\nafter\n")
    assert "](ship/fig6_7.png)" in once  # linked relative to the README
    C6.readme(ship, splice=readme)
    assert readme.read_text() == once
    bare = tmp_path / "BARE.md"
    bare.write_text("# y\n")
    C6.readme(ship, splice=bare)
    assert bare.read_text().startswith("# y\n") and C6.README_END in bare.read_text()


def test_fit_takes_the_steady_seed_of_a_mixed_group():
    """One seed steady, the other not (still drifting at t_max): the group enters the fit with its steady seed's R
    alone (block error x max(1, F), F from the groups of two steady seeds), never the mean with the drifting one."""
    es = (0.6, 0.7, 0.8)
    cases = {}
    for e in es:
        r = math.exp(7.3 - 8.6 * e)
        cases[f"c{e}"] = _case(e, C6.PI5, R=r, seeds=[{"slip_ratio": (r, 0.05 * r)}, {"slip_ratio": (r, 0.05 * r)}])
    r9 = math.exp(7.3 - 8.6 * 0.9)
    cases["mixed"] = _case(0.9, C6.PI5, status=["not_steady", "steady"], R=5 * r9,
                           seeds=[{"slip_ratio": (9 * r9, 0.05 * r9)}, {"slip_ratio": (r9, 0.05 * r9)}])
    fit = C6.fit_slip_correction(cases)["fits"][f"{C6.PI5:.6f}"]
    assert fit["n"] == 4 and fit["seeds_used"]["e0.9_psi0.628"] == [2] and fit["excluded"] == {}
    assert fit["R"][-1] == pytest.approx(r9, rel=1e-12)
    assert fit["a"] == pytest.approx(7.3, abs=1e-9) and fit["b"] == pytest.approx(8.6, abs=1e-9)


def test_disordered_extra_case_is_its_own_group_in_fig6_11(tmp_path):
    """chapter6_extra_cases: a disordered-wall run of the same e, psi and case name in another results folder is
    collected as its own group (…_disordered), kept out of the hex fit, and drawn by Fig. 6.11 beside the hex case."""
    hexc = _seed_case(tmp_path / "sweep", 1, e=0.7, psi_label="pi/3")
    dis = _seed_case(tmp_path / "extra", 1, e=0.7, psi_label="pi/3", wall="disordered")
    assert hexc.name == dis.name
    cases = C6.load(C6.collect([hexc, dis], tmp_path / "c.h5", partial=True))
    assert set(cases) == {"e0.700_psipi3", "e0.700_psipi3_disordered"}
    d = C6.find(cases, 0.7, C6.PI3, "disordered")
    assert d is not None and "profile" in d and C6.find(cases, 0.7, C6.PI3)["wall"] == "hex"
    fit = C6.fit_slip_correction(cases)["fits"][f"{C6.PI3:.6f}"]
    assert set(fit["cases"]) | set(fit["excluded"]) == {"e0.700_psipi3"}  # the hex group only (its R may be undefined)
    assert C6.fig6_11(cases, tmp_path / "fig6_11.png").stat().st_size > 10_000


# ------------------------------------------------------------------------------------------------ Fig. 6.3, linear start
LINEAR_FIXTURE = ROOT / "tests/data/chapter6_linear" / C6.LINEAR_H5


def test_linear_start_panels_from_real_runs(tmp_path):
    """Fig. 6.3 from the linear start on the committed real runs (configs/thesis_linear.yaml: reduced thesis scenes,
    both psi): at the first sample the global-mean temperature is the linear profile's mean-flow variance, 1/36,
    and the local one is thermal noise far below it; each run's status is in the table and the figure; the
    full-box sweep's late mean sits beside each e; the figure is drawn from the file alone."""
    lin = C6.load(LINEAR_FIXTURE)
    full = C6.load(ROOT / "tests/data/chapter6_smoke/chapter6.h5")
    rows = C6.linear_start_table(lin, full)
    assert {round(r["psi"], 6) for r in rows} == {round(C6.PI5, 6), round(C6.PI3, 6)} and len(rows) == len(lin)
    for r in rows:
        assert r["T_global_first"] == pytest.approx(C6.LINEAR_T0_GLOBAL, rel=0.06), r["group"]
        assert r["T_mean_first"] < 0.01 * r["T_global_first"] and r["t_end"] > 0, r["group"]
        assert r["status"].split(",")[0].split(" ")[0] in ("running", "steady", "not_steady", "haff_cooling"), r
        assert 10.0 < r["Lx"] < 11.0 and 5.5 < r["Lz"] < 6.5 and 900 < r["N"] < 1100  # the reduced box
    smoke = {(r["e"], round(r["psi"], 6)) for r in rows if math.isfinite(r["full_T_mean_late"])}
    assert smoke == {(c["e"], round(c["psi"], 6)) for c in full.values()} & {(r["e"], round(r["psi"], 6)) for r in rows}
    png = C6.render_linear(LINEAR_FIXTURE, tmp_path, full)
    assert png.name == f"{C6.LINEAR_FIGURE}.png" and png.stat().st_size > 20_000
    table = _read_csv(tmp_path / C6.LINEAR_TABLE)
    assert [t["group"] for t in table] == [r["group"] for r in rows] and table[0]["status"] == rows[0]["status"]


def test_linear_start_panels_refuse_other_starts_and_incomplete_series(tmp_path):
    """Wrong input fails loudly: a file whose cases are not linear starts (the theory- or unknown-start sweep files),
    a linear case whose time series lacks the global temperature, a file with no case."""
    with pytest.raises(ValueError, match="init must be 'linear'"):
        C6.fig6_3_linear(C6.load(ROOT / "tests/data/chapter6_smoke/chapter6.h5"), tmp_path / "x.png")
    lin = C6.load(LINEAR_FIXTURE)
    name = sorted(lin)[0]
    bad = {name: dict(lin[name], init="theory")}
    with pytest.raises(ValueError, match=name):
        C6.linear_start_table(bad)
    cut = dict(lin[name], timeseries={s: {k: v for k, v in ts.items() if k != "T_global"}
                                      for s, ts in lin[name]["timeseries"].items()})
    with pytest.raises(ValueError, match="T_global"):
        C6.fig6_3_linear({name: cut}, tmp_path / "y.png")
    with pytest.raises(ValueError, match="no case"):
        C6.linear_start_table({})
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "y.png").exists()


def test_series_only_collect_keeps_a_running_run(tmp_path):
    """collect --series-only: a finished and a still-running seed folder (no profile) -> status, t reached, t_max,
    start and the time series; no profile, no theory."""
    done = _seed_case(tmp_path, 1, profile=False)
    run = _seed_case(tmp_path, 2, profile=False, state=True)
    for case, tmax in ((done, 1500.0), (run, 3000.0)):
        sc = json.loads((case / "run" / "scene.json").read_text())
        (case / "run" / "scene.json").write_text(json.dumps(dict(sc, init="linear", dt=0.002)))
        t = np.arange(1, 201) * 0.5
        (case / "run" / "timeseries.csv").write_text("t,T_mean,T_global\n" + "\n".join(
            f"{a},{1e-4},{1 / 36}" for a in t) + "\n")
    js = json.loads((done / "run" / "run.json").read_text())
    (done / "run" / "run.json").write_text(json.dumps(dict(js, t_max=1500.0)))
    cases = C6.load(C6.collect([done, run], tmp_path / "lin.h5", series_only=True))
    c = cases["e0.800_psipi5"]
    assert c["seeds"] == [1, 2] and c["statuses"] == ["steady", "running"] and c["init"] == "linear"
    assert c["t_max"] == [1500.0, 3000.0] and c["t_end"] == [100.0, 100.0]
    assert "profile" not in c and c["theory"] == {} and set(c["timeseries"]) == {"s1", "s2"}


def _subset(src, dst, groups, scale_R=None):
    """A chapter6.h5 holding ``groups`` of ``src`` only; ``scale_R``: {group: f} multiplies that group's slip ratio
    (profile scalar and every seed's) by f, i.e. another measurement of the same case."""
    import h5py

    with h5py.File(src, "r") as s, h5py.File(dst, "w") as d:
        d.attrs.update(dict(s.attrs))
        for n in groups:
            s.copy(s[f"cases/{n}"], d.require_group("cases"), name=n)
        for n, f in (scale_R or {}).items():
            g = d[f"cases/{n}"]
            sc = json.loads(g["profile"].attrs["scalars"])
            sc["slip_ratio"] *= f
            sc["slip_ratio_err"] *= f
            g["profile"].attrs["scalars"] = json.dumps(sc)
            seeds = json.loads(g.attrs["seed_scalars"])
            for ss in seeds:
                ss["slip_ratio"] = [ss["slip_ratio"][0] * f, ss["slip_ratio"][1] * f]
            g.attrs["seed_scalars"] = json.dumps(seeds)
    return dst


def test_merge_takes_the_last_part_and_recalibrates_over_the_union(tmp_path):
    """Extending a shipped sweep (granpost.chapter6 merge): the last part's group wins, every part is recorded, the
    calibrated theory of every group (the one from the earlier part too) is re-solved (real theory solves) with
    the fit over the merged groups, and render draws the merged file."""
    shipped = ROOT / "docs/results/thesis/parts/thesis.h5"  # committed: the shipped 28-run sweep
    pi5 = ["e0.700_psipi5", "e0.800_psipi5", "e0.920_psipi5"]
    a = _subset(shipped, tmp_path / "a.h5", pi5)
    b = _subset(shipped, tmp_path / "b.h5", ["e0.800_psipi5"], scale_R={"e0.800_psipi5": 2.0})
    with pytest.raises(ValueError, match="does not pool seeds"):  # the same case in two parts: refused by default
        C6.merge([a, b], tmp_path / "m.h5")
    out = C6.merge([a, b], tmp_path / "m.h5", names=["a.h5", "b_as_shipped.h5"], replace=True)
    parts = C6.parts_of(out)
    assert [p["file"] for p in parts] == ["a.h5", "b_as_shipped.h5"]
    assert parts[0]["superseded"] == ["e0.800_psipi5"] and parts[1]["groups"] == ["e0.800_psipi5"]
    before = C6.load(a)
    fit_a = C6.fit_slip_correction(before)["fits"]
    assert C6.calibration_mismatches(C6.load(out), C6.fit_slip_correction(C6.load(out)))  # stale until re-solved
    with pytest.raises(ValueError, match="calibrated theory not solved with the fit"):
        C6.ship(out, tmp_path / "ship_stale")
    fits = C6.recalibrate(out, workers=2)
    assert not C6.calibration_mismatches(C6.load(out), fits)
    f, fa = fits["fits"][f"{C6.PI5:.6f}"], fit_a[f"{C6.PI5:.6f}"]
    assert f["cases"] == pi5 and abs(f["a"] - fa["a"]) > 0.1  # b's doubled R at e = 0.8 moved the fit
    merged = C6.load(out)
    assert merged["e0.800_psipi5"]["part"] == "b_as_shipped.h5" and merged["e0.700_psipi5"]["part"] == "a.h5"
    for n in pi5:
        for lab in C6.CALIBRATED_LABELS:
            t, t0 = merged[n]["theory"][lab], before[n]["theory"][lab]
            assert t["converged"] and t["slip_a"] == pytest.approx(f["a"]) and t["slip_b"] == pytest.approx(f["b"])
            assert t["nu_bar"] == pytest.approx(t0["nu_bar"])  # the same mass constraint as before
            assert abs(t["u_w"] - t0["u_w"]) > 1e-4  # re-solved with the new (a, b), not copied
        assert merged[n]["theory"]["richman"]["u_w"] == before[n]["theory"]["richman"]["u_w"]  # others kept
    # a part with other definitions is refused, naming the key
    import h5py

    with h5py.File(_subset(shipped, tmp_path / "c.h5", pi5[:1]), "r+") as h:
        h.attrs["slip_definition"] = "something else"
    with pytest.raises(ValueError, match="slip_definition"):
        C6.merge([a, tmp_path / "c.h5"], tmp_path / "bad.h5", replace=True)
    with pytest.raises(ValueError, match="not an HDF5 file"):
        C6.merge([a, tmp_path / "a.txt"], tmp_path / "bad.h5")
    res = C6.render(out, tmp_path / "r")
    assert res["fits"]["fits"][f"{C6.PI5:.6f}"]["a"] == pytest.approx(f["a"])
    # shipped with its own part: parts/<name>.h5 + .json; provenance lists the parts; a part left out is refused
    ship = tmp_path / "ship"
    (ship / "parts").mkdir(parents=True)
    shutil.copy(a, ship / "parts" / "a.h5")
    C6.ship(out, ship, {"k": 1}, part=("b_as_shipped", str(b)))
    prov = json.loads((ship / "provenance.json").read_text())
    assert [q["file"] for q in prov["parts"]] == ["a.h5", "b_as_shipped.h5"]
    assert prov["parts"][1]["provenance"]["config"] == {"k": 1} and prov["parts"][0]["provenance"] is None
    shutil.copy(a, ship / "parts" / "other.h5")
    with pytest.raises(ValueError, match="other.h5"):
        C6.ship(out, ship, part=("b_as_shipped", str(b)))


@pytest.mark.parametrize("shipped", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_calibrated_theory_uses_the_shipped_fit(shipped):
    """Figs. 6.8 / 6.12 and the README's calibrated column are solved with the (a, b) fit_slip_correction.json
    reports (a merge without recalibration would break this)."""
    cases = C6.load(shipped / "chapter6.h5")
    fits = json.loads((shipped / "fit_slip_correction.json").read_text())
    assert C6.calibration_mismatches(cases, fits) == []
    assert any(lab in c["theory"] for c in cases.values() for lab in C6.CALIBRATED_LABELS)
