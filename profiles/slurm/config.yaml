# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm).
#   ./run snakemake --profile profiles/slurm --configfile configs/thesis.yaml
# Set your account/partition below (or with --default-resources slurm_account=... slurm_partition=...).
# Every rule but the local ones (all, case_params, run_control, summary) becomes one SLURM job. The LAMMPS rule
# asks for `tasks` = dem.ranks MPI ranks and `cpus_per_task` = dem.threads OpenMP threads (the Snakefile takes
# both from the config) and, for ranks > 1, the `mpi` resource `srun`: sbatch gets --ntasks=R --cpus-per-task=T
# and the runner launches `srun -n R --cpus-per-task T lmp` (tests/test_workflow.py renders it with the plugin's
# own get_submit_command); runtime is in minutes, mem_mb in MB.
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
keep-going: true
printshellcmds: true
retries: 1
default-resources:
  # slurm_account: my_project      # uncomment and set for your cluster
  # slurm_partition: compute
  runtime: 30
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  scene:
    runtime: 10
    mem_mb: 1000
  lammps:
    runtime: 1440            # the thesis box (N = 3132) to t = 20000 takes hours
    mem_mb: 4000
  profiles:
    runtime: 120             # coarse-graining reads every dump of the production window
    mem_mb: 8000
  theory_scene:
    runtime: 30
    mem_mb: 2000
  theory_dem:
    runtime: 30
    mem_mb: 2000
  compare:
    runtime: 15
  plot_case:
    runtime: 15
  figures:
    runtime: 30
    mem_mb: 4000
  theory_figures:
    runtime: 60
    mem_mb: 4000
