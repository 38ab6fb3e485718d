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
