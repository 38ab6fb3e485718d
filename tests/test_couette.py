"""Tests of the Couette boundary-value problem (theory.couette, theory.walls, python -m theory couette)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from theory import couette, kinetic
from theory.packing import NU_M, NU_RCP
from theory.walls import SQRT_PI_2, Wall, richman_h

PI5 = math.pi / 5


@pytest.fixture(scope="module")
def thesis_richman():
    return couette.solve(0.92, PI5, 0.45, 18.0, "richman")


@pytest.fixture(scope="module")
def thesis_corrected():
    return couette.solve(0.7, PI5, 0.45, 18.0, "corrected")


# ------------------------------------------------------------------------------------------- limits
@pytest.mark.parametrize("e,nu_bar,H", [(0.7, 0.45, 18.0), (0.9, 0.3, 10.0), (0.5, 0.58, 40.0)])
def test_neutral_walls_give_the_homogeneous_solution(e, nu_bar, H):
    s = couette.solve(e, PI5, nu_bar, H, "neutral")
    assert s.converged, s.message
    # uniform concentration and temperature, linear velocity without slip, no energy flux
    assert np.allclose(s.nu, nu_bar, rtol=0, atol=1e-10)
    assert np.allclose(s.u, s.y / H, rtol=0, atol=1e-10)
    assert np.allclose(s.T, s.T[0], rtol=1e-9)
    assert np.max(np.abs(s.q)) < 1e-12 * s.sigma * math.sqrt(s.T[0])
    assert s.u_w == 0.0
    # homogeneous simple shear, checked with theory.kinetic directly: sigma = f1 T and the local energy
    # balance tau u' = Gamma with L from kinetic.correlation_length (4.52), an independent code path
    k = kinetic.functions(np.array([nu_bar]), e)
    T = s.T[0]
    assert s.sigma == pytest.approx(k["f1"][0] * T, rel=1e-8)
    assert s.tau == pytest.approx(k["f2"][0] * math.sqrt(T) / H, rel=1e-8)
    L = kinetic.correlation_length(np.array([nu_bar]), np.array([T]), np.array([1.0 / H]), e)[0]
    assert s.tau / H == pytest.approx(k["f3"][0] * T ** 1.5 / L, rel=1e-8)
    h = couette.homogeneous(e, nu_bar, H)  # (the solve's spline table of the kinetic functions: ~1e-9 relative)
    assert s.sigma == pytest.approx(h["sigma"], rel=1e-8) and s.tau == pytest.approx(h["tau"], rel=1e-8)


def test_nearly_elastic_limit_scaling():
    """e -> 1: dissipation ~ (1 - e), so (tau/sigma)^2 ~ (1 - e) and the profiles tend to a limit shape."""
    out = {}
    for e in (0.999, 0.9999):
        s = couette.solve(e, PI5, 0.45, 18.0, "richman")
        assert s.converged, s.message
        out[e] = s
    r = {e: (s.tau / s.sigma) / math.sqrt(1.0 - e) for e, s in out.items()}
    assert r[0.999] == pytest.approx(r[0.9999], rel=0.02)
    a, b = out[0.999], out[0.9999]
    y = np.linspace(0, 18, 50)
    assert np.max(np.abs(a.sample(y)["nu"] - b.sample(y)["nu"])) < 5e-3
    assert (a.T_0 * (1 - 0.999)) == pytest.approx(b.T_0 * (1 - 0.9999), rel=0.05)
    # elastic spheres: no steady state at all
    s = couette.solve(1.0, PI5, 0.45, 18.0, "richman")
    assert not s.converged and "no steady state" in s.message and s.nu is None


# ------------------------------------------------------------------------------------------- solution checks
@pytest.mark.parametrize("fixture", ["thesis_richman", "thesis_corrected"])
def test_solution_satisfies_odes_conditions_mass_symmetry(fixture, request):
    s = request.getfixturevalue(fixture)
    assert s.converged, s.message
    c = s.checks
    assert c["ode_residual"] <= 1e-6 and c["bc_residual"] <= 1e-6
    assert c["mass_error"] <= 1e-8 and c["symmetry_error"] <= 1e-6
    assert c["mesh_error"] <= 1e-6
    assert 0 < s.nu.min() and s.nu.max() < NU_RCP and np.all(s.T > 0)
    assert c["nu_monotone_half_gap"]  # the physical branch: nu rises monotonically from each wall to mid-gap
    H, nu_bar = 18.0, 0.45
    # mass, independently: trapezoid on a fine resampling of the delivered solution
    yf = np.linspace(0, H, 20001)
    f = s.sample(yf)
    assert np.trapezoid(f["nu"], yf) / (nu_bar * H) == pytest.approx(1.0, abs=1e-7)
    # symmetry of the delivered arrays
    assert np.allclose(f["nu"], f["nu"][::-1], atol=1e-9) and np.allclose(f["u"] + f["u"][::-1], 1.0, atol=1e-9)
    # global energy balance (independent of the ODE form): the work of the moving wall, tau * 1, is
    # dissipated in the bulk (int Gamma dy, L from kinetic.correlation_length) and at the two walls
    e = s.parameters["e"]
    k = kinetic.functions(f["nu"], e)
    L = kinetic.correlation_length(f["nu"], f["T"], f["du_dy"], e)
    bulk = np.trapezoid(k["f3"] * f["T"] ** 1.5 / L, yf)
    w = Wall(s.parameters["wall"], e, PI5)
    walls = 2 * w.dissipation_coefficient * s.sigma * math.sqrt(s.T_0)
    assert bulk + walls == pytest.approx(s.tau, rel=1e-6)
    # the slip conditions, from the delivered numbers with each wall's own nu and T
    k0 = kinetic.functions(np.array([s.nu[0], s.nu[-1]]), e)
    uw = w.slip_velocity(np.array([s.nu[0], s.nu[-1]]), np.array([s.T[0], s.T[-1]]), s.tau, s.sigma,
                         k0["f2"], k0["g0"])
    assert s.u[0] == pytest.approx(uw[0], abs=1e-9) and s.u[-1] == pytest.approx(1 - uw[1], abs=1e-9)


def test_full_gap_solution_is_symmetric_and_equals_the_half_gap_one(thesis_corrected):
    """The full gap solved with all six conditions (no symmetry imposed): its own values at y and H - y obey
    nu(y) = nu(H-y), T(y) = T(H-y), u(y) = 1 - u(H-y), q(y) = -q(H-y) (each evaluated from the interpolant)."""
    s = couette.solve(0.7, PI5, 0.45, 18.0, "corrected", symmetric=False)
    assert s.converged, s.message
    y = np.random.default_rng(3).uniform(0.0, 18.0, 200)  # not a mirrored node set
    a, b = s.sample(y), s.sample(18.0 - y)
    assert np.max(np.abs(a["nu"] - b["nu"])) <= 1e-6 * np.max(a["nu"])
    assert np.max(np.abs(a["T"] - b["T"])) <= 1e-6 * np.max(a["T"])
    assert np.max(np.abs(a["u"] - (1.0 - b["u"]))) <= 1e-6
    assert np.max(np.abs(a["q"] + b["q"])) <= 1e-6 * np.max(np.abs(a["q"]))
    # the two walls' slip velocities are computed separately, each from its own nu and T
    assert s.u_slip_bottom == pytest.approx(s.u_slip_top, rel=1e-6)
    assert s.sigma == pytest.approx(thesis_corrected.sigma, rel=1e-6)
    yy = np.linspace(0, 18, 101)
    a, b = s.sample(yy), thesis_corrected.sample(yy)
    for key in ("nu", "u", "T"):
        assert np.max(np.abs(a[key] - b[key])) <= 1e-5 * np.max(np.abs(b[key]))


def test_thesis_physics_small_bumpiness(thesis_corrected, thesis_richman):
    """psi = pi/5: energetic walls (q_w > 0, walls hotter than the core), dense core, slip grows as e drops."""
    for s in (thesis_corrected, thesis_richman):
        assert s.q[0] > 0 > s.q[-1]
        assert s.T[0] > s.T[len(s.T) // 2] and s.nu[0] < s.nu[len(s.nu) // 2]
    assert thesis_corrected.u_w > thesis_richman.u_w


# ------------------------------------------------------------------------------------------- near perfect slip
def test_near_perfect_slip_is_returned_with_its_flag_and_stability():
    """thesis: at psi = pi/5 and e = 0.2 the DEM never reaches a steady state; the corrected slip (6.29) has a steady
    solution with u_w -> 1/2: returned (no threshold refusal), flagged, satisfying its equations, with its growth
    rate; the richman wall at the same e is far from slip and not flagged."""
    s = couette.solve(0.2, PI5, 0.45, 18.0, "corrected")
    assert s.converged and s.status == "converged", s.message
    assert s.near_perfect_slip and 0 < s.bulk_shear < 0.01 and "near perfect slip" in s.message
    assert s.bulk_shear == pytest.approx(1.0 - 2.0 * s.u_w, abs=1e-9)
    c = s.checks
    assert c["ode_residual"] <= 1e-6 and c["bc_residual"] <= 1e-6 and c["mass_error"] <= 1e-8
    assert np.isfinite(s.growth_rate) and s.stability["nodes"] > s.stability["nodes_coarse"]
    r = couette.solve(0.2, PI5, 0.45, 18.0, "richman", stability=False)
    assert r.converged and not r.near_perfect_slip and r.bulk_shear > 0.5 and np.isnan(r.growth_rate)


def test_failures_say_their_kind():
    s = couette.solve(1.0, PI5, 0.45, 18.0, "richman")
    assert not s.converged and s.failure_kind == "physical" and s.status == "elastic"
    assert s.message.startswith("physical failure: ") and s.nu is None and s.y is None
    with pytest.raises(ValueError):
        s.to_profile()
    # a numerical failure: no continuation and a mesh budget too small for the direct solve
    n = couette.solve(0.7, PI5, 0.45, 18.0, "corrected", continuation=False, max_nodes=70)
    assert not n.converged and n.failure_kind == "numerical" and n.message.startswith("numerical failure: ")
    assert n.status in couette.TERMINATION_MESSAGES and couette.FAILURE_KINDS[n.status] == "numerical"


def test_outcome_does_not_depend_on_the_clock(monkeypatch):
    """Budgets are collocation solves and nodes: a clock that jumps 100 s per reading changes nothing."""
    ref = couette.solve(0.5, PI5, 0.45, 18.0, "corrected", error_estimate=False)
    t = [0.0]

    def jumpy():
        t[0] += 100.0
        return t[0]

    monkeypatch.setattr(couette.time, "perf_counter", jumpy)
    s = couette.solve(0.5, PI5, 0.45, 18.0, "corrected", error_estimate=False)
    assert s.converged == ref.converged and s.message == ref.message and s.iterations == ref.iterations
    assert s.sigma == ref.sigma


@pytest.mark.parametrize("kw,name", [
    (dict(e=0.0), "e"), (dict(e=1.5), "e"), (dict(e=float("nan")), "e"),
    (dict(nu_bar=0.0), "nu_bar"), (dict(nu_bar=0.7), "nu_bar"),
    (dict(psi=0.0), "psi"), (dict(psi=math.pi / 2), "psi"), (dict(psi=-1.0), "psi"),
    (dict(H=0.0), "H"), (dict(H=-3.0), "H"), (dict(wall="flat"), "wall"),
])
def test_bad_input_raises_value_error_naming_parameter_and_range(kw, name):
    args = dict(e=0.7, psi=PI5, nu_bar=0.45, H=18.0, wall="richman")
    args.update(kw)
    with pytest.raises(ValueError) as ei:
        couette.solve(**args)
    msg = str(ei.value)
    assert msg.startswith(name + " ")
    if name != "wall":
        assert "(0, " in msg  # the allowed range
    else:
        assert "richman" in msg and "corrected" in msg and "neutral" in msg


# ------------------------------------------------------------------------------------------- walls
def test_richman_h_layout_grows_without_bound_for_flat_walls():
    k = kinetic.functions(np.array([0.3]), 0.9)
    hs = [richman_h(0.3, 0.9, psi, k["f2"], k["g0"])[0] for psi in (0.4, 0.1, 0.01)]
    assert hs[0] < hs[1] < hs[2] and hs[2] > 1e3
    assert hs[2] * 0.01 ** 2 == pytest.approx(2 / 3, rel=1e-3)  # h ~ (2/3)/psi^2
    kd = kinetic.functions(np.array([1e-7]), 1.0)  # dilute elastic: F/J -> 0, B F/J -> 2/(5 sqrt 2)
    assert richman_h(1e-7, 1.0, PI5, kd["f2"], kd["g0"])[0] == pytest.approx(
        (2 / 3) * (1 + 0.5 * math.sin(PI5) ** 2) / (2 * (1 - math.cos(PI5))), rel=1e-5)


def test_wall_models_and_parameters():
    k = kinetic.functions(np.array([0.3]), 0.7)
    r = Wall("richman", 0.7, PI5)
    c = Wall("corrected", 0.7, PI5, slip_a=7.3, slip_b=8.6)
    n = Wall("neutral", 0.7, PI5)
    Sr = r.slip_coefficient(np.array([0.3]), k["f2"], k["g0"])[0]
    Sc = c.slip_coefficient(np.array([0.3]), k["f2"], k["g0"])[0]
    assert Sc / Sr == pytest.approx(math.exp(7.3 - 8.6 * 0.7) / SQRT_PI_2)
    assert n.slip_coefficient(np.array([0.3]), k["f2"], k["g0"])[0] == 0 and n.dissipation_coefficient == 0
    assert r.dissipation_coefficient == pytest.approx(
        SQRT_PI_2 * 0.3 * 2 * (1 - math.cos(PI5)) / math.sin(PI5) ** 2)
    alt = Wall("richman", 0.7, PI5, dissipation_prefactor=math.sqrt(2 / math.pi))
    assert alt.dissipation_coefficient / r.dissipation_coefficient == pytest.approx(2 / math.pi)
    # a weaker wall sink gives a hotter flow
    s1 = couette.solve(0.9, PI5, 0.45, 18.0, "richman")
    s2 = couette.solve(0.9, PI5, 0.45, 18.0, "richman", dissipation_prefactor=math.sqrt(2 / math.pi))
    assert s1.converged and s2.converged and s2.T_0 > s1.T_0


# ------------------------------------------------------------------------------------------- output
def test_profile_roundtrip_and_cli(tmp_path, thesis_corrected):
    from theory.__main__ import main
    from theory.profiles import read_profile

    p = read_profile(thesis_corrected.write(tmp_path / "a.h5"))
    assert p.source == "theory" and p.attrs["converged"] is True or p.attrs["converged"] == 1
    for f in ("y", "nu", "u", "T", "q", "du_dy"):
        assert np.allclose(p.fields[f], getattr(thesis_corrected, f))
    for k in ("sigma", "tau", "u_slip", "nu_0", "T_0"):
        assert k in p.scalars
    assert p.attrs["wall"] == "corrected" and p.attrs["parameters"]["slip_a"] == 7.3
    out = tmp_path / "cli.h5"
    rc = main(["couette", "--e", "0.92", "--psi", "0.6283", "--nu-bar", "0.45", "--H", "18", "--wall", "richman",
               "--quiet", "-o", str(out)])
    assert rc == 0 and read_profile(out).scalars["sigma"] > 0
    bad = tmp_path / "bad.h5"
    assert main(["couette", "--e", "1.0", "--psi", "0.6283", "--nu-bar", "0.45", "-o", str(bad)]) == 2
    assert not bad.exists()
    assert main(["couette", "--e", "0", "--psi", "0.6283", "--nu-bar", "0.45", "-o", str(bad)]) == 1
    assert not bad.exists()


def test_cli_figures_dispatch():
    from theory.__main__ import main

    with pytest.raises(SystemExit) as ei:
        main(["figures", "--help"])
    assert ei.value.code == 0
    assert main(["nonsense"]) == 1


def test_stress_ratio_trends_of_thesis_fig_6_12():
    """Fig. 6.12: with (6.29) at psi = pi/5 tau/sigma peaks near e = 0.8 (slip grows towards perfect slip below);
    with neutral walls (psi = pi/3, nu_bar = 0.44) tau/sigma decreases with e."""
    corr = {e: couette.solve(e, PI5, 0.45, 18.0, "corrected") for e in (0.6, 0.8, 0.92)}
    neut = {e: couette.solve(e, math.pi / 3, 0.44, 18.0, "neutral") for e in (0.6, 0.8, 0.92)}
    assert all(s.converged for s in list(corr.values()) + list(neut.values()))
    rc = {e: s.tau / s.sigma for e, s in corr.items()}
    rn = [neut[e].tau / neut[e].sigma for e in (0.6, 0.8, 0.92)]
    assert rc[0.8] > rc[0.6] and rc[0.8] > rc[0.92]
    assert rn[0] > rn[1] > rn[2]
    assert corr[0.6].u_w > corr[0.8].u_w > corr[0.92].u_w


def test_wide_gap_by_continuation_in_H():
    """H = 200: the core approaches the homogeneous state of the (lower) core stress ratio; found by
    continuation in the gap from H = 40; slip decreases and the wall region keeps its thickness."""
    s = couette.solve(0.9, 0.6, 0.45, 200.0, "richman")
    s40 = couette.solve(0.9, 0.6, 0.45, 40.0, "richman")
    assert s.converged and s40.converged, s.message
    c = s.checks
    assert c["ode_residual"] <= 1e-6 and c["bc_residual"] <= 1e-6 and c["mass_error"] <= 1e-8
    assert s.u_w < s40.u_w
    mid = s.sample(np.linspace(60, 140, 9))["nu"]
    assert np.ptp(mid) < 0.01  # a nearly uniform core


# ------------------------------------------------------------------------------------------- walls, same e
def test_corrected_vs_richman_at_the_same_e():
    """(6.29) vs (6.15): S_corr / S_rich = exp(a - b e) / sqrt(pi/2), so the corrected wall slips more below
    e* = (a - ln sqrt(pi/2)) / b = 0.8226 and less above it; at e* both walls are the same wall."""
    e_star = (7.3 - math.log(SQRT_PI_2)) / 8.6
    for e, more in ((0.7, True), (0.92, False)):
        c, r = (couette.solve(e, PI5, 0.45, 18.0, w, stability=False) for w in ("corrected", "richman"))
        assert c.converged and r.converged
        assert (c.u_w > r.u_w) == more
    c, r = (couette.solve(e_star, PI5, 0.45, 18.0, w, stability=False) for w in ("corrected", "richman"))
    assert c.sigma == pytest.approx(r.sigma, rel=1e-9) and c.u_w == pytest.approx(r.u_w, rel=1e-9)


def test_corrected_wall_away_from_pi5_warns_or_takes_its_fit():
    from theory.walls import SlipFitWarning

    with pytest.warns(SlipFitWarning, match="pi/5"):
        s = couette.solve(0.8, math.pi / 3, 0.45, 18.0, "corrected", stability=False)
    assert s.parameters["slip_a"] == 7.3 and s.parameters["slip_b"] == 8.6
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", SlipFitWarning)
        f = couette.solve(0.8, math.pi / 3, 0.45, 18.0, "corrected", slip_a=3.0, slip_b=4.0, stability=False)
        couette.solve(0.8, PI5, 0.45, 18.0, "corrected", stability=False)  # the fit's own psi: no warning
    assert f.converged and f.parameters["slip_a"] == 3.0
    w = Wall("corrected", 0.8, math.pi / 3, slip_a=3.0, slip_b=4.0)
    k = kinetic.functions(np.array([f.nu_0]), 0.8)
    S = w.slip_coefficient(np.array([f.nu_0]), k["f2"], k["g0"])[0]
    assert f.u_w == pytest.approx(S * f.tau / f.sigma * math.sqrt(f.T_0), rel=1e-8)  # the fit passed is used


# ------------------------------------------------------------------------------------------- Torquato g0
def test_torquato_g0_across_its_kink():
    """(4.27): g0' jumps at nu_f = 0.49; the thesis case crosses it and is solved as a two-piece problem with the
    crossing height an unknown: nu = nu_f there, both pieces' equations hold, the mesh error is small."""
    s = couette.solve(0.7, PI5, 0.45, 18.0, "richman", g0="torquato", stability=False)
    assert s.converged, s.message
    c = s.checks
    assert c["n_pieces"] == 2 and c["mesh_error"] <= 1e-8 and c["ode_residual"] <= 1e-6 and c["bc_residual"] <= 1e-6
    yc = float(s._sol.c[1])
    assert s.sample(np.array([yc]))["nu"][0] == pytest.approx(0.49, abs=1e-9)
    d = s.sample(np.array([yc - 1e-6, yc + 1e-6]))
    assert d["nu"][0] < 0.49 < d["nu"][1]
    # nu' jumps at the crossing as (6.8) says: nu' = q/(T^1.5 D) with D from each side's g0'
    k = s._sampler(np.array([yc - 1e-9, yc + 1e-9]))
    assert k["dnu"][1] / k["dnu"][0] != pytest.approx(1.0, abs=1e-3)
    assert k["q"][0] == pytest.approx(k["q"][1], rel=1e-7) and k["u"][0] == pytest.approx(k["u"][1], abs=1e-9)


