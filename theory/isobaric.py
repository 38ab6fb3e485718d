r"""Reduced models of the slow symmetric mode of 1-D Couette flow: isobaric heat conduction, shear redistribution.

The time-dependent 1-D equations of :mod:`theory.stability` (mass, x-momentum, fluctuation energy; y-momentum
without inertia, so the normal stress sigma = f1(nu) T is uniform across the gap at every instant) have a slow
symmetric mode 1.5-5x slower than the thermal diffusion time H^2/(pi^2 D_T), D_T = f4 T^(1/2)/(3/2 nu), of the
steady state's core (benchmarks/slow_mode_mechanism.py).  Two reduced pictures are built here on the steady
solution, each as a hierarchy of eigenproblems that add one ingredient at a time:

* the temperature alone (:func:`reduced_spectrum`, :data:`LEVELS`): isobaric conduction with the heat capacity
  at constant normal stress, the local source and the walls, the x-momentum quasi-static;
* the shear rate and the temperature together (:func:`two_field`): the mode's restoring force is the shear
  stress, its inertia the x-momentum, and the thermal feedback of the stress on the shear (a layer sheared
  harder heats, dilates at fixed sigma and carries less stress) lowers the effective viscosity.

:func:`switched_slowest_symmetric` is the full linear operator of :mod:`theory.stability` with single terms
scaled or switched off, to tell the two apart.

Derivation.  Write the perturbation as dnu, dT, du, dv ~ exp(lambda t) about the steady state (nu0, T0, u0, v0 = 0;
sigma0, tau0 uniform).  On time scales slower than the acoustic one sigma is uniform, sigma(t) = sigma0 + dsigma(t):

* the concentration is slaved to the temperature along the isobar,  dnu = (dsigma - f1 dT)/(f1,nu T0);
* mass, d nu/dt = -(nu v)', gives the cross-gap velocity of the mode, nu0 dv = -lambda m(y), m = int_0^y dnu;
* the energy balance 3/2 nu (dT/dt + v T') = -q' + tau u' - sigma v' - Gamma, linearized, becomes

      lambda [ 3/2 nu0 dT  +  sigma0 (d/dy)(-m/nu0)  -  3/2 m T0' ]  =  -dq' + dS,        S = tau u' - Gamma.

  The compression work -sigma v' is proportional to lambda: it is heat capacity.  Its local part, with
  dnu = -f1 dT/(f1,nu T0) (dsigma = 0), is -sigma0 dnu/nu0 = f1^2/(nu0 f1,nu) dT, so the heat capacity per volume
  at constant normal stress is

      c_p = 3/2 nu + f1^2/(nu f1,nu),    c_p/c_v = 1 + (2/3) f1^2/(nu^2 f1,nu)    (c_v = 3/2 nu),

  -> 5/3 in the dilute limit (f1 -> nu: the monatomic gas), and 1 + (2/3) f1^2/(nu^2 f1,nu) (2.0 at nu = 0.3,
  2.3 at 0.45, 2.5 at 0.5, 4.0 at 0.6 for e = 0.9) in a dense granular gas.  The m-terms are the advection of
  the steady gradients by the mode's own v (non-local: they need the mass moved from the wall, m(y)).
* the heat flux q = -(f4 T^(1/2) T' + f5 T^(3/2) nu'), linearized along the isobar, has dnu' = -(f1/(f1,nu T0)) dT'
  + ..., so an effective conductivity kappa_eff = T^(1/2) (f4 - f5 f1/f1,nu) (the Dufour-like f5 term opposes
  conduction, by a few per cent for e >= 0.7) plus terms from the coefficients' dependence on (nu, T) times
  the steady gradients;
* the x-momentum balance nu Du/Dt = tau' is taken quasi-static (the assumption of this temperature picture,
  and the one that fails for the slow mode): tau uniform, u' = tau/(f2 T^(1/2)); the source
  S = tau^2/(f2 T^(1/2)) - f3 T^(3/2)/L then has a local derivative along the isobar at fixed tau,
  a(y) = dS/dT|_(sigma, tau), of either sign (positive, anti-diffusive, where the hotter, looser gas is sheared
  more easily and dissipates less: small, a/c_p = 6e-4 to 2e-3 V/d across the gap at e = 0.9, pi/5; negative and
  large, -0.04 V/d, in the cold core at e = 0.7), and a response to the uniform change of nu that dsigma brings;
* global constraints: total mass, sum dnu dV = 0 (fixes dsigma), and the fixed wall velocity,
  int u' dy + u_w(bottom) + u_w(top) = 1 (fixes dtau: the shear redistributes towards the hotter layers);
* walls: either Dirichlet dT = 0 (the textbook conduction problem) or the linearized wall conditions of the model
  (q = q_w at y = 0, q = -q_w at y = H; q_w = tau u_w - D_w sigma T0^(1/2), u_w = S(nu0) (tau/sigma) T0^(1/2)).

With every ingredient on, the reduced problem is the full linear problem of :mod:`theory.stability` without the
x-momentum inertia.  Discretisation: finite volumes on a uniform grid of n nodes (half cells at the walls), the
linearization by central differences of the discrete nonlinear fluxes, sources and wall conditions (exact for the
discrete equations), a dense generalized eigenproblem A x = lambda M x in x = (dT at the nodes, dsigma, dtau).

What sets the slow mode (benchmarks/results/slow_mode_mechanism.txt): not the temperature alone -- with every
ingredient that model relaxes 2.5-23x faster than the full mode (the source's response, locally and through the
pressure change dsigma that total mass imposes, is strongly stabilizing), although c_p/c_v = 2.3-3.7 in the
cores.  The full mode's capacity is x-momentum (61-84 %) and the mass it moves (16-31 %), the heat capacity
1-11 %: it is a shear-redistribution mode, du' ~ cos(2 pi y/H) with the temperature following the shear heating,
relaxing by momentum diffusion with the viscosity lowered by the thermal feedback (:func:`two_field`) and the
wavenumber lowered by the wall slip (:func:`viscous_slip_wavenumber`); the two-field mode at that wavenumber with
the core's values is 1.1-1.8x slower than the full mode.
"""
from __future__ import annotations

