"""benchmarks/slow_mode_shape.py: pattern extraction on synthetic series with a known mode, the slice mapping of a
theory perturbation, and the theory's slowest symmetric mode at the thesis case (a small solve)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.slow_mode_shape import (block_bootstrap, common_tau_fit, dominant_pattern, mirror, noise_level, overlaps,
                                        pattern_stats, residual_coherence, slice_mode, theory_mode)

H = 18.0
NS = 19
EDGES = -0.5 + np.arange(NS + 1.0)
YC = 0.5 * (EDGES[1:] + EDGES[:-1])


def _known_mode():
    """A symmetric mode: dnu/nu, dT/T even (dT/T = cos(2 pi y/H): zero at y/H = 0.25), du odd."""
    k = 2 * math.pi / H
    nu = 0.05 * np.cos(k * YC + math.pi)
    u = 0.03 * np.cos(k * YC / 2)  # odd about H/2
    T = 0.4 * np.cos(k * YC)
    return np.concatenate([nu, u, T])


def _series(A, tau, noise, rng, n=60, dt=100.0):
    t = 200.0 + dt * np.arange(n)
    c = rng.normal(0, 0.01, A.size)
    sig = noise * (0.5 + rng.random(A.size))  # columns with different noise levels
    Z = c + A * np.exp(-(t - t[0]) / tau)[:, None] + rng.normal(0, 1, (n, A.size)) * sig
    return t, Z


def test_common_tau_fit_recovers_a_known_mode():
    rng = np.random.default_rng(3)
    A = _known_mode()
    t, Z = _series(A, 700.0, 0.01, rng)
    sigma = noise_level(Z)
    f = common_tau_fit(t, Z, sigma)
    assert f["tau"] == pytest.approx(700.0, rel=0.1)
    assert overlaps(f["A"], A, NS)["total"] > 0.99
    assert 0.7 < f["chi2_dof"] < 1.4  # the first-difference noise estimate is right for white noise
    assert abs(residual_coherence(f["resid"], sigma)) < 0.35
    d = dominant_pattern(Z, sigma)
    assert abs(float(d["pattern"] @ A) / np.linalg.norm(A)) > 0.95
    assert d["s1"] > 2.0 and d["s2"] < 1.2
    b = block_bootstrap(t, Z, sigma, np.ones(A.size, bool), f, 40)
    var = b["A"].var(axis=0, ddof=1)
    # the bootstrap's scatter is the scatter of the estimate: |A_fit - A|^2 is of the order of sum var
    assert 0.3 < float((f["A"] - A) @ (f["A"] - A)) / var.sum() < 3.0
    assert abs(f["tau"] - 700.0) < 4 * b["tau"].std()
    st = pattern_stats(f["A"], NS, YC, np.full(NS, 100.0), var)
    assert st["even"] > 0.99 and st["even_u"] > 0.95
    assert st["T_zero"] == pytest.approx(0.25, abs=0.02)
    # a pure-noise series: no pattern, the SVD stays at the noise edge
    t, Zn = _series(0 * A, 700.0, 0.01, rng)
    assert dominant_pattern(Zn, noise_level(Zn))["s1"] < 1.2


def test_parity_of_an_antisymmetric_pattern_and_second_mode_coherence():
    A = _known_mode()
    B = np.roll(A, 3) - mirror(np.roll(A, 3), NS)  # the antisymmetric part of a shifted mode
    st = pattern_stats(B, NS, YC, np.full(NS, 100.0))
    assert st["even"] < 0.01
    # two slow patterns: one exponential leaves a coherent residual
    rng = np.random.default_rng(5)
    t = 200.0 + 100.0 * np.arange(60)
    Z = (A * np.exp(-(t - 200) / 300)[:, None] + B * np.exp(-(t - 200) / 2000)[:, None]
         + rng.normal(0, 0.005, (60, A.size)))
    f = common_tau_fit(t, Z, noise_level(Z))
    assert residual_coherence(f["resid"], noise_level(Z)) > 0.5


def test_slice_mode_linearized_averages():
    y = np.linspace(0.0, H, 401)
    nu0 = 0.3 + 0.2 * np.sin(math.pi * y / H)
    u0 = y / H
    T0 = 1e-3 * (1 + (2 * y / H - 1) ** 2)
    z = np.zeros_like(y)
    # a density change proportional to nu0 leaves the mass-weighted u and T alone
    P, N = slice_mode(y, nu0, u0, T0, 0.01 * nu0, z, z, EDGES)
    assert np.allclose(P[:NS], 0.01, atol=1e-12) and np.allclose(P[NS:], 0.0, atol=1e-12)
    # a uniform velocity change is the slices' du; a temperature change proportional to T0 their dT/T
    P, _ = slice_mode(y, nu0, u0, T0, z, 0.02 + z, 0.05 * T0, EDGES)
    assert np.allclose(P[NS:2 * NS], 0.02) and np.allclose(P[2 * NS:], 0.05) and np.allclose(P[:NS], 0.0)
    # the wall slices average over their part within [0, H] only
    assert N[0] == pytest.approx(np.trapezoid(np.interp(np.linspace(0, 0.5, 401), y, nu0), dx=0.5 / 400) / 0.5, rel=1e-5)
    # against a direct quadrature of the mass-weighted slice average (a non-proportional perturbation)
    yf = np.linspace(0.0, H, 4001)
    fn = lambda x: 0.3 + 0.2 * np.sin(math.pi * x / H)  # noqa: E731
    dn = lambda x: 1e-5 * np.cos(2 * math.pi * x / H)  # noqa: E731 (small: the exact average is linear in it)
    P, _ = slice_mode(yf, fn(yf), yf / H, 1e-3 + 0 * yf, dn(yf), 0 * yf, 0 * yf, EDGES, n_sub=400)
    s = np.linspace(7.5, 8.5, 20001)
    avg = lambda nu: np.trapezoid(nu * s / H, s) / np.trapezoid(nu, s)  # noqa: E731
    assert P[NS + 8] == pytest.approx(avg(fn(s) + dn(s)) - avg(fn(s)), rel=2e-3)


def test_theory_mode_thesis_case_and_its_recovery():
    th = theory_mode(0.9, math.pi / 5, 0.4473, "corrected", EDGES)
    assert th["ok"]
    assert th["tau_s"] == pytest.approx(501, rel=0.03)  # benchmarks/results/slow_mode.txt (corrected wall)
    st = th["stats"]
    assert st["even_u"] > 0.999 and abs(st["even"] - 1) < 1e-6
    assert 0.65 < st["shares"]["T"] < 0.9  # README: dT/T carries 69-84 % of the relative amplitude (native)
    assert abs(st["T_zero"] - th["native"]["T_zero"]) < 0.03  # slices and nodes agree on the zero of dT/T
    # the extraction finds the theory's shape in a noisy synthetic transient built from it
    rng = np.random.default_rng(11)
    P = th["P"] * 0.3 / np.abs(th["P"]).max()
    t, Z = _series(P, th["tau_s"], 0.01, rng)
    f = common_tau_fit(t, Z, noise_level(Z))
    assert overlaps(f["A"], th["P"], NS)["total"] > 0.98
    assert f["tau"] == pytest.approx(th["tau_s"], rel=0.15)


def test_noise_ceiling_is_the_overlap_an_exact_shape_reaches():
    """With the true shape and noisy data the overlap falls below 1 by the noise alone; the ceiling the benchmark
    prints, sqrt(1 - sum var A/|A|^2) from the bootstrap variance, predicts it."""
    A = _known_mode()
    cos, ceil = [], []
    for seed in range(4):
        rng = np.random.default_rng(20 + seed)
        t, Z = _series(A, 700.0, 0.15, rng)
        sigma = noise_level(Z)
        use = np.ones(A.size, bool)
        f = common_tau_fit(t, Z, sigma, use)
        var = block_bootstrap(t, Z, sigma, use, f, 40, seed=seed)["A"].var(axis=0, ddof=1)
        cos.append(overlaps(f["A"], A, NS)["total"])
        ceil.append(math.sqrt(max(1 - var.sum() / float(f["A"] @ f["A"]), 0.0)))
    assert np.mean(ceil) < 0.97  # the noise matters here
    assert np.mean(cos) == pytest.approx(np.mean(ceil), abs=0.03)
