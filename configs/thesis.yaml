# The thesis's full Ch. 6 sweep (Section 6.2.2): e in {0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98} x
# psi in {pi/5, pi/3}, nu_bar = 0.45 at pi/5 and 0.44 at pi/3 in the 20 x 10 box, H = 18 (14 cases).
# N follows from nu_bar in the lattice-fitted box (scene generator, N: null); realized (scene.json):
#   pi/5: box 19.98 x 10.18, N = 3184, nu_bar = 0.45006;  pi/3: box 20.78 x 9.00, N = 2910, nu_bar = 0.43999.
# (The thesis's N = 3132 gives nu_bar 0.443 at pi/5 and 0.474 at pi/3 in these boxes: not its 0.45 / 0.44.)
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml
#   ./run snakemake --profile profiles/slurm --configfile configs/thesis.yaml      (cluster)
# Merged on top of config.yaml, so every key config.yaml sets is restated here.
e: [0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98]
psi: ["pi/5", "pi/3"]
scene:
  H: 18
  Lx: 20
  Lz: 10
  N: null
  nu_bar: {"pi/5": 0.45, "pi/3": 0.44}
dem:
  # Measured per-case cost at N ~ 3132-3184 (one core, k_n from the f_r tolerance, dt = t_c/50): at pi/5, where
  # the unreachable flat-wall fixes are left out, 0.56-0.6 CPU s per d/V (default config run: 388 CPU s for
  # 687 d/V at e = 0.8, 2.7e7 atom-steps/s); at pi/3 (flat walls kept) 0.76 CPU s per d/V (e = 0.7,
  # benchmarks/dem_steady_time.py). A steady case costs about (t_steady + 1000) d/V x 0.6-0.8 s = 12-20 CPU min;
  # a case that never becomes steady (rest starts, e = 0.2) runs to t_max: ~40-50 CPU min. ranks 2 halves the
  # wall time (SLURM: tasks = 2).
  # The thesis averaged over >= 2000 time steps; we average over 1000 d/V (millions of steps).
  t_max: 4000
  t_production: 1000
  steady_window: 200
  ranks: 2
