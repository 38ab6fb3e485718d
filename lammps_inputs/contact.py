r"""Frictionless linear spring-dashpot contact for the Couette scene, with the restitution made exact.

Groups (defined by :func:`group_commands`; the deck must use these names):

    flow    type 1  flowing spheres (integrated, e.g. ``fix nve/sphere``)
    bottom  type 2  glued spheres of the bottom wall (not integrated; at rest)
    top     type 3  glued spheres of the top wall (not integrated; ``fix move linear V 0 0 units box``)
    glued   types 2 3  both glued layers (glued-glued pairs are excluded from the neighbour list)

All spheres have diameter 1; flowing spheres density 1 (mass pi/6); glued spheres density
``Contact.rho_glued`` (about ``1 + sqrt(2)``, see below).

Contact law (``pair_style gran/hooke``, LAMMPS ``pair_gran_hooke.cpp``)::

    F_n = k_n delta n - m_eff gamma_n v_n,      m_eff = m_i m_j/(m_i + m_j)

with one global ``gamma_n``; ``xmu = 0`` (frictionless), no ``limit_damping``. The flat walls are
``fix wall/gran ... hooke`` with ``m_eff = m`` (the particle mass), hence their own ``gamma_n_wall``.

Why the glued density: a flow-flow collision has relative equation ``delta'' = -(2 k_n/m) delta - gamma_n delta'``;
a flow-glued one (glued sphere moved kinematically, infinitely massive in effect)
``delta'' = -(k_n/m) delta - (m_eff/m) gamma_n delta'``. The damping ratio (hence ``e``) is the same iff
``m_eff/m = 1/sqrt(2)``, i.e. glued density ``1 + sqrt(2)``; such contacts last ``sqrt(2)`` longer.

Why a calibration: LAMMPS's velocity Verlet evaluates the dashpot with the half-step velocity, so the
restitution of the discrete collision differs from ``exp(-gamma t_c/2)`` by O(dt/t_c), and it depends on
the phase of the contact onset within a step (two branches: the contact lasts n or n+1 steps).
:func:`replica_restitution` is an exact 1-D replica of that map (tests/test_restitution.py verifies it
collision by collision against LAMMPS). :func:`contact_model` root-finds ``gamma_n`` (flow-flow), the glued
mass ratio (flow-glued) and ``gamma_n_wall`` (flow-flat wall) so that the restitution *averaged over a
uniformly distributed onset phase* equals the requested ``e`` for the time step actually used; the
phase-to-phase spread is reported (``Contact.e_spread``), it is a property of ``dt`` (~ -2 ln(e) e / nc).

Measured limitation (tests/test_restitution.py): the calibration is for head-on (normal) collisions. With
a tangential relative velocity ``v_t`` the line of centres turns by ~ ``v_t t_c`` during the contact and the
energy-based restitution of a frictionless soft collision exceeds ``e`` by ~ ``(v_t/v_n) v_t t_c``
(e = 0.7, v_t = v_n = 1: +5e-3 at k_n = 2000, +6e-4 at k_n = 2e5). It is a finite-stiffness effect that
vanishes as ``t_c -> 0``, like ``1 - f_r``: one more reason for a stiff ``k_n``.

Stiffness: ``k_n`` is the softest value for which ``1 - f_r <= fr_tol`` everywhere on a given theory
profile (``f_r`` of Eqs. 4.23-4.24, in dimensionless form ``f_r = [1 + 6 G (pi T / k_n)^(1/2)]^-1``,
``theory.kinetic.f_r_temperature``), with the floor ``k_n >= kn_over_sigma_min * sigma_max``
(thesis: ``k_n / sigma > 1e5``).
"""
from __future__ import annotations

import math
import warnings as _warnings
from dataclasses import asdict, dataclass, field
from typing import Callable, Mapping

import numpy as np
from scipy.optimize import brentq

from theory.packing import NU_RCP

from .formats import SPHERE_MASS

