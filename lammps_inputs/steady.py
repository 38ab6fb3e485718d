"""Steady-state test, Haff-cooling detection and decorrelation time of a Couette run.

The steady test is an equivalence test: a run is steady when no tracked quantity drifts by more, over a
production of length ``P`` (``t_production``), than the error the production's mean of that quantity has.
``evaluate`` applies, with ``tol`` the relative tolerance (``steady_tol``, thesis 0.1):

``drift``          on EACH of the last two non-overlapping windows of length ``W`` (``steady_window``) and for
                   every column of the tracked series (``tracked_quantities``: T_mean; the walls' mean shear and
                   normal stress; the slip at each wall; the mass fraction of the central half of the gap, whose
                   slow growth is the compaction of the dense core; the x-momentum of each half-gap, whose rate is
                   the imbalance of the wall and mid-gap shear stresses): ``|rate| P <= err_P`` with ``rate`` the
                   least-squares slope on the window and ``err_P`` the error of the mean over ``P`` from the
                   window's residual scatter and integrated autocorrelation time (``drift_equivalence``).  The
                   value is the largest ``|rate| P / err_P``.  Its noise is ``sqrt(12) (P/W)^1.5`` in these units:
                   a stationary series needs ``W >~ 4 P`` to pass (pass rates measured on AR(1) series by
                   benchmarks/steady_equivalence.py); two windows keep a noise dip from passing a real drift;
``relaxation``     (``relaxation="upper"``, the default; "point" the weaker variant; None off) for every tracked
                   column, an exponential approach ``q_inf + a exp(-(t - t_end)/tau)`` fitted to the history
                   ``[t_end/4, t_end]`` for ``W <= tau <= 3/4 t_end``: the remaining bias of a production that starts
                   now, plus its fit error, at most ``err_P`` (``relaxation_bound``).  A slow mode (tau ~ 600 d/V at
                   e = 0.9, pi/5) drifts by less than the noise per window and passes ``drift`` while the production
                   is still biased (the 2500 d/V run: certified at t = 750 by ``drift`` alone, at 2475 with the bound;
                   benchmarks/results/dem_protocol.txt).  A mode slower than 3/4 of the history is not bounded;
``T_blocks``      every block mean of T_mean on the last window within ``tol`` of the window mean (the thesis's
                  "fluctuations below 10 %");
``tau_balance``, ``sigma_balance``  top and bottom walls carry the same stress on the last window:
                  ``|x_top - x_bot| <= max(tol |x|, 2 err)`` with the difference's error resolved (``err <= tol |x|``);
``symmetry``      ``max |nu(y) - nu(H - y)| <= tol/2`` and ``max |u(y) + u(H - y) - 1| <= tol`` on the last window;
``asym_growth``   the nu asymmetry of the window's second half exceeds that of its first by at most ``tol/4``.

``measure`` is the largest ratio value/threshold over the criteria (``<= 1`` means steady); it is what the
runner's log shows.  ``first_steady`` replays the test on a finished run's series (benchmarks/dem_protocol.py).

Haff (homogeneous) cooling, ``haff_check``: with no energy input, ``dT/dt = -(8/sqrt(pi)) (1 - e^2) nu g0 T^(3/2)/d``
(kinetic theory, ``T = <|V|^2>/3``), i.e. ``T = T0 (1 + t/t_H)^-2``: ``T^(-1/2)`` grows linearly at the rate
``(4/sqrt(pi)) (1 - e^2) nu g0`` and ``T`` falls with slope -2 on log-log (thesis Fig. 6.3a, ``t >> t_H``).  On the
last half of the run ``[t_end/2, t_end]`` the check measures the log-log slope of ``T_mean`` against ``t`` (with an
autocorrelation-corrected error), the drop of ``T_mean`` from its maximum, and the energy balance of the flow:
the power of the walls on it, ``P_w = tau_top V`` per wall area (the bottom wall is at rest and does no work),
against the dissipation ``D = P_w - dE/dt`` (``E``: kinetic energy of the flow per wall area).  A falling
``T_mean`` alone is not Haff cooling: the walls may still feed the flow (measured at e = 0.2, pi/5 from the
linear start: ``P_w/D ~ 0.7`` for thousands of d/V while the shear relaxes towards a plug and the log-log slope
steepens through -2 without settling).  ``haff`` holds when ALL of these hold:

``decay``          ``T_mean`` (mean of its last 2 %) has fallen to at most ``drop`` (5 %) of its maximum;
``slope``          ``|slope + 2| <= slope_tol`` (0.5): a decay much steeper than -2 (exponential, a freezing
                   cluster) or much slower (a wall-fed relaxation) is not Haff's law;
``slope_resolved`` the slope's error is at most ``slope_err_max`` (0.25);
``walls_idle``     the walls supply at most ``wall_fraction_max`` (20 %) of the dissipated power, ``P_w/D``
                   (the energy dissipated is the energy the flow had, not work of the walls).

``outcome`` names what is seen: ``haff_cooling``; ``wall_fed_decay`` (decaying while the walls supply more than
``wall_fraction_max`` of the dissipation); ``free_cooling_not_haff`` (walls idle, decaying, but the slope is
outside the tolerance or unresolved, or the drop not reached); ``not_decaying``.  ``description`` says it in words
with the numbers; the runner puts it into ``run.json``'s ``reason``.
"""
from __future__ import annotations