import numpy as np

from theory.couette_problem import Kinetics
from theory.walls import Wall

__all__ = ["heat_capacities", "reduced_spectrum", "slowest_symmetric", "LEVELS", "two_field",
           "switched_slowest_symmetric", "viscous_slip_wavenumber"]


def heat_capacities(nu, e, nu_s=None, nu_m=None, g0="thesis") -> dict:
    """Heat capacities per volume (units rho_p, T) of the kinetic theory's gas: c_v = 3/2 nu, c_p at constant
    normal stress sigma = f1(nu) T: c_p = c_v + f1^2/(nu f1,nu); their ratio; and the isobaric slaving factor
    -(d ln nu/d ln T)_sigma = f1/(nu f1,nu)."""
    kw = {} if nu_s is None else {"nu_s": nu_s}
    if nu_m is not None:
        kw["nu_m"] = nu_m
    nu = np.asarray(nu, float)
    k = Kinetics(e, g0=g0, **kw)(nu)
    cv = 1.5 * nu
    work = k["f1"] ** 2 / (nu * k["f1nu"])
    return {"c_v": cv, "c_p": cv + work, "ratio": (cv + work) / cv, "isobaric_slope": k["f1"] / (nu * k["f1nu"])}


#: the reduced models, each adding one ingredient to the previous (see the module docstring)
LEVELS = {
    "conduction": dict(density="fixed", flux="frozen", advection=False, source=None, walls="dirichlet"),
    "isobaric c_p": dict(density="isobaric", flux="frozen", advection=False, source=None, walls="dirichlet"),
    "+ flux along isobar": dict(density="isobaric", flux="full", advection=False, source=None, walls="dirichlet"),
    "+ advection": dict(density="isobaric", flux="full", advection=True, source=None, walls="dirichlet"),
    "+ source (fixed tau)": dict(density="isobaric", flux="full", advection=True, source="tau", walls="dirichlet"),
    "+ shear constraint": dict(density="isobaric", flux="full", advection=True, source="wall_velocity",
                               walls="dirichlet"),
    "+ wall conditions": dict(density="isobaric", flux="full", advection=True, source="wall_velocity", walls="flux"),
}


