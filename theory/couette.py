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
  mirrored (``symmetric=False`` solves the full gap with all six conditions instead; the tests compare that
  unconstrained solution with its own reflection).
* Strategies.  :func:`solve` is a short driver over named strategies, each returning the same
  :class:`Attempt` record (solution or None, a status key of :data:`TERMINATION_MESSAGES`, details, solves,
  path): ``direct`` (from the homogeneous simple-shear solution, nu = nu_bar, linear u, q = 0: exact for
  neutral walls), ``continue_H`` (wide gaps, from H = 40), ``continue_e`` (from nearly elastic spheres e = 0.99,
  adaptive steps, secant predictor), ``continue_lambda`` (a homotopy lambda scales the wall terms from neutral
  walls, lambda = 0, to the requested ones), then ``polish`` (exact kinetic functions at the requested
  tolerance) and ``error_estimate`` (re-solve on the doubled mesh).  Budgets are counts of collocation solves
  and mesh nodes, never seconds, so an outcome does not depend on the machine's load.
* No threshold refusal.  A solution that passes its checks is returned with its slip u_w, its bulk shear
  1 - 2 u_w and the flag ``near_perfect_slip`` (bulk shear below ``near_slip`` of the wall speed); near
  perfect slip its linear stability is computed (:mod:`theory.stability`: the largest growth rate of the
  time-dependent 1-D equations linearized about it).  A failure says its kind: ``numerical`` (which strategy
  failed and how) or ``physical`` (with the evidence: e = 1 has no dissipation; or the continuation branch
  turned linearly unstable, growth rate > 0, before reaching the requested parameters).
* Non-smooth right-hand side: g0 of (4.28)-(4.29) is only C^1 at nu = nu_m and L of (6.6) has a max, so the
  RHS has derivative jumps there; the final solves put mesh nodes exactly at these heights (located on the
  current solution) and tighten the tolerance in stages, so the collocation keeps its order.  Torquato's g0
  (4.27) has a jump of g0' at nu_f = 0.49, so nu' itself jumps there: where the solution crosses nu_f the
  polish solves a multipoint problem (:class:`theory.couette_problem.Segmented`): the gap split at the
  crossing heights, which are unknowns, each piece with its own smooth g0 branch, continuity of
  (nu, Q, M, U) and nu = nu_f at every crossing.
* Collocation: scipy.integrate.solve_bvp (4th-order Lobatto IIIA collocation, adaptive mesh).

Every result carries its own checks (ODE residual of the physical equations (6.7)-(6.10) when the solution
is substituted back, condition residuals with each wall's own values, mass error, symmetry error, a
mesh-refinement error estimate, collocation solves, wall time for information only).  A result is
``converged`` only if those checks pass; otherwise ``message`` says why and no profile arrays are returned.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.special import expit

from theory.couette_checks import CHECK_LIMITS, checks_pass, physical_checks
from theory.couette_problem import (ZCLIP, Kinetics, Problem, Segmented, SegmentedSolution, bvp, march,
                                    remesh, with_kinks)
from theory.packing import NU_M, NU_RCP
from theory.walls import SQRT_PI_2, WALL_MODELS, Wall

__all__ = ["solve", "homogeneous", "CouetteSolution", "Attempt", "TERMINATION_MESSAGES", "FAILURE_KINDS",
           "physical_checks", "checks_pass", "CHECK_LIMITS", "Kinetics", "NU_S_DEFAULT", "NEAR_SLIP_BULK_SHEAR"]

NU_S_DEFAULT = NU_RCP
#: a solution whose bulk shear 1 - 2 u_w is below this fraction of the wall speed is flagged near perfect slip
NEAR_SLIP_BULK_SHEAR = 1e-2
#: strategy settings: start of the e-path, first relative steps, path tolerance and node caps, budgets in
#: collocation solves per path (work, not seconds), the gap the H-path starts from
_TUNE = {"e_start": 0.99, "step0_e": 0.5, "step0_lam": 0.1, "step0_H": 0.25, "tol_path": 1e-4,
         "path_nodes": 500, "direct_nodes": 300, "max_solves": 120, "H0": 40.0, "tabulate": True,
         "table_nodes": 1001,
         "polish_nodes": 100, "direct_tol": 1e-5}

