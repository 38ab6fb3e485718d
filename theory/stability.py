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
eigenvalues of the algebraic rows dropped), about the discrete steady state (Newton on the discrete equations
from the collocation solution: the collocation solution solves the ODEs, not their discretisation).  Total mass is conserved exactly by the scheme, and a change of
it leads to a neighbouring steady state (a neutral lambda = 0 mode that is no instability): one mass row is
replaced by sum_i nu_i dV_i = 0, which the other rows imply for lambda != 0.

Check by hand (tests): neutral walls, homogeneous shear: the uniform temperature perturbation is an exact
mode with lambda = -(2/3) Gamma/(nu T) (L = 1) or -Gamma/(nu T) (L > 1), from
3/2 nu lambda = d(tau u' - Gamma)/dT at fixed nu, u'.
"""
from __future__ import annotations

import numpy as np

from theory.couette_problem import Kinetics
from theory.walls import Wall

__all__ = ["growth_rate", "discrete_operator"]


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


def _jacobian(eq, X0, h):
    """Sparse central-difference Jacobian of ``eq.F`` at X0: a row at node i depends on nodes i-2..i+2 only,
    so every 5th node of one field is perturbed at once (20 groups); the replaced mass row is exact (dV)."""
    import scipy.sparse as sp

    n = eq.n
    field_len = [n, n, n, n - 1]
    starts = np.cumsum([0] + field_len[:-1])
    node_of_row = np.concatenate([np.arange(n)] * 3 + [np.arange(n - 1)])
    rows, cols, vals = [], [], []
    groups = [(f, c) for f in range(4) for c in range(5)]
    E = np.zeros((X0.size, len(groups)))
    for g, (f, c) in enumerate(groups):
        idx = starts[f] + np.arange(c, field_len[f], 5)
        E[idx, g] = h[idx]
    D = (eq.F(X0[:, None] + E) - eq.F(X0[:, None] - E)) / 2.0
    mass_row = n // 2
    for g, (f, c) in enumerate(groups):
        nz = np.nonzero(D[:, g])[0]
        nz = nz[nz != mass_row]
        # the perturbed node of this group next to each row's node (|i - j| <= 2, j = c mod 5)
        i = node_of_row[nz]
        j = i - ((i - c) % 5)
        j = np.where(i - j > 2, j + 5, j)
        ok = (j >= 0) & (j < field_len[f])
        col = starts[f] + j[ok]
        rows.append(nz[ok])
        cols.append(col)
        vals.append(D[nz[ok], g] / h[col])
    rows.append(np.full(n, mass_row))
    cols.append(np.arange(n))
    vals.append(eq.dV[:, 0])
    N = X0.size
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N, N))


def _hstep(eq, X):
    """Difference steps of the Jacobian: relative in nu, T (and sqrt(T) for v), absolute in u."""
    nu, _, T, _ = eq.split(X)
    return 1e-6 * np.concatenate([nu, np.ones(eq.n), T, np.sqrt(0.5 * (T[1:] + T[:-1]))])


def discrete_steady_state(eq, X0, max_steps: int = 30):
    """Newton on the discrete steady equations F(X) = 0 (the mass row: the discrete mass of X0) from the
    collocation solution X0, with backtracking that keeps 0 < nu < nu_s, T > 0.  The collocation solution solves
    the ODEs, not this second-order discretisation of them; linearizing about a point that is not a steady state of
    the discrete equations leaves O(grid error) forcing in the spectrum.  Returns (X, |F(X0)|, |F(X)|, steps)."""
    import scipy.sparse.linalg as sla

    n = eq.n
    M0 = float(np.sum(X0[:n] * eq.dV[:, 0]))

    def resid(X):
        F = eq.F(X[:, None])[:, 0]
        F[n // 2] -= M0
        return F

    X, r = X0.copy(), resid(X0)
    r0, k = float(np.linalg.norm(r)), 0
    for k in range(1, max_steps + 1):
        dX = sla.spsolve(_jacobian(eq, X, _hstep(eq, X)).tocsc(), r)
        a, best = 1.0, None
        for _ in range(12):
            Xn = X - a * dX
            nu, _, T, _ = eq.split(Xn)
            if np.all(nu > 0) and np.all(nu < eq.kin.nu_s) and np.all(T > 0):
                rn = resid(Xn)
                if np.linalg.norm(rn) < np.linalg.norm(r):
                    best = (Xn, rn)
                    break
            a *= 0.5
        if best is None:
            break
        X, r = best
        if np.linalg.norm(r) <= 1e-12 * max(1.0, r0):
            break
    return X, r0, float(np.linalg.norm(r)), k


def discrete_operator(sol, refine: int = 1, steady: bool = False):
    """(J, B, y, steady residual) of :func:`_operator`."""
    return _operator(sol, refine, steady)[:4]


def _operator(sol, refine: int = 1, steady: bool = False):
    """(J, B, y, steady residual) of the equations linearized about the converged Couette solution ``sol``
    (sparse matrices); unknowns (nu, u, T at the nodes y; v at the faces).  The grid is the solution's own
    collocation mesh, with ``refine - 1`` extra nodes per interval; ``steady``: linearize about the discrete
    steady state (:func:`discrete_steady_state`) instead of the collocation solution.  The steady residual is max |F| of the
    steady solution on this grid relative to sigma/H (y-momentum), tau/H (x-momentum) and max(tau u' + Gamma)
    (energy): how well the grid carries the steady solution (second order in the node spacing)."""
    import scipy.sparse as sp

    if not getattr(sol, "converged", False):
        raise ValueError("linear stability needs a converged steady solution")
    y = np.unique(np.asarray(sol.y, float))
    if refine > 1:
        t = np.arange(1, refine) / refine
        y = np.unique(np.concatenate([y, (y[:-1, None] + t[None, :] * np.diff(y)[:, None]).ravel()]))
    eq = _Equations(sol.parameters, y)
    n = eq.n
    f = sol.sample(eq.y)
    X0 = np.concatenate([f["nu"], f["u"], f["T"], np.zeros(n - 1)])
    _, Fu, FT, Fv = eq.split(eq.F(X0[:, None])[:, 0])  # the collocation solution in the discrete equations
    if steady:
        X0 = discrete_steady_state(eq, X0)[0]
    J = _jacobian(eq, X0, _hstep(eq, X0))
    H, tau, sigma = float(sol.parameters["H"]), sol.tau, sol.sigma
    k = eq.kin(f["nu"])
    L = np.maximum(1.0, k["Lstar"] * np.abs(f["du_dy"]) / np.sqrt(f["T"]))
    scale_T = float(np.max(f["du_dy"] * tau + k["f3"] * f["T"] ** 1.5 / L))
    res = max(np.max(np.abs(Fv)) / (sigma / H), np.max(np.abs(Fu[1:-1])) / (tau / H),
              np.max(np.abs(FT[1:-1])) / scale_T)
    return J, sp.diags(np.diag(eq.B(X0[:n]))).tocsc(), eq.y, float(res), eq, X0


def nearest_modes(J, B, H: float, k: int = 16):
    """(lambda, V): the k eigenpairs of J x = lambda B x nearest the shift sigma0 = 0.02/H (shift-invert Arnoldi
    on (J - sigma0 B)^-1 B; the algebraic rows give mu = 0, i.e. infinite lambda, and drop out), rightmost first."""
    import scipy.sparse.linalg as sla

    s0 = 0.02 / float(H)
    lu = sla.splu((J - s0 * B).tocsc())
    op = sla.LinearOperator(J.shape, matvec=lambda x: lu.solve(B @ x), dtype=float)
    mu, V = sla.eigs(op, k=min(k, J.shape[0] - 2), which="LM", tol=1e-10, maxiter=5000)
    keep = np.abs(mu) > 1e-12
    lam, V = s0 + 1.0 / mu[keep], V[:, keep]
    o = np.argsort(-lam.real)
    return lam[o], V[:, o]


def mode_parity(vec: np.ndarray, y: np.ndarray, sol) -> str:
    """+ when a mode keeps the steady state's symmetry (nu, T even, u - 1/2 odd about H/2), - otherwise."""
    n = y.size
    v = (vec * np.exp(-1j * np.angle(vec[np.argmax(np.abs(vec))]))).real
    f = sol.sample(y)
    H = float(sol.parameters["H"])
    s = [v[:n] / f["nu"], v[n:2 * n], v[2 * n:3 * n] / f["T"]]
    R = [np.interp(H - y, y, s[0]), -np.interp(H - y, y, s[1]), np.interp(H - y, y, s[2])]
    even = sum(float(np.sum((p + r) ** 2)) for p, r in zip(s, R))
    odd = sum(float(np.sum((p - r) ** 2)) for p, r in zip(s, R))
    return "+" if even > odd else "-"


def _spectrum(sol, refine, k=16, steady=True):
    """The k eigenvalues of J x = lambda B x nearest the shift sigma0 = 0.02/H (shift-invert Arnoldi on
    (J - sigma0 B)^-1 B; the algebraic rows give mu = 0, i.e. infinite lambda, and drop out), rightmost first;
    the steady residual, the number of nodes and the translation content of the rightmost mode."""
    J, B, y, res, eq, X0 = _operator(sol, refine, steady=steady)
    lam, V = nearest_modes(J, B, sol.parameters["H"], k)
    return lam, res, y.size, translation_fraction(eq, X0, V[:, 0])


def translation_fraction(eq, X0, mode):
    """Share of a mode's x-kinetic energy (int nu du^2 dy) in a uniform velocity shift du = c: 1 for a rigid
    translation of the flow along the walls, the mode that perfect slip makes neutral."""
    nu0, dV = X0[:eq.n], eq.dV[:, 0]
    du = eq.split(mode)[1]
    du = (du * np.exp(-1j * np.angle(du[np.argmax(np.abs(du))]))).real
    c = np.sum(nu0 * du * dV) / np.sum(nu0 * dV)
    return float(c * c * np.sum(nu0 * dV) / max(np.sum(nu0 * du * du * dV), 1e-300))


def translation_rate(sol) -> float:
    """Decay rate of a rigid shift c of the flow along the walls at fixed nu, T (thesis slip law (6.15)/(6.29)):
    the wall stresses become tau (u_w +- c)/u_w, so nu_bar H dc/dt = -2 tau c/u_w: lambda = -2 tau/(u_w nu_bar H),
    -> 0 at perfect slip.  The thermal feedback (more slip, more slip work, hotter wall layer, easier slip) is
    left out; the linearized equations contain it."""
    p = sol.parameters
    if not sol.u_w > 0:  # no slip (neutral walls): the walls hold the flow, no rigid shift is possible
        return float("-inf")
    return float(-2.0 * sol.tau / (sol.u_w * p["nu_bar"] * p["H"]))


def growth_rate(sol, k: int = 16) -> dict:
    """Largest growth rate (real part of the rightmost of the ``k`` eigenvalues nearest a small positive shift,
    in V/d) of the equations linearized about the discrete steady state next to ``sol``, on its collocation nodes
    and on twice as many; Richardson extrapolation (second order) of the two, the error bar max(|change|,
    |extrapolation - fine|), the verdict (stable / unstable / undetermined: |rate| within its error bar) and the
    translation content of the leading mode with the slip-law estimate of that mode's rate."""
    lam, res1, n1, tr1 = _spectrum(sol, 1, k)
    lam2, res2, n2, tr2 = _spectrum(sol, 2, k)
    g, g2 = float(lam[0].real), float(lam2[0].real)
    rich = g2 + (g2 - g) / 3.0
    err = max(abs(g2 - g), abs(rich - g2))
    verdict = "stable" if rich + err < 0 else ("unstable" if rich - err > 0 else "undetermined")
    return {"growth_rate": g2, "growth_rate_coarse": g, "resolution_change": abs(g2 - g), "nodes": n2,
            "nodes_coarse": n1, "frequency": float(lam2[0].imag), "leading": [complex(z) for z in lam2[:5]],
            "steady_residual": res2, "steady_residual_coarse": res1, "stable": bool(g2 < 0),
            "richardson": rich, "error": err, "verdict": verdict, "translation_fraction": tr2,
            "translation_fraction_coarse": tr1, "translation_rate_slip_law": translation_rate(sol)}
