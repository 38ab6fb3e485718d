"""Speed against error of the DEM protocol's stiffness and step (issue 15): variants continued from one state.

Every variant (and the hard reference, k_n = 2e5 at t_c/50) is a run of benchmarks/dem_protocol.py started from
the last dump of the same finished run (``init=cont:BASE``), so each needs only a re-relaxation ``R`` after the
switch of k_n or dt plus a production window: all are compared on the same window [R, R + P] after the switch.

* Re-settling (``settle_time``): per ``bin`` d/V after the switch, T_mean, tau/sigma, the mean wall slip u_w and the
  central-half mass fraction X (core compaction); settled from the first bin after which every bin mean stays
  within 3 errors (stationary sd and tau_int of the production window) of the production mean.
* Errors (``window_stats``): per slice, sd sqrt(2 tau_int / L) with sd from the run's own window and tau_int from a
  long stationary window of the base run (``tau_from``; a 120 d/V window cannot resolve tau_int ~ 50 d/V);
  scalars likewise, tau/sigma through its linearised residual series (a - r b)/<b>.
* Cost: CPU s per d/V of each run (LAMMPS CPU over its length, this box); CPU to a certified steady profile plus
  production = that rate x (t_s + P_protocol), t_s the first certification of the default protocol measured on the
  long runs (the variants do not change the physical slow mode that sets t_s; stated, not measured per variant).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from benchmarks._protocol_table import FIELDS, load
from lammps_inputs import deck as _deck, runner, steady
from lammps_inputs.formats import SPHERE_VOLUME

SCALARS = ("T_mean", "tau_over_sigma", "u_w")


def _series(s: dict, sc: dict, sel: np.ndarray) -> dict:
    """Per-sample fields (nu, u, T per slice) and scalar series on the samples ``sel``."""
    d = sc["deck"]
    vol = sc["wall_area"] * (d["slice_hi"] - d["slice_lo"]) / d["n_slices"]
    occ = np.nonzero(np.asarray(s["count"]).mean(axis=0) >= 1.0)[0]
    c = np.asarray(s["count"], float)[sel]
    U = np.nan_to_num(np.asarray(s["ux"], float)[sel])
    a = np.asarray(s["tau_bottom"])[sel] + np.asarray(s["tau_top"])[sel]
    b = np.asarray(s["sigma_bottom"])[sel] + np.asarray(s["sigma_top"])[sel]
    ns = c.shape[1]
    q = ns // 4
    return {"nu": c * SPHERE_VOLUME / vol, "u": U, "T": np.nan_to_num(np.asarray(s["T_slice"], float)[sel]),
            "count": c, "occ": occ, "T_mean": np.asarray(s["T_mean"])[sel], "u_w": 0.5 * (U[:, occ[0]] + 1.0 - U[:, occ[-1]]),
            "tau_sum": a, "sigma_sum": b, "X": c[:, q:ns - q].sum(axis=1) / np.maximum(c.sum(axis=1), 1)}


def _sel(s: dict, t0: float, t1: float) -> np.ndarray:
    t = np.asarray(s["t"])
    return (t > t0 + 1e-12) & (t <= t1 + 1e-12)


def _ratio_residual(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray]:
    """r = <a>/<b> and the linearised residual (a - r b)/<b> whose mean's error is the error of r."""
    r = float(a.mean() / b.mean())
    return r, (a - r * b) / b.mean()


def autocorr_times(s: dict, sc: dict, t0: float, t1: float) -> dict:
    """tau_int per slice (nu, u, T) and of the scalar series on the stationary window (t0, t1]."""
    sel = _sel(s, t0, t1)
    dts = float(np.mean(np.diff(np.asarray(s["t"])[sel])))
    x = _series(s, sc, sel)
    out = {k: np.array([steady.autocorr_time(x[k][:, j], dts) if x[k][:, j].std() > 0 else dts
                        for j in range(x[k].shape[1])]) for k in FIELDS}
    out["T_mean"] = steady.autocorr_time(x["T_mean"], dts)
    out["u_w"] = steady.autocorr_time(x["u_w"], dts)
    out["tau_over_sigma"] = steady.autocorr_time(_ratio_residual(x["tau_sum"], x["sigma_sum"])[1], dts)
    out["X"] = steady.autocorr_time(x["X"], dts)
    return out


