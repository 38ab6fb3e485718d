"""benchmarks/cooling_onset.py's exponential-approach extrapolation (approach_fit, reach_time, not_decaying_time)
on synthetic series with known parameters: no LAMMPS."""
import math

import numpy as np
import pytest

from benchmarks.cooling_onset import approach_fit, not_decaying_time, reach_time


def _series(y_inf, dy, tau, t_end=4000.0, noise=0.0, seed=1):
    t = np.arange(200.0, t_end, 0.5)
    y = y_inf + dy * np.exp(-(t - 250.0) / tau)   # t_a = first bin centre of 100-d/V bins from 200 = 250 (approx.)
    return t, y + np.random.default_rng(seed).normal(0.0, noise, t.size)


def test_fit_recovers_parameters_within_errors():
    t, y = _series(0.48, -0.35, 1500.0, noise=0.05)
    f = approach_fit(t, y, 100.0)
    assert abs(f["y_inf"] - 0.48) < 3 * f["y_inf_err"] + 1e-3
    assert abs(f["tau"] - 1500.0) < 3 * f["tau_err"] + 1.0
    assert f["y_inf_err"] < 0.05 and f["tau_err"] < 400.0
    # a fit over a third of the span knows the asymptote far worse
    f2 = approach_fit(t[t < 1500], y[t < 1500], 100.0)
    assert f2["y_inf_err"] > 2 * f["y_inf_err"]


def test_reach_time_matches_the_closed_form():
    t, y = _series(0.5, -0.4, 1000.0)            # noiseless
    f = approach_fit(t, y, 100.0)
    target = 0.45
    exact = f["t_a"] - f["tau"] * math.log((target - f["y_inf"]) / f["dy"])
    r = reach_time(f, target)
    assert r["best"] == pytest.approx(exact, rel=1e-9)
    # the model itself: y = 0.5 - 0.4 exp(-(t - 250)/1000) reaches 0.45 at t = 250 + 1000 ln 8
    assert r["best"] == pytest.approx(250.0 + 1000.0 * math.log(8.0), rel=2e-3)
    assert r["never"] < 0.01
    # an asymptote short of the target: never
    assert math.isinf(reach_time(f, 0.55)["best"])


def test_not_decaying_time_is_where_the_window_slope_meets_minus_two_errors():
    # ln T = ln 1e-5 + 3 exp(-(t - 250)/2000): decays from 2e-4 towards 1e-5
    t, lnT = _series(math.log(1e-5), 3.0, 2000.0)
    f = approach_fit(t, lnT, 100.0)
    sig, W = 0.3, 1000.0
    nd = not_decaying_time(f, sig, W)
    tn = nd["best"]
    assert np.isfinite(tn) and tn > f["t_b"]

    def s(x):
        ln = lambda u: f["y_inf"] + f["dy"] * np.exp(-(u - f["t_a"]) / f["tau"])  # noqa: E731
        return (ln(x) - ln(x - W)) / math.log(x / (x - W))

    assert s(tn) >= -2 * sig and s(tn / 1.02) < -2 * sig   # the crossing, to the grid's resolution
    # a larger slope error is reached earlier
    assert not_decaying_time(f, 2 * sig, W)["best"] < tn


def test_common_slope_weighted_mean_and_chi2():
    from benchmarks.cooling_onset import common_slope

    v = [{"h": {"slope": s, "slope_err": e}} for s, e in ((0.05, 0.09), (-0.14, 0.06), (-0.02, 0.04), (-0.12, 0.03))]
    c = common_slope(v)
    w = np.array([0.09, 0.06, 0.04, 0.03]) ** -2.0
    s = np.array([0.05, -0.14, -0.02, -0.12])
    assert c["mean"] == pytest.approx((w * s).sum() / w.sum())
    assert c["err"] == pytest.approx(w.sum() ** -0.5)
    assert c["chi2"] == pytest.approx((w * (s - c["mean"]) ** 2).sum()) and c["dof"] == 3
    # identical slopes: chi2 0, p 1; one far outlier: p small
    same = common_slope([{"h": {"slope": -0.1, "slope_err": 0.05}}] * 3)
    assert same["chi2"] == pytest.approx(0.0, abs=1e-12) and same["p"] == pytest.approx(1.0)
    odd = common_slope([{"h": {"slope": -0.1, "slope_err": 0.05}}] * 3 + [{"h": {"slope": 1.0, "slope_err": 0.05}}])
    assert odd["p"] < 1e-6


