"""Wall quantities of a Couette profile in the thesis's definitions, estimated per block (thesis Ch. 6).

The thesis evaluates the wall conditions at the wall plane: ``u_0 = u_w``, ``u_H = 1 - u_w`` (6.13)-(6.14),
"the index represents the coordinate y at which the quantity is evaluated", with ``y = 0`` the top of the
bottom glued spheres (``y = H`` the bottom of the top ones); ``nu_0`` and ``T_0`` in (6.15)-(6.16), (6.19)
and (6.28) are likewise the concentration and temperature at the wall.  Those are values of the *continuum*
fields that the theory integrates on ``0 <= y <= H``.  Within the first diameter of a bumpy wall the
coarse-grained fields are not continuum fields (the first layer sits in the wall's pockets); a value read
from the wall-adjacent slice, or a fit inside it, therefore depends on how much of that layer the slice
holds (measured on the smoke run: 0.089, 0.090, 0.070, 0.045 for slices of 2, 1, 0.5, 0.25 d).

Definition used here (:func:`wall_value`): the bulk profile next to each wall -- the slices whose centres
lie at a distance ``WALL_WINDOW = [1, 4] d`` from the wall plane -- fitted by least squares with a straight
line and evaluated at the wall plane (``nu``, ``T``: every slice weighted by its overlap with the window, see
:func:`wall_value`).  The window is fixed in d, not in slices, so every slice thickness
that puts at least two slice centres into it estimates the same number (the check: 20 against 40 slices on
one run, ``benchmarks``/README).  ``u`` is fitted at the slices' mass centres (where the mass-weighted mean
velocity is the local mean velocity), ``nu`` and ``T`` at the slice centres.

Everything in :func:`wall_scalars` is a function of one block's time-averaged sums, so the coarse-graining's
:class:`granpost.blocking.StreamingBlocker` blocks each ratio as a whole (ratio of block means per block,
then reblocked) -- ``tau/sigma``, ``u_w``, the slip ratio ``R`` of Fig. 6.7b and ``Delta`` (6.30) carry the
correlations of their numerators and denominators, with no independent-error propagation.
"""
from __future__ import annotations

import math

import numpy as np

WALL_WINDOW = (1.0, 4.0)  # distance from the wall plane (d) of the slice centres that define the bulk profile
WALL_FIT_ORDER = 1
SLIP_DEFINITION = (f"(6.13)-(6.14): u_w = u(0) - U_bottom = U_top - u(H) of the bulk profile: straight-line least "
                   f"squares through the slices centred {WALL_WINDOW[0]:g}-{WALL_WINDOW[1]:g} d from each wall plane "
                   f"(u at the slices' mass centres), evaluated at the wall plane; nu_0, T_0 the same way with each slice "
                   f"weighted by its overlap with the window; "
                   f"mean of the two walls")
TRAPPED_DEFINITION = ("(6.30): Delta = N/(2 Lx Lz) (1 - nu_DEM/nu_bar) in d: the flowing spheres missing from the "
                      "gap 0 <= y <= H, per wall and per d^2 of wall, i.e. the thickness of a layer holding one "
                      "sphere per d^3 (nu_DEM the mean concentration over 0 <= y <= H, nu_bar the scene's)")


def window_mask(y, wall_y: float, window=WALL_WINDOW) -> np.ndarray:
    """Slices whose centre lies at a distance within ``window`` of the wall plane ``wall_y``."""
    dist = np.abs(np.asarray(y, float) - wall_y)
    return (dist >= window[0] - 1e-9) & (dist <= window[1] + 1e-9)


def wall_value(y, f, wall_y: float, window=WALL_WINDOW, order: int = WALL_FIT_ORDER, edges=None) -> float:
    """(6.13): the bulk profile ``f`` extrapolated to the wall plane ``wall_y`` by a least-squares polynomial of
    ``order`` over the window ``window`` (distance from the wall, d); nan if too few finite slices.

    ``wall_y <= 0``: the bottom wall (the gap lies above it), else the top wall (the gap lies below).
    ``edges`` None: the points ``(y, f)`` whose ``y`` lies in the window, equal weights (for ``u`` at the
    slices' mass centres).  ``edges`` given: each slice, at its centre, weighted by the length of its overlap
    with the window -- the discrete form of the continuous least-squares line over the window, so that slices
    straddling the window's ends count by the part inside (for ``nu`` and ``T``, whose layering next to a wall
    makes the centre-in-window selection depend on where the slice edges fall).
    """
    f = np.asarray(f, float)
    inward = 1.0 if wall_y <= 0 else -1.0
    lo, hi = sorted((wall_y + inward * window[0], wall_y + inward * window[1]))
    if edges is None:
        x = np.asarray(y, float)
        w = window_mask(x, wall_y, window).astype(float)
    else:
        e = np.asarray(edges, float)
        a, b = np.maximum(e[:-1], lo), np.minimum(e[1:], hi)
        w = np.clip(b - a, 0.0, None)
        x = 0.5 * (e[:-1] + e[1:])  # a slice average is the value at the slice centre (exact if f is linear)
    m = (w > 0) & np.isfinite(f) & np.isfinite(x)
    if int(m.sum()) < order + 1:
        return float("nan")
    coef = np.polynomial.polynomial.polyfit(x[m] - wall_y, f[m], order, w=np.sqrt(w[m]))
    return float(coef[0])