__all__ = [
    "MASS", "GROUPS", "Contact", "gamma_from_e", "contact_duration", "replica_restitution",
    "collision_restitution", "fr_from_profile", "choose_kn", "contact_model",
    "group_commands", "property_commands", "motion_commands", "interaction_commands",
]

MASS = SPHERE_MASS              # mass of a flowing sphere (diameter 1, density 1), lammps_inputs.formats
RHO_GLUED_IDEAL = 1.0 + math.sqrt(2.0)
GROUPS = {"flow": "type 1", "bottom": "type 2", "top": "type 3", "glued": "type 2 3"}
N_PHASE = 512                   # onset phases averaged in the calibration (midpoint rule)


def gamma_from_e(e: float, kn: float, m_eff: float) -> float:
    """Continuous-time dashpot rate: ``gamma_n = -2 ln(e) sqrt(k_n/m_eff) / sqrt(pi^2 + ln^2 e)``."""
    L = math.log(e)
    return -2.0 * L * math.sqrt(kn / m_eff) / math.sqrt(math.pi ** 2 + L ** 2)


def contact_duration(kn: float, m_eff: float, gamma: float) -> float:
    """``t_c = pi / sqrt(k_n/m_eff - gamma^2/4)`` (continuous time)."""
    return math.pi / math.sqrt(kn / m_eff - 0.25 * gamma ** 2)


#: contact times (pi/omega) after which a collision still in contact counts as no rebound (replica_restitution)
CONTACT_TIMES_MAX = 50.0


def replica_restitution(omega2: float, c: float, dt: float, phases=None, max_steps: int = 100000) -> np.ndarray:
    """Restitution of one discrete LAMMPS collision, per onset phase (exact 1-D replica).

    Relative normal coordinate ``delta`` (overlap), equation ``delta'' = -omega2 delta - c delta'`` while
    ``delta > 0``, integrated as LAMMPS's velocity Verlet does (``fix nve``/``nve/sphere`` +
    ``gran/hooke`` or ``wall/gran``): half kick with the old force, drift, force from the new position
    and the *half-step* velocity, half kick. ``phases`` in [0, 1): the gap before the first overlapping
    step is ``phase * dt * w0`` (the result does not depend on ``w0``: the problem is linear).
    Returns ``-w_after / w_before``; 0 for a phase still in contact after ``CONTACT_TIMES_MAX`` undamped
    contact times (an overdamped dashpot, e.g. while a calibration brackets large ``c``: the overlap creeps
    back to zero and the pair never rebounds).
    """
    ph = (np.arange(N_PHASE) + 0.5) / N_PHASE if phases is None else np.asarray(phases, dtype=float)
    max_steps = min(max_steps, int(CONTACT_TIMES_MAX * math.pi / (math.sqrt(omega2) * dt)) + 10)
    w0 = 1.0
    d = -ph * dt * w0 - 1e-15 * dt * w0       # overlap at the start (a gap), one drift before contact
    v = np.full(ph.shape, w0)
    a = np.zeros(ph.shape)
    started = np.zeros(ph.shape, bool)
    done = np.zeros(ph.shape, bool)
    out = np.full(ph.shape, np.nan)
    for _ in range(max_steps):
        vh = v + 0.5 * dt * a
        d = d + dt * vh
        inc = d > 0.0
        a = np.where(inc, -omega2 * d - c * vh, 0.0)
        v = vh + 0.5 * dt * a
        started |= inc
        fin = started & ~inc & ~done
        out[fin] = -v[fin] / w0
        done |= fin
        if done.all():
            break
    out[~done] = 0.0
    return out


def collision_restitution(contact: "Contact", kind: str, phases=None) -> np.ndarray:
    """Replica restitution of a collision of ``kind`` in ``{"flow", "glued", "wall"}`` with ``contact``."""
    m = MASS
    if kind == "flow":
        return replica_restitution(2.0 * contact.kn / m, contact.gamma_n, contact.dt, phases)
    if kind == "glued":
        beta = contact.rho_glued / (1.0 + contact.rho_glued)
        return replica_restitution(contact.kn / m, beta * contact.gamma_n, contact.dt, phases)
    if kind == "wall":
        return replica_restitution(contact.kn / m, contact.gamma_n_wall, contact.dt, phases)
    raise ValueError(f"kind must be 'flow', 'glued' or 'wall' (got {kind!r})")