import numpy as np
import scipy.fft as _fft

from .formats import SPHERE_MASS, SPHERE_VOLUME


def block_means(x: np.ndarray, n_blocks: int) -> np.ndarray:
    """Means of ``n_blocks`` consecutive equal blocks along axis 0 (the tail remainder is dropped at the start)."""
    n = (len(x) // n_blocks) * n_blocks
    x = np.asarray(x)[len(x) - n:]
    return x.reshape((n_blocks, n // n_blocks) + x.shape[1:]).mean(axis=1)


def mean_err(x: np.ndarray, n_blocks: int) -> tuple[float, float]:
    b = block_means(x, n_blocks)
    return float(b.mean()), float(b.std(ddof=1) / np.sqrt(n_blocks))


def autocorr_time(x: np.ndarray, dt: float) -> float:
    """Integrated autocorrelation time of the series (columns averaged): dt (1/2 + sum rho_k), summed up to
    the first negative ``rho_k`` (initial positive sequence)."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    x = x - x.mean(axis=0)
    var = (x * x).mean(axis=0)
    keep = var > 0
    if not keep.any() or len(x) < 4:
        return float(dt)
    x = x[:, keep] / np.sqrt(var[keep])
    n = len(x)
    # zero padding to >= 2n makes the circular correlation the linear one; any longer padding gives the same acf
    # (to rounding), so the FFT length is the next fast one: 2n itself can be a large prime times 2 (up to 8x slower)
    m = _fft.next_fast_len(2 * n, real=True)
    f = np.fft.rfft(x, n=m, axis=0)
    acf = np.fft.irfft(f * np.conj(f), n=m, axis=0)[:n].mean(axis=1) / n
    acf = acf / acf[0]
    neg = np.nonzero(acf[1:] <= 0)[0]
    k = neg[0] + 1 if len(neg) else n
    return float(dt * (0.5 + acf[1:k].sum()))


def fit_line(x: np.ndarray, y: np.ndarray, dt: float) -> tuple[float, float, float]:
    """Least-squares line ``y = a x + b`` of a time series sampled every ``dt``: (a, b, err of a), the error from
    the residuals with the number of independent samples reduced by their integrated autocorrelation time."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    a, b = np.polyfit(x, y, 1)
    if len(x) < 3 or np.std(x) == 0:
        return float(a), float(b), float("inf")
    resid = y - (a * x + b)
    tau = autocorr_time(resid, dt)
    n_eff = max(2.0, len(x) * dt / (2.0 * tau))
    return float(a), float(b), float(np.std(resid) / (np.std(x) * np.sqrt(n_eff)))


def haff_rate_theory(e: float, nu: float) -> float:
    """Kinetic-theory Haff rate ``d(T^-1/2)/dt = (4/sqrt(pi)) (1 - e^2) nu g0(nu)`` (d = V = 1; Carnahan-Starling
    g0, no correlation-length correction): the homogeneous cooling of a uniform gas at concentration ``nu``."""
    from theory.kinetic import g0_carnahan_starling

    g0 = float(g0_carnahan_starling(nu)[0])
    return float(4.0 / np.sqrt(np.pi) * (1.0 - e * e) * nu * g0)


def haff_check(t: np.ndarray, T: np.ndarray, E: np.ndarray, P_wall: np.ndarray, *, t_min: float = 20.0,
               fit_from: float = 0.5, drop: float = 0.05, slope_tol: float = 0.5, slope_err_max: float = 0.25,
               wall_fraction_max: float = 0.2, n_blocks: int = 8) -> dict:
    """Haff-cooling check of a run (see the module docstring).

    ``t, T``: samples of the space-averaged temperature; ``E``: kinetic energy of the flow per wall area at the
    same times; ``P_wall``: power of the walls on the flow per wall area (sample-interval averages).  The fit
    window is ``t >= fit_from * t[-1]``.  Returns {"haff", "outcome", "description", "slope", "slope_err",
    "T_over_Tmax", "window", "wall_power", "wall_power_err", "dE_dt", "dE_dt_err", "dissipation",
    "wall_power_fraction", "wall_power_fraction_err", "rate", "rate_err", "criteria"}.
    """
    t = np.asarray(t, float)
    T = np.asarray(T, float)
    out = {"haff": False, "outcome": "not_decaying", "description": "not enough data", "slope": None,
           "slope_err": None, "T_over_Tmax": None}
    if len(t) < 10 or t[-1] < t_min:
        return out
    sel = (t >= fit_from * t[-1]) & (T > 0)
    if sel.sum() < 2 * n_blocks:
        return out
    tw, Tw = t[sel], T[sel]
    dts = float(np.mean(np.diff(tw)))
    slope, _, slope_err = fit_line(np.log(tw), np.log(Tw), dts)
    ratio = float(T[-max(1, len(T) // 50):].mean() / np.max(T)) if np.max(T) > 0 else float("nan")
    dE, _, dE_err = fit_line(tw, np.asarray(E, float)[sel], dts)
    P, P_err = mean_err(np.asarray(P_wall, float)[sel], n_blocks)
    D = P - dE
    if D > 0:
        frac = P / D
        frac_err = float(np.hypot(dE * P_err, P * dE_err) / D ** 2)
    else:                                   # the flow gains energy: the walls supply all and more
        frac, frac_err = float("inf"), float("inf")
    rate, _, rate_err = fit_line(tw, Tw ** -0.5, dts)
    crit = {}

    def add(name, value, threshold):
        crit[name] = {"value": float(value), "threshold": float(threshold),
                      "ok": bool(np.isfinite(value) and value <= threshold)}

    add("decay", ratio, drop)
    add("slope", abs(slope + 2.0), slope_tol)
    add("slope_resolved", slope_err, slope_err_max)
    add("walls_idle", frac, wall_fraction_max)
    haff = all(c["ok"] for c in crit.values())
    decaying = bool(slope + 2.0 * slope_err < 0.0)
    nums = (f"log-log slope of T_mean over t = [{tw[0]:.4g}, {tw[-1]:.4g}]: {slope:.3g} +- {slope_err:.2g} (Haff -2); "
            f"T_mean at {ratio:.3g} of its maximum; walls' power {P:.3g} +- {P_err:.2g} per area = "
            + (f"{frac:.2f} +- {frac_err:.2f} of the dissipation {D:.3g}" if np.isfinite(frac) else
               f"more than the dissipation {D:.3g} (the flow gains energy)"))
    if haff:
        outcome, words = "haff_cooling", "Haff cooling (walls idle, T_mean falls with slope -2)"
    elif decaying and not crit["walls_idle"]["ok"]:
        outcome, words = "wall_fed_decay", "decaying, but the walls still do work: not Haff cooling"
    elif decaying:
        bad = [k for k in ("decay", "slope", "slope_resolved") if not crit[k]["ok"]]
        outcome, words = "free_cooling_not_haff", f"walls idle and decaying, but not Haff's law (failing: {', '.join(bad)})"
    else:
        outcome, words = "not_decaying", "T_mean not decaying"
    out.update(haff=bool(haff), outcome=outcome, description=f"{words}: {nums}", slope=slope, slope_err=slope_err,
               T_over_Tmax=ratio, window=[float(tw[0]), float(tw[-1])], wall_power=P, wall_power_err=P_err,
               dE_dt=dE, dE_dt_err=dE_err, dissipation=D, wall_power_fraction=frac, wall_power_fraction_err=frac_err,
               rate=rate, rate_err=rate_err, decaying=decaying, criteria=crit)
    for k, v in list(out.items()):          # JSON-safe: a non-finite number becomes None
        if isinstance(v, float) and not np.isfinite(v):
            out[k] = None
    for c in crit.values():
        if not np.isfinite(c["value"]):
            c["value"] = None
    return out


def production_error(resid: np.ndarray, dt: float, production: float) -> float:
    """Error of the mean of a stationary series over a production of length ``production``: ``s / sqrt(n_eff)`` with
    ``s`` the residual scatter and ``n_eff = production / (2 tau_int)`` independent samples (at least one)."""
    tau = autocorr_time(resid, dt)
    return float(np.std(resid) / np.sqrt(max(1.0, production / (2.0 * tau))))


def drift_equivalence(t: np.ndarray, quantities: dict, *, window: float, production: float,
                      n_windows: int = 2) -> dict:
    """Equivalence test of no drift: on each of the last ``n_windows`` non-overlapping windows of length ``window``,
    every column ``q`` of every quantity must satisfy ``|dq/dt| production <= err_P(q)`` (least-squares rate on the
    window; ``err_P``: the error the mean of ``q`` has over ``production``, from the window's residuals).

    The rate's own noise, relative to the margin, is ``rho = sqrt(12) (production/window)^1.5`` for any
    correlated stationary noise, so a truly steady column passes a window with probability ``P(|N(0, rho)| < 1)``
    (0.98 at ``window = 4 production``, 0.59 at ``2 production``).  Returns {"ok", "ratio" (largest
    ``|rate| P / err_P`` over windows and columns), "per_quantity": {name: {"ratio": [per window], "rate": [...],
    "rate_err": [...], "err_P": [...]}}, "windows": [[t0, t1], ...]}."""
    t = np.asarray(t, float)
    t_end = t[-1]
    out = {"ok": False, "ratio": float("inf"), "per_quantity": {}, "windows": []}
    if len(t) < 8 * n_windows or t_end - t[0] < n_windows * window * 0.999:
        return out
    sels = [(t > t_end - (k + 1) * window) & (t <= t_end - k * window) for k in reversed(range(n_windows))]
    out["windows"] = [[float(t[m][0]), float(t[m][-1])] for m in sels]
    worst = 0.0
    for name, q in quantities.items():
        q = np.asarray(q, float).reshape(len(t), -1)
        rec = {"ratio": [], "rate": [], "rate_err": [], "err_P": []}
        for m in sels:
            tw = t[m] - t[m][0]
            dts = float(np.mean(np.diff(tw)))
            r_w, e_w, m_w, ratio_w = [], [], [], 0.0
            for col in q[m].T:
                a, b, ea = fit_line(tw, col, dts)
                eP = production_error(col - (a * tw + b), dts, production)
                ratio = abs(a) * production / eP if eP > 0 else (0.0 if a == 0 else np.inf)
                if ratio >= ratio_w:
                    ratio_w, r_w, e_w, m_w = ratio, a, ea, eP
            rec["ratio"].append(float(ratio_w))
            rec["rate"].append(float(r_w))
            rec["rate_err"].append(float(e_w))
            rec["err_P"].append(float(m_w))
            worst = max(worst, ratio_w)
        out["per_quantity"][name] = rec
    out["ratio"] = float(worst)
    out["ok"] = bool(np.isfinite(worst) and worst <= 1.0)
    return out


def relaxation_bound(t: np.ndarray, q: np.ndarray, *, production: float, tau_min: float, fit_from: float = 0.25,
                     n_bins: int = 100, n_tau: int = 30, dchi2: float = 1.0) -> dict:
    """Remaining change of a slow exponential approach ``q(t) = q_inf + a exp(-(t - t_end)/tau)`` over the run's
    history ``[t_end - (1 - fit_from) t_end, t_end]``, against the error ``err_P`` of a production of length
    ``production`` that starts at ``t_end``.

    A relaxation with ``tau`` longer than the steady window has per-window drifts below the noise and passes the
    window test (``drift_equivalence``) while the production it starts is still biased by
    ``R = a (tau/P)(1 - exp(-P/tau))`` (the production mean of the mode minus ``q_inf``).  The fit is linear in
    ``(q_inf, a)`` for each ``tau`` of a log grid from ``tau_min`` to the history length ``L`` (a mode slower than
    the history cannot be told from a trend: it is bounded by its slope only).  ``tau_min`` is the steady window
    ``W``: a mode with ``tau <= W`` and a remaining amplitude ``a`` had ``a e^(W/tau) >= e a`` one window earlier, and
    the two-window drift test bounds it (``a <~ err_P`` at ``W = 5 P``); below ``W`` the fit's "mode" is the noise of
    the last bins (its ``R`` scatters by ``~ err_P sqrt(tau/P)``).  The ``tau`` kept are those within
    ``dchi2`` of the best fit (1: one-sigma in ``tau``).  The first ``fit_from`` of the run is left out (the fast
    thermal transient is not one slow mode).  ``err_P`` is the production error from the best fit's residuals at
    full resolution (their integrated autocorrelation time includes the slow fluctuations that a detrended short
    window misses).  ``ratio = max over kept tau of (|R| + err_R) / err_P``: the remaining change with its fit error
    (the upper end of its one-sigma interval, tau's uncertainty included through the kept set) below the
    production's one-sigma error (<= 1).  ``ratio_point`` (max of max(|R|, err_R) / err_P: the point estimate,
    resolved) is the weaker variant, reported for comparison (benchmarks/results/steady_equivalence.txt).  Returns
    {"ratio", "ratio_point", "tau" (best), "remaining" (R at it), "remaining_err", "err_P", "q_inf"}."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    sel = t >= t[0] + fit_from * (t[-1] - t[0])
    tt, qq = t[sel], q[sel]
    n = (len(tt) // n_bins) * n_bins
    if n_bins < 8 or n < 2 * n_bins or tt[-1] - tt[0] <= tau_min:
        return {"ratio": float("inf"), "ratio_point": float("inf"), "tau": None, "remaining": None,
                "remaining_err": None, "err_P": None, "q_inf": None}
    tb = tt[len(tt) - n:].reshape(n_bins, -1).mean(axis=1)
    qb = qq[len(qq) - n:].reshape(n_bins, -1).mean(axis=1)
    L, dtb = tt[-1] - tt[0], float(np.mean(np.diff(tb)))
    taus = np.geomspace(tau_min, L, n_tau)
    X = np.stack([np.column_stack([np.ones(n_bins), np.exp(-(tb - tt[0]) / tau)]) for tau in taus])
    XtX_inv = np.linalg.inv(np.einsum("kni,knj->kij", X, X))
    beta = np.einsum("kij,knj,n->ki", XtX_inv, X, qb)
    rss = ((qb[None, :] - np.einsum("kni,ki->kn", X, beta)) ** 2).sum(axis=1)
    ib = int(np.argmin(rss))
    resid_b = qb - X[ib] @ beta[ib]
    s2 = rss[ib] / (n_bins - 3) * max(1.0, 2.0 * autocorr_time(resid_b, dtb) / dtb)
    model = beta[ib, 0] + beta[ib, 1] * np.exp(-(tt - tt[0]) / taus[ib])
    err_P = production_error(qq - model, float(np.mean(np.diff(tt))), production)
    # production mean over [t_end, t_end + P] of the mode, per unit of its amplitude at t0 = tt[0]
    f = np.exp(-L / taus) * taus / production * (1.0 - np.exp(-production / taus))
    R = beta[:, 1] * f
    R_err = np.sqrt(s2 * XtX_inv[:, 1, 1]) * f
    keep = (rss - rss[ib]) / s2 <= dchi2
    if not err_P > 0:
        return {"ratio": float("inf"), "ratio_point": float("inf"), "tau": float(taus[ib]), "remaining": float(R[ib]),
                "remaining_err": float(R_err[ib]), "err_P": float(err_P), "q_inf": float(beta[ib, 0])}
    upper = float(np.max(np.abs(R[keep]) + R_err[keep]) / err_P)
    point = float(np.max(np.maximum(np.abs(R[keep]), R_err[keep])) / err_P)
    return {"ratio": upper, "ratio_point": point, "tau": float(taus[ib]), "remaining": float(R[ib]),
            "remaining_err": float(R_err[ib]), "err_P": float(err_P), "q_inf": float(beta[ib, 0])}


#: the relaxation criterion's variants: the value of ``relaxation_bound`` each compares with 1
RELAXATION_BOUNDS = {"upper": "ratio", "point": "ratio_point"}


def relaxation_equivalence(t: np.ndarray, quantities: dict, *, production: float, key: str = "ratio", **kw) -> dict:
    """``relaxation_bound`` on every column of every tracked quantity: {"ok", "ratio" (largest ``key`` value),
    "per_quantity": {name: the ``relaxation_bound`` result of its worst column, with "ratio" = its ``key``}}."""
    t = np.asarray(t, float)
    out, worst = {"per_quantity": {}}, 0.0
    for name, q in quantities.items():
        cols = [relaxation_bound(t, c, production=production, **kw) for c in np.asarray(q, float).reshape(len(t), -1).T]
        w = dict(max(cols, key=lambda c: c[key]))
        w["ratio"] = w[key]
        out["per_quantity"][name] = w
        worst = max(worst, w["ratio"])
    out.update(ratio=float(worst), ok=bool(np.isfinite(worst) and worst <= 1.0))
    return out


def tracked_quantities(t, T, tau_bot, tau_top, sig_bot, sig_top, counts, ux, *, area: float) -> dict:
    """The series whose drift the steady test bounds: ``T_mean``, the walls' mean shear and normal stress, the slip
    at each wall (u of the first occupied slice, 1 - u of the last), the mass fraction of the central half of the
    gap (compaction) and the x-momentum per wall area of each half-gap."""
    C = np.asarray(counts, float)
    U = np.asarray(ux, float)
    ns = C.shape[1]
    occ = np.nonzero(C.mean(axis=0) >= 1.0)[0]
    q4 = ns // 4
    lower = np.arange(ns) < ns // 2
    upper = np.arange(ns) >= ns - ns // 2
    m = SPHERE_MASS
    return {
        "T_mean": np.asarray(T, float),
        "tau": 0.5 * (np.asarray(tau_bot, float) + np.asarray(tau_top, float)),
        "sigma": 0.5 * (np.asarray(sig_bot, float) + np.asarray(sig_top, float)),
        "slip": np.column_stack([U[:, occ[0]], 1.0 - U[:, occ[-1]]]) if len(occ) else np.full((len(t), 1), np.nan),
        "core_fraction": C[:, q4:ns - q4].sum(axis=1) / np.maximum(C.sum(axis=1), 1e-300),
        "momentum": np.column_stack([m * (C[:, h] * U[:, h]).sum(axis=1) / area for h in (lower, upper)]),
    }


class _Criteria:
    """Collects named criteria {value, threshold, ok}; ``measure`` = max value/threshold (<= 1: all pass)."""

    def __init__(self):
        self.crit = {}

    def add(self, name, value, threshold):
        value, threshold = float(value), float(threshold)
        self.crit[name] = {"value": value, "threshold": threshold, "ok": bool(np.isfinite(value) and value <= threshold)}

    def summary(self) -> dict:
        c = self.crit
        return {"criteria": c, "steady": bool(all(v["ok"] for v in c.values())),
                "failing": [k for k, v in c.items() if not v["ok"]],
                "measure": float(max(v["value"] / v["threshold"] if v["threshold"] > 0 else np.inf for v in c.values()))}


def _temperature_blocks(cr: _Criteria, Tw: np.ndarray, tol: float, n_blocks: int, vals: dict):
    """The thesis's criterion: every block mean of T_mean within ``tol`` of the window mean."""
    Tm, Terr = mean_err(Tw, n_blocks)
    cr.add("T_blocks", np.max(np.abs(block_means(Tw, n_blocks) - Tm)) / abs(Tm) if Tm else np.inf, tol)
    vals.update(T_mean=Tm, T_err=Terr)


def _wall_balance(cr: _Criteria, bot: np.ndarray, top: np.ndarray, name: str, tol: float, n_blocks: int, vals: dict):
    """Top and bottom walls carry the same stress: ``|top - bot| <= max(tol |x|, 2 err)``, with the error of the
    difference itself resolved (``err <= tol |x|``, so noise cannot pass for balance)."""
    m, err = mean_err(0.5 * (bot + top), n_blocks)
    d, derr = mean_err(top - bot, n_blocks)
    scale = abs(m) if m else np.inf
    cr.add(f"{name}_balance", max(abs(d) / max(tol * scale, 2 * derr), derr / (tol * scale)), 1.0)
    mb, eb = mean_err(bot, n_blocks)
    mt, et = mean_err(top, n_blocks)
    vals.update({f"{name}": m, f"{name}_err": err, f"{name}_bottom": mb, f"{name}_bottom_err": eb,
                 f"{name}_top": mt, f"{name}_top_err": et, f"{name}_diff": d, f"{name}_diff_err": derr})


def _symmetry(cr: _Criteria, C: np.ndarray, U: np.ndarray, slice_volume: float, tol: float, vals: dict):
    """nu symmetric and u antisymmetric about H/2 over the window; the nu asymmetry not growing (2nd vs 1st half)."""
    def prof(c, u):
        n = c.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return n / len(c), np.where(n > 0, (c * u).sum(axis=0) / n, np.nan)

    half = len(C) // 2
    nall, uall = prof(C, U)
    nu_of = lambda n: n * SPHERE_VOLUME / slice_volume  # noqa: E731
    asym = lambda nu: float(np.max(np.abs(nu - nu[::-1])))  # noqa: E731
    occ = (nall >= 1) & (nall[::-1] >= 1)
    a_nu = asym(nu_of(nall))
    a_u = float(np.nanmax(np.abs(uall + uall[::-1] - 1.0)[occ])) if occ.any() else np.inf
    cr.add("symmetry", max(a_nu / (tol / 2), a_u / tol), 1.0)
    cr.add("asym_growth", asym(nu_of(prof(C[half:], U[half:])[0])) - asym(nu_of(prof(C[:half], U[:half])[0])), tol / 4)
    vals.update(nu_asymmetry=a_nu, u_asymmetry=a_u, nu_profile=nu_of(nall).tolist(), u_profile=uall.tolist())


def _drift(cr: _Criteria, t, tracked: dict, window: float, production: float, n_windows: int, vals: dict):
    """The equivalence test (``drift_equivalence``) as one criterion, with the compaction rate over the windows."""
    eq = drift_equivalence(t, tracked, window=window, production=production, n_windows=n_windows)
    cr.add("drift", eq["ratio"], 1.0)
    vals["drift"] = {k: v["ratio"] for k, v in eq["per_quantity"].items()}
    vals["drift_windows"] = eq["windows"]
    if eq["windows"]:
        sel = t > eq["windows"][0][0] - 1e-12
        tt = t[sel] - t[sel][0]
        X = np.asarray(tracked["core_fraction"])[sel]
        rate, _, err = fit_line(tt, X, float(np.mean(np.diff(tt))))
        vals.update(core_fraction=float(X.mean()), compaction_rate=rate, compaction_rate_err=err,
                    compaction_z=rate / err if err > 0 else float("inf"), compaction_window=float(tt[-1]))
    return eq


def evaluate(t, T, tau_bot, tau_top, sig_bot, sig_top, counts, ux, *, H: float, slice_y: np.ndarray,
             slice_volume: float, window: float, production: float, tol: float = 0.1, n_blocks: int = 8,
             n_windows: int = 2, relaxation: str | None = "upper") -> dict:
    """Steady test on the end of the series (module docstring): the equivalence drift test on the last
    ``n_windows`` windows of length ``window`` against a production of length ``production``; T blocks, wall
    balance and symmetry on the last window; with ``relaxation`` ("upper", or the weaker "point"; None: off) the
    remaining change of a slow exponential approach fitted to the history (``relaxation_equivalence``, modes with
    ``window <= tau <= 3/4 t_end``) below the production's error.  Returns {"steady", "ready", "window", "measure", "criteria",
    "failing", "values", "drift_test"}."""
    t = np.asarray(t, float)
    res = {"steady": False, "ready": False, "measure": float("inf"), "criteria": {}, "values": {}}
    if len(t) < 2 * n_blocks or t[-1] - t[0] < window * 0.999:
        res["reason"] = f"not enough data for a window of {window:g} (have {t[-1] - t[0] if len(t) else 0:.3g})"
        return res
    sel = t >= t[-1] - window
    res["window"] = [float(t[sel][0]), float(t[-1])]
    res["ready"] = True
    cr, vals = _Criteria(), {}
    _temperature_blocks(cr, np.asarray(T, float)[sel], tol, n_blocks, vals)
    for name, bot, top in (("tau", tau_bot, tau_top), ("sigma", sig_bot, sig_top)):
        _wall_balance(cr, np.asarray(bot, float)[sel], np.asarray(top, float)[sel], name, tol, n_blocks, vals)
    C, U = np.asarray(counts, float), np.asarray(ux, float)
    _symmetry(cr, C[sel], U[sel], slice_volume, tol, vals)
    area = slice_volume / max(np.diff(np.asarray(slice_y, float)).mean(), 1e-12) if len(slice_y) > 1 else np.inf
    tracked = tracked_quantities(t, T, tau_bot, tau_top, sig_bot, sig_top, C, U, area=area)
    res["drift_test"] = _drift(cr, t, tracked, window, production, n_windows, vals)
    if relaxation:
        if relaxation not in RELAXATION_BOUNDS:
            raise ValueError(f"relaxation = {relaxation!r}: allowed {sorted(RELAXATION_BOUNDS)} or None")
        rx = relaxation_equivalence(t, tracked, production=production, tau_min=window, key=RELAXATION_BOUNDS[relaxation])
        cr.add("relaxation", rx["ratio"], 1.0)
        vals["relaxation"] = {k: v["ratio"] for k, v in rx["per_quantity"].items()}
        vals["relaxation_tau"] = {k: v["tau"] for k, v in rx["per_quantity"].items()}
    vals["slice_y"] = np.asarray(slice_y).tolist()
    res.update(cr.summary(), values=vals)
    return res


def first_steady(t, T, tau_bot, tau_top, sig_bot, sig_top, counts, ux, *, every: float, **kw) -> dict:
    """Replay of the runner's test: ``evaluate`` on the series cut at t_end = t0 + every, t0 + 2 every, ...;
    returns {"t_steady" (first pass, or None), "trace": [(t_end, measure, failing)]}."""
    t = np.asarray(t, float)
    trace, first = [], None
    for tend in np.arange(t[0] + every, t[-1] + 1e-9, every):
        m = t <= tend + 1e-12
        ev = evaluate(t[m], *(np.asarray(x)[m] for x in (T, tau_bot, tau_top, sig_bot, sig_top, counts, ux)), **kw)
        if not ev["ready"]:
            continue
        trace.append((float(tend), ev["measure"], ev["failing"]))
        if ev["steady"]:
            first = float(tend)
            break
    return {"t_steady": first, "trace": trace}
