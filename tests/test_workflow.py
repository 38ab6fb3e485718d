"""The Snakemake workflow: config validation, DAGs, SLURM dry run, smoke run end to end, resume, failures."""
from __future__ import annotations

import copy
import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from lammps_inputs import cases

ROOT = Path(__file__).resolve().parents[1]

SMOKE = ROOT / "tests" / "smoke.yaml"
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


def env():
    e = dict(os.environ)
    e["MPLBACKEND"] = "Agg"
    vlib = str(Path(sys.executable).resolve().parent.parent / "lib")
    e["LD_LIBRARY_PATH"] = vlib + (":" + e["LD_LIBRARY_PATH"] if e.get("LD_LIBRARY_PATH") else "")
    e["PATH"] = str(Path(sys.executable).parent) + ":" + e.get("PATH", "")
    return e


def smk(*args, cwd=None, timeout=600, check=False):
    cmd = [SNAKEMAKE, "-s", str(ROOT / "Snakefile"), *map(str, args)]
    r = subprocess.run(cmd, cwd=cwd or ROOT, env=env(), capture_output=True, text=True, timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"snakemake failed ({r.returncode}):\n{r.stdout[-4000:]}\n{r.stderr[-4000:]}")
    return r


def job_counts(text: str) -> dict[str, int]:
    """The 'Job stats' table of a snakemake run or dry run."""
    counts = {}
    m = re.search(r"Job stats:\n(.*?)\n\s*\n", text + "\n\n", re.S)
    assert m, f"no job stats in output:\n{text[-3000:]}"
    for line in m.group(1).splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            counts[parts[0]] = int(parts[1])
    return counts


def load_schema():
    return yaml.safe_load(cases.SCHEMA.read_text())


# ------------------------------------------------------------------------------------------------
# configuration
# ------------------------------------------------------------------------------------------------
def test_schema_fills_every_default():
    cfg = cases.validate_config({"scene": {"nu_bar": None}})
    schema = load_schema()
    for key, sub in schema["properties"].items():
        assert key in cfg, key
        if sub.get("type") == "object":
            for k, s in sub["properties"].items():
                assert cfg[key][k] == s["default"], (key, k)
        else:
            assert cfg[key] == sub["default"]
    # the schema's defaults are the thesis's values
    assert cfg["scene"]["H"] == 18 and cfg["scene"]["N"] == 3132 and cfg["scene"]["Lx"] == 20
    assert cfg["theory"]["slip_a"] == 7.3 and cfg["theory"]["slip_b"] == 8.6
    assert cfg["cg"]["slices"] == 20 and cfg["dem"]["nc"] == 50


def _merged(*overrides):
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    for o in overrides:
        _deep_update(cfg, copy.deepcopy(o))
    return cfg


def _deep_update(a, b):
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            _deep_update(a[k], v)
        else:
            a[k] = v


def test_default_thesis_and_smoke_configs_are_valid():
    c = cases.validate_config(_merged())
    cs = cases.cases(c)
    assert len(cs) >= 3 and all(p["psi"] == pytest.approx(3.141592653589793 / 5) for p in cs.values())
    es = sorted(p["e"] for p in cs.values())
    # three distinct e spanning at least 0.15 (the slip-correction fit needs a residual), at the thesis gap
    assert len(set(es)) >= 3 and es[-1] - es[0] >= 0.15 - 1e-9 and all(p["H"] == 18 for p in cs.values())
    t = cases.validate_config(_merged(yaml.safe_load((ROOT / "configs/thesis.yaml").read_text())))
    ts = cases.cases(t)
    # 14 (e, psi) cases, each in two seed replicas (combined with replica-calibrated errors)
    assert len(ts) == 28 and {p["seed"] for p in ts.values()} == {1, 2}
    assert sorted({p["e"] for p in ts.values()}) == [0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98]
    # nu_bar per psi (the thesis's 0.45 at pi/5, 0.44 at pi/3); N follows from it in the lattice-fitted box
    assert all(p["N"] is None and p["Lx"] == 20 and p["Lz"] == 10 for p in ts.values())
    assert {(p["psi_label"], p["nu_bar"]) for p in ts.values()} == {("pi/5", 0.45), ("pi/3", 0.44)}
    # the default step t_c/20 (issue 15's front); the thesis sweep keeps the thesis's t_c/50
    assert {p["nc"] for p in cs.values()} == {20} and {p["nc"] for p in ts.values()} == {50}
    s = cases.validate_config(_merged(yaml.safe_load(SMOKE.read_text())))
    assert len(cases.cases(s)) == 2


