# Fig. 6.3 (a, b) from the LINEAR start (issue 13): the thesis's scenes (e in {0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98} x
# psi in {pi/5, pi/3}, H = 18, nu_bar 0.45 / 0.44) started with the linear x-velocity profile (0 -> V across the gap),
# as the thesis's Fig. 6.3 was, instead of configs/thesis.yaml's corrected-theory start (whose T-bar(t) starts at the
# steady state and cannot show the thesis's falling pi/5 / rising pi/3 curves).
# REDUCED to fit a 2-core machine: a 10 x 5 lateral box (the protocol work's reduced scene 'pi5r', benchmarks/
# dem_protocol.py), lattice-fitted: pi/5 10.58 x 6.11, N = 1011 (nu_bar 0.4499); pi/3 10.39 x 6.00, N = 970 (0.4400):
# about 1/3 of the thesis box's area, the same H, psi and nu_bar.  T-bar(t) is a gap average, so the reduced box
# changes its noise (sqrt(3) larger), not its mean, as long as the lateral box is wider than the flow's correlation
# length (box_size.txt: not shown within errors for the profiles; the figure says so); one seed; fixed t_max.
# Run (results in their own folder; dem.ranks 1 = one LAMMPS process at a time with --cores 1):
#   ./run snakemake --cores 1 --configfile configs/thesis_linear.yaml <results>/e0.500_psipi5_s1/run/run.json ...
# The thesis sweep's ship then draws fig6_3_linear.png from these runs' time series (any of them finished or still
# running, each with its status):
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml --config chapter6_linear_start=results/thesis_linear ship
# Merged on top of config.yaml, so every key config.yaml and configs/thesis.yaml set is restated here.
results: results/thesis_linear
e: [0.2, 0.5, 0.6, 0.7, 0.8, 0.92, 0.98]
psi: ["pi/5", "pi/3"]
scene:
  H: 18
  Lx: 10
  Lz: 5
  N: null
  nu_bar: {"pi/5": 0.45, "pi/3": 0.44}
  seeds: [1]
  init: linear
  # the stiffness (k_n/sigma floor, fr_tol) is chosen on the corrected-wall theory's profile, as in configs/thesis.yaml
  theory_wall: corrected
dem:
  fr_tol: 0.05
  # T-bar(t) over 1500 d/V: the thesis's Fig. 6.3 time range (its steady states are reached within ~10^3 d/V); the
  # steady test of configs/thesis.yaml stays on (a certified run stops early; most need > 1500 d/V to be certified)
  t_max: 1500
  t_production: 100
  steady_window: 500
  steady_relaxation: upper
  ranks: 1
theory_figures: false