@dataclass(frozen=True)
class Contact:
    """Realized contact model. Times in d/V, stiffness in rho_p d V^2, gamma in V/d."""

    e: float                 # requested restitution (flow-flow = flow-glued = flow-flat wall)
    kn: float                # normal stiffness (pair and walls)
    gamma_n: float           # pair gran/hooke gamma_n (calibrated for dt)
    gamma_n_wall: float      # fix wall/gran hooke gamma_n (calibrated for dt)
    rho_glued: float         # density of glued spheres (calibrated; ideal 1 + sqrt 2)
    t_c: float               # flow-flow contact duration, continuous time, nominal dashpot
    dt: float                # time step = t_c / nc
    nc: float
    gamma_n_nominal: float   # continuous-time value for flow-flow (no calibration)
    calibrated: bool
    e_mean: dict             # replica restitution averaged over onset phase, per kind
    e_spread: dict           # replica (min, max) over onset phase, per kind
    why: str                 # how kn (and the dashpot) were chosen
    warnings: tuple = field(default_factory=tuple)
    mass_flow: float = MASS

    @property
    def mass_glued(self) -> float:
        return self.rho_glued * MASS

    def as_dict(self) -> dict:
        d = asdict(self)
        d["mass_glued"] = self.mass_glued
        d["warnings"] = list(self.warnings)
        return d


def fr_from_profile(profile: Mapping, g0: str = "thesis", nu_s: float = NU_RCP) -> Callable[[float], float]:
    """``kn -> max_y (1 - f_r)`` on a theory profile with ``nu`` and ``T`` (dimensionless, Eqs. 4.23-4.24)."""
    from theory.kinetic import f_r_temperature

    nu = np.asarray(profile["nu"], dtype=float)
    T = np.asarray(profile["T"], dtype=float)

    def fr_of_kn(kn: float) -> float:
        fr = f_r_temperature(nu, T, K=kn, d=1.0, rho_p=1.0, nu_s=nu_s, g0=g0)
        return float(np.nanmax(1.0 - fr))

    return fr_of_kn


def choose_kn(fr_of_kn: Callable[[float], float], fr_tol: float, kn_lo: float = 1.0, kn_hi: float = 1e12) -> float:
    """Softest ``kn`` with ``fr_of_kn(kn) <= fr_tol`` (``1 - f_r`` decreases with ``kn``); bisection in log kn."""
    if not (0.0 < fr_tol < 1.0):
        raise ValueError(f"fr_tol must be in (0, 1) (got {fr_tol})")
    if fr_of_kn(kn_hi) > fr_tol:
        raise ValueError(f"no kn <= {kn_hi:g} gives 1 - f_r <= fr_tol = {fr_tol}")
    if fr_of_kn(kn_lo) <= fr_tol:
        return kn_lo
    f = lambda lk: fr_of_kn(math.exp(lk)) - fr_tol
    lk = brentq(f, math.log(kn_lo), math.log(kn_hi), xtol=1e-10, rtol=1e-12)
    kn = math.exp(lk)
    while fr_of_kn(kn) > fr_tol:        # make sure we are on the safe side of the root
        kn *= 1.0 + 1e-9
    return kn


def _calibrate(target: float, fun: Callable[[float], float], x0: float) -> float:
    """Root of mean-restitution(x) = target, bracketing around x0 (restitution decreases with x)."""
    g = lambda x: fun(x) - target
    lo, hi = 0.5 * x0, 2.0 * x0
    for _ in range(40):
        if g(lo) > 0 > g(hi):
            break
        if g(lo) <= 0:
            lo *= 0.5
        if g(hi) >= 0:
            hi *= 2.0
    else:
        raise ValueError(f"no dashpot gives the restitution {target:g} at this time step (restitution "
                         f"{fun(lo) + 0:.3g} .. {fun(hi) + 0:.3g} over gamma {lo:.3g} .. {hi:.3g}): use a larger nc")
    return brentq(g, lo, hi, xtol=1e-13 * x0, rtol=1e-13)


