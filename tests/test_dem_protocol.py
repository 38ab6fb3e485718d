"""The DEM protocol benchmark's step and stiffness axes (benchmarks/dem_protocol.py, issue 15).

* The step axis recalibrates the restitution for each t_c/dt: real LAMMPS two-body collisions (the experiments of
  tests/test_restitution.py: flow-flow, flow-glued still and moving, flow-flat walls, 12 onset phases each) at
  t_c/15, /20, /30 give the requested e phase-averaged (e = 0.9 within 1e-3; e = 0.7 at t_c/20 within 2e-3 where
  the uncalibrated dashpot is off by more).
* The front's statistics (benchmarks._protocol_front) on synthetic series: errors from tau_int make chi^2/slice
  of two independent stationary AR(1) runs ~ 1 and flag a shifted one.
"""
from __future__ import annotations

import numpy as np
import pytest

from lammps_inputs.contact import contact_model
from benchmarks._collisions import restitution_experiments as _run_collisions


@pytest.mark.lammps
@pytest.mark.parametrize("e,nc", [(0.9, 15), (0.9, 20), (0.9, 30), (0.8, 20), (0.7, 20)])
def test_restitution_recalibrated_per_step(e, nc):
    """Measured (12 phases): e = 0.9 calibrated within 2.4e-4 at every step (uncalibrated within 3.8e-4: weak
    damping); e = 0.7, t_c/20: calibrated within 1.0e-3, uncalibrated flow-flow 0.6972 (-2.8e-3).  Restitution
    is scale-free in k_n (the same numbers at k_n = 935.6 and 2e5), so one stiffness is tested; e = 0.8 at t_c/20 is
    the default workflow's lowest e at config.yaml's step."""
    measured, _ = _run_collisions(contact_model(e, kn=935.6, nc=nc))
    for kind, em in measured.items():
        assert abs(em.mean() - e) < (1e-3 if e > 0.8 else 2e-3), (nc, kind, em.mean())
    if e < 0.8:   # the calibration does something at this step
        raw, _ = _run_collisions(contact_model(e, kn=935.6, nc=nc, calibrate=False))
        assert abs(raw["flow"].mean() - e) > 2e-3


def _ar1_run(rng, n=4000, ns=20, rho=0.95, shift_u=0.0):
    """A synthetic stationary run (runner series layout) with AR(1) noise of correlation time ~ 1/(1 - rho) samples."""
    from scipy.signal import lfilter

    def ar1(shape, sd):
        w = rng.normal(0, sd * np.sqrt(1 - rho ** 2), shape)
        w[0] = rng.normal(0, sd, shape[1:])
        return lfilter([1.0], [1.0, -rho], w, axis=0)
    y = (np.arange(ns) + 0.5) / ns
    s = {"t": 0.2 * np.arange(1, n + 1), "count": 50.0 + ar1((n, ns), 3.0), "ux": y + shift_u + ar1((n, ns), 0.02),
         "T_slice": 2e-3 + ar1((n, ns), 2e-4), "T_mean": 2e-3 + ar1((n, 1), 5e-5)[:, 0]}
    for k in ("tau_bottom", "tau_top"):
        s[k] = 1e-3 + ar1((n, 1), 2e-4)[:, 0]
    for k in ("sigma_bottom", "sigma_top"):
        s[k] = 4e-3 + ar1((n, 1), 4e-4)[:, 0]
    sc = {"deck": {"slice_lo": 0.0, "slice_hi": float(ns), "n_slices": ns}, "wall_area": 50.0}
    return s, sc


def test_front_errors_from_tau_int_calibrated_on_stationary_runs():
    from benchmarks import _protocol_front as F

    rng = np.random.default_rng(3)
    chis = []
    for rep in range(6):
        (a, sc), (b, _) = _ar1_run(rng), _ar1_run(rng)
        tau = F.autocorr_times(a, sc, 0.0, 800.0)
        assert 2.0 < np.median(tau["u"]) < 8.0          # 1/(1 - rho) samples of 0.2 -> tau_int ~ 3.9 d/V
        c = F.compare(F.window_stats(a, sc, 0.0, 800.0, tau), F.window_stats(b, sc, 0.0, 800.0, tau))
        chis += [c[k][0] for k in F.FIELDS]
        assert all(abs(c[k][2]) < 4.0 for k in F.SCALARS)
    assert 0.6 < np.mean(chis) < 1.5, chis               # honest errors: chi^2/slice ~ 1 between replicas
    (a, sc), (b, _) = _ar1_run(rng), _ar1_run(rng, shift_u=0.01)   # u shifted by ~ 5 errors of a slice
    tau = F.autocorr_times(a, sc, 0.0, 800.0)
    c = F.compare(F.window_stats(b, sc, 0.0, 800.0, tau), F.window_stats(a, sc, 0.0, 800.0, tau))
    assert c["u"][0] > 10.0 and c["nu"][0] < 3.0


def test_reduced_scene_keeps_the_full_scenes_concentration_and_names_continuations():
    from benchmarks import dem_protocol as D
    from lammps_inputs.geometry import build_geometry

    g = D.scene_geometry("pi5r")
    full = build_geometry(D.SCENES["pi5"]["psi"], 18.0, 20.0, 10.0, N=3132)
    assert (g["Lx"], g["Lz"]) == (10.0, 5.0) and abs(g["nu_bar"] - float(full.nu_bar)) < 1e-12
    c = "scene=pi5r,init=cont:pi5r_e0.9_cont-e0.9_kn200000_nc50_T120_s1,fr=0.05,T=120"
    assert D.case_name(D.parse_case(c)) != D.case_name(D.parse_case(c + ",tag=of-kn2e5"))
    with pytest.raises(ValueError, match="'colour'"):
        D.parse_case("colour=red")


def test_seeds_pooled_average_the_differences_with_the_error_of_the_mean():
    """Two seeds of one variant: chi^2/slice averaged, a scalar's relative difference averaged with error sqrt(sum e^2)/n."""
    from benchmarks import _protocol_front as F

    a = {**{k: (2.0, 3.0) for k in F.FIELDS}, **{k: (0.04, 0.02, 2.0) for k in F.SCALARS}}
    b = {**{k: (1.0, 2.0) for k in F.FIELDS}, **{k: (0.0, 0.02, 0.0) for k in F.SCALARS}}
    p = F._pooled([a, b])
    assert p["nu"][0] == pytest.approx(1.5)
    assert p["T_mean"][0] == pytest.approx(0.02) and p["T_mean"][1] == pytest.approx(0.02 / np.sqrt(2))
    assert p["u_w"][2] == pytest.approx(np.sqrt(2))
