"""benchmarks/slow_mode_wall.py: the theory's wall relations on its own eigenvector (the known limit), the DEM reading
applied to the theory's mode (it must return the theory's numbers), and the small pieces on synthetic input."""
from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.slow_mode_shape import OBS, theory_mode
from benchmarks.slow_mode_wall import (WALL_ENTRIES, _kin, dem_wall_one, eos, layer_du, log_derivs, misfit_share,
                                       profile_k, slip_law, slip_law_stress, theory_slices, theory_wall, wall_layer)

H = 18.0
NS = 19
EDGES = -0.5 + np.arange(NS + 1.0)  # the runner's slices: 1 d wide, the first and last half outside [0, H]


@pytest.fixture(scope="module")
def thesis_mode():
    th = theory_mode(0.9, math.pi / 5, 0.4473, "corrected", EDGES)
    assert th["ok"]
    return th, theory_wall(th, EDGES, 0.9, math.pi / 5)


def test_wall_relations_hold_on_the_eigenvector(thesis_mode):
    """(1) the linearized slip law on the nodal wall values gives the eigenvector's own du(0) (the wall row has no
    time derivative); (2) d ln sigma = chi dnu/nu + dT/T is one number across the gap (quasi-static y-momentum)."""
    th, tw = thesis_mode
    assert abs(tw["check_slip"]) < 1e-4
    assert tw["check_sigma"] < 1e-4
    assert tw["eos_wall"]["total"] == pytest.approx(tw["eos_core"]["total"], rel=1e-4)
    assert tw["eos_core"]["total"] == pytest.approx(tw["dlnsigma"], rel=0.02)  # theory_observables' own H/2 value
    # the mapped mode conserves mass in the DEM's count convention (wall slices: half their width in the gap)
    dc = th["counts"] * th["P"][:NS]
    assert abs(dc.sum()) < 1e-4 * np.abs(dc).sum()
    # read the DEM way (first-slice values for the wall's) the slip law stays within 10 % of the nodal du(0)/u_w here
    assert tw["law_slice"]["total"] == pytest.approx(tw["dlnuw_node"], rel=0.1)
    # the theory's own steady profile gives its own equation-of-state stiffness: k = 1
    assert tw["k_profile"] == pytest.approx(1.0, abs=0.02)
    assert tw["nu1"] == pytest.approx(tw["nu0"], rel=0.05) and 0 < tw["lam0"] < 0.2


def _dem_from_theory(th, tw):
    """A DEM pattern and reference state that are exactly the theory's mode and steady state read on the slices."""
    ts = theory_slices(th["sol"], EDGES)
    dX = th["stats"]["dX"]
    px = th["per_X"]
    obs = {"X": dX, "slip": px["slip"] * dX, "sigma_w": px["sigma_w"] * dX, "tau_w": px["tau_w"] * dX,
           "T_mean": px["T_mean"] * dX}
    Af = np.concatenate([th["P"], [obs[k] for k in OBS]])
    qref = {"nu": th["counts"], "u": ts["u"], "T": ts["T"], "slip": ts["u"][0]}
    return Af, qref


