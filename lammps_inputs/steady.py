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

``measure`` is the largest ratio value/threshold over the criteria (``<= 1`` means steady); it is what the
runner's log shows.

Haff (homogeneous) cooling: ``T_mean`` keeps decreasing, its log-log slope against ``t`` over the last half
of the run is at most ``-1.5`` (Haff's law gives ``-2``) and it has fallen below ``haff_drop`` (5 %) of its
maximum; then no steady state will come and the runner reports ``haff_cooling``.
"""
from __future__ import annotations

import numpy as np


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


def haff_check(t: np.ndarray, T: np.ndarray, *, t_min: float = 20.0, drop: float = 0.05,
               slope_max: float = -1.5) -> dict:
    """Log-log slope of T_mean(t) over the last half of the run and the drop from its maximum."""
    t = np.asarray(t, float)
    T = np.asarray(T, float)
    out = {"haff": False, "slope": None, "T_over_Tmax": None}
    if len(t) < 10 or t[-1] < t_min:
        return out
    sel = (t >= 0.5 * t[-1]) & (T > 0)
    if sel.sum() < 5:
        return out
    slope = float(np.polyfit(np.log(t[sel]), np.log(T[sel]), 1)[0])
    ratio = float(T[-max(1, len(T) // 50):].mean() / np.max(T))
    out.update(slope=slope, T_over_Tmax=ratio, haff=bool(slope <= slope_max and ratio <= drop))
    return out


def evaluate(t, T, tau_bot, tau_top, sig_bot, sig_top, counts, ux, *, H: float, slice_y: np.ndarray,
             slice_volume: float, window: float, tol: float = 0.1, n_blocks: int = 8) -> dict:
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
    m = np.pi / 6.0
    area = slice_volume / max(np.diff(np.asarray(slice_y, float)).mean(), 1e-12) if len(slice_y) > 1 else np.inf
    ns = C.shape[1]
    lower = np.arange(ns) < ns // 2
    upper = np.arange(ns) >= ns - ns // 2
    tau_scale = abs(vals["tau"]) if vals.get("tau") else np.inf
    rates, errs = [], []
    for half_sel in (lower, upper):
        P = m * (C[:, half_sel] * U[:, half_sel]).sum(axis=1) / area          # x-momentum per wall area
        tt = t_w - t_w[0]
        coef = np.polyfit(tt, P, 1)
        resid = P - np.polyval(coef, tt)
        dts = float(np.mean(np.diff(t_w))) if len(t_w) > 1 else 1.0
        tau_int = autocorr_time(resid, dts)
        n_eff = max(2.0, len(tt) * dts / (2.0 * tau_int))
        err = float(np.std(resid) / (np.std(tt) * np.sqrt(n_eff))) if np.std(tt) > 0 else np.inf
        rates.append(float(coef[0]))
        errs.append(err)
    k = int(np.argmax(np.abs(rates)))
    add("momentum_drift", max(abs(rates[k]) / (tol * tau_scale + 2 * errs[k]), max(errs) / (tol * tau_scale)), 1.0)
    vals.update(dP_dt_lower=rates[0], dP_dt_lower_err=errs[0], dP_dt_upper=rates[1], dP_dt_upper_err=errs[1])

    nu_of = lambda n: n * (np.pi / 6.0) / slice_volume  # noqa: E731
    nu1, nu2, nua = nu_of(n1), nu_of(n2), nu_of(nall)
    occ_all = (nall >= 1) & (nall[::-1] >= 1)
    asym = lambda nu: float(np.max(np.abs(nu - nu[::-1])))  # noqa: E731
    a_nu = asym(nua)
    a_u = float(np.nanmax(np.abs(uall + uall[::-1] - 1.0)[occ_all])) if occ_all.any() else np.inf
    add("symmetry", max(a_nu / (tol / 2), a_u / tol), 1.0)
    add("asym_growth", asym(nu2) - asym(nu1), tol / 4)
    vals.update(nu_asymmetry=a_nu, u_asymmetry=a_u, nu_profile=nua.tolist(), u_profile=uall.tolist(),
                slice_y=np.asarray(slice_y).tolist())

    res["criteria"] = crit
    res["values"] = vals
    res["measure"] = float(max(c["value"] / c["threshold"] if c["threshold"] > 0 else np.inf
                               for c in crit.values()))
    res["steady"] = bool(all(c["ok"] for c in crit.values()))
    res["failing"] = [k for k, c in crit.items() if not c["ok"]]
    return res
