"""Self-checks of Couette solutions (thesis Ch. 6.1): the physical equations (6.7)-(6.10) and conditions
(6.11)-(6.18) with the solution substituted back, mass, symmetry; used by :mod:`theory.couette` and by the
plain-``solve_bvp`` baseline of the benchmarks alike.
"""
from __future__ import annotations

import numpy as np
from theory.walls import Wall

#: acceptance thresholds of the self-checks (relative)
CHECK_LIMITS = {"ode_residual": 1e-6, "bc_residual": 1e-6, "symmetry_error": 1e-6, "mass_error": 1e-8}


def physical_checks(sampler, y, y_interior, sigma, tau, wall: Wall, nu_bar, H) -> dict:
    """Self-checks of a Couette solution given as a ``sampler(y)`` -> dict(nu, dnu, u, du, q, dq, M, dM, T, k).

    * ``ode_residual``: max over the nodes ``y`` and the interior points ``y_interior`` of
      |lhs - rhs| / max|rhs| for each physical equation (6.7)-(6.10), with (6.8) in its printed form
      (relative to a floor scale: 1/H for u', nu_bar/H for nu', the local production scale for q', nu_bar
      for M');
    * ``bc_residual``: the six conditions (6.11)-(6.14), (6.17)-(6.18), each wall with its own nu and T;
    * ``mass_error``: |int_0^H nu dy / (nu_bar H) - 1| by 5-point Gauss-Legendre on every interval;
    * ``symmetry_error``: max deviation from nu(y) = nu(H-y), T(y) = T(H-y), u(y) + u(H-y) = 1,
      q(y) = -q(H-y) on 201 points.
    Used for :func:`solve` and for the plain-``solve_bvp`` baseline of the benchmarks alike.
    """
    y, y_interior = np.asarray(y, float), np.asarray(y_interior, float)
    gx, gw = np.polynomial.legendre.leggauss(5)
    a_, b_ = y[:-1], y[1:]
    yg = (0.5 * (b_ - a_)[:, None] * gx[None, :] + 0.5 * (a_ + b_)[:, None]).ravel()
    wg = (0.5 * (b_ - a_)[:, None] * gw[None, :]).ravel()
    ys = np.linspace(0.0, H, 201)
    # one evaluation of the solution and the kinetic functions at every point the checks need
    parts = [y_interior, y, yg, ys, H - ys]
    cuts = np.cumsum([0] + [q.size for q in parts])
    allv = sampler(np.concatenate(parts))
    n = cuts[-1]
    dd = _take(allv, 0, cuts[2], n)  # interior points and nodes
    d, G = _take(allv, cuts[1], cuts[2], n), _take(allv, cuts[2], cuts[3], n)  # nodes; Gauss points
    A, B = _take(allv, cuts[3], cuts[4], n), _take(allv, cuts[4], cuts[5], n)  # mirror pairs
    k = dd["k"]
    T = dd["T"]
    f1, f2, f3, f4, f5, f1nu = k["f1"], k["f2"], k["f3"], k["f4"], k["f5"], k["f1nu"]
    L = np.maximum(1.0, k["Lstar"] * f1 * tau / (f2 * sigma))  # (6.6)
    rhs_u = (tau / sigma) * (f1 / f2) * np.sqrt(T)  # (6.7)
    rhs_nu = dd["q"] / np.sqrt(T) * f1 ** 2 / f4 / (sigma * f1nu * (1.0 - f5 * f1 / (f4 * f1nu)))  # (6.8) printed
    rhs_q = sigma * np.sqrt(T) * ((f1 / f2) * (tau / sigma) ** 2 - f3 / (L * f1))  # (6.9)
    rhs_M = dd["nu"]  # (6.10)
    prod_scale = float(np.max(sigma * np.sqrt(T) * (f1 / f2) * (tau / sigma) ** 2))

    def rel(lhs, rhs, floor):
        return float(np.max(np.abs(lhs - rhs)) / max(np.max(np.abs(rhs)), floor))

    res = {"u": rel(dd["du"], rhs_u, 1.0 / H), "nu": rel(dd["dnu"], rhs_nu, nu_bar / H),
           "q": rel(dd["dq"], rhs_q, prod_scale), "M": rel(dd["dM"], rhs_M, nu_bar)}
    k = d["k"]
    T0, TH = d["T"][:1], d["T"][-1:]
    uw0 = float(wall.slip_velocity(d["nu"][:1], T0, tau, sigma, k["f2"][:1], k["g0"][:1])[0])
    uwH = float(wall.slip_velocity(d["nu"][-1:], TH, tau, sigma, k["f2"][-1:], k["g0"][-1:])[0])
    qw0 = float(wall.energy_flux(d["nu"][:1], T0, tau, sigma, k["f2"][:1], k["g0"][:1])[0])
    qwH = float(wall.energy_flux(d["nu"][-1:], TH, tau, sigma, k["f2"][-1:], k["g0"][-1:])[0])
    qscale = max(float(np.max(np.abs(d["q"]))), abs(tau * uw0),
                 wall.dissipation_coefficient * sigma * float(np.sqrt(T0[0])), prod_scale * H * 1e-3)
    bcres = {"M0": abs(d["M"][0]) / (nu_bar * H), "MH": abs(d["M"][-1] - nu_bar * H) / (nu_bar * H),
             "u0": abs(d["u"][0] - uw0), "uH": abs(d["u"][-1] - (1.0 - uwH)),
             "q0": abs(d["q"][0] - qw0) / qscale, "qH": abs(d["q"][-1] + qwH) / qscale}
    mass = float(np.sum(wg * G["nu"]))
    symm = max(np.max(np.abs(A["nu"] - B["nu"])) / np.max(A["nu"]),
               np.max(np.abs(A["T"] - B["T"])) / np.max(A["T"]),
               np.max(np.abs(A["u"] + B["u"] - 1.0)),
               np.max(np.abs(A["q"] + B["q"])) / qscale)
    return {"ode_residual": max(res.values()), "ode_residual_by_eq": res,
            "bc_residual": max(bcres.values()), "bc_residual_by_condition": bcres,
            "mass_error": abs(mass / (nu_bar * H) - 1.0), "symmetry_error": float(symm),
            "nu_min": float(min(np.min(dd["nu"]), np.min(A["nu"]))),
            "nu_max": float(max(np.max(dd["nu"]), np.max(A["nu"]))),
            "T_min": float(min(np.min(dd["T"]), np.min(A["T"])))}


def _take(d: dict, i0: int, i1: int, n: int) -> dict:
    """The entries of a sampler dict of n points (and of its kinetic-function dict ``k``) for points i0:i1."""
    out = {}
    for key, v in d.items():
        if isinstance(v, dict):
            out[key] = _take(v, i0, i1, n)
        elif np.ndim(v) == 1 and np.size(v) == n:
            out[key] = v[i0:i1]
        else:
            out[key] = v
    return out


def checks_pass(c: dict, nu_s: float) -> list:
    """Names (with values) of the self-checks in ``c`` that fail the acceptance limits (empty = pass)."""
    bad = [f"{k} = {c[k]:.3g} > {lim:g}" for k, lim in CHECK_LIMITS.items() if not c.get(k, np.inf) <= lim]
    if not (c.get("nu_min", -1) > 0 and c.get("nu_max", np.inf) < nu_s):
        bad.append("concentration left (0, nu_s)")
    if not c.get("T_min", -1) > 0:
        bad.append("temperature not positive")
    return bad

