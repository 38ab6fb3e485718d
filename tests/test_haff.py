"""Haff cooling at e = 0.2, psi = pi/5: the runner's detector on real LAMMPS runs and on synthetic series.

Scene (both real runs): e = 0.2, psi = pi/5, H = 12, box ~5.9 x 6.1, nu_bar = 0.45 (377 flowing + 2 x 30 glued
spheres), k_n = 2000 (k_n/sigma > 1e6 here), dt = t_c/50.  What the DEM does there (measured, 2025.7.22 wheel;
Haff's rate below is the kinetic-theory one, d(T^-1/2)/dt = (4/sqrt(pi)) (1 - e^2) nu g0 = 4.55 at nu = 0.45 with
Carnahan-Starling g0):

* from rest: the moving glued spheres kick the flowing spheres within their reach (T_mean ~ 2e-4 at t ~ 1),
  the flow barely moves (|u| < 0.005), collapses into a dense (nu ~ 0.6) cluster on the still bottom wall, the top
  wall loses contact and the energy it put in is dissipated in collisions: T_mean^(-1/2) grows linearly
  (Haff's law) at 2.85-4.1 per d/V at detection, 0.63-0.90 of the kinetic-theory rate, over seeds, chunkings and
  at k_n = 2e4 (in the H = 18, 5 x 5 box up to 1.27x when detected early, t ~ 80).  The
  top wall now and then kicks a stray sphere; one kick carries ~1000x the flow's thermal energy at T ~ 1e-6, so
  such events interrupt the cooling.  Seed 2 (used here): Haff detected at t = 290-440 with log-log slope
  -2.11 ... -2.45 under four different chunkings (chaotically different trajectories) and at k_n = 2e4
  (t = 400, slope -2.33 +- 0.14).  Over seeds 1-7 (chunk 20): Haff detected in 5 (t = 140-360, slopes -1.55 ...
  -2.37); in 2 the kicks keep the walls' share of the dissipation above 20 % and the runner reports
  ``wall_fed_decay`` until t_max.  The log-log slope against run time scatters about -2 because the cooling does
  not start exactly at t = 0 (intercept of T^-1/2); the stated tolerance is the detector's, -2 +- 0.5.
* from the linear profile: NOT Haff cooling.  The walls supply 60-80 % of the dissipated power after t ~ 50
  (30-50 % before; 3000 d/V measured): a sheared flow whose slip grows slowly (wall-slice u 0.09 -> 0.47 by t = 3000) while the
  shear relaxes to a plug (e-folding ~640 d/V); T_mean ~ 5e-4 at t = 100, log-log slope -0.05 (t < 100),
  -0.8 (200-500), -1.2 (500-1000), -2.0 (1000-1500), -2.6 (1500-2000): it steepens through -2 without settling,
  and T^-1/2 grows at ~0.07 per d/V, 1.5 % of the free-cooling rate.  The former detector (slope <= -1.5 and a 95 %
  drop only, no energy balance) would have called it Haff cooling at t = 1540 (and the H = 8, 5 x 5 linear run,
  where the walls supply 80-95 %, at t = 320).

The whole file takes ~16 s of LAMMPS CPU (22 s wall on the shared 2-core machine).
"""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from lammps_inputs import runner, scene, steady

CASE = dict(e=0.2, psi=math.pi / 5, H=12.0, Lx=6.0, Lz=6.0, nu_bar=0.45, seed=2, kn=2000.0,
            t_max=810.0, t_production=10.0, steady_window=100.0, steady_tol=0.1, chunk_time=20.0,
            dump_every=1000000)
HAFF_RATE_KT = steady.haff_rate_theory(0.2, 0.45)    # 4.54 (the realized nu_bar is 0.4504)


@pytest.fixture(scope="module")
def rest_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("haff_rest")
    scene.make_scene(dict(CASE, init="rest"), d)
    return d, runner.run(d, log=lambda m: None)


@pytest.fixture(scope="module")
def linear_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("haff_linear")
    scene.make_scene(dict(CASE, init="linear", t_max=310.0), d)
    return d, runner.run(d, log=lambda m: None)


