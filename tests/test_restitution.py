"""Restitution measured in real LAMMPS two-body collisions, with exactly the commands of
lammps_inputs.contact.interaction_commands (plus property_commands and motion_commands).

Per requested e, one tiny LAMMPS run holds, far apart from each other:
  * flow-flow pairs approaching head-on along an oblique direction (with a common drift velocity),
  * flowing spheres hitting a still bottom glued sphere along an oblique normal,
  * flowing spheres hitting a top glued sphere moved at V = 1 (fix move linear 1 0 0 units box),
  * flowing spheres hitting the bottom flat wall and the top (shearing) flat wall.
Each kind is repeated with K initial gaps that put the contact onset at K uniformly spread phases within a
time step. The restitution is the ratio of normal relative velocities after/before in the contact frame.
Checks: (1) every LAMMPS collision equals the exact velocity-Verlet replica (contact.replica_restitution)
at its phase, to 1e-6 — this verifies the replica used to calibrate the dashpots; (2) the phase-averaged
restitution of every kind is within 2e-3 of the requested e; (3) without calibration flow-glued, flow-wall
and flow-flow restitutions differ by what the replica predicts (the calibration is needed and does something).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks._collisions import K, onset_gap, restitution_experiments as _run_collisions, run_collision_box
from lammps_inputs.contact import collision_restitution, contact_model, interaction_commands, motion_commands

H = 6.0                      # small gap: walls at y = -1 and y = 7
KN = 2000.0
E_VALUES = [0.2, 0.5, 0.7, 0.92, 0.98]


_REPLICA_KIND = {"flow": "flow", "glued": "glued", "glued_moving": "glued", "wall": "wall", "wall_top": "wall"}


@pytest.mark.parametrize("e", E_VALUES)
@pytest.mark.lammps
def test_restitution_all_collision_kinds(e):
    c = contact_model(e, kn=KN, nc=50)
    measured, phases = _run_collisions(c)
    for kind, em in measured.items():
        rep = collision_restitution(c, _REPLICA_KIND[kind], phases)
        # (1) LAMMPS = replica collision by collision (verifies the calibration model)
        assert np.max(np.abs(em - rep)) < 1e-6, (kind, em, rep)
        # (2) the phase-averaged restitution is the requested one
        assert abs(em.mean() - e) < 2e-3, (kind, em.mean(), e)


@pytest.mark.lammps
def test_uncalibrated_dashpot_is_off_and_replica_predicts_it():
    """Continuous-time dashpots at t_c/50 and e = 0.2: the phase-averaged flow-flow restitution misses e by
    more than the tolerance (measured ~ -7e-3), and the replica reproduces LAMMPS for these dashpots too:
    the calibration is needed and is made on a verified model."""
    e = 0.2
    c = contact_model(e, kn=KN, nc=50, calibrate=False)
    measured, phases = _run_collisions(c)
    for kind, em in measured.items():
        rep = collision_restitution(c, _REPLICA_KIND[kind], phases)
        assert np.max(np.abs(em - rep)) < 1e-6, (kind, em, rep)
    assert abs(measured["flow"].mean() - e) > 3e-3
    assert abs(measured["wall"].mean() - e) > 2e-3


@pytest.mark.lammps
def test_calibrated_contact_reports_spread_and_glued_density():
    c = contact_model(0.7, kn=KN, nc=50)
    assert abs(c.rho_glued - (1 + math.sqrt(2))) < 0.05          # close to the continuous-time ideal
    lo, hi = c.e_spread["flow"]
    assert lo < 0.7 < hi and hi - lo < 0.02
    for kind in ("flow", "glued", "wall"):
        assert abs(c.e_mean[kind] - 0.7) < 1e-6


@pytest.mark.lammps
def test_restitution_independent_of_stiffness():
    """Dimensionless: at the thesis's k_n = 2e5 (dt 10x smaller) the calibrated e comes out the same."""
    c = contact_model(0.7, kn=2e5, nc=50)
    measured, phases = _run_collisions(c)
    for kind, em in measured.items():
        assert np.max(np.abs(em - collision_restitution(c, _REPLICA_KIND[kind], phases))) < 1e-6
        assert abs(em.mean() - 0.7) < 2e-3


# ------------------------------------------------------------------------------------------ stiffness choice
def _profile():
    y = np.linspace(0, 18, 37)
    nu = 0.30 + 0.25 * np.sin(np.pi * y / 18)          # dilute walls, dense core
    T = 0.012 - 0.009 * np.sin(np.pi * y / 18)          # hot walls, cold core
    return {"y": y, "nu": nu, "T": T}


