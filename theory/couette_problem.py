"""The scaled Couette BVP of :mod:`theory.couette` (thesis Ch. 6.1) and the numerical tools it is solved with.

* :class:`Kinetics`: f1..f5, f1,nu, L* at fixed e; with ``branch`` one smooth branch of a piecewise g0
  (Torquato's (4.27) on each side of nu_f = 0.49).
* :class:`Problem`: the (z, Q, M, U; log r) system on [0, H/2] (symmetric) or [0, H], optionally tabulated.
* :class:`Segmented`: the same problem split at the heights where nu crosses nu_f, each piece with its own
  smooth g0 branch, the crossing heights unknowns of a multipoint problem (continuity of z, Q, M, U there
  and nu = nu_f at each crossing); :class:`SegmentedSolution` views its solution in physical heights.
* collocation (:func:`bvp`), kink location and meshes (:func:`kinks`, :func:`with_kinks`, :func:`remesh`),
  natural-parameter continuation with a step budget (:func:`march`).
"""
from __future__ import annotations

import warnings

import numpy as np
from scipy.integrate import solve_bvp
from scipy.special import expit

from theory import kinetic
from theory.packing import NU_FREEZE, NU_M, NU_RCP
from theory.walls import Wall

ZCLIP = 30.0  # |logit| bound: nu_s (1 - 1e-13) at most
#: tabulated kinetic factors by (kinetics, wall, table size) -- see Problem.tabulate; bounded, oldest dropped first
_TABLES: dict = {}
_TABLES_MAX = 256
#: initial-mesh size of a direct solve
N0 = 41


class Kinetics:
    """The kinetic functions needed by the BVP at fixed e, from :mod:`theory.kinetic`.

    ``branch`` ("dilute" | "dense", Torquato's g0 only): evaluate that smooth branch of (4.27) at every nu
    (used on the pieces of a :class:`Segmented` problem); ``None``: the g0 form itself."""

    def __init__(self, e: float, nu_s: float = NU_RCP, nu_m: float = NU_M, g0: str = "thesis", branch=None):
        self.e, self.nu_s, self.nu_m, self.g0, self.branch = float(e), float(nu_s), float(nu_m), g0, branch
        if branch is not None and kinetic.G0_FORMS[2] != kinetic._g0_form(g0):
            raise ValueError(f"branch={branch!r} is only defined for Torquato's g0, not g0={g0!r}")

    def __call__(self, nu):
        """dict with g0, dg0, f1..f5, f1nu (d f1/d nu), Lstar (4.53) at the concentrations ``nu``."""
        nu = np.asarray(nu, float)
        if self.branch is None:
            d = kinetic.functions(nu, self.e, nu_s=self.nu_s, nu_m=self.nu_m, g0=self.g0)
        else:
            g, dg = kinetic.g0_torquato_branch(nu, self.branch, self.nu_s)
            d = kinetic.functions_of_g0(nu, self.e, g, dg)
        d["f1nu"] = d["df1"]  # 1 + 2(1+e) nu (2 g0 + nu g0')
        B = kinetic.L_bracket(nu, self.e, self.nu_m)  # L* (4.53), reusing f2, f3 already computed
        with np.errstate(divide="ignore"):
            d["Lstar"] = np.sqrt(d["f2"] / d["f3"]) * np.abs(B) ** 1.5 * np.sign(B)
        return d


