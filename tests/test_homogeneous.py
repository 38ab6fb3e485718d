"""Homogeneous shear (Lees-Edwards) in real LAMMPS: two-body collisions and a small sheared box.

* e_n of a head-on collision *across the Lees-Edwards boundary* of a tilting box equals the calibrated request
  (phase-averaged), i.e. the ghost image carries the box velocity gamma_dot Ly;
* frictional model (gran/hooke/history, k_t = 2/7 k_n, no tangential damping): e_n, Walton's e_t of a sticking
  collision and mu of a sliding one, measured from the collision's impulses and contact-point velocities;
* a small sheared box: mean velocity profile gamma_dot (y - ylo) with zero peculiar mean, energy balance
  tau gamma_dot = collisional dissipation rate measured from the contacts, symmetric stress (frictional: from
  LAMMPS's torques), and the dilute limit against kinetic theory.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from lammps_inputs.contact import MASS, contact_model
from lammps_inputs.engine import lammps
from lammps_inputs.homogeneous import KT_OVER_KN, Params, run_point

KN = 2e4
E = 0.7


def _two_body(pair_line: str, dt: float, L: float = 10.0, tilt_rate: float = 0.0):
    lmp = lammps()
    for ln in ["units lj", "atom_style sphere", "boundary p p p", "comm_modify vel yes",
               f"region box prism 0 {L} 0 {L} 0 {L} 0 0 0 units box", "create_box 1 box",
               "create_atoms 1 single 5.0 1.0 5.0 units box", "create_atoms 1 single 5.0 9.0 5.0 units box",
               "set type 1 diameter 1.0", "set type 1 density 1.0", pair_line, "pair_coeff * *",
               "neighbor 0.3 bin", "neigh_modify delay 0 every 1 check yes", f"timestep {dt!r}",
               "fix 1 all nve/sphere"]:
        lmp.command(ln)
    if tilt_rate:
        lmp.command(f"fix 2 all deform 1 xy erate {tilt_rate!r} remap v flip no")
    return lmp


def _set(lmp, i, x, v, w=(0.0, 0.0, 0.0)):
    lmp.command(f"set atom {i} x {float(x[0])!r} y {float(x[1])!r} z {float(x[2])!r}")
    n = int(lmp.extract_global("nlocal"))
    ids = lmp.numpy.extract_atom("id")[:n]
    k = int(np.flatnonzero(ids == i)[0])
    lmp.numpy.extract_atom("v")[k] = v
    lmp.numpy.extract_atom("omega")[k] = w


def _state(lmp):
    n = int(lmp.extract_global("nlocal"))
    ids = lmp.numpy.extract_atom("id")[:n]
    o = np.argsort(ids)
    return (np.array(lmp.numpy.extract_atom("v")[:n])[o], np.array(lmp.numpy.extract_atom("omega")[:n])[o],
            np.array(lmp.numpy.extract_atom("x")[:n])[o])


def test_restitution_across_lees_edwards_boundary():
    """A head-on collision through the y boundary of a box tilting at gamma_dot = 1: e_n = request (phase-averaged)."""
    c = contact_model(E, kn=KN, nc=50)
    L, w = 10.0, 1.0
    lmp = _two_body(f"pair_style gran/hooke {KN!r} 0.0 {c.gamma_n!r} 0.0 0.0 0", c.dt, L, tilt_rate=1.0)
    es = []
    for ph in (np.arange(8) + 0.5) / 8:
        lmp.command("run 0 post no")
        xy = float(lmp.extract_box()[2])
        gap = 0.05 + ph * w * c.dt
        # A just above ylo moving down; B just below yhi moving up with the box velocity gamma_dot Ly in x: its
        # image below ylo sits at x_B - xy and (B's own x moving at Ly, the image's at 0) stays under A
        _set(lmp, 1, (5.0, 0.5 + gap / 2, 5.0), (0.0, -w / 2, 0.0))
        _set(lmp, 2, (5.0 + xy, L - 0.5 - gap / 2, 5.0), (L * 1.0, w / 2, 0.0))
        lmp.command(f"run {int(3 * c.nc + (gap / w) / c.dt) + 5} post no")
        v, _, _ = _state(lmp)
        es.append((v[0, 1] - (v[1, 1])) / w)
        # nearly head-on: the image of B lags the box tilt by one step (x offset gamma_dot Ly dt = 2e-3 here)
        assert abs(v[0, 0]) < 5e-3 and abs(v[1, 0] - L) < 5e-3, "the collision across the boundary must be head-on"
    lmp.close()
    assert abs(np.mean(es) - E) < 1.5e-3, es


def _frictional(mu: float):
    c = contact_model(E, kn=KN, nc=50)
    line = f"pair_style gran/hooke/history {KN!r} {KT_OVER_KN * KN!r} {c.gamma_n!r} 0.0 {mu!r} 0"
    return c, _two_body(line, c.dt, 20.0)


def _oblique(lmp, c, w, s, ph):
    """Collision along y with normal closing speed w and tangential (x) contact slip s; returns impulses, slips."""
    gap = 0.05 + ph * w * c.dt
    # aligned (line of centres along y) at mid-contact, so that the normal impulse has no net x part
    dx = 0.5 * s * (gap / w + 0.5 * c.t_c)
    _set(lmp, 1, (10.0 - dx, 10.0, 10.0), (s / 2, w / 2, 0.0))
    _set(lmp, 2, (10.0 + dx, 11.0 + gap, 10.0), (-s / 2, -w / 2, 0.0))
    v0, w0, _ = _state(lmp)
    lmp.command(f"run {int(3 * c.nc + (gap / w) / c.dt) + 5} post no")
    v1, w1, _ = _state(lmp)
    # contact-point velocity of 1 relative to 2 (n = +y from 1 to 2): v1 - v2 + (w1 + w2) x n / 2
    n = np.array([0.0, 1.0, 0.0])
    slip = lambda v, om: (v[0] - v[1]) + 0.5 * np.cross(om[0] + om[1], n)
    dp = MASS * (v1[0] - v0[0])
    return dp, slip(v0, w0), slip(v1, w1), v0, v1


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_frictional_collision_coefficients(mu):
    """gran/hooke/history, k_t = 2/7 k_n, no tangential damping: e_n = request, e_t ~ 1 (sticking), mu (sliding)."""
    c, lmp = _frictional(mu)
    lmp.command("run 0 post no")
    en, et, mus = [], [], []
    for ph in (np.arange(6) + 0.5) / 6:
        w = 1.0
        _, sl0, sl1, v0, v1 = _oblique(lmp, c, w, 0.02 * mu * w, ph)       # sticking: slip << mu w
        en.append(-(v1[0, 1] - v1[1, 1]) / (v0[0, 1] - v0[1, 1]))
        et.append(-sl1[0] / sl0[0])
        # sliding throughout: stopping the slip s needs J_t = m s/7 > mu J_n = mu (1 + e) m w/2, i.e. s > 6 mu w
        dp, sl0, sl1, _, _ = _oblique(lmp, c, w, 10.0 * mu * w, ph)
        mus.append(abs(dp[0]) / abs(dp[1]))
    lmp.close()
    print(f"mu = {mu}: e_n = {np.mean(en):.4f}, e_t = {np.mean(et):.4f} (min {min(et):.4f}), "
          f"mu measured = {np.mean(mus):.4f}")
    assert abs(np.mean(en) - E) < 1.5e-3
    # k_t/k_n = 2/7: the sticking tangential oscillation has the normal frequency; the dashpot lengthens the
    # contact (t_c > pi/omega_0), so the reversal is slightly short of complete: e_t = -cos(omega_0 t_c)
    omega0 = math.sqrt(2 * KN / MASS)
    assert abs(np.mean(et) - (-math.cos(omega0 * c.t_c))) < 0.02
    assert np.mean(et) > 0.9
    # sliding: |J_t|/|J_n| = mu, up to the dashpot's attractive tail of the normal force (|F_n| in LAMMPS's limit)
    assert abs(np.mean(mus) / mu - 1.0) < 0.05


def _small_box(tmp_path, **kw):
    p = Params(**dict(dict(e=E, N_min=300, L_min=6.0, strain_transient=6.0, strain_production=24.0,
                           frame_strain=0.5, chunk_strain=12.0, kn=KN), **kw))
    d = tmp_path / "pt"
    run_point(d, p, log=lambda s: None)
    from granpost.homogeneous import measure_point

    return measure_point(d)


def test_homogeneous_box_checks(tmp_path):
    """nu = 0.3 frictionless: velocity profile gamma_dot y, energy balance, resumable chunks, stress from LAMMPS."""
    m = _small_box(tmp_path, nu=0.3)
    pr = m["profile"]
    assert abs(pr["slope"] - 1.0) < 4 * pr["slope_err"] + 0.01
    z = pr["u_peculiar"] / pr["u_peculiar_err"]
    assert np.sqrt(np.mean(z ** 2)) < 2.5, pr
    D, De = m["D_over_tau_gd"], m["D_over_tau_gd_err"]
    assert abs(D - 1.0) < 3 * De + 0.03, (D, De)
    sc = m["scalars"]
    assert sc["torque_over_V"][0] == 0.0           # frictionless: no torques, symmetric stress
    assert m["status"] in ("steady", "not_steady")
    # resume: a finished run is not rerun
    st = run_point(tmp_path / "pt", None, log=lambda s: None)
    assert st["finished"]
    # summary CLI on the real point: a single seed at nu = 0.3 carries the shipped dense-band replica factor
    from granpost.homogeneous import (REPLICA_SEEDS_FILE, main, read_summary, replica_calibration,
                                      write_point_h5)

    write_point_h5(m, tmp_path / "pt.h5")
    assert main(["summary", str(tmp_path / "pt.h5"), "-o", str(tmp_path / "s.csv")]) == 0
    (row,) = read_summary(tmp_path / "s.csv")
    F = replica_calibration(read_summary(REPLICA_SEEDS_FILE))[1]
    assert math.isclose(row["T_err_block"], sc["T"][1], rel_tol=1e-5)
    assert math.isclose(row["T_err"], sc["T"][1] * max(1.0, F["T"]["F"]), rel_tol=1e-5)
    assert "[0.25, 0.66)" in row["err_calibration"] and row["replicas"] == 1


def test_frictional_box_symmetric_stress_and_energy(tmp_path):
    """mu = 0.5: antisymmetric stress (sum of torques / V) << tau; dissipation incl. sliding = tau gamma_dot."""
    m = _small_box(tmp_path, nu=0.3, mu=0.5)
    sc = m["scalars"]
    asym, asym_e = sc["torque_over_V"]
    assert abs(asym) < 3 * asym_e + 0.01 * sc["sigma_xy"][0], (asym, asym_e, sc["sigma_xy"])
    D, De = m["D_over_tau_gd"], m["D_over_tau_gd_err"]
    assert abs(D - 1.0) < 3 * De + 0.03, (D, De)


def test_dilute_limit_kinetic_theory(tmp_path):
    """nu = 0.05, e = 0.95, frictionless: T/(d gd)^2 and p within 10 % of kinetic theory (Eqs. 5.2, 5.5; L = 1).

    Nearly elastic, where the reduced shear rate (shear rate x mean free time) is small and the Navier-Stokes
    order of the theory applies (measured: +4.5 % in T, +5 % in p, tau/p to 0.5 %). At e = 0.7 the same box gives
    T 31 % below the theory (the README's table): the theory's Navier-Stokes closure fails in dilute strongly
    inelastic uniform shear, a finding, not a criterion to tune."""
    m = _small_box(tmp_path, nu=0.05, e=0.95, strain_production=30.0)
    T, Te = m["scalars"]["T"]
    p, pe = m["scalars"]["p"]
    th = m["theory"]
    print(f"dilute: T {T:.4g} +- {Te:.2g} (theory {th['T']:.4g}), p {p:.4g} +- {pe:.2g} (theory {th['sigma']:.4g})")
    assert abs(T / th["T"] - 1) < 0.10 + 3 * Te / T
    assert abs(p / th["sigma"] - 1) < 0.10 + 3 * pe / p


def test_contact_history_survives_box_flip(tmp_path):
    """gran/hooke/history across a flip of the tilted box (xy: +Lx/2 -> -Lx/2): persisting contacts keep their
    tangential force (a lost history would restart the spring from zero: relative jump ~ 1)."""
    from lammps_inputs.homogeneous import _frame, _start, realize

    p = Params(e=E, mu=0.5, nu=0.5, N_min=300, L_min=6.0, kn=KN, strain_transient=2.0)
    r = realize(p)
    lmp = lammps()
    state: dict = {}
    _start(lmp, r, tmp_path, state)
    lmp.command("run 1")
    Lx = float(lmp.extract_box()[1][0] - lmp.extract_box()[0][0])
    ft = lambda f: {tuple(sorted(pq)): c[7:10] for pq, c in zip(f["pairs"].tolist(), f["contacts"])}

    def change(f0, f1):
        a, b = ft(f0), ft(f1)
        common = [k for k in a if k in b and np.linalg.norm(a[k]) > 0]
        return np.array([np.linalg.norm(b[k] - a[k]) / np.linalg.norm(a[k]) for k in common])

    older, prev = None, _frame(lmp, r)
    jump = base = None
    for _ in range(int(1.2 * Lx / r["L"] / r["dt"]) + 10):      # at most one flip period (strain Lx/Ly)
        lmp.command("run 1 post no")
        cur = _frame(lmp, r)
        if abs(cur["xy"] - prev["xy"]) > 0.5 * Lx:              # the box flipped in this step
            jump, base = change(prev, cur), change(older, prev)  # across the flip; the step before (baseline)
            break
        older, prev = prev, cur
    lmp.close()
    assert jump is not None, "no flip within one flip period"
    print(f"flip: {len(jump)} persisting contacts, median relative change of f_t {np.median(jump):.3f} "
          f"(step before: {np.median(base):.3f})")
    assert len(jump) > 20
    # a lost history restarts the spring from ~0 (change ~ 1); a kept one changes as in any step (Coulomb-limited
    # contacts follow f_n, which changes by ~ pi/nc per step)
    assert np.median(jump) < 2 * np.median(base) + 0.01


def test_q6_flags_fcc_not_a_sheared_gas():
    """Steinhardt Q6 through the periodic images of a tilted box: an fcc crystal (nearest neighbours at d, box
    tilted by one lattice vector) gives the fcc value 0.5745 and solid fraction 1, far above the ordered flag;
    random positions at nu = 0.5 give Q6 ~ 1/sqrt(bonds) and no solid-like sphere."""
    from granpost.homogeneous import ORDER_Q6, q6_order

    a, n = math.sqrt(2.0), 4                                         # fcc cube edge for nearest neighbours at d = 1
    cell = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.array([(i, j, k) for i in range(n) for j in range(n) for k in range(n)], float)
    x = ((grid[:, None, :] + cell[None]) * a).reshape(-1, 3)
    L = n * a
    fcc = q6_order(dict(x=x, boxlo=np.zeros(3), boxhi=np.full(3, L), xy=a, xz=0.0, yz=0.0))
    assert abs(fcc["Q6"] - 0.5745) < 0.002 and fcc["solid_fraction"] == 1.0 and fcc["n_bonds"] == 12 * len(x)
    rng = np.random.default_rng(3)
    N = len(x)
    Lg = (N * math.pi / 6 / 0.5) ** (1 / 3)
    gas = q6_order(dict(x=rng.uniform(0, Lg, (N, 3)), boxlo=np.zeros(3), boxhi=np.full(3, Lg), xy=0.0, xz=0.0,
                        yz=0.0))
    assert gas["Q6"] < 3 / math.sqrt(gas["n_bonds"]) < ORDER_Q6 and gas["solid_fraction"] < 0.05


def test_bad_point_named():
    """Bad input names the field and its range."""
    from lammps_inputs.homogeneous import points_from_config

    with pytest.raises(ValueError, match="nu=0.7 outside the allowed range"):
        Params(nu=0.7)
    with pytest.raises(ValueError, match="unknown homogeneous point keys"):
        Params.from_dict({"nux": 0.3})
    with pytest.raises(ValueError, match="mode 'pressure' needs sigma_dK"):
        points_from_config({"mode": "pressure", "sigma_dK": [-1.0]})


def _row(**kw):
    """A summary row: every column 1.0 except the given ones; X_err given -> X_err_block the same raw error."""
    from granpost.homogeneous import SUMMARY_COLUMNS

    r = {k: 1.0 for k in SUMMARY_COLUMNS}
    r.update(mode="nu", status="steady", e=0.7, mu=0.0, nu=0.3, kn=1e4, replicas=1, err_calibration="block")
    r.update(kw)
    r.update({k + "_block": v for k, v in kw.items() if k.endswith("_err")})
    return r


def test_combine_seeds_scales_errors_by_replica_scatter():
    """Two seeds of one point, one drifting (status not_steady, the worst, wins): mean value; error
    sqrt(mean err^2/R) x max(1, F) with F from their scatter (the only replicas of the band); the block error kept
    in T_err_block. An ordered seed keeps its point out of the calibration: then the point's own F is used."""
    from granpost.homogeneous import combine_seeds

    a = _row(T=1.0, T_err=0.01, cpu_seconds=10.0)
    b = _row(T=1.1, T_err=0.01, status="not_steady", cpu_seconds=11.0)
    (c,) = combine_seeds([a, b])
    F = math.sqrt(((0.05 / 0.01) ** 2 * 2) / 1)      # chi2 = 2 (0.05/0.01)^2, dof = 1
    assert c["replicas"] == 2 and c["status"] == "not_steady"
    assert math.isclose(c["T"], 1.05) and math.isclose(c["T_err"], 0.01 / math.sqrt(2) * F)
    assert math.isclose(c["T_err_block"], 0.01 / math.sqrt(2))
    assert len(combine_seeds([a, dict(b, nu=0.4)])) == 2
    (o,) = combine_seeds([a, dict(b, status="ordered")])
    assert o["status"] == "ordered" and math.isclose(o["T_err"], c["T_err"]) and "own seeds" in o["err_calibration"]


def test_replica_factor_pooled_per_band_calibrates_single_seeds():
    """Dense band: seeds at nu = 0.4 (T 1.00, 1.02, 0.98; chi2 8, 2 dof) and 0.5 (1.000, 1.030; chi2 4.5, 1 dof),
    errors 0.01 -> F_T = (12.5/3)^1/2 = 2.04 inflates a single seed at nu = 0.45 and the combined points; p scatters
    less than its errors (F < 1) and is not shrunk; a dilute single seed (no replicas in its band) keeps its block
    error; the same run listed twice (or rerun: other CPU time) is not a replica."""
    from granpost.homogeneous import calibrate_errors, replica_calibration

    seeds = [_row(nu=0.4, T=t, T_err=0.01, p=1.0 + 0.001 * i, p_err=0.01, cpu_seconds=float(i))
             for i, t in enumerate((1.00, 1.02, 0.98))]
    seeds += [_row(nu=0.5, T=t, T_err=0.01, p=1.0, p_err=0.01, cpu_seconds=float(i))
              for i, t in enumerate((1.0, 1.03))]
    single = _row(nu=0.45, T=2.0, T_err=0.02, p=3.0, p_err=0.03)
    dilute = _row(nu=0.1, T=5.0, T_err=0.05)
    # a seed read back from summary.csv (6 digits: k_n 14253.478 -> 14253.5 breaks a rounded key) is the same run
    reread = dict(seeds[0], kn=1e4 * (1 + 3e-5), T=seeds[0]["T"] * (1 + 4e-7))
    cal = replica_calibration(seeds + [reread, single, dilute, dict(dilute, cpu_seconds=2.0)])
    assert set(cal) == {1}                                   # the duplicated dilute run calibrates nothing
    FT = cal[1]["T"]
    assert math.isclose(FT["F"], math.sqrt(12.5 / 3)) and FT["dof"] == 3 and FT["groups"] == 2
    assert FT["F_lo"] < FT["F"] < FT["F_hi"] and FT["F_hi"] / FT["F_lo"] > 1.8     # 3 dof: a wide interval
    assert cal[1]["p"]["F"] < 1
    rows = {round(r["nu"], 2): r for r in calibrate_errors(seeds + [single, dilute], cal)}
    assert math.isclose(rows[0.45]["T_err"], 0.02 * FT["F"]) and rows[0.45]["T_err_block"] == 0.02
    assert rows[0.45]["p_err"] == 0.03 and rows[0.45]["replicas"] == 1
    assert math.isclose(rows[0.4]["T_err"], 0.01 / math.sqrt(3) * FT["F"]) and rows[0.4]["replicas"] == 3
    assert math.isclose(rows[0.4]["T"], 1.0)
    assert rows[0.1]["T_err"] == 0.05 and "no replicas" in rows[0.1]["err_calibration"]
    assert "[0.25, 0.66)" in rows[0.45]["err_calibration"]


def test_shipped_summary_errors_carry_the_shipped_replica_calibration():
    """The shipped per-seed replicas (real DEM, e = 0.7, mu = 0) find F_T > 1.3 in the dense band, and every
    single-seed steady point of the shipped summary carries exactly its band's max(1, F) on T and f1; no error is
    below its block error."""
    from pathlib import Path

    from granpost.homogeneous import (CALIBRATION_BANDS, REPLICA_SEEDS_FILE, _band, read_summary,
                                      replica_calibration)

    seeds = read_summary(REPLICA_SEEDS_FILE)
    summary = read_summary(Path(__file__).resolve().parents[1] / "benchmarks" / "results" /
                           "homogeneous_summary.csv")
    cal = replica_calibration(seeds)               # (the summary's rows are combined: not seeds)
    assert len(CALIBRATION_BANDS) - 1 == len(cal) and cal[1]["T"]["F"] > 1.3
    checked = 0
    for r in summary:
        for q in ("T", "p", "f1", "f2", "L", "sigma_xy"):
            assert r[q + "_err"] >= r[q + "_err_block"] * (1 - 1e-5)
        if r["replicas"] == 1 and r["T_err_block"] > 0:
            for q in ("T", "f1"):
                want = max(1.0, cal[_band(r["nu"])][q]["F"])
                assert math.isclose(r[q + "_err"] / r[q + "_err_block"], want, rel_tol=1e-4), (r["nu"], q)
            checked += 1
    assert checked >= 30


def test_fig6_5_draws_the_homogeneous_points_beside_the_couette_slices(tmp_path):
    """Fig. 6.5 with the shipped homogeneous summary (real DEM): sigma_yy/T and tau/(T^1/2 gd) as measured, drawn
    on both panels; a summary without the e asked for leaves the 'absent' note."""
    from pathlib import Path

    import matplotlib
    import pandas as pd

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granpost.chapter6 import _draw_homogeneous_fig65, fig6_5, load
    from granpost.homogeneous_plots import fig65_points

    root = Path(__file__).resolve().parents[1]
    summary = root / "benchmarks" / "results" / "homogeneous_summary.csv"
    df = pd.read_csv(summary)
    d = df[(df["mode"] == "nu") & np.isclose(df["e"], 0.7) & (df["mu"] == 0)].sort_values("nu")
    h = fig65_points(summary, 0.7)
    assert len(h["nu"]) == len(d) >= 5
    np.testing.assert_allclose(h["sigma_over_T"], d["sigma_yy"] / d["T"])
    np.testing.assert_allclose(h["tau_over_sqrtT_du_dy"], d["sigma_xy"] / np.sqrt(d["T"]))
    assert np.all(h["sigma_over_T_err"] > 0) and np.all(h["tau_over_sqrtT_du_dy_err"] < 0.1 * h["tau_over_sqrtT_du_dy"])
    fig, (a1, a2) = plt.subplots(1, 2)
    assert _draw_homogeneous_fig65(a1, a2, summary, 0.7) == ""
    for ax, k in ((a1, "sigma_over_T"), (a2, "tau_over_sqrtT_du_dy")):
        x, y = (np.concatenate([c.lines[0].get_data()[i] for c in ax.containers]) for i in (0, 1))
        np.testing.assert_allclose(y[np.argsort(x)], h[k][np.argsort(h["nu"])])
    assert "absent" in _draw_homogeneous_fig65(a1, a2, summary, 0.3)
    assert "absent" in _draw_homogeneous_fig65(a1, a2, None, 0.7)
    plt.close(fig)
    cases = load(root / "tests" / "data" / "chapter6_smoke" / "chapter6.h5")
    assert fig6_5(cases, tmp_path / "fig6_5.png", homogeneous=summary).stat().st_size > 0
