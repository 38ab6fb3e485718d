r"""Constitutive model of the thesis (Ch. 3.1.4-3.1.5, 4.2-4.3, Appendix A), vectorized over nu.

Collisional part (Garzó & Dufty kinetic theory, Jenkins' extended kinetic theory, Eqs. 4.42-4.50)::

    sigma_col = rho_p f1 f_r T                                   (4.42)
    tau_col   = rho_p d f2 f_r T^(1/2) du/dy                     (4.43)
    Gamma_col = rho_p (f3 / L) f_r T^(3/2)                       (4.44)   [L in units of d: d f3/L]
    q_col     = -rho_p d (f4 T^(1/2) dT/dy + f5 T^(3/2) dnu/dy) f_r   (4.45)

with (Eqs. 4.46-4.50, G = nu g0)::

    f1 = 4 nu G F            f2 = 8/(5 sqrt(pi)) nu G J
    f3 = 12/sqrt(pi) (1 - e^2) nu G (1 + 3 c*/32)
    f4 = 4/sqrt(pi) nu G M   f5 = 25 sqrt(pi)/128 N / nu

In dimensionless form (lengths in d, densities in rho_p) Gamma_col = f3 f_r T^(3/2) / (L/d).
Note that (4.44) printed with L dimensional means Gamma = rho_p f3 T^(3/2)/L; here everything that
takes L takes ``L/d``.

Appendix A (Garzó & Dufty 1999) coefficients are computed with e = effective restitution; the
logarithmic derivative nu g0'/g0 enters mu_k* (Garzó & Dufty's form; SPEC §6). In shear flows
div u = 0, so zeta* = zeta0* (the zeta1* term of Appendix A multiplies div u); f3 uses zeta0*.

Quasi-static part: sigma_qs = f0 K/d (4.55), tau_qs = sigma_qs tan(phi) (4.54), f0 from (4.56).
Particle stiffness: f_r (4.23-4.24), per control mode (4.61-4.62), (5.6), (5.28).
Correlation length: L* (4.30 = 4.53), L/d = max(1, L* d u'/T^(1/2)) (4.52), homogeneous shear (5.4).
"""
from __future__ import annotations

import numpy as np

from .packing import NU_FREEZE, NU_M, NU_RCP

__all__ = [
    "G0_FORMS", "check_e", "check_nu",
    "g0_carnahan_starling", "g0_torquato", "g0_torquato_branch", "g0_thesis", "radial_distribution", "g0_tilde",
    "functions_of_g0",
    "c_star", "appendix_a", "functions",
    "L_bracket", "L_star", "correlation_length", "correlation_length_shear", "f6_shear",
    "effective_restitution",
    "f_r_temperature", "f_r_stress", "f_r_shear", "f_r_inertial",
    "f0", "sigma_qs", "tau_qs",
]

SQRT_PI = np.sqrt(np.pi)
G0_FORMS = ("thesis", "carnahan_starling", "torquato")
_G0_ALIASES = {"thesis": "thesis", "vescovi": "thesis", "carnahan_starling": "carnahan_starling",
               "cs": "carnahan_starling", "carnahan-starling": "carnahan_starling",
               "torquato": "torquato", "t": "torquato"}


# --------------------------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------------------------
def check_e(e, name: str = "e"):
    """Validate a restitution coefficient in (0, 1] (ValueError naming it otherwise)."""
    ea = np.asarray(e, dtype=float)
    if not np.all(np.isfinite(ea)) or np.any(ea <= 0.0) or np.any(ea > 1.0):
        raise ValueError(f"{name}={e!r} outside the allowed range (0, 1]")
    return ea


def check_nu(nu, upper: float, name: str = "nu", upper_name: str = "nu_s"):
    """Validate concentrations in the open interval (0, upper) (ValueError naming the range)."""
    nua = np.asarray(nu, dtype=float)
    if not np.all(np.isfinite(nua)) or np.any(nua <= 0.0) or np.any(nua >= upper):
        bad = nua[~((nua > 0) & (nua < upper))] if nua.ndim else nua
        raise ValueError(f"{name} outside the allowed range (0, {upper_name}={upper:g}); "
                         f"offending value(s): {np.atleast_1d(bad)[:5].tolist()}")
    return nua


