# Default workflow configuration: three cases spanning e (0.8, 0.9, 0.95: all three reached the steady
# criterion at t = 110-150 d/V, measured, so the slip-correction fit has a residual; e = 0.7 in this box was
# still drifting at t = 800 d/V) at psi = pi/5, H = 18, in a narrower box
# (Lx ~ 10, Lz ~ 5 instead of the thesis's 20 x 10) at the thesis's nu_bar = 0.45, sized for about
# 20 minutes of wall time on a 2-core machine.
#
# Every key, its allowed range and its default are in workflow/schemas/config.schema.yaml (the ONE place
# where defaults live; the schema's defaults are the thesis's values). This file only overrides.
# Other configurations: configs/thesis.yaml (full Ch. 6 sweep), tests/smoke.yaml (tiny end-to-end run);
# use them with --configfile, which is merged on top of this file.
e: [0.8, 0.9, 0.95]
psi: ["pi/5"]
scene:
  Lx: 10
  Lz: 5
  nu_bar: 0.45
  N: null
dem:
  # Measured on this 2-core machine (~1000 flowing spheres, dt = t_c/50): ~0.45 CPU s per d/V; the three
  # cases (e = 0.8, 0.9, 0.95) reached the steady criterion at t = 110-150 d/V. The runner stops the transient as soon as the
  # criterion holds, so a case costs ~(t_steady + t_production) x 0.45 s; t_max only caps a run that never
  # becomes steady (it is then reported "not_steady", never silently averaged as steady).
  t_max: 1200
  t_production: 400
  steady_window: 100