def test_kn_is_softest_within_fr_tolerance():
    from theory.kinetic import radial_distribution
    from theory.packing import NU_M, NU_RCP

    prof = _profile()
    tol = 0.01
    c = contact_model(0.7, fr_tol=tol, profile=prof)
    # independent: 1 - f_r = x/(1+x), x = 6 G (pi T/kn)^(1/2)  =>  kn >= pi T (6 G (1 - tol)/tol)^2
    g, _ = radial_distribution(prof["nu"], NU_RCP, NU_M, "thesis")
    G = prof["nu"] * g
    kn_exact = float(np.max(np.pi * prof["T"] * (6 * G * (1 - tol) / tol) ** 2))
    assert c.kn == pytest.approx(kn_exact, rel=1e-6)
    assert "f_r" in c.why and not c.warnings


def test_kn_floor_from_stress_and_soft_request_warns():
    prof = _profile()
    c = contact_model(0.7, profile=prof, sigma=10.0)       # floor 1e6 above the f_r value
    assert c.kn == pytest.approx(1e6) and "sigma" in c.why
    fr = lambda kn: 1.0 / (1.0 + kn / 1e4)                  # a callable (1 - f_r)(kn), monotone
    c = contact_model(0.7, fr_of_kn=fr, fr_tol=0.01)
    assert fr(c.kn) <= 0.01 and fr(c.kn * 0.999) > 0.01
    with pytest.warns(UserWarning, match="softer"):
        c = contact_model(0.7, kn=100.0, fr_of_kn=fr, fr_tol=0.01)
    assert c.kn == 100.0 and c.warnings and "WARNING" in c.why
    c = contact_model(0.7)
    assert c.kn == 2e5 and "thesis" in c.why
    for bad, name in ((dict(e=1.0), "e"), (dict(e=0.7, nc=5), "nc"), (dict(e=0.7, kn=-1.0), "kn"),
                      (dict(e=0.7, sigma=0.0), "sigma")):
        with pytest.raises(ValueError, match=name):
            contact_model(**bad)


def _oblique_energy_restitution(contact, vt):
    """Flow-flow collisions with normal approach speed 1 and tangential relative speed vt (line of centres
    along x at first touch), K onset phases; returns the energy-based restitution
    sqrt(1 - (relative KE lost)/(normal relative KE before)), which is e for frictionless hard spheres."""
    phases = (np.arange(K) + 0.5) / K
    experiments = []
    for ph in phases:
        g = onset_gap(ph, contact.dt, 1.0)
        experiments.append([(1, (0.0, 3.0, 0.5 * vt * g), (0.5, 0.0, -0.5 * vt)),
                            (1, (1.0 + g, 3.0, -0.5 * vt * g), (-0.5, 0.0, 0.5 * vt))])
    lines = interaction_commands(contact, 6.0) + motion_commands()
    _, v = run_collision_box(contact, 6.0, experiments, lines, int(4 * contact.t_c / contact.dt) + 10)
    dv = v[1::2] - v[0::2]
    lost = (1.0 + vt ** 2) - np.sum(dv ** 2, axis=1)
    return np.sqrt(1.0 - lost)


@pytest.mark.lammps
def test_oblique_collisions_finite_stiffness():
    """Measured limitation: with tangential relative velocity the line of centres turns by ~ v_t t_c during
    the contact and the energy-based restitution rises above e by ~ (v_t/v_n) v_t t_c. At the thesis's
    stiffness 2e5 it is negligible for v_t = v_n; at k_n = 2000 it is 5e-3 (and ~0.04 for v_t = 3 v_n)."""
    stiff = contact_model(0.7, kn=2e5)
    soft = contact_model(0.7, kn=2000.0)
    assert abs(_oblique_energy_restitution(stiff, 1.0).mean() - 0.7) < 2e-3
    d_soft = _oblique_energy_restitution(soft, 1.0).mean() - 0.7
    assert 2e-3 < d_soft < 1e-2


def test_strong_damping_at_coarse_step_calibrates_fast():
    """e = 0.2 at t_c/20 (the default step): the calibration brackets a dashpot beyond critical damping, where the
    pair never rebounds; the replica counts that as restitution 0 at once (it used to integrate 1e5 steps per
    phase and bracket with NaN: the scene of the e = 0.2 smoke case took > 5 min). Measured replica mean = e."""
    import time

    from lammps_inputs.contact import MASS, contact_duration, gamma_from_e, replica_restitution

    kn = 1e4
    g0 = gamma_from_e(0.2, kn, MASS / 2)
    dt = contact_duration(kn, MASS / 2, g0) / 20
    t0 = time.perf_counter()
    over = replica_restitution(2 * kn / MASS, 4 * g0, dt)
    assert np.all(over == 0.0) and time.perf_counter() - t0 < 0.5
    c = contact_model(0.2, kn=kn, nc=20)
    assert abs(np.mean(collision_restitution(c, "flow")) - 0.2) < 1e-4
    assert abs(np.mean(collision_restitution(c, "wall")) - 0.2) < 1e-4
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(ValueError, match="larger nc"):
        contact_model(0.05, kn=kn, nc=10)