class _Reduced:
    """Discrete nonlinear pieces (heat flux, source, wall conditions, wall-velocity constraint) on a uniform grid."""

    def __init__(self, sol, n: int):
        p = sol.parameters
        self.H = float(p["H"])
        self.n = int(n)
        self.y = np.linspace(0.0, self.H, self.n)
        self.h = self.H / (self.n - 1)
        self.dV = np.full(self.n, self.h)
        self.dV[[0, -1]] = self.h / 2
        self.kin = Kinetics(p["e"], nu_s=p["nu_s"], nu_m=p["nu_m"], g0=p["g0"])
        self.wall = Wall(p["wall"], p["e"], p["psi"], slip_a=p["slip_a"], slip_b=p["slip_b"],
                         dissipation_prefactor=p["dissipation_prefactor"])
        f = sol.sample(self.y)
        self.nu0, self.T0 = np.asarray(f["nu"], float), np.asarray(f["T"], float)
        self.sigma0, self.tau0 = float(sol.sigma), float(sol.tau)
        self.k0 = self.kin(self.nu0)

    # ---------------------------------------------------------------- nonlinear discrete functions
    def face_flux(self, nu, T, frozen=False):
        """Heat flux q on the n - 1 interior faces; ``frozen``: conduction f4 T^(1/2) T' with the steady
        state's coefficients only."""
        face = lambda a: 0.5 * (a[1:] + a[:-1])  # noqa: E731
        if frozen:
            return -face(self.k0["f4"] * np.sqrt(self.T0)) * np.diff(T) / self.h
        k = self.kin(nu)
        sT = np.sqrt(T)
        return -(face(k["f4"] * sT) * np.diff(T) + face(k["f5"] * T * sT) * np.diff(nu)) / self.h

    def wall_terms(self, nu, T, tau, sigma):
        """(u_w, q_w) at the bottom (index 0) and top (index -1) walls, each with its own nu, T."""
        k = self.kin(np.array([nu[0], nu[-1]]))
        T0 = np.array([T[0], T[-1]])
        S = self.wall.slip_coefficient(np.array([nu[0], nu[-1]]), k["f2"], k["g0"])
        uw = S * (tau / sigma) * np.sqrt(T0)
        qw = tau * uw - self.wall.dissipation_coefficient * sigma * np.sqrt(T0)
        return uw, qw

    def source(self, nu, T, tau):
        """S = tau u' - Gamma at the nodes with the quasi-static shear rate u' = tau/(f2 T^(1/2))."""
        k = self.kin(nu)
        sT = np.sqrt(T)
        g = tau / (k["f2"] * sT)
        L = np.maximum(1.0, k["Lstar"] * np.abs(g) / sT)
        return tau * g - k["f3"] * T * sT / L

    def energy(self, nu, T, tau, sigma, frozen=False, walls=True, source=True):
        """Energy residual per volume -dq/dy + S at the nodes (finite volumes; wall faces carry q_w / -q_w)."""
        qf = self.face_flux(nu, T, frozen)
        if walls:
            _, qw = self.wall_terms(nu, T, tau, sigma)
            qb, qt = qw[0], -qw[1]
        else:
            qb = qt = 0.0
        q = np.concatenate([[qb], qf, [qt]])
        R = -np.diff(q) / self.dV
        if source:
            R = R + self.source(nu, T, tau)
        return R

    def velocity_parts(self, nu, T, tau, sigma):
        """The wall-velocity constraint int u' dy + u_w(bottom) + u_w(top) = 1 as a sum over nodes (each entry
        local: u' dV, the wall nodes with their slip velocity)."""
        k = self.kin(nu)
        g = tau / (k["f2"] * np.sqrt(T)) * self.dV
        uw, _ = self.wall_terms(nu, T, tau, sigma)
        g[0] += uw[0]
        g[-1] += uw[1]
        return g


