# Plots: per case, across cases (thesis Ch. 6), theory only (Ch. 5).


rule plot_case:
    input:
        cmp=f"{R}/{{case}}/compare.json",
        dem=f"{R}/{{case}}/profiles.h5",
        theory=theory_inputs,
    output:
        report(
            f"{R}/{{case}}/profiles.png",
            caption="../report/profiles.rst",
            category="Profiles per case",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "nu, u, T"},
        ),
    params:
        casedir=case_dir,
    log:
        f"{R}/{{case}}/logs/plot_case.log",
    shell:
        "python -m granpost.plots case {params.casedir} --compare {input.cmp} --dem {input.dem} "
        "--theory {input.theory} -o {output} > {log} 2>&1"


rule figures:
    input:
        cmp=expand(f"{R}/{{case}}/compare.json", case=CASES),
        # granpost.plots across reads each case's profile and time series (paths from compare.json)
        dem=expand(f"{R}/{{case}}/profiles.h5", case=CASES),
        series=expand(f"{R}/{{case}}/run/timeseries.csv", case=CASES),
    output:
        figs=[report(f"{R}/figures/{fig}.png", caption=f"../report/{fig}.rst",
                     category="Across cases (thesis Ch. 6)", labels={"figure": fig}) for fig in FIGURES],
        fit=report(f"{R}/fit_slip_correction.json", caption="../report/fit.rst",
                   category="Across cases (thesis Ch. 6)", labels={"figure": "fit exp(a - b e)"}),
    params:
        outdir=f"{R}/figures",
        a=TH["slip_a"],
        b=TH["slip_b"],
        g0=TH["g0"],
    log:
        f"{R}/logs/figures.log",
    shell:
        "python -m granpost.plots across {input.cmp} -o {params.outdir} --fit {output.fit} "
        "--thesis-a {params.a} --thesis-b {params.b} --g0 {params.g0} > {log} 2>&1"


rule theory_figures:
    """Chapter-5 theory-only figures (python -m theory figures)."""
    output:
        report(directory(f"{R}/theory_figures"), patterns=["{name}.png"],
               caption="../report/theory_figures.rst", category="Theory only (thesis Ch. 5)"),
    log:
        f"{R}/logs/theory_figures.log",
    shell:
        "python -m theory figures -o {output} > {log} 2>&1"