#: why a solve ended: status key -> message (the way scipy's _bvp.py reports TERMINATION_MESSAGES)
TERMINATION_MESSAGES = {
    "converged": "converged",
    "elastic": "elastic spheres (e = 1): no collisional dissipation and (6.19) no wall dissipation, so the shear "
               "work heats the flow without bound; no steady state exists",
    "direct_failed": "the direct solve from the homogeneous guess failed",
    "start_failed": "the start of the continuation path could not be solved",
    "path_stalled": "the continuation step fell below 1e-4 of the span",
    "path_budget": "the continuation used its budget of collocation solves",
    "polish_failed": "polishing at the requested tolerance failed",
    "checks_failed": "a solution was found but its self-checks failed",
    "unstable_branch": "the steady branch followed by continuation is linearly unstable (largest growth rate > 0) "
                       "where the continuation stopped: evidence that no stable steady flow is reached",
}
#: failure kind of each status: "physical" needs evidence (an analytic argument or a stability computation)
FAILURE_KINDS = {k: ("physical" if k in ("elastic", "unstable_branch") else "numerical")
                 for k in TERMINATION_MESSAGES if k != "converged"}


@dataclass
class Attempt:
    """What one strategy returns: the solution (or None) of ``problem``, a status key of
    :data:`TERMINATION_MESSAGES`, details, collocation solves used, the continuation path."""

    strategy: str
    sol: Any = None
    status: str = "converged"
    detail: str = ""
    solves: int = 0
    path: list = field(default_factory=list)
    problem: Any = None
    at_tol: bool = False  # already solved with the exact kinetic functions at the requested tolerance
    tol: float = float("nan")  # tolerance the solution was obtained at (polish)
    last: Any = None  # continuation: (parameter, solution) of the last point reached

    @property
    def ok(self) -> bool:
        return self.sol is not None

    def describe(self) -> str:
        s = f"{self.strategy}: {TERMINATION_MESSAGES.get(self.status, self.status)}"
        return s + (f" ({self.detail})" if self.detail else "")


# ----------------------------------------------------------------------------------------------------
# result object
# ----------------------------------------------------------------------------------------------------
@dataclass
class CouetteSolution:
    """Outcome of :func:`solve`.  Profile arrays are ``None`` unless ``converged``.

    ``status``: key of :data:`TERMINATION_MESSAGES`; ``failure_kind``: "" (converged), "numerical" or
    "physical"; ``bulk_shear`` = u(H) - u(0) = 1 - 2 u_w; ``near_perfect_slip``: bulk_shear below the
    ``near_slip`` threshold; ``growth_rate``: largest real part of the linear-stability spectrum
    (:mod:`theory.stability`, in V/d; NaN if not computed), ``stability`` its details."""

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
    status: str = ""
    failure_kind: str = ""
    bulk_shear: float = float("nan")
    near_perfect_slip: bool = False
    growth_rate: float = float("nan")
    stability: dict = field(default_factory=dict)
    _sampler: Any = field(default=None, repr=False)
    _sol: Any = field(default=None, repr=False)  # the scaled problem's solution (physical heights)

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
                   "nu_0": self.nu_0, "T_0": self.T_0, "iterations": self.iterations, "wall_time": self.wall_time,
                   "bulk_shear": self.bulk_shear, "growth_rate": self.growth_rate}
        scalars.update({f"check_{k}": v for k, v in self.checks.items()})
        scalars["checks"] = dict(self.checks)
        attrs = {"model": "kinetic theory Couette BVP (thesis 6.1)", "wall": self.parameters["wall"],
                 "parameters": dict(self.parameters), "converged": bool(self.converged), "message": self.message,
                 "status": self.status, "near_perfect_slip": bool(self.near_perfect_slip),
                 "bulk_shear": float(self.bulk_shear), "growth_rate": float(self.growth_rate)}
        prov = {"generator": "theory.couette.solve", "parameters": dict(self.parameters)}
        return Profile(source="theory", fields=fields, scalars=scalars, attrs=attrs, provenance=prov)

    def write(self, path):
        """Write as a theory profile via :func:`theory.profiles.write_profile` (only if converged)."""
        from theory.profiles import write_profile

        return write_profile(path, self.to_profile())