def window_stats(s: dict, sc: dict, t0: float, t1: float, tau: dict) -> dict:
    """Mean profile (nu, u, T: count-weighted) and scalars on (t0, t1] with errors sd sqrt(2 tau_int / L)."""
    sel = _sel(s, t0, t1)
    L = t1 - t0
    x = _series(s, sc, sel)
    c = x["count"]
    n = c.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fields = {"nu": x["nu"].mean(axis=0), "u": (c * x["u"]).sum(0) / n, "T": (c * x["T"]).sum(0) / n}
    errors = {k: x[k].std(axis=0) * np.sqrt(2.0 * tau[k] / L) for k in FIELDS}
    r, res = _ratio_residual(x["tau_sum"], x["sigma_sum"])
    scal = {"T_mean": (float(x["T_mean"].mean()), float(x["T_mean"].std() * math.sqrt(2 * tau["T_mean"] / L))),
            "u_w": (float(x["u_w"].mean()), float(x["u_w"].std() * math.sqrt(2 * tau["u_w"] / L))),
            "tau_over_sigma": (r, float(res.std() * math.sqrt(2 * tau["tau_over_sigma"] / L)))}
    sig = {"sigma_bottom": float(np.mean(np.asarray(s["sigma_bottom"])[sel])),
           "sigma_top": float(np.mean(np.asarray(s["sigma_top"])[sel]))}
    return {"fields": fields, "errors": errors, "scalars": scal, "occ": x["occ"], "sigma": sig}


def compare(a: dict, b: dict) -> dict:
    """chi^2/slice and max|z| of a against b per field (occupied slices); scalars: (rel. diff, its error, z)."""
    out = {}
    occ = a["occ"]
    for k in FIELDS:
        z = (a["fields"][k] - b["fields"][k])[occ] / np.hypot(a["errors"][k], b["errors"][k])[occ]
        z = z[np.isfinite(z)]
        out[k] = (float(np.mean(z * z)), float(np.max(np.abs(z))))
    for k in SCALARS:
        (m, e), (mb, eb) = a["scalars"][k], b["scalars"][k]
        out[k] = ((m - mb) / mb, math.hypot(e, eb) / abs(mb), (m - mb) / math.hypot(e, eb))
    return out


def settle_time(s: dict, sc: dict, R_max: float, t_end: float, tau: dict, width: float = 10.0,
                t0: float = 0.0) -> tuple[float, dict]:
    """First bin start after which every ``width``-bin mean of T_mean, tau/sigma, u_w and X stays within 3 errors
    of the mean over [R_max, t_end] (errors of a bin: sd sqrt(2 tau_int / width), tau_int at least width/2 is
    not assumed); times from the switch at ``t0``; and the bin table."""
    ref = _series(s, sc, _sel(s, t0 + R_max, t_end))
    edges = np.arange(t0, t_end - width + 1e-9, width)
    rows = {k: [] for k in ("T_mean", "tau_over_sigma", "u_w", "X")}
    bad_until = 0.0
    for a0 in edges:
        x = _series(s, sc, _sel(s, a0, a0 + width))
        vals = {"T_mean": x["T_mean"].mean(), "u_w": x["u_w"].mean(), "X": x["X"].mean(),
                "tau_over_sigma": x["tau_sum"].mean() / x["sigma_sum"].mean()}
        for k, v in vals.items():
            if k == "tau_over_sigma":
                m, res = _ratio_residual(ref["tau_sum"], ref["sigma_sum"])
                sd = res.std()
            else:
                m, sd = ref[k].mean(), ref[k].std()
            err = sd * math.sqrt(2.0 * max(tau[k], 0.1) / width)
            rows[k].append((float(v), float((v - m) / err)))
            if abs((v - m) / err) > 3.0:
                bad_until = a0 + width - t0
    return bad_until, {"t": edges - t0, **rows}


def cpu_per_unit(st: dict, s: dict) -> float:
    """LAMMPS CPU s per d/V of the run."""
    return float(st["cpu_seconds"]) / float(np.asarray(s["t"])[-1])