def _jac_fields(fun, nu0, T0, eps=1e-6):
    """Central-difference Jacobian (d fun/d nu, d fun/d T) of a function of node vectors whose entry i depends on
    the nodes i-1, i, i+1 only (tridiagonal): three colours per field, each row taking the perturbed node of the
    colour next to it."""
    n = nu0.size
    rows = np.arange(n)
    out = []
    for which, x0 in ((0, nu0), (1, T0)):
        J = np.zeros((n, n))
        for c in range(3):
            d = np.zeros(n)
            d[c::3] = eps * x0[c::3]
            a = (x0 + d, T0) if which == 0 else (nu0, x0 + d)
            b = (x0 - d, T0) if which == 0 else (nu0, x0 - d)
            D = (fun(*a) - fun(*b)) / 2.0
            j = rows - ((rows - c) % 3)  # the colour's node at or below each row ...
            j = np.where(rows - j == 2, j + 3, j)  # ... or the one just above
            ok = (j >= 0) & (j < n)
            J[rows[ok], j[ok]] = D[ok] / d[j[ok]]
        out.append(J)
    return out


def _velocity_row(m, P_T, P_s, iso):
    """Linearized wall-velocity constraint in the unknowns (dT at the nodes, dsigma, dtau)."""
    nu0, T0, t0, s0 = m.nu0, m.T0, m.tau0, m.sigma0
    n = nu0.size
    dtau, dsig = 1e-6 * t0, 1e-6 * s0
    J_nu, J_T = _jac_fields(lambda nu, T: m.velocity_parts(nu, T, t0, s0), nu0, T0)
    U_nu, U_T = J_nu.sum(axis=0), J_T.sum(axis=0)  # each entry local: the column sums are the derivatives
    U_tau = np.sum(m.velocity_parts(nu0, T0, t0 + dtau, s0) - m.velocity_parts(nu0, T0, t0 - dtau, s0)) / (2 * dtau)
    U_sig = np.sum(m.velocity_parts(nu0, T0, t0, s0 + dsig) - m.velocity_parts(nu0, T0, t0, s0 - dsig)) / (2 * dsig)
    row = np.zeros(n + 2)
    row[:n] = U_nu * P_T + U_T
    row[n] = U_nu @ P_s + (U_sig if iso else 0.0)
    row[n + 1] = U_tau
    return row


