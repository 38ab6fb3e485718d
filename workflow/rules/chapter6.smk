# Thesis Chapter 6 from the cases of this configuration (granpost.chapter6), and the shipped results.
#
#   snakemake --cores 2 --configfile configs/thesis.yaml ship     -> <ship_dir> (default docs/results/thesis):
#       chapter6.h5 (every case, small), fig6_3.png ... fig6_12.png, summary.csv, fit_slip_correction.json,
#       provenance.json; with chapter6_linear_start=<results of configs/thesis_linear.yaml> also chapter6_linear.h5,
#       fig6_3_linear.png (Fig. 6.3 from the linear start) and linear_start.csv
#   snakemake ... chapter6                                        -> <results>/chapter6/ (the same, not shipped)
#
# Per case: profiles_fine.h5 (twice the slices: Fig. 6.4 and the slice-thickness check of u_w).  Seed replicas
# of one scene (scene.seeds with more than one seed) are combined by `python -m granpost combine` (errors
# calibrated on the replica scatter) into <results>/combined/<group>/.  The slip-correction fit (DEM only) gives
# the "calibrated" theory of Fig. 6.8 (theory wall "corrected" with our a, b), per case in <case>/chapter6/.
# Uses R, CASES, TH, THEORY_LABELS, config and _cases from the Snakefile; only wires (docs/CONTRACTS.md).
import json as _json6
import shlex as _shlex6

SHIP = config.get("ship_dir", "docs/results/thesis")
FINE_SLICES = 2 * int(config["cg"]["slices"])
CH6 = f"{R}/chapter6"
EXTRA6 = list(config.get("chapter6_extra_cases", []))  # case folders of other runs (Fig. 6.11 disordered walls)
# chapter6_finished_only: Chapter 6 / ship from the cases whose LAMMPS run has finished when the DAG is built (a
# sweep that ran out of time, or whose case failed, e.g. a scene that cannot start); the others are collected
# with --partial and drawn as absent with their status (running, not run, no scene), a group left with one
# finished seed uses that seed alone.  Off (default): every configured case is an input.
PARTIAL6 = bool(config.get("chapter6_finished_only", False))
# chapter6_linear_start: the results folder of a linear-start run of the thesis scenes (configs/thesis_linear.yaml);
# the status and time series of its case folders, finished or still running, -> <results>/chapter6/chapter6_linear.h5
# -> fig6_3_linear.png + linear_start.csv (Fig. 6.3 from the thesis's start) in chapter6 and ship.
LIN6 = str(config.get("chapter6_linear_start", "") or "")
LIN6_CASES = sorted(str(p.parent) for p in Path(LIN6).glob("*/case.json")) if LIN6 else []
if LIN6 and not LIN6_CASES:
    raise WorkflowError(f"chapter6_linear_start = {LIN6!r}: no case folder (<case>/case.json) there")
LIN6_H5 = [f"{R}/chapter6/chapter6_linear.h5"] if LIN6 else []
LIN6_OPT = f"--linear-start {R}/chapter6/chapter6_linear.h5" if LIN6 else ""
# chapter6_parts: chapter6.h5 files of earlier sweeps (e.g. docs/results/thesis/parts/thesis.h5) merged with this
# configuration's collection (its groups win), the calibrated theory re-solved with the fit over the union
# (python -m granpost.chapter6 merge --recalibrate) -> <results>/chapter6/chapter6_merged.h5, which chapter6 and
# ship then draw.  The ship folder keeps each configuration's own collection as parts/<chapter6_part>.h5.
PARTS6 = [str(q) for q in config.get("chapter6_parts", [])]
PART6 = str(config.get("chapter6_part") or Path(R).name)
_PARTS_DIR = Path(SHIP, "parts").resolve()
for _q in PARTS6:
    if not Path(_q).is_file():
        raise WorkflowError(f"chapter6_parts: {_q!r} is not a file (a shipped collection {SHIP}/parts/<name>.h5)")
    if Path(_q).resolve().parent != _PARTS_DIR:
        raise WorkflowError(f"chapter6_parts: {_q!r} is not in {SHIP}/parts/ (ship_dir's parts, where each sweep's own "
                            f"collection is shipped with its provenance): copy it there with its <name>.json first")
    if Path(_q).resolve() == Path(SHIP, "parts", f"{PART6}.h5").resolve():
        raise WorkflowError(f"chapter6_parts: {_q!r} is this configuration's own part (chapter6_part = {PART6!r}), "
                            f"which ship rewrites: give this run another chapter6_part")