def front(out: Path, base: str, ref: str, variants: list[str], R: float, P: float, tau_from: tuple[float, float],
          t_s: float, P_protocol: float, default: str | None = None, plot=None, labels=None, save=None,
          group: str = "") -> list[dict]:
    """The table of the module docstring (printed) and, with ``plot``, CPU against error; costs relative to the
    run ``default`` (today's defaults continued the same way); with ``save``, the summary rows as JSON for
    ``combined`` (``group``: the scene / seed label of this front)."""
    bst, bsc, bs = load(out / base)
    tau = autocorr_times(bs, bsc, *tau_from)
    runs, t0 = {}, {}
    for spec in [ref] + [v for v in variants if v.partition("@")[0] != ref.partition("@")[0]]:
        name, _, off = spec.partition("@")     # RUN@t0: a run whose switch (continuation) happened at t = t0
        t0[name] = float(off or 0.0)
        if not (out / name / "run.json").exists() or not (out / name / "chunks" / "data.0.npz").exists():
            print(f"# {name}: not run (CPU budget / deadline)")
            continue
        st, sc, s = load(out / name)
        if float(np.asarray(s["t"])[-1]) < t0[name] + R + P - 0.5:
            print(f"# {name}: run to t = {float(np.asarray(s['t'])[-1]):.0f} only (< R + P = {R + P:g}): left out")
            continue
        runs[name] = (st, sc, s)
    ref = ref.partition("@")[0]
    if ref not in runs:
        print(f"# reference {ref} not finished: no front")
        return []
    w = {n: window_stats(s, sc, t0[n] + R, t0[n] + R + P, tau) for n, (st, sc, s) in runs.items()}
    cpu0 = None
    rows = []
    for n, (st, sc, s) in runs.items():
        cpu = cpu_per_unit(st, s)
        y = _deck.slice_centres(sc["H"], sc["deck"]["n_slices"])
        stiff = runner.stiffness_check(dict(w[n]["fields"], y=y), w[n]["sigma"], None, sc["kn"], 0.05, 1e5)
        tset, trace = settle_time(s, sc, R, float(np.asarray(s["t"])[-1]), tau, t0=t0[n])
        row = {"name": n, "label": (labels or {}).get(n, n), "kn": sc["kn"], "nc": sc["contact"]["nc"], "dt": sc["dt"],
               "cpu_per": cpu, "cpu_to": cpu * (t_s + P_protocol), "settle": tset, "trace": trace,
               "fr": stiff["max_1_minus_fr"], "kos": stiff["min_kn_over_sigma"], "e_mean": sc["contact"].get("e_mean"),
               "vs_ref": compare(w[n], w[ref]) if n != ref else None, "stats": w[n]}
        rows.append(row)
        if n == default.partition("@")[0]:
            cpu0 = cpu
    _print_front(rows, ref, R, P, tau_from, t_s, P_protocol, cpu0)
    print(f"# null (base run, default parameters): {null_pairs(bs, bsc, tau_from[0], tau_from[1], P, tau)}")
    if default and default.partition("@")[0] in w:
        _print_against(rows, w, default.partition("@")[0])
    _print_settle(rows)
    if plot:
        _plot_front(rows, ref, plot, t_s, P_protocol)
    if save:
        save_summary(rows, w, default.partition("@")[0] if default else None, cpu0, save,
                     dict(group=group, R=R, P=P, t_s=t_s, P_protocol=P_protocol, reference=ref))
    return rows


def save_summary(rows, w, default, cpu0, path, meta: dict):
    """The rows of one front without their series: cost, stiffness check, errors against the reference and against
    the default continued the same way (``combined`` reads them)."""
    import json

    keep = ("name", "label", "kn", "nc", "dt", "cpu_per", "cpu_to", "settle", "fr", "kos")
    out = []
    for r in rows:
        o = {k: float(r[k]) if isinstance(r[k], (np.floating, float, int)) else r[k] for k in keep}
        o["x_default"] = r["cpu_per"] / cpu0 if cpu0 else None
        o["vs_ref"] = r["vs_ref"]
        o["vs_default"] = compare(w[r["name"]], w[default]) if default in w and r["name"] != default else None
        o["ref_scalars"] = w[r["name"]]["scalars"] if r["vs_ref"] is None else None
        out.append(o)
    Path(path).write_text(json.dumps({**meta, "rows": out}, indent=1))


