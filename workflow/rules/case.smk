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
    """A new scene removes the old one and its LAMMPS run (checkpoints, dumps). A rerun with the same scene keys
    (e.g. Snakemake's code trigger after an edit of this rule) keeps both: the outputs are update() so that
    Snakemake does not delete them first, and --replace compares the scene keys."""
    input:
        f"{R}/{{case}}/case.json",
    output:
        scene=update(f"{R}/{{case}}/run/scene.json"),
        deck=update(f"{R}/{{case}}/run/in.couette"),
        data=update(f"{R}/{{case}}/run/data.couette"),
    params:
        rundir=f"{R}/{{case}}/run",
    log:
        f"{R}/{{case}}/logs/scene.log",
    shell:
        "python -m lammps_inputs scene --params {input} -o {params.rundir} --replace > {log} 2>&1"
