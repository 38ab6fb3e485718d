# Default workflow configuration: three cases spanning e (0.8, 0.9, 0.95) at psi = pi/5 in the thesis's
# scene: H = 18, 20 x 10 box (realized 19.98 x 10.18 after the lattice fit), nu_bar = 0.45 (3184 spheres).
# Measured from a fresh clone of 31b7b08: 6 min 55 s wall, 577 CPU s on this 2-core machine (mostly free cores);
# with this protocol (linear start, the equivalence steady test of lammps_inputs.steady) e = 0.95 ends steady and
# e = 0.8, 0.9 end NOT steady at t_max = 1200 (drift: the dense core still compacts, README "DEM protocol").
# Raising dem.t_max resumes the finished runs from their checkpoints (no scene is rebuilt). A narrower box was
# tried and is NOT the default: benchmarks/box_size.py could not show
# its profiles unchanged within errors (benchmarks/results/box_size.txt).
#
# Every key, its allowed range and its default are in workflow/schemas/config.schema.yaml (the ONE place
# where defaults live; the schema's defaults are the thesis's values). This file only overrides.
# Other configurations: configs/thesis.yaml (full Ch. 6 sweep), tests/smoke.yaml (tiny end-to-end run);
# use them with --configfile, which is merged on top of this file.
e: [0.8, 0.9, 0.95]
psi: ["pi/5"]
scene:
  Lx: 20
  Lz: 10
  nu_bar: 0.45
  N: null
  # proposed, not the default (benchmarks/results/dem_protocol.txt): `init: theory` with `theory_wall: corrected` is
  # ~500 d/V ahead of the linear start at e = 0.9, pi/5 (same state), but it needs a converged theory for every case
  # (a scene with init theory fails without one, e.g. e = 0.2) and at pi/3, e = 0.8 the DEM drifts far from it
dem:
  # the k_n/sigma floor binds (k_n = 1126 at e = 0.9): profiles within errors of the thesis protocol k_n = 2e5
  # (benchmarks/results/dem_cost.txt, D vs A, two seeds) at 1/10 of its CPU; measured max(1 - f_r) 0.045
  fr_tol: 0.05
  # Measured (3184 flowing spheres, dt = t_c/50, k_n = 2.0e4-3.0e4 from the f_r tolerance): 2.7-2.8e7
  # atom-steps/s per core on a free core, 480-620 LAMMPS CPU s per case. The runner stops the transient as soon as the
  # criterion holds; t_max only caps a run that never becomes steady (then reported "not_steady", never
  # silently averaged as steady).
  t_max: 1200
  # the steady test (lammps_inputs.steady, issue 15) bounds every drift x t_production by the production's own
  # error on two windows: it needs steady_window >= 4-5 t_production (benchmarks/results/steady_equivalence.txt);
  # 50 / 250: no false positive on the 1000-1500 d/V runs of benchmarks/results/dem_protocol.txt; on the 2500 d/V
  # run its t = 750 certification agrees with the last 500 d/V in T_mean, tau/sigma, u_w but not in the profiles
  t_production: 50
  steady_window: 250
