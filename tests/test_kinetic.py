"""Tests of theory.kinetic / theory.materials against hand-derived limits and the thesis's numbers."""
import numpy as np
import pytest

from theory import kinetic as k
from theory.packing import NU_RCP
from theory.materials import steel_1mm, glass, frictionless, table_4_1, Material

NU = np.array([0.02, 0.1, 0.25, 0.39, 0.41, 0.5, 0.58, 0.61])


# ---------------------------------------------------------------- g0 forms
def test_g0_hand_values():
    # Carnahan-Starling at nu = 0.3: (2-0.3)/(2*0.7^3) = 1.7/0.686
    g, dg = k.g0_carnahan_starling(0.3)
    assert g == pytest.approx(1.7 / 0.686, rel=1e-14)
    assert dg == pytest.approx(4.4 / (2 * 0.7 ** 4), rel=1e-14)
    # Torquato above 0.49 with nu_s = NU_RCP, at nu = 0.55: 1.51*0.146/(2*0.51^3*0.086)
    g, _ = k.g0_torquato(0.55, NU_RCP)
    assert g == pytest.approx(1.51 * 0.146 / (2 * 0.51 ** 3 * 0.086), rel=1e-12)
    # continuity of Torquato at 0.49
    assert k.g0_torquato(0.49 - 1e-12, NU_RCP)[0] == pytest.approx(k.g0_torquato(0.49, NU_RCP)[0], rel=1e-9)
    # thesis form at nu = 0.5, nu_s = 0.619, nu_m = 0.4: f = 1 - 0.1^2/0.219^2
    f = 1 - 0.01 / 0.219 ** 2
    gcs = 1.5 / (2 * 0.5 ** 3)
    g, _ = k.g0_thesis(0.5, 0.619, 0.4)
    assert g == pytest.approx(f * gcs + (1 - f) * 2 / 0.119, rel=1e-13)
    # equals CS below nu_m
    assert k.g0_thesis(0.3, 0.619)[0] == pytest.approx(k.g0_carnahan_starling(0.3)[0], rel=1e-15)


@pytest.mark.parametrize("form", ["thesis", "carnahan_starling", "torquato"])
def test_g0_derivative_vs_finite_difference(form):
    nu = np.array([0.05, 0.2, 0.35, 0.399, 0.401, 0.45, 0.5, 0.56, 0.6])
    h = 1e-6
    g, dg = k.radial_distribution(nu, 0.619, 0.4, form)
    fd = (k.radial_distribution(nu + h, 0.619, 0.4, form)[0] - k.radial_distribution(nu - h, 0.619, 0.4, form)[0]) / (2 * h)
    assert np.allclose(dg, fd, rtol=1e-6)


def test_thesis_g0_derivative_continuous_at_nu_m_and_diverges():
    _, d_lo = k.g0_thesis(0.4 - 1e-9, 0.619)
    _, d_hi = k.g0_thesis(0.4 + 1e-9, 0.619)
    assert d_lo == pytest.approx(d_hi, rel=1e-6)
    # g0 ~ 2/(nu_s - nu) near nu_s
    eps = 1e-6
    g, _ = k.g0_thesis(0.619 - eps, 0.619)
    assert g * eps == pytest.approx(2.0, rel=1e-3)


def test_df1_vs_finite_difference():
    h = 1e-6
    fn = k.functions(NU, 0.8, 0.619)
    fd = (k.functions(NU + h, 0.8, 0.619)["f1"] - k.functions(NU - h, 0.8, 0.619)["f1"]) / (2 * h)
    assert np.allclose(fn["df1"], fd, rtol=1e-6)


# ---------------------------------------------------------------- f1..f5
def test_dilute_elastic_limits():
    fn = k.functions(np.array([1e-7]), 1.0, NU_RCP)
    assert fn["f2"][0] == pytest.approx(5 * np.sqrt(np.pi) / 96, rel=1e-5)
    assert fn["f4"][0] == pytest.approx(25 * np.sqrt(np.pi) / 128, rel=1e-5)
    assert fn["f1"][0] == pytest.approx(1e-7, rel=1e-5)   # ideal gas: sigma = rho T
    assert fn["f3"][0] == 0.0                              # no dissipation when elastic
    assert fn["c_star"] == 0.0


