# Per case: its scene keys (case.json), its run control (run_control.json) and the scene.
localrules: case_params, run_control


rule case_params:
    """The case's scene-defining keys (geometry, N/nu_bar, wall, init, seed, contact model): only a change
    here rebuilds the scene (params are a rerun trigger, so an unchanged case never reruns)."""
    output:
        f"{R}/{{case}}/case.json",
    params:
        p=lambda wc: CASES[wc.case],
        j=lambda wc: shlex.quote(json.dumps(CASES[wc.case], sort_keys=True)),
    shell:
        "python -m lammps_inputs write-json --json {params.j} -o {output}"


rule run_control:
    """Run length, production window and steady criterion (dem.t_max, t_production, steady_window, steady_tol,
    dump_every): a change reruns the lammps rule, which resumes its run from the last checkpoint."""
    output:
        f"{R}/{{case}}/run_control.json",
    params:
        p=RUN_CONTROL,
        j=shlex.quote(json.dumps(RUN_CONTROL, sort_keys=True)),
    shell:
        "python -m lammps_inputs write-json --json {params.j} -o {output}"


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
        # a new scene invalidates the old run in the run folder (checkpoints, dumps)
        "rm -rf {params.rundir} && "
        "python -m lammps_inputs scene --params {input} -o {params.rundir} > {log} 2>&1"
