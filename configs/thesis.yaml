# The thesis's full Ch. 6 sweep (Section 6.2.2): e in {0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98} x
# psi in {pi/5, pi/3}, N = 3132 flowing spheres in the 20 x 10 box, H = 18 (14 cases).
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml
#   ./run snakemake --profile profiles/slurm --configfile configs/thesis.yaml      (cluster)
# Merged on top of config.yaml, so every key config.yaml sets is restated here.
e: [0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98]
psi: ["pi/5", "pi/3"]
scene:
  H: 18
  Lx: 20
  Lz: 10
  N: 3132
  nu_bar: null
dem:
  # N = 3132 costs ~3.5 CPU s per d/V at dt = t_c/50 (measured ~4e6 atom-steps/s per core for the reduced
  # box), so a case to t_max = 4000 is ~4 CPU hours; ranks 2 halves the wall time (SLURM: tasks = 2).
  # The thesis averaged over >= 2000 time steps; we average over 1000 d/V (millions of steps).
  t_max: 4000
  t_production: 1000
  steady_window: 200
  ranks: 2