def reduced_spectrum(sol, n: int = 201, density="isobaric", flux="full", advection=True, source="wall_velocity",
                     walls="flux"):
    """Eigenvalues (rightmost first) and eigenvectors (dT at the n nodes of a uniform grid, then dsigma, dtau) of a
    reduced model of the slow modes about the steady Couette solution ``sol`` (module docstring).

    ``density``: "fixed" (dnu = 0, no compression work: plain conduction) or "isobaric" (dnu slaved to dT along
    sigma = const, dsigma from total mass; the compression work in the heat capacity); ``flux``: "frozen"
    (f4 T0^(1/2) dT' only) or "full" (the linearized q of nu and T, the f5 term included); ``advection``: the
    mode's v carrying the steady gradients (isobaric only); ``source``: None, "tau" (dS at fixed tau) or
    "wall_velocity" (dtau from the fixed wall velocity); ``walls``: "dirichlet" (dT = 0) or "flux" (the model's
    linearized wall conditions).  Returns (lam, V, y)."""
    import scipy.linalg as sl

    m = _Reduced(sol, n)
    nu0, T0, s0, t0 = m.nu0, m.T0, m.sigma0, m.tau0
    k0 = m.k0
    frozen = flux == "frozen"
    iso = density == "isobaric"
    wallflux = walls == "flux"
    use_src = source is not None
    # linearized energy residual: dR = R_nu dnu + R_T dT + R_tau dtau + R_sigma dsigma
    E = lambda nu, T: m.energy(nu, T, t0, s0, frozen, wallflux, use_src)  # noqa: E731
    R_nu, R_T = _jac_fields(E, nu0, T0)
    dtau, dsig = 1e-6 * t0, 1e-6 * s0
    R_tau = (m.energy(nu0, T0, t0 + dtau, s0, frozen, wallflux, use_src)
             - m.energy(nu0, T0, t0 - dtau, s0, frozen, wallflux, use_src)) / (2 * dtau)
    R_sig = (m.energy(nu0, T0, t0, s0 + dsig, frozen, wallflux, use_src)
             - m.energy(nu0, T0, t0, s0 - dsig, frozen, wallflux, use_src)) / (2 * dsig)
    # slaving dnu = P_T dT + P_s dsigma
    if iso:
        P_T = -k0["f1"] / (k0["f1nu"] * T0)
        P_s = 1.0 / (k0["f1nu"] * T0)
    else:
        P_T = np.zeros(n)
        P_s = np.zeros(n)
    N = n + 2  # unknowns dT (n), dsigma, dtau
    A = np.zeros((N, N))
    M = np.zeros((N, N))
    A[:n, :n] = R_nu * P_T[None, :] + R_T
    A[:n, n] = R_nu @ P_s + (R_sig if iso else 0.0)
    A[:n, n + 1] = R_tau if source == "wall_velocity" else 0.0
    # heat capacity: 3/2 nu0 dT + sigma0 div(w) + 3/2 nu0 w_n T0', w = -m/nu0 on the faces (dv = lambda w)
    M[np.arange(n), np.arange(n)] = 1.5 * nu0
    if iso:
        dnu_of = np.zeros((n, N))
        dnu_of[np.arange(n), np.arange(n)] = P_T
        dnu_of[:, n] = P_s
        mf = np.cumsum(dnu_of * m.dV[:, None], axis=0)[:-1]  # m on the n - 1 interior faces
        nuf = 0.5 * (nu0[1:] + nu0[:-1])
        wf = -mf / nuf[:, None]
        wfull = np.vstack([np.zeros((1, N)), wf, np.zeros((1, N))])
        M[:n] += s0 * np.diff(wfull, axis=0) / m.dV[:, None]
        if advection:
            wn = np.zeros((n, N))
            wn[1:-1] = 0.5 * (wf[1:] + wf[:-1])
            dT0 = np.gradient(T0, m.y, edge_order=2)
            M[:n] += 1.5 * nu0[:, None] * wn * dT0[:, None]
        # total mass: sum dnu dV = 0
        A[n] = (dnu_of * m.dV[:, None]).sum(axis=0)
    else:
        A[n, n] = 1.0  # dsigma plays no part
    if source == "wall_velocity":
        A[n + 1] = _velocity_row(m, P_T, P_s, iso)
    else:
        A[n + 1, n + 1] = 1.0
    keep = np.arange(N)
    if walls == "dirichlet":
        keep = np.setdiff1d(keep, [0, n - 1])
    A, M = A[np.ix_(keep, keep)], M[np.ix_(keep, keep)]
    lam, V = sl.eig(A, M)
    ok = np.isfinite(lam)
    lam, V = lam[ok], V[:, ok]
    full = np.zeros((N, V.shape[1]), complex)
    full[keep] = V
    o = np.argsort(-lam.real)
    return lam[o], full[:, o], m.y


def _wall_only(m, nu, T, tau, sigma):
    """Energy residual of the wall faces alone (q_w / -q_w in the wall half cells), for the frozen-flux model."""
    _, qw = m.wall_terms(nu, T, tau, sigma)
    R = np.zeros(m.n)
    R[0] = qw[0] / m.dV[0]
    R[-1] = qw[1] / m.dV[-1]
    return R


def slowest_symmetric(sol, n: int = 201, **model):
    """(lambda, dT) of the slowest mode whose dT is even about H/2 (the mirror of the uniform grid is index
    reversal), of :func:`reduced_spectrum` with the options ``model``."""
    lam, V, y = reduced_spectrum(sol, n, **model)
    for i in range(lam.size):
        dT = V[:n, i]
        dT = (dT * np.exp(-1j * np.angle(dT[np.argmax(np.abs(dT))]))).real
        if np.linalg.norm(dT + dT[::-1]) > np.linalg.norm(dT - dT[::-1]):
            return complex(lam[i]), dT, y
    return complex("nan"), None, y


