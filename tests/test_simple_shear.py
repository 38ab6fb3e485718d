"""Simple-shear flows (thesis Ch. 5) with the steel preset: published numbers and self-consistency."""
import numpy as np
import pytest

from theory import kinetic as kin
from theory import simple_shear as ss
from theory.packing import NU_RCP
from theory.materials import steel_1mm as steel, frictionless


def test_published_steel_numbers():
    m = steel
    assert round(ss.stress_ratio_rlp(m.e, m.nu_s, m.nu_rlp), 3) == 0.294        # (5.16): 0.294
    assert round(ss.nu_star(m.e, m.nu_s, m.tan_phi), 4) == 0.6074                # (5.25): 0.6074
    ext = ss.collisional_extrema(m.e, m.nu_s)                                    # Fig. 5.14
    assert round(ext["nu_min"], 2) == 0.23 and round(ext["nu_max"], 2) == 0.49
    assert ext["R_min"] < ext["R_max"]


def test_stress_ratio_collisional_definition():
    nu = np.array([0.1, 0.3, 0.5, 0.6])
    e, nus = 0.7, NU_RCP
    fn = kin.functions(nu, e, nus)
    L = kin.correlation_length_shear(nu, e)
    expect = fn["f2"] / (fn["f1"] * np.sqrt(L * fn["f2"] / fn["f3"]))
    assert np.allclose(ss.stress_ratio_collisional(nu, e, nus), expect, rtol=1e-13)


def test_three_collisional_solutions():
    m = steel
    ext = ss.collisional_extrema(m.e, m.nu_s)
    mid = 0.5 * (ext["R_min"] + ext["R_max"])
    roots = ss.collisional_roots(mid, m.e, m.nu_s, m.nu_rlp)
    assert roots.size == 3
    assert roots[0] < ext["nu_min"] < roots[1] < ext["nu_max"] < roots[2] < m.nu_rlp
    assert np.allclose(ss.stress_ratio_collisional(roots, m.e, m.nu_s), mid, atol=1e-10)
    # outside the window only one solution below nu_rlp
    assert ss.collisional_roots(0.32, m.e, m.nu_s, m.nu_rlp).size == 1


def test_nu_cs_limits_and_sigma_star():
    m = steel
    s = np.array([1e-3, 1e12])
    ncs = ss.nu_cs(s, m)
    assert ncs[0] == pytest.approx(m.nu_rlp, abs=1e-9) and ncs[1] == pytest.approx(m.nu_s, abs=1e-6)
    ss_ = ss.sigma_star(m)
    assert ss.nu_cs(ss_, m) == pytest.approx(ss.nu_star(m.e, m.nu_s, m.tan_phi), rel=1e-12)
    # f0(nu_cs) = sigma d/K: the quasi-static stress alone balances sigma at the critical state
    assert kin.f0(ss.nu_cs(1e5, m), m.nu_rlp, m.nu_s, m.a) == pytest.approx(1e5 * m.d / m.K, rel=1e-10)


def test_pressure_imposed_consistency():
    m = steel
    for sigma in [10.0, 1e5, 1e7]:
        br = ss.pressure_imposed_branch(sigma, m)
        assert np.all(br["nu"] < br["nu_cs"])
        # forward evaluation (5.5) at the (nu, gdot) found recovers the imposed sigma (f_r 5.6 vs 4.61)
        ci = ss.concentration_imposed(br["nu"][::50], br["gdot"][::50], m)
        assert np.allclose(ci["sigma"], sigma, rtol=1e-9)
        assert np.allclose(ci["ratio"], br["ratio"][::50], rtol=1e-9)
        # mu(I) form (5.15) gives the same I and stress ratio
        mi = ss.mu_I(br["nu"][::50], sigma * m.d / m.K, m)
        assert np.allclose(mi["I"], br["I"][::50], rtol=1e-9)
        assert np.allclose(mi["ratio"], br["ratio"][::50], rtol=1e-9)
        # stress ratio tends to tan(phi) as gdot -> 0 on the dense branch
        dense = br["nu"] > m.nu_rlp
        if dense.any():
            i = np.argmin(br["gdot"][dense])
            assert br["ratio"][dense][i] == pytest.approx(m.tan_phi, abs=2e-3)
    # root finder for (5.5a) agrees with the parametrisation
    nus = ss.pressure_imposed(1e5, 10.0, m)
    ci = ss.concentration_imposed(nus, 10.0, m)
    assert np.allclose(ci["sigma"], 1e5, rtol=1e-8)


