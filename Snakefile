# Granular Couette flows: DEM (LAMMPS) against kinetic theory, case by case.
#
#   ./run snakemake --cores 2                                  default config.yaml (3 cases, psi = pi/5)
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml the thesis's Ch. 6 sweep
#   ./run snakemake --report report.html                       self-contained report with every plot
#   ./run snakemake --cores 2 theory_figures                   chapter-5 theory-only figures
#
# This file only wires the packages (command lines: docs/CONTRACTS.md); no physics here.
# Per case:  case.json -> scene -> LAMMPS run (resumable) -> profiles.h5
#            theory_<wall>.h5 (scene nu_bar), theory_<wall>_nudem.h5 (mean nu of the DEM profile)
#            -> compare.json -> profiles.png;  across cases: summary.csv + Ch. 6 figures.
import json
import subprocess
import sys
from pathlib import Path

from snakemake.utils import validate, min_version

min_version("8.0")
sys.path.insert(0, str(Path(workflow.basedir) / "workflow"))
import cases as _cases  # noqa: E402  (workflow/cases.py)

configfile: str(Path(workflow.basedir) / "config.yaml")

try:
    _cases.validate_config(config, validate)
except _cases.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

R = config["results"]
CASES = _cases.cases(config)
WALLS = config["theory"]["walls"]
# theory solution labels: "<wall>" at the scene's nu_bar, "<wall>_nudem" at the DEM profile's mean nu
THEORY_LABELS = [w + suf for w in WALLS for src, suf in (("scene", ""), ("dem", "_nudem"))
                 if src in config["theory"]["nu_bar_sources"]]
DEM = config["dem"]
TH = config["theory"]
FIGURES = ["stress_ratio", "slip_velocity", "slip_correction", "collapse_f1_f2", "temperature_time"]

wildcard_constraints:
    case="|".join(map(lambda s: s.replace(".", r"\."), CASES)) or "NO_CASES",
    wall="|".join(WALLS),

localrules: all, case_params, summary


rule all:
    input:
        f"{R}/summary.csv",
        f"{R}/fit_slip_correction.json",
        expand(f"{R}/figures/{{fig}}.png", fig=FIGURES),
        expand(f"{R}/{{case}}/profiles.png", case=CASES),
        ([f"{R}/theory_figures"] if config["theory_figures"] else []),


rule case_params:
    """The case's parameters (scene + dem + cg keys of the contract) as the scene generator reads them."""
    output:
        f"{R}/{{case}}/case.json",
    params:
        p=lambda wc: CASES[wc.case],
    run:
        _cases.write_case_json(params.p, output[0])


rule scene:
    input:
        f"{R}/{{case}}/case.json",
    output:
        scene=f"{R}/{{case}}/run/scene.json",
        deck=f"{R}/{{case}}/run/in.couette",
        data=f"{R}/{{case}}/run/data.couette",
    params:
        rundir=f"{R}/{{case}}/run",
    log:
        f"{R}/{{case}}/logs/scene.log",
    shell:
        # a new scene invalidates any old checkpoint in the run folder
        "rm -rf {params.rundir} && "
        "python -m lammps_inputs scene --params {input} -o {params.rundir} > {log} 2>&1"


def _layout(granted):
    # a dry run (also of the slurm profile) runs no job and shows the configured layout
    if workflow.local_exec and not workflow.remote_exec and not workflow.dryrun:
        return _cases.fit_layout(DEM["ranks"], DEM["threads"], granted)
    return DEM["ranks"], DEM["threads"]


rule lammps:
    """Runs LAMMPS until steady + production window; the runner resumes from its last checkpoint,
    so an interrupted or failed job restarts where it stopped."""
    input:
        scene=f"{R}/{{case}}/run/scene.json",
        deck=f"{R}/{{case}}/run/in.couette",
    output:
        done=touch(f"{R}/{{case}}/run.done"),
    params:
        rundir=f"{R}/{{case}}/run",
        # run here: fitted to the cores snakemake grants (it lowers `threads` to --cores), never
        # oversubscribed; on a cluster (slurm executor, or inside its job) the configured layout
        ranks=lambda wc, threads: _layout(threads)[0],
        omp=lambda wc, threads: _layout(threads)[1],
    threads: DEM["ranks"] * DEM["threads"]
    resources:
        tasks=DEM["ranks"],
        cpus_per_task=DEM["threads"],
    log:
        f"{R}/{{case}}/logs/lammps.log",
    shell:
        "python -m lammps_inputs run {params.rundir} --ranks {params.ranks} --threads {params.omp} >> {log} 2>&1"


rule profiles:
    input:
        f"{R}/{{case}}/run.done",
    output:
        f"{R}/{{case}}/profiles.h5",
    params:
        rundir=f"{R}/{{case}}/run",
        slices=config["cg"]["slices"],
    log:
        f"{R}/{{case}}/logs/profiles.log",
    shell:
        "python -m granpost profile {params.rundir} -o {output} --slices {params.slices} > {log} 2>&1"


def _scene(path):
    return json.loads(Path(path).read_text())