class Problem:
    """Scaled BVP in (z, Q, M, U; log r) on [0, H/2] (symmetric) or [0, H] (full)."""

    def __init__(self, kin: Kinetics, wall: Wall, nu_bar: float, H: float, symmetric: bool):
        self.kin, self.wall, self.nu_bar, self.H, self.sym = kin, wall, nu_bar, H, symmetric
        self.nu_s = kin.nu_s
        self.b = H / 2 if symmetric else H
        self.Dw = wall.dissipation_coefficient
        self.nfev = 0
        self.njev = 0
        self.table = None
        self.splines = None

    def _breaks(self):
        """z where a nu-only factor has a derivative jump: nu_m (g0 of (4.28)-(4.29) and g~0 of L* (4.53) are
        only C^1 there) and, for Torquato's g0 on its own (not one branch), nu_f = 0.49."""
        nus = [self.kin.nu_m]
        if self.kin.branch is None and str(self.kin.g0).lower() in ("torquato", "t"):
            nus.append(NU_FREEZE)
        return sorted(float(self.z_of(v)) for v in nus if 0.0 < v < self.nu_s)

    def _table_key(self, n, zlim, spline):
        k, w = self.kin, self.wall
        return (k.e, k.nu_s, k.nu_m, str(k.g0).lower(), k.branch, w.model, w.e, w.psi, w.slip_a, w.slip_b,
                int(n), float(zlim), bool(spline))

    def tabulate(self, n=8001, zlim=14.0, spline=False):
        """Switch to a tabulated RHS (see :meth:`_build_table`); a table depends only on the kinetic functions
        and the wall model, not on nu_bar or H, so it is built once per process and key (:data:`_TABLES`)."""
        key = self._table_key(n, zlim, spline)
        if key not in _TABLES:
            if len(_TABLES) >= _TABLES_MAX:
                _TABLES.pop(next(iter(_TABLES)))
            self.table, self.splines = None, None
            self._build_table(n, zlim, spline)
            _TABLES[key] = (self.table, self.splines)
        self.table, self.splines = _TABLES[key]
        return self

    def _build_table(self, n, zlim, spline):
        """The nu-only factors on a uniform grid in z = logit(nu/nu_s).

        ``spline=False``: linear interpolation (relative error ~1e-6), used only to find the solution quickly
        (direct solve and continuation).  ``spline=True``: cubic splines on each side of the derivative jumps
        (:meth:`_breaks`, which are table nodes), relative error ~1e-11 (test_couette), used by the polish and
        the error estimate; the self-checks always substitute the solution into the exact kinetic functions.
        Outside |z| <= zlim the exact functions are used."""
        zg = np.linspace(-zlim, zlim, n)
        brk = [b for b in self._breaks() if -zlim < b < zlim] if spline else []
        # each break is a node of both neighbouring pieces: the piece above gets the value at the break (nu >= nu_f
        # in (4.27)), the piece below its left limit (evaluated just below), so no piece extrapolates
        left = [b - 1e-9 * max(1.0, abs(b)) for b in brk]
        zall = np.concatenate([zg, brk, left])
        nu = self.nu_s * expit(zall)
        k = self.kin(nu)
        f1, f2, f3 = k["f1"], k["f2"], k["f3"]
        sf1 = np.sqrt(f1)
        D = k["f4"] * k["f1nu"] / f1 - k["f5"]
        cols = [f1 * sf1 / D, sf1 / f2, f3 / (f1 * sf1), k["Lstar"] * f1 / f2, f1]
        if not all(np.all(np.isfinite(c)) and np.all(c > 0) for c in cols[:2] + cols[3:]) or not np.all(
                np.isfinite(cols[2]) & (cols[2] >= 0)):
            return  # not tabulable (e.g. D <= 0 somewhere): stay exact
        with np.errstate(divide="ignore"):
            data = np.column_stack([np.log(c) for c in cols] + [self.wall.slip_coefficient(nu, f2, k["g0"])])
        self.table = (zg, data[:n])  # uniform z grid and its (log A, log B1, log B2, log X, log f1, S) rows
        self.splines = None
        if spline:
            from scipy.interpolate import CubicSpline

            edges = [-zlim] + brk + [zlim]
            starts, coefs = [], []
            for j, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
                m = (zg > lo) & (zg < hi)
                zz, dd = [zg[m]], [data[:n][m]]
                if j > 0:  # the break below: its own value
                    zz.insert(0, [lo])
                    dd.insert(0, data[n + j - 1:n + j])
                else:
                    zz.insert(0, zg[:1])
                    dd.insert(0, data[:1])
                if j < len(brk):  # the break above: its left limit
                    zz.append([hi])
                    dd.append(data[n + len(brk) + j:n + len(brk) + j + 1])
                else:
                    zz.append(zg[-1:])
                    dd.append(data[n - 1:n])
                cs = CubicSpline(np.concatenate(zz), np.concatenate(dd))
                starts.append(cs.x[:-1])
                coefs.append(cs.c)
            # all pieces as one piecewise cubic: interval starts (a break starts the piece above it, as nu >= nu_f
            # belongs to the dense side in (4.27)) and the (intervals, 4, 6) power-basis coefficients
            self.splines = (np.concatenate(starts), np.ascontiguousarray(np.concatenate(coefs, axis=1).transpose(1, 0, 2)))

    def _interp(self, z, deriv=False):
        """The tabulated factors at ``z``: ([A, B1, B2, X, f1], S), one vectorized lookup for all six columns;
        ``deriv``: also d/dz of (log A, log B1, log B2, log X) (exact for the table: the spline's derivative, or
        the slope of the linear piece)."""
        z = np.atleast_1d(z)
        if self.splines is None:
            zg, data = self.table
            t = (z - zg[0]) * ((zg.size - 1) / (zg[-1] - zg[0]))
            i = np.minimum(np.maximum(t.astype(np.intp), 0), zg.size - 2)
            w = (t - i)[:, None]
            lo, hi = data[i], data[i + 1]
            out = lo + (hi - lo) * w
            if deriv:
                d = (hi[:, :4] - lo[:, :4]) * ((zg.size - 1) / (zg[-1] - zg[0]))
        else:
            starts, c = self.splines
            i = np.maximum(np.searchsorted(starts, z, side="right") - 1, 0)
            dx = (z - starts[i])[:, None]
            ci = c[i]  # (points, 4, 6): one gather
            c0, c1, c2 = ci[:, 0], ci[:, 1], ci[:, 2]
            out = ((c0 * dx + c1) * dx + c2) * dx + ci[:, 3]
            if deriv:
                d = ((3.0 * c0[:, :4] * dx + 2.0 * c1[:, :4]) * dx + c2[:, :4])
        ex = np.exp(out[:, :5])
        cols = [ex[:, k] for k in range(5)]
        if deriv:
            return cols, out[:, 5], d
        return cols, out[:, 5]

    def _tab_ok(self, z):
        if self.table is None:
            return False
        zl = self.table[0][-1]
        return bool(np.min(z) >= -zl and np.max(z) <= zl)

    # -- variables
    def nu_of(self, z):
        return self.nu_s * expit(np.minimum(np.maximum(z, -ZCLIP), ZCLIP))

    def z_of(self, nu):
        return np.log(nu / (self.nu_s - nu))

    # -- right-hand side
    def _heavy(self, nu, r, z=None):
        """nu-only factors of the RHS: A = f1^1.5/D, B1 = f1^0.5/f2, B2 = f3/f1^1.5, X = L* f1/f2 (``z``: the
        logit of ``nu`` if known, for the table)."""
        if self.table is not None:
            z = np.log(nu / (self.nu_s - nu)) if z is None else z
            if self._tab_ok(z):
                (A, B1, B2, X, _), _ = self._interp(z)
                return A, B1, B2, X
        return self._exact_factors(nu)

    def _exact_factors(self, nu):
        k = self.kin(nu)
        f1, f2, f3 = k["f1"], k["f2"], k["f3"]
        sf1 = np.sqrt(f1)
        D = k["f4"] * k["f1nu"] / f1 - k["f5"]
        return f1 * sf1 / D, sf1 / f2, f3 / (f1 * sf1), k["Lstar"] * f1 / f2

    def _split(self, Y, p):
        z = np.minimum(np.maximum(Y[0], -ZCLIP), ZCLIP)
        s = expit(z)
        return z, s, self.nu_s * s, float(np.exp(p[0]))

    def fun(self, y, Y, p):
        self.nfev += 1
        z, s, nu, r = self._split(Y, p)
        A, B1, B2, X = self._heavy(nu, r, z)
        L = np.maximum(1.0, X * r)
        nz = self.nu_s * s * (1.0 - s)
        return np.vstack([Y[1] * A / nz, B1 * r * r - B2 / L, nu, r * B1])

    def fun_jac(self, y, Y, p):
        """Jacobian: analytic in Q, r and the logit; d/dnu of the kinetic factors exact for a table (its
        derivative), by a forward difference for the exact functions."""
        self.njev += 1
        z, s, nu, r = self._split(Y, p)
        nz = self.nu_s * s * (1.0 - s)
        m = y.size
        if self._tab_ok(z):
            (A, B1, B2, X, _), _, dlog = self._interp(z, deriv=True)
            An, B1n, B2n, Xn = (f * dlog[:, i] / nz for i, f in enumerate((A, B1, B2, X)))
        else:
            dn = 1e-7 * np.minimum(nu, self.nu_s - nu)
            HH = self._exact_factors(np.concatenate([nu, nu + dn]))  # one kinetic call for value and difference
            A, B1, B2, X = (h[:m] for h in HH)
            A2, B12, B22, X2 = (h[m:] for h in HH)
            An, B1n, B2n, Xn = (A2 - A) / dn, (B12 - B1) / dn, (B22 - B2) / dn, (X2 - X) / dn
        on = X * r > 1.0
        L = np.where(on, X * r, 1.0)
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
        zz = np.atleast_1d(np.minimum(np.maximum(z, -ZCLIP), ZCLIP))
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
            # r-dependence is explicit: Qw = th (r^2 S - lam Dw), Uw = S r th, so d/dlog r: 2 r Uw and Uw
            return (Qz - Qw) / hz, (Uz - Uw) / hz, 2.0 * r * Uw, Uw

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
        n = N0 if n is None else n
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