H5_6 = f"{CH6}/chapter6_merged.h5" if PARTS6 else f"{CH6}/chapter6.h5"


# the calibrated theory at the same nu_bar sources as every other theory (theory.nu_bar_sources)
CALIBRATED_SUFFIXES = [suf for src, suf in (("scene", ""), ("dem", "_nudem")) if src in TH["nu_bar_sources"]]


def _finished6(c):
    try:
        return bool(_json6.loads(Path(f"{R}/{c}/run/run.json").read_text()).get("finished"))
    except (OSError, ValueError):
        return False


CASES6 = [c for c in CASES if not PARTIAL6 or _finished6(c)]
COLLECT6 = "--partial " if PARTIAL6 else ""


def _group6(p):
    lab = str(p["psi_label"]).replace("/", "").replace("*", "").replace(" ", "")
    wall = p.get("wall", "hex")
    return f"e{float(p['e']):.3f}_psi{lab}" + ("" if wall in ("hex", None) else f"_{wall}")


GROUPS6 = {}
for _name in CASES6:
    GROUPS6.setdefault(_group6(CASES[_name]), []).append(_name)
COMBINED6 = {g: cs for g, cs in GROUPS6.items() if len(cs) > 1}


def _ch6_inputs(wc=None):
    ins = []
    for c in CASES6:
        ins += [f"{R}/{c}/run/run.json", f"{R}/{c}/run/timeseries.csv", f"{R}/{c}/profiles.h5",
                f"{R}/{c}/profiles_fine.h5"]
    for g in COMBINED6:
        ins += [f"{R}/combined/{g}/profiles.h5", f"{R}/combined/{g}/profiles_fine.h5"]
    return ins


rule profiles_fine:
    """The case coarse-grained at twice the slices (Fig. 6.4; u_w must not depend on the slice thickness)."""
    input:
        scene=f"{R}/{{case}}/run/scene.json",
        deck=f"{R}/{{case}}/run/in.couette",
        run=f"{R}/{{case}}/run/run.json",
        series=f"{R}/{{case}}/run/timeseries.csv",
        dumps=f"{R}/{{case}}/run/dump",
    output:
        f"{R}/{{case}}/profiles_fine.h5",
    params:
        rundir=f"{R}/{{case}}/run",
        slices=FINE_SLICES,
    log:
        f"{R}/{{case}}/logs/profiles_fine.log",
    shell:
        "python -m granpost profile {params.rundir} -o {output} --slices {params.slices} --no-progress > {log} 2>&1"


rule combine_seeds:
    """Seed replicas of one scene -> one profile with replica-calibrated errors (granpost.replicas)."""
    input:
        lambda wc: [f"{R}/{c}/{wc.which}.h5" for c in COMBINED6[wc.group]],
    output:
        f"{R}/combined/{{group}}/{{which}}.h5",
    wildcard_constraints:
        group="|".join(COMBINED6) or "NO_GROUPS",
        which="profiles|profiles_fine",
    log:
        f"{R}/logs/combine_{{group}}_{{which}}.log",
    shell:
        "python -m granpost combine {input} -o {output} > {log} 2>&1"


rule slip_fit:
    """ln R = a - b e over the steady cases per psi (DEM only), replica-calibrated errors."""
    input:
        _ch6_inputs,
    output:
        f"{CH6}/fit_dem.json",
    params:
        dirs=[f"{R}/{c}" for c in CASES6],
        combined=f"{R}/combined",
    log:
        f"{R}/logs/slip_fit.log",
    shell:
        "python -m granpost.chapter6 fit {params.dirs} --combined-dir {params.combined} -o {output} > {log} 2>&1"


