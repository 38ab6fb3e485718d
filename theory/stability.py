r"""Linear stability of a steady Couette solution (thesis Ch. 6.1 equations, made time dependent).

The steady BVP of :mod:`theory.couette` is the time-independent limit of the 1-D balances across the gap
(densities in rho_p, lengths in d, velocities in V; fields nu, u, T, v(y, t), v the velocity across the gap)::

    mass                 d nu/dt = -(nu v)'
    y-momentum           0 = -sigma'                        (inertia of the slow cross-gap motion neglected:
                                                             the normal stress equilibrates acoustically fast)
    x-momentum           nu (du/dt + v u') = tau'
    fluctuation energy   3/2 nu (dT/dt + v T') = -q' + tau u' - sigma v' - Gamma

with the constitutive relations of (4.42)-(4.45), (4.52) (sigma = f1 T, tau = f2 T^(1/2) u',
Gamma = f3 T^(3/2)/L, L = max(1, L* |u'|/T^(1/2)), q = -(f4 T^(1/2) T' + f5 T^(3/2) nu')) and the same wall
conditions as the BVP: v = 0, u = u_w (bottom) / 1 - u_w (top) (6.15/6.29), q = q_w / -q_w (6.17)-(6.19),
each wall with its own nu, T and stresses.  (T is the granular temperature, one third of the mean square
velocity fluctuation, so the fluctuation energy per volume is 3/2 nu T.)

Discretisation: finite volumes on the nodes of the steady solution's own collocation mesh (solve_bvp put
them where the layers are; thinned to at most ``n_max`` nodes), second order: nu, u, T at the nodes, v at the
cell faces (a staggered grid, so the y-momentum sigma_{i+1} - sigma_i = 0 on every face has no spurious
pressure mode), fluxes nu v, tau, q on the faces, half cells at the walls (where v = 0).  B dX/dt = F(X) with
the wall rows of u and T and the y-momentum algebraic (B = 0).  The Jacobian J = dF/dX at the steady state is
taken by central differences of the discrete F (the exact linearisation of the discrete equations, wall
conditions included), and the spectrum from the generalized eigenvalue problem J x = lambda B x (infinite
eigenvalues of the algebraic rows dropped).  Total mass is conserved exactly by the scheme, and a change of
it leads to a neighbouring steady state (a neutral lambda = 0 mode that is no instability): one mass row is
replaced by sum_i nu_i dV_i = 0, which the other rows imply for lambda != 0.

Check by hand (tests): neutral walls, homogeneous shear: the uniform temperature perturbation is an exact
mode with lambda = -(2/3) Gamma/(nu T) (L = 1) or -Gamma/(nu T) (L > 1), from
3/2 nu lambda = d(tau u' - Gamma)/dT at fixed nu, u'.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from theory.couette_problem import Kinetics
from theory.walls import Wall

__all__ = ["growth_rate", "discrete_operator", "stability_grid"]


def stability_grid(y_nodes, n_max: int):
    """At most ``n_max`` of the collocation nodes (every k-th, both walls kept), ascending."""
    y = np.unique(np.asarray(y_nodes, float))
    if y.size <= n_max:
        return y
    idx = np.unique(np.round(np.linspace(0, y.size - 1, n_max)).astype(int))
    return y[idx]


def _deriv3(f, y):
    """Second-order nodal derivative on a nonuniform grid (central inside, one-sided 3-point at the ends);
    f: (n, m)."""
    h = np.diff(y)[:, None]
    d = np.empty_like(f)
    h1, h2 = h[:-1], h[1:]
    d[1:-1] = (-h2 / (h1 * (h1 + h2)) * f[:-2] + (h2 - h1) / (h1 * h2) * f[1:-1] + h1 / (h2 * (h1 + h2)) * f[2:])
    a, b = h[0], h[1]
    d[0] = -(2 * a + b) / (a * (a + b)) * f[0] + (a + b) / (a * b) * f[1] - a / (b * (a + b)) * f[2]
    a, b = h[-1], h[-2]
    d[-1] = (2 * a + b) / (a * (a + b)) * f[-1] - (a + b) / (a * b) * f[-2] + a / (b * (a + b)) * f[-3]
    return d


class _Equations:
    """Finite-volume right-hand side F(X) and mass matrix B of the time-dependent 1-D equations."""

    def __init__(self, params: dict, y):
        p = params
        self.y = np.asarray(y, float)
        self.n = self.y.size
        h = np.diff(self.y)
        self.h = h[:, None]
        self.dV = np.concatenate([[h[0] / 2], (h[1:] + h[:-1]) / 2, [h[-1] / 2]])[:, None]  # cell sizes
        self.kin = Kinetics(p["e"], nu_s=p["nu_s"], nu_m=p["nu_m"], g0=p["g0"])
        self.wall = Wall(p["wall"], p["e"], p["psi"], slip_a=p["slip_a"], slip_b=p["slip_b"],
                         dissipation_prefactor=p["dissipation_prefactor"])

    def split(self, X):
        n = self.n
        return X[:n], X[n:2 * n], X[2 * n:3 * n], X[3 * n:]

    def F(self, X):
        """X: (4n - 1, m) = (nu, u, T at the n nodes; v at the n - 1 faces); returns (4n - 1, m)."""
        nu, u, T, vf = self.split(X)
        k, h, dV = self.kin(nu), self.h, self.dV
        face = lambda a: 0.5 * (a[1:] + a[:-1])  # noqa: E731
        sT = np.sqrt(T)
        sigma = k["f1"] * T
        gam_n, dT_n, dnu_n = _deriv3(u, self.y), _deriv3(T, self.y), _deriv3(nu, self.y)
        gam_f = np.diff(u, axis=0) / h
        tau_f = face(k["f2"] * sT) * gam_f
        q_f = -(face(k["f4"] * sT) * np.diff(T, axis=0) / h + face(k["f5"] * T * sT) * np.diff(nu, axis=0) / h)
        zero = np.zeros((1, X.shape[1]))
        div = lambda g: np.diff(np.concatenate([zero, g, zero]), axis=0) / dV  # noqa: E731 (wall fluxes 0)
        v_n = np.concatenate([zero, face(vf), zero]) if self.n > 2 else np.zeros_like(nu)
        v_n[1:-1] = face(vf)
        tau_n = k["f2"] * sT * gam_n
        L = np.maximum(1.0, k["Lstar"] * np.abs(gam_n) / sT)
        q_n = -(k["f4"] * sT * dT_n + k["f5"] * T * sT * dnu_n)
        F_nu = -div(face(nu) * vf)
        F_u = div(tau_f) - nu * v_n * gam_n
        F_T = -div(q_f) + tau_n * gam_n - sigma * div(vf) - k["f3"] * T * sT / L - 1.5 * nu * v_n * dT_n
        for i, sgn in ((0, 1.0), (-1, -1.0)):  # walls: own nu, T and stresses; u_w, q_w of (6.15)/(6.29), (6.19)
            S = self.wall.slip_coefficient(nu[i], k["f2"][i], k["g0"][i])
            uw = S * (tau_n[i] / sigma[i]) * sT[i]
            qw = tau_n[i] * uw - self.wall.dissipation_coefficient * sigma[i] * sT[i]
            F_u[i] = u[i] - (uw if i == 0 else 1.0 - uw)
            F_T[i] = q_n[i] - sgn * qw
        F_nu[self.n // 2] = np.sum(nu * dV, axis=0)  # replaced mass row: total mass (neutral mode removed)
        F_v = np.diff(sigma, axis=0) / h  # y-momentum on the faces
        return np.concatenate([F_nu, F_u, F_T, F_v])

    def B(self, nu0):
        n = self.n
        b = np.concatenate([np.ones(n), nu0, 1.5 * nu0, np.zeros(n - 1)])
        b[n // 2] = 0.0
        b[[n, 2 * n - 1, 2 * n, 3 * n - 1]] = 0.0  # wall rows of u and T are conditions
        return np.diag(b)


def discrete_operator(sol, n_max: int = 121):
    """(J, B, y, steady residual) of the equations linearized about the converged Couette solution ``sol``;
    unknowns (nu, u, T at the nodes y; v at the faces).  The steady residual is max |F| of the steady
    solution on this grid relative to sigma/H (y-momentum), tau/H (x-momentum) and max(tau u' + Gamma)
    (energy): how well the grid carries the steady solution (second order in the node spacing)."""
    if not getattr(sol, "converged", False):
        raise ValueError("linear stability needs a converged steady solution")
    eq = _Equations(sol.parameters, stability_grid(sol.y, n_max))
    n = eq.n
    f = sol.sample(eq.y)
    X0 = np.concatenate([f["nu"], f["u"], f["T"], np.zeros(n - 1)])
    Tf = 0.5 * (f["T"][1:] + f["T"][:-1])
    h = 1e-6 * np.concatenate([f["nu"], np.ones(n), f["T"], np.sqrt(Tf)])
    E = np.diag(h)
    J = (eq.F(X0[:, None] + E) - eq.F(X0[:, None] - E)) / (2.0 * h[None, :])
    F0 = eq.F(X0[:, None])[:, 0]
    _, Fu, FT, Fv = eq.split(F0)
    H, tau, sigma = float(sol.parameters["H"]), sol.tau, sol.sigma
    k = eq.kin(f["nu"])
    L = np.maximum(1.0, k["Lstar"] * np.abs(f["du_dy"]) / np.sqrt(f["T"]))
    scale_T = float(np.max(f["du_dy"] * tau + k["f3"] * f["T"] ** 1.5 / L))
    res = max(np.max(np.abs(Fv)) / (sigma / H), np.max(np.abs(Fu[1:-1])) / (tau / H),
              np.max(np.abs(FT[1:-1])) / scale_T)
    return J, eq.B(f["nu"]), eq.y, float(res)


def _spectrum(sol, n_max):
    """Finite eigenvalues of J x = lambda B x, rightmost first, and the steady residual on the grid."""
    J, B, y, res = discrete_operator(sol, n_max)
    lam = scipy.linalg.eig(J, B, right=False)
    lam = lam[np.isfinite(lam) & (np.abs(lam) < 1e8)]
    return lam[np.argsort(-lam.real)], res, y.size


def growth_rate(sol, n_max: int = 81) -> dict:
    """Largest growth rate (real part of the rightmost eigenvalue, in V/d) of the linearized time-dependent
    equations about the steady solution ``sol``, on at most ``n_max`` and at most 2 n_max - 1 of its
    collocation nodes (the change is the discretisation error); > 0: the steady solution is linearly
    unstable."""
    lam, _, n1 = _spectrum(sol, n_max)
    lam2, res2, n2 = _spectrum(sol, 2 * n_max - 1)
    g, g2 = float(lam[0].real), float(lam2[0].real)
    return {"growth_rate": g2, "growth_rate_coarse": g, "resolution_change": abs(g2 - g), "nodes": n2,
            "nodes_coarse": n1, "frequency": float(lam2[0].imag), "leading": [complex(z) for z in lam2[:5]],
            "steady_residual": res2, "stable": bool(g2 < 0)}