def _theory_cmd(wc, scene, nu_bar, out):
    """Theory command line with the scene's realized e, psi, H (scene.json), never the requested ones."""
    cmd = (f"python -m theory couette --e {float(scene['e'])!r} --psi {float(scene['psi'])!r} "
           f"--nu-bar {float(nu_bar)!r} --H {float(scene['H'])!r} --wall {wc.wall}")
    if wc.wall == "corrected":
        cmd += f" --slip-a {TH['slip_a']!r} --slip-b {TH['slip_b']!r}"
    cmd += f" --dissipation-prefactor {_cases.dissipation_prefactor(TH['dissipation_prefactor'])!r} --g0 {TH['g0']}"
    return cmd + f" -o {out}"


def _solve_theory(wc, scene, nu_bar, source, out, log):
    """Run the theory CLI; a failure (no steady solution, solver error) is recorded, not raised."""
    from granpost.compare import record_theory_failure

    cmd = _theory_cmd(wc, scene, nu_bar, out)
    try:
        shell(cmd + f" > {log} 2>&1")
    except subprocess.CalledProcessError as exc:
        record_theory_failure(out, log, cmd, returncode=exc.returncode, wall=wc.wall, nu_bar=nu_bar,
                              nu_bar_source=source)


rule theory_scene:
    """Theory at the scene's realized nu_bar (from scene.json); needs no DEM run."""
    input:
        scene=f"{R}/{{case}}/run/scene.json",
    output:
        f"{R}/{{case}}/theory_{{wall}}.h5",
    params:
        th=TH,
    log:
        f"{R}/{{case}}/logs/theory_{{wall}}.log",
    run:
        sc = _scene(input.scene)
        _solve_theory(wildcards, sc, sc["nu_bar"], "scene", output[0], log[0])


rule theory_dem:
    """Theory at the mean concentration of the DEM profile itself (as the thesis does at large bumpiness)."""
    input:
        dem=f"{R}/{{case}}/profiles.h5",
        scene=f"{R}/{{case}}/run/scene.json",
    output:
        f"{R}/{{case}}/theory_{{wall}}_nudem.h5",
    params:
        th=TH,
    log:
        f"{R}/{{case}}/logs/theory_{{wall}}_nudem.log",
    run:
        from granpost.compare import dem_mean_nu

        sc = _scene(input.scene)
        _solve_theory(wildcards, sc, dem_mean_nu(input.dem, float(sc["H"])), "dem", output[0], log[0])


rule compare:
    input:
        dem=f"{R}/{{case}}/profiles.h5",
        theory=expand(f"{R}/{{{{case}}}}/theory_{{label}}.h5", label=THEORY_LABELS),
        case=f"{R}/{{case}}/case.json",
        done=f"{R}/{{case}}/run.done",
    output:
        f"{R}/{{case}}/compare.json",
    params:
        casedir=f"{R}/{{case}}",
        g0=TH["g0"],
    log:
        f"{R}/{{case}}/logs/compare.log",
    shell:
        "python -m granpost.compare case {params.casedir} --g0 {params.g0} -o {output} > {log} 2>&1"


rule plot_case:
    input:
        cmp=f"{R}/{{case}}/compare.json",
    output:
        report(
            f"{R}/{{case}}/profiles.png",
            caption="workflow/report/profiles.rst",
            category="Profiles per case",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "nu, u, T"},
        ),
    params:
        casedir=f"{R}/{{case}}",
    log:
        f"{R}/{{case}}/logs/plot_case.log",
    shell:
        "python -m granpost.plots case {params.casedir} -o {output} > {log} 2>&1"


rule summary:
    input:
        expand(f"{R}/{{case}}/compare.json", case=CASES),
    output:
        report(f"{R}/summary.csv", caption="workflow/report/summary.rst", category="Summary",
               labels={"table": "summary.csv"}),
    log:
        f"{R}/logs/summary.log",
    shell:
        "python -m granpost.compare summary {input} -o {output} > {log} 2>&1"


rule figures:
    input:
        expand(f"{R}/{{case}}/compare.json", case=CASES),
    output:
        figs=[report(f"{R}/figures/{fig}.png", caption=f"workflow/report/{fig}.rst",
                     category="Across cases (thesis Ch. 6)", labels={"figure": fig}) for fig in FIGURES],
        fit=report(f"{R}/fit_slip_correction.json", caption="workflow/report/fit.rst",
                   category="Across cases (thesis Ch. 6)", labels={"figure": "fit exp(a - b e)"}),
    params:
        outdir=f"{R}/figures",
        a=TH["slip_a"],
        b=TH["slip_b"],
        g0=TH["g0"],
    log:
        f"{R}/logs/figures.log",
    shell:
        "python -m granpost.plots across {input} -o {params.outdir} --fit {output.fit} "
        "--thesis-a {params.a} --thesis-b {params.b} --g0 {params.g0} > {log} 2>&1"


include: "workflow/rules/chapter6.smk"


rule theory_figures:
    """Chapter-5 theory-only figures (python -m theory figures)."""
    output:
        report(directory(f"{R}/theory_figures"), patterns=["{name}.png"],
               caption="workflow/report/theory_figures.rst", category="Theory only (thesis Ch. 5)"),
    log:
        f"{R}/logs/theory_figures.log",
    shell:
        "python -m theory figures -o {output} > {log} 2>&1"
