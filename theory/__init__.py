"""Continuum theory of granular shear flows (thesis Ch. 3-6): constitutive model, simple shear, Couette BVP.

Knows nothing of DEM. All Couette quantities are dimensionless (d, rho_p, V).
"""
