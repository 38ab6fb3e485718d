"""Steady-state criterion, Haff-cooling detection and decorrelation time of a Couette run.

The criterion is tested on the last ``window`` (d/V) of the run, split into ``n_blocks`` consecutive blocks
(block averages give the statistical errors) and into two halves (drift).  With ``tol`` the relative
tolerance (``steady_tol``, thesis 0.1) the run is steady when ALL of these hold:

``T_blocks``      every block mean of the space-averaged temperature lies within ``tol`` of the window
                  mean (the thesis's "fluctuations below 10 %", on block means);
``T_trend``       the least-squares trend of ``T_mean`` over the window changes it by at most ``tol/2``
                  (block means alone let a slow monotonic drift of ~15 % pass: measured on the thesis scene);
``u_drift``       the mean-velocity profile of the two halves differs by at most ``tol/2`` (in V) in every
                  slice holding on average at least one sphere;
``tau_drift``, ``sigma_drift``  the mean wall shear / normal stress (average of the two walls) of the two
                  halves differs by at most ``max(tol |x|, 2 err)``;
``tau_balance``, ``sigma_balance``  top and bottom walls carry the same stress: ``|x_top - x_bot| <=
                  max(tol |x|, 2 err)``, and the error ``err`` of the difference must itself be resolved
                  (``err <= tol |x|``), so that noise cannot pass for balance;
``momentum_drift`` the x-momentum per wall area of each half-gap does not drift: its least-squares rate
                  ``dP/dt`` (which by the momentum balance equals the difference between the wall's and the
                  mid-gap shear stress) is at most ``tol |tau| + 2 err``, and resolved (``err <= tol |tau|``);
``symmetry``      the concentration profile is symmetric about ``H/2``: ``max |nu(y) - nu(H - y)| <= tol/2``
                  and the velocity antisymmetric, ``max |u(y) + u(H - y) - 1| <= tol`` (slices with >= 1
                  sphere on average);
``asym_growth``   the concentration asymmetry of the second half exceeds that of the first by at most
                  ``tol/4`` (no growing asymmetry).

``compaction``     the mass fraction in the central half of the gap does not drift detectably: its least-squares
                  rate over the last ``compaction_window`` (default ``2 window``) is at most twice its
                  (autocorrelation-corrected) error.  A dense core that keeps compacting slowly passes every
                  criterion above while ``T_mean`` stays flat (measured, see the comment in ``evaluate``).

``measure`` is the largest ratio value/threshold over the criteria (``<= 1`` means steady); it is what the
runner's log shows.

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
    f = np.fft.rfft(x, n=2 * n, axis=0)
    acf = np.fft.irfft(f * np.conj(f), axis=0)[:n].mean(axis=1) / n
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


def evaluate(t, T, tau_bot, tau_top, sig_bot, sig_top, counts, ux, *, H: float, slice_y: np.ndarray,
             slice_volume: float, window: float, tol: float = 0.1, n_blocks: int = 8,
             compaction_window: float | None = None) -> dict:
    """Steady criterion on the last ``window`` of the series (see the module docstring).

    ``t, T, tau_*, sig_*``: (n,) samples; ``counts, ux``: (n, n_slices) per-slice sphere counts and mean x
    velocity.  Returns {"steady": bool, "ready": bool, "window": [t0, t1], "measure": float,
    "criteria": {name: {"value", "threshold", "ok"}}, "values": {...}}.
    """
    t = np.asarray(t, float)
    res = {"steady": False, "ready": False, "measure": float("inf"), "criteria": {}, "values": {}}
    if len(t) < 2 * n_blocks or t[-1] - t[0] < window * 0.999:
        res["reason"] = f"not enough data for a window of {window:g} (have {t[-1] - t[0] if len(t) else 0:.3g})"
        return res
    sel = t >= t[-1] - window
    t_w = t[sel]
    res["window"] = [float(t_w[0]), float(t_w[-1])]
    res["ready"] = True
    crit = {}

    def add(name, value, threshold):
        value = float(value)
        threshold = float(threshold)
        ok = bool(np.isfinite(value) and value <= threshold)
        crit[name] = {"value": value, "threshold": threshold, "ok": ok}

    Tw = np.asarray(T, float)[sel]
    Tm, Terr = mean_err(Tw, n_blocks)
    Tb = block_means(Tw, n_blocks)
    add("T_blocks", np.max(np.abs(Tb - Tm)) / abs(Tm) if Tm else np.inf, tol)
    slope = np.polyfit(t_w - t_w[0], Tw, 1)[0]
    add("T_trend", abs(slope * (t_w[-1] - t_w[0])) / abs(Tm) if Tm else np.inf, tol / 2)

    half = len(t_w) // 2
    C = np.asarray(counts, float)[sel]
    U = np.asarray(ux, float)[sel]

    def prof(c, u):
        n = c.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return n / len(c), np.where(n > 0, (c * u).sum(axis=0) / n, np.nan)

    n1, u1 = prof(C[:half], U[:half])
    n2, u2 = prof(C[half:], U[half:])
    nall, uall = prof(C, U)
    occ = (n1 >= 1) & (n2 >= 1)
    add("u_drift", np.nanmax(np.abs(u2 - u1)[occ]) if occ.any() else np.inf, tol / 2)

    vals = {"T_mean": Tm, "T_err": Terr}
    for name, bot, top in (("tau", tau_bot, tau_top), ("sigma", sig_bot, sig_top)):
        b = np.asarray(bot, float)[sel]
        tp = np.asarray(top, float)[sel]
        avg = 0.5 * (b + tp)
        m, err = mean_err(avg, n_blocks)
        d, derr = mean_err(tp - b, n_blocks)
        m1, e1 = mean_err(avg[:half], max(2, n_blocks // 2))
        m2, e2 = mean_err(avg[half:], max(2, n_blocks // 2))
        scale = abs(m) if m else np.inf
        edrift = float(np.hypot(e1, e2))
        add(f"{name}_drift", abs(m2 - m1) / max(tol * scale, 2 * edrift), 1.0)
        # balance: the difference within max(tol |x|, 2 err), and err resolved (err <= tol |x|)
        add(f"{name}_balance", max(abs(d) / max(tol * scale, 2 * derr), derr / (tol * scale)), 1.0)
        mb, eb = mean_err(b, n_blocks)
        mt, et = mean_err(tp, n_blocks)
        vals.update({f"{name}": m, f"{name}_err": err, f"{name}_bottom": mb, f"{name}_bottom_err": eb,
                     f"{name}_top": mt, f"{name}_top_err": et, f"{name}_diff": d, f"{name}_diff_err": derr})

    # momentum drift of each half-gap: d/dt of its x-momentum per wall area is the imbalance between the
    # wall's shear stress and the interior one at mid-gap (momentum balance), so it must vanish
    m = SPHERE_MASS
    area = slice_volume / max(np.diff(np.asarray(slice_y, float)).mean(), 1e-12) if len(slice_y) > 1 else np.inf
    ns = C.shape[1]
    lower = np.arange(ns) < ns // 2
    upper = np.arange(ns) >= ns - ns // 2
    tau_scale = abs(vals["tau"]) if vals.get("tau") else np.inf
    rates, errs = [], []
    for half_sel in (lower, upper):
        P = m * (C[:, half_sel] * U[:, half_sel]).sum(axis=1) / area          # x-momentum per wall area
        rate, _, err = fit_line(t_w - t_w[0], P, float(np.mean(np.diff(t_w))) if len(t_w) > 1 else 1.0)
        rates.append(rate)
        errs.append(err)
    k = int(np.argmax(np.abs(rates)))
    add("momentum_drift", max(abs(rates[k]) / (tol * tau_scale + 2 * errs[k]), max(errs) / (tol * tau_scale)), 1.0)
    vals.update(dP_dt_lower=rates[0], dP_dt_lower_err=errs[0], dP_dt_upper=rates[1], dP_dt_upper_err=errs[1])

    nu_of = lambda n: n * SPHERE_VOLUME / slice_volume  # noqa: E731
    nu1, nu2, nua = nu_of(n1), nu_of(n2), nu_of(nall)
    occ_all = (nall >= 1) & (nall[::-1] >= 1)
    asym = lambda nu: float(np.max(np.abs(nu - nu[::-1])))  # noqa: E731
    a_nu = asym(nua)
    a_u = float(np.nanmax(np.abs(uall + uall[::-1] - 1.0)[occ_all])) if occ_all.any() else np.inf
    add("symmetry", max(a_nu / (tol / 2), a_u / tol), 1.0)
    add("asym_growth", asym(nu2) - asym(nu1), tol / 4)
    vals.update(nu_asymmetry=a_nu, u_asymmetry=a_u, nu_profile=nua.tolist(), u_profile=uall.tolist(),
                slice_y=np.asarray(slice_y).tolist())

    # compaction: the mass fraction X in the central half of the gap must not drift detectably over the last
    # ``compaction_window`` (default 2 x window): |dX/dt| <= 2 err (least squares, autocorrelation-corrected).
    # Measured on the thesis scene (e = 0.9, pi/5): X grows by ~0.005 per 100 d/V for 700 d/V while T_mean is flat
    # to 2 % and every other criterion passes; on a 100 d/V window the drift (intermittent) passes this test by
    # chance at ~1/3 of the windows, on 200 d/V first at t = 800 (benchmarks/results/dem_cost.txt).
    cwin = 2.0 * window if compaction_window is None else float(compaction_window)
    Ca = np.asarray(counts, float)
    q = ns // 4
    if t[-1] - t[0] < cwin * 0.999 or q == 0:
        add("compaction", np.inf, 1.0)
        vals["compaction_window"] = cwin
    else:
        selc = t >= t[-1] - cwin
        Cc = Ca[selc]
        X = Cc[:, q:ns - q].sum(axis=1) / np.maximum(Cc.sum(axis=1), 1e-300)
        tt = t[selc] - t[selc][0]
        rate, _, err = fit_line(tt, X, float(np.mean(np.diff(tt))) if len(tt) > 1 else 1.0)
        add("compaction", abs(rate) / (2.0 * err) if err > 0 else np.inf, 1.0)
        vals.update(core_fraction=float(X.mean()), compaction_rate=rate, compaction_rate_err=err,
                    compaction_z=rate / err if err > 0 else float("inf"), compaction_window=cwin)

    res["criteria"] = crit
    res["values"] = vals
    res["measure"] = float(max(c["value"] / c["threshold"] if c["threshold"] > 0 else np.inf
                               for c in crit.values()))
    res["steady"] = bool(all(c["ok"] for c in crit.values()))
    res["failing"] = [k for k, c in crit.items() if not c["ok"]]
    return res
