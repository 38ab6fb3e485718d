"""Mean velocity linear in height within a slice, from the slice's moments: the shear-free local temperature.

Within a slice the mean velocity is taken linear in the particle height, ``v ~ u + b (y - c)``: ``c`` the
weighted mean height, ``b`` the weighted least-squares slope, both from the moments ``S0 = sum w``,
``Sy = sum w y``, ``Syy = sum w y^2``, ``Sv = sum w v``, ``Syv = sum w y v`` (any weights: per-atom sums, or
``norm sample`` averages with ``S0 = 1``).  The fluctuation tensor about this local mean is then exactly
``T_ij = sum w v_i v_j / S0 - u_i u_j - b_i b_j var_y``, so a linear velocity profile leaves no ``(u' ds)^2/12``
shear variance in ``T_xx`` (curvature leaves ``O(u''^2 ds^4)``).  Used by ``granpost.fields`` (time-averaged sums
over dump frames) and by the runner (instantaneous ``fix ave/chunk`` moments).
"""
from __future__ import annotations

import numpy as np


def linear_mean_fit(S0, Sy, Syy, Sv, Syv, tiny: float):
    """(u, b, c, var_y) of the in-slice linear mean velocity: ``u = Sv/S0`` (n, 3), slope ``b`` (n, 3), mean height
    ``c`` and height variance ``var_y`` (n,); a slice with ``var_y <= tiny`` (one sphere, or none) gets ``b = 0``."""
    S0 = np.asarray(S0, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.asarray(Sv, float) / S0[..., None]
        c = np.asarray(Sy, float) / S0
        var_y = np.asarray(Syy, float) / S0 - c * c
        cov = np.asarray(Syv, float) / S0[..., None] - c[..., None] * u
    small = ~(var_y > tiny)
    b = np.where(small[..., None], 0.0, cov / np.where(small, 1.0, var_y)[..., None])
    return u, b, c, np.where(small, 0.0, var_y)