def test_psi_strings_and_numbers():
    import math

    assert cases.parse_psi("pi/5") == pytest.approx(math.pi / 5)
    assert cases.parse_psi("2*pi/7") == pytest.approx(2 * math.pi / 7)
    assert cases.parse_psi(" 3 pi / 10 ") == pytest.approx(0.3 * math.pi)
    assert cases.parse_psi(0.6) == 0.6
    assert cases.psi_label("pi/5") == "pi5" and cases.psi_label("2*pi/7") == "2pi7"
    with pytest.raises(cases.ConfigError, match=r"psi.*\[pi/6, pi/3\]"):
        cases.parse_psi("pi/2")
    with pytest.raises(cases.ConfigError, match="not a number"):
        cases.parse_psi("tau/5")


BAD = [
    ({"e": [0.7, 1.5]}, ["e[1]", "0 < e < 1"]),
    ({"e": [0.0]}, ["e[0]", "0 < e < 1"]),
    ({"e": []}, ["'e'", "non-empty"]),
    ({"psi": ["pi/7"]}, ["psi[0]", "[pi/6, pi/3]"]),
    ({"psi": [2.0]}, ["psi[0]", "[pi/6, pi/3]"]),
    ({"psi": ["pie/5"]}, ["psi[0]", "pi/N"]),
    ({"psi": ["pi/5", 0.6283185307179586]}, ["psi", "duplicate"]),
    ({"scene": {"H": 1}}, ["scene.H", "2 <= H <= 200"]),
    ({"scene": {"nu_bar": 0.7}}, ["scene.nu_bar", "0 < nu_bar <= 0.6"]),
    ({"scene": {"N": 3132}}, ["scene.nu_bar / scene.N", "exactly one"]),
    ({"scene": {"wall": "flat"}}, ["scene.wall", "'hex'"]),
    ({"dem": {"nc": 5}}, ["dem.nc", "10 <= nc <= 1000"]),
    ({"dem": {"ranks": 0}}, ["dem.ranks", "1..4096"]),
    ({"dem": {"t_production": 5000}}, ["dem.t_production", "smaller than dem.t_max"]),
    ({"cg": {"slices": 1}}, ["cg.slices", "2..1000"]),
    ({"theory": {"walls": ["richman", "slippery"]}}, ["theory.walls[1]", "'neutral'"]),
    ({"theory": {"slip_b": 99}}, ["theory.slip_b", "-50..50"]),
    ({"theory": {"dissipation_prefactor": "pi"}}, ["theory.dissipation_prefactor", "sqrt(2/pi)"]),
    ({"theory": {"h_layout": "bracketed"}}, ["theory.h_layout", "only 'printed' is implemented"]),
    ({"scene": {"Hh": 18}}, ["scene", "'Hh' was unexpected"]),
]


@pytest.mark.parametrize("override,expect", BAD, ids=[str(b[0]) for b in BAD])
def test_invalid_values_name_key_and_range(override, expect):
    with pytest.raises(cases.ConfigError) as ei:
        cases.validate_config(_merged(override))
    msg = str(ei.value)
    for s in expect:
        assert s in msg, (s, msg)


