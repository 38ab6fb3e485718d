# Default workflow configuration: three cases spanning e at psi = pi/5, H = 18, in a narrower box
# (Lx ~ 10, Lz ~ 5 instead of the thesis's 20 x 10) at the thesis's nu_bar = 0.45, sized for about
# 20 minutes of wall time on a 2-core machine.
#
# Every key, its allowed range and its default are in workflow/schemas/config.schema.yaml (the ONE place
# where defaults live; the schema's defaults are the thesis's values). This file only overrides.
# Other configurations: configs/thesis.yaml (full Ch. 6 sweep), tests/smoke.yaml (tiny end-to-end run);
# use them with --configfile, which is merged on top of this file.
e: [0.7, 0.8, 0.92]
psi: ["pi/5"]
scene:
  Lx: 10
  Lz: 5
  nu_bar: 0.45
  N: null
dem:
  # ~1000 flowing spheres at dt = t_c/50 cost ~1.1 CPU s per d/V on this machine (4e6 atom-steps/s),
  # so three cases to t = 600 fit in ~20 min on 2 cores; a run not steady by t_max - t_production is
  # reported as "not_steady" (never silently averaged as steady).
  t_max: 600
  t_production: 150
  steady_window: 100
