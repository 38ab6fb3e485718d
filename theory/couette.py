"""Couette flow of frictionless, hard, inelastic spheres between bumpy walls (thesis Ch. 6.1).

Boundary-value problem
----------------------
Collisional part only, f_r = 1, lengths in d, densities in rho_p, velocities in V (top wall speed 1).
Constitutive relations (6.2)-(6.6)::

    sigma = f1 T,   tau = f2 T^(1/2) u',   Gamma = f3 T^(3/2) / L,   q = -(f4 T^(1/2) T' + f5 T^(3/2) nu'),
    L = max(1, L* f1 tau / (f2 sigma))                                                   (6.6)

and the steady balances sigma = const, tau = const, tau u' = q' + Gamma give the ODEs (6.7)-(6.10)::

    u'  = (tau/sigma) (f1/f2) T^(1/2)                                                     (6.7)
    nu' = q / (T^(3/2) D),   D = f4 f1,nu / f1 - f5     (the printed (6.8), rearranged)     (6.8)
    q'  = sigma T^(1/2) [ (f1/f2) (tau/sigma)^2 - f3 / (L f1) ]                            (6.9)
    M'  = nu                                                                              (6.10)

with T = sigma / f1(nu), f1,nu = 1 + 2(1+e) nu (2 g0 + nu g0') and q the fluctuation-energy flux.
Unknown constants sigma, tau; six conditions (6.11)-(6.14), (6.17)-(6.18)::

    M(0) = 0,  M(H) = nu_bar H,  u(0) = u_w(bottom),  u(H) = 1 - u_w(top),  q(0) = q_w(bottom),  q(H) = -q_w(top)

where each wall's u_w, q_w (see :mod:`theory.walls`) use that wall's own nu and T.

How it is solved (the reformulation is exact, not an approximation)
--------------------------------------------------------------------
* Scale invariance.  With T = sigma theta(nu), theta = 1/f1, and the scaled flux Q = q / sigma^(3/2), the
  (nu, Q, M) system and every wall condition depend on sigma and tau only through the stress ratio
  r = tau/sigma; u scales with sigma^(1/2).  So the BVP is solved for (nu, Q, M, U) with the single
  unknown parameter log r, where U' = r f1^(1/2)/f2 and u = sigma^(1/2) U; afterwards sigma follows in closed
  form from the velocity condition at mid-gap (u(H/2) = 1/2), and tau = r sigma.
* Concentration as a logit: z = log(nu / (nu_s - nu)), so every iterate has 0 < nu < nu_s.
* Symmetry: the equations are invariant under y -> H - y with (nu, u, q, M) -> (nu, 1-u, -q, nu_bar H - M);
  by default the problem is solved on the half gap [0, H/2] with Q(H/2) = 0, M(H/2) = nu_bar H/2 and then
  mirrored (``symmetric=False`` solves the full gap with all six conditions instead; used by the tests to
  show that the unconstrained solution is symmetric).
* Initial guess and continuation: the homogeneous simple-shear solution (nu = nu_bar, linear u,
  q = 0) is the exact solution for neutral walls and the initial guess of a direct solve.  If that fails,
  the solution is continued in e from nearly elastic spheres (e = 0.99, where the direct solve is easy)
  down to the requested e (adaptive steps, secant predictor); as a last resort a homotopy parameter
  lambda scales the wall terms (u_w -> lambda u_w, q_w -> lambda q_w) from neutral walls (lambda = 0) to
  the requested ones.  Slip velocity, wall and core concentrations are recorded along the paths; if a path
  cannot be continued the reason is reported in physical terms (perfect slip u_w -> 1/2, dense core ->
  nu_s, ...).  Perfect slip: a solution, or a continuation path, whose bulk velocity difference
  1 - 2 u_w falls below ``min_bulk_shear`` (default 1 % of the wall speed) is refused -- the walls no longer
  shear the flow, which the thesis's DEM shows to end in the homogeneous cooling state (Fig. 6.3a).
* Non-smooth right-hand side: g0 of (4.28)-(4.29) is only C^1 at nu = nu_m and L of (6.6) has a max, so
  the RHS has derivative jumps there; the final solves put mesh nodes exactly at these heights (located
  on the current solution) and tighten the tolerance in stages, so the collocation keeps its order.
* Collocation: scipy.integrate.solve_bvp (4th-order Lobatto IIIA collocation, adaptive mesh).

Every result carries its own checks (ODE residual of the physical equations (6.7)-(6.10) when the solution
is substituted back, condition residuals with each wall's own values, mass error, symmetry error, a
mesh-refinement error estimate, iterations and wall time).  A result is ``converged`` only if those
checks pass; otherwise ``message`` says why and no profile arrays are returned.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_bvp
from scipy.special import expit

from theory.walls import SQRT_PI_2, WALL_MODELS, Wall

NU_S_DEFAULT = 0.636
#: continuation settings (start of the e-path, first relative step, path tolerance)
_TUNE = {"e_start": 0.99, "step0": 0.5, "tol_path": 1e-4, "path_nodes": 500, "n0": 61, "tabulate": True,
         "direct_nodes": 300}
ZCLIP = 30.0  # |logit| bound: nu_s (1 - 1e-13) at most
#: acceptance thresholds of the self-checks (relative)
CHECK_LIMITS = {"ode_residual": 1e-6, "bc_residual": 1e-6, "symmetry_error": 1e-6, "mass_error": 1e-8}


# ----------------------------------------------------------------------------------------------------
# kinetic functions
# ----------------------------------------------------------------------------------------------------
class Kinetics:
    """The kinetic functions needed by the BVP at fixed e, from :mod:`theory.kinetic`."""

    def __init__(self, e: float, nu_s: float = NU_S_DEFAULT, nu_m: float = 0.4, g0: str = "thesis"):
        from theory import kinetic

        self._k = kinetic
        self.e, self.nu_s, self.nu_m, self.g0 = float(e), float(nu_s), float(nu_m), g0

    def __call__(self, nu):
        """dict with g0, dg0, f1..f5, f1nu (d f1/d nu), Lstar (4.53) at the concentrations ``nu``."""
        nu = np.asarray(nu, float)
        d = self._k.functions(nu, self.e, nu_s=self.nu_s, nu_m=self.nu_m, g0=self.g0)
        d["f1nu"] = d["df1"]  # 1 + 2(1+e) nu (2 g0 + nu g0')
        d["Lstar"] = self._lstar(nu, d)
        return d

    def _lstar(self, nu, d):
        """L* (4.53) = (f2/f3)^(1/2) [bracket]^(3/2), reusing f2, f3 already computed."""
        k = self._k
        if hasattr(k, "_L_bracket"):
            B = k._L_bracket(nu, self.e, self.nu_m)
            with np.errstate(divide="ignore"):
                return np.sqrt(d["f2"] / d["f3"]) * np.abs(B) ** 1.5 * np.sign(B)
        return np.asarray(k.L_star(nu, self.e, nu_s=self.nu_s, nu_m=self.nu_m, g0=self.g0), float)


# ----------------------------------------------------------------------------------------------------
# result object
# ----------------------------------------------------------------------------------------------------
@dataclass
class CouetteSolution:
    """Outcome of :func:`solve`.  Profile arrays are ``None`` unless ``converged``."""

    converged: bool
    message: str
    parameters: dict
    y: np.ndarray | None = None
    nu: np.ndarray | None = None
    u: np.ndarray | None = None
    T: np.ndarray | None = None
    q: np.ndarray | None = None
    du_dy: np.ndarray | None = None
    sigma: float = float("nan")
    tau: float = float("nan")
    u_w: float = float("nan")  # slip velocity (same at both walls by symmetry)
    u_slip_bottom: float = float("nan")
    u_slip_top: float = float("nan")
    nu_0: float = float("nan")
    T_0: float = float("nan")
    checks: dict = field(default_factory=dict)
    iterations: int = 0
    wall_time: float = 0.0
    path: list = field(default_factory=list)
    _sampler: Any = field(default=None, repr=False)
    _sol: Any = field(default=None, repr=False)  # the raw scipy solution of the scaled problem

    def __bool__(self):  # pragma: no cover - convenience
        return self.converged

    def sample(self, y):
        """Evaluate nu, u, T, q, du_dy at arbitrary heights ``y`` (from the collocation interpolant)."""
        if self._sampler is None:
            raise ValueError(f"no solution to sample: {self.message}")
        s = self._sampler(np.asarray(y, float))
        return {k: s[k] for k in ("nu", "u", "T", "q", "du_dy")}

    def to_profile(self):
        """This solution as a :class:`theory.profiles.Profile` (raises if not converged)."""
        from theory.profiles import Profile

        if not self.converged:
            raise ValueError(f"refusing to make a profile of a non-converged solution: {self.message}")
        fields = {"y": self.y, "nu": self.nu, "u": self.u, "T": self.T, "q": self.q, "du_dy": self.du_dy,
                  "sigma_yy": np.full_like(self.y, self.sigma), "sigma_xy": np.full_like(self.y, self.tau)}
        scalars = {"sigma": self.sigma, "tau": self.tau, "stress_ratio": self.tau / self.sigma,
                   "u_slip": self.u_w, "u_slip_bottom": self.u_slip_bottom, "u_slip_top": self.u_slip_top,
                   "nu_0": self.nu_0, "T_0": self.T_0, "iterations": self.iterations, "wall_time": self.wall_time}
        scalars.update({f"check_{k}": v for k, v in self.checks.items()})
        scalars["checks"] = dict(self.checks)
        attrs = {"model": "kinetic theory Couette BVP (thesis 6.1)", "wall": self.parameters["wall"],
                 "parameters": dict(self.parameters), "converged": bool(self.converged), "message": self.message}
        prov = {"generator": "theory.couette.solve", "parameters": dict(self.parameters)}
        return Profile(source="theory", fields=fields, scalars=scalars, attrs=attrs, provenance=prov)

    def write(self, path):
        """Write as a theory profile via :func:`theory.profiles.write_profile` (only if converged)."""
        from theory.profiles import write_profile

        return write_profile(path, self.to_profile())


# ----------------------------------------------------------------------------------------------------
# input validation
# ----------------------------------------------------------------------------------------------------
def _validate(e, psi, nu_bar, H, wall, nu_s, tol):
    ranges = {"e": "(0, 1]", "psi": "(0, pi/2)", "nu_bar": f"(0, nu_s) = (0, {nu_s})", "H": "(0, inf)",
              "nu_s": "(0, 0.636]"}

    def num(name, v):
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a real number in {ranges[name]}, got {v!r}") from None
        if not np.isfinite(v):
            raise ValueError(f"{name} must be a finite number in {ranges[name]}, got {v!r}")
        return v

    e, psi, nu_bar, H, nu_s = (num(n, v) for n, v in
                               (("e", e), ("psi", psi), ("nu_bar", nu_bar), ("H", H), ("nu_s", nu_s)))
    if not 0.0 < e <= 1.0:
        raise ValueError(f"e (coefficient of restitution) must lie in (0, 1], got {e}")
    if not 0.0 < psi < np.pi / 2:
        raise ValueError(f"psi (bumpiness angle, rad) must lie in (0, pi/2), got {psi}")
    if not 0.0 < nu_s <= 0.636:
        raise ValueError(f"nu_s must lie in (0, 0.636] (the correlation length (4.53) diverges at nu_rcp = 0.636), "
                         f"got {nu_s}")
    if not 0.0 < nu_bar < nu_s:
        raise ValueError(f"nu_bar (mean concentration) must lie in (0, nu_s) = (0, {nu_s}), got {nu_bar}")
    if not H > 0.0:
        raise ValueError(f"H (gap) must be > 0, i.e. in (0, inf), got {H}")
    if wall not in WALL_MODELS:
        raise ValueError(f"wall must be one of {WALL_MODELS}, got {wall!r}")
    if not 0.0 < float(tol) < 1e-2:
        raise ValueError(f"tol must lie in (0, 1e-2), got {tol}")
    return e, psi, nu_bar, H, nu_s


# ----------------------------------------------------------------------------------------------------
# the scaled problem
# ----------------------------------------------------------------------------------------------------
class _Problem:
    """Scaled BVP in (z, Q, M, U; log r) on [0, H/2] (symmetric) or [0, H] (full)."""

    def __init__(self, kin: Kinetics, wall: Wall, nu_bar: float, H: float, symmetric: bool):
        self.kin, self.wall, self.nu_bar, self.H, self.sym = kin, wall, nu_bar, H, symmetric
        self.nu_s = kin.nu_s
        self.b = H / 2 if symmetric else H
        self.Dw = wall.dissipation_coefficient
        self.nfev = 0
        self.njev = 0
        self.table = None

    def tabulate(self, n=8001, zlim=14.0):
        """Switch to a tabulated RHS: the nu-only factors on a uniform grid in z = logit(nu/nu_s), linearly
        interpolated (relative error ~1e-6).  Used only to find the solution quickly (direct solve and
        continuation); every final solve, check and error estimate uses the exact kinetic functions."""
        zg = np.linspace(-zlim, zlim, n)
        nu = self.nu_s * expit(zg)
        k = self.kin(nu)
        f1, f2, f3 = k["f1"], k["f2"], k["f3"]
        sf1 = np.sqrt(f1)
        D = k["f4"] * k["f1nu"] / f1 - k["f5"]
        cols = [f1 * sf1 / D, sf1 / f2, f3 / (f1 * sf1), k["Lstar"] * f1 / f2, f1]
        if not all(np.all(np.isfinite(c)) and np.all(c > 0) for c in cols[:2] + cols[3:]) or not np.all(
                np.isfinite(cols[2]) & (cols[2] >= 0)):
            return self  # not tabulable (e.g. D <= 0 somewhere): stay exact
        with np.errstate(divide="ignore"):
            logs = [np.log(c) for c in cols]
        S = self.wall.slip_coefficient(nu, f2, k["g0"])
        self.table = (zg, logs, S)
        return self

    def _interp(self, z):
        zg, logs, S = self.table
        return [np.exp(np.interp(z, zg, c)) for c in logs], np.interp(z, zg, S)

    def _tab_ok(self, z):
        return self.table is not None and np.all(np.abs(z) <= self.table[0][-1])

    # -- variables
    def nu_of(self, z):
        return self.nu_s * expit(np.clip(z, -ZCLIP, ZCLIP))

    def z_of(self, nu):
        return np.log(nu / (self.nu_s - nu))

    # -- right-hand side
    def _heavy(self, nu, r):
        """nu-only factors of the RHS: A = f1^1.5/D, B1 = f1^0.5/f2, B2 = f3/f1^1.5, X = L* f1/f2."""
        if self.table is not None:
            z = np.log(nu / (self.nu_s - nu))
            if self._tab_ok(z):
                (A, B1, B2, X, _), _ = self._interp(z)
                return A, B1, B2, X
        k = self.kin(nu)
        f1, f2, f3 = k["f1"], k["f2"], k["f3"]
        sf1 = np.sqrt(f1)
        D = k["f4"] * k["f1nu"] / f1 - k["f5"]
        return f1 * sf1 / D, sf1 / f2, f3 / (f1 * sf1), k["Lstar"] * f1 / f2

    def _split(self, Y, p):
        z = np.clip(Y[0], -ZCLIP, ZCLIP)
        s = expit(z)
        return z, s, self.nu_s * s, float(np.exp(p[0]))

    def fun(self, y, Y, p):
        self.nfev += 1
        z, s, nu, r = self._split(Y, p)
        A, B1, B2, X = self._heavy(nu, r)
        L = np.maximum(1.0, X * r)
        nz = self.nu_s * s * (1.0 - s)
        return np.vstack([Y[1] * A / nz, B1 * r * r - B2 / L, nu, r * B1])

    def fun_jac(self, y, Y, p):
        """Jacobian: analytic in Q, r and the logit; d/dnu of the kinetic factors by a forward difference."""
        self.njev += 1
        z, s, nu, r = self._split(Y, p)
        dn = 1e-7 * np.minimum(nu, self.nu_s - nu)
        m = y.size
        HH = self._heavy(np.concatenate([nu, nu + dn]), r)  # one kinetic call for value and difference
        A, B1, B2, X = (h[:m] for h in HH)
        A2, B12, B22, X2 = (h[m:] for h in HH)
        An, B1n, B2n, Xn = (A2 - A) / dn, (B12 - B1) / dn, (B22 - B2) / dn, (X2 - X) / dn
        on = X * r > 1.0
        L = np.where(on, X * r, 1.0)
        nz = self.nu_s * s * (1.0 - s)
        Q = Y[1]
        J = np.zeros((4, 4, m))
        J[0, 0] = Q * (An - A * (1.0 - 2.0 * s) / nz)
        J[0, 1] = A / nz
        J[1, 0] = nz * (B1n * r * r - B2n / L + np.where(on, B2 / L ** 2 * r * Xn, 0.0))
        J[2, 0] = nz
        J[3, 0] = r * B1n * nz
        Jp = np.zeros((4, 1, m))
        Jp[1, 0] = 2.0 * B1 * r * r + np.where(on, B2 / L, 0.0)
        Jp[3, 0] = r * B1
        return J, Jp

    def wall_terms(self, z, r, lam):
        """(Q_w, U_w) at walls of concentration nu(z): scaled q_w / sigma^1.5 and u_w / sigma^0.5 (arrays)."""
        nu = np.atleast_1d(self.nu_of(z))
        zz = np.atleast_1d(np.clip(z, -ZCLIP, ZCLIP))
        if self.table is not None and self._tab_ok(zz):
            (_, _, _, _, f1), S0 = self._interp(zz)
            S, th = lam * S0, 1.0 / np.sqrt(f1)
        else:
            k = self.kin(nu)
            S = lam * self.wall.slip_coefficient(nu, k["f2"], k["g0"])
            th = 1.0 / np.sqrt(k["f1"])  # theta_0^(1/2) = T_0^(1/2) / sigma^(1/2)
        Qw, Uw = th * (r * r * S - lam * self.Dw), S * r * th
        if np.ndim(z) == 0 or np.size(z) == 1:
            return Qw[0], Uw[0]
        return Qw, Uw

    def bc(self, Ya, Yb, p, lam):
        r = np.exp(p[0])
        Qw0, Uw0 = self.wall_terms(Ya[0], r, lam)
        if self.sym:
            return np.array([Ya[2], Ya[1] - Qw0, Ya[3] - Uw0, Yb[1], Yb[2] - self.nu_bar * self.b])
        QwH, _ = self.wall_terms(Yb[0], r, lam)
        return np.array([Ya[2], Ya[1] - Qw0, Ya[3] - Uw0, Yb[1] + QwH, Yb[2] - self.nu_bar * self.H])

    def bc_jac(self, Ya, Yb, p, lam):
        """Jacobian of :meth:`bc`: exact in the linear entries, forward differences for the wall terms."""
        r = np.exp(p[0])
        n = Ya.size
        Ja, Jb, Jp = np.zeros((n + 1, n)), np.zeros((n + 1, n)), np.zeros((n + 1, 1))

        def wall_derivs(z):
            hz = 1e-7 * max(1.0, abs(float(z)))
            QQ, UU = self.wall_terms(np.array([z, z + hz]), r, lam)
            Qw, Uw, Qz, Uz = QQ[0], UU[0], QQ[1], UU[1]
            # r-dependence is explicit: Qw = th (r^2 S - lam Dw), Uw = S r th  ->  d/dlog r
            _, Ur = Uw, Uw
            th_S = Uw / r if r > 0 else 0.0  # = S th
            return (Qz - Qw) / hz, (Uz - Uw) / hz, 2.0 * r * r * th_S, Ur

        dQz, dUz, dQr, dUr = wall_derivs(Ya[0])
        Ja[0, 2] = 1.0
        Ja[1, 1], Ja[1, 0], Jp[1, 0] = 1.0, -dQz, -dQr
        Ja[2, 3], Ja[2, 0], Jp[2, 0] = 1.0, -dUz, -dUr
        if self.sym:
            Jb[3, 1] = 1.0
            Jb[4, 2] = 1.0
        else:
            dQzH, _, dQrH, _ = wall_derivs(Yb[0])
            Jb[3, 1], Jb[3, 0], Jp[3, 0] = 1.0, dQzH, dQrH
            Jb[4, 2] = 1.0
        return Ja, Jb, Jp

    # -- homogeneous solution (exact for neutral walls)
    def homogeneous(self):
        k = self.kin(np.array([self.nu_bar]))
        f1, f2, f3, Ls = k["f1"][0], k["f2"][0], k["f3"][0], k["Lstar"][0]
        L = max(1.0, (Ls * Ls * f3 / f2) ** (1.0 / 3.0)) if f3 > 0 else 1.0
        r = np.sqrt(f2 * f3 / L) / f1
        return dict(nu=self.nu_bar, r=r, L=L, f1=f1, f2=f2, f3=f3)

    def initial_mesh(self, n=None):
        n = _TUNE["n0"] if n is None else n
        x = np.linspace(0.0, 1.0, n)
        kap = 3.0
        if self.sym:
            x = np.sinh(kap * x) / np.sinh(kap)
        else:  # cluster at both walls
            x = 0.5 * (1.0 + np.tanh(kap * (2 * x - 1)) / np.tanh(kap))
        return self.b * x

    def guess(self, ymesh, lam):
        h = self.homogeneous()
        r = h["r"]
        z0 = self.z_of(self.nu_bar)
        Qw0, Uw0 = self.wall_terms(np.array([z0]), r, lam)
        Y = np.empty((4, ymesh.size))
        Y[0] = z0
        if self.sym:
            Y[1] = Qw0 * (1.0 - ymesh / self.b)
        else:
            Y[1] = Qw0 * (1.0 - 2.0 * ymesh / self.H)
        Y[2] = self.nu_bar * ymesh
        Y[3] = Uw0 + r * np.sqrt(h["f1"]) / h["f2"] * ymesh
        return Y, np.array([np.log(r)])

    # -- physical reconstruction
    def sigma_of(self, sol):
        r = np.exp(sol.p[0])
        if self.sym:
            Ub = sol.y[3, -1]
            return (0.5 / Ub) ** 2
        _, UwH = self.wall_terms(sol.y[0, -1:], r, 1.0)
        return (1.0 / (sol.y[3, -1] + UwH)) ** 2

    def slip_fraction(self, sol, lam):
        """u_w (bottom) of the solution at homotopy level lam."""
        r = np.exp(sol.p[0])
        _, Uw0 = self.wall_terms(sol.y[0, :1], r, lam)
        return Uw0 * np.sqrt(self.sigma_of(sol))


# ----------------------------------------------------------------------------------------------------
# solve
# ----------------------------------------------------------------------------------------------------
def _bvp(prob, ymesh, Y, p, lam, tol, max_nodes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            try:
                sol = solve_bvp(prob.fun, lambda a, b, pp: prob.bc(a, b, pp, lam), ymesh, Y, p=p, tol=tol,
                                max_nodes=max_nodes, bc_tol=tol, fun_jac=prob.fun_jac,
                                bc_jac=lambda a, b, pp: prob.bc_jac(a, b, pp, lam))
            except (ValueError, np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError) as exc:
                return None, f"solve_bvp raised {type(exc).__name__}: {exc}"
    ok = sol.status == 0 and np.all(np.isfinite(sol.y)) and np.all(np.isfinite(sol.p))
    return (sol if ok else None), sol.message


def _kinks(prob, sol):
    """Heights where the RHS has a derivative jump: nu = nu_m (g0 of (4.29) is only C^1) and
    L* f1 r / f2 = 1 (the max of (6.6)); located on the current solution by root bracketing + brentq."""
    from scipy.optimize import brentq

    r = float(np.exp(sol.p[0]))
    nu_m = prob.kin.nu_m

    def g_num(x):
        return prob.nu_of(sol.sol(np.atleast_1d(x))[0]) - nu_m

    def g_L(x):
        nu = prob.nu_of(sol.sol(np.atleast_1d(x))[0])
        k = prob.kin(nu)
        return k["Lstar"] * k["f1"] * r / k["f2"] - 1.0

    xf = np.linspace(0.0, prob.b, 801)
    out = []
    funcs = [g_L] if prob.kin.g0 not in ("thesis", "vescovi") else [g_num, g_L]
    for g in funcs:
        v = g(xf)
        idx = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
        for i in idx[:4]:
            try:
                out.append(brentq(lambda t: float(g(t)[0]), xf[i], xf[i + 1], xtol=1e-14 * prob.b, rtol=1e-14))
            except (ValueError, RuntimeError):
                pass
    return np.array(out)


def _with_kinks(prob, sol, x):
    """Mesh ``x`` with nodes added exactly at the kink heights of the current solution."""
    try:
        k = _kinks(prob, sol)
    except (ValueError, FloatingPointError):
        return x
    if k.size == 0:
        return x
    tol = 1e-12 * prob.b
    k = k[(k > tol) & (k < prob.b - tol)]
    keep = np.ones(x.size, bool)
    for kk in k:  # move the nearest interior node onto the kink if it is very close, else insert
        d = np.abs(x - kk)
        j = int(np.argmin(d))
        if d[j] < 1e-3 * prob.b / x.size and 0 < j < x.size - 1:
            keep[j] = False
    return np.unique(np.concatenate([x[keep], k]))


def _remesh(prob, sol, n=80):
    """A fresh mesh of n nodes equidistributing the arc length of the normalised solution components."""
    xf = np.linspace(0.0, prob.b, 1201)
    Yv, dY = sol.sol(xf), sol.sol(xf, 1)
    rng = np.ptp(Yv, axis=1)
    rng = np.where(rng > 1e-12 * (1.0 + np.max(np.abs(Yv), axis=1)), rng, 1.0)
    m = np.sqrt(1.0 + np.sum((prob.b * dY / rng[:, None]) ** 2, axis=0))
    c = np.concatenate([[0.0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(xf))])
    xn = np.interp(np.linspace(0.0, c[-1], n), c, xf)
    xn[0], xn[-1] = 0.0, prob.b
    return xn


def _path_point(prob, sol, lam, label):
    nu = prob.nu_of(sol.y[0])
    return {"path": label, "e": float(prob.wall.e), "H": float(prob.H), "lam": float(lam),
            "u_w": float(prob.slip_fraction(sol, lam)),
            "nu_0": float(nu[0]), "nu_max": float(nu.max()), "nu_min": float(nu.min()),
            "stress_ratio": float(np.exp(sol.p[0]))}


def _march(problem_at, t0, t1, sol0, tol_path, max_nodes, label, step0, max_steps=120, budget=None,
           stop=None, stretch=False):
    """Natural-parameter continuation t0 -> t1 with secant predictor and adaptive steps.

    ``problem_at(t)`` -> (problem, lambda).  Returns (sol at t1 or None, path, last solver message, solves).
    ``stretch``: the parameter changes the interval length (the gap); the previous solution is stretched
    onto the new interval (M and U, which grow with the interval, are scaled with it) and no secant
    predictor is used.
    """
    prob0, lam0 = problem_at(t0)
    path = [_path_point(prob0, sol0, lam0, label)]
    prev, cur = None, (t0, sol0)
    span = t1 - t0
    step, it, last_msg = step0 * abs(span), 0, ""
    t_start = time.perf_counter()
    while (cur[0] - t1) * np.sign(span) < 0 and it < max_steps:
        if budget is not None and time.perf_counter() - t_start > budget:
            last_msg = f"time budget of {budget:g} s exhausted"
            break
        t_new = cur[0] + np.sign(span) * min(step, abs(t1 - cur[0]))
        prob, lam = problem_at(t_new)
        if stretch:
            pold = problem_at(cur[0])[0]
            ratio = prob.b / pold.b
            x = _remesh(pold, cur[1]) * ratio
            Yc, pc = cur[1].sol(x / ratio), cur[1].p.copy()
            Yc[2:] *= ratio
        else:
            x = _remesh(prob, cur[1])
            Yc, pc = cur[1].sol(x), cur[1].p.copy()
        tries = []
        if prev is not None and not stretch:  # secant predictor
            w = (t_new - cur[0]) / (cur[0] - prev[0])
            tries.append((Yc + w * (Yc - prev[1].sol(x)), pc + w * (pc - prev[1].p)))
        tries.append((Yc, pc))
        sol = None
        for Yg, pg in tries:
            it += 1
            sol, last_msg = _bvp(prob, x, Yg, pg, lam, tol_path, max_nodes)
            if sol is not None:
                break
        if sol is not None:
            prev, cur = cur, (t_new, sol)
            path.append(_path_point(prob, sol, lam, label))
            if stop is not None and stop(path[-1]):
                last_msg = "stopped: " + stop(path[-1])
                break
            step = min(2.0 * step, 0.5 * abs(span))
        else:
            step *= 0.5
            if step < 1e-4 * abs(span):
                break
    done = abs(cur[0] - t1) <= 1e-14 * max(1.0, abs(t1))
    return (cur[1] if done else None), path, last_msg, it


def _diagnose(paths, nu_s, last_msg, e, g0="thesis"):
    """A physical reason for a failed solve, from the recorded continuation paths."""
    pts = [p for p in paths if p]
    if not pts:
        return last_msg or "no solution found"
    allp = [q for p in pts for q in p]
    uw_max = max(q["u_w"] for q in allp)
    best = max(pts, key=lambda p: len(p))
    last = best[-1]
    descr = []
    for p in pts:
        q = p[-1]
        what = {"e": "restitution e (from nearly elastic down to the requested e)",
                "H": "gap H (from H = 40 up to the requested H)"}.get(
            q["path"], "wall strength lambda (0 = neutral walls, 1 = requested walls)")
        descr.append(f"continuation in the {what} stopped at e = {q['e']:.4g}, H = {q['H']:.4g}, "
                     f"lambda = {q['lam']:.4g} "
                     f"(slip velocity u_w = {q['u_w']:.4f}, wall concentration nu_0 = {q['nu_0']:.4g}, core "
                     f"concentration nu_max = {q['nu_max']:.4g}, stress ratio {q['stress_ratio']:.4g})")
    if uw_max > 0.45:
        head = ("perfect slip: the slip velocity approaches 1/2 along the continuation path (max u_w = "
                f"{uw_max:.4f}), the walls stop shearing the flow; no steady shear flow exists, the homogeneous "
                "cooling state is the attractor")
    elif nu_s - max(q["nu_max"] for q in allp) < 2e-3 * nu_s:
        head = (f"the dense core approaches the shear-rigidity concentration nu_s = {nu_s} where g0 diverges; "
                f"no steady collisional shear flow exists beyond this point")
    elif min(q["nu_0"] for q in allp) < 1e-3:
        head = ("the wall layer empties (nu_0 -> 0): the particles lose contact with the walls, no steady shear "
                "flow exists")
    elif str(g0).lower() in ("torquato", "t") and any(0.47 < q["nu_max"] < 0.49 for q in allp):
        head = ("no solution found: with Torquato's g0 (4.27) g0' jumps at nu = 0.49, so nu' of (6.8) is "
                "discontinuous there, and the continuation path stalled with the core just below 0.49 (a numerical "
                "limitation of this solver with that g0, not a physical cause)")
    else:
        head = "no solution found (no physical cause identified)"
    return head + "; " + "; ".join(descr) + (f"; last solver message: {last_msg}" if last_msg else "")


def solve(e, psi, nu_bar, H=18.0, wall="richman", *, slip_a=7.3, slip_b=8.6,
          dissipation_prefactor=SQRT_PI_2, g0="thesis", nu_s=NU_S_DEFAULT, nu_m=0.4, tol=1e-7,
          max_nodes=20000, symmetric=True, continuation=True, error_estimate=True,
          min_bulk_shear=1e-2) -> CouetteSolution:
    """Solve the Couette BVP (6.7)-(6.14), (6.17)-(6.18) for one case.

    Parameters: ``e`` in (0, 1]; ``psi`` in (0, pi/2) [rad]; ``nu_bar`` in (0, nu_s); ``H`` > 0 (gap in d);
    ``wall`` in ("richman", "corrected", "neutral"); ``slip_a``, ``slip_b``: coefficients of (6.29);
    ``dissipation_prefactor``: prefactor of the wall dissipation in (6.19) (printed sqrt(pi/2));
    ``g0``: radial distribution function passed to :func:`theory.kinetic.functions`; ``tol``: collocation
    tolerance (relative residual); ``symmetric``: solve on the half gap and mirror (default) or on the full
    gap; ``continuation``: allow the lambda-continuation fallback; ``error_estimate``: re-solve on a
    doubled mesh to estimate the discretisation error; ``min_bulk_shear``: perfect-slip threshold -- a
    solution (or a continuation path towards it) whose bulk velocity difference u(H) - u(0) = 1 - 2 u_w is
    below this fraction of the wall speed is refused as perfect slip (the walls no longer shear the flow;
    the thesis's DEM shows the homogeneous cooling state there, Fig. 6.3a); set 0 to accept such solutions.

    Returns a :class:`CouetteSolution`; invalid input raises ``ValueError`` naming the parameter and range.
    """
    t0 = time.perf_counter()
    e, psi, nu_bar, H, nu_s = _validate(e, psi, nu_bar, H, wall, nu_s, tol)
    params = dict(e=e, psi=psi, nu_bar=nu_bar, H=H, wall=wall, slip_a=float(slip_a), slip_b=float(slip_b),
                  dissipation_prefactor=float(dissipation_prefactor), g0=g0, nu_s=nu_s, nu_m=float(nu_m),
                  tol=float(tol), symmetric=bool(symmetric),
                  min_bulk_shear=float(min_bulk_shear))

    def refuse(msg, it=0, path=()):
        return CouetteSolution(False, msg, params, iterations=it, wall_time=time.perf_counter() - t0,
                               path=list(path))

    if e == 1.0:
        return refuse("elastic spheres (e = 1): no collisional dissipation and (6.19) no wall dissipation, so the "
                      "shear work heats the flow without bound; no steady state exists")
    kin = Kinetics(e, nu_s=nu_s, nu_m=nu_m, g0=g0)
    w = Wall(wall, e, psi, slip_a=slip_a, slip_b=slip_b, dissipation_prefactor=dissipation_prefactor)
    prob = _Problem(kin, w, nu_bar, H, symmetric)
    fast = _Problem(kin, w, nu_bar, H, symmetric).tabulate() if _TUNE["tabulate"] else prob

    def prob_e(ee):
        kk = Kinetics(ee, nu_s=nu_s, nu_m=nu_m, g0=g0)
        ww = Wall(wall, ee, psi, slip_a=slip_a, slip_b=slip_b, dissipation_prefactor=dissipation_prefactor)
        pr = _Problem(kk, ww, nu_bar, H, symmetric)
        return pr.tabulate() if _TUNE["tabulate"] else pr

    def direct(pr, tol_d=max(tol, 1e-5), nodes=None):
        nodes = nodes or (_TUNE["direct_nodes"] if pr.table is not None else 1000)
        ym = pr.initial_mesh()
        Yd, pd = pr.guess(ym, 1.0)
        return _bvp(pr, ym, Yd, pd, 1.0, tol_d, nodes)

    def lam_path(pr, budget):
        ym = pr.initial_mesh()
        Yd, pd = pr.guess(ym, 0.0)
        s0, m0 = _bvp(pr, ym, Yd, pd, 0.0, 1e-5, 2000)
        if s0 is None:
            return None, [], f"neutral-wall (homogeneous) problem failed: {m0}", 1
        return _march(lambda t: (pr, t), 0.0, 1.0, s0, _TUNE["tol_path"], _TUNE["path_nodes"], "lambda", 0.1,
                      budget=budget)

    def slip_stop(pt):
        """perfect slip reached along the path: the bulk takes less than min_bulk_shear of the wall speed"""
        if 1.0 - 2.0 * pt["u_w"] < min_bulk_shear:
            return f"perfect slip reached at e = {pt['e']:.4g} (u_w = {pt['u_w']:.5f})"
        return ""

    it, paths, msg, winner = 1, [], "", ""
    # 1) direct attempt from the homogeneous guess
    tol_d = max(tol, 1e-5) if fast.table is not None else max(tol, 1e-7)
    sol, msg = direct(fast, tol_d=tol_d)
    polished = sol is not None and tol_d == tol and fast.table is None
    if sol is None and not continuation:
        return refuse(f"direct solve from the homogeneous guess failed: {msg}", it)
    # 2) wide gaps: continuation in the gap from H = 40 (itself solved by the full strategy)
    H0 = 40.0
    if sol is None and H > H0 and continuation and not any(p and slip_stop(p[-1]) for p in paths):
        base = solve(e, psi, nu_bar, H0, wall, slip_a=slip_a, slip_b=slip_b,
                     dissipation_prefactor=dissipation_prefactor, g0=g0, nu_s=nu_s, nu_m=nu_m, tol=1e-7,
                     max_nodes=max_nodes, symmetric=symmetric, error_estimate=False, min_bulk_shear=min_bulk_shear)
        it += base.iterations
        if base.converged and base._sol is not None:
            sol, pth, m4, k = _march(lambda t: (_Problem(kin, w, nu_bar, t, symmetric), 1.0), H0, H, base._sol,
                                     _TUNE["tol_path"], 4 * _TUNE["path_nodes"], "H", 0.25, budget=10.0,
                                     stretch=True)
            it += k
            paths.append(pth)
            msg = m4 or msg
            winner = "H" if sol is not None else winner
    # 3) continuation in e from nearly elastic spheres, where the direct solve is easy
    E_START = _TUNE["e_start"]
    if sol is None and e < E_START and not w.neutral and not any(p and slip_stop(p[-1]) for p in paths):
        pr0 = prob_e(E_START)
        s0, m0 = direct(pr0)
        it += 1
        if s0 is None:
            s0, pth, m0, k = lam_path(pr0, budget=5.0)
            it += k
            paths.append(pth)
        if s0 is not None:
            sol, pth, msg, k = _march(lambda t: (prob_e(t), 1.0), E_START, e, s0, _TUNE["tol_path"],
                                      _TUNE["path_nodes"], "e", _TUNE["step0"], budget=10.0, stop=slip_stop)
            it += k
            paths.append(pth)
            winner = "e" if sol is not None else winner
    # 4) continuation in the wall strength at the requested e
    if sol is None and not any(p and slip_stop(p[-1]) for p in paths):
        sol, pth, m3, k = lam_path(fast, budget=5.0)
        it += k
        paths.append(pth)
        msg = m3 or msg
        winner = "lambda" if sol is not None else winner
    if sol is None:
        return refuse(_diagnose(paths, nu_s, msg, e, g0), it, [q for p in paths for q in p])
    path = [q for p in paths for q in p]
    if winner and fast.table is not None:  # tighten the path solution cheaply on the tabulated problem
        xt = _remesh(fast, sol, 100)
        st, _ = _bvp(fast, xt, sol.sol(xt), sol.p, 1.0, 1e-6, 2000)
        it += 1
        sol = st if st is not None else sol
    uw_pre = float(prob.slip_fraction(sol, 1.0))  # exact wall functions on the (possibly tabulated) solution
    if 1.0 - 2.0 * uw_pre < 0.5 * min_bulk_shear:  # clear case, decided before polishing
        return refuse(f"perfect slip: the slip velocity u_w = {uw_pre:.5f} leaves only 1 - 2 u_w = "
                      f"{1 - 2 * uw_pre:.2e} (< min_bulk_shear = {min_bulk_shear:g}) of the wall speed to shear "
                      "the flow; the walls stop shearing the flow, no steady shear flow exists, the homogeneous "
                      "cooling state is the attractor", it, path)
    # 4) polish at the requested tolerance on a fresh mesh; tighten (x10, down to 1e-10) if the residual
    #    self-checks of the physical equations are not met (solve_bvp's tolerance is an RMS, the check a max)
    xp = _remesh(prob, sol, 100)
    tol_k = tol if polished else max(tol, 1e-7)
    first = True
    while True:
        if not (first and polished):  # a direct solve is already at the requested tolerance
            xp = _with_kinks(prob, sol, xp)
            sol2, msg = _bvp(prob, xp, sol.sol(xp), sol.p, 1.0, tol_k, max_nodes)
            it += 1
            if sol2 is None:
                return refuse(f"polishing at tol={tol_k:g} failed: {msg}", it, path)
            sol = sol2
        first = False
        xp = sol.x
        if tol_k > tol:  # staged tightening: the kinks move a little between stages, re-insert them
            tol_k = max(tol, tol_k / 100.0)
            continue
        out = _assemble(prob, sol, params, it, path)
        c = out.checks
        if c["ode_residual"] <= CHECK_LIMITS["ode_residual"] and c["bc_residual"] <= CHECK_LIMITS["bc_residual"] \
                and c["mass_error"] <= CHECK_LIMITS["mass_error"]:
            break
        if tol_k / 10.0 < 1e-10:
            break
        tol = tol_k = tol_k / 10.0
    out.checks["tol_used"] = tol_k
    # 5) mesh-refinement error estimate: re-solve on the doubled mesh
    if error_estimate:
        xm = np.sort(np.concatenate([sol.x, 0.5 * (sol.x[1:] + sol.x[:-1])]))
        sol3, msg3 = _bvp(prob, xm, sol.sol(xm), sol.p, 1.0, tol, max_nodes)
        out.iterations += 1
        if sol3 is None:
            out.checks["mesh_error"] = float("inf")
        else:
            o3 = _assemble(prob, sol3, params, 0, path, checks=False)
            yy = out.y
            a, b = out.sample(yy), o3.sample(yy)
            err = max(np.max(np.abs(a[k] - b[k])) / np.max(np.abs(b[k])) for k in ("nu", "u", "T"))
            out.checks["mesh_error"] = float(err)
    out.wall_time = time.perf_counter() - t0
    out.checks["wall_time"] = out.wall_time
    out.checks["iterations"] = out.iterations
    out.checks["nfev"] = prob.nfev
    out.checks["njev"] = prob.njev
    bad = _failed_checks(out.checks, nu_s, out)
    if not bad and 1.0 - 2.0 * out.u_w < min_bulk_shear:
        return refuse(f"perfect slip: the slip velocity u_w = {out.u_w:.5f} leaves only 1 - 2 u_w = "
                      f"{1 - 2 * out.u_w:.2e} (< min_bulk_shear = {min_bulk_shear:g}) of the wall speed to shear "
                      f"the flow (wall concentration nu_0 = {out.nu_0:.3g}, core nu_max = {np.max(out.nu):.4g}); "
                      "the walls stop shearing the flow, no steady shear flow exists, the homogeneous cooling state "
                      "is the attractor", out.iterations, path)
    if bad:
        return refuse("solution found but its self-checks failed: " + "; ".join(bad), out.iterations, path)
    out.converged = True
    out.message = "converged" + (f" (via continuation in {winner})" if winner else " (direct solve)")
    return out


def _failed_checks(c, nu_s, out):
    bad = checks_pass(c, nu_s)
    if not c.get("mesh_error", 0.0) <= 1e-4:
        bad.append(f"mesh_error = {c.get('mesh_error'):.3g} > 1e-4")
    return bad


# ----------------------------------------------------------------------------------------------------
# assembling and checking
# ----------------------------------------------------------------------------------------------------
def _assemble(prob: _Problem, sol, params, it, path, checks=True) -> CouetteSolution:
    H, nu_bar, nu_s = prob.H, prob.nu_bar, prob.nu_s
    r = float(np.exp(sol.p[0]))
    sigma = float(prob.sigma_of(sol))
    tau = r * sigma
    s = np.sqrt(sigma)
    kin = prob.kin

    def half(yh):
        """physical fields and derivatives on the solved interval"""
        Yv = sol.sol(yh)
        dY = sol.sol(yh, 1)
        sg = expit(np.clip(Yv[0], -ZCLIP, ZCLIP))
        nu = nu_s * sg
        k = kin(nu)
        T = sigma / k["f1"]
        return dict(nu=nu, dnu=nu_s * sg * (1 - sg) * dY[0], u=s * Yv[3], du=s * dY[3], q=sigma ** 1.5 * Yv[1],
                    dq=sigma ** 1.5 * dY[1], M=Yv[2], dM=dY[2], T=T, k=k)

    def sampler(y):
        y = np.asarray(y, float)
        if not prob.sym:
            d = half(y)
        else:
            m = y > H / 2
            ym = np.where(m, H - y, y)
            d = half(ym)
            sgn = np.where(m, -1.0, 1.0)
            d["dnu"] = sgn * d["dnu"]
            d["u"] = np.where(m, 1.0 - d["u"], d["u"])
            d["q"] = sgn * d["q"]
            d["M"] = np.where(m, nu_bar * H - d["M"], d["M"])
        d["du_dy"] = d["du"]
        return d

    if prob.sym:
        yh = sol.x
        y = np.concatenate([yh, H - yh[::-1][1:]])
    else:
        y = sol.x
    d = sampler(y)
    out = CouetteSolution(False, "", params, y=y, nu=d["nu"], u=d["u"], T=d["T"], q=d["q"], du_dy=d["du"],
                          sigma=sigma, tau=tau, iterations=it, path=list(path), _sampler=sampler, _sol=sol)
    w = prob.wall
    k0 = {kk: d["k"][kk][:1] for kk in ("f2", "g0")}
    kH = {kk: d["k"][kk][-1:] for kk in ("f2", "g0")}
    uw0 = float(w.slip_velocity(d["nu"][:1], d["T"][:1], tau, sigma, k0["f2"], k0["g0"])[0])
    uwH = float(w.slip_velocity(d["nu"][-1:], d["T"][-1:], tau, sigma, kH["f2"], kH["g0"])[0])
    out.u_slip_bottom, out.u_slip_top, out.u_w = uw0, uwH, 0.5 * (uw0 + uwH)
    out.nu_0, out.T_0 = float(d["nu"][0]), float(d["T"][0])
    if not checks:
        return out

    xs = sol.x
    frac = np.array([0.25, 0.5, 0.75])
    yi = (xs[:-1, None] + frac[None, :] * np.diff(xs)[:, None]).ravel()
    if prob.sym:
        yi = np.concatenate([yi, H - yi])
    out.checks = physical_checks(sampler, y, yi, sigma, tau, w, nu_bar, H)
    out.checks["n_nodes"] = int(sol.x.size)
    dnu = np.diff(d["nu"][: (y.size + 1) // 2])
    out.checks["nu_monotone_half_gap"] = bool(np.all(dnu >= -1e-12) or np.all(dnu <= 1e-12))
    return out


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
    d = sampler(y)
    yi = np.concatenate([np.asarray(y_interior, float), y])
    dd = sampler(yi)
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
    gx, gw = np.polynomial.legendre.leggauss(5)
    a_, b_ = y[:-1], y[1:]
    yg = (0.5 * (b_ - a_)[:, None] * gx[None, :] + 0.5 * (a_ + b_)[:, None]).ravel()
    wg = (0.5 * (b_ - a_)[:, None] * gw[None, :]).ravel()
    mass = float(np.sum(wg * sampler(yg)["nu"]))
    ys = np.linspace(0.0, H, 201)
    A, B = sampler(ys), sampler(H - ys)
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


def checks_pass(c: dict, nu_s: float) -> list:
    """Names (with values) of the self-checks in ``c`` that fail the acceptance limits (empty = pass)."""
    bad = [f"{k} = {c[k]:.3g} > {lim:g}" for k, lim in CHECK_LIMITS.items() if not c.get(k, np.inf) <= lim]
    if not (c.get("nu_min", -1) > 0 and c.get("nu_max", np.inf) < nu_s):
        bad.append("concentration left (0, nu_s)")
    if not c.get("T_min", -1) > 0:
        bad.append("temperature not positive")
    return bad


def homogeneous(e, nu_bar, H=18.0, *, g0="thesis", nu_s=NU_S_DEFAULT, nu_m=0.4) -> dict:
    """Homogeneous simple-shear solution at nu_bar with shear rate 1/H (the neutral-wall Couette solution):
    T = L f2/(f3 H^2) with L = max(1, (L*^2 f3/f2)^(1/3)) (the fixed point of (4.52)), sigma = f1 T,
    tau = f2 T^(1/2)/H."""
    _validate(e, 0.5, nu_bar, H, "neutral", nu_s, 1e-6)
    kin = Kinetics(e, nu_s=nu_s, nu_m=nu_m, g0=g0)
    h = _Problem(kin, Wall("neutral", e, 0.5), nu_bar, H, True).homogeneous()
    T = h["L"] * h["f2"] / (h["f3"] * H * H)
    return {"nu": nu_bar, "T": T, "sigma": h["f1"] * T, "tau": h["f2"] * np.sqrt(T) / H, "L": h["L"],
            "stress_ratio": h["r"], "du_dy": 1.0 / H}
