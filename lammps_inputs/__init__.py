"""LAMMPS scenes for granular Couette flow: deck generation, runner, restitution checks."""