# ------------------------------------------------------------------------------------------- linear stability
@pytest.mark.parametrize("nu_bar", [0.3, 0.58])
def test_stability_operator_has_the_homogeneous_cooling_mode(nu_bar):
    """Neutral walls, homogeneous shear: a uniform temperature perturbation is an exact mode of the linearized
    equations with 3/2 nu lambda = d(tau u' - Gamma)/dT = (1/2 - 3/2) Gamma/T (L = 1) or (1/2 - 2) Gamma/T
    (L = L* u'/T^(1/2) > 1)."""
    from theory import stability

    s = couette.solve(0.7, PI5, nu_bar, 18.0, "neutral")
    h = couette.homogeneous(0.7, nu_bar, 18.0)
    k = kinetic.functions(np.array([nu_bar]), 0.7)
    T, L = h["T"], h["L"]
    Gamma = k["f3"][0] * T ** 1.5 / L
    lam_hand = (-1.0 if L > 1.0 else -2.0 / 3.0) * Gamma / (nu_bar * T)
    J, B, y, res = stability.discrete_operator(s)
    assert res < 1e-8  # the homogeneous state solves the discrete equations
    import scipy.linalg

    lam = scipy.linalg.eig(J.toarray(), B.toarray(), right=False)
    lam = lam[np.isfinite(lam)]
    assert np.min(np.abs(lam - lam_hand)) <= 1e-6 * abs(lam_hand)
    assert (L > 1.0) == (nu_bar == 0.58)  # both branches of (4.52) are exercised
    # the shift-invert Arnoldi used by growth_rate finds the same rightmost eigenvalue as the dense solve
    g = stability.growth_rate(s)
    assert g["growth_rate_coarse"] == pytest.approx(float(np.max(lam.real)), rel=1e-6, abs=1e-12)