# ----------------------------------------------------------------------------------------------------
# input validation
# ----------------------------------------------------------------------------------------------------
def _number(name, v, allowed):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number in {allowed}, got {v!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} must be a finite number in {allowed}, got {v!r}")
    return v


def _validate(e, psi, nu_bar, H, wall, nu_s, tol):
    """Checked (e, psi, nu_bar, H, nu_s); ValueError naming the parameter and its allowed range."""
    e = _number("e", e, "(0, 1]")
    psi = _number("psi", psi, "(0, pi/2)")
    nu_s = _number("nu_s", nu_s, f"(0, {NU_RCP}]")
    nu_bar = _number("nu_bar", nu_bar, f"(0, nu_s) = (0, {nu_s})")
    H = _number("H", H, "(0, inf)")
    if not 0.0 < e <= 1.0:
        raise ValueError(f"e (coefficient of restitution) must lie in (0, 1], got {e}")
    if not 0.0 < psi < np.pi / 2:
        raise ValueError(f"psi (bumpiness angle, rad) must lie in (0, pi/2), got {psi}")
    if not 0.0 < nu_s <= NU_RCP:
        raise ValueError(f"nu_s must lie in (0, {NU_RCP}] (the correlation length (4.53) diverges at nu_rcp = "
                         f"{NU_RCP}), got {nu_s}")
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
# the case being solved
# ----------------------------------------------------------------------------------------------------
@dataclass
class _Case:
    """Everything the strategies share: parameters, the exact and the tabulated problem, budgets."""

    params: dict
    max_nodes: int
    continuation: bool
    prob: Problem = None
    fast: Problem = None
    accurate: Problem = None

    def __post_init__(self):
        self.prob = self.problem_at(self.params["e"], tabulated=False)
        self.fast = self.problem_at(self.params["e"], tabulated=_TUNE["tabulate"])
        self.accurate = self.problem_at(self.params["e"], tabulated="spline") if self.torquato else self.fast

    def problem_at(self, e, H=None, tabulated=True) -> Problem:
        """The scaled problem at restitution ``e`` (and gap ``H``), with the case's other parameters."""
        p = self.params
        kin = Kinetics(e, nu_s=p["nu_s"], nu_m=p["nu_m"], g0=p["g0"])
        w = Wall(p["wall"], e, p["psi"], slip_a=p["slip_a"], slip_b=p["slip_b"],
                 dissipation_prefactor=p["dissipation_prefactor"])
        pr = Problem(kin, w, p["nu_bar"], p["H"] if H is None else H, p["symmetric"])
        if not tabulated:
            return pr
        # Torquato's g0 jumps in g0' at nu_f: the search (direct solve, continuation) uses the linear table, which
        # smooths that jump over one table step; the polish uses splines on each side (or on each branch)
        return pr.tabulate(_TUNE["table_nodes"], spline=tabulated == "spline" or not self.torquato)

    @property
    def torquato(self) -> bool:
        return str(self.params["g0"]).lower() in ("torquato", "t")

    @property
    def tol(self) -> float:
        return self.params["tol"]


# ----------------------------------------------------------------------------------------------------
# strategies: each returns an Attempt (or None where it does not apply)
# ----------------------------------------------------------------------------------------------------
def _direct_solve(pr: Problem, tol, nodes, lam=1.0):
    ym = pr.initial_mesh()
    Yd, pd = pr.guess(ym, lam)
    return bvp(pr, ym, Yd, pd, lam, tol, nodes)


def direct(case: _Case) -> Attempt:
    """Direct solve from the homogeneous simple-shear guess (exact kinetics if the RHS is not tabulable)."""
    fast = case.fast
    tol_d = max(case.tol, _TUNE["direct_tol"]) if fast.table is not None else max(case.tol, 1e-7)
    nodes = _TUNE["direct_nodes"] if fast.table is not None else 1000
    sol, msg = _direct_solve(fast, tol_d, nodes)
    return Attempt("direct", sol, "converged" if sol is not None else "direct_failed", "" if sol else msg, 1,
                   problem=fast, at_tol=sol is not None and tol_d == case.tol and fast.table is None)