def test_dem_reading_of_the_theory_mode_returns_the_theory(thesis_mode):
    th, tw = thesis_mode
    Af, qref = _dem_from_theory(th, tw)
    kin = _kin(th["sol"])
    d = dem_wall_one(Af, qref, EDGES, kin, 0.9, math.pi / 5, th["P"])
    for k_dem, k_th in (("dlnnu1", "dlnnu1"), ("dnu1", "dnu1"), ("dlnT1", "dlnT1"), ("dslip", "dslip_slice"),
                        ("dslip_L", "dslip_L"), ("dlnnu_layer", "dlnnu_layer"), ("wall_mass_share", "wall_mass_share"),
                        ("dlnuw", "dlnuw_slice"), ("dlnsigma", "dlnsigma"), ("nu1", "nu1"), ("nu_layer", "nu_layer")):
        assert d[k_dem] == pytest.approx(tw[k_th], rel=2e-3, abs=1e-6), k_dem
    assert d["law"]["total"] == pytest.approx(tw["law_slice"]["total"], rel=2e-3)
    # the DEM's equation of state read from this profile is the theory's (k = 1), so (2) with it is (2) with f1;
    # on the slices (2) holds to the slice averaging: within 10 % of its terms
    assert d["k_dem"] == pytest.approx(1.0, abs=0.02)
    assert d["eos_core_dem"]["total"] == pytest.approx(d["eos_core"]["total"], abs=0.03 * abs(d["eos_core"]["nu"]))
    assert abs(d["eos_core"]["total"] - tw["dlnsigma"]) < 0.1 * abs(d["eos_core"]["nu"])
    # the exact theory shape leaves no misfit; a misfit put into the wall slices alone is found there
    assert np.allclose(d["_R"], 0.0, atol=1e-12)
    R = np.zeros(3 * NS)
    R[WALL_ENTRIES(NS)] = 0.01
    Af2 = Af.copy()
    Af2[:3 * NS] += R - th["P"] * float(R @ th["P"]) / float(th["P"] @ th["P"])  # orthogonal to P: the misfit
    d2 = dem_wall_one(Af2, qref, EDGES, kin, 0.9, math.pi / 5, th["P"])
    share, null, _ = misfit_share(d2["_R"], np.full(3 * NS, 1e-6), NS)
    assert share > 0.9 and null == pytest.approx(6 / 57)


def test_profile_k_recovers_a_known_stiffness():
    kin = _kin_plain(0.8)
    nu = np.linspace(0.45, 0.58, 9)
    f1 = kin(nu)["f1"]
    T = 2e-3 / f1 ** 0.8  # a uniform sigma with F = f1^0.8
    k, err = profile_k(kin, nu, T)
    assert k == pytest.approx(0.8, abs=1e-9) and err < 1e-9
    k2, err2 = profile_k(kin, nu, T * (1 + 0.01 * np.sin(7 * nu)))
    assert abs(k2 - 0.8) < 5 * err2 + 0.02 and err2 > 0


def _kin_plain(e):
    from theory.couette_problem import Kinetics

    return Kinetics(e)


def test_slip_law_forms_and_eos_agree():
    kin = _kin_plain(0.8)
    dd = log_derivs(kin, 0.8, math.pi / 5, 0.3)
    assert dd["chi"] == pytest.approx(0.3 * dd["lnf1"])
    dnu, dlnT, dlntau = 0.02, -0.1, 0.05
    dlnsig = dd["lnf1"] * dnu + dlnT  # sigma = f1 T
    a, b = slip_law(dd, dnu, dlnT, dlntau), slip_law_stress(dd, dnu, dlnT, dlntau, dlnsig)
    assert a["total"] == pytest.approx(b["total"], rel=1e-12)
    assert eos(dd["chi"], dnu / 0.3, dlnT)["total"] == pytest.approx(dlnsig, rel=1e-12)
    # d ln h/d nu against a direct difference of Richman's h
    from theory.walls import richman_h

    k1, k2 = kin(np.array([0.301])), kin(np.array([0.299]))
    num = (math.log(richman_h(0.301, 0.8, math.pi / 5, k1["f2"], k1["g0"])[0])
           - math.log(richman_h(0.299, 0.8, math.pi / 5, k2["f2"], k2["g0"])[0])) / 0.002
    assert dd["lnh"] == pytest.approx(num, rel=1e-4)


def test_layer_averages():
    m = np.full(NS, 0.4)
    m[0] = m[-1] = 0.1
    u = np.linspace(0.1, 0.9, NS)
    z = np.zeros(NS)
    # a uniform du (odd: +c at the bottom, -c at the top) is the layer's du; a relative mass change alone moves the
    # mass-weighted u towards the heavier slice
    du = np.where(np.arange(NS) < NS // 2, 0.02, -0.02)
    assert layer_du(m, u, z, du) == pytest.approx(0.02)
    dlnm = np.zeros(NS)
    dlnm[0] = dlnm[-1] = 1.0
    U = (m[0] * u[0] + m[1] * u[1]) / (m[0] + m[1])
    assert layer_du(m, u, dlnm, z) == pytest.approx(m[0] * (u[0] - U) / (m[0] + m[1]))
    nuL, dln = wall_layer(m, np.full(NS, 0.05), EDGES)
    assert nuL == pytest.approx((0.1 + 0.4) / 1.5) and dln == pytest.approx(0.05)