def bvp(prob, ymesh, Y, p, lam, tol, max_nodes):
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


def kinks(prob, sol):
    """Heights where the RHS has a derivative jump: nu = nu_m (g0 of (4.29) is only C^1) and
    L* f1 r / f2 = 1 (the max of (6.6)); located on the current solution by root bracketing + brentq, with the
    problem's own X = L* f1/f2 (the table where the solve used it: the kink of the RHS actually solved)."""
    from scipy.optimize import brentq

    r = float(np.exp(sol.p[0]))
    nu_m = prob.kin.nu_m

    def g_num(x):
        return prob.nu_of(sol.sol(np.atleast_1d(x))[0]) - nu_m

    def g_L(x):  # with the factor X = L* f1/f2 the solve itself used (its table, if tabulated)
        z = sol.sol(np.atleast_1d(x))[0]
        return prob._heavy(prob.nu_of(z), r, np.minimum(np.maximum(z, -ZCLIP), ZCLIP))[3] * r - 1.0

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


def with_kinks(prob, sol, x):
    """Mesh ``x`` with nodes added exactly at the kink heights of the current solution."""
    try:
        k = kinks(prob, sol)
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


def remesh(prob, sol, n=80):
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


def path_point(prob, sol, lam, label):
    nu = prob.nu_of(sol.y[0])
    return {"path": label, "e": float(prob.wall.e), "H": float(prob.H), "lam": float(lam),
            "u_w": float(prob.slip_fraction(sol, lam)),
            "nu_0": float(nu[0]), "nu_max": float(nu.max()), "nu_min": float(nu.min()),
            "stress_ratio": float(np.exp(sol.p[0]))}


