# The LAMMPS run of a case and its coarse-grained profiles.


rule lammps:
    """Runs LAMMPS until steady + production window. The runner resumes from its last checkpoint (run/state.json,
    run/restart/, run/chunks/: never Snakemake outputs, so never deleted by it): an interrupted or failed job, a
    changed run control (run_control.json) or a forced rerun continue the run; no completed chunk is redone.
    Its products are update() outputs: Snakemake keeps them across a rerun (protected() would forbid the resume)."""
    input:
        scene=f"{R}/{{case}}/run/scene.json",
        deck=f"{R}/{{case}}/run/in.couette",
        control=f"{R}/{{case}}/run_control.json",
    output:
        run=update(f"{R}/{{case}}/run/run.json"),
        series=update(f"{R}/{{case}}/run/timeseries.csv"),
        profile=update(f"{R}/{{case}}/run/production_profile.csv"),
        dumps=update(directory(f"{R}/{{case}}/run/dump")),
    params:
        rundir=f"{R}/{{case}}/run",
    threads: DEM["ranks"] * DEM["threads"]
    resources:
        **lammps_resources(),
    log:
        f"{R}/{{case}}/logs/lammps.log",
    shell:
        LAMMPS_CMD


rule profiles:
    input:
        scene=f"{R}/{{case}}/run/scene.json",
        deck=f"{R}/{{case}}/run/in.couette",
        run=f"{R}/{{case}}/run/run.json",
        series=f"{R}/{{case}}/run/timeseries.csv",
        dumps=f"{R}/{{case}}/run/dump",
    output:
        f"{R}/{{case}}/profiles.h5",
    params:
        rundir=f"{R}/{{case}}/run",
        slices=config["cg"]["slices"],
    log:
        f"{R}/{{case}}/logs/profiles.log",
    shell:
        "python -m granpost profile {params.rundir} -o {output} --slices {params.slices} > {log} 2>&1"
