# Config checks and input functions of the workflow (included first by the Snakefile).
# The config -> case table logic is lammps_inputs.cases (importable: no sys.path edits); the schema
# workflow/schemas/config.schema.yaml is the one place where keys, ranges and defaults live.
import json
import shlex
from pathlib import Path

from snakemake.utils import validate

from lammps_inputs import cases as _cases

try:
    _cases.validate_config(config, validate)
except _cases.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

R = config["results"]
CASES = _cases.cases(config)
RUN_CONTROL = _cases.run_control(config)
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


def case_dir(wc):
    return f"{R}/{wc.case}"


def theory_inputs(wc):
    """The theory files compare reads: exactly the configured wall models x nu_bar sources."""
    return [f"{R}/{wc.case}/theory_{label}.h5" for label in THEORY_LABELS]


def lammps_resources():
    """SLURM layout of a LAMMPS job: tasks = MPI ranks, cpus_per_task = OpenMP threads.  With ranks > 1 the `mpi`
    resource names the launcher the runner starts the ranks with (srun in a SLURM job: the slurm executor then
    asks sbatch for --ntasks=R and runs the job without its one-task srun wrapper; mpiexec here); the executor
    refuses an `mpi` job of one task, so a one-rank run has none.  `launcher` repeats it for the command line
    ("none" for one rank), so that the command template is the same for every layout."""
    res = dict(tasks=DEM["ranks"], cpus_per_task=DEM["threads"], launcher="none")
    if DEM["ranks"] > 1:
        local = workflow.local_exec and not workflow.remote_exec
        res["mpi"] = res["launcher"] = "mpiexec" if local else "srun"
    return res


# the LAMMPS job's command: layout from the resources (not params, and one template for every layout: a changed
# layout or --cores does not make Snakemake rerun a finished run); --cores = the cores granted here (the runner
# fits ranks x threads to them, except under srun)
LAMMPS_CMD = ("python -m lammps_inputs run {params.rundir} --control {input.control} "
              "--ranks {resources.tasks} --threads {resources.cpus_per_task} --cores {threads} "
              "--mpi {resources.launcher} >> {log} 2>&1")


onstart:
    print(f"\nProgress of the LAMMPS runs: python -m lammps_inputs status {R}/   "
          f"(per case: {R}/<case>/logs/lammps.log; every job's log: {R}/<case>/logs/<rule>.log)\n")


# options of the theory command shared by theory_scene and theory_dem (granpost.compare theory)
THEORY_OPTS = (f"--slip-a {TH['slip_a']!r} --slip-b {TH['slip_b']!r} "
               f"--dissipation-prefactor {_cases.dissipation_prefactor(TH['dissipation_prefactor'])!r} "
               f"--g0 {TH['g0']}")