def _pooled(cs: list) -> dict:
    """Seeds pooled: chi^2/slice averaged, scalar relative differences averaged with the error of the mean."""
    out = {k: (float(np.mean([c[k][0] for c in cs])), float(np.max([c[k][1] for c in cs]))) for k in FIELDS}
    for k in SCALARS:
        m = float(np.mean([c[k][0] for c in cs]))
        e = float(np.sqrt(np.sum([c[k][1] ** 2 for c in cs]))) / len(cs)
        out[k] = (m, e, m / e if e > 0 else 0.0)
    return out


def combined(paths: list[str], plot=None):
    """One table from the saved fronts (scene / seed groups): per variant CPU to certified steady + production against
    its errors from the reference; groups with the same scene label and ``/sN`` seed suffixes are also pooled."""
    import json

    fronts = []
    for p in paths:
        if not Path(p).exists():
            print(f"# {p}: no front saved (its reference not run: CPU budget / deadline)")
            continue
        fronts.append(json.loads(Path(p).read_text()))
    print("# combined front (benchmarks/dem_protocol.py combined): per scene (and seed), every variant continued from one "
          "state, window [R, R + P] after the switch; chi2/slice (nu, u, T) and relative errors of T_mean, tau/sigma, "
          "u_w against the hard reference (k_n = 2e5, t_c/50) of the same state; CPU to certified + P = CPU s per d/V "
          "(this box) x (t_s + P_protocol)")
    print("| scene | variant | k_n | t_c/dt | max(1-f_r) | CPU s/(d/V) | x default | CPU to cert. + P | chi2 nu | chi2 u | "
          "chi2 T | T_mean | tau/sigma | u_w |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    pools: dict = {}
    for f in fronts:
        for r in f["rows"]:
            c = r["vs_ref"]
            head = (f"| {f['group']} (R {f['R']:g}, P {f['P']:g}, t_s {f['t_s']:g}) | {r['label']} | {r['kn']:.4g} | "
                    f"{r['nc']:g} | {r['fr']:.3f} | {r['cpu_per']:.3f} | "
                    + (f"{r['x_default']:.2f}" if r["x_default"] else "-") + f" | {r['cpu_to']:.0f} | ")
            if c is None:
                print(head + "(reference) | | | " + " | ".join(
                    f"{v[0]:.4g} +- {100 * v[1] / abs(v[0]):.1f} %" for v in (r["ref_scalars"][k] for k in SCALARS)) + " |")
                continue
            print(head + " | ".join(f"{c[k][0]:.2f}" for k in FIELDS) + " | "
                  + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} %" for k in SCALARS) + " |")
            pools.setdefault((f["group"].split("/s")[0], r["label"]), []).append((c, r))
    print("\n# against the default continued the same way (the variant's own effect, same state and window): chi2/slice "
          "(nu, u, T), relative differences of T_mean, tau/sigma, u_w +- error (z)")
    print("| scene | variant | chi2 nu | chi2 u | chi2 T | T_mean | tau/sigma | u_w |")
    print("|---|---|---|---|---|---|---|---|")
    for f in fronts:
        for r in f["rows"]:
            c = r["vs_default"]
            if c:
                print(f"| {f['group']} | {r['label']} | " + " | ".join(f"{c[k][0]:.2f}" for k in FIELDS) + " | "
                      + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} % ({c[k][2]:+.1f})" for k in SCALARS) + " |")
    multi = {k: v for k, v in pools.items() if len(v) > 1}
    if multi:
        print("\n# seeds pooled (chi2/slice averaged; scalar relative differences averaged, error of the mean (z))")
        print("| scene | variant | seeds | chi2 nu | chi2 u | chi2 T | T_mean | tau/sigma | u_w |")
        print("|---|---|---|---|---|---|---|---|---|")
        for (g, lab), v in multi.items():
            c = _pooled([x[0] for x in v])
            print(f"| {g} | {lab} | {len(v)} | " + " | ".join(f"{c[k][0]:.2f}" for k in FIELDS) + " | "
                  + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} % ({c[k][2]:+.1f})" for k in SCALARS) + " |")
    if plot:
        _plot_combined(fronts, plot)
    return fronts


def _plot_combined(fronts, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks._figures import save_figure

    fig, axs = plt.subplots(1, 2, figsize=(13, 5))
    groups = sorted({f["group"] for f in fronts})
    colours = dict(zip(groups, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 3))
    for f in fronts:
        for r in f["rows"]:
            c = r["vs_ref"]
            col = colours[f["group"]]
            if c is None:
                axs[0].scatter(r["cpu_to"], 0.3, marker="*", s=80, color=col)
                continue
            mk = "o" if r["nc"] == 50 else {30: "s", 20: "D", 15: "^"}.get(int(r["nc"]), "x")
            size = 20 + 25 * np.log10(r["kn"] / 100.0)
            axs[0].scatter(r["cpu_to"], max(c[k][0] for k in FIELDS), marker=mk, s=size, color=col, alpha=0.8)
            z = max(abs(c[k][0]) / c[k][1] for k in SCALARS)
            axs[1].scatter(r["cpu_to"], z, marker=mk, s=size, color=col, alpha=0.8)
    for g in groups:
        axs[0].scatter([], [], color=colours[g], label=g)
    for nc, mk in ((50, "o"), (30, "s"), (20, "D"), (15, "^")):
        axs[0].scatter([], [], marker=mk, color="0.4", label=f"t_c/{nc}")
    axs[0].scatter([], [], marker="*", color="0.4", label="reference (at chi2 0.3)")
    axs[0].set_ylabel("max chi^2/slice of nu, u, T against the reference")
    axs[1].set_ylabel("max |z| of T_mean, tau/sigma, u_w against the reference")
    for ax in axs:
        ax.axhline(1.0, color="0.6", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("CPU s (reduced box) to certified + production; marker size ~ log k_n")
    axs[0].legend(fontsize=7)
    fig.suptitle("DEM protocol front: stiffness and step against the hard reference (k_n = 2e5, t_c/50); "
                 "shared 2-core machine, LAMMPS CPU s", fontsize=9)
    save_figure(fig, path)


def _print_front(rows, ref, R, P, tau_from, t_s, P_protocol, cpu0):
    print(f"# every run continued from the same state; window [R, R + P] = [{R:g}, {R + P:g}] d/V after the switch; "
          f"errors sd sqrt(2 tau_int / P), tau_int from the base run's t = {tau_from[0]:g}-{tau_from[1]:g}; chi2/slice / "
          f"max|z| against the reference {ref}; scalars: relative difference +- error (z)")
    print(f"# CPU to certified + production = CPU s per d/V x (t_s + P) = x ({t_s:g} + {P_protocol:g}) d/V (t_s: the default "
          f"protocol's first certification on the long run of this scene (--t-steady), the same for every variant); 'settle' = re-settling "
          f"time after the switch (T_mean, tau/sigma, u_w, core X bins of 10 d/V within 3 errors)")
    print("| variant | k_n | t_c/dt | CPU s per d/V | x default | CPU to certified + P | settle (d/V) | max(1-f_r) | "
          "min k_n/sigma | nu | u | T | T_mean | tau/sigma | u_w |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        c = r["vs_ref"]
        cmp_ = (" | ".join(f"{c[k][0]:.2f} / {c[k][1]:.1f}" for k in FIELDS) + " | "
                + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} % ({c[k][2]:+.1f})" for k in SCALARS)) if c else \
            " | ".join(["(reference)"] * 3) + " | " + " | ".join(
                f"{r['stats']['scalars'][k][0]:.4g} +- {100 * r['stats']['scalars'][k][1] / abs(r['stats']['scalars'][k][0]):.1f} %"
                for k in SCALARS)
        rel = f"{r['cpu_per'] / cpu0:.2f}" if cpu0 else "-"
        print(f"| {r['label']} | {r['kn']:.4g} | {r['nc']:g} | {r['cpu_per']:.3f} | {rel} | {r['cpu_to']:.0f} | "
              f"{r['settle']:.0f} | {r['fr']:.3f} | {r['kos']:.3g} | {cmp_} |")


def null_pairs(s: dict, sc: dict, t0: float, t1: float, P: float, tau: dict) -> str:
    """The criterion's noise floor: every pair of non-overlapping P-windows of one run's (t0, t1] compared with the
    same errors (independent-window statistics; the slow drift of the run included): median / max per field."""
    wins = [window_stats(s, sc, a, a + P, tau) for a in np.arange(t0, t1 - P + 1e-9, P)]
    cs = [compare(a, b) for i, a in enumerate(wins) for b in wins[i + 1:]]
    if not cs:
        return "(too short)"
    parts = [f"{k} {np.median([c[k][0] for c in cs]):.2f} / {np.max([c[k][0] for c in cs]):.2f}" for k in FIELDS]
    parts += [f"{k} |z| {np.median([abs(c[k][2]) for c in cs]):.1f} / {np.max([abs(c[k][2]) for c in cs]):.1f}"
              for k in SCALARS]
    return f"{len(wins)} windows of {P:g} d/V in t = {t0:g}-{t1:g}, {len(cs)} pairs: chi2/slice " + ", ".join(parts[:3]) + \
        "; " + ", ".join(parts[3:]) + " (median / max)"


def _print_against(rows, w, default):
    """Every run against today's default continued the same way: the step's (or stiffness's) own effect."""
    print(f"\n# against the default run ({default}) on the same window: chi2/slice / max|z| of nu, u, T; scalars "
          f"relative difference +- error (z)")
    print("| variant | nu | u | T | T_mean | tau/sigma | u_w |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        if r["name"] == default:
            continue
        c = compare(w[r["name"]], w[default])
        print(f"| {r['label']} | " + " | ".join(f"{c[k][0]:.2f} / {c[k][1]:.1f}" for k in FIELDS) + " | "
              + " | ".join(f"{100 * c[k][0]:+.1f} +- {100 * c[k][1]:.1f} % ({c[k][2]:+.1f})" for k in SCALARS) + " |")


def _print_settle(rows, n_bins: int = 8):
    """The first bins after the switch: bin mean and its z against the production mean."""
    print("\n# re-settling after the switch: per 10 d/V bin, T_mean (1e-3), tau/sigma, u_w, core X: value (z against "
          "the production mean, errors from tau_int)")
    for r in rows:
        tr = r["trace"]
        cells = [f"{tr['t'][i]:.0f}: " + ", ".join(
            f"{(1e3 if k == 'T_mean' else 1) * tr[k][i][0]:.4g} ({tr[k][i][1]:+.1f})" for k in ("T_mean", "tau_over_sigma", "u_w", "X"))
            for i in range(min(n_bins, len(tr["t"])))]
        print(f"{r['label']}: " + "; ".join(cells))


def _plot_front(rows, ref, path, t_s, P_protocol):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks._figures import save_figure

    fig, axs = plt.subplots(1, 2, figsize=(12, 4.5))
    for r in rows:
        c = r["vs_ref"]
        if c is None:
            for ax in axs:
                ax.axvline(r["cpu_to"], color="k", ls=":", lw=1)
                ax.annotate("reference", (r["cpu_to"], 0), fontsize=7, rotation=90)
            continue
        mk = "s" if r["nc"] != 50 else "o"
        axs[0].scatter(r["cpu_to"], max(c[k][0] for k in FIELDS), marker=mk, label=r["label"])
        axs[1].errorbar([r["cpu_to"]] * 3, [100 * abs(c[k][0]) for k in SCALARS], yerr=[100 * c[k][1] for k in SCALARS],
                        fmt="none", ecolor="0.7")
        for k, m in zip(SCALARS, ("o", "^", "v")):
            axs[1].scatter(r["cpu_to"], 100 * abs(c[k][0]), marker=m, s=18,
                           color=axs[0].collections[-1].get_facecolor()[0])
    axs[0].axhline(1.0, color="0.6", lw=0.8)
    axs[0].set_ylabel("max chi^2/slice of nu, u, T against the reference")
    axs[1].set_ylabel("|rel. diff.| (%) of T_mean (o), tau/sigma (^), u_w (v)")
    for ax in axs:
        ax.set_xscale("log")
        ax.set_xlabel(f"CPU s (this box) to certified + production: rate x ({t_s:g} + {P_protocol:g}) d/V")
    axs[0].legend(fontsize=7)
    fig.suptitle(f"stiffness and step against the hard reference ({ref}); shared 2-core machine, LAMMPS CPU s")
    save_figure(fig, path)