def trapped_layer(N: float, area: float, nu_dem: float, nu_bar: float) -> float:
    """(6.30): Delta = N/(2 Lx Lz) (1 - nu_DEM/nu_bar), in d (see :data:`TRAPPED_DEFINITION`)."""
    return N / (2.0 * area) * (1.0 - nu_dem / nu_bar)


def richman_h_safe(nu0: float, e: float, psi: float, g0: str = "thesis") -> float:
    """Richman's h (6.16) from :mod:`theory.walls` at the wall concentration; nan outside the theory's range."""
    from theory import kinetic, walls

    if not (math.isfinite(nu0) and 0.0 < nu0 < 0.62):
        return float("nan")
    try:
        k = kinetic.functions(np.asarray(nu0, float), e, g0=g0)
        return float(walls.richman_h(nu0, e, psi, k["f2"], k["g0"]))
    except (ValueError, FloatingPointError):
        return float("nan")


def wall_scalars(fields: dict, s: dict, y, H: float, edges, U_bottom: float = 0.0, U_top: float = 1.0,
                 e: float | None = None, psi: float | None = None, nu_bar: float | None = None,
                 area: float | None = None, g0: str = "thesis") -> dict:
    """Wall scalars of one block's profile (6.13)-(6.16), (6.28), (6.30); see the module docstring.

    ``fields``: per-slice ``u, nu, T`` and ``y_mass``; ``edges`` the slice edges; ``s``: the block's gap-averaged ``sigma, tau``,
    ``nu_mean``, ``N_flow``.  Returns ``u_w`` (+ ``_bottom/_top``), ``nu_0``, ``T_0`` (+ per wall),
    ``tau_over_sigma``, ``slip_ratio_raw`` = u_w sigma/(T_0^(1/2) tau) (6.28), ``h`` (6.16), ``slip_ratio`` =
    raw/h (Fig. 6.7b), ``trapped_layer`` (6.30).
    """
    y = np.asarray(y, float)
    ym = np.asarray(fields.get("y_mass", y), float)
    ym = np.where(np.isfinite(ym), ym, y)
    out = {}
    for wall, wy in (("bottom", 0.0), ("top", float(H))):
        out[f"u_wall_{wall}_bulk"] = wall_value(ym, fields["u"], wy)
        out[f"nu_0_{wall}"] = wall_value(y, fields["nu"], wy, edges=edges)
        out[f"T_0_{wall}"] = wall_value(y, fields["T"], wy, edges=edges)
    out["u_w_bottom"] = out["u_wall_bottom_bulk"] - U_bottom
    out["u_w_top"] = U_top - out["u_wall_top_bulk"]
    for k in ("u_w", "nu_0", "T_0"):
        out[k] = 0.5 * (out[f"{k}_bottom"] + out[f"{k}_top"])
    sig, tau = float(s["sigma"]), float(s["tau"])
    out["tau_over_sigma"] = tau / sig if sig else float("nan")
    T0 = out["T_0"]
    ok = T0 > 0 and tau != 0 and math.isfinite(T0)
    out["slip_ratio_raw"] = out["u_w"] * sig / (math.sqrt(T0) * tau) if ok else float("nan")
    h = richman_h_safe(out["nu_0"], e, psi, g0) if (e is not None and psi is not None) else float("nan")
    out["h"] = h
    out["slip_ratio"] = out["slip_ratio_raw"] / h if (math.isfinite(h) and h != 0) else float("nan")
    if nu_bar and area:
        out["trapped_layer"] = trapped_layer(float(s["N_flow"]), float(area), float(s["nu_mean"]), float(nu_bar))
    return out


def block_estimator(scene: dict, g0: str = "thesis"):
    """The hook for :class:`granpost.fields.CouetteProfile` (``derived=``): block fields + scalars -> wall scalars."""
    e = scene.get("e")
    psi = scene.get("psi")
    e = None if e is None else float(e)
    psi = None if psi is None else float(psi)

    def estimate(fields: dict, s: dict, prof) -> dict:
        # the wall-adjacent slice's values (the former definition), kept for comparison
        out = {"u_w_slice": 0.5 * (s["u_slip_bottom"] + s["u_slip_top"]), "nu_0_slice": s["nu_0"],
               "T_0_slice": s["T_0"]}
        out.update(wall_scalars(fields, s, prof.y, prof.H, prof.edges, prof.U_bottom, prof.U_top, e=e, psi=psi,
                                nu_bar=prof.nu_bar, area=prof.area, g0=g0))
        return out

    return estimate