def march(problem_at, t0, t1, sol0, tol_path, max_nodes, label, step0, max_solves=120, stretch=False):
    """Natural-parameter continuation t0 -> t1 with secant predictor and adaptive steps.

    ``problem_at(t)`` -> (problem, lambda).  Returns (sol at t1 or None, path, status, last solver message,
    solves, (t, sol) of the last point reached); status is "done", "stalled" (step below 1e-4 of the span) or "budget" (``max_solves`` collocation
    solves used: a budget in work, not in seconds, so the outcome does not depend on the machine's load).
    ``stretch``: the parameter changes the interval length (the gap); the previous solution is stretched
    onto the new interval (M and U, which grow with the interval, are scaled with it) and no secant
    predictor is used.
    """
    prob0, lam0 = problem_at(t0)
    path = [path_point(prob0, sol0, lam0, label)]
    prev, cur = None, (t0, sol0)
    span = t1 - t0
    step, it, last_msg = step0 * abs(span), 0, ""
    status = "budget"
    while (cur[0] - t1) * np.sign(span) < 0 and it < max_solves:
        t_new = cur[0] + np.sign(span) * min(step, abs(t1 - cur[0]))
        prob, lam = problem_at(t_new)
        if stretch:
            pold = problem_at(cur[0])[0]
            ratio = prob.b / pold.b
            x = remesh(pold, cur[1]) * ratio
            Yc, pc = cur[1].sol(x / ratio), cur[1].p.copy()
            Yc[2:] *= ratio
        else:
            x = remesh(prob, cur[1])
            Yc, pc = cur[1].sol(x), cur[1].p.copy()
        tries = []
        if prev is not None and not stretch:  # secant predictor
            w = (t_new - cur[0]) / (cur[0] - prev[0])
            tries.append((Yc + w * (Yc - prev[1].sol(x)), pc + w * (pc - prev[1].p)))
        tries.append((Yc, pc))
        sol = None
        for Yg, pg in tries:
            it += 1
            sol, last_msg = bvp(prob, x, Yg, pg, lam, tol_path, max_nodes)
            if sol is not None:
                break
        if sol is not None:
            prev, cur = cur, (t_new, sol)
            path.append(path_point(prob, sol, lam, label))
            step = min(2.0 * step, 0.5 * abs(span))
        else:
            step *= 0.5
            if step < 1e-4 * abs(span):
                status = "stalled"
                break
    done = abs(cur[0] - t1) <= 1e-14 * max(1.0, abs(t1))
    return (cur[1] if done else None), path, ("done" if done else status), last_msg, it, cur