def _path_attempt(strategy, result, pr) -> Attempt:
    sol, path, status, msg, k, last = result
    st = {"done": "converged", "stalled": "path_stalled", "budget": "path_budget"}[status]
    a = Attempt(strategy, sol, st, "" if sol is not None else msg, k, path, pr)
    a.last = last  # (parameter value, solution) of the last point reached
    return a


def _lambda_path(case: _Case, pr: Problem, strategy="continue_lambda") -> Attempt:
    s0, m0 = _direct_solve(pr, 1e-5, 2000, lam=0.0)
    if s0 is None:
        return Attempt(strategy, None, "start_failed", f"neutral-wall (homogeneous) problem: {m0}", 1, problem=pr)
    res = march(lambda t: (pr, t), 0.0, 1.0, s0, _TUNE["tol_path"], _TUNE["path_nodes"], "lambda",
                _TUNE["step0_lam"], max_solves=_TUNE["max_solves"])
    a = _path_attempt(strategy, res, pr)
    a.solves += 1
    return a


def continue_lambda(case: _Case) -> Attempt:
    """Homotopy in the wall strength lambda (u_w -> lambda u_w, q_w -> lambda q_w) from neutral walls."""
    return _lambda_path(case, case.fast)


def continue_e(case: _Case) -> Attempt | None:
    """Continuation in e from nearly elastic spheres (e = 0.99), where the direct solve is easy."""
    e0, p = _TUNE["e_start"], case.params
    if not p["e"] < e0 or p["wall"] == "neutral":
        return None
    pr0 = case.problem_at(e0)
    s0, _ = _direct_solve(pr0, max(case.tol, 1e-5), _TUNE["direct_nodes"] if pr0.table is not None else 1000)
    solves, path = 1, []
    if s0 is None:
        a0 = _lambda_path(case, pr0, "continue_e")
        s0, solves, path = a0.sol, solves + a0.solves, a0.path
        if s0 is None:
            return Attempt("continue_e", None, "start_failed", f"at e = {e0}: {a0.describe()}", solves, path, pr0)
    res = march(lambda t: (case.problem_at(t), 1.0), e0, p["e"], s0, _TUNE["tol_path"], _TUNE["path_nodes"], "e",
                _TUNE["step0_e"], max_solves=_TUNE["max_solves"])
    a = _path_attempt("continue_e", res, case.fast)
    a.solves += solves
    a.path = path + a.path
    return a


def continue_H(case: _Case) -> Attempt | None:
    """Wide gaps: continuation in the gap from H = 40 (itself solved by the full strategy)."""
    p, H0 = case.params, _TUNE["H0"]
    if not p["H"] > H0:
        return None
    kw = {k: p[k] for k in ("slip_a", "slip_b", "dissipation_prefactor", "g0", "nu_s", "nu_m", "symmetric")}
    base = solve(p["e"], p["psi"], p["nu_bar"], H0, p["wall"], tol=1e-7, max_nodes=case.max_nodes,
                 error_estimate=False, stability=False, **kw)
    if not (base.converged and base._sol is not None):
        return Attempt("continue_H", None, "start_failed", f"at H = {H0}: {base.message}", base.iterations)
    res = march(lambda t: (case.problem_at(p["e"], H=t, tabulated=False), 1.0), H0, p["H"], base._sol,
                _TUNE["tol_path"], 4 * _TUNE["path_nodes"], "H", _TUNE["step0_H"], max_solves=_TUNE["max_solves"],
                stretch=True)
    a = _path_attempt("continue_H", res, case.prob)
    a.solves += base.iterations
    return a


#: the order in which the strategies are tried until one finds a solution
STRATEGIES = (direct, continue_H, continue_e, continue_lambda)


# ----------------------------------------------------------------------------------------------------
# polish, assemble, error estimate
# ----------------------------------------------------------------------------------------------------
def _views(pr, raw):
    """(base problem, solution in physical heights) of a single-piece or segmented solution."""
    if isinstance(pr, Segmented):
        return pr.base, SegmentedSolution(pr, raw)
    return pr, raw


