"""Plain scipy.integrate.solve_bvp baseline for the Couette BVP (used by the benchmarks only).

The textbook formulation: physical unknowns (u, nu, q, M) on the full gap [0, H], the unknown constants
(sigma, tau) as solve_bvp parameters, the six conditions (6.11)-(6.14), (6.17)-(6.18), a uniform initial
guess (nu = nu_bar, linear u, q = 0, M = nu_bar y, homogeneous sigma and tau) on a uniform mesh, no
variable transform, no continuation.  Its solutions are checked by the same
:func:`theory.couette.physical_checks` as the solver's.
"""
from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.integrate import solve_bvp

from theory.couette import Kinetics, checks_pass, homogeneous, physical_checks
from theory.packing import NU_RCP
from theory.walls import Wall


def baseline(e, psi, nu_bar, H, wall, tol=1e-6, max_nodes=5000, n0=51, nu_s=NU_RCP, g0="thesis"):
    """Returns dict(status: 'converged'|'failed', passes: bool, message, checks, time)."""
    t0 = time.perf_counter()
    kin = Kinetics(e, nu_s=nu_s, g0=g0)
    w = Wall(wall, e, psi)

    def fun(y, Y, p):
        u, nu, q, M = Y
        sigma, tau = p
        k = kin(nu)
        f1, f2, f3, f4, f5, f1nu = k["f1"], k["f2"], k["f3"], k["f4"], k["f5"], k["f1nu"]
        T = sigma / f1
        L = np.maximum(1.0, k["Lstar"] * f1 * tau / (f2 * sigma))
        du = (tau / sigma) * (f1 / f2) * np.sqrt(T)
        dnu = q / np.sqrt(T) * f1 ** 2 / f4 / (sigma * f1nu * (1.0 - f5 * f1 / (f4 * f1nu)))
        dq = sigma * np.sqrt(T) * ((f1 / f2) * (tau / sigma) ** 2 - f3 / (L * f1))
        return np.vstack([du, dnu, dq, nu])

    def bc(Ya, Yb, p):
        sigma, tau = p
        ka, kb = kin(np.array([Ya[1]])), kin(np.array([Yb[1]]))
        Ta, Tb = sigma / ka["f1"], sigma / kb["f1"]
        uwa = w.slip_velocity(Ya[1:2], Ta, tau, sigma, ka["f2"], ka["g0"])[0]
        uwb = w.slip_velocity(Yb[1:2], Tb, tau, sigma, kb["f2"], kb["g0"])[0]
        qwa = w.energy_flux(Ya[1:2], Ta, tau, sigma, ka["f2"], ka["g0"])[0]
        qwb = w.energy_flux(Yb[1:2], Tb, tau, sigma, kb["f2"], kb["g0"])[0]
        return np.array([Ya[3], Yb[3] - nu_bar * H, Ya[0] - uwa, Yb[0] - (1.0 - uwb), Ya[2] - qwa, Yb[2] + qwb])

    h = homogeneous(e, nu_bar, H, nu_s=nu_s, g0=g0)
    y = np.linspace(0.0, H, n0)
    Y = np.vstack([y / H, np.full_like(y, nu_bar), np.zeros_like(y), nu_bar * y])
    out = {"status": "failed", "passes": False, "checks": {}, "message": ""}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            try:
                sol = solve_bvp(fun, bc, y, Y, p=np.array([h["sigma"], h["tau"]]), tol=tol, bc_tol=tol,
                                max_nodes=max_nodes)
            except Exception as exc:  # noqa: BLE001 - the baseline may fail in any way; record it
                out["message"] = f"{type(exc).__name__}: {exc}"
                out["time"] = time.perf_counter() - t0
                return out
    out["message"] = sol.message
    ok = sol.status == 0 and np.all(np.isfinite(sol.y)) and np.all(np.isfinite(sol.p)) and sol.p[0] > 0
    if ok and np.all((sol.y[1] > 0) & (sol.y[1] < nu_s)):
        out["status"] = "converged"
        sigma, tau = float(sol.p[0]), float(sol.p[1])

        def sampler(yy):
            Yv, dY = sol.sol(yy), sol.sol(yy, 1)
            nu = np.clip(Yv[1], 1e-12, nu_s * (1 - 1e-12))
            k = kin(nu)
            return dict(nu=Yv[1], dnu=dY[1], u=Yv[0], du=dY[0], q=Yv[2], dq=dY[2], M=Yv[3], dM=dY[3],
                        T=sigma / k["f1"], k=k)

        try:
            xs = sol.x
            yi = (xs[:-1, None] + np.array([0.25, 0.5, 0.75])[None, :] * np.diff(xs)[:, None]).ravel()
            c = physical_checks(sampler, xs, yi, sigma, tau, w, nu_bar, H)
            out["checks"] = c
            out["failed_checks"] = checks_pass(c, nu_s)
            out["passes"] = not out["failed_checks"]
            out["sigma"], out["tau"] = sigma, tau
            out["u_w"] = float(sol.y[0, 0])
            out["nu_max"] = float(np.max(sol.y[1]))
        except Exception as exc:  # noqa: BLE001
            out["failed_checks"] = [f"check raised {exc!r}"]
    out["time"] = time.perf_counter() - t0
    return out
