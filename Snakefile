# Granular Couette flows: DEM (LAMMPS) against kinetic theory, case by case.
#
#   snakemake --cores 2 --configfile tests/smoke.yaml          first time: the tiny smoke run (~2 min)
#   snakemake --cores 2                                        default config.yaml (3 cases, psi = pi/5)
#   snakemake --cores 2 --configfile configs/thesis.yaml       the thesis's Ch. 6 sweep
#   snakemake --report report.html                             self-contained report with every plot
#   snakemake --cores 2 theory_figures                         chapter-5 theory-only figures
#   python -m lammps_inputs status results/                    progress of every LAMMPS run (phase, t, ETA)
#
# This file only wires the packages (command lines: docs/CONTRACTS.md, data map: docs/DATAFLOW.md); no physics
# here. The rules live in workflow/rules/*.smk; common.smk validates the config and holds the input functions.
# Per case:  case.json (scene keys) -> scene -> LAMMPS run (run_control.json; resumable) -> profiles.h5
#            theory_<wall>.h5 (scene nu_bar), theory_<wall>_nudem.h5 (mean nu of the DEM profile)
#            -> compare.json -> profiles.png;  across cases: summary.csv + Ch. 6 figures.
from snakemake.utils import min_version

min_version("8.0")

configfile: str(Path(workflow.basedir) / "config.yaml")


include: "workflow/rules/common.smk"

include: "workflow/rules/homogeneous.smk"


rule all:
    input:
        f"{R}/summary.csv",
        f"{R}/fit_slip_correction.json",
        expand(f"{R}/figures/{{fig}}.png", fig=FIGURES),
        expand(f"{R}/{{case}}/profiles.png", case=CASES),
        ([f"{R}/theory_figures"] if config["theory_figures"] else []),
        ([f"{HR}/summary.csv", f"{HR}/figures"] if HPOINTS else []),


include: "workflow/rules/case.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/theory.smk"
include: "workflow/rules/compare.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/chapter6.smk"
