"""Boundary conditions at the bumpy walls of the Couette cell (thesis Ch. 6.1, Eqs. 6.13-6.19, 6.29).

Frictionless, hard spheres; collisional part only.  All quantities dimensionless (d, rho_p, V).

Every wall model is written in the scale-free form used by :mod:`theory.couette`:

    slip velocity      u_w = S(nu_0) * (tau/sigma) * T_0^(1/2)                      (6.15) / (6.29)
    wall energy flux   q_w = tau u_w - D_w * sigma * T_0^(1/2)                         (6.19)
                       D_w = c_diss * (1 - e) * 2 (1 - cos psi) / sin^2 psi

with ``nu_0``, ``T_0`` the concentration and temperature *at that wall* (each wall uses its own values).
``q_w > 0`` means the wall feeds fluctuation energy into the flow ("energetic" wall); the flux
conditions are ``q(0) = q_w(bottom)`` (6.17) and ``q(H) = -q_w(top)`` (6.18).

Models
------
``richman``    S = sqrt(pi/2) h(nu_0)  (6.15-6.16), D_w from (6.19).  Richman's conditions for nearly
               elastic spheres at a wall of glued hemispheres.
``corrected``  S = h(nu_0) exp(a - b e)  (6.29, fitted by the thesis on DEM at psi = pi/5,
               a = 7.3, b = 8.6: the default, with a SlipFitWarning at any other psi; pass a, b fitted
               at that psi), D_w from (6.19).
``neutral``    S = 0, D_w = 0: u_w = q_w = 0 (large bumpiness, Sec. 6.3.2); collapses to the
               homogeneous simple-shear solution.

Richman's h (6.16) -- bracket layout
------------------------------------
The thesis prints (6.16) as::

    h = 2/3 [ (1 + 5 F_0 (1+B) sin^2 psi / (2 sqrt2 J_0)) / (2 (1 - cos psi)) ] + 5 F_0 / (sqrt2 J_0)

with B = pi [1 + 5/(8 G_0)] / (12 sqrt2) and G_0, F_0, J_0 of (3.42) at nu = nu_0.
The layout is ambiguous; the reading in which ``2(1 - cos psi)`` divides the whole numerator
``1 + 5F_0(1+B) sin^2 psi/(2 sqrt2 J_0)``, the factor 2/3 multiplies only that fraction and
``5F_0/(sqrt2 J_0)`` is added outside is the one used here (it is literally what is printed).
It satisfies the physical requirement that h grows without bound as psi -> 0 (a flat frictionless
wall cannot shear the flow): h ~ (2/3) / psi^2.  The other candidate reading -- the whole
``2(1-cos psi) + 5F_0/(sqrt2 J_0)`` as denominator -- stays bounded as psi -> 0 and is rejected.
In the dilute elastic limit F_0/J_0 -> 0 but B F_0/J_0 -> 2/5/sqrt2, so
h -> (2/3) (1 + sin^2 psi / 2) / (2 (1 - cos psi)).

The dissipation prefactor ``c_diss`` of (6.19) defaults to the printed sqrt(pi/2); an elementary
half-Maxwellian estimate of the wall collision rate gives sqrt(2/pi) instead (SPEC Sec. 6), so it is a
parameter.

Measured in our DEM (benchmarks/wall_energy.py, README "What our DEM says", question 1): the wall-contact
dissipation D gives c = D / ((1-e) k sigma T_0^(1/2)) = 0.90 (e = 0.9, pi/5), 1.60 (e = 0.7, pi/5), 1.26 (e = 0.7,
pi/3), 2.09 (e = 0.9, pi/3): sqrt(pi/2) is the better single constant (RMS log deviation 0.33 vs 0.64 for sqrt(2/pi)),
so it stays the default, though no constant fits.  The "bounded" reading of (6.16) gives slips 10-50x below the DEM's and is not
the default; "printed" and "inner" differ by a near-constant factor that the corrected wall's fit absorbs.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

WALL_MODELS = ("richman", "corrected", "neutral")
SQRT_PI_2 = float(np.sqrt(np.pi / 2))
#: the thesis's fit of (6.29) on its DEM, valid at the bumpiness it was fitted at (psi = pi/5)
THESIS_SLIP_FIT = {"psi": np.pi / 5, "slip_a": 7.3, "slip_b": 8.6}


class SlipFitWarning(UserWarning):
    """The corrected wall (6.29) is used away from the bumpiness its slip fit was made at."""


def slip_fit(model, psi, slip_a=None, slip_b=None):
    """(a, b) of (6.29): the ones passed (a fit at this psi, e.g. the workflow's Fig. 6.7b fit), else the thesis's
    pi/5 fit, with a :class:`SlipFitWarning` if the corrected wall is used at another psi."""
    if slip_a is not None and slip_b is not None:
        return float(slip_a), float(slip_b)
    if model == "corrected" and abs(float(psi) - THESIS_SLIP_FIT["psi"]) > 1e-3:
        warnings.warn(f"corrected wall at psi = {float(psi):.4g}: the slip fit (6.29) a = 7.3, b = 8.6 was made at "
                      "psi = pi/5; pass slip_a, slip_b fitted at this psi", SlipFitWarning, stacklevel=3)
    a = THESIS_SLIP_FIT["slip_a"] if slip_a is None else float(slip_a)
    b = THESIS_SLIP_FIT["slip_b"] if slip_b is None else float(slip_b)
    return a, b


#: the three bracket layouts of (6.16) (module docstring): "printed" (the default), "bounded" (2(1 - cos psi) +
#: 5F/(sqrt2 J) as the whole denominator), "inner" (5F/(sqrt2 J) inside the 2/3 bracket)
H_READINGS = ("printed", "bounded", "inner")


def richman_h(nu0, e, psi, f2, g0, reading: str = "printed"):
    """Richman's slip coefficient h (6.16) at wall concentration ``nu0`` (array ok).

    ``f2`` and ``g0`` are the kinetic functions at ``nu0``; J is recovered from (4.47)
    f2 = 8/(5 sqrt(pi)) nu G J and F from (3.42b), so the same kinetic theory is used in the bulk and at
    the wall.  Bracket layout ``reading``: one of :data:`H_READINGS`, see the module docstring.
    """
    if reading not in H_READINGS:
        raise ValueError(f"reading of Richman's h (6.16) must be one of {H_READINGS}, got {reading!r}")
    nu0 = np.asarray(nu0, float)
    G = nu0 * g0
    F = 1.0 / (4.0 * G) + (1.0 + e) / 2.0
    J = f2 * 5.0 * np.sqrt(np.pi) / (8.0 * nu0 * G)
    B = np.pi * (1.0 + 5.0 / (8.0 * G)) / (12.0 * np.sqrt(2.0))
    s2 = np.sin(psi) ** 2
    one_m_cos = 1.0 - np.cos(psi)
    num = 1.0 + 5.0 * F * (1.0 + B) * s2 / (2.0 * np.sqrt(2.0) * J)
    extra = 5.0 * F / (np.sqrt(2.0) * J)
    if reading == "bounded":
        return (2.0 / 3.0) * num / (2.0 * one_m_cos + extra)
    if reading == "inner":
        return (2.0 / 3.0) * (num / (2.0 * one_m_cos) + extra)
    return (2.0 / 3.0) * num / (2.0 * one_m_cos) + extra


@dataclass
class Wall:
    """One wall model with its parameters; see the module docstring for the formulas."""

    model: str
    e: float
    psi: float
    slip_a: float | None = None
    slip_b: float | None = None
    dissipation_prefactor: float = SQRT_PI_2
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.model not in WALL_MODELS:
            raise ValueError(f"wall must be one of {WALL_MODELS}, got {self.model!r}")
        self.slip_a, self.slip_b = slip_fit(self.model, self.psi, self.slip_a, self.slip_b)
        self.params = {
            "wall": self.model,
            "slip_a": float(self.slip_a),
            "slip_b": float(self.slip_b),
            "dissipation_prefactor": float(self.dissipation_prefactor),
        }

    @property
    def neutral(self) -> bool:
        return self.model == "neutral"

    def slip_coefficient(self, nu0, f2, g0):
        """S with u_w = S (tau/sigma) T_0^(1/2)."""
        if self.model == "neutral":
            return np.zeros_like(np.asarray(nu0, float))
        h = richman_h(nu0, self.e, self.psi, f2, g0)
        if self.model == "richman":
            return SQRT_PI_2 * h
        return h * np.exp(self.slip_a - self.slip_b * self.e)

    @property
    def dissipation_coefficient(self) -> float:
        """D_w with the dissipative part of q_w equal to D_w sigma T_0^(1/2)."""
        if self.model == "neutral":
            return 0.0
        k = 2.0 * (1.0 - np.cos(self.psi)) / np.sin(self.psi) ** 2
        return float(self.dissipation_prefactor * (1.0 - self.e) * k)

    def slip_velocity(self, nu0, T0, tau, sigma, f2, g0):
        """u_w of (6.15)/(6.29), physical variables."""
        return self.slip_coefficient(nu0, f2, g0) * (tau / sigma) * np.sqrt(T0)

    def energy_flux(self, nu0, T0, tau, sigma, f2, g0):
        """q_w of (6.19), physical variables (positive = into the flow)."""
        uw = self.slip_velocity(nu0, T0, tau, sigma, f2, g0)
        return tau * uw - self.dissipation_coefficient * sigma * np.sqrt(T0)
