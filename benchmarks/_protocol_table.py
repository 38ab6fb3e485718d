"""Analysis of benchmarks/dem_protocol.py's runs: replay of the steady test, protocol profile, errors, CPU."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lammps_inputs import deck as _deck, runner, steady
from lammps_inputs.formats import SPHERE_VOLUME

FIELDS = ("nu", "u", "T")


def window_profile(s: dict, sc: dict, t0: float, t1: float, n_blocks: int = 5) -> dict:
    """nu, u, T per slice over (t0, t1] with block errors (``n_blocks`` consecutive blocks), and the scalars
    T_mean, tau/sigma (walls' means), u_w (mean slip of the two wall slices)."""
    sel = (s["t"] > t0 + 1e-12) & (s["t"] <= t1 + 1e-12)
    d = sc["deck"]
    vol = sc["wall_area"] * (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
    C, U, T = (np.asarray(s[k])[sel] for k in ("count", "ux", "T_slice"))
    occ = np.nonzero(s["count"].mean(axis=0) >= 1.0)[0]

    def fields(c, u, tt):
        n = c.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return {"nu": n / len(c) * SPHERE_VOLUME / vol, "u": (c * u).sum(0) / n, "T": (c * tt).sum(0) / n}

    blocks = [fields(c, u, tt) for c, u, tt in zip(np.array_split(C, n_blocks), np.array_split(U, n_blocks),
                                                   np.array_split(T, n_blocks))]
    out = {"fields": fields(C, U, T), "errors": {}, "occ": occ, "samples": int(sel.sum())}
    for k in FIELDS:
        b = np.array([bl[k] for bl in blocks])
        out["errors"][k] = b.std(axis=0, ddof=1) / math.sqrt(n_blocks)
    sc_series = {"T_mean": s["T_mean"][sel],
                 "u_w": 0.5 * (U[:, occ[0]] + 1.0 - U[:, occ[-1]])}
    out["scalars"] = {k: steady.mean_err(v, n_blocks) for k, v in sc_series.items()}
    # tau/sigma: ratio of the block means of the walls' mean stresses (a sample interval may see no wall contact)
    tb = steady.block_means(s["tau_bottom"][sel] + s["tau_top"][sel], n_blocks)
    sb = steady.block_means(s["sigma_bottom"][sel] + s["sigma_top"][sel], n_blocks)
    r = tb.sum() / sb.sum()
    out["scalars"]["tau_over_sigma"] = (float(r), float(np.std(tb / sb, ddof=1) / math.sqrt(n_blocks)))
    return out


def stationary_errors(s: dict, sc: dict, t0: float, t1: float) -> dict:
    """Per field (nu, u, T) and slice: the sample scatter ``sd`` and integrated autocorrelation time ``tau`` on the
    (stationary) window (t0, t1], for errors of a mean over any length ``L``: ``sd sqrt(2 tau / L)`` (the 5-block
    errors of a 50 d/V window miss the slow profile fluctuations: tau_int of u up to 50 d/V on the e = 0.9 run)."""
    sel = (s["t"] > t0 + 1e-12) & (s["t"] <= t1 + 1e-12)
    d = sc["deck"]
    vol = sc["wall_area"] * (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
    dts = float(np.mean(np.diff(s["t"][sel])))
    series = {"nu": np.asarray(s["count"])[sel] * SPHERE_VOLUME / vol,
              "u": np.nan_to_num(np.asarray(s["ux"])[sel]), "T": np.nan_to_num(np.asarray(s["T_slice"])[sel])}
    occ = np.nonzero(s["count"].mean(axis=0) >= 1.0)[0]
    U = series["u"]
    series["T_mean"] = np.asarray(s["T_mean"])[sel][:, None]
    series["u_w"] = (0.5 * (U[:, occ[0]] + 1.0 - U[:, occ[-1]]))[:, None]
    out = {}
    for k, X in series.items():
        X = X - X.mean(axis=0)
        sd = X.std(axis=0)
        tau = np.array([steady.autocorr_time(X[:, j], dts) if sd[j] > 0 else dts for j in range(X.shape[1])])
        out[k] = (sd, tau) if k in FIELDS else (float(sd[0]), float(tau[0]))
    return out


def with_stationary_errors(p: dict, stat: dict, length: float) -> dict:
    """The profile ``p`` with its errors replaced by ``sd sqrt(2 tau / length)`` from ``stationary_errors``."""
    err = {k: sd * np.sqrt(2.0 * tau / length) for k, (sd, tau) in stat.items()}
    scal = dict(p["scalars"])
    for k in ("T_mean", "u_w"):
        scal[k] = (scal[k][0], float(err[k]))
    return dict(p, errors={k: err[k] for k in FIELDS}, scalars=scal)


def compare(a: dict, b: dict) -> dict:
    """chi^2/slice and max|z| of a against b per field over the occupied slices; relative scalar differences."""
    occ = a["occ"]
    out = {}
    for k in FIELDS:
        z = (a["fields"][k] - b["fields"][k])[occ] / np.hypot(a["errors"][k], b["errors"][k])[occ]
        z = z[np.isfinite(z)]
        out[k] = (float(np.mean(z * z)), float(np.max(np.abs(z))))
    for k, (m, e) in a["scalars"].items():
        mb, eb = b["scalars"][k]
        out[k] = ((m - mb) / mb, math.hypot(e, eb) / abs(mb))
    return out


def load(d: Path):
    st = json.loads((d / "run.json").read_text())
    sc = json.loads((d / "scene.json").read_text())
    s = runner.load_series(d, len(st["chunks"]), sc)
    return st, sc, s


def replay(st, sc, s, window: float, production: float, every: float = 25.0, relaxation="upper") -> dict:
    dk = sc["deck"]
    sw = (dk["slice_hi"] - dk["slice_lo"]) / dk["n_slices"]
    r = steady.first_steady(s["t"], s["T_mean"], s["tau_bottom"], s["tau_top"], s["sigma_bottom"], s["sigma_top"],
                            s["count"], s["ux"], every=every, H=sc["H"], slice_y=_deck.slice_centres(sc["H"], dk["n_slices"]),
                            slice_volume=sc["wall_area"] * sw, window=window, production=production,
                            tol=sc["params"]["steady_tol"], relaxation=relaxation)
    return r


def null_chi2(s, sc, P: float, late: float, span: float = 1000.0) -> tuple[str, float]:
    """The FP criterion's noise floor: max-field chi^2/slice of every P-long window in [t_end - late - span,
    t_end - late] against the last ``late`` d/V of the same run (median and max; a flow already steady there
    shows what the 5-block errors of a P-long window give against a stationary late window).  Returns the text and
    the max with tau_int errors (inf when the run is too short for it)."""
    t_end = float(s["t"][-1])
    if t_end - late - span < 0.25 * t_end:
        return "-", float("inf")
    lp = window_profile(s, sc, t_end - late, t_end)
    st = stationary_errors(s, sc, t_end - late, t_end)
    lps = with_stationary_errors(lp, st, late)
    chi, chis = [], []
    for a in np.arange(t_end - late - span, t_end - late - P + 1e-9, P):
        w = window_profile(s, sc, a, a + P)
        chi.append(max(compare(w, lp)[k][0] for k in FIELDS))
        chis.append(max(compare(with_stationary_errors(w, st, P), lps)[k][0] for k in FIELDS))
    return (f"{np.median(chi):.1f} / {np.max(chi):.1f}; tau_int errors {np.median(chis):.1f} / {np.max(chis):.1f}",
            float(np.max(chis)))


def validation(out: Path, cases=((25.0, 100.0), (40.0, 200.0), (50.0, 200.0), (40.0, 250.0), (50.0, 250.0), (100.0, 500.0)),
               late: float = 500.0, tests=(None, "point", "upper")):
    """The steady test against the long runs: per run and (production P, window W), the first pass t_s and the
    protocol profile [t_s, t_s + P] against the rest of the run after it (its last ``late`` d/V at most, at least
    150 d/V).  A false
    positive: certified, and the late window differs beyond errors: chi^2/slice > 4 in nu, u or T (5-block errors of
    one run underestimate the seed-to-seed scatter by F = 1.6-2.3, benchmarks/results/dem_cost.txt, so chi^2/slice
    up to ~F^2 is agreement), or a scalar T_mean, tau/sigma, u_w more than 3 errors off."""
    print(f"# validation of the steady test (replayed every 25 d/V) against the rest of each run; test: window = the "
          f"two-window drift test alone, +relax upper / point = with the relaxation bound (steady.relaxation_bound); FP: "
          f"chi2/slice > 4 or a scalar |z| > 3 with 5-block errors; the same with tau_int errors (stationary_errors of the "
          f"late window: T_mean and u_w z); and against the null (max-field chi2 with tau_int errors above the null's "
          f"max); null: median / max "
          f"of the max-field chi2/slice of P-long windows in the 1000 d/V before the late window against it")
    print("| run | run to | late window | P / W | test | t_s | chi2/slice nu, u, T (max|z|) | T_mean, tau/sigma, u_w: rel. diff (z) | false positive | null |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for d in sorted(q for q in out.iterdir() if (q / "run.json").exists()):
        st, sc, s = load(d)
        t_end = float(s["t"][-1])
        for P, W in cases:
            nul, nul_max = null_chi2(s, sc, P, late)
            for relax in tests:
                r = replay(st, sc, s, W, P, relaxation=relax)
                ts = r["t_steady"]
                head = f"| {d.name} | {t_end:.0f} | {t_end - late:.0f}-{t_end:.0f} | {P:g} / {W:g} | {'+relax ' + relax if relax else 'window'} |"
                if ts is None:
                    print(f"{head} not certified | - | - | - | {nul} |")
                    continue
                t_late = max(ts + P, t_end - late)      # the rest of the run after the protocol window, at most `late`
                if t_end - t_late < 150.0:
                    print(f"{head} {ts:.0f} | (less than 150 d/V after it) | - | - | {nul} |")
                    continue
                pw, lw = window_profile(s, sc, ts, ts + P), window_profile(s, sc, t_late, t_end)
                c = compare(pw, lw)
                stat = stationary_errors(s, sc, t_late, t_end)
                cs = compare(with_stationary_errors(pw, stat, P), with_stationary_errors(lw, stat, t_end - t_late))
                zs = {k: c[k][0] / c[k][1] for k in ("T_mean", "tau_over_sigma", "u_w")}
                zss = {k: cs[k][0] / cs[k][1] for k in ("T_mean", "u_w")}
                fp = any(c[k][0] > 4 for k in FIELDS) or any(abs(z) > 3 for z in zs.values())
                fps = any(cs[k][0] > 4 for k in FIELDS) or any(abs(z) > 3 for z in zss.values())
                # against the null: the protocol window further from the late window than any stationary P-window
                fpn = "-" if not np.isfinite(nul_max) else ("YES" if max(cs[k][0] for k in FIELDS) > nul_max else "no")
                print(f"{head} {ts:.0f} | "
                      + ", ".join(f"{c[k][0]:.2f} ({c[k][1]:.1f})" for k in FIELDS) + "; tau_int errors "
                      + ", ".join(f"{cs[k][0]:.2f} ({cs[k][1]:.1f})" for k in FIELDS) + " | "
                      + ", ".join(f"{100 * c[k][0]:+.1f} % ({zs[k]:+.1f})" for k in ("T_mean", "tau_over_sigma", "u_w"))
                      + "; tau_int errors " + ", ".join(f"{zss[k]:+.1f}" for k in ("T_mean", "u_w"))
                      + f" | {'YES' if fp else 'no'}; {'YES' if fps else 'no'}; {fpn} | {nul} |")


def equal_window(out: Path, ref: str, a0: float, a1: float, plot=None):
    """Every run against the reference run on the same time window [a0, a1] (the flow drifts slowly: equal times
    compare the protocols, not the drift): chi^2/slice and max|z| of nu, u, T; relative differences of T_mean,
    tau/sigma, u_w; and the CPU each run spends to reach a1."""
    rp = None
    rows = []
    e_ref = json.loads((out / ref / "scene.json").read_text())["e"]
    for d in sorted(q for q in out.iterdir() if (q / "run.json").exists()):
        st, sc, s = load(d)
        if s["t"][-1] < a1 - 1.0 or sc["e"] != e_ref:
            continue
        rows.append((d.name, sc["kn"], sc["dt"], st["cpu_seconds"] / s["t"][-1], window_profile(s, sc, a0, a1)))
        if d.name == ref:
            rp = rows[-1][-1]
    if rp is None:
        print(f"# reference {ref} not found or shorter than {a1}")
        return
    print(f"# against {ref} on t = [{a0:g}, {a1:g}] (5 block errors each)")
    print("| run | k_n | dt | CPU s to t = a1 | nu | u | T | T_mean | tau/sigma | u_w |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    pts = []
    for name, kn, dt, cpu_per, pr in rows:
        c = compare(pr, rp)
        print(f"| {name} | {kn:.4g} | {dt:.3g} | {cpu_per * a1:.0f} | "
              + " | ".join(f"{c[k][0]:.2f} / {c[k][1]:.1f}" for k in FIELDS) + " | "
              + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} %" for k in ("T_mean", "tau_over_sigma", "u_w")) + " |")
        pts.append((name, cpu_per * a1, max(c[k][0] for k in FIELDS), abs(c["u_w"][0])))
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(1, 2, figsize=(10, 4))
        for name, cpu, chi, uw in pts:
            lab = name.replace("pi5_", "").replace("_s1", "")
            axs[0].scatter(cpu, chi, label=lab)
            axs[1].scatter(cpu, 100 * uw, label=lab)
        axs[0].set_ylabel("max chi^2/slice (nu, u, T) against the reference")
        axs[1].set_ylabel("|relative difference of u_w| (%)")
        for ax in axs:
            ax.set_xlabel(f"CPU s to t = {a1:g} d/V")
            ax.set_xscale("log")
        axs[1].legend(fontsize=6)
        fig.suptitle(f"against {ref}, t = [{a0:g}, {a1:g}] (shared 2-core machine; CPU s)")
        fig.tight_layout()
        fig.savefig(plot, dpi=110)


def pairs(out: Path, spec: str):
    """Windows of two runs compared (``RUN:a0:a1=RUN:a0:a1;...``): does another start land in the same state?"""
    print("# start against start: chi^2/slice / max|z| of nu, u, T; relative difference +- error of T_mean, tau/sigma, u_w")
    print("| run A [window] | run B [window] | nu | u | T | T_mean | tau/sigma | u_w |")
    print("|---|---|---|---|---|---|---|---|")
    for pair in filter(None, spec.split(";")):
        (na, a0, a1), (nb, b0, b1) = (x.split(":") for x in pair.split("="))
        sa, sb = (load(out / n) for n in (na, nb))
        pa = window_profile(sa[2], sa[1], float(a0), float(a1))
        pb = window_profile(sb[2], sb[1], float(b0), float(b1))
        c = compare(pa, pb)
        print(f"| {na} [{a0}, {a1}] | {nb} [{b0}, {b1}] | " + " | ".join(f"{c[k][0]:.2f} / {c[k][1]:.1f}" for k in FIELDS)
              + " | " + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} %" for k in ("T_mean", "tau_over_sigma", "u_w")) + " |")


def slow_trace(out: Path, step: float = 100.0):
    """Per run and per ``step`` d/V: T_mean, tau/sigma, mean wall slip u_w, u and nu of the second occupied slice,
    core (central half) nu and T: the slow mode."""
    print(f"# slow-mode trace per {step:g} d/V (runner per-slice series): T_mean (1e-3), tau/sigma, u_w, u and nu of the "
          f"2nd occupied slice, core nu, core T (1e-3)")
    for d in sorted(q for q in out.iterdir() if (q / "run.json").exists()):
        st, sc, s = load(d)
        print(d.name)
        for a0 in np.arange(0.0, s["t"][-1] - 1.0, step):
            p = window_profile(s, sc, a0, a0 + step)
            f, occ, sc_ = p["fields"], p["occ"], p["scalars"]
            ns = len(f["nu"])
            q = ns // 4
            print(f"  {a0:5.0f}-{a0 + step:5.0f}: {1e3 * sc_['T_mean'][0]:.4f} {sc_['tau_over_sigma'][0]:.4f} "
                  f"{sc_['u_w'][0]:.4f} {f['u'][occ[1]]:.4f} {f['nu'][occ[1]]:.3f} {np.mean(f['nu'][q:ns - q]):.4f} "
                  f"{1e3 * np.mean(f['T'][q:ns - q]):.3f}")


def main(out: Path, a):
    validation(out, late=a.late)
    print()
    if a.validate_only:
        return
    if a.reference and a.equal_window:
        a0, a1 = (float(x) for x in a.equal_window.split(","))
        equal_window(out, a.reference, a0, a1, a.plot)
        print()
    if a.pairs:
        pairs(out, a.pairs)
        print()
    if a.trace:
        slow_trace(out)
        print()
    P, W, late = a.production, a.window, a.late
    rows = []
    ref = None
    for d in sorted(p for p in out.iterdir() if (p / "run.json").exists()):
        st, sc, s = load(d)
        t_end = float(s["t"][-1])
        cpu_per = st["cpu_seconds"] / t_end
        r = replay(st, sc, s, W, P)
        ts = r["t_steady"]
        row = {"name": d.name, "kn": sc["kn"], "dt": sc["dt"], "t_end": t_end, "cpu_per": cpu_per, "t_s": ts,
               "last_fail": r["trace"][-1][2] if r["trace"] and ts is None else []}
        if ts is not None and ts + P <= t_end + 1e-9:
            row["prot"] = window_profile(s, sc, ts, ts + P)
            row["cpu_to"] = cpu_per * (ts + P)
        if t_end - late >= (ts or 0) + P and t_end >= 2 * late:
            row["late"] = window_profile(s, sc, t_end - late, t_end)
            if "prot" in row:
                row["self"] = compare(row["prot"], row["late"])
        row["stiffness"] = (runner.stiffness_check(row.get("late", row.get("prot", {})).get("fields", {}) | {"y": _deck.slice_centres(sc["H"], sc["deck"]["n_slices"])},
                                                   {"sigma_bottom": float(np.mean(s["sigma_bottom"][-500:])),
                                                    "sigma_top": float(np.mean(s["sigma_top"][-500:]))}, None,
                                                   sc["kn"], 0.01, 1e5) if ("late" in row or "prot" in row) else None)
        rows.append(row)
        if a.reference and d.name == a.reference:
            ref = row
    _print(rows, ref, P, W, late, out)
    return rows


def _fmt(x, f="{:.2f}"):
    return "-" if x is None else f.format(x)


def _print(rows, ref, P, W, late, out):
    print(f"# runs in {out}; steady test replayed every 25 d/V: 2 windows of W = {W:g} d/V, production P = {P:g} d/V; "
          f"profiles from the runner's per-slice series (0.2 d/V samples), 5 block errors")
    print(f"# self: protocol profile [t_s, t_s + P] against the same run's last {late:g} d/V (chi2/slice, max|z|)")
    print("| run | k_n | dt | CPU s/(d/V) | run to | t_s | CPU to t_s+P | self nu | self u | self T | "
          "T_mean | tau/sigma | u_w | max(1-f_r) | min k_n/sigma |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        sf = r.get("self", {})
        pr = r.get("prot", r.get("late"))
        scal = pr["scalars"] if pr else {}
        cell = lambda k: (f"{sf[k][0]:.2f} / {sf[k][1]:.1f}" if k in sf else "-")  # noqa: E731
        sk = r["stiffness"] or {}
        print(f"| {r['name']} | {r['kn']:.4g} | {r['dt']:.3g} | {r['cpu_per']:.3f} | {r['t_end']:.0f} | "
              f"{_fmt(r['t_s'], '{:.0f}')} | {_fmt(r.get('cpu_to'), '{:.0f}')} | {cell('nu')} | {cell('u')} | {cell('T')} | "
              + " | ".join(f"{scal[k][0]:.4g} +- {100 * scal[k][1] / abs(scal[k][0]):.1f} %" if k in scal else "-"
                           for k in ("T_mean", "tau_over_sigma", "u_w"))
              + f" | {_fmt(sk.get('max_1_minus_fr'), '{:.3f}')} | {_fmt(sk.get('min_kn_over_sigma'), '{:.3g}')} |")
        if r["t_s"] is None and r["last_fail"]:
            print(f"|   not certified by t = {r['t_end']:.0f}: failing {r['last_fail']} | | | | | | | | | | | | | | |")
    if ref is not None:
        rp = ref.get("late") or ref.get("prot")
        print(f"\n# against the reference {ref['name']} ({'last ' + str(late) + ' d/V' if 'late' in ref else 'protocol window'}): "
              f"chi2/slice / max|z| for nu, u, T; relative difference +- error of T_mean, tau/sigma, u_w")
        print("| run | CPU to t_s+P | nu | u | T | T_mean | tau/sigma | u_w |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows:
            if "prot" not in r or r is ref:
                continue
            c = compare(r["prot"], rp)
            print(f"| {r['name']} | {r['cpu_to']:.0f} | " + " | ".join(f"{c[k][0]:.2f} / {c[k][1]:.1f}" for k in FIELDS)
                  + " | " + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} %" for k in ("T_mean", "tau_over_sigma", "u_w"))
                  + " |")
            r["vs_ref"] = c
