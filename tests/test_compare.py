"""granpost.compare / granpost.plots on synthetic profiles with known answers."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from granpost import compare as C
from granpost import plots as P
from theory import kinetic, walls
from theory.profiles import Profile, read_profile, write_profile

H = 18.0


def dem_profile(nu, u, T, y=None, sigma=0.05, tau=0.01, err=1e-3, scalars=None, e=0.8):
    y = np.linspace(0.45, H - 0.45, 20) if y is None else y
    n = y.size
    f = {"y": y, "nu": nu(y), "u": u(y), "T": T(y)}
    k = kinetic.functions(np.clip(f["nu"], 1e-3, 0.6), e)
    du = np.gradient(f["u"], y)
    f.update(sigma_yy=np.full(n, sigma), sigma_xy=np.full(n, tau), sigma_xx=np.full(n, sigma),
             sigma_zz=np.full(n, sigma), du_dy=du)
    errors = {k_: np.full(n, err) for k_ in ("nu", "u", "T", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "du_dy")}
    sc = dict(sigma=sigma, tau=tau, sigma_err=err * sigma, tau_err=err * tau)
    sc.update(scalars or {})
    return Profile(source="dem", fields=f, errors=errors, scalars=sc, attrs={"H": H})


def theory_profile(nu, u, T, n=101, sigma=0.05, tau=0.01, converged=True, wall="richman", nu_bar=0.45):
    # the theory mesh contains the DEM slice centres, so interpolation is exact there
    y = np.union1d(np.linspace(0, H, n), np.linspace(0.45, H - 0.45, 20))
    return Profile(source="theory", fields={"y": y, "nu": nu(y), "u": u(y), "T": T(y)},
                   scalars={"sigma": sigma, "tau": tau, "u_slip": float(u(np.array([0.0]))[0])},
                   attrs={"converged": converged, "message": "converged", "wall": wall,
                          "parameters": {"nu_bar": nu_bar, "wall": wall}})


NU = lambda y: 0.45 + 0.05 * np.cos(2 * np.pi * y / H)  # noqa: E731
U = lambda y: 0.1 + 0.8 * y / H  # noqa: E731
TT = lambda y: 0.02 + 0.01 * (2 * y / H - 1) ** 2  # noqa: E731


# ------------------------------------------------------------------------------------------------
def test_rms_identical_is_zero_and_shift_is_exact():
    y = np.linspace(0.5, 17.5, 18)
    f = U(y)
    assert C.rms_relative(y, f, y, f) == 0.0
    # identical constant fields: 0, not 0/0
    assert C.rms_relative(y, np.ones_like(y), y, np.ones_like(y)) == 0.0
    # a linear theory on its own finer grid, shifted by c: RMS = c, DEM range = 0.8 * 17/18
    yt = np.linspace(0, H, 7)
    c = 0.03
    got = C.rms_relative(y, f, yt, U(yt) + c)
    assert got == pytest.approx(c / (0.8 * 17 / 18), rel=1e-12)
    # constant DEM field against a different theory: infinite relative error, never silently 0
    assert C.rms_relative(y, np.ones_like(y), y, np.ones_like(y) * 1.1) == math.inf


def test_rms_ignores_dem_points_outside_theory_range():
    y = np.array([-0.5, 1.0, 2.0, 3.0, 18.5])
    f = np.array([100.0, 1.0, 2.0, 3.0, -100.0])
    yt = np.array([0.0, 18.0])
    ft = yt.copy()  # f = y inside [0, H]
    assert C.rms_relative(y, f, yt, ft) == 0.0


def test_fit_recovers_known_a_b_exactly_without_noise():
    e = np.array([0.5, 0.6, 0.7, 0.8, 0.92, 0.98])
    R = np.exp(7.3 - 8.6 * e)
    fit = C.fit_exp_linear(e, R, 0.1 * R)
    assert fit["a"] == pytest.approx(7.3, abs=1e-10)
    assert fit["b"] == pytest.approx(8.6, abs=1e-10)
    assert fit["chi2"] == pytest.approx(0.0, abs=1e-18)
    # stated errors: covariance of (a, b) = (X^T W X)^-1 with weights 1/0.1^2
    X = np.column_stack([np.ones_like(e), -e])
    assert np.allclose(fit["cov"], np.linalg.inv(X.T @ X / 0.01), rtol=1e-10)


def test_fit_covariance_is_honest_monte_carlo():
    rng = np.random.default_rng(1)
    e = np.array([0.5, 0.6, 0.7, 0.8, 0.92])
    s = np.array([0.05, 0.08, 0.1, 0.15, 0.2])  # relative errors of R
    pulls_a, pulls_b = [], []
    for _ in range(400):
        R = np.exp(2.0 - 3.0 * e + s * rng.standard_normal(e.size))
        fit = C.fit_exp_linear(e, R, s * R)
        cov = np.asarray(fit["cov"])
        pulls_a.append((fit["a"] - 2.0) / math.sqrt(cov[0, 0]))
        pulls_b.append((fit["b"] - 3.0) / math.sqrt(cov[1, 1]))
    # pulls are standard normal if the estimator is unbiased and the covariance right
    for p in (np.array(pulls_a), np.array(pulls_b)):
        assert abs(p.mean()) < 0.2
        assert 0.85 < p.std() < 1.15


def test_fit_drops_nonpositive_and_needs_two_points():
    fit = C.fit_exp_linear([0.5, 0.7, 0.9], [1.0, -1.0, float("nan")], [0.1, 0.1, 0.1])
    assert fit["n"] == 1 and math.isnan(fit["a"])
    band = C.fit_band(C.fit_exp_linear([0.5, 0.9], np.exp(1 - 2 * np.array([0.5, 0.9])), [0.1, 0.1]), [0.7])
    assert band[0][0] == pytest.approx(math.exp(1 - 1.4))
    assert band[1][0] < band[0][0] < band[2][0]


def test_dem_mean_nu_weights_slices_inside_gap():
    y = np.linspace(-0.5, H + 0.5, 20)  # uniform slices, first and last centres outside [0, H]
    p = dem_profile(lambda y: np.where((y < 0) | (y > H), 0.9, 0.3), U, TT, y=y)
    assert C.dem_mean_nu(p, H) == pytest.approx(0.3)
    p2 = dem_profile(lambda y: 0.2 + 0.01 * y, U, TT)  # linear: mean at mid-gap
    assert C.dem_mean_nu(p2, H) == pytest.approx(0.2 + 0.01 * H / 2)


def test_richman_h_is_the_theory_one():
    e, psi, nu0 = 0.8, math.pi / 5, 0.3
    k = kinetic.functions(np.array(nu0), e)
    assert C.richman_h(nu0, e, psi) == pytest.approx(float(walls.richman_h(nu0, e, psi, k["f2"], k["g0"])))


def _write_case(tmp, name, e, psi, R_target=None, theory_ok=True, status="steady"):
    """A synthetic case folder; if R_target is given, the DEM slip is chosen so that R = R_target."""
    d = tmp / name
    (d / "run").mkdir(parents=True)
    sigma, tau, nu0, T0 = 0.05, 0.012, 0.3, 0.02
    h = C.richman_h(nu0, e, psi)
    uw = 0.15 if R_target is None else R_target * h * math.sqrt(T0) * tau / sigma
    sc = dict(u_slip_bottom=uw, u_slip_top=uw, u_slip_bottom_err=0.002, u_slip_top_err=0.002,
              nu_0=nu0, T_0=T0, nu_0_err=0.0, T_0_err=0.0, x_momentum_drift_significant=(status != "steady"))
    write_profile(d / "profiles.h5", dem_profile(NU, U, TT, sigma=sigma, tau=tau, scalars=sc, e=e))
    write_profile(d / "theory_richman.h5", theory_profile(NU, U, TT, sigma=sigma, tau=tau))
    write_profile(d / "theory_corrected_nudem.h5", theory_profile(NU, lambda y: U(y) + 0.02, TT, wall="corrected"))
    if theory_ok:
        write_profile(d / "theory_neutral.h5", theory_profile(NU, U, lambda y: 2 * TT(y), wall="neutral"))
    else:
        log = d / "neutral.log"
        log.write_text("Traceback ...\nRuntimeError: no steady solution: perfect slip u_w -> 1/2\n")
        C.record_theory_failure(d / "theory_neutral.h5", log, "python -m theory couette ...", wall="neutral")
    (d / "case.json").write_text(json.dumps(dict(e=e, psi=psi, H=H, psi_label="pi/5", seed=1)))
    (d / "run" / "scene.json").write_text(json.dumps(dict(e=e, psi=psi, H=H, nu_bar=0.45, N=800)))
    (d / "run" / "run.json").write_text(json.dumps(dict(status=status, cpu_seconds=12.5)))
    t = np.linspace(1, 200, 50)
    with open(d / "run" / "timeseries.csv", "w") as fh:
        fh.write("t,T_mean\n" + "".join(f"{a},{0.1 / (1 + a) ** 2 + 0.01 * e}\n" for a in t))
    return d


def test_compare_case_numbers(tmp_path):
    d = _write_case(tmp_path, "c1", 0.8, math.pi / 5, theory_ok=False)
    cmp = C.compare_case(d)
    th = cmp["theory"]
    assert set(th) == {"richman", "corrected_nudem", "neutral"}
    r = th["richman"]
    assert r["converged"] and r["nu_bar_source"] == "scene" and r["nu_bar"] == 0.45
    assert r["rms_nu"] == 0.0 and r["rms_T"] == 0.0
    assert r["rms_u"] == pytest.approx(0.0, abs=1e-12)  # linear u, interpolation exact
    c = th["corrected_nudem"]
    assert c["wall"] == "corrected" and c["nu_bar_source"] == "dem"
    y = np.linspace(0.45, H - 0.45, 20)
    assert c["rms_u"] == pytest.approx(0.02 / np.ptp(U(y)), rel=1e-9)
    n = th["neutral"]
    assert not n["converged"] and "perfect slip" in n["message"]
    q = cmp["dem"]
    assert q["tau_over_sigma"] == pytest.approx(0.012 / 0.05)
    assert q["u_w"] == pytest.approx(0.15)
    assert q["u_w_err"] == pytest.approx(0.5 * math.sqrt(2) * 0.002)
    h = C.richman_h(0.3, 0.8, math.pi / 5)
    assert q["slip_ratio"] == pytest.approx(0.15 * 0.05 / (math.sqrt(0.02) * 0.012 * h))
    assert cmp["cpu_seconds"] == 12.5 and cmp["status"] == "steady"


def test_failed_theory_record_and_plot_message(tmp_path):
    d = _write_case(tmp_path, "c1", 0.8, math.pi / 5, theory_ok=False)
    p = read_profile(d / "theory_neutral.h5")
    assert p.attrs["converged"] is False or p.attrs["converged"] == 0
    assert "perfect slip" in p.attrs["message"]
    cmp = C.compare_case(d)
    lines = P.no_solution_lines(cmp)
    assert len(lines) == 1 and "no steady solution: theory command failed" in lines[0]
    out = tmp_path / "p.png"
    P.plot_case(d, out, cmp)
    assert out.stat().st_size > 10_000
    # an existing valid file written by the theory command itself is kept
    before = (d / "theory_richman.h5").read_bytes()
    C.record_theory_failure(d / "theory_richman.h5", d / "neutral.log", "cmd")
    assert (d / "theory_richman.h5").read_bytes() == before


def test_summary_and_across_figures_recover_fit(tmp_path):
    a, b = 5.0, 6.0
    es = [0.6, 0.7, 0.8, 0.92]
    cmps = []
    for i, e in enumerate(es):
        d = _write_case(tmp_path, f"c{i}", e, math.pi / 5, R_target=math.exp(a - b * e))
        cmps.append(C.compare_case(d))
    # an unsteady case (e.g. Haff cooling) must not enter the fit
    d = _write_case(tmp_path, "c_haff", 0.2, math.pi / 5, R_target=1e6, status="haff_cooling")
    cmps.append(C.compare_case(d))
    out = C.write_summary(cmps, tmp_path / "summary.csv")
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 5 * 3
    assert set(rows[0]) == set(C.SUMMARY_COLUMNS)
    rich = [r for r in rows if r["wall"] == "richman"]
    assert all(float(r["rms_nu"]) == 0.0 for r in rich)
    assert all(float(r["cpu_seconds"]) == 12.5 for r in rows)
    assert float(rich[0]["tau_over_sigma_dem"]) * float(rich[0]["sigma_over_tau_dem"]) == pytest.approx(1, rel=1e-5)
    assert {r["case"]: r["x_momentum_drift_significant"] for r in rows}["c_haff"] == "True"
    assert {r["case"]: r["x_momentum_drift_significant"] for r in rows}["c0"] == "False"
    doc = P.plot_across(cmps, tmp_path / "figs", tmp_path / "fit.json")
    fit = doc["fits"][f"{math.pi / 5:.6f}"]
    assert fit["n"] == 4 and "c_haff" in fit["excluded"]
    assert fit["a"] == pytest.approx(a, abs=1e-6) and fit["b"] == pytest.approx(b, abs=1e-6)
    assert json.loads((tmp_path / "fit.json").read_text())["thesis"] == {"a": 7.3, "b": 8.6}
    for f in ("stress_ratio", "slip_velocity", "slip_correction", "collapse_f1_f2", "temperature_time"):
        assert (tmp_path / "figs" / f"{f}.png").stat().st_size > 10_000


def test_local_f1_f2_recover_kinetic_functions():
    e = 0.7
    y = np.linspace(0.45, H - 0.45, 20)
    nu = NU(y)
    T = TT(y)
    u = U(y)
    k = kinetic.functions(nu, e)
    du = np.gradient(u, y)
    p = dem_profile(NU, U, TT, e=e)
    p.fields["sigma_yy"] = k["f1"] * T
    p.fields["sigma_xy"] = k["f2"] * np.sqrt(T) * du
    d = P.local_f1_f2(p, H)
    assert np.allclose(d["f1"], k["f1"], rtol=1e-12)
    assert np.allclose(d["f2"], k["f2"], rtol=1e-12)


def test_not_converged_message_is_recorded_verbatim(tmp_path):
    log = tmp_path / "t.log"
    log.write_text("not converged: no steady state: the slip approaches perfect slip u_w -> 1/2\n")
    out = C.record_theory_failure(tmp_path / "theory_richman.h5", log, "cmd", returncode=2, wall="richman")
    p = read_profile(out)
    assert not C.theory_converged(p)
    assert C.theory_message(p) == "no steady state: the slip approaches perfect slip u_w -> 1/2"
    assert p.attrs["failure"] == "not_converged"
    log.write_text("Traceback\nImportError: boom\n")
    out2 = C.record_theory_failure(tmp_path / "theory_neutral.h5", log, "cmd", returncode=1)
    assert C.theory_message(read_profile(out2)) == "theory command failed (exit 1): ImportError: boom"


def test_collapse_prefers_coarse_grained_ratios():
    p = dem_profile(NU, U, TT)
    f65 = {"nu": np.array([0.1, 0.2]), "sigma_over_T": np.array([1.0, 2.0]), "sigma_over_T_err": np.array([0.1, 0.1]),
           "tau_over_sqrtT_du_dy": np.array([3.0, 4.0]), "tau_over_sqrtT_du_dy_err": np.array([0.2, 0.3])}
    p.extra["fig65"] = f65
    d = P.local_f1_f2(p, H)
    assert np.array_equal(d["f1"], [1.0, 2.0]) and np.array_equal(d["f2_err"], [0.2, 0.3])


def test_rms_relative_error_matches_the_scatter_of_noisy_profiles():
    """The first-order error of the RMS measure against Monte-Carlo: a DEM profile that parts from the theory by a
    smooth offset (well above its errors) plus Gaussian slice noise of known sigma; the spread of rms_relative over
    realizations equals rms_relative_error within 10 %."""
    from granpost.compare import rms_relative, rms_relative_error

    rng = np.random.default_rng(7)
    y = np.linspace(0.5, 17.5, 20)
    th = 0.1 + 0.3 * y / 18
    base = th + 0.02 * np.sin(np.pi * y / 18)
    err = np.full(y.size, 0.002)
    vals = [rms_relative(y, base + err * rng.standard_normal(y.size), y, th) for _ in range(4000)]
    pred = rms_relative_error(y, base, err, y, th)
    assert np.std(vals) == pytest.approx(pred, rel=0.1)
    assert rms_relative_error(y, th, err, y, th) > 0  # identical profiles: the noise level, not zero