def _g0_form(g0: str) -> str:
    try:
        return _G0_ALIASES[str(g0).lower()]
    except KeyError:
        raise ValueError(f"g0={g0!r}: allowed forms are {G0_FORMS}") from None


# --------------------------------------------------------------------------------------------
# radial distribution functions and analytic derivatives
# --------------------------------------------------------------------------------------------
def g0_carnahan_starling(nu):
    """Carnahan-Starling g0 = (2-nu)/(2(1-nu)^3) and its derivative (5-2nu)/(2(1-nu)^4) (Eq. 4.26)."""
    nu = np.asarray(nu, dtype=float)
    g = (2.0 - nu) / (2.0 * (1.0 - nu) ** 3)
    dg = (5.0 - 2.0 * nu) / (2.0 * (1.0 - nu) ** 4)
    return g, dg


def g0_torquato(nu, nu_s=NU_RCP, nu_f=NU_FREEZE):
    """Torquato g0: CS below nu_f = 0.49, (2-nu_f)(nu_s-nu_f)/(2(1-nu_f)^3(nu_s-nu)) above (Eq. 4.27)."""
    nu = np.asarray(nu, dtype=float)
    gcs, dgcs = g0_carnahan_starling(nu)
    C = (2.0 - nu_f) * (nu_s - nu_f) / (2.0 * (1.0 - nu_f) ** 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        gt = C / (nu_s - nu)
        dgt = C / (nu_s - nu) ** 2
    dense = nu >= nu_f
    return np.where(dense, gt, gcs), np.where(dense, dgt, dgcs)


def g0_torquato_branch(nu, branch, nu_s=NU_RCP, nu_f=NU_FREEZE):
    """One smooth branch of Torquato's g0 (4.27) on all nu: ``"dilute"`` = Carnahan-Starling (4.26),
    ``"dense"`` = (2-nu_f)(nu_s-nu_f)/(2(1-nu_f)^3(nu_s-nu)); (4.27) is the dilute one below nu_f, the dense above."""
    nu = np.asarray(nu, dtype=float)
    if branch == "dilute":
        return g0_carnahan_starling(nu)
    if branch != "dense":
        raise ValueError(f"branch={branch!r}: allowed 'dilute', 'dense'")
    C = (2.0 - nu_f) * (nu_s - nu_f) / (2.0 * (1.0 - nu_f) ** 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        return C / (nu_s - nu), C / (nu_s - nu) ** 2


def g0_thesis(nu, nu_s=NU_RCP, nu_m=NU_M):
    """Thesis g0 = f g0_cs + (1-f) 2/(nu_s-nu), f quadratic above nu_m (Eqs. 4.28-4.29), and d g0/d nu.

    For nu >= nu_m, (4.29) is f = 1 - (nu-nu_m)^2/(nu_s-nu_m)^2 (same polynomial, factored), so that
    f(nu_m) = 1, f'(nu_m) = 0 (continuous g0') and f(nu_s) = 0.
    """
    nu = np.asarray(nu, dtype=float)
    gcs, dgcs = g0_carnahan_starling(nu)
    D2 = (nu_s - nu_m) ** 2
    dense = nu >= nu_m
    x = np.where(dense, nu - nu_m, 0.0)
    f = 1.0 - x ** 2 / D2
    df = -2.0 * x / D2
    with np.errstate(divide="ignore", invalid="ignore"):
        h = 2.0 / (nu_s - nu)
        dh = 2.0 / (nu_s - nu) ** 2
    one_minus_f = x ** 2 / D2
    g = f * gcs + np.where(dense, one_minus_f * h, 0.0)
    dg = df * gcs + f * dgcs + np.where(dense, -df * h + one_minus_f * dh, 0.0)
    return g, dg


def radial_distribution(nu, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """Selected g0 form (4.26 / 4.27 / 4.28-4.29) and its derivative; checks 0 < nu < its divergence."""
    form = _g0_form(g0)
    if form == "carnahan_starling":
        check_nu(nu, 1.0, upper_name="1 (Carnahan-Starling divergence)")
        return g0_carnahan_starling(nu)
    check_nu(nu, nu_s)
    if form == "torquato":
        return g0_torquato(nu, nu_s)
    if not (0.0 < nu_m < nu_s):
        raise ValueError(f"nu_m={nu_m!r} outside the allowed range (0, nu_s={nu_s})")
    return g0_thesis(nu, nu_s, nu_m)


def g0_tilde(nu, nu_m=NU_M, nu_rcp=NU_RCP):
    """g~0: thesis g0 with nu_s replaced by nu_rcp = 0.636 (Eqs. 4.31-4.32), and its derivative."""
    return g0_thesis(nu, nu_rcp, nu_m)


# --------------------------------------------------------------------------------------------
# Appendix A and f1..f5
# --------------------------------------------------------------------------------------------
def c_star(e):
    """Second Sonine coefficient c* = 32(1-e)(1-2e^2)/(81-17e+30e^2(1-e)) (Eq. 4.51, Appendix A)."""
    e = np.asarray(e, dtype=float)
    return 32.0 * (1.0 - e) * (1.0 - 2.0 * e ** 2) / (81.0 - 17.0 * e + 30.0 * e ** 2 * (1.0 - e))


def appendix_a(nu, g, dg, e):
    """Garzó-Dufty auxiliary functions of Appendix A (eta*, kappa*, mu*, gamma*, zeta0*, ...) for given g0, g0'."""
    nu = np.asarray(nu, dtype=float)
    e = float(e)
    c = float(c_star(e))
    G = nu * g
    p = 1.0 + 2.0 * (1.0 + e) * nu * g                       # p*
    dp = 2.0 * (1.0 + e) * (g + nu * dg)                     # p*'
    nu_eta = g * (1.0 - 0.25 * (1.0 - e) ** 2) * (1.0 - c / 64.0)
    nu_kappa = (1.0 + e) / 3.0 * g * (1.0 + 33.0 / 16.0 * (1.0 - e) + (19.0 - 3.0 * e) / 1024.0 * c)
    zeta0 = 5.0 / 12.0 * g * (1.0 - e ** 2) * (1.0 + 3.0 / 32.0 * c)
    eta_k = (1.0 - 0.4 * (1.0 + e) * (1.0 - 3.0 * e) * nu * g) / (nu_eta - 0.5 * zeta0)
    kappa_k = (2.0 / 3.0) / (nu_kappa - 2.0 * zeta0) * (
        1.0 + 0.5 * (1.0 + p) * c
        + 0.6 * nu * g * (1.0 + e) ** 2 * (2.0 * e - 1.0 + ((1.0 + e) / 2.0 - 5.0 / (3.0 * (1.0 + e))) * c))
    dlng = nu * dg / g                                        # logarithmic derivative nu g0'/g0
    mu_k = 2.0 / (2.0 * nu_kappa - 3.0 * zeta0) * (
        (1.0 + dlng) * zeta0 * kappa_k
        + p / 3.0 * (1.0 + nu * dp / p) * c
        - 0.8 * nu * g * (1.0 + 0.5 * dlng) * (1.0 + e)
        * (e * (1.0 - e) + 0.25 * (4.0 / 3.0 + e * (1.0 - e)) * c))
    gamma = 128.0 / (5.0 * np.pi) * nu ** 2 * g * (1.0 + e) * (1.0 - c / 32.0)
    eta = eta_k * (1.0 + 0.8 * nu * g * (1.0 + e)) + 0.6 * gamma
    kappa = kappa_k * (1.0 + 1.2 * nu * g * (1.0 + e)) + (16.0 / 5.0) ** 2 * nu ** 2 * g / np.pi * (1.0 + e) * (
        1.0 + 7.0 / 32.0 * c)
    mu_s = mu_k * (1.0 + 1.2 * nu * g * (1.0 + e))
    F = 1.0 / (4.0 * G) + (1.0 + e) / 2.0                    # (3.42b)
    J = 25.0 * np.pi * eta / (768.0 * nu * G)                # (3.42c)
    M = 25.0 * np.pi * kappa / (512.0 * nu * G)              # (3.42d)
    N = mu_s                                                 # (3.42e)
    Q = 5.0 * np.pi * gamma / (128.0 * nu * G)               # (3.42f)
    return dict(c_star=c, G=G, p_star=p, dp_star=dp, nu_eta_star=nu_eta, nu_kappa_star=nu_kappa,
                zeta0_star=zeta0, zeta_star=zeta0, eta_k_star=eta_k, kappa_k_star=kappa_k, mu_k_star=mu_k,
                gamma_star=gamma, eta_star=eta, kappa_star=kappa, mu_star=mu_s,
                F=F, J=J, M=M, N=N, Q=Q)


def functions(nu, e, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """Kinetic functions f1..f5 (Eqs. 4.46-4.50), g0, dg0 and the Appendix A coefficients, arrays like nu.

    Keys: ``g0, dg0, G, f1, df1, f2, f3, f4, f5, c_star`` plus every entry of :func:`appendix_a`.
    ``df1`` = d f1/d nu = 1 + 2(1+e)(2 nu g0 + nu^2 g0') (from f1 = nu + 2(1+e) nu^2 g0).
    ``e`` is the (effective) restitution, in (0, 1]; nu must lie in (0, nu_s) ((0, 1) for CS).
    """
    e = float(check_e(e))
    nu = np.asarray(nu, dtype=float)
    g, dg = radial_distribution(nu, nu_s, nu_m, g0)
    out = functions_of_g0(nu, e, g, dg)
    out.update(nu_s=nu_s, nu_m=nu_m, g0_form=_g0_form(g0))
    return out


def functions_of_g0(nu, e, g, dg):
    """f1..f5 (Eqs. 4.46-4.50) and Appendix A for given g0 = ``g`` and g0' = ``dg`` at ``nu`` (no range checks).

    Used by :func:`functions` and by solvers that evaluate one smooth branch of a piecewise g0 (Torquato's
    (4.27) beyond its switch, :func:`g0_torquato_branch`)."""
    e = float(e)
    nu = np.asarray(nu, dtype=float)
    A = appendix_a(nu, g, dg, e)
    G = A["G"]
    c = A["c_star"]
    f1 = 4.0 * nu * G * A["F"]
    f2 = 8.0 / (5.0 * SQRT_PI) * nu * G * A["J"]
    f3 = 12.0 / SQRT_PI * (1.0 - e ** 2) * nu * G * (1.0 + 3.0 / 32.0 * c)
    f4 = 4.0 / SQRT_PI * nu * G * A["M"]
    f5 = 25.0 / 128.0 * SQRT_PI * A["N"] / nu
    df1 = 1.0 + 2.0 * (1.0 + e) * (2.0 * nu * g + nu ** 2 * dg)
    out = dict(A)
    out.update(g0=g, dg0=dg, f1=f1, df1=df1, f2=f2, f3=f3, f4=f4, f5=f5, e=e)
    return out


# --------------------------------------------------------------------------------------------
# correlation length
# --------------------------------------------------------------------------------------------
def L_bracket(nu, e, nu_m=NU_M):
    """[2(1-e)/15 (g~0 - g~0,f) + 1], the bracket of Eqs. 4.30/4.53/5.4 (g~0 of Eq. 4.31)."""
    check_nu(nu, NU_RCP, upper_name="nu_rcp")
    gt, _ = g0_tilde(nu, nu_m)
    gtf, _ = g0_tilde(NU_FREEZE, nu_m)
    return 2.0 * (1.0 - e) / 15.0 * (gt - gtf) + 1.0


def L_star(nu, e, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """L* = (f2/f3)^(1/2) [2(1-e)/15 (g~0 - g~0,f) + 1]^(3/2) (Eq. 4.30 = 4.53); inf for e = 1."""
    e = float(check_e(e))
    fn = functions(nu, e, nu_s, nu_m, g0)
    B = L_bracket(nu, e, nu_m)
    with np.errstate(divide="ignore"):
        return np.sqrt(fn["f2"] / fn["f3"]) * np.abs(B) ** 1.5 * np.sign(B)


def correlation_length(nu, T, du_dy, e, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """L/d = max(1, L* d |u'|/T^(1/2)) in shearing flows (Eq. 4.52), dimensionless (T in (d u')^2 units)."""
    Ls = L_star(nu, e, nu_s, nu_m, g0)
    T = np.asarray(T, dtype=float)
    if np.any(T <= 0):
        raise ValueError("T must be > 0 in correlation_length (Eq. 4.52)")
    with np.errstate(invalid="ignore"):
        x = Ls * np.abs(np.asarray(du_dy, dtype=float)) / np.sqrt(T)
    return np.maximum(1.0, np.where(np.isnan(x), 1.0, x))


def correlation_length_shear(nu, e, nu_m=NU_M):
    """L/d in steady homogeneous shear: max[1, 2(1-e)/15 (g~0 - g~0,f) + 1] (Eq. 5.4)."""
    e = float(check_e(e))
    return np.maximum(1.0, L_bracket(nu, e, nu_m))


def f6_shear(nu, e, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """f6 = (L/d) f2/f3 = T/(d u')^2 in homogeneous shear (Eqs. 5.2-5.3), L/d from (5.4); inf for e = 1."""
    fn = functions(nu, e, nu_s, nu_m, g0)
    with np.errstate(divide="ignore"):
        return correlation_length_shear(nu, e, nu_m) * fn["f2"] / fn["f3"]


# --------------------------------------------------------------------------------------------
# friction: Jenkins-Zhang effective restitution
# --------------------------------------------------------------------------------------------
def effective_restitution(e_n, e_t, mu):
    """Jenkins-Zhang e_eff = e_n - a1/2 + (a2/2) b1/b2 with mu0 = 7(1+e_n)mu/(2(1+e_t)) (Eqs. 3.45-3.47).

    mu/mu0 = 2(1+e_t)/(7(1+e_n)) is used directly so that mu = 0 gives e_eff = e_n exactly.
    Allowed: e_n in (0, 1], e_t in (-1, 1], mu >= 0.
    """
    e_n = check_e(e_n, "e_n")
    e_t = np.asarray(e_t, dtype=float)
    mu = np.asarray(mu, dtype=float)
    if np.any(e_t <= -1.0) or np.any(e_t > 1.0):
        raise ValueError(f"e_t={e_t!r} outside the allowed range (-1, 1]")
    if np.any(mu < 0.0) or not np.all(np.isfinite(mu)):
        raise ValueError(f"mu={mu!r} outside the allowed range [0, inf)")
    r = 2.0 * (1.0 + e_t) / (7.0 * (1.0 + e_n))              # mu / mu0
    m0 = mu / r                                               # mu0 (3.47)
    q = 1.0 - 2.0 / np.pi * np.arctan(m0)
    a1 = r * (np.pi * m0 * q + 2.0 * m0 ** 2 / (1.0 + m0 ** 2) * (1.0 - 2.0 * r))        # (3.46a)
    a2 = 2.5 * r * (0.5 * np.pi * m0 * q + (m0 ** 2 - m0 ** 4) / (1.0 + m0 ** 2) ** 2)  # (3.46b)
    b1 = r ** 2 * m0 ** 2 / (1.0 + m0 ** 2)                                             # (3.46c)
    b2 = 0.5 * r * (0.5 * np.pi * m0 * q + m0 ** 2 / (1.0 + m0 ** 2))                   # (3.46d)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(m0 > 0, b1 / np.where(m0 > 0, b2, 1.0), 0.0)
    out = e_n - 0.5 * a1 + 0.5 * a2 * ratio
    return out if out.ndim else float(out)


# --------------------------------------------------------------------------------------------
# particle stiffness
# --------------------------------------------------------------------------------------------
def f_r_temperature(nu, T, K, d, rho_p, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """f_r = [1 + 2(d/s)(rho_p T/E)^(1/2)]^-1, s = sqrt(2) d/(12 G), E = 8K/(pi d) (Eqs. 4.23-4.24, 4.55).

    Equivalent form used: f_r = [1 + 6 G (pi rho_p d T / K)^(1/2)]^-1 (SI or consistent units).
    """
    g, _ = radial_distribution(nu, nu_s, nu_m, g0)
    G = np.asarray(nu) * g
    return 1.0 / (1.0 + 6.0 * G * np.sqrt(np.pi * rho_p * d * np.asarray(T, dtype=float) / K))


def f_r_stress(nu, sigma_d_over_K, e, nu_s=NU_RCP, nu_rlp=None, a=None, nu_m=NU_M, g0="thesis", f1=None):
    """f_r = 2/(2 + A + sqrt(A^2 + 4A)), A = 36 pi G^2/f1 (sigma d/K - f0) (Eqs. 4.61-4.62).

    ``sigma_d_over_K`` is the total normal stress over K/d; f0 from (4.56) if ``nu_rlp`` is given, which then
    needs its coefficient ``a`` >= 0 (ValueError otherwise); without ``nu_rlp`` f0 = 0.
    A < 0 (sigma below the quasi-static stress) has no steady state: f_r is NaN there.
    """
    if nu_rlp is not None and (a is None or not np.isfinite(a) or a < 0):
        raise ValueError(f"a={a!r}: f_r_stress with nu_rlp={nu_rlp!r} needs the coefficient a of f0 (4.56), "
                         "allowed range [0, inf)")
    fn = functions(nu, e, nu_s, nu_m, g0)
    f1 = fn["f1"] if f1 is None else f1
    qs = 0.0 if nu_rlp is None else f0(nu, nu_rlp, nu_s, a)
    A = 36.0 * np.pi * fn["G"] ** 2 / f1 * (np.asarray(sigma_d_over_K, dtype=float) - qs)
    with np.errstate(invalid="ignore"):
        return np.where(A >= 0, 2.0 / (2.0 + A + np.sqrt(np.maximum(A, 0) ** 2 + 4.0 * np.maximum(A, 0))),
                        np.nan)


def f_r_shear(nu, rho_d3_gdot2_over_K, f6, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """f_r = [1 + 6 G (pi f6 rho_p d^3 gdot^2 / K)^(1/2)]^-1 in homogeneous shear (Eq. 5.6)."""
    g, _ = radial_distribution(nu, nu_s, nu_m, g0)
    G = np.asarray(nu) * g
    return 1.0 / (1.0 + 6.0 * G * np.sqrt(np.pi * f6 * np.asarray(rho_d3_gdot2_over_K, dtype=float)))


def f_r_inertial(nu, I, sigma_d_over_K, f6, nu_s=NU_RCP, nu_m=NU_M, g0="thesis"):
    """f_r = [1 + 2(pi/8)^(1/2) (d/s) nu^(-1/2) f6^(1/2) I (sigma d/K)^(1/2)]^-1, d/s = 6 sqrt(2) G (Eq. 5.28)."""
    nu = np.asarray(nu, dtype=float)
    g, _ = radial_distribution(nu, nu_s, nu_m, g0)
    d_over_s = 12.0 * nu * g / np.sqrt(2.0)
    return 1.0 / (1.0 + 2.0 * np.sqrt(np.pi / 8.0) * d_over_s * nu ** -0.5 * np.sqrt(f6) * np.asarray(I)
                  * np.sqrt(np.asarray(sigma_d_over_K, dtype=float)))


# --------------------------------------------------------------------------------------------
# quasi-static (critical state) part
# --------------------------------------------------------------------------------------------
def f0(nu, nu_rlp, nu_s, a):
    """f0 = a (nu - nu_rlp)/(nu_s - nu) iff nu > nu_rlp and nu_rlp < nu_s, else 0 (Eq. 4.56); inf at nu >= nu_s."""
    nu = np.asarray(nu, dtype=float)
    active = (nu > nu_rlp) & (nu_rlp < nu_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        val = np.where(nu < nu_s, a * (nu - nu_rlp) / (nu_s - nu), np.inf)
    return np.where(active, val, 0.0)


def sigma_qs(nu, K, d, nu_rlp, nu_s, a):
    """Quasi-static normal stress sigma_qs = f0 K/d (Eq. 4.55)."""
    return f0(nu, nu_rlp, nu_s, a) * K / d


def tau_qs(nu, K, d, nu_rlp, nu_s, a, tan_phi):
    """Quasi-static shear stress tau_qs = sigma_qs tan(phi) (Eq. 4.54)."""
    return sigma_qs(nu, K, d, nu_rlp, nu_s, a) * tan_phi