# ------------------------------------------------------------------------------------------------------------
# the full linear operator of theory.stability with single terms switched off
# ------------------------------------------------------------------------------------------------------------
def _switched_equations(params, y, stress_feedback: bool, advect_u: float, X_ref):
    """:class:`theory.stability._Equations` whose x-momentum balance can drop the stress's response to nu and T
    (``stress_feedback=False``: tau = f2(nu0) T0^(1/2) u' with the steady coefficient, in the x-momentum balance
    only; the energy balance and the wall conditions keep the full stress) and scale the advection -nu v u' of
    the steady shear by the mode's cross-gap velocity (``advect_u``)."""
    from theory.stability import _deriv3, _Equations

    class Switched(_Equations):
        def F(self, X):
            if stress_feedback and advect_u == 1.0:
                return super().F(X)
            nu, u, T, vf = self.split(X)
            k, h, dV = self.kin(nu), self.h, self.dV
            face = lambda a: 0.5 * (a[1:] + a[:-1])  # noqa: E731
            zero = np.zeros((1, X.shape[1]))
            div = lambda g: np.diff(np.concatenate([zero, g, zero]), axis=0) / dV  # noqa: E731
            gam_n = _deriv3(u, self.y)
            gam_f = np.diff(u, axis=0) / h
            if stress_feedback:
                coef = face(k["f2"] * np.sqrt(T))
            else:
                nr, _, Tr, _ = self.split(X_ref[:, None])
                coef = face(self.kin(nr)["f2"] * np.sqrt(Tr))
            v_n = np.zeros_like(nu)
            v_n[1:-1] = face(vf)
            out = super().F(X)
            n = self.n
            F_u = div(coef * gam_f) - advect_u * nu * v_n * gam_n
            F_u[[0, -1]] = out[n:2 * n][[0, -1]]  # wall conditions unchanged
            out[n:2 * n] = F_u
            return out

    return Switched(params, y)