def test_enskog_dense_elastic_structure():
    # for e = 1, eta* = (1 + 8/5 nu g0)^2/g0 + 768/(25 pi) nu^2 g0 (Enskog structure of Appendix A)
    nu = np.array([0.1, 0.3, 0.5])
    fn = k.functions(nu, 1.0, NU_RCP, g0="carnahan_starling")
    g = fn["g0"]
    eta = (1 + 1.6 * nu * g) ** 2 / g + 768 / (25 * np.pi) * nu ** 2 * g
    assert np.allclose(fn["eta_star"], eta, rtol=1e-12)
    kap = (1 + 2.4 * nu * g) ** 2 / g + 512 / (25 * np.pi) * nu ** 2 * g
    assert np.allclose(fn["kappa_star"], kap, rtol=1e-12)
    assert np.allclose(fn["mu_star"], 0.0, atol=1e-14)       # no density-gradient flux if elastic
    assert np.allclose(fn["f1"], nu * (1 + 4 * nu * g))


def test_f_consistency_with_appendix_a():
    e = 0.7
    fn = k.functions(NU, e, 0.619)
    z = fn["zeta0_star"]
    # f3 = 144/(5 sqrt(pi)) nu^2 zeta0* (Eq. 3.38 with rho = rho_p nu), dissipation with (1 - e^2)
    assert np.allclose(fn["f3"], 144 / (5 * np.sqrt(np.pi)) * NU ** 2 * z, rtol=1e-12)
    # f2/f3 = J G / (18 nu zeta*)  (4.30 = 4.53)
    assert np.allclose(fn["f2"] / fn["f3"], fn["J"] * fn["G"] / (18 * NU * z), rtol=1e-12)
    assert np.all(fn["f5"] > 0) and np.all(fn["f4"] > 0)


def test_mu_star_uses_logarithmic_derivative():
    # mu_k* from Appendix A with nu g0'/g0; a version using nu g0' would differ at moderate density
    nu, e = np.array([0.3]), 0.6
    fn = k.functions(nu, e, NU_RCP, g0="carnahan_starling")
    g, dg = fn["g0"], fn["dg0"]
    A = k.appendix_a(nu, g, dg, e)
    assert A["mu_k_star"] == pytest.approx(fn["mu_k_star"])
    # manual evaluation of the first term only changes with the derivative form -> check one number
    c = fn["c_star"]
    nk, z, kk, p, dp = fn["nu_kappa_star"], fn["zeta0_star"], fn["kappa_k_star"], fn["p_star"], fn["dp_star"]
    manual = 2 / (2 * nk - 3 * z) * ((1 + nu * dg / g) * z * kk + p / 3 * (1 + nu * dp / p) * c
                                     - 0.8 * nu * g * (1 + nu * dg / (2 * g)) * (1 + e)
                                     * (e * (1 - e) + 0.25 * (4 / 3 + e * (1 - e)) * c))
    assert fn["mu_k_star"] == pytest.approx(manual, rel=1e-13)
    wrong = 2 / (2 * nk - 3 * z) * ((1 + nu * dg) * z * kk + p / 3 * (1 + nu * dp / p) * c
                                    - 0.8 * nu * g * (1 + nu * dg / 2) * (1 + e)
                                    * (e * (1 - e) + 0.25 * (4 / 3 + e * (1 - e)) * c))
    assert abs(wrong - manual) / abs(manual) > 0.05


def test_c_star_hand_value():
    e = 0.5
    assert k.c_star(e) == pytest.approx(32 * 0.5 * 0.5 / (81 - 8.5 + 30 * 0.25 * 0.5))


# ---------------------------------------------------------------- correlation length
def test_correlation_length_shear():
    e = 0.7
    # below the freezing point L = d
    assert np.all(k.correlation_length_shear(np.array([0.1, 0.3, 0.48]), e) == 1.0)
    # above: hand evaluation of (5.4) at nu = 0.55
    gt = k.g0_thesis(0.55, NU_RCP)[0]
    gtf = k.g0_thesis(0.49, NU_RCP)[0]
    assert k.correlation_length_shear(0.55, e) == pytest.approx(2 * 0.3 / 15 * (gt - gtf) + 1)
    # elastic: L = d
    assert k.correlation_length_shear(0.6, 1.0) == 1.0