rule theory_calibrated:
    """The theory with the slip correction (6.29) at OUR fitted a, b of the case's psi (Fig. 6.8), at the scene's
    nu_bar; a missing fit or a failed solve is recorded (converged=False + message), never an error."""
    input:
        fit=f"{CH6}/fit_dem.json",
        scene=f"{R}/{{case}}/run/scene.json",
    output:
        f"{R}/{{case}}/chapter6/theory_calibrated.h5",
    log:
        f"{R}/{{case}}/logs/theory_calibrated.log",
    params:
        opts=f"--dissipation-prefactor {_cases.dissipation_prefactor(TH['dissipation_prefactor'])!r} --g0 {TH['g0']}",
    shell:
        "python -m granpost.chapter6 theory-calibrated --fit {input.fit} --scene {input.scene} {params.opts} "
        "--log {log} -o {output}"


rule theory_calibrated_dem:
    """The same at the DEM profile's mean concentration on [0, H] (the comparison issue 14 Q6 asks for)."""
    input:
        fit=f"{CH6}/fit_dem.json",
        scene=f"{R}/{{case}}/run/scene.json",
        dem=f"{R}/{{case}}/profiles.h5",
    output:
        f"{R}/{{case}}/chapter6/theory_calibrated_nudem.h5",
    log:
        f"{R}/{{case}}/logs/theory_calibrated_nudem.log",
    params:
        opts=f"--dissipation-prefactor {_cases.dissipation_prefactor(TH['dissipation_prefactor'])!r} --g0 {TH['g0']}",
    shell:
        "python -m granpost.chapter6 theory-calibrated --fit {input.fit} --scene {input.scene} --dem {input.dem} "
        "{params.opts} --log {log} -o {output}"


rule chapter6_collect:
    input:
        _ch6_inputs,
        expand(f"{R}/{{case}}/theory_{{label}}.h5", case=CASES6, label=THEORY_LABELS),
        expand(f"{R}/{{case}}/chapter6/theory_calibrated{{sfx}}.h5", case=CASES6, sfx=CALIBRATED_SUFFIXES),
        [f"{d}/profiles.h5" for d in EXTRA6],
    output:
        f"{CH6}/chapter6.h5",
    params:
        dirs=[f"{R}/{c}" for c in CASES] + EXTRA6,
        combined=f"{R}/combined",
    log:
        f"{R}/logs/chapter6_collect.log",
    shell:
        "python -m granpost.chapter6 collect {params.dirs} " + COLLECT6 + "--combined-dir {params.combined} -o {output} "
        "> {log} 2>&1"


def _ch6_render_outputs(d, linear=False):
    from granpost.chapter6 import FIGURES, LINEAR_FIGURE, LINEAR_TABLE

    lin = [f"{d}/{LINEAR_FIGURE}.png", f"{d}/{LINEAR_TABLE}"] if linear else []
    return [f"{d}/{f}.png" for f in FIGURES] + [f"{d}/summary.csv", f"{d}/fit_slip_correction.json",
                                                 f"{d}/results.md"] + lin


def _lin6_inputs(wc=None):
    """The linear-start case files that exist now (a run in progress is read as it stands: its time series grows
    chunk by chunk, its run.json appears when it ends; either change reruns chapter6_linear)."""
    return [f"{c}/{f}" for c in LIN6_CASES for f in ("case.json", "run/run.json", "run/timeseries.csv")
            if Path(c, f).exists()]


rule chapter6_linear:
    """Status and time series of the linear-start runs (chapter6_linear_start) -> chapter6_linear.h5 (no profiles)."""
    input:
        _lin6_inputs,
    output:
        f"{CH6}/chapter6_linear.h5",
    params:
        dirs=LIN6_CASES,
    log:
        f"{R}/logs/chapter6_linear.log",
    shell:
        "python -m granpost.chapter6 collect {params.dirs} --series-only -o {output} > {log} 2>&1"


# Fig. 6.5 draws the homogeneous-shear points beside the slices: those of chapter6_homogeneous (a summary.csv of
# another run), else this config's homogeneous: section when it has points
_HOMOG65 = [config["chapter6_homogeneous"]] if config.get("chapter6_homogeneous") else \
    [f"{HR}/summary.csv"] if HPOINTS else []
