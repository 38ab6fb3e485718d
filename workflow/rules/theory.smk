# Kinetic theory of each case at the realized e, psi, H of its scene (scene.json).


rule theory_scene:
    """Theory at the scene's realized nu_bar (from scene.json); needs no DEM run. A solve without a steady
    solution is recorded in the output (converged=False), not raised."""
    input:
        scene=f"{R}/{{case}}/run/scene.json",
    output:
        f"{R}/{{case}}/theory_{{wall}}.h5",
    params:
        opts=THEORY_OPTS,
    log:
        f"{R}/{{case}}/logs/theory_{{wall}}.log",
    shell:
        "python -m granpost.compare theory --scene {input.scene} --wall {wildcards.wall} {params.opts} "
        "--log {log} -o {output}"


rule theory_dem:
    """Theory at the mean concentration of the DEM profile itself (as the thesis does at large bumpiness)."""
    input:
        dem=f"{R}/{{case}}/profiles.h5",
        scene=f"{R}/{{case}}/run/scene.json",
    output:
        f"{R}/{{case}}/theory_{{wall}}_nudem.h5",
    params:
        opts=THEORY_OPTS,
    log:
        f"{R}/{{case}}/logs/theory_{{wall}}_nudem.log",
    shell:
        "python -m granpost.compare theory --scene {input.scene} --dem {input.dem} --wall {wildcards.wall} "
        "{params.opts} --log {log} -o {output}"
