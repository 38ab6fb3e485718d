# Default workflow configuration: three cases spanning e (0.8, 0.9, 0.95) at psi = pi/5 in the thesis's
# scene: H = 18, 20 x 10 box (realized 19.98 x 10.18 after the lattice fit), nu_bar = 0.45 (3184 spheres).
# Measured from a fresh clone of 31b7b08 (linear start, t_max 1200, window test only): 6 min 55 s wall, 577 CPU s on
# this 2-core machine; e = 0.95 ended steady, e = 0.8, 0.9 NOT steady (README "DEM protocol"). This protocol (theory
# start, relaxation bound, t_max 3000), measured from a fresh clone of 9f0827e: 14 min 37 s wall, 1313 s user CPU;
# e = 0.9 / 0.95 steady (certified at t = 2454 / 1846), e = 0.8 not steady at 3000 (relaxation bound only).
# Now (t_c/20, t_max 5000), from a fresh clone of fadea21: 7 min 00 s wall, 690 s user CPU, every case steady
# (certified at t = 3305 / 3005 / 1098 for e = 0.8 / 0.9 / 0.95; benchmarks/results/default_run.txt).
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
  # start from the corrected-wall theory's profile (issue 15, benchmarks/results/dem_protocol.txt): at pi/5 it is
  # where the other starts go, not a state of its own: e = 0.9 (N = 3132) its t = 800-1000 profile matches the
  # linear start's t = 1300-1500 (chi2/slice 3.0/3.3/2.3 with 5-block errors, within their null 4.4) and it is ~500
  # d/V ahead; e = 0.7 it stays put from t ~ 300 to 2500 (u_w 0.33-0.35, core nu 0.563-0.568, core T 0.069-0.079e-3)
  # while the linear start (u_w 0.064 -> 0.18 in 1200 d/V) and the continuation from e = 0.9 (0.12 -> 0.22) crawl
  # towards it; the linear default runs end not steady at 1200 with relaxation bounds 12-21 (e = 0.8, 0.9).  It needs
  # a converged theory for each case (this file's e = 0.8-0.95 at pi/5 have one; at pi/3, e = 0.8 the DEM leaves it)
  init: theory
  theory_wall: corrected
dem:
  # the k_n/sigma floor binds (k_n = 1126 at e = 0.9): profiles within errors of the thesis protocol k_n = 2e5
  # (benchmarks/results/dem_cost.txt, D vs A, two seeds) at 1/10 of its CPU; measured max(1 - f_r) 0.045
  fr_tol: 0.05
  # t_c/20 (issue 15, fourth session; benchmarks/results/dem_protocol_front.txt 'combined'; the dashpots are
  # recalibrated for the step by lammps_inputs.contact, two-body LAMMPS collisions give the requested e within 1e-3):
  # against the thesis protocol (k_n = 2e5, t_c/50) continued from the same states, the errors at t_c/20 are within
  # the t_c/50 default's at pi/5 e = 0.8 and larger by at most 1.1-1.5 combined errors (u_w at e = 0.9 and at pi/3)
  # elsewhere (reduced 10 x 5 box, 250 d/V): pi/5 e = 0.8, two seeds pooled,
  # T_mean -0.6 +- 1.3 % (t_c/50: -3.6 +- 1.2), tau/sigma +0.4 +- 2.2 % (-0.9 +- 2.3), u_w -1.0 +- 3.9 % (+1.9 +- 4.9),
  # chi2/slice nu, u, T 0.56, 0.61, 0.63 (0.54, 0.84, 1.03); pi/5 e = 0.9, two seeds: T_mean -0.0 +- 1.0 % (+0.3 +- 0.9),
  # u_w +5.1 +- 2.4 % (+1.2 +- 2.7; the default's own u_w error is +10 and -8 % in the two seeds: u_w is not resolved);
  # in the full 20 x 10 box at e = 0.8, t_c/20 against t_c/50: T_mean +1.9 +- 1.1 %, tau/sigma +2.2 +- 1.9 %,
  # u_w +1.7 +- 1.5 %; at 0.50-0.62 x the LAMMPS CPU per d/V (0.61 x in the full box).  t_c/15 is not: at e = 0.7
  # it is off by -15 +- 3 % in T_mean.  configs/thesis*.yaml keep the thesis's t_c/50.
  nc: 20
  # Measured (3184 flowing spheres, dt = t_c/50, k_n = 793-2225 at the k_n/sigma floor): 397-438 LAMMPS CPU s per
  # case of up to 3000 d/V in the default run (benchmarks/results/default_run.txt). The runner stops the transient as soon as the
  # criterion holds; t_max only caps a run that never becomes steady (then reported "not_steady", never
  # silently averaged as steady).
  # 3000 (was 1200): with the relaxation bound below a run is certified only once its history bounds the slow mode:
  # the 2500 d/V pi/5 runs are certified at t = 1675 (e = 0.7) and 2475 (e = 0.9) with P/W 50/250, and a
  # perfectly stationary series passes all 8 tracked columns in 0 / 17 / 50 / 80 % of evaluations at t = 1000 /
  # 1500 / 2000 / 3000 (benchmarks/results/steady_equivalence.txt); ~0.13-0.19 CPU s per d/V here at t_c/50.
  # 5000 (session 4, was 3000): at t_c/20 (~0.075 CPU s per d/V) the e = 0.8 case is certified at t = 3305
  # (scratch run of this file, 257 LAMMPS CPU s), past the old cap; its t_c/50 trajectory in the thesis sweep
  # (same scene) needed 6303 / 4400 d/V in its two seeds. The cap only bounds a run that never becomes steady.
  t_max: 5000
  # the steady test (lammps_inputs.steady, issue 15): every tracked drift x t_production below the production's own
  # error on two windows (needs steady_window >= 4-5 t_production), AND the remaining change of an exponential
  # approach fitted to the history, with its fit error, below it (steady_relaxation: upper).  Without the bound
  # (steady_relaxation: none) the 2500 d/V e = 0.9 run is certified at t = 750, a false positive (its profile is
  # further from the last 500 d/V than any stationary 50 d/V window: T chi2/slice 3.7 against 2.9, with tau_int errors)
  t_production: 50
  steady_window: 250
  steady_relaxation: upper