def test_invalid_config_stops_snakemake_before_any_job(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("e: [0.7, 1.5]\n")
    wd = tmp_path / "wd"
    wd.mkdir()
    r = smk("--cores", 1, "--directory", wd, "--configfile", bad)
    assert r.returncode != 0
    out = r.stdout + r.stderr
    assert "invalid config value at 'e[1]'" in out and "0 < e < 1" in out
    assert not (wd / "results").exists()


# ------------------------------------------------------------------------------------------------
# DAGs
# ------------------------------------------------------------------------------------------------
def test_default_dag(tmp_path):
    r = smk("-n", "--cores", 2, "--directory", tmp_path, check=True)
    c = job_counts(r.stdout + r.stderr)
    n = 3
    assert c["case_params"] == c["scene"] == c["lammps"] == c["profiles"] == n
    assert c["theory_scene"] == c["theory_dem"] == 3 * n  # three wall models, two nu_bar sources
    assert c["compare"] == c["plot_case"] == n
    assert c["summary"] == c["figures"] == c["theory_figures"] == 1


def test_thesis_dag(tmp_path):
    r = smk("-n", "--cores", 2, "--directory", tmp_path, "--configfile", ROOT / "configs/thesis.yaml", check=True)
    c = job_counts(r.stdout + r.stderr)
    assert c["lammps"] == 28 and c["theory_scene"] == 84 and c["theory_dem"] == 84
    assert "e0.200_psipi3_s1" in r.stdout and "e0.980_psipi5_s2" in r.stdout


def test_slurm_profile_dry_run(tmp_path):
    r = smk("-n", "--profile", ROOT / "profiles/slurm", "--configfile", SMOKE, "--directory", tmp_path, check=True)
    out = r.stdout + r.stderr
    c = job_counts(out)
    assert c["lammps"] == 2
    # per-rule resources of the profile reach the jobs; LAMMPS gets tasks = ranks, cpus_per_task = threads
    blocks = re.findall(r"rule lammps:.*?resources: ([^\n]*)", out, re.S)
    assert len(blocks) == 2
    for b in blocks:
        assert "runtime=1440" in b and "mem_mb=4000" in b and "tasks=1" in b and "cpus_per_task=1" in b
    mpi = tmp_path / "mpi.yaml"
    mpi.write_text("dem:\n  ranks: 4\n  threads: 2\n")
    r = smk("-n", "--profile", ROOT / "profiles/slurm", "--configfile", SMOKE, mpi, "--directory", tmp_path,
            check=True)
    blocks = re.findall(r"rule lammps:.*?resources: ([^\n]*)", r.stdout + r.stderr, re.S)
    assert blocks and all("tasks=4" in b and "cpus_per_task=2" in b for b in blocks)
    assert "--ranks 4 --threads 2" in r.stdout
    # the case keys: scene-defining only (a run-control key never rebuilds a scene)
    for p in cases.cases(cases.validate_config(_merged(yaml.safe_load(SMOKE.read_text())))).values():
        assert not set(p) & set(cases.RUN_CONTROL_KEYS) and "slices" not in p and "ranks" not in p


def test_slurm_submit_command_has_mpi_ranks_and_threads(tmp_path):
    """The slurm executor plugin's own sbatch rendering of the LAMMPS job for ranks 2 x threads 2, and the job's
    command inside the allocation (exec mode remote, as in the SLURM job): srun -n 2 --cpus-per-task 2 lmp."""
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import ConfigSettings, DAGSettings, OutputSettings, ResourceSettings, \
        StorageSettings, WorkflowSettings
    from snakemake_executor_plugin_slurm.submit_string import get_submit_command
    from snakemake_interface_executor_plugins.settings import ExecMode

    from lammps_inputs.engine import lmp_command

    mpi = tmp_path / "mpi.yaml"
    mpi.write_text("dem:\n  ranks: 2\n  threads: 2\n")
    with SnakemakeApi(OutputSettings()) as api:
        wapi = api.workflow(resource_settings=ResourceSettings(cores=8),
                            config_settings=ConfigSettings(configfiles=[SMOKE, mpi]), storage_settings=StorageSettings(),
                            workflow_settings=WorkflowSettings(exec_mode=ExecMode.REMOTE),
                            snakefile=ROOT / "Snakefile", workdir=tmp_path)
        wf = wapi.dag(dag_settings=DAGSettings()).workflow_api._workflow
        wf._prepare_dag(forceall=False, ignore_incomplete=True, lock_warn_only=True, nolock=True)
        wf._build_dag()
        jobs = [j for j in wf.dag.needrun_jobs() if j.rule.name == "lammps"]
        assert len(jobs) == 2
        for job in jobs:
            sbatch = get_submit_command(job, dict(run_uuid="ID", slurm_logfile="slurm.log", comment_str="lammps",
                                                  account="", partition="", workdir=str(tmp_path)))
            print("rendered sbatch:", sbatch)
            print("job command:", job.shellcmd)
            assert "--ntasks=2" in sbatch and "--cpus-per-task=2" in sbatch
            assert job.resources["mpi"] == "srun"   # the jobstep then runs the command itself (no one-task srun)
            assert "--ranks 2 --threads 2" in job.shellcmd and "--mpi srun" in job.shellcmd
    launch = lmp_command(2, 2, launcher="srun")
    print("LAMMPS launch:", " ".join(launch[:6]))
    assert launch[:5] == ["srun", "-n", "2", "--cpus-per-task", "2"] and "lmp" in Path(launch[5]).name


# ------------------------------------------------------------------------------------------------
# end to end: the real command lines of lammps_inputs, granpost and theory
# ------------------------------------------------------------------------------------------------
SMOKE_CASES = list(cases.cases(cases.validate_config(_merged(yaml.safe_load(SMOKE.read_text())))))


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    wd = tmp_path_factory.mktemp("smoke")
    t0 = time.perf_counter()
    r = smk("--cores", 2, "--directory", wd, "--configfile", SMOKE, timeout=900)
    wall = time.perf_counter() - t0
    return wd, r, wall


def test_smoke_run_produces_every_output(smoke_run):
    wd, r, wall = smoke_run
    assert r.returncode == 0, r.stderr[-5000:]
    assert wall < 180, f"smoke run took {wall:.0f} s (> 3 min)"
    res = wd / "results" / "smoke"
    walls = ("richman", "corrected", "neutral")
    for case in SMOKE_CASES:
        d = res / case
        for f in ("case.json", "run_control.json", "run/scene.json", "run/run.json", "run/state.json",
                  "run/timeseries.csv", "run/production_profile.csv", "run/dump", "profiles.h5", "compare.json",
                  "profiles.png", "logs/lammps.log"):
            assert (d / f).exists(), f"{case}/{f}"
        for w in walls:
            assert (d / f"theory_{w}.h5").exists() and (d / f"theory_{w}_nudem.h5").exists()
        cmp = json.loads((d / "compare.json").read_text())
        assert set(cmp["theory"]) == {w + s for w in walls for s in ("", "_nudem")}
        # the neutral wall collapses to the homogeneous solution: it must always converge
        assert cmp["theory"]["neutral"]["converged"], cmp["theory"]["neutral"]["message"]
        # nu_bar of the two theory sources: the scene's and the DEM profile's mean concentration
        scene = json.loads((d / "run/scene.json").read_text())
        assert cmp["theory"]["neutral"]["nu_bar"] == pytest.approx(scene["nu_bar"], rel=1e-9)
        assert cmp["theory"]["neutral_nudem"]["nu_bar"] == pytest.approx(cmp["dem"]["nu_mean"], rel=1e-9)
    rows = list(csv.DictReader(open(res / "summary.csv")))
    assert len(rows) == len(SMOKE_CASES) * 6
    assert all(r_["cpu_seconds"] and float(r_["cpu_seconds"]) > 0 for r_ in rows)
    for f in ("stress_ratio", "slip_velocity", "slip_correction", "collapse_f1_f2", "temperature_time"):
        assert (res / "figures" / f"{f}.png").stat().st_size > 10_000
    fit = json.loads((res / "fit_slip_correction.json").read_text())
    assert fit["thesis"] == {"a": 7.3, "b": 8.6}
    ch5 = sorted((res / "theory_figures").glob("*.png"))
    assert len(ch5) >= 5, ch5
    # nothing left to do; and the report holds every plot
    r2 = smk("-n", "--cores", 2, "--directory", wd, "--configfile", SMOKE)
    assert "Nothing to be done" in r2.stdout + r2.stderr
    r3 = smk("--report", wd / "report.html", "--directory", wd, "--configfile", SMOKE, timeout=300)
    assert r3.returncode == 0, r3.stderr[-3000:]
    html = (wd / "report.html").read_text(errors="replace")
    assert (wd / "report.html").stat().st_size > 100_000
    for name in ("profiles.png", "stress_ratio.png", "slip_correction.png", "collapse_f1_f2.png",
                 "temperature_time.png", "summary.csv", ch5[0].name):
        assert name in html, name


def test_raised_t_max_and_new_slices_resume_the_run_without_a_new_scene(smoke_run, tmp_path):
    """Issue 9: raising dem.t_max and changing cg.slices schedules no scene job; the LAMMPS run continues from its
    checkpoint (t grows, the earlier chunks are kept as they were) and the profiles are rebuilt with the new slices."""
    from theory.profiles import read_profile

    wd, r, _ = smoke_run
    assert r.returncode == 0, r.stderr[-3000:]
    res = wd / "results" / "smoke"
    before = {c: json.loads((res / c / "run" / "state.json").read_text()) for c in SMOKE_CASES}
    early = {c: {f.name: f.read_bytes() for f in (res / c / "run" / "chunks").glob("ts.*.txt")} for c in SMOKE_CASES}
    more = tmp_path / "more.yaml"
    more.write_text("dem:\n  t_max: 90\ncg:\n  slices: 10\n")
    dry = smk("-n", "--cores", 2, "--directory", wd, "--configfile", SMOKE, more, check=True)
    c = job_counts(dry.stdout + dry.stderr)
    print("dry run after raising t_max and changing slices:", c)
    assert "scene" not in c and "case_params" not in c
    assert c["run_control"] == c["lammps"] == c["profiles"] == c["compare"] == len(SMOKE_CASES)
    r2 = smk("--cores", 2, "--directory", wd, "--configfile", SMOKE, more, "--until", "compare", timeout=600)
    assert r2.returncode == 0, r2.stderr[-4000:]
    grown = 0
    for case in SMOKE_CASES:
        st = json.loads((res / case / "run" / "state.json").read_text())
        b = before[case]
        assert st["chunks"][:len(b["chunks"])] == b["chunks"]          # the earlier chunks are kept as they were
        for name, data in early[case].items():
            assert (res / case / "run" / "chunks" / name).read_bytes() == data, name
        assert st["finished"] and st["control"]["t_max"] == 90
        dt = json.loads((res / case / "run" / "scene.json").read_text())["dt"]
        if b["status"] == "not_steady":      # more time: the transient goes on, then a new production window
            assert st["step"] > b["step"] and len(st["chunks"]) > len(b["chunks"])
            assert st["step"] * dt == pytest.approx(90, abs=1.0)
            assert st["superseded"][0]["dumps"] > 0 and st["production"]["t0"] > b["production"]["t0"]
            log = (res / case / "logs" / "lammps.log").read_text()
            assert "transient reopened" in log and re.search(r"resuming at chunk [1-9]", log)
            grown += 1
            print(f"{case}: t {b['step'] * dt:.1f} -> {st['step'] * dt:.1f} d/V, chunks {len(b['chunks'])} -> "
                  f"{len(st['chunks'])}")
        else:                                 # steady before: more time changes nothing
            assert st["step"] == b["step"]
        assert len(read_profile(res / case / "profiles.h5")["y"]) == 10
    assert grown >= 1


def test_missing_production_dumps_are_recomputed_from_the_checkpoint(smoke_run):
    """Products Snakemake removed (e.g. after a failed job) come back: the production window is run again from the
    checkpoint at its start and gives the same profile (every decision is a function of completed chunks)."""
    wd, r, _ = smoke_run
    d = wd / "results" / "smoke" / SMOKE_CASES[0] / "run"
    st0 = json.loads((d / "state.json").read_text())
    prof0 = (d / "production_profile.csv").read_text()
    n_dumps = len(list((d / "dump").glob("atoms.*")))
    shutil.rmtree(d / "dump")
    p = subprocess.run([sys.executable, "-m", "lammps_inputs", "run", str(d), "--control",
                        str(d.parent / "run_control.json")], env=env(), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "production rewound to its start" in p.stdout and "production dumps missing" in p.stdout
    st = json.loads((d / "state.json").read_text())
    assert st["finished"] and st["step"] == st0["step"] and st["production"]["step0"] == st0["production"]["step0"]
    assert len(list((d / "dump").glob("atoms.*"))) == n_dumps
    assert (d / "production_profile.csv").read_text() == prof0
    out = subprocess.run([sys.executable, "-m", "lammps_inputs", "status", str(wd / "results" / "smoke")],
                         env=env(), capture_output=True, text=True, check=True).stdout
    print(out)
    for case in SMOKE_CASES:
        assert re.search(rf"^{case}\s+finished: \w+\s+\d+ / \d+", out, re.M), out


def test_scene_rerun_with_the_same_scene_keys_keeps_the_run(smoke_run, tmp_path):
    """Only a scene key rebuilds a scene: rerunning the scene command on the same case.json (what a Snakemake code
    trigger or --forcerun scene does) keeps scene and LAMMPS run; another seed removes the old run first."""
    wd, r, _ = smoke_run
    case = wd / "results" / "smoke" / SMOKE_CASES[0]

    def scene_cmd(params, rundir):
        return subprocess.run([sys.executable, "-m", "lammps_inputs", "scene", "--params", str(params), "-o",
                               str(rundir), "--replace"], env=env(), capture_output=True, text=True, timeout=300)

    state = (case / "run" / "state.json").read_text()
    p = scene_cmd(case / "case.json", case / "run")
    assert p.returncode == 0 and "scene unchanged" in p.stdout, p.stdout + p.stderr
    assert (case / "run" / "state.json").read_text() == state
    copy_ = tmp_path / "run"
    shutil.copytree(case / "run", copy_)
    params = json.loads((case / "case.json").read_text())
    (tmp_path / "case.json").write_text(json.dumps(dict(params, seed=2)))
    p = scene_cmd(tmp_path / "case.json", copy_)
    assert p.returncode == 0 and "scene keys changed" in p.stdout, p.stdout + p.stderr
    assert not (copy_ / "state.json").exists() and json.loads((copy_ / "scene.json").read_text())["seed"] == 2
    # the local layout is fitted to the cores Snakemake grants (--cores {threads}); srun takes SLURM's layout
    p = subprocess.run([sys.executable, "-m", "lammps_inputs", "run", str(case / "run"), "--control",
                        str(case / "run_control.json"), "--ranks", "4", "--threads", "2", "--cores", "2"],
                       env=env(), capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "fitted to the 2 granted cores: ranks 2 x threads 1" in p.stdout, p.stdout
    assert "already finished" in p.stdout and (case / "run" / "state.json").read_text() == state


FUZZ_VALUES = ["not-a-valid-value", 0.5, 3, True, [1], {"k": 1}, None]


def _schema_leaves(node, path=()):
    for k, sub in node["properties"].items():
        if sub.get("type") == "object" and "properties" in sub:
            yield from _schema_leaves(sub, path + (k,))
        else:
            yield path + (k,), sub


def _valid(sub, value) -> bool:
    import jsonschema

    return jsonschema.Draft202012Validator(sub).is_valid(value)


def _wrong_type(sub):
    """A value of a JSON type the key does not accept at all."""
    import jsonschema

    for v in FUZZ_VALUES:
        types = {t for t in ("string", "number", "integer", "boolean", "array", "object", "null")
                 if jsonschema.Draft202012Validator({"type": t}).is_valid(v)}
        allowed = [b for b in _branches(sub) if _type_ok(b, types)]
        if not allowed:
            return v
    raise AssertionError(f"no wrong-type value for {sub}")


def _branches(sub):
    return sub["anyOf"] if "anyOf" in sub else [sub]


def _type_ok(branch, types) -> bool:
    if "enum" in branch:
        import jsonschema

        return any({t for t in types if jsonschema.Draft202012Validator({"type": t}).is_valid(e)} & types
                   for e in branch["enum"])
    t = branch.get("type")
    t = set(t) if isinstance(t, list) else {t} if t else set()
    return bool(t & types) or ("number" in t and "integer" in types)


def _out_of_range(sub):
    """Values of an accepted type outside the allowed range (one per bound of the schema)."""
    out = []
    for b in _branches(sub):
        if "enum" in b:
            out.append("no-such-choice" if isinstance(b["enum"][0], str) else 10**9)
        for lo in ("minimum", "exclusiveMinimum"):
            if lo in b:
                out.append(b[lo] - 1 if lo == "minimum" else b[lo])
        for hi in ("maximum", "exclusiveMaximum"):
            if hi in b:
                out.append(b[hi] + 1 if hi == "maximum" else b[hi])
        if b.get("type") == "array":
            if b.get("minItems"):
                out.append([])
            out += [[v] for v in _out_of_range(b["items"])]
        if b.get("type") == "string":
            if b.get("minLength"):
                out.append("")
            if b.get("pattern"):
                out.append("!! no match")
    return [v for v in out if not _valid(sub, v)]


def _fuzz_cases():
    schema = load_schema()
    out = []
    for path, sub in _schema_leaves(schema):
        out.append((path, "wrong type", _wrong_type(sub)))
        out += [(path, "out of range", v) for v in _out_of_range(sub)]
    return out


def test_config_fuzz_every_schema_key_refused_naming_it():
    """Generated from the schema: for every key, a value of a wrong type and every out-of-range value (one per bound)
    are refused by the Snakefile's own validation (snakemake.utils.validate, at parse time: before any job), and the
    message names the key."""
    from snakemake.utils import validate

    fuzz = _fuzz_cases()
    keys = {p for p, _, _ in fuzz}
    n_leaf = sum(1 for _ in _schema_leaves(load_schema()))
    assert len(keys) == n_leaf
    no_range = sorted(".".join(p) for p in keys if not any(q == p and k == "out of range" for q, k, _ in fuzz))
    print(f"config fuzz: {len(fuzz)} cases over {n_leaf} schema keys ({len(fuzz) - n_leaf} out-of-range values; "
          f"keys without a range: {no_range})")
    assert len(fuzz) >= 2 * n_leaf - len(no_range) and set(no_range) <= {"theory_figures", "chapter6_finished_only",  # booleans
                                                                  "chapter6_linear_start"}  # a path, "" = off
    for path, kind, value in fuzz:
        cfg = _merged(yaml.safe_load(SMOKE.read_text()))
        node = cfg
        for k in path[:-1]:
            node = node.setdefault(k, {})
        node[path[-1]] = copy.deepcopy(value)
        key = ".".join(path)
        with pytest.raises(cases.ConfigError) as ei:
            cases.validate_config(cfg, validate)
        assert key in str(ei.value), (key, kind, value, str(ei.value))


def test_nu_bar_per_psi():
    cfg = _merged({"psi": ["pi/5", "pi/3"], "scene": {"nu_bar": {"pi/5": 0.45, "pi/3": 0.44}}})
    cs = cases.cases(cases.validate_config(cfg))
    assert sorted({p["nu_bar"] for p in cs.values()}) == [0.44, 0.45]
    with pytest.raises(cases.ConfigError, match=r"scene.nu_bar: no entry for psi \['pi/3'\]"):
        cases.validate_config(_merged({"psi": ["pi/5", "pi/3"], "scene": {"nu_bar": {"pi/5": 0.45}}}))
    with pytest.raises(cases.ConfigError, match=r"scene.nu_bar"):
        cases.validate_config(_merged({"scene": {"nu_bar": {"pi/5": 0.7}}}))


def test_failed_case_is_reported_and_others_finish(tmp_path):
    wd = tmp_path
    smk("--cores", 2, "--directory", wd, "--configfile", SMOKE, "--until", "scene", check=True)
    bad, good = SMOKE_CASES[1], SMOKE_CASES[0]
    (wd / "results" / "smoke" / bad / "run" / "data.couette").write_text("this is not a LAMMPS data file\n")
    r = smk("--cores", 2, "--directory", wd, "--configfile", SMOKE, "--keep-going", timeout=600)
    out = r.stdout + r.stderr
    assert r.returncode != 0
    assert re.search(r"Error in rule lammps:.*?" + re.escape(f"{bad}/logs/lammps.log"), out, re.S)
    log = (wd / "results" / "smoke" / bad / "logs" / "lammps.log").read_text()
    assert "ERROR" in log.upper()
    g = wd / "results" / "smoke" / good
    assert (g / "compare.json").exists() and (g / "profiles.png").exists()
    assert not (wd / "results" / "smoke" / bad / "run" / "run.json").exists()
    assert not (wd / "results" / "smoke" / "summary.csv").exists()


def test_kill_and_rerun_does_not_redo_finished_cases(tmp_path):
    wd = tmp_path
    cmd = [SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "--cores", "1", "--directory", str(wd), "--configfile",
           str(SMOKE)]
    p = subprocess.Popen(cmd, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    res = wd / "results" / "smoke"
    done = None
    t0 = time.time()
    try:
        # wait until one case has finished its LAMMPS run and the other has checkpointed a chunk
        while time.time() - t0 < 400 and p.poll() is None:
            fin = [c for c in SMOKE_CASES if (res / c / "run" / "production_profile.csv").exists()]
            other = [c for c in SMOKE_CASES if c not in fin]
            if fin and other:
                rj = res / other[0] / "run" / "run.json"
                if rj.exists():
                    try:
                        if len(json.loads(rj.read_text()).get("chunks", [])) >= 1:
                            done = fin[0]
                            break
                    except ValueError:
                        pass
            time.sleep(0.2)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    assert done is not None, "could not catch the workflow between the two LAMMPS runs"
    killed = [c for c in SMOKE_CASES if c != done][0]
    run_before = (res / done / "run" / "run.json").read_text()
    from lammps_inputs.status import case_status

    row = case_status(res / killed)            # the status command's row of the interrupted run
    assert row["phase"].startswith(("transient", "production")) and row["t"] > 0 and row["cpu_s"] > 0, row
    assert row["eta_s"] is not None and row["eta_s"] > 0, row
    # a hard kill leaves Snakemake's lock behind; --unlock is the documented way to clear it
    smk("--unlock", "--directory", wd, "--configfile", SMOKE, check=True)
    r = smk("--cores", 2, "--directory", wd, "--configfile", SMOKE, "--rerun-incomplete", timeout=600)
    assert r.returncode == 0, r.stderr[-4000:]
    out = r.stdout + r.stderr
    c = job_counts(out)
    assert c.get("lammps", 0) == 1 and c.get("scene", 0) == 0
    assert (res / done / "run" / "run.json").read_text() == run_before  # finished case untouched
    log = (res / killed / "logs" / "lammps.log").read_text()
    assert re.search(r"resuming at chunk [1-9]", log), log[-2000:]
    assert (res / "summary.csv").exists()


def test_near_slip_theory_is_returned_with_its_flag(tmp_path):
    """e = 0.2 with the corrected slip: the theory returns its near-perfect-slip solution (no threshold refusal,
    issue 10) with the flag and the bulk shear in the file, and the workflow carries on. (A theory that does not
    converge is recorded, not fatal: granpost.compare.record_theory_failure, tests/test_compare.py.)"""
    cfg = tmp_path / "e02.yaml"
    cfg.write_text("e: [0.2]\ntheory:\n  walls: [corrected, neutral]\n")
    r = smk("--cores", 2, "--directory", tmp_path, "--configfile", SMOKE, cfg, "--until", "theory_scene",
            timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    from granpost.compare import theory_converged
    from theory.profiles import read_profile

    d = tmp_path / "results" / "smoke" / "e0.200_psipi5_s1"
    p = read_profile(d / "theory_corrected.h5")
    assert theory_converged(p) and bool(p.attrs["near_perfect_slip"])
    assert 0 < float(p.attrs["bulk_shear"]) < 0.01
    n = read_profile(d / "theory_neutral.h5")
    assert theory_converged(n) and not bool(n.attrs["near_perfect_slip"])


def test_lammps_layout_fits_the_granted_cores():
    # --cores 2 with ranks 4 x threads 2 requested: the local LAMMPS job must start at most 2 processes x threads
    # (the job passes --cores {threads}, the cores Snakemake granted; the runner's CLI fits the layout to them,
    # except under srun, where SLURM's allocation is the layout)
    assert cases.fit_layout(4, 2, 2) == (2, 1)
    assert cases.fit_layout(1, 4, 2) == (1, 2)
    assert cases.fit_layout(2, 2, 8) == (2, 2)
    assert cases.fit_layout(3, 1, 1) == (1, 1)
    src = (ROOT / "workflow/rules/common.smk").read_text()
    assert "--cores {threads}" in src
    assert "fit_layout(" in (ROOT / "lammps_inputs/__main__.py").read_text()


def test_no_sys_path_edits_and_no_run_blocks():
    """Every rule calls a command line; nothing edits sys.path to import the project's modules."""
    files = [ROOT / "Snakefile", *sorted((ROOT / "workflow/rules").glob("*.smk"))]
    assert len(files) >= 6
    for f in files + sorted((ROOT / "benchmarks").glob("*.py")):
        assert "sys.path.insert" not in f.read_text(), f
    for f in files:
        assert not re.search(r"^\s*run:\s*$", f.read_text(), re.M), f"{f}: a run: block"
    assert 'include: "workflow/rules/common.smk"' in (ROOT / "Snakefile").read_text()