def test_core_shear_is_the_core_slope_of_the_slice_velocity():
    from benchmarks.cooling_onset import core_shear

    H, ns = 18.0, 18
    sc = {"H": H, "deck": {"slice_lo": 0.0, "slice_hi": H}}
    yc = (np.arange(ns) + 0.5) * H / ns
    # sample 0: uniform shear 1/H; sample 1: a plug at 1/2 with slipping edge slices; sample 2: core shear 0.01
    ux = np.array([yc / H, np.where(np.abs(yc - H / 2) <= 4.5, 0.5, np.where(yc < H / 2, 0.1, 0.9)),
                   0.5 + 0.01 * (yc - H / 2) + np.where(np.abs(yc - H / 2) > 4.5, 0.3 * np.sign(yc - H / 2), 0.0)])
    g = core_shear({"ux": ux}, sc)
    assert g == pytest.approx([1 / H, 0.0, 0.01], abs=1e-12)


def test_haff_rates_tell_a_power_law_from_a_floor():
    """Haff's law keeps its T^-1/2 rate over windows of equal share of ln t; an approach to a floor loses it."""
    from benchmarks.cooling_onset import haff_rates

    rng = np.random.default_rng(3)
    t = np.arange(1.0, 20000.0, 0.5)
    T0, r = 2e-4, 0.04
    haff = T0 / (1.0 + r * t * T0 ** 0.5) ** 2 * (1.0 + rng.normal(0.0, 0.2, t.size))
    h = haff_rates(t, haff)
    assert h["late"] == pytest.approx(r, rel=0.05) and h["early"] == pytest.approx(r, rel=0.05)
    assert abs(h["persistence"] - 1.0) < 3 * h["persistence_err"] + 0.02
    assert h["verdict"] == "power_law_decay"
    assert h["late_window"][0] == pytest.approx(10000.0, abs=1.0)
    # an exponential approach to T_f with tau = 1500 d/V: the late rate is ~exp(-5000/1500) of the early one
    floor = (2e-6 + 2e-4 * np.exp(-t / 1500.0)) * (1.0 + rng.normal(0.0, 0.2, t.size))
    assert haff_rates(t, floor)["verdict"] in ("levelling", "not_decaying")
    # a steady T with white noise: the one-sided 2-error test calls ~2 % of seeds decaying
    calls = [haff_rates(t, 3e-4 * (1.0 + np.random.default_rng(s).normal(0.0, 0.2, t.size)))["verdict"]
             for s in range(20)]
    assert calls.count("not_decaying") >= 17
    # T rising over [t/4, t/2], then falling over [t/2, t]: a fluctuation about a level, not a monotonic decay
    bump = 2e-6 * (1.0 + 0.5 * np.sin(np.pi * (t - 5000.0) / 15000.0)) * (1.0 + rng.normal(0.0, 0.2, t.size))
    assert haff_rates(t, bump)["verdict"] == "fluctuating"
    with pytest.raises(ValueError, match="need >= 20"):
        haff_rates(t[:30], haff[:30])
    # Haff's decay going on under slow bursts (factor ~e^+-1, ~1000 d/V long) in the late window: its rate's 2-error band
    # holds both 0 and the early rate, so the late window cannot call it a floor ('unresolved', not 'not_decaying')
    for seed in range(6):
        g = np.random.default_rng(10 + seed)
        w = np.convolve(g.normal(size=t.size), np.ones(2000) / np.sqrt(2000), mode="same")
        bursts = (T0 / (1.0 + r * t * T0 ** 0.5) ** 2 * np.exp(np.where(t > 10000.0, w, 0.0))
                  * (1.0 + g.normal(0.0, 0.2, t.size)))
        assert haff_rates(t, bursts)["verdict"] in ("unresolved", "power_law_decay")


def test_onset_bracket_spans_an_e_whose_seeds_disagree():
    from benchmarks.cooling_onset import onset_bracket

    v = [dict(e=e, decaying=d) for e, d in ((0.2, True), (0.25, True), (0.25, True), (0.3, True), (0.3, False),
                                            (0.35, False), (0.4, False))]
    assert onset_bracket(v).startswith("onset = 0.3 +- 0.05") and "undetermined at e = 0.3" in onset_bracket(v)
    # an undetermined run (decaying None) is mixed too; mixed-only e values are listed, not called 'no run decays'
    assert onset_bracket(v + [dict(e=0.35, decaying=None)]).startswith("onset = 0.325 +- 0.075 (late T decays at e <= 0.25, not at e >= 0.4; mixed or undetermined at e = 0.3, 0.35)")
    assert "mixed or undetermined at e = [0.3]" in onset_bracket([dict(e=0.3, decaying=True), dict(e=0.3, decaying=False)])
    assert onset_bracket([dict(e=0.3, decaying=True), dict(e=0.35, decaying=False)]).startswith("onset = 0.325 +- 0.025")
    assert onset_bracket([dict(e=0.3, decaying=False), dict(e=0.35, decaying=True)]).startswith("not monotonic")
    assert onset_bracket([dict(e=0.3, decaying=True), dict(e=0.4, decaying=True)]).startswith("not bracketed: decaying at e = [0.3, 0.4], not decaying at e = -")