def switched_slowest_symmetric(sol, refine: int = 2, capacity_T: float = 1.0, inertia_u: float = 1.0,
                               stress_feedback: bool = True, advect_u: float = 1.0, k: int = 16) -> dict:
    """Slowest symmetric mode of the linearized equations of :mod:`theory.stability` (about the collocation
    solution, on its mesh with ``refine - 1`` extra nodes per interval, as benchmarks/slow_mode.py) with the heat
    capacity 3/2 nu scaled by ``capacity_T``, the x-momentum inertia nu du/dt by ``inertia_u`` and the switches of
    :func:`_switched_equations`.  With the defaults this is the theory's own slowest symmetric mode.  Returns
    lambda, the eigenvector, the grid and the capacity shares of the mode (left-right eigenvector weights of the
    nu, u and T rows of B: d ln(lambda)/d ln(B_rows) = -share; they add up to 1)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    from theory.stability import _hstep, _jacobian, mode_parity, nearest_modes

    y = np.unique(np.asarray(sol.y, float))
    if refine > 1:
        t = np.arange(1, refine) / refine
        y = np.unique(np.concatenate([y, (y[:-1, None] + t[None, :] * np.diff(y)[:, None]).ravel()]))
    f = sol.sample(y)
    n = y.size
    X0 = np.concatenate([f["nu"], f["u"], f["T"], np.zeros(n - 1)])
    eq = _switched_equations(sol.parameters, y, stress_feedback, advect_u, X0)
    J = _jacobian(eq, X0, _hstep(eq, X0))
    b = np.diag(eq.B(X0[:n])).copy()
    b[n:2 * n] *= inertia_u
    b[2 * n:3 * n] *= capacity_T
    B = sp.diags(b).tocsc()
    lam, V = nearest_modes(J, B, sol.parameters["H"], k)
    i = next((i for i in range(lam.size) if mode_parity(V[:, i], y, sol) == "+"), None)
    if i is None:
        return {"lam": complex("nan")}
    x = (V[:, i] * np.exp(-1j * np.angle(V[np.argmax(np.abs(V[:, i])), i]))).real
    # left eigenvector: inverse iteration on (J - lambda B)^T psi = B psi next to the (real) eigenvalue
    lr = float(lam[i].real) * (1.0 + 1e-7)
    luT = sla.splu((J - lr * B).T.tocsc())
    psi = np.random.default_rng(0).standard_normal(J.shape[0])
    for _ in range(6):
        psi = luT.solve(B @ psi)
        psi /= np.linalg.norm(psi)
    lam_left = float(psi @ (J.T @ psi)) / float(psi @ (B @ psi)) if abs(psi @ (B @ psi)) > 0 else float("nan")
    Bx = b * x
    tot = complex(psi @ Bx)
    shares = {name: float((psi[sl] @ Bx[sl] / tot).real) for name, sl in
              (("nu", slice(0, n)), ("u", slice(n, 2 * n)), ("T", slice(2 * n, 3 * n)))}
    return {"lam": complex(lam[i]), "vec": x, "y": y, "shares": shares, "lam_left": lam_left}


# ------------------------------------------------------------------------------------------------------------
# the two-field (shear rate, temperature) isobaric model of a uniform state
# ------------------------------------------------------------------------------------------------------------
def two_field(kin, nu, T, g, k, eps=1e-6) -> dict:
    """Slow symmetric mode of a uniform sheared state (nu, T, shear rate g = u') at wavenumber k, isobaric:

        dT, du' = g_hat ~ cos(k y), du = g_hat sin(k y)/k, dnu = P dT (P = -f1/(f1,nu T): sigma = f1 T fixed),
        x-momentum   lambda (nu g_hat - g P T_hat) = -k^2 (eta g_hat + tau_T T_hat)
        energy       lambda c_p T_hat = (a - k^2 kappa) T_hat + S_g g_hat

    with eta = f2 T^(1/2) (the plain viscosity), tau_T = (d tau/dT)_(sigma, g) (< 0 in a dense gas: the hotter,
    looser layer carries less stress at the same shear rate), S_g = (dS/dg)_(nu, T) > 0 (shear heating),
    a = (dS/dT)_(sigma, g), kappa = T^(1/2) (f4 - f5 f1/f1,nu) (conduction along the isobar), c_p of
    :func:`heat_capacities`; the term g P T_hat is the steady shear advected by the mode's cross-gap mass flux.
    Exact for a uniform state between neutral walls at k = 2 pi/H (no slip, adiabatic walls).  With the
    temperature quasi-static (c_p -> 0) and without the advection term the rate is lambda = -k^2 eta_k/nu with the
    effective viscosity eta_k = eta + tau_T S_g/(k^2 kappa - a): the thermal feedback lowers it, and eta_k -> 0 is
    the threshold of shear banding: k_c^2 = (a - tau_T S_g/eta)/kappa, the symmetric mode of a uniform state
    between neutral walls grows for H > H_band = 2 pi/k_c ("H_band")."""
    nu, T, g = float(nu), float(T), float(g)

    def K(x):
        return kin(np.array([x]))

    def S(nu_, T_, g_):
        kk = K(nu_)
        L = max(1.0, float(kk["Lstar"][0]) * abs(g_) / np.sqrt(T_))
        return float(kk["f2"][0]) * np.sqrt(T_) * g_ * g_ - float(kk["f3"][0]) * T_ ** 1.5 / L

    def tau(nu_, T_, g_):
        return float(K(nu_)["f2"][0]) * np.sqrt(T_) * g_

    k0 = K(nu)
    f1, f1n, f4, f5 = (float(k0[x][0]) for x in ("f1", "f1nu", "f4", "f5"))
    P = -f1 / (f1n * T)
    hT, hg = eps * T, eps * abs(g)
    iso = lambda f, s: f(nu + s * P * hT, T + s * hT, g)  # noqa: E731 (along the isobar)
    tau_T = (iso(tau, 1) - iso(tau, -1)) / (2 * hT)
    a = (iso(S, 1) - iso(S, -1)) / (2 * hT)
    S_g = (S(nu, T, g + hg) - S(nu, T, g - hg)) / (2 * hg)
    eta = float(k0["f2"][0]) * np.sqrt(T)
    kappa = np.sqrt(T) * (f4 - f5 * f1 / f1n)
    c_p = 1.5 * nu + f1 ** 2 / (nu * f1n)
    A = np.array([[-k * k * eta, -k * k * tau_T], [S_g, a - k * k * kappa]])
    M = np.array([[nu, -g * P], [0.0, c_p]])
    import scipy.linalg as sl

    lam = sl.eigvals(A, M)
    lam = lam[np.argsort(-lam.real)]
    eta_k = eta + tau_T * S_g / (k * k * kappa - a)
    kc2 = (a - tau_T * S_g / eta) / kappa  # eta_k = 0 at k = k_c: the uniform state bands for H > 2 pi/k_c
    return {"lam": complex(lam[0]), "lam_fast": complex(lam[1]), "eta": eta, "eta_k": eta_k, "tau_T": tau_T,
            "S_g": S_g, "a": a, "kappa": kappa, "c_p": c_p, "P": P,
            "H_band": 2 * np.pi / np.sqrt(kc2) if kc2 > 0 else float("inf"),
            "lam_quasistatic": -k * k * eta_k / nu, "lam_viscous": -k * k * eta / nu,
            "lam_conduction": -k * k * float(f4) * np.sqrt(T) / (1.5 * nu)}


def viscous_slip_wavenumber(sol, n: int = 401, ell=None) -> dict:
    """Wavenumber of the slowest symmetric (du odd about H/2) mode of plain momentum diffusion across the steady
    state with the slip law as a Robin condition: nu0 lambda du = (eta du')', eta = f2(nu0) T0^(1/2), and
    du(0) = (u_w/tau) eta du'(0), du(H) = -(u_w/tau) eta du'(H) (the slip law u_w = S (tau/sigma) T_w^(1/2) at fixed
    wall state).  k_eff = (int du'^2/int du^2)^(1/2): 2 pi/H without slip, -> pi/H at perfect slip.  ``ell``: the
    factor u_w/tau of the Robin condition (None: the steady state's).  Returns k_eff and lambda."""
    import scipy.linalg as sl

    m = _Reduced(sol, n)
    h = m.h
    eta = m.k0["f2"] * np.sqrt(m.T0)
    ef = 0.5 * (eta[1:] + eta[:-1])
    A = np.zeros((n, n))
    M = np.zeros((n, n))
    i = np.arange(1, n - 1)
    A[i, i - 1] = ef[:-1] / h ** 2
    A[i, i + 1] = ef[1:] / h ** 2
    A[i, i] = -(ef[:-1] + ef[1:]) / h ** 2
    M[i, i] = m.nu0[1:-1]
    ell = float(sol.u_w) / m.tau0 if ell is None else float(ell)  # du_w = (u_w/tau) dtau
    A[0, 0], A[0, 1] = 1.0 + ell * ef[0] / h, -ell * ef[0] / h
    A[-1, -1], A[-1, -2] = 1.0 + ell * ef[-1] / h, -ell * ef[-1] / h
    lam, V = sl.eig(A, M)
    ok = np.isfinite(lam)
    lam, V = lam[ok], V[:, ok].real
    for j in np.argsort(-lam.real):
        du = V[:, j]
        if np.linalg.norm(du + du[::-1]) < np.linalg.norm(du - du[::-1]):
            dup = np.gradient(du, m.y)
            k = np.sqrt(np.trapezoid(dup ** 2, m.y) / np.trapezoid(du ** 2, m.y))
            return {"k_eff": float(k), "lam": complex(lam[j])}
    return {"k_eff": float("nan"), "lam": complex("nan")}