def _residuals_pass(c) -> bool:
    return all(c[k] <= CHECK_LIMITS[k] for k in ("ode_residual", "bc_residual", "mass_error"))


def _tighten_on_table(case: _Case, found: Attempt):
    """A path solution tightened cheaply on the tabulated problem (direct solutions are already tight)."""
    sol = found.sol
    if found.strategy == "direct" or case.fast.table is None:
        return sol, 0
    xt = remesh(case.fast, sol, 100)
    st, _ = bvp(case.fast, xt, sol.sol(xt), sol.p, 1.0, 1e-6, 2000)
    return (st if st is not None else sol), 1


def polish(case: _Case, found: Attempt):
    """Exact kinetic functions on a fresh mesh with nodes at the kinks, the tolerance tightened in stages
    (x1/100 to the requested one, then x1/10 down to 1e-10 while the residual self-checks of the physical
    equations are not met: solve_bvp's tolerance is an RMS, the checks a max).  Where Torquato's g0 is used
    and the solution crosses nu_f, the multipoint problem of the split gap is solved instead.
    Returns (Attempt with ``tol`` set, assembled CouetteSolution or None)."""
    sol, solves = _tighten_on_table(case, found)
    pr, at_tol, raw = case.prob, found.at_tol, sol
    if case.accurate.table is not None:
        pr = case.accurate  # the spline table (relative error ~1e-9); the checks use the exact functions
    split = Segmented.from_solution(case.prob, sol) if case.torquato else None
    if split is not None:
        pr, mesh, Y, p = split
        if case.fast.table is not None:
            for part in pr.parts:
                part.tabulate(_TUNE["table_nodes"], spline=True)
        at_tol, raw = False, None
    else:
        mesh = remesh(pr, sol, _TUNE["polish_nodes"])
    tol_k = case.tol if at_tol else max(case.tol, 1e-7)
    first = True
    while True:
        if not (first and at_tol):
            if raw is not None:
                mesh = pr.kink_mesh(raw, mesh) if isinstance(pr, Segmented) else with_kinks(pr, raw, mesh)
                Y, p = raw.sol(mesh), raw.p
            new, msg = bvp(pr, mesh, Y, p, 1.0, tol_k, case.max_nodes)
            solves += 1
            if new is None:
                return Attempt("polish", None, "polish_failed", f"at tol = {tol_k:g}: {msg}", solves, problem=pr), None
            raw = new
        first = False
        mesh = raw.x
        if tol_k > case.tol:  # staged tightening: the kinks move a little between stages, re-insert them
            tol_k = max(case.tol, tol_k / 100.0)
            continue
        out = _assemble(case, pr, raw)
        if _residuals_pass(out.checks) or tol_k / 10.0 < 1e-10:
            break
        tol_k /= 10.0
    a = Attempt("polish", raw, "converged", "", solves, problem=pr, tol=tol_k)
    out.checks["tol_used"] = tol_k
    out.checks["n_pieces"] = pr.K if isinstance(pr, Segmented) else 1
    return a, out


def _fields(prob: Problem, sol, sigma):
    """Sampler y -> physical fields and derivatives (mirrored onto the full gap in the symmetric mode)."""
    H, nu_bar, nu_s, s = prob.H, prob.nu_bar, prob.nu_s, np.sqrt(sigma)
    kinetics = getattr(sol, "kinetics", None)  # a segmented solution: each piece with its own g0 branch

    def half(yh):
        Yv, dY = sol.sol(yh), sol.sol(yh, 1)
        sg = expit(np.minimum(np.maximum(Yv[0], -ZCLIP), ZCLIP))
        nu = nu_s * sg
        k = prob.kin(nu) if kinetics is None else kinetics(yh, nu)
        return dict(nu=nu, dnu=nu_s * sg * (1 - sg) * dY[0], u=s * Yv[3], du=s * dY[3], q=sigma ** 1.5 * Yv[1],
                    dq=sigma ** 1.5 * dY[1], M=Yv[2], dM=dY[2], T=sigma / k["f1"], k=k)

    def sampler(y):
        y = np.asarray(y, float)
        if not prob.sym:
            d = half(y)
        else:
            m = y > H / 2
            d = half(np.where(m, H - y, y))
            sgn = np.where(m, -1.0, 1.0)
            d["dnu"], d["q"] = sgn * d["dnu"], sgn * d["q"]
            d["u"] = np.where(m, 1.0 - d["u"], d["u"])
            d["M"] = np.where(m, nu_bar * H - d["M"], d["M"])
        d["du_dy"] = d["du"]
        return d

    return sampler