def contact_model(e: float, kn: float | None = None, nc: float = 50, fr_tol: float = 0.01,
                  kn_over_sigma_min: float = 1e5, sigma: float | None = None,
                  fr_of_kn: Callable[[float], float] | None = None, profile: Mapping | None = None,
                  calibrate: bool = True, kn_default: float = 2e5) -> Contact:
    """The contact model for restitution ``e``.

    kn: None = the softest kn with ``max(1 - f_r) <= fr_tol`` (needs ``fr_of_kn`` or a theory ``profile``
    with ``nu``, ``T``), raised to ``kn_over_sigma_min * sigma`` if ``sigma`` (the largest normal stress) is
    given; with neither, the thesis value ``kn_default`` (2e5) is used and ``why`` says so.
    A given kn softer than those requirements is kept, with a warning (in ``warnings`` and ``why``).
    nc: t_c/dt. calibrate: root-find the dashpots so that the phase-averaged discrete restitution is ``e``.
    """
    if not (isinstance(e, (int, float)) and 0.0 < e < 1.0):
        raise ValueError(f"e must be in (0, 1) (got {e!r})")
    if not nc >= 10:
        raise ValueError(f"nc must be >= 10 (got {nc!r}); t_c/dt below 10 does not resolve a contact")
    if sigma is not None and not sigma > 0:
        raise ValueError(f"sigma must be > 0 (got {sigma!r})")
    if kn is not None and not kn > 0:
        raise ValueError(f"kn must be > 0 (got {kn})")
    if not kn_over_sigma_min > 0:
        raise ValueError(f"kn_over_sigma_min must be > 0 (got {kn_over_sigma_min!r})")
    if fr_of_kn is None and profile is not None:
        fr_of_kn = fr_from_profile(profile)
    warns: list[str] = []
    why: list[str] = []
    kn_fr = choose_kn(fr_of_kn, fr_tol) if fr_of_kn is not None else None
    kn_sig = kn_over_sigma_min * sigma if sigma is not None else None
    if kn is None:
        cands = [k for k in (kn_fr, kn_sig) if k is not None]
        if cands:
            kn = max(cands)
            if kn_fr is not None:
                why.append(f"softest kn with max(1 - f_r) <= {fr_tol}: {kn_fr:.6g}")
            if kn_sig is not None:
                why.append(f"floor kn >= {kn_over_sigma_min:g} * sigma_max = {kn_sig:.6g}")
            why.append(f"kn = {kn:.6g} (the larger)")
        else:
            kn = float(kn_default)
            why.append(f"no profile, fr_of_kn or sigma given: thesis value kn = {kn:g} used")
    else:
        why.append(f"kn = {kn:g} requested")
        if kn_fr is not None:
            fr = fr_of_kn(kn)
            why.append(f"max(1 - f_r) at this kn = {fr:.3g} (tolerance {fr_tol})")
            if fr > fr_tol:
                warns.append(f"requested kn = {kn:g} is softer than the f_r tolerance allows "
                             f"(1 - f_r = {fr:.3g} > {fr_tol}; softest admissible kn = {kn_fr:.6g})")
        if kn_sig is not None and kn < kn_sig:
            warns.append(f"requested kn = {kn:g} < kn_over_sigma_min * sigma = {kn_sig:.6g}")
    kn = float(kn)
    m = MASS
    g0 = gamma_from_e(e, kn, m / 2.0)
    t_c = contact_duration(kn, m / 2.0, g0)
    dt = t_c / nc
    beta0 = 1.0 / math.sqrt(2.0)          # m_eff/m for glued density 1 + sqrt 2
    if calibrate:
        gam = _calibrate(e, lambda c: float(np.mean(replica_restitution(2 * kn / m, c, dt))), g0)
        gw = _calibrate(e, lambda c: float(np.mean(replica_restitution(kn / m, c, dt))), g0 * beta0)
        beta = gw / gam
        if not 0.0 < beta < 1.0:
            raise RuntimeError(f"calibrated glued mass ratio {beta} outside (0, 1)")
        rho_g = beta / (1.0 - beta)
        why.append(f"dashpots calibrated for dt = t_c/{nc:g} on the exact velocity-Verlet replica "
                   f"(phase-averaged restitution = {e})")
    else:
        gam, gw, rho_g = g0, g0 * beta0, RHO_GLUED_IDEAL
        why.append("dashpots from the continuous-time formula (no calibration)")
    c = Contact(e=float(e), kn=kn, gamma_n=gam, gamma_n_wall=gw, rho_glued=rho_g, t_c=t_c, dt=dt, nc=float(nc),
                gamma_n_nominal=g0, calibrated=bool(calibrate), e_mean={}, e_spread={},
                why="; ".join(why + [f"WARNING: {w}" for w in warns]), warnings=tuple(warns))
    for kind in ("flow", "glued", "wall"):
        r = collision_restitution(c, kind)
        c.e_mean[kind] = float(np.mean(r))
        c.e_spread[kind] = (float(np.min(r)), float(np.max(r)))
    for w in warns:
        _warnings.warn(w, stacklevel=2)
    return c


