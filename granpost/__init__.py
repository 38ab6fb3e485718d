"""Coarse-graining of LAMMPS granular Couette dumps into continuum profiles with error bars.

Modules (see each docstring for the definitions and derivations):

* :mod:`granpost.dumpio`   -- streaming readers of LAMMPS text/gzip dumps (``iter_dump``, ``iter_dumps``,
  ``numbered_files``, ``read_raw``, ``write_dump``); ``DumpFormatError`` names file, frame and timestep.
* :mod:`granpost.kernels`  -- exact sphere-slab volumes and branch-vector line integrals (sphere / point kernels).
* :mod:`granpost.blocking` -- streaming Flyvbjerg-Petersen reblocking of (ratio) estimators (``StreamingBlocker``,
  ``reblock``): value, standard error, effective sample number, convergence flag.
* :mod:`granpost.fields`   -- ``CouetteTrajectory`` (paired atom/contact frames), ``CouetteProfile`` (MDAnalysis-style
  analysis: nu, u, T and parts without shear bias, stress = kinetic + contact (Babic), wall forces, slip,
  energy flux), ``Atoms``/``Contacts`` (a frame's columns by name, ``lammps_inputs.formats``),
  ``hooke_contact_forces`` (contact forces exactly as LAMMPS applied them).
* :mod:`granpost.profile`  -- ``profile_run(RUN_DIR)`` -> ``theory.profiles.Profile`` with scalars, provenance;
  ``read_run_inputs`` (scene.json, run.json, dump lists); ``write_run_profile`` (atomic); ``haff_fit``.
* ``python -m granpost profile RUN_DIR -o profiles.h5 [--slices 20] [--kernel sphere|point] [--flux]``;
  ``python -m granpost compare ...`` -> :mod:`granpost.compare`.
"""