def test_non_monotonic_only_above_sigma_star():
    m = steel
    ns = ss.nu_star(m.e, m.nu_s, m.tan_phi)
    hi = ss.pressure_imposed_branch(1e7, m)          # sigma > sigma* ~ 1.2e5 Pa
    lo = ss.pressure_imposed_branch(1e3, m)
    assert hi["ratio"].min() < m.tan_phi - 1e-3      # (5.21) occurs
    assert lo["ratio"].min() >= m.tan_phi - 1e-9
    assert np.all(hi["nu"][hi["ratio"] < m.tan_phi - 1e-9] > ns)   # only for nu > nu* (5.24)


def test_fluidity_imaginary_above_nu_star():
    m = steel
    ns = ss.nu_star(m.e, m.nu_s, m.tan_phi)
    nu = np.array([0.5, 0.6, ns - 1e-4, ns + 1e-4, 0.615])
    fl = ss.fluidity(nu, 1e7, m)
    assert np.all(np.abs(fl["fluidity"][:3].imag) == 0) and np.all(fl["fluidity"][:3].real > 0)
    assert np.all(np.abs(fl["fluidity"][3:].real) < 1e-12) and np.all(fl["fluidity"][3:].imag != 0)
    # (5.9): gdot = gamma1/t_m (tau/sigma - tan phi)^(1/2) on a pressure-imposed branch
    br = ss.pressure_imposed_branch(1e3, m)
    sel = slice(100, None, 200)
    f = ss.fluidity(br["nu"][sel], 1e3, m)
    g = (f["fluidity"] * ss.viscous_nucleus(br["tau"][sel], 1e3, m.tan_phi)).real
    assert np.allclose(g, br["gdot"][sel], rtol=1e-8)


def test_stress_ratio_imposed_branches():
    m = steel
    pts = ss.stress_ratio_imposed_points(0.26, m)
    A, B = pts["A"], pts["B"]
    assert A[0] < B[0] and A[1] < B[1]                       # A: min sigma, then B: min gdot
    for key in ("branch_a", "branch_b", "branch_c"):
        assert pts[key].sum() > 10
    # on branch a increasing sigma lowers nu; on b raises nu and lowers gdot
    assert np.all(pts["nu"][pts["branch_a"]] < A[0] + 1e-12)
    # each coexistence state reproduces the imposed ratio through (5.5)/(5.29)
    sol = ss.stress_ratio_imposed(0.26, m)["coexistence"]
    ci = ss.concentration_imposed(sol["nu"][::300], sol["gdot"][::300], m)
    assert np.allclose(ci["ratio"], 0.26, rtol=1e-8)
    assert np.allclose(ci["sigma"], sol["sigma"][::300], rtol=1e-8)
    # imposed ratio above (tau/sigma)_rlp: only the collisional solutions, sigma-independent nu
    r = ss.stress_ratio_imposed(0.32, m)
    assert r["coexistence"]["nu"].size == 0 and r["collisional_nu"].size == 1
    g = r["collisional_gdot"](np.array([10.0, 1e3]))
    ci = ss.concentration_imposed(r["collisional_nu"][0], g[0], m)
    assert np.allclose(ci["sigma"], [10.0, 1e3], rtol=1e-8) and np.allclose(ci["ratio"], 0.32, rtol=1e-8)


def test_frictionless_purely_collisional():
    m = frictionless
    br = ss.pressure_imposed_branch(1e3, m)
    ci = ss.concentration_imposed(br["nu"][::300], br["gdot"][::300], m)
    assert np.allclose(ci["ratio"], ss.stress_ratio_collisional(br["nu"][::300], m.e, m.nu_s), rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="tan_phi"):
        ss.nu_star(0.83, 0.619, 0.9)
    with pytest.raises(ValueError, match=r"e=.*\(0, 1\]"):
        ss.stress_ratio_collisional(0.3, 1.5, 0.619)
    with pytest.raises(ValueError, match="nu outside"):
        ss.stress_ratio_collisional(0.7, 0.8, 0.619)
    with pytest.raises(ValueError, match="sigma"):
        ss.nu_cs(-1.0, steel)


def test_figures_cli_writes_png_and_csv(tmp_path):
    import csv
    from theory import figures
    assert figures.main(["-o", str(tmp_path), "--only", "fig5_14", "fig5_6"]) == 0
    for nm in ("fig5_14", "fig5_6"):
        assert (tmp_path / f"{nm}.png").stat().st_size > 10_000
    rows = list(csv.DictReader(l for l in open(tmp_path / "fig5_14.csv") if not l.startswith("#")))
    ext = {r["curve"]: float(r["nu"]) for r in rows if r["curve"] in ("minimum", "maximum")}
    assert round(ext["minimum"], 2) == 0.23 and round(ext["maximum"], 2) == 0.49
    assert sum(r["curve"].startswith("root_") for r in rows) == 3
    nums = {r["quantity"]: r["value"] for r in csv.DictReader(
        l for l in open(tmp_path / "numbers.csv") if not l.startswith("#"))}
    assert round(float(nums["nu_star"]), 4) == 0.6074