# ----------------------------------------------------------------------------------------------
# LAMMPS command lines
# ----------------------------------------------------------------------------------------------
def group_commands() -> list[str]:
    """Group definitions (after the atoms exist)."""
    return [f"group {name} {sel}" for name, sel in GROUPS.items()]


def property_commands(contact: Contact) -> list[str]:
    """Per-type diameter and density (atom_style sphere): flowing density 1, glued ``rho_glued``."""
    return ["set type 1 diameter 1.0", "set type 1 density 1.0",
            "set type 2*3 diameter 1.0", f"set type 2*3 density {float(contact.rho_glued)!r}"]


def motion_commands(top_velocity: float = 1.0, integrator: str = "nve/sphere") -> list[str]:
    """Integrate the flow; move the top glued layer kinematically (box units!); bottom layer untouched."""
    return [f"fix integrate flow {integrator}",
            f"velocity bottom set 0.0 0.0 0.0 units box",
            f"fix move_top top move linear {float(top_velocity)!r} 0.0 0.0 units box"]


def interaction_commands(contact: Contact, H: float, top_velocity: float = 1.0,
                         include_groups: bool = True, flat_walls: bool = True) -> list[str]:
    """Exact LAMMPS lines: groups, pair style/coeff, glued-glued exclusion, timestep and the two flat walls.

    ``flat_walls=False`` leaves the two ``fix wall/gran`` planes out, for scenes in which no flowing sphere
    can reach them (they cost about 40 % of a step on the thesis scene; see lammps_inputs.scene).

    Needs ``atom_style sphere``, ``boundary p f p`` and a box with ``ylo <= -1``, ``yhi >= H + 1``.
    Flow-flow, flow-glued (still or moving) and flow-flat-wall collisions all have restitution ``e``.
    """
    if not H > 0:
        raise ValueError(f"H must be > 0 (got {H!r})")
    kn, gam, gw = repr(float(contact.kn)), repr(float(contact.gamma_n)), repr(float(contact.gamma_n_wall))
    lines = group_commands() if include_groups else []
    lines += [
        "comm_modify vel yes",
        f"pair_style gran/hooke {kn} 0.0 {gam} 0.0 0.0 0",
        "pair_coeff * *",
        "neigh_modify exclude group glued glued",
        f"timestep {float(contact.dt)!r}",
    ]
    if flat_walls:
        lines += [
            f"fix wall_bottom flow wall/gran hooke {kn} 0.0 {gw} 0.0 0.0 0 yplane -1.0 NULL",
            f"fix wall_top flow wall/gran hooke {kn} 0.0 {gw} 0.0 0.0 0 yplane NULL {float(H) + 1.0!r} "
            f"shear x {float(top_velocity)!r}",
        ]
    return lines