def _assemble(case: _Case, pr, raw, checks=True) -> CouetteSolution:
    """The physical solution of a scaled one, with its self-checks (``checks``)."""
    prob, sol = _views(pr, raw)
    H, w = prob.H, prob.wall
    sigma = float(prob.sigma_of(sol))
    tau = float(np.exp(sol.p[0])) * sigma
    sampler = _fields(prob, sol, sigma)
    y = np.concatenate([sol.x, H - sol.x[::-1][1:]]) if prob.sym else sol.x
    d = sampler(y)
    out = CouetteSolution(False, "", case.params, y=y, nu=d["nu"], u=d["u"], T=d["T"], q=d["q"], du_dy=d["du"],
                          sigma=sigma, tau=tau, _sampler=sampler, _sol=sol)
    uw = [float(w.slip_velocity(d["nu"][sl], d["T"][sl], tau, sigma, d["k"]["f2"][sl], d["k"]["g0"][sl])[0])
          for sl in (slice(0, 1), slice(-1, None))]
    out.u_slip_bottom, out.u_slip_top, out.u_w = uw[0], uw[1], 0.5 * (uw[0] + uw[1])
    out.nu_0, out.T_0 = float(d["nu"][0]), float(d["T"][0])
    out.bulk_shear = float(d["u"][-1] - d["u"][0])
    if not checks:
        return out
    xs = sol.x
    yi = (xs[:-1, None] + np.array([0.25, 0.5, 0.75])[None, :] * np.diff(xs)[:, None]).ravel()
    if prob.sym:
        yi = np.concatenate([yi, H - yi])
    out.checks = physical_checks(sampler, y, yi, sigma, tau, w, prob.nu_bar, H)
    out.checks["n_nodes"] = int(sol.x.size)
    dnu = np.diff(d["nu"][: (y.size + 1) // 2])
    out.checks["nu_monotone_half_gap"] = bool(np.all(dnu >= -1e-12) or np.all(dnu <= 1e-12))
    return out


def estimate_error(case: _Case, pol: Attempt, out: CouetteSolution) -> Attempt:
    """Mesh-refinement error estimate: re-solve on the doubled mesh, max relative change of nu, u, T."""
    raw, pr = pol.sol, pol.problem
    xm = np.sort(np.concatenate([raw.x, 0.5 * (raw.x[1:] + raw.x[:-1])]))
    s3, msg = bvp(pr, xm, raw.sol(xm), raw.p, 1.0, pol.tol, case.max_nodes)
    if s3 is None:
        out.checks["mesh_error"] = float("inf")
        return Attempt("error_estimate", None, "polish_failed", f"doubled mesh: {msg}", 1, problem=pr)
    prob3, sol3 = _views(pr, s3)
    b = _fields(prob3, sol3, float(prob3.sigma_of(sol3)))(out.y)  # the refined solution at out's heights
    a = {"nu": out.nu, "u": out.u, "T": out.T}  # out's own values there
    out.checks["mesh_error"] = float(max(np.max(np.abs(a[k] - b[k])) / np.max(np.abs(b[k])) for k in ("nu", "u", "T")))
    return Attempt("error_estimate", s3, "converged", "", 1, problem=pr)


# ----------------------------------------------------------------------------------------------------
# outcome
# ----------------------------------------------------------------------------------------------------
def _failure(case: _Case, status, detail, solves, t0, path=()) -> CouetteSolution:
    msg = TERMINATION_MESSAGES[status] + (f": {detail}" if detail else "")
    kind = FAILURE_KINDS[status]
    return CouetteSolution(False, f"{kind} failure: {msg}", case.params, iterations=solves,
                           wall_time=time.perf_counter() - t0, path=list(path), status=status, failure_kind=kind)


def _path_end(a: Attempt) -> str:
    q = a.path[-1]
    return (f"{a.strategy} stopped at e = {q['e']:.4g}, H = {q['H']:.4g}, lambda = {q['lam']:.4g} (slip velocity "
            f"u_w = {q['u_w']:.4f}, wall concentration nu_0 = {q['nu_0']:.4g}, core concentration nu_max = "
            f"{q['nu_max']:.4g}, stress ratio {q['stress_ratio']:.4g})")


def _branch_stability(case: _Case, attempts):
    """Growth rate of the last steady solution reached along the e-path (None if there is none)."""
    from theory.stability import growth_rate

    a = next((a for a in attempts if a and a.strategy == "continue_e" and a.last is not None), None)
    if a is None or not a.path:
        return None
    e_last, sol = a.last
    sub = _Case(dict(case.params, e=float(e_last)), case.max_nodes, False)
    try:
        return float(e_last), growth_rate(_assemble(sub, sub.fast, sol, checks=False))["growth_rate"]
    except (ValueError, np.linalg.LinAlgError, FloatingPointError):
        return None


def _no_solution(case: _Case, attempts, solves, t0) -> CouetteSolution:
    """Failure when no strategy found a solution: numerical, unless the branch is shown to be unstable."""
    tried = [a for a in attempts if a is not None]
    path = [q for a in tried for q in a.path]
    detail = "; ".join([a.describe() for a in tried] + [_path_end(a) for a in tried if a.path])
    st = _branch_stability(case, tried) if case.continuation else None
    if st is not None and st[1] > 0:
        return _failure(case, "unstable_branch", f"at e = {st[0]:.4g} the growth rate is {st[1]:.3g} V/d; "
                        + detail, solves, t0, path)
    if st is not None:
        detail += f"; the last steady solution on the e-path (e = {st[0]:.4g}) is linearly stable (growth rate " \
                  f"{st[1]:.3g} V/d), so no physical cause is shown"
    status = tried[-1].status if tried else "direct_failed"
    return _failure(case, status, detail, solves, t0, path)


def _finish(case: _Case, out, found: Attempt, solves, t0, near_slip, stability) -> CouetteSolution:
    out.iterations, out.wall_time = solves, time.perf_counter() - t0
    out.path = list(found.path)
    out.checks.update(wall_time=out.wall_time, iterations=solves, nfev=case.prob.nfev, njev=case.prob.njev)
    bad = checks_pass(out.checks, case.params["nu_s"])
    if not out.checks.get("mesh_error", 0.0) <= 1e-4:
        bad.append(f"mesh_error = {out.checks.get('mesh_error'):.3g} > 1e-4")
    if bad:
        return _failure(case, "checks_failed", "; ".join(bad), solves, t0, out.path)
    out.near_perfect_slip = bool(out.bulk_shear < near_slip)
    out.converged, out.status = True, "converged"
    if stability is True or (stability == "auto" and out.near_perfect_slip):
        from theory.stability import growth_rate

        try:
            out.stability = growth_rate(out)
            out.growth_rate = float(out.stability["growth_rate"])
        except (ValueError, np.linalg.LinAlgError) as exc:  # the steady solution stands; say why no rate
            out.stability = {"error": f"{type(exc).__name__}: {exc}"}
    how = {"direct": " (direct solve)"}.get(found.strategy, f" (via continuation in {found.strategy[9:]})")
    note = ""
    if out.near_perfect_slip:
        note = (f"; near perfect slip: u_w = {out.u_w:.5f}, bulk shear 1 - 2 u_w = {out.bulk_shear:.3g} < "
                f"{near_slip:g}" + (f", growth rate {out.growth_rate:.3g} V/d" if np.isfinite(out.growth_rate) else ""))
    out.message = "converged" + how + note
    return out


# ----------------------------------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------------------------------
def solve(e, psi, nu_bar, H=18.0, wall="richman", *, slip_a=None, slip_b=None,
          dissipation_prefactor=SQRT_PI_2, g0="thesis", nu_s=NU_S_DEFAULT, nu_m=NU_M, tol=1e-7,
          max_nodes=20000, symmetric=True, continuation=True, error_estimate=True,
          near_slip=NEAR_SLIP_BULK_SHEAR, stability="auto") -> CouetteSolution:
    """Solve the Couette BVP (6.7)-(6.14), (6.17)-(6.18) for one case.

    Parameters: ``e`` in (0, 1]; ``psi`` in (0, pi/2) [rad]; ``nu_bar`` in (0, nu_s); ``H`` > 0 (gap in d);
    ``wall`` in ("richman", "corrected", "neutral"); ``slip_a``, ``slip_b``: coefficients of (6.29) (None: the
    thesis's pi/5 fit 7.3, 8.6, with a warning away from psi = pi/5); ``dissipation_prefactor``: prefactor of
    the wall dissipation in (6.19) (printed sqrt(pi/2)); ``g0``: radial distribution function of
    :func:`theory.kinetic.functions`; ``tol``: collocation tolerance; ``max_nodes``: mesh-node budget;
    ``symmetric``: solve on the half gap and mirror (default) or on the full gap; ``continuation``: allow
    the continuation strategies; ``error_estimate``: re-solve on a doubled mesh; ``near_slip``: flag
    threshold of the bulk shear 1 - 2 u_w; ``stability``: compute the linear-stability growth rate
    (True), never (False) or when flagged near perfect slip ("auto").

    Returns a :class:`CouetteSolution`; invalid input raises ``ValueError`` naming the parameter and range.
    """
    from theory.walls import slip_fit

    t0 = time.perf_counter()
    e, psi, nu_bar, H, nu_s = _validate(e, psi, nu_bar, H, wall, nu_s, tol)
    slip_a, slip_b = slip_fit(wall, psi, slip_a, slip_b)
    params = dict(e=e, psi=psi, nu_bar=nu_bar, H=H, wall=wall, slip_a=slip_a, slip_b=slip_b,
                  dissipation_prefactor=float(dissipation_prefactor), g0=g0, nu_s=nu_s, nu_m=float(nu_m),
                  tol=float(tol), symmetric=bool(symmetric), near_slip=float(near_slip))
    case = _Case(params, int(max_nodes), bool(continuation))
    if e == 1.0:
        return _failure(case, "elastic", "", 0, t0)
    attempts, solves = [], 0
    for strategy in (STRATEGIES if continuation else STRATEGIES[:1]):
        a = strategy(case)
        attempts.append(a)
        solves += a.solves if a else 0
        if a and a.ok:
            break
    else:
        return _no_solution(case, attempts, solves, t0)
    found = attempts[-1]
    pol, out = polish(case, found)
    solves += pol.solves
    if not pol.ok:
        return _failure(case, pol.status, pol.detail, solves, t0, found.path)
    if error_estimate:
        solves += estimate_error(case, pol, out).solves
    return _finish(case, out, found, solves, t0, near_slip, stability)


def homogeneous(e, nu_bar, H=18.0, *, g0="thesis", nu_s=NU_S_DEFAULT, nu_m=NU_M) -> dict:
    """Homogeneous simple-shear solution at nu_bar with shear rate 1/H (the neutral-wall Couette solution):
    T = L f2/(f3 H^2) with L = max(1, (L*^2 f3/f2)^(1/3)) (the fixed point of (4.52)), sigma = f1 T,
    tau = f2 T^(1/2)/H.  Elastic spheres (e = 1) have no such state (f3 = 0): ValueError."""
    _validate(e, 0.5, nu_bar, H, "neutral", nu_s, 1e-6)
    if float(e) == 1.0:
        raise ValueError("e = 1 (elastic spheres): no dissipation, no steady homogeneous shear state; "
                         "allowed range of e here is (0, 1)")
    kin = Kinetics(e, nu_s=nu_s, nu_m=nu_m, g0=g0)
    h = Problem(kin, Wall("neutral", e, 0.5), nu_bar, H, True).homogeneous()
    T = h["L"] * h["f2"] / (h["f3"] * H * H)
    return {"nu": nu_bar, "T": T, "sigma": h["f1"] * T, "tau": h["f2"] * np.sqrt(T) / H, "L": h["L"],
            "stress_ratio": h["r"], "du_dy": 1.0 / H}
