# Homogeneous simple shear (Lees-Edwards) points: config section `homogeneous:` -> one LAMMPS run per point
# (resumable chunks) -> point.h5 (granpost.homogeneous) -> summary.csv + chapter-5 figures.
# Target `homogeneous`; part of `all` when the section has points. Wiring only (docs/CONTRACTS.md).
import json as _hjson
import shlex as _hshlex

from granpost.homogeneous import REPLICA_SEEDS_FILE as _HOMOG_SEEDS
from lammps_inputs.homogeneous import points_from_config as _homog_points

HR = f"{config['results']}/homogeneous"
HPOINTS = _homog_points(config["homogeneous"])

localrules: homogeneous, homogeneous_params, homogeneous_summary

wildcard_constraints:
    hpoint="|".join(map(lambda s: s.replace(".", r"\."), HPOINTS)) or "NO_HOMOGENEOUS_POINTS",


rule homogeneous:
    """Every homogeneous point, its summary and figures."""
    input:
        f"{HR}/summary.csv",
        f"{HR}/figures",


rule homogeneous_params:
    output:
        f"{HR}/{{hpoint}}/params.json",
    params:
        pt=lambda wc: _hshlex.quote(_hjson.dumps(HPOINTS[wc.hpoint])),
    shell:
        "python -m lammps_inputs.homogeneous params {params.pt} -o {output}"


rule homogeneous_run:
    """One LAMMPS process (in-process Python module, one core); resumes from its last chunk."""
    input:
        f"{HR}/{{hpoint}}/params.json",
    output:
        f"{HR}/{{hpoint}}/state.json",
    log:
        f"{HR}/{{hpoint}}/run.log",
    threads: 1
    shell:
        "python -m lammps_inputs.homogeneous run {HR}/{wildcards.hpoint} --params {input} > {log} 2>&1"


rule homogeneous_measure:
    input:
        f"{HR}/{{hpoint}}/state.json",
    output:
        f"{HR}/{{hpoint}}/point.h5",
    shell:
        "python -m granpost.homogeneous point {HR}/{wildcards.hpoint} -o {output}"


rule homogeneous_summary:
    """Seeds combined; every error x max(1, F) of its nu band, F from the seed replicas (the run's own and the
    shipped per-seed file granpost.homogeneous.REPLICA_SEEDS_FILE); raw errors in <q>_err_block."""
    input:
        points=expand(f"{HR}/{{hpoint}}/point.h5", hpoint=HPOINTS),
        calibration=str(_HOMOG_SEEDS),
    output:
        f"{HR}/summary.csv",
    shell:
        "python -m granpost.homogeneous summary {input.points} -o {output} --calibration {input.calibration}"


rule homogeneous_figures:
    input:
        f"{HR}/summary.csv",
    output:
        directory(f"{HR}/figures"),
    shell:
        "python -m granpost.homogeneous_plots {input} -o {output}"