def test_cli_writes_a_near_slip_solution_with_its_flags(tmp_path):
    from theory.__main__ import main
    from theory.profiles import read_profile

    out = tmp_path / "slip.h5"
    assert main(["couette", "--e", "0.2", "--psi", "0.6283185307179586", "--nu-bar", "0.45", "--wall", "corrected",
                 "--quiet", "-o", str(out)]) == 0
    p = read_profile(out)
    assert bool(p.attrs["near_perfect_slip"]) and 0 < float(p.attrs["bulk_shear"]) < 0.01
    assert np.isfinite(float(p.attrs["growth_rate"])) and p.attrs["status"] == "converged"


# ------------------------------------------------------------------------------------------- tabulated RHS
@pytest.mark.parametrize("g0", ["thesis", "torquato"])
def test_table_jacobian_is_the_derivative_of_the_tabulated_rhs(thesis_corrected, g0):
    """fun_jac of a tabulated problem (spline table: thesis g0; linear table: Torquato's search table) is the
    derivative of its own fun: central differences in the logit z, in Q and in log r agree to 1e-5."""
    from theory.couette import _Case

    case = _Case(dict(thesis_corrected.parameters, g0=g0), 20000, True)
    pr = case.fast
    assert pr.table is not None and (pr.splines is None) == (g0 == "torquato")
    sol = thesis_corrected._sol
    x = np.linspace(0.0, pr.b, 37)
    Y, p = sol.sol(x), np.asarray(sol.p, float)
    J, Jp = pr.fun_jac(x, Y, p)
    for j, h in ((0, 1e-6), (1, 1e-9)):
        dY = np.zeros_like(Y)
        dY[j] = h
        num = (pr.fun(x, Y + dY, p) - pr.fun(x, Y - dY, p)) / (2 * h)
        assert np.max(np.abs(num - J[:, j])) <= 1e-5 * np.max(np.abs(J[:, j])) + 1e-12, j
    num_p = (pr.fun(x, Y, p + 1e-7) - pr.fun(x, Y, p - 1e-7)) / 2e-7
    assert np.max(np.abs(num_p - Jp[:, 0])) <= 1e-5 * np.max(np.abs(Jp[:, 0]))


def test_tables_are_shared_per_kinetics_and_wall_only():
    """A table depends on e, g0 and the wall model, not on nu_bar or H: the same arrays are reused for another gap,
    and another wall model at the same e gets its own slip column."""
    from theory.couette import _Case

    base = dict(e=0.8, psi=PI5, nu_bar=0.45, H=18.0, wall="richman", slip_a=7.3, slip_b=8.6,
                dissipation_prefactor=SQRT_PI_2, g0="thesis", nu_s=NU_RCP, nu_m=NU_M, tol=1e-7, symmetric=True, near_slip=0.01)
    a = _Case(dict(base), 1000, True).fast
    b = _Case(dict(base, nu_bar=0.3, H=10.0), 1000, True).fast
    c = _Case(dict(base, wall="corrected"), 1000, True).fast
    assert a.splines[1] is b.splines[1]
    assert np.allclose(a.table[1][:, :5], c.table[1][:, :5], rtol=0, atol=0)  # same kinetics
    assert not np.allclose(a.table[1][:, 5], c.table[1][:, 5])  # different slip coefficient
