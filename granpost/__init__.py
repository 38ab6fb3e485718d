"""Coarse-graining of LAMMPS granular dumps into continuum profiles with error bars."""
