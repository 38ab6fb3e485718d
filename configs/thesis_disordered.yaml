# Fig. 6.11 (a-c): the thesis's disordered-wall run, e = 0.7, psi = pi/3 (Section 6.2.4), two seeds, with the
# protocol of configs/thesis.yaml (same scene, stiffness, steady test and start), results in their own folder.
#   ./run snakemake --cores 2 --configfile configs/thesis_disordered.yaml \
#       results/thesis_disordered/e0.700_psipi3_s1/profiles.h5 results/thesis_disordered/e0.700_psipi3_s1/profiles_fine.h5
# (with two seeds: results/thesis_disordered/combined/e0.700_psipi3_disordered/profiles{,_fine}.h5)
# Its seed folders are then handed to the thesis sweep's chapter 6 (Fig. 6.11 overlays ordered and disordered walls;
# several seeds' combination is read from results/thesis_disordered/combined/):
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml --config \
#     'chapter6_extra_cases=["results/thesis_disordered/e0.700_psipi3_s1","results/thesis_disordered/e0.700_psipi3_s2"]' ship
# Merged on top of config.yaml, so every key config.yaml and configs/thesis.yaml set is restated here.
results: results/thesis_disordered
e: [0.7]
psi: ["pi/3"]
scene:
  H: 18
  Lx: 20
  Lz: 10
  N: null
  nu_bar: 0.44
  wall: disordered
  seeds: [1, 2]
  init: theory
  theory_wall: corrected
dem:
  nc: 50   # the thesis's t_c/50 (config.yaml's default is t_c/20, issue 15); the shipped sweep ran at t_c/50
  fr_tol: 0.05
  t_max: 7000
  t_production: 100
  steady_window: 500
  steady_relaxation: upper   # as configs/thesis.yaml
  ranks: 1
theory_figures: false
