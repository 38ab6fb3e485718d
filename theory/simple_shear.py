r"""Steady homogeneous (simple) shear flows of the thesis's model (Ch. 5, Eqs. 5.1-5.37).

In simple shear the energy balance is local (5.1), so T = d^2 f6 gdot^2 with f6 = (L/d) f2/f3
(5.2-5.3) and L/d from (5.4). The total stresses are (5.5)::

    sigma = (K/d) f0 + rho_p d^2 f1 f_r f6 gdot^2
    tau   = (K/d) f0 tan(phi) + rho_p d^2 f2 f_r f6^(1/2) gdot^2

SI units (a :class:`theory.materials.Material` supplies d, rho_p, K, e, nu_s, nu_rlp, tan_phi, a).
The collisional stress ratio R(nu) = f2/(f1 f6^(1/2)) (5.16, 5.25, 5.32, 5.37) organises everything:

* (tau/sigma)_rlp = R(nu_rlp)  (5.16);  nu*: R(nu*) = tan(phi)  (5.25);
* nu_cs(sigma) (5.20) and sigma* (5.27);
* pressure-imposed flows: for fixed sigma, nu in (0, nu_cs) parametrises the steady states,
  gdot from (5.31) with f_r from (4.61), tau from (5.5b) -- every branch is obtained, no root finding;
* concentration-imposed flows: explicit in (nu, gdot) with f_r from (5.6), tau/sigma from (5.29);
* stress-ratio-imposed flows: sigma(nu) explicit from (5.30) when nu > nu_rlp, gdot from (5.31);
  collisional solutions nu from R(nu) = tau/sigma (5.32), up to three of them (Fig. 5.14), gdot (5.33);
* mu(I) form (5.14-5.15) and the viscoplastic reading (5.8-5.13), with the fluidity complex where
  gamma_1^2 < 0 (nu > nu*, Fig. 5.7).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from . import kinetic as kin
from .materials import NU_FREEZE, NU_M, Material

__all__ = [
    "stress_ratio_collisional", "nu_star", "stress_ratio_rlp", "collisional_extrema", "collisional_roots",
    "nu_cs", "sigma_star", "nu_grid", "concentration_imposed", "pressure_imposed_branch",
    "pressure_imposed", "inertial_number", "mu_I", "fluidity", "viscous_nucleus",
    "stress_ratio_imposed", "stress_ratio_imposed_points",
]


def _check_material(m):
    if not isinstance(m, Material):
        raise TypeError(f"material must be a theory.materials.Material, got {type(m).__name__}")
    return m


def stress_ratio_collisional(nu, e, nu_s, nu_m=NU_M, g0="thesis"):
    """Collisional stress ratio tau/sigma = f2/(f1 f6^(1/2)) with L/d of (5.4) (Eq. 5.37 = 5.32 = 5.16)."""
    fn = kin.functions(nu, e, nu_s, nu_m, g0)
    f6 = kin.correlation_length_shear(nu, e, nu_m) * fn["f2"] / fn["f3"]
    with np.errstate(divide="ignore"):
        return fn["f2"] / (fn["f1"] * np.sqrt(f6))


def _shear_functions(nu, m: Material, g0="thesis"):
    """f0, f1, f2, f6, G at nu for a material (helper)."""
    fn = kin.functions(nu, m.e, m.nu_s, m.nu_m, g0)
    f6 = kin.correlation_length_shear(nu, m.e, m.nu_m) * fn["f2"] / fn["f3"]
    return dict(f0=kin.f0(nu, m.nu_rlp, m.nu_s, m.a), f1=fn["f1"], f2=fn["f2"], f6=f6, G=fn["G"])


def nu_grid(nu_top, n=4000, nu_min=1e-3, closest=1e-15):
    """Concentration grid on (nu_min, nu_top), refined geometrically to nu_top (1 - closest) (helper for branches)."""
    lin = np.linspace(nu_min, nu_top, n // 2, endpoint=False)
    geo = nu_top - np.geomspace(nu_top - nu_min, closest * nu_top, n // 2)
    g = np.unique(np.concatenate([lin, geo]))
    return g[g < nu_top]


def _roots(fun, grid):
    """All sign-change roots of a vectorized scalar function on a grid, refined by brentq."""
    v = fun(grid)
    s = np.sign(v)
    idx = np.flatnonzero((s[:-1] * s[1:] < 0) & np.isfinite(v[:-1]) & np.isfinite(v[1:]))
    out = [brentq(lambda x: float(fun(np.array([x]))[0]), grid[i], grid[i + 1], xtol=1e-14, rtol=1e-13)
           for i in idx]
    out += [float(grid[i]) for i in np.flatnonzero(v == 0)]
    return np.array(sorted(out))


def collisional_extrema(e, nu_s, nu_m=NU_M, g0="thesis"):
    """Local minimum and maximum of R(nu) = f2/(f1 f6^(1/2)) on (0, nu_s) (Fig. 5.14): dict nu_min, R_min, nu_max, R_max."""
    grid = np.linspace(2e-3, nu_s * (1 - 1e-6), 20001)
    r = stress_ratio_collisional(grid, e, nu_s, nu_m, g0)
    d = np.diff(r)
    turn = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])) + 1
    mins = [i for i in turn if d[i - 1] < 0 < d[i]]
    maxs = [i for i in turn if d[i - 1] > 0 > d[i]]
    out = {}
    from scipy.optimize import minimize_scalar
    if mins:
        i = mins[0]
        res = minimize_scalar(lambda x: float(stress_ratio_collisional(np.array([x]), e, nu_s, nu_m, g0)[0]),
                              bounds=(grid[i - 1], grid[i + 1]), method="bounded", options={"xatol": 1e-10})
        out.update(nu_min=float(res.x), R_min=float(res.fun))
    if maxs:
        i = maxs[0]
        # the maximum sits on the kink of L/d at the freezing point nu_f = 0.49 (5.4)
        cand = np.array([grid[i - 1], grid[i], grid[i + 1], NU_FREEZE])
        cand = cand[(cand >= grid[i - 1]) & (cand <= grid[i + 1])]
        rc = stress_ratio_collisional(cand, e, nu_s, nu_m, g0)
        j = int(np.argmax(rc))
        out.update(nu_max=float(cand[j]), R_max=float(rc[j]))
    return out


def nu_star(e, nu_s, tan_phi, nu_m=NU_M, g0="thesis"):
    """nu*: the dense root of f2/(f1 f6^(1/2)) = tan(phi) (Eq. 5.25); ValueError if none exists."""
    kin.check_e(e)
    lo = NU_FREEZE if nu_s > NU_FREEZE else 1e-3
    grid = np.concatenate([np.linspace(lo, nu_s, 2000, endpoint=False),
                           nu_s - np.geomspace(1e-4, 1e-12, 200) * nu_s])
    roots = _roots(lambda x: stress_ratio_collisional(x, e, nu_s, nu_m, g0) - tan_phi, np.unique(grid))
    if roots.size == 0:
        rmax = float(stress_ratio_collisional(np.array([lo]), e, nu_s, nu_m, g0)[0])
        raise ValueError(f"tan_phi={tan_phi!r}: no nu* in ({lo}, nu_s={nu_s}); "
                         f"the collisional stress ratio there lies in (0, {rmax:.4g}]")
    return float(roots[-1])


def stress_ratio_rlp(e, nu_s, nu_rlp, nu_m=NU_M, g0="thesis"):
    """(tau/sigma)_rlp = f2/(f1 f6^(1/2)) at nu_rlp, the collisional-regime threshold (Eq. 5.16)."""
    if not (0 < nu_rlp < nu_s):
        raise ValueError(f"nu_rlp={nu_rlp!r} outside the allowed range (0, nu_s={nu_s})")
    return float(stress_ratio_collisional(np.array([nu_rlp]), e, nu_s, nu_m, g0)[0])


def collisional_roots(ratio, e, nu_s, nu_upper=None, nu_m=NU_M, g0="thesis"):
    """All concentrations below nu_upper (default nu_s) with f2/(f1 f6^(1/2)) = tau/sigma (Eq. 5.32); up to three."""
    nu_upper = nu_s if nu_upper is None else nu_upper
    grid = nu_grid(nu_upper, 6000, 1e-4)
    return _roots(lambda x: stress_ratio_collisional(x, e, nu_s, nu_m, g0) - ratio, grid)


def nu_cs(sigma, material):
    """Critical-state concentration nu_cs = a nu_rlp/(a + sigma d/K) + nu_s/(1 + a (sigma d/K)^-1) (Eq. 5.20)."""
    m = _check_material(material)
    s = np.asarray(sigma, dtype=float) * m.d / m.K
    if np.any(s <= 0):
        raise ValueError("sigma must be > 0 in nu_cs (Eq. 5.20)")
    return m.a * m.nu_rlp / (m.a + s) + m.nu_s / (1.0 + m.a / s)


def sigma_star(material, g0="thesis"):
    """sigma* = a (nu* - nu_rlp) K / ((nu_s - nu*) d), above which tau/sigma is non-monotonic (Eq. 5.27)."""
    m = _check_material(material)
    ns = nu_star(m.e, m.nu_s, m.tan_phi, m.nu_m, g0)
    return m.a * (ns - m.nu_rlp) * m.K / ((m.nu_s - ns) * m.d)


def inertial_number(gdot, nu, sigma, d, rho_p):
    """Inertial number I = d gdot (rho_p nu / sigma)^(1/2) (Eq. 5.14)."""
    return d * np.asarray(gdot) * np.sqrt(rho_p * np.asarray(nu) / np.asarray(sigma))


def concentration_imposed(nu, gdot, material, g0="thesis"):
    """Stresses at imposed (nu, gdot): sigma, tau (5.5), f_r (5.6), tau/sigma (5.29), T (5.2); broadcasts."""
    m = _check_material(material)
    nu = np.asarray(nu, dtype=float)
    gdot = np.asarray(gdot, dtype=float)
    F = _shear_functions(nu, m, g0)
    fr = kin.f_r_shear(nu, m.rho_p * m.d ** 3 * gdot ** 2 / m.K, F["f6"], m.nu_s, m.nu_m, g0)
    col = m.rho_p * m.d ** 2 * fr * gdot ** 2
    qs = m.K / m.d * F["f0"]
    sigma = qs + col * F["f1"] * F["f6"]
    tau = qs * m.tan_phi + col * F["f2"] * np.sqrt(F["f6"])
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = tau / sigma
    T = m.d ** 2 * F["f6"] * gdot ** 2
    return dict(nu=nu, gdot=gdot, sigma=sigma, tau=tau, ratio=ratio, T=T, f_r=fr, f6=F["f6"], f0=F["f0"])


def _f_r_sigma(nu, sigma, m, F):
    """f_r of (4.61-4.62) from total sigma [Pa] (helper; NaN where sigma < sigma_qs)."""
    A = 36.0 * np.pi * F["G"] ** 2 / F["f1"] * (np.asarray(sigma) * m.d / m.K - F["f0"])
    with np.errstate(invalid="ignore"):
        Ap = np.maximum(A, 0.0)
        return np.where(A >= 0, 2.0 / (2.0 + Ap + np.sqrt(Ap ** 2 + 4.0 * Ap)), np.nan)


def pressure_imposed_branch(sigma, material, nu=None, g0="thesis"):
    """Steady states at imposed sigma [Pa], parametrised by nu in (0, nu_cs): gdot (5.31, f_r 4.61), tau (5.5b).

    Returns dict with arrays nu, gdot, tau, ratio, I (5.14), T, f_r; states with nu >= nu_cs(sigma) are dropped.
    """
    m = _check_material(material)
    sigma = float(sigma)
    if sigma <= 0:
        raise ValueError(f"sigma={sigma!r} must be > 0")
    ncs = float(nu_cs(sigma, m))
    if nu is None:
        nu = nu_grid(min(ncs, m.nu_s), 3000, 2e-3)
    nu = np.asarray(nu, dtype=float)
    nu = nu[(nu > 0) & (nu < ncs) & (nu < m.nu_s)]
    F = _shear_functions(nu, m, g0)
    fr = _f_r_sigma(nu, sigma, m, F)
    qs = m.K / m.d * F["f0"]
    with np.errstate(invalid="ignore"):
        gdot = np.sqrt((sigma - qs) / (m.rho_p * m.d ** 2 * F["f1"] * fr * F["f6"]))
    tau = qs * m.tan_phi + m.rho_p * m.d ** 2 * F["f2"] * fr * np.sqrt(F["f6"]) * gdot ** 2
    ok = np.isfinite(gdot) & (gdot > 0)
    out = dict(nu=nu, gdot=gdot, tau=tau, ratio=tau / sigma, T=m.d ** 2 * F["f6"] * gdot ** 2, f_r=fr,
               I=inertial_number(gdot, nu, sigma, m.d, m.rho_p), sigma=np.full_like(nu, sigma), nu_cs=ncs)
    return {k: (v[ok] if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def pressure_imposed(sigma, gdot, material, g0="thesis"):
    """All concentrations solving (5.5a) at imposed sigma [Pa] and gdot [1/s] (f_r from 4.61); sorted array."""
    m = _check_material(material)
    ncs = float(nu_cs(sigma, m))
    grid = nu_grid(min(ncs, m.nu_s) * (1 - 1e-12), 4000, 1e-4)

    def resid(x):
        F = _shear_functions(x, m, g0)
        fr = _f_r_sigma(x, sigma, m, F)
        return (m.K / m.d * F["f0"] + m.rho_p * m.d ** 2 * F["f1"] * fr * F["f6"] * gdot ** 2) / sigma - 1.0

    return _roots(resid, grid)


def mu_I(nu, sigma_d_over_K, material, g0="thesis"):
    """Dimensionless rheology: I (5.15b) and tau/sigma (5.15a) at (nu, sigma d/K), f_r from (4.61); NaN if nu > nu_cs."""
    m = _check_material(material)
    nu = np.asarray(nu, dtype=float)
    F = _shear_functions(nu, m, g0)
    sigma = np.asarray(sigma_d_over_K, dtype=float) * m.K / m.d
    fr = _f_r_sigma(nu, sigma, m, F)
    with np.errstate(invalid="ignore", divide="ignore"):
        I = np.sqrt(nu / (F["f1"] * F["f6"] * fr) * (1.0 - F["f0"] / np.asarray(sigma_d_over_K)))
    ratio = m.tan_phi + (F["f2"] * np.sqrt(F["f6"]) - m.tan_phi * F["f1"] * F["f6"]) * fr * I ** 2 / nu
    return dict(nu=nu, I=I, ratio=ratio, f_r=fr)


def fluidity(nu, sigma, material, g0="thesis"):
    """Viscoplastic fluidity gamma~ = gamma_1/t_m (5.13) with gamma_1, gamma_2 (5.8), t_m = d (rho_p nu/sigma)^(1/2).

    gamma_1 is complex (purely imaginary) where f2 f6^(1/2) - tan(phi) f1 f6 < 0, i.e. nu > nu* (Fig. 5.7).
    f_r from (4.61) at the imposed sigma [Pa]. Returns dict gamma1, gamma2, t_m, fluidity (complex arrays).
    """
    m = _check_material(material)
    nu = np.asarray(nu, dtype=float)
    F = _shear_functions(nu, m, g0)
    fr = _f_r_sigma(nu, sigma, m, F)
    g1sq = nu / (fr * (F["f2"] * np.sqrt(F["f6"]) - m.tan_phi * F["f1"] * F["f6"]))
    gamma1 = np.emath.sqrt(g1sq.astype(complex))
    gamma2 = np.sqrt(nu / (F["f1"] * fr * F["f6"]))
    t_m = m.d * np.sqrt(m.rho_p * nu / np.asarray(sigma, dtype=float))
    return dict(nu=nu, gamma1=gamma1, gamma2=gamma2, t_m=t_m, fluidity=gamma1 / t_m, f_r=fr)


def viscous_nucleus(tau, sigma, tan_phi):
    """Viscous nucleus Phi = (F/sigma)^(1/2), F = tau - sigma tan(phi) (Mohr-Coulomb) (Eqs. 5.11-5.12); complex below yield."""
    Fy = np.asarray(tau, dtype=float) - np.asarray(sigma, dtype=float) * tan_phi
    return np.emath.sqrt((Fy / np.asarray(sigma, dtype=float)).astype(complex))


def stress_ratio_imposed(ratio, material, nu=None, g0="thesis"):
    """Steady states at imposed tau/sigma (Eqs. 5.30-5.33), all branches.

    Returns dict:
      ``coexistence``: arrays nu, sigma [Pa], gdot [1/s] for nu_rlp < nu < nu_s from (5.30)-(5.31)
                       (states with sigma > 0 and real gdot only; may be empty);
      ``collisional_nu``: the (up to three) roots of (5.32) below nu_rlp, independent of sigma;
      ``collisional_gdot``: function sigma -> array (len(roots), len(sigma)) of gdot from (5.33), f_r (4.61).
    """
    m = _check_material(material)
    ratio = float(ratio)
    if nu is None:
        span = m.nu_s - m.nu_rlp
        cl = np.geomspace(1.0, 1e-14, 1500)
        parts = [np.linspace(m.nu_rlp, m.nu_s, 3000, endpoint=False)[1:],
                 m.nu_s - cl * span, m.nu_rlp + cl * span]
        # where R(nu) = tau/sigma the denominator of (5.30) vanishes and sigma diverges: refine around it
        for x in collisional_roots(ratio, m.e, m.nu_s, None, m.nu_m, g0):
            if m.nu_rlp < x < m.nu_s:
                parts += [x + cl * (m.nu_s - x), x - cl * (x - m.nu_rlp)]
        nu = np.concatenate(parts)
    nu = np.unique(np.asarray(nu, dtype=float))
    nu = nu[(nu > m.nu_rlp) & (nu < m.nu_s)]
    co = dict(nu=np.array([]), sigma=np.array([]), gdot=np.array([]))
    if nu.size:
        F = _shear_functions(nu, m, g0)
        R = F["f2"] / (F["f1"] * np.sqrt(F["f6"]))
        with np.errstate(divide="ignore", invalid="ignore"):
            # (5.30): f0 [1 + f1 f6 (tan_phi - r)/(f1 f6 r - f2 f6^1/2)] = sigma d/K
            sdk = F["f0"] * (1.0 + (m.tan_phi - ratio) / (ratio - R))
        sigma = sdk * m.K / m.d
        qs = m.K / m.d * F["f0"]
        fr = _f_r_sigma(nu, sigma, m, F)
        with np.errstate(invalid="ignore"):
            gdot = np.sqrt((sigma - qs) / (m.rho_p * m.d ** 2 * F["f1"] * fr * F["f6"]))     # (5.31)
        ok = np.isfinite(sigma) & (sigma > 0) & np.isfinite(gdot) & (gdot > 0)
        co = dict(nu=nu[ok], sigma=sigma[ok], gdot=gdot[ok])
    roots = collisional_roots(ratio, m.e, m.nu_s, m.nu_rlp, m.nu_m, g0)

    def collisional_gdot(sigma):
        sigma = np.atleast_1d(np.asarray(sigma, dtype=float))
        if roots.size == 0:
            return np.empty((0, sigma.size))
        F = _shear_functions(roots, m, g0)
        Fb = {k: v[:, None] for k, v in F.items()}
        fr = _f_r_sigma(roots[:, None], sigma[None, :], m, Fb)
        return np.sqrt(sigma[None, :] / (m.rho_p * m.d ** 2 * Fb["f1"] * fr * Fb["f6"]))          # (5.33)

    return dict(ratio=ratio, coexistence=co, collisional_nu=roots, collisional_gdot=collisional_gdot)


def stress_ratio_imposed_points(ratio, material, g0="thesis"):
    """Point A (minimum sigma), point B (minimum gdot) and branches a, b, c of a coexistence curve (Fig. 5.13).

    Branches as the thesis defines them, by the response to an increasing normal stress:
    a: gdot up, nu down;  b: gdot down, nu up;  c: gdot up and nu up.
    Returns dict with the curve (nu, sigma, gdot), A and B as (nu, sigma, gdot), and boolean masks.
    """
    sol = stress_ratio_imposed(ratio, material, g0=g0)["coexistence"]
    nu, s, g = sol["nu"], sol["sigma"], sol["gdot"]
    if nu.size < 3:
        raise ValueError(f"tau/sigma={ratio!r}: no coexistence-regime steady state to classify")
    iA = int(np.argmin(s))
    iB = int(np.argmin(g))
    ds, dg, dn = np.gradient(s), np.gradient(g), np.gradient(nu)
    a = (ds * dg > 0) & (ds * dn < 0)
    b = (ds * dg < 0) & (ds * dn > 0)
    c = (ds * dg > 0) & (ds * dn > 0)
    return dict(nu=nu, sigma=s, gdot=g, A=(nu[iA], s[iA], g[iA]), B=(nu[iB], s[iB], g[iB]),
                branch_a=a, branch_b=b, branch_c=c)