def test_L_from_4_52_reduces_to_5_4_in_homogeneous_shear():
    e, nus = 0.7, 0.619
    nu = np.array([0.3, 0.5, 0.55, 0.6])
    f6 = k.f6_shear(nu, e, nus)
    # with T = f6 (d u')^2, (4.52) must return the same L/d (self-consistency of 5.2-5.4)
    L = k.correlation_length(nu, f6, 1.0, e, nus)
    assert np.allclose(L, k.correlation_length_shear(nu, e), rtol=1e-12)


# ---------------------------------------------------------------- friction
@pytest.mark.parametrize("args,published", [((0.95, 0.32, 0.1), 0.83), ((0.8, 1.0, 0.1), 0.68),
                                            ((0.7, 1.0, 0.5), 0.41), ((0.99, 1.0, 0.5), 0.69),
                                            ((0.99, 1.0, 0.1), 0.87)])
def test_effective_restitution_published(args, published):
    """(3.45)-(3.47) as printed give the thesis's values rounded to its two printed digits."""
    assert round(float(k.effective_restitution(*args)), 2) == published


def test_effective_restitution_058_reading():
    """The thesis prints e = 0.58 for (e_n, e_t, mu) = (0.7, 1, 0.1) (Sec. 5.3.2).  (3.45)-(3.47) as printed give
    0.5852 (0.59 at two digits), while with the factor (1 - mu/mu0) instead of (1 - 2 mu/mu0) in (3.46a) they give
    0.576 and 0.676: 0.58 and 0.68 at two digits, and also 0.83 and 0.87 -- but 0.33 and 0.62 instead of the
    thesis's 0.41 and 0.69 for mu = 0.5.  No one reading gives all six printed values (searched over variants of
    every factor of (3.46)-(3.47)); the code keeps the printed formula, which gives five of six."""
    assert float(k.effective_restitution(0.7, 1.0, 0.1)) == pytest.approx(0.58519, abs=1e-5)

    def other_reading(en, et, mu):  # (3.46a) with (1 - mu/mu0)
        m0 = 7 * (1 + en) * mu / (2 * (1 + et))
        r = mu / m0
        q = 1 - 2 / np.pi * np.arctan(m0)
        a1 = r * (np.pi * m0 * q + 2 * m0 ** 2 / (1 + m0 ** 2) * (1 - r))
        a2 = 2.5 * r * (0.5 * np.pi * m0 * q + (m0 ** 2 - m0 ** 4) / (1 + m0 ** 2) ** 2)
        b1 = r ** 2 * m0 ** 2 / (1 + m0 ** 2)
        b2 = 0.5 * r * (0.5 * np.pi * m0 * q + m0 ** 2 / (1 + m0 ** 2))
        return en - 0.5 * a1 + 0.5 * a2 * b1 / b2

    assert [round(other_reading(*a), 2) for a in ((0.7, 1, 0.1), (0.8, 1, 0.1), (0.95, 0.32, 0.1), (0.99, 1, 0.1))] \
        == [0.58, 0.68, 0.83, 0.87]
    assert round(other_reading(0.7, 1, 0.5), 2) != 0.41 and round(other_reading(0.99, 1, 0.5), 2) != 0.69


def test_effective_restitution_limits():
    assert k.effective_restitution(0.8, 0.5, 0.0) == 0.8
    assert k.effective_restitution(0.95, 0.32, 0.1) == pytest.approx(0.833, abs=5e-4)
    assert steel_1mm.e == pytest.approx(0.833, abs=5e-4)
    # friction dissipates: e_eff decreases with mu
    mus = np.array([0.01, 0.05, 0.1, 0.3])
    assert np.all(np.diff(k.effective_restitution(0.9, 1.0, mus)) < 0)


