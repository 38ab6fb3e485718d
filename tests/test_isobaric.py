"""Tests of theory.isobaric: heat capacities at constant normal stress and the reduced slow-mode models."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse.linalg as sla
from scipy.optimize import brentq

from theory import couette, kinetic
from theory.couette_problem import Kinetics
from theory.isobaric import (LEVELS, heat_capacities, slowest_symmetric, switched_slowest_symmetric,
                             two_field, viscous_slip_wavenumber)
from theory.stability import _spectrum, discrete_operator

PI5 = math.pi / 5


@pytest.mark.parametrize("e", [0.7, 0.9, 0.99])
def test_dilute_limit_is_the_monatomic_gas(e):
    # sigma = f1 T -> nu T: c_p/c_v -> 5/3 and -(d ln nu/d ln T)_sigma -> 1 (ideal gas)
    c = heat_capacities(np.array([1e-7]), e)
    assert c["ratio"][0] == pytest.approx(5.0 / 3.0, rel=1e-5)
    assert c["isobaric_slope"][0] == pytest.approx(1.0, rel=1e-5)


@pytest.mark.parametrize("nu", [0.2, 0.45, 0.6])
def test_c_p_is_the_enthalpy_slope_at_constant_normal_stress(nu):
    # independent path: nu(sigma, T) by root finding on kinetic.functions' f1, then
    # c_p = 3/2 nu - sigma (d nu/dT)_sigma / nu (compression work per unit temperature)
    e, T = 0.8, 1e-3
    f1 = lambda x: float(kinetic.functions(np.array([x]), e)["f1"][0])  # noqa: E731
    sigma = f1(nu) * T
    nu_of = lambda TT: brentq(lambda x: f1(x) * TT - sigma, 1e-6, 0.63)  # noqa: E731
    h = 1e-6 * T
    dnu_dT = (nu_of(T + h) - nu_of(T - h)) / (2 * h)
    c_p = 1.5 * nu - sigma * dnu_dT / nu
    assert heat_capacities(np.array([nu]), e)["c_p"][0] == pytest.approx(c_p, rel=1e-5)


@pytest.fixture(scope="module")
def uniform():
    e, nu_bar, H = 0.9, 0.45, 18.0
    return couette.solve(e, PI5, nu_bar, H, "neutral"), e, nu_bar, H


def test_isobaric_temperature_model_gives_the_analytic_cosine_mode(uniform):
    # uniform state, neutral walls (adiabatic, no slip): dT = cos(2 pi y/H) at fixed tau and sigma, and
    # lambda c_p = a_tau - k^2 kappa_eff, with a_tau = dS/dT along the isobar at fixed tau, computed here directly
    s, e, nu_bar, H = uniform
    kin = Kinetics(e)
    T, tau = float(s.T[0]), float(s.tau)
    k0 = kin(np.array([nu_bar]))
    P = -float(k0["f1"][0]) / (float(k0["f1nu"][0]) * T)

    def S(nu, TT):
        kk = kin(np.array([nu]))
        g = tau / (float(kk["f2"][0]) * math.sqrt(TT))
        L = max(1.0, float(kk["Lstar"][0]) * g / math.sqrt(TT))
        return tau * g - float(kk["f3"][0]) * TT ** 1.5 / L

    h = 1e-6 * T
    a_tau = (S(nu_bar + P * h, T + h) - S(nu_bar - P * h, T - h)) / (2 * h)
    kappa = math.sqrt(T) * (float(k0["f4"][0]) + float(k0["f5"][0]) * T * P)
    c_p = float(heat_capacities(np.array([nu_bar]), e)["c_p"][0])
    k = 2 * math.pi / H
    lam, dT, y = slowest_symmetric(s, 201, **LEVELS["+ wall conditions"])
    assert lam.real == pytest.approx((a_tau - k * k * kappa) / c_p, rel=2e-3)
    assert np.corrcoef(dT, np.cos(k * y))[0, 1] ** 2 > 0.999


def test_two_field_mode_is_the_full_operators_mode_of_a_uniform_state(uniform):
    s, e, nu_bar, H = uniform
    tf = two_field(Kinetics(e), nu_bar, float(s.T[0]), 1.0 / H, 2 * math.pi / H)
    full = switched_slowest_symmetric(s, 2)
    assert full["lam"].real == pytest.approx(tf["lam"].real, rel=2e-3)
    # the shares of the mode's capacity add up to one; most of it is x-momentum
    assert sum(full["shares"].values()) == pytest.approx(1.0, abs=1e-6)
    assert full["shares"]["u"] > 0.5
    # without the thermal feedback on the stress the viscous time is shorter
    assert tf["eta_k"] < tf["eta"]


@pytest.fixture(scope="module")
def sheared():
    return couette.solve(0.9, PI5, 0.4473, 18.0, "corrected")


def test_switched_operator_defaults_are_the_stability_operator(sheared):
    # the same linearization (about the collocation solution) as theory.stability.discrete_operator
    r = switched_slowest_symmetric(sheared, 1)
    J, B, y, _ = discrete_operator(sheared, 1)
    mu = sla.eigs(sla.splu((J - 1e-3 * B).tocsc()).solve(B.toarray()), k=6, which="LM")[0]
    lam = 1e-3 + 1.0 / mu
    assert np.min(np.abs(lam - r["lam"])) < 1e-7 * abs(r["lam"])
    # and the discrete steady state's spectrum (theory.stability's growth rates) differs only by the grid error
    assert np.min(np.abs(_spectrum(sheared, 1, 16)[0] - r["lam"])) < 1e-3 * abs(r["lam"])
    assert r["lam_left"] == pytest.approx(r["lam"].real, rel=1e-6)


def test_temperature_model_is_the_full_operator_without_x_inertia(sheared):
    # two independent discretisations of the same reduced problem (x-momentum quasi-static)
    iso = slowest_symmetric(sheared, 201, **LEVELS["+ wall conditions"])[0]
    sw = switched_slowest_symmetric(sheared, 2, inertia_u=1e-9, advect_u=0.0)["lam"]
    assert iso.real == pytest.approx(sw.real, rel=1e-2)
    # and the full mode is several times slower than this temperature mode
    assert switched_slowest_symmetric(sheared, 2)["lam"].real > 3 * sw.real


def test_viscous_slip_wavenumber_limits(uniform):
    # no slip: du = sin(2 pi y/H); perfect slip (stress-free walls): du = cos(pi y/H)
    s, e, nu_bar, H = uniform
    assert viscous_slip_wavenumber(s, 401)["k_eff"] == pytest.approx(2 * math.pi / H, rel=1e-3)
    assert viscous_slip_wavenumber(s, 401, ell=1e6)["k_eff"] == pytest.approx(math.pi / H, rel=1e-3)
    k = [viscous_slip_wavenumber(s, 201, ell=x)["k_eff"] for x in (1.0, 10.0, 100.0)]
    assert k[0] > k[1] > k[2]