# ----------------------------------------------------------------------------------------------------
# multipoint problem: pieces with smooth g0 branches, crossing heights unknown
# ----------------------------------------------------------------------------------------------------
def crossings(prob, sol, level=NU_FREEZE, n=801):
    """Heights in (0, b) where nu of ``sol`` crosses ``level`` (sign changes on n points refined by brentq)."""
    from scipy.optimize import brentq

    xf = np.linspace(0.0, prob.b, n)

    def g(x):
        return prob.nu_of(sol.sol(np.atleast_1d(x))[0]) - level

    v = g(xf)
    idx = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
    return np.array([brentq(lambda t: float(g(t)[0]), xf[i], xf[i + 1], xtol=1e-14 * prob.b) for i in idx])


class Segmented:
    """``base`` split at the heights c_1 < ... < c_{K-1} where nu = nu_f, piece j on [c_{j-1}, c_j] with the
    smooth g0 ``branches[j]``; each piece mapped to s in [0, 1] (y = c_{j-1} + l_j s, l_j = c_j - c_{j-1}).

    Unknowns: 4K functions of s, parameters (log r, c_1..c_{K-1}).  Conditions: the base problem's five
    (walls, mid-gap), continuity of (z, Q, M, U) at every crossing and z = logit(nu_f / nu_s) there:
    5 + 5 (K - 1) = 4K + K.  Every piece's right-hand side is smooth, so collocation keeps its order."""

    def __init__(self, base: Problem, branches):
        self.base, self.branches, self.K = base, list(branches), len(branches)
        k = base.kin
        self.parts = [Problem(Kinetics(k.e, k.nu_s, k.nu_m, k.g0, branch=br), base.wall, base.nu_bar, base.H,
                              base.sym) for br in self.branches]
        self.b, self.table = 1.0, None
        self.zf = float(base.z_of(NU_FREEZE))

    @property
    def nfev(self):
        return sum(p.nfev for p in self.parts)

    @property
    def njev(self):
        return sum(p.njev for p in self.parts)

    def ends(self, p):
        """(c_0 = 0, c_1, ..., c_K = b) and the piece lengths."""
        c = np.concatenate([[0.0], np.asarray(p[1:], float), [self.base.b]])
        return c, np.diff(c)

    def fun(self, s, Y, p):
        _, ell = self.ends(p)
        return np.vstack([ell[j] * pr.fun(s, Y[4 * j:4 * j + 4], p[:1]) for j, pr in enumerate(self.parts)])

    def fun_jac(self, s, Y, p):
        _, ell = self.ends(p)
        n, m, K = Y.shape[0], Y.shape[1], self.K
        J, Jp = np.zeros((n, n, m)), np.zeros((n, K, m))
        for j, pr in enumerate(self.parts):
            sl = slice(4 * j, 4 * j + 4)
            Jj, Jpj = pr.fun_jac(s, Y[sl], p[:1])
            F = pr.fun(s, Y[sl], p[:1])
            J[sl, sl] = ell[j] * Jj
            Jp[sl, 0] = ell[j] * Jpj[:, 0]
            if j < K - 1:
                Jp[sl, j + 1] += F  # d l_j / d c_j = +1
            if j > 0:
                Jp[sl, j] -= F  # d l_j / d c_{j-1} = -1
        return J, Jp

    def bc(self, Ya, Yb, p, lam):
        out = [self.base.bc(Ya[:4], Yb[-4:], p[:1], lam)]
        for j in range(self.K - 1):
            out += [Yb[4 * j:4 * j + 4] - Ya[4 * j + 4:4 * j + 8], [Yb[4 * j] - self.zf]]
        return np.concatenate(out)

    def bc_jac(self, Ya, Yb, p, lam):
        n, K = Ya.size, self.K
        Ja, Jb, Jp = np.zeros((n + K, n)), np.zeros((n + K, n)), np.zeros((n + K, K))
        A, B, P = self.base.bc_jac(Ya[:4], Yb[-4:], p[:1], lam)
        Ja[:5, :4], Jb[:5, n - 4:], Jp[:5, :1] = A, B, P
        row = 5
        for j in range(K - 1):
            for i in range(4):
                Jb[row + i, 4 * j + i], Ja[row + i, 4 * j + 4 + i] = 1.0, -1.0
            Jb[row + 4, 4 * j] = 1.0
            row += 5
        return Ja, Jb, Jp

    @classmethod
    def from_solution(cls, base: Problem, sol, n=101):
        """The multipoint problem and its initial guess from a single-piece solution ``sol`` that crosses nu_f
        (None if it does not)."""
        c = crossings(base, sol)
        if c.size == 0:
            return None
        cc = np.concatenate([[0.0], c, [base.b]])
        mids = base.nu_of(sol.sol(0.5 * (cc[1:] + cc[:-1]))[0])
        seg = cls(base, ["dense" if m > NU_FREEZE else "dilute" for m in mids])
        s = np.linspace(0.0, 1.0, n)
        Y = np.vstack([sol.sol(cc[j] + (cc[j + 1] - cc[j]) * s) for j in range(seg.K)])
        return seg, s, Y, np.concatenate([np.asarray(sol.p[:1], float), c])

    def kink_mesh(self, raw, s):
        """s-mesh with nodes added at the (6.6) kinks of every piece (located on the physical view)."""
        view = SegmentedSolution(self, raw)
        yk = kinks(self.base, view)
        if yk.size == 0:
            return s
        c, ell = self.ends(raw.p)
        j = np.clip(np.searchsorted(c[1:-1], yk), 0, self.K - 1)
        sk = (yk - c[j]) / ell[j]
        return np.unique(np.concatenate([s, sk[(sk > 1e-12) & (sk < 1 - 1e-12)]]))