# ---------------------------------------------------------------- stiffness, quasi-static
def test_f_r_limits_and_equivalence():
    nu = np.array([0.3, 0.55, 0.6])
    e, nus = 0.83, 0.619
    # f_r -> 1 as K grows, with 1 - f_r ~ sqrt(A) ~ (sigma d/K)^(1/2) for small A
    d1 = 1 - k.f_r_stress(nu, 1e-12, e, nus)
    d2 = 1 - k.f_r_stress(nu, 1e-14, e, nus)
    assert np.all(d1 < 1e-4) and np.allclose(d1 / d2, 10.0, rtol=1e-3)
    fr = k.f_r_stress(nu, np.array([1e-12, 1e-8, 1e-4, 1e-2])[:, None], e, nus)
    assert np.all(np.diff(fr, axis=0) < 0)          # softer (larger sigma d/K) -> smaller f_r
    # (4.61) solves (4.60): consistency with (4.23) at T = sigma/(rho f1 f_r)
    sdk = 1e-4
    fn = k.functions(nu, e, nus)
    frs = k.f_r_stress(nu, sdk, e, nus)
    T = sdk / (fn["f1"] * frs)      # units rho_p = d = K = 1
    frt = k.f_r_temperature(nu, T, K=1.0, d=1.0, rho_p=1.0, nu_s=nus)
    assert np.allclose(frs, frt, rtol=1e-12)
    # (5.6) and (5.28) agree with (4.23) in homogeneous shear
    f6 = k.f6_shear(nu, e, nus)
    frsh = k.f_r_shear(nu, T / f6, f6, nus)
    assert np.allclose(frsh, frt, rtol=1e-12)
    I = np.sqrt(T / f6 * nu / sdk)
    assert np.allclose(k.f_r_inertial(nu, I, sdk, f6, nus), frt, rtol=1e-12)


def test_f0_and_qs():
    m = steel_1mm
    nu = np.array([0.5, 0.598, 0.6, 0.61])
    f0 = k.f0(nu, m.nu_rlp, m.nu_s, m.a)
    assert f0[0] == 0 and f0[1] == 0
    assert f0[3] == pytest.approx(1.8e-6 * 0.012 / 0.009)
    assert k.tau_qs(0.61, m.K, m.d, m.nu_rlp, m.nu_s, m.a, m.tan_phi) == pytest.approx(
        m.tan_phi * f0[3] * m.K / m.d)
    # frictionless: nu_rlp = nu_s -> no quasi-static stress anywhere
    assert np.all(k.f0(np.array([0.3, 0.63]), frictionless.nu_rlp, frictionless.nu_s, 1.8e-6) == 0)


# ---------------------------------------------------------------- materials and bad input
def test_materials():
    assert steel_1mm.rho_p == 7790.0 and glass.e == 0.6 and frictionless.e == 0.7
    assert table_4_1(0.1)["nu_s"] == 0.613 and np.isnan(table_4_1(0.2)["tan_phi"])
    with pytest.raises(Exception):
        steel_1mm.e_n = 0.5      # frozen
    with pytest.raises(ValueError, match="nu_m"):
        Material(nu_s=0.3, nu_m=0.4)


def test_bad_input_messages():
    with pytest.raises(ValueError, match=r"e=.*\(0, 1\]"):
        k.functions(0.3, 1.2)
    with pytest.raises(ValueError, match=r"e=.*\(0, 1\]"):
        k.functions(0.3, 0.0)
    with pytest.raises(ValueError, match=r"nu outside the allowed range \(0, nu_s=0.619\)"):
        k.functions(np.array([0.3, 0.62]), 0.8, 0.619)
    with pytest.raises(ValueError, match="nu outside"):
        k.functions(0.0, 0.8)
    with pytest.raises(ValueError, match="g0="):
        k.functions(0.3, 0.8, g0="foo")
    with pytest.raises(ValueError, match="e_t"):
        k.effective_restitution(0.9, -1.0, 0.1)


def test_f_r_stress_needs_a_with_nu_rlp():
    with pytest.raises(ValueError, match="needs the coefficient a"):
        k.f_r_stress(np.array([0.6]), 1e-6, 0.7, 0.62, nu_rlp=0.598)
    a = k.f_r_stress(np.array([0.61]), 1e-6, 0.7, 0.62, nu_rlp=0.598, a=1.8e-6)
    b = k.f_r_stress(np.array([0.61]), 1e-6, 0.7, 0.62)
    assert a[0] != b[0]  # f0 is used when a is given


def test_homogeneous_refuses_elastic_spheres():
    from theory import couette

    with pytest.raises(ValueError, match="e = 1"):
        couette.homogeneous(1.0, 0.45, 18.0)