_HOMOG65_OPT = f"--homogeneous {_HOMOG65[0]}" if _HOMOG65 else ""


rule chapter6_merge:
    """This configuration's chapter6.h5 merged with chapter6_parts (its groups win), the calibrated theory of every
    group re-solved with the slip fit over the union."""
    input:
        parts=PARTS6,
        own=f"{CH6}/chapter6.h5",
    output:
        f"{CH6}/chapter6_merged.h5",
    params:
        opts=f"--dissipation-prefactor {_cases.dissipation_prefactor(TH['dissipation_prefactor'])!r} --g0 {TH['g0']}",
        logdir=f"{R}/logs/chapter6_merge",
        names=[Path(q).name for q in PARTS6] + [f"{PART6}.h5"],
    log:
        f"{R}/logs/chapter6_merge.log",
    threads: 2
    shell:
        "python -m granpost.chapter6 merge {input.parts} {input.own} --names {params.names} {params.opts} "
        "--workers {threads} --log-dir {params.logdir} -o {output} > {log} 2>&1"


rule chapter6:
    """Figures, summary and fit from chapter6.h5 (merged with chapter6_parts, if any; and the homogeneous summary, if
    configured), in <results>/chapter6/."""
    input:
        h5=H5_6,
        homogeneous=_HOMOG65,
        linear=LIN6_H5,
    output:
        _ch6_render_outputs(CH6, bool(LIN6)),
    params:
        outdir=CH6,
        g0=TH["g0"],
        homogeneous=_HOMOG65_OPT,
        linear=LIN6_OPT,
    log:
        f"{R}/logs/chapter6_render.log",
    shell:
        "python -m granpost.chapter6 render {input.h5} -o {params.outdir} --g0 {params.g0} {params.homogeneous} "
        "{params.linear} > {log} 2>&1"


rule ship:
    """The shipped results: <ship_dir>/ chapter6.h5 (merged with chapter6_parts, if any), figures, summary.csv,
    fit_slip_correction.json, provenance.json, and this configuration's own collection as parts/<chapter6_part>.h5."""
    input:
        h5=H5_6,
        own=f"{CH6}/chapter6.h5",
        homogeneous=_HOMOG65,
        linear=LIN6_H5,
    output:
        h5=f"{SHIP}/chapter6.h5",
        part=f"{SHIP}/parts/{PART6}.h5",
        part_provenance=f"{SHIP}/parts/{PART6}.json",
        prov=f"{SHIP}/provenance.json",
        rendered=_ch6_render_outputs(SHIP, bool(LIN6)),
        linear=[f"{SHIP}/chapter6_linear.h5"] if LIN6 else [],
    params:
        outdir=SHIP,
        g0=TH["g0"],
        config_json=_shlex6.quote(_json6.dumps(config, default=str)),
        homogeneous=_HOMOG65_OPT,
        linear=LIN6_OPT,
        part=PART6,
    log:
        f"{R}/logs/ship.log",
    shell:
        "python -m granpost.chapter6 ship {input.h5} -o {params.outdir} --g0 {params.g0} {params.homogeneous} "
        "{params.linear} --part {params.part} {input.own} --config-json {params.config_json} > {log} 2>&1"


rule chapter6_partial:
    """Mid-sweep look: whatever cases have a profile now, the others drawn as absent with their status
    (snakemake chapter6_partial --forcerun chapter6_partial); <results>/chapter6_partial/."""
    output:
        h5=f"{R}/chapter6_partial/chapter6.h5",
        rendered=_ch6_render_outputs(f"{R}/chapter6_partial"),
    params:
        outdir=f"{R}/chapter6_partial",
        dirs=[f"{R}/{c}" for c in CASES] + EXTRA6,
        combined=f"{R}/combined",
        g0=TH["g0"],
    log:
        f"{R}/logs/chapter6_partial.log",
    shell:
        "python -m granpost.chapter6 collect {params.dirs} --partial --combined-dir {params.combined} -o {output.h5} "
        "> {log} 2>&1 && python -m granpost.chapter6 render {output.h5} -o {params.outdir} --g0 {params.g0} >> {log} 2>&1"
