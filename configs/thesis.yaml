# The thesis's full Ch. 6 sweep (Section 6.2.2): e in {0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98} x
# psi in {pi/5, pi/3}, nu_bar = 0.45 at pi/5 and 0.44 at pi/3 in the 20 x 10 box, H = 18 (14 cases).
# N follows from nu_bar in the lattice-fitted box (scene generator, N: null); realized (scene.json):
#   pi/5: box 19.98 x 10.18, N = 3184, nu_bar = 0.45006;  pi/3: box 20.78 x 9.00, N = 2910, nu_bar = 0.43999.
# (The thesis's N = 3132 gives nu_bar 0.443 at pi/5 and 0.474 at pi/3 in these boxes: not its 0.45 / 0.44.)
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml
#   ./run snakemake --profile profiles/slurm --configfile configs/thesis.yaml      (cluster)
# Merged on top of config.yaml, so every key config.yaml sets is restated here.
e: [0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98]
# the ship folder keeps this sweep's own collection as parts/thesis.h5 (configs/thesis_extra.yaml merges onto it)
chapter6_part: thesis
psi: ["pi/5", "pi/3"]
scene:
  H: 18
  Lx: 20
  Lz: 10
  N: null
  nu_bar: {"pi/5": 0.45, "pi/3": 0.44}
  # two replicas per case, combined with replica-calibrated errors (granpost combine, workflow/rules/chapter6.smk)
  seeds: [1, 2]
  init: theory
  theory_wall: corrected
dem:
  nc: 50   # the thesis's t_c/50 (config.yaml's default is t_c/20, issue 15); the shipped sweep ran at t_c/50
  # Protocol (benchmarks/results/dem_protocol.txt, issue 15): k_n at the k_n/sigma floor (fr_tol 0.05 from
  # config.yaml: ~0.16 CPU s per d/V at N ~ 3184), the equivalence steady test with steady_window = 5 x
  # t_production (at W/P = 5 a stationary series passes 98 % of evaluations and one whose drift biases the
  # production by 1.5 errors passes none, benchmarks/results/steady_equivalence.txt), and a start from the corrected-wall theory's profile (scene.init
  # below), which is ~500 d/V ahead of the linear start at e = 0.9, pi/5 and reaches the same state there.
  # A case costs 2 x steady_window + t_production = 1100 d/V at least (~3 CPU min), t_max (~10-25 CPU min) at most.
  # The relaxation bound (config.yaml's default, issue 15) certifies a run only once its history bounds the slow
  # mode (~1500-3500 d/V here), hence t_max 4500.  The first ship (window test alone, t_max 3000) was replayed under
  # the bound and none of its steady runs passed (e0.920_psipi5_s1 bound 3.67 at t = 2000, e0.980_psipi3_s2 2.56 at
  # 1129, e0.980_psipi5_s1 2.95 at 1255: half-gap momentum; benchmarks/results/dem_protocol.txt); the shipped sweep
  # (docs/results/thesis/) is the same 28 runs resumed under this file (their finished chunks kept).
  # t_max 7000 (session 4; 4500 before): the runs not certified by 4500 and not decaying were continued from their
  # chunks (11 runs, 2533 LAMMPS CPU s, 26 min wall; 8 more certified, at 4550-6449 d/V); the decaying e = 0.2, 0.5 runs (wall-fed decay / plug
  # re-heating, benchmarks/results/steady_census.txt) were left at 4500, so the shipped set is that, not a fresh
  # run of this file (which would take every not-steady run to 7000).
  t_max: 7000
  t_production: 100
  steady_window: 500
  steady_relaxation: upper
  ranks: 2