def _timeseries(d):
    with open(d / "timeseries.csv") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_rest_start_is_detected_as_haff_cooling_and_stops_early(rest_run):
    d, st = rest_run
    assert st["status"] == "haff_cooling", (st.get("reason"), st.get("haff"))
    h = st["haff"]
    # stopped early, long before t_max - t_production = 800
    assert st["transient_end"] <= 500.0, st["transient_end"]
    # log-log slope of T_mean against t over the last half: -2 within the stated tolerance, resolved
    assert abs(h["slope"] + 2.0) <= 0.5 and h["slope_err"] <= 0.25, (h["slope"], h["slope_err"])
    # the walls no longer do work: at most 20 % of the dissipated power, and the top wall's shear stress has
    # fallen by orders of magnitude from its value during the initial kick
    assert h["wall_power_fraction"] <= 0.2, h
    ts = _timeseries(d)
    fit = (ts["t"] >= h["window"][0]) & (ts["t"] <= h["window"][1])
    early = ts["t"] <= 5.0
    assert abs(ts["tau_top"][fit].mean()) <= 1e-3 * np.abs(ts["tau_top"][early]).max()
    # Haff's law itself, independent of the detector's thresholds: T^-1/2 grows linearly at a rate of the
    # kinetic-theory order (this scene: 0.63-0.90 of it over seeds, chunkings and at k_n = 2e4)
    assert 0.4 * HAFF_RATE_KT <= h["rate"] <= 1.0 * HAFF_RATE_KT, (h["rate"], HAFF_RATE_KT)
    sc = json.loads((d / "scene.json").read_text())
    assert h["rate_theory"] == pytest.approx(steady.haff_rate_theory(sc["e"], sc["nu_bar"]))
    assert "Haff cooling" in st["reason"] and "slope" in st["reason"]
    # the flow barely moves (the thesis's mean-flow-inclusive T_global ~ T_mean) and the energy column is there
    assert np.all(np.isfinite(ts["E_flow"])) and np.all(ts["E_flow"] >= 0)
    assert ts["T_global"][fit].mean() <= 3.0 * ts["T_mean"][fit].mean()


def test_linear_start_is_wall_fed_not_haff_and_never_steady(linear_run):
    d, st = linear_run
    assert st["status"] == "not_steady", st.get("reason")
    h = st["haff"]
    assert not h["haff"] and h["outcome"] == "wall_fed_decay", h
    # the walls supply most of what the flow dissipates (measured 0.6-0.8 for 3000 d/V)
    assert h["wall_power_fraction"] >= 0.5, h
    # T_mean decays far more slowly than free cooling: slope > -1.2, T^-1/2 rate below 5 % of Haff's
    assert h["slope"] > -1.2 and h["rate"] < 0.05 * HAFF_RATE_KT, h
    assert "walls still do work" in st["reason"]
    # the thesis's T-bar (fluctuation about the global mean) counts the sheared profile: far above T_mean
    ts = _timeseries(d)
    assert ts["T_global"][-100:].mean() > 10.0 * ts["T_mean"][-100:].mean()


def _haff_series(n=3000, t_end=300.0, t_H=5.0, T0=0.01, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(t_end / n, t_end, n)
    T = T0 / (1.0 + t / t_H) ** 2 * (1.0 + 0.03 * rng.standard_normal(n))
    E = 0.125 * 100 + 0.8 * T * 100           # plug energy (constant) + fluctuation energy, per area
    return t, T, E


def test_haff_check_on_synthetic_series():
    t, T, E = _haff_series()
    dEdt = np.gradient(E, t)
    # free cooling, walls idle: Haff
    h = steady.haff_check(t, T, E, np.zeros_like(t))
    assert h["haff"] and h["outcome"] == "haff_cooling" and abs(h["slope"] + 2.0) < 0.1, h
    assert h["wall_power_fraction"] == pytest.approx(0.0, abs=1e-9)
    # the same T(t), but the walls supply 70 % of the dissipation: not Haff
    P = 0.7 / 0.3 * (-dEdt)
    h = steady.haff_check(t, T, E, P)
    assert not h["haff"] and h["outcome"] == "wall_fed_decay", h
    assert h["wall_power_fraction"] == pytest.approx(0.7, abs=0.05)
    # exponential decay (walls idle): much steeper than -2 at late times, not Haff
    Te = 0.01 * np.exp(-t / 20.0)
    h = steady.haff_check(t, Te, 100 * 0.8 * Te, np.zeros_like(t))
    assert not h["haff"] and h["outcome"] == "free_cooling_not_haff" and h["slope"] < -2.5, h
    # a slow wall-free decay (slope -0.5) is not Haff either, and a steady series is not decaying
    Ts = 0.01 * (t / t[0]) ** -0.5
    h = steady.haff_check(t, Ts, 100 * 0.8 * Ts, np.zeros_like(t))
    assert not h["haff"] and not h["criteria"]["slope"]["ok"], h
    rng = np.random.default_rng(1)
    Tc = 0.01 * (1 + 0.02 * rng.standard_normal(len(t)))
    h = steady.haff_check(t, Tc, 100 * 0.8 * Tc, 1e-4 * np.ones_like(t))
    assert not h["haff"] and h["outcome"] == "not_decaying", h