class SegmentedSolution:
    """A :class:`Segmented` collocation solution seen in physical heights: ``x`` (nodes), ``y`` (values there),
    ``p`` (log r), ``sol(y, nu)`` like scipy's; at a crossing height the dense piece's side is used (so
    nu = nu_f pairs with the dense branch, as in (4.27))."""

    def __init__(self, seg: Segmented, raw):
        self.seg, self.raw = seg, raw
        self.c, self.ell = seg.ends(raw.p)
        self.p = np.asarray(raw.p[:1], float)
        xs = [self.c[j] + self.ell[j] * raw.x for j in range(seg.K)]
        self.x = np.concatenate([xs[0]] + [x[1:] for x in xs[1:]])
        self.y = self.sol(self.x)
        self.status, self.message = raw.status, raw.message

    def piece(self, y):
        """Index of the piece each height belongs to."""
        c, br = self.c, self.seg.branches
        j = np.clip(np.searchsorted(c[1:-1], y, side="right"), 0, self.seg.K - 1)
        for k in range(1, self.seg.K):  # y == c_k belongs to piece k (right); move it left if that one is dense
            if br[k - 1] == "dense":
                j[y == c[k]] = k - 1
        return j

    def kinetics(self, y, nu):
        """Kinetic functions at heights ``y`` with each piece's own g0 branch (so a point on a piece is never
        evaluated with the other branch because nu = nu_f holds there only to the collocation tolerance)."""
        y, nu = np.atleast_1d(y), np.atleast_1d(nu)
        j = self.piece(y)
        ds = {jj: self.seg.parts[jj].kin(nu[j == jj]) for jj in np.unique(j)}
        out = {}
        for key, v0 in next(iter(ds.values())).items():
            if np.ndim(v0) == 0 or np.shape(v0) != np.shape(nu[j == next(iter(ds))]):
                out[key] = v0
                continue
            arr = np.empty(nu.shape)
            for jj, d in ds.items():
                arr[j == jj] = d[key]
            out[key] = arr
        return out

    def sol(self, y, nu=0):
        y = np.atleast_1d(np.asarray(y, float))
        c, ell = self.c, self.ell
        j = self.piece(y)
        out = np.empty((4, y.size))
        for jj in np.unique(j):
            m = j == jj
            out[:, m] = self.raw.sol((y[m] - c[jj]) / ell[jj], nu)[4 * jj:4 * jj + 4] / ell[jj] ** nu
        return out
