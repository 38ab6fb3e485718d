# DEM against theory per case, and the table across cases.
localrules: summary


rule compare:
    """Reads exactly its inputs, each named on the command line (the theory files: the configured labels)."""
    input:
        dem=f"{R}/{{case}}/profiles.h5",
        theory=theory_inputs,
        case=f"{R}/{{case}}/case.json",
        scene=f"{R}/{{case}}/run/scene.json",
        run=f"{R}/{{case}}/run/run.json",
    output:
        f"{R}/{{case}}/compare.json",
    params:
        casedir=case_dir,
        g0=TH["g0"],
    log:
        f"{R}/{{case}}/logs/compare.log",
    shell:
        "python -m granpost.compare case {params.casedir} --dem {input.dem} --scene {input.scene} "
        "--run {input.run} --case-params {input.case} --theory {input.theory} --g0 {params.g0} "
        "-o {output} > {log} 2>&1"


rule summary:
    input:
        expand(f"{R}/{{case}}/compare.json", case=CASES),
    output:
        report(f"{R}/summary.csv", caption="../report/summary.rst", category="Summary",
               labels={"table": "summary.csv"}),
    log:
        f"{R}/logs/summary.log",
    shell:
        "python -m granpost.compare summary {input} -o {output} > {log} 2>&1"
