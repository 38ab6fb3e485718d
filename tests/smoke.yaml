# Tiny end-to-end run executed by tests/test_workflow.py (<= 3 minutes on 2 cores): two cases,
# a few hundred spheres, short times. Not physics: it exercises every rule and every output.
results: results/smoke
e: [0.7, 0.92]
psi: ["pi/5"]
scene:
  H: 8
  Lx: 8
  Lz: 5
  nu_bar: 0.4
  N: null
dem:
  t_max: 60
  t_production: 20
  steady_window: 20
cg:
  slices: 8
theory:
  walls: [richman, corrected, neutral]
# ---- homogeneous simple shear (owned by the homogeneous-shear rules): two tiny Lees-Edwards points ----
homogeneous:
  e: [0.7]
  nu: [0.2, 0.5]
  N_min: 150
  L_min: 5
  kn: 10000
  strain_transient: 1
  strain_production: 4
  frame_strain: 1.0
  chunk_strain: 2
