"""The DEM-physics analysis scripts of issue 14 (benchmarks/pocket_content, near_wall_collapse, relaxation) on
inputs with known answers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.near_wall_collapse import gradient_bias
from benchmarks.pocket_content import cap_volume_below
from benchmarks.relaxation import bin_series, relax_fit


def test_cap_volume_limits_and_monte_carlo():
    R = np.full(5, 0.5)
    y = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    V = cap_volume_below(y, R, 0.0)
    full = math.pi / 6.0
    assert V == pytest.approx([full, full, full / 2, 0.0, 0.0], abs=1e-15)
    # a cap of height 0.2 (centre at 0.3) against Monte Carlo over the ball
    rng = np.random.default_rng(1)
    p = rng.uniform(-0.5, 0.5, (400_000, 3))
    inside = (p ** 2).sum(axis=1) <= 0.25
    mc = full * np.mean(p[inside, 1] + 0.3 <= 0.0)
    assert cap_volume_below(np.array([0.3]), np.array([0.5]), 0.0)[0] == pytest.approx(mc, rel=0.02)


def test_relaxation_fit_recovers_a_known_time():
    t = np.arange(0.0, 1500.0, 1.0)
    rng = np.random.default_rng(2)
    q = 0.66 - 0.05 * np.exp(-t / 400.0) + rng.normal(0, 2e-3, t.size)
    tb, qb = bin_series(t, q, 20.0)
    assert len(tb) == 74 and np.all(np.diff(tb) > 0)
    tau, dtau, qi, dqi = relax_fit(tb, qb)
    assert abs(tau - 400.0) < 4 * dtau and dtau < 40
    assert abs(qi - 0.66) < 4 * dqi


def test_gradient_bias_is_one_for_a_uniform_profile_and_above_one_for_layering():
    e = 0.8
    coarse = {"nu": np.full(3, 0.4), "T": np.full(3, 1e-3)}
    fine = {"nu": np.full(12, 0.4), "T": np.full(12, 1e-3)}
    assert gradient_bias(coarse, fine, e) == pytest.approx(1.0, rel=1e-12)
    # layered sub-slices with the same mean: f1 is convex, the mass-weighted mean of f1 exceeds f1(mean)
    fine_l = {"nu": np.tile([0.2, 0.5, 0.55, 0.35], 3), "T": np.full(12, 1e-3)}
    coarse_l = {"nu": np.full(3, 0.4), "T": np.full(3, 1e-3)}
    assert np.all(gradient_bias(coarse_l, fine_l, e) > 1.2)


# ------------------------------------------------------------------ issue 14, question 1: wall dissipation estimator
@pytest.mark.lammps
def test_wallpower_lines_integrate_the_dashpot_loss_of_real_collisions(tmp_path):
    """The benchmark's deck lines (benchmarks/wall_energy.wallpower_lines, sampled every step) summed over whole
    LAMMPS collisions equal the normal kinetic energy each pair class lost, class by class: flowing spheres hitting
    a bottom glued sphere (D_bottom), a moving top glued sphere (D_top), each other (Gamma), the flat planes."""
    from benchmarks.wall_energy import wallpower_lines
    from benchmarks._collisions import onset_gap, run_collision_box
    from lammps_inputs.contact import contact_model, interaction_commands, motion_commands
    from lammps_inputs.deck import flat_wall_fixes

    e, H, K = 0.7, 6.0, 6
    c = contact_model(e, kn=2000.0, nc=50)
    dt, w0 = c.dt, 1.0
    m = math.pi / 6
    mg = m * c.rho_glued
    # (kind, [(type, pos, vel)], normal, wall velocity, mass whose normal kinetic energy the collision removes:
    # the flowing sphere's own against a kinematically moved glued sphere, m/2 for a flow-flow pair)
    exps = []
    for k in range(K):
        g = onset_gap((k + 0.5) / K, dt, w0)
        n = np.array([0.3, 1.0, -0.2]) / np.linalg.norm([0.3, 1.0, -0.2])
        gb = np.array([0.0, -0.5, 0.0])
        exps.append(("bottom", [(2, gb, np.zeros(3)), (1, gb + (1 + g) * n, -w0 * n)], n, np.zeros(3), m))
        nt = np.array([-0.25, -1.0, 0.35]) / np.linalg.norm([-0.25, -1.0, 0.35])
        gt, Vt = np.array([0.0, H + 0.5, 0.0]), np.array([1.0, 0.0, 0.0])
        exps.append(("top", [(3, gt, Vt), (1, gt + (1 + g) * nt, Vt - w0 * nt)], nt, Vt, m))
        nf = np.array([1.0, 0.4, 0.7]) / np.linalg.norm([1.0, 0.4, 0.7])
        cc, r = np.array([0.0, 0.5 * H, 0.0]), 0.5 * (1 + g)
        exps.append(("flow", [(1, cc - r * nf, 0.5 * w0 * nf), (1, cc + r * nf, -0.5 * w0 * nf)], nf, None, m / 2))
        exps.append(("flat_b", [(1, np.array([0.0, -0.5 + g, 0.0]), np.array([0.2, -w0, 0.0]))],
                     np.array([0.0, 1.0, 0.0]), np.zeros(3), m))
    nsteps = int(3 * math.sqrt(2.0) * c.t_c / dt) + 10
    lines, _ = flat_wall_fixes(interaction_commands(c, H), H)
    lines += motion_commands(1.0) + ["variable chunk index 0"]
    lines += wallpower_lines(True, nsteps, every=1, out=str(tmp_path / "wp")).splitlines()
    ids, v = run_collision_box(c, H, [atoms for _, atoms, *_rest in exps], lines, nsteps)
    lost = {}
    for i, (kind, atoms, n, V, meff) in enumerate(exps):
        if kind == "flow":
            a, b = ids[i]
            before, after = np.dot(atoms[1][2] - atoms[0][2], n), np.dot(v[b - 1] - v[a - 1], n)
        else:
            b = ids[i][-1]
            before, after = np.dot(atoms[-1][2] - V, n), np.dot(v[b - 1] - V, n)
        lost[kind] = lost.get(kind, 0.0) + 0.5 * meff * (before ** 2 - after ** 2)
    row = np.loadtxt(tmp_path / "wp.0.txt", ndmin=2)[-1]
    S = {"bottom": row[1] - row[2], "top": row[3] - row[4] - (row[1] - row[2]), "flow": row[4],
         "flat_b": row[5], "flat_t": row[6]}
    T = nsteps * dt  # the fix averages over every step of the run: mean * duration = time integral
    meff_g = m * mg / (m + mg)
    got = {"bottom": meff_g * c.gamma_n * S["bottom"] * T, "top": meff_g * c.gamma_n * S["top"] * T,
           "flow": 0.5 * m * c.gamma_n * S["flow"] * T, "flat_b": m * c.gamma_n_wall * S["flat_b"] * T}
    ratio = {k: got[k] / lost[k] for k in got}
    assert all(abs(r - 1.0) < 0.03 for r in ratio.values()), ratio
    assert S["flat_t"] == 0.0


def test_richman_h_readings():
    """(6.16)'s three bracket layouts: 'inner' = printed - 5F/(3 sqrt2 J); 'bounded' stays finite as psi -> 0 while
    the printed one grows as (2/3)/psi^2; an unknown reading is refused by name."""
    from theory import kinetic
    from theory.walls import richman_h

    k = kinetic.functions(np.array([0.4]), 0.8)
    G = 0.4 * k["g0"][0]
    F = 1 / (4 * G) + 0.9
    J = k["f2"][0] * 5 * math.sqrt(math.pi) / (8 * 0.4 * G)
    hp, hi = (richman_h(0.4, 0.8, math.pi / 5, k["f2"], k["g0"], r)[0] for r in ("printed", "inner"))
    assert hp - hi == pytest.approx(5 * F / (3 * math.sqrt(2) * J), rel=1e-12)
    hb = [richman_h(0.4, 0.8, psi, k["f2"], k["g0"], "bounded")[0] for psi in (0.1, 0.01, 0.001)]
    assert hb[2] == pytest.approx(hb[1], rel=1e-3) and hb[2] < 1.0
    with pytest.raises(ValueError, match="reading"):
        richman_h(0.4, 0.8, math.pi / 5, k["f2"], k["g0"], "other")


def test_slow_mode_parity_and_central_mass_change():
    """benchmarks/slow_mode.describe on a real steady solution: a symmetric concentration perturbation is '+' and
    moves mass into (or out of) the central half, an antisymmetric one is '-' with no central-mass change."""
    from benchmarks.slow_mode import H, describe
    from theory import couette

    s = couette.solve(0.9, math.pi / 5, 0.45, H, "richman")
    y = np.linspace(0.0, H, 181)
    n = y.size
    bump = np.cos(2 * math.pi * y / H)           # symmetric about H/2, mass-free
    shift = np.sin(math.pi * (y - H / 2) / H)    # antisymmetric
    T = s.sample(y)["T"]
    for shape, parity in ((bump, "+"), (shift, "-")):  # dT/T = 0.1 shape, dnu/nu ~ 2 shape
        vec = np.concatenate([shape, np.zeros(n), 0.1 * shape * T, np.zeros(n - 1)])
        par, shares, dX = describe(vec.astype(complex), y, s)
        assert par == parity
        assert shares[1] == 0.0 and shares[0] > shares[2]
        assert (abs(dX) > 0.1) if parity == "+" else (abs(dX) < 1e-3)


def test_rest_start_decay_fit_recovers_a_lifetime():
    from benchmarks.rest_start import decay_fit

    t = np.arange(200.0, 3000.0, 100.0)
    rng = np.random.default_rng(3)
    a = -0.8 * np.exp(-(t - 200.0) / 900.0) + rng.normal(0, 0.01, t.size)
    tau, dtau, a0 = decay_fit(t, a)
    assert abs(tau - 900.0) < 4 * dtau and dtau < 100 and a0 == pytest.approx(-0.8, abs=0.05)


def test_slab_volume_sums_to_the_sphere_and_matches_the_cap():
    from benchmarks.near_wall_collapse import slab_volume

    rng = np.random.default_rng(4)
    y = rng.uniform(-0.4, 3.4, 50)
    r = np.full(y.size, 0.5)
    edges = np.linspace(-1.0, 4.0, 21)
    tot = sum(slab_volume(y, r, a, b) for a, b in zip(edges[:-1], edges[1:]))
    assert tot == pytest.approx(np.full(y.size, math.pi / 6.0), rel=1e-12)
    # the part above y = 0 of a sphere centred at -0.2: the cap of height 0.3, pi h^2 (3r - h)/3
    h = 0.3
    assert slab_volume(np.array([-0.2]), np.array([0.5]), 0.0, 1.0)[0] == pytest.approx(
        math.pi * h * h * (1.5 - h) / 3.0, rel=1e-12)


def test_mean_free_path_dilute_limit():
    from benchmarks.near_wall_collapse import mean_free_path

    # dilute: g0 -> 1, lambda -> 1/(sqrt2 pi n d^2) with n = 6 nu/pi
    nu = np.array([1e-4])
    assert mean_free_path(nu, 0.9)[0] == pytest.approx(1.0 / (math.sqrt(2.0) * math.pi * 6.0 * nu[0] / math.pi),
                                                       rel=1e-3)
    lam = mean_free_path(np.array([0.2, 0.4, 0.5]), 0.9)
    assert np.all(np.diff(lam) < 0)  # denser: shorter


def test_slow_mode_sweep_fit_errors_cover_the_truth_and_flag_no_relaxation():
    """benchmarks.slow_mode_sweep.relax_fit_errors on correlated (AR(1)) noise: the known tau lies within 3 errors in
    most of 40 replicas, the errors are of the robust spread's size (the tau distribution is skewed); a flat series is
    not 'resolved'."""
    from benchmarks.slow_mode_sweep import relax_fit_errors

    rng = np.random.default_rng(5)
    t = np.arange(100.0, 3000.0, 20.0)
    taus, errs = [], []
    for _ in range(40):
        noise = np.zeros(t.size)
        for i in range(1, t.size):  # correlation time ~ 3 bins
            noise[i] = 0.7 * noise[i - 1] + rng.normal(0, 0.004)
        r = relax_fit_errors(t, 0.66 - 0.04 * np.exp(-(t - t[0]) / 600.0) + noise)
        taus.append(r["tau"])
        errs.append(r["tau_err"])
        assert r["resolved"]
    taus, errs = np.array(taus), np.array(errs)
    assert np.mean(np.abs(taus - 600.0) < 3 * errs) > 0.85
    mad = 1.4826 * np.median(np.abs(taus - np.median(taus)))
    assert 0.6 * mad < np.median(errs) < 1.6 * mad
    flat = relax_fit_errors(t, 0.66 + rng.normal(0, 0.004, t.size))
    assert not flat["resolved"] and abs(flat["change"]) < 4 * flat["change_err"]


def test_slow_mode_sweep_parity_splits_the_theory_modes_as_slow_mode():
    """The reflection parity (nu, T even, u - 1/2 odd) of benchmarks.slow_mode_sweep gives at e = 0.9, pi/5 the
    slowest symmetric mode of benchmarks/results/slow_mode.txt (500.6 d/V, corrected wall, nu_bar 0.4473) and an
    antisymmetric one near 66030 d/V."""
    from benchmarks.slow_mode_sweep import theory_slowest

    r = theory_slowest(0.9, math.pi / 5, 0.4473, "corrected")
    assert r["ok"] and r["tau_s"] == pytest.approx(500.6, rel=0.01) and r["tau_a"] == pytest.approx(66030, rel=0.02)
