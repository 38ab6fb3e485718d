"""Material parameters of the constitutive model (thesis Sections 3.1.5, 4.3.1, 5.1, 5.3.1).

One immutable object, :class:`Material`, holds the micro-mechanical parameters (d, rho_p, K and the
impact coefficients e_n, e_t, mu -> effective restitution e) and the macro-mechanical ones
(nu_s, nu_rlp, tan_phi, a), all in SI units (Chapter 5 works in SI).

Presets
-------
``steel_1mm``     1 mm stainless steel spheres of Section 5.1 / 4.3.1 (Wroth's critical-state data):
                  d = 1e-3 m, rho_p = 7790 kg/m^3 (the thesis misprints 7.79 kg/m^3), K = 8.25e7 Pa m,
                  nu_s = 0.619, nu_rlp = 0.598, a = 1.8e-6, tan(phi) = 0.268,
                  e = e_eff(e_n=0.95, e_t=0.32, mu=0.1) = 0.833 (Eq. 3.45).
``glass``         glass spheres of Fig. 5.15 (Pouliquen's incline flows): rho_p = 2500 kg/m^3,
                  K = 70e9 Pa m (printed; only sigma/(K/d) ~ 1e-8 matters), tan(phi) = 0.38,
                  nu_rlp = 0.574, nu_s = 0.598, e = 0.6 (imposed directly, as in the thesis),
                  a = 1.8e-6. The thesis does not give d; 1e-3 m is used (irrelevant at fixed sigma d/K).
``frictionless``  frictionless steel-like spheres of Figs. 5.9-5.10: nu_s = nu_rlp = nu_rcp = 0.636,
                  tan(phi) = 0, e = e_n = 0.7, same d, rho_p, K as steel (quasi-static part vanishes).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from .kinetic import effective_restitution
from .packing import NU_FREEZE, NU_M, NU_RCP

__all__ = ["Material", "steel_1mm", "glass", "frictionless", "TABLE_4_1", "table_4_1",
           "NU_RCP", "NU_FREEZE", "NU_M"]


#: Table 4.1 (Chialvo et al. nu_s and tan(phi), Silbert nu_rlp) vs interparticle friction mu;
#: NaN where the thesis prints a dash.
TABLE_4_1 = {
    "mu": np.array([0.0, 0.001, 0.01, 0.1, 0.2, 0.3, 0.5, 1.0, 10.0]),
    "nu_s": np.array([NU_RCP, np.nan, np.nan, 0.613, np.nan, 0.596, 0.598, 0.581, np.nan]),
    "nu_rlp": np.array([0.639, 0.638, 0.634, 0.614, 0.595, np.nan, 0.574, 0.556, 0.544]),
    "tan_phi": np.array([0.105, np.nan, np.nan, 0.268, np.nan, 0.357, 0.382, 0.405, np.nan]),
}
for _v in TABLE_4_1.values():
    _v.setflags(write=False)


def table_4_1(mu: float) -> dict:
    """Row of Table 4.1 for an interparticle friction coefficient listed there (ValueError otherwise)."""
    idx = np.flatnonzero(np.isclose(TABLE_4_1["mu"], mu))
    if idx.size == 0:
        raise ValueError(f"mu={mu!r} is not a column of Table 4.1 (allowed: {TABLE_4_1['mu'].tolist()})")
    i = int(idx[0])
    return {k: float(v[i]) for k, v in TABLE_4_1.items()}


@dataclass(frozen=True)
class Material:
    """Immutable parameter set of the constitutive model (Section 4.3.1); SI units."""

    name: str = "custom"
    e_n: float = 0.95          # normal restitution
    e_t: float = 0.32          # tangential restitution of a sticking collision (Walton)
    mu: float = 0.1            # interparticle (Coulomb) friction
    nu_s: float = 0.619        # shear-rigidity concentration (g0 and f0 diverge there)
    nu_rlp: float = 0.598      # random loose packing (f0 vanishes below)
    tan_phi: float = 0.268     # critical-state friction (4.54)
    a: float = 1.8e-6          # coefficient of f0 (4.56)
    K: float = 8.25e7          # particle stiffness [Pa m] (K = pi d E / 8 for linear contacts)
    d: float = 1e-3            # diameter [m]
    rho_p: float = 7790.0      # particle density [kg/m^3]
    nu_m: float = NU_M         # lower limit of the dense correction in g0 (4.29)
    e_override: Optional[float] = field(default=None)  # impose e directly instead of e_eff(e_n, e_t, mu)

    def __post_init__(self):
        for nm in ("nu_s", "nu_rlp"):
            v = getattr(self, nm)
            if not (0.0 < v < 1.0):
                raise ValueError(f"{nm}={v!r} must lie in (0, 1)")
        if not (0.0 < self.nu_m < self.nu_s):
            raise ValueError(f"nu_m={self.nu_m!r} must lie in (0, nu_s={self.nu_s})")
        for nm in ("K", "d", "rho_p"):
            if not getattr(self, nm) > 0.0:
                raise ValueError(f"{nm}={getattr(self, nm)!r} must be > 0")
        if self.a < 0 or self.tan_phi < 0:
            raise ValueError("a and tan_phi must be >= 0")
        if self.e_override is not None and not (0.0 < self.e_override <= 1.0):
            raise ValueError(f"e_override={self.e_override!r} must lie in (0, 1]")

    @property
    def e(self) -> float:
        """Effective restitution used in all kinetic functions (Eq. 3.45, or the imposed value)."""
        if self.e_override is not None:
            return float(self.e_override)
        return float(effective_restitution(self.e_n, self.e_t, self.mu))

    def with_(self, **changes) -> "Material":
        """Copy with some parameters changed (the object itself is immutable)."""
        return replace(self, **changes)


#: 1 mm stainless-steel spheres (Section 5.1)
steel_1mm = Material(name="steel_1mm", e_n=0.95, e_t=0.32, mu=0.1, nu_s=0.619, nu_rlp=0.598,
                     tan_phi=0.268, a=1.8e-6, K=8.25e7, d=1e-3, rho_p=7790.0)

#: glass spheres of Fig. 5.15 (e imposed = 0.6; mu = 0.5 column of Table 4.1 for nu_rlp, nu_s)
glass = Material(name="glass", e_n=0.6, e_t=1.0, mu=0.5, nu_s=0.598, nu_rlp=0.574, tan_phi=0.38,
                 a=1.8e-6, K=70e9, d=1e-3, rho_p=2500.0, e_override=0.6)

#: frictionless spheres of Figs. 5.9-5.10 (purely collisional, nu_s = nu_rlp = nu_rcp)
frictionless = Material(name="frictionless", e_n=0.7, e_t=1.0, mu=0.0, nu_s=NU_RCP, nu_rlp=NU_RCP,
                        tan_phi=0.0, a=1.8e-6, K=8.25e7, d=1e-3, rho_p=7790.0)
