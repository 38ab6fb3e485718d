"""Geometry of the Couette scene: bumpy walls, box fitting, pocket depths / nu_bar, initial states, input checks."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lammps_inputs.geometry import (PSI_MAX, PSI_MIN, _images, build_geometry, centre_pocket_depth, hex_cell,
                                    hex_centre_pocket_depth, hex_pocket_depth, layer_psi6, nu_bar_of)

PI5, PI3 = math.pi / 5, math.pi / 3


def _min_dist_periodic(p, Lx, Lz, q=None):
    """Smallest centre distance (3-D points, periodic in x and z) within p, or between p and q."""
    box = [Lx, 1e6, Lz]
    sh = np.array([0.0, 1e5, 0.0])
    if q is None:
        d, _ = cKDTree(p + sh, boxsize=box).query(p + sh, k=2)
        return d[:, 1].min()
    d, _ = cKDTree(q + sh, boxsize=box).query(p + sh, k=1)
    return d.min()


# ------------------------------------------------------------------------------------------ walls
@pytest.mark.parametrize("psi", [PSI_MIN, PI5, 0.8, PI3])
def test_hex_walls_periodic_without_overlap(psi):
    g = build_geometry(psi, N=1000)
    s = 2 * math.sin(psi)
    assert g.n_z % 2 == 0
    assert g.Lx == pytest.approx(g.n_x * s, rel=1e-12) and g.Lz == pytest.approx(g.n_z * s * math.sqrt(3) / 2, rel=1e-12)
    for w in (g.pos_bottom, g.pos_top):
        assert len(w) == g.n_glued == g.n_x * g.n_z
        assert np.all((w[:, 0] >= 0) & (w[:, 0] < g.Lx) & (w[:, 2] >= 0) & (w[:, 2] < g.Lz))
        # every glued sphere has exactly 6 neighbours at distance s, across the periodic edges too:
        # a seam (odd rows, box not fitted) would break this
        d, _ = cKDTree(w[:, [0, 2]], boxsize=[g.Lx, g.Lz]).query(w[:, [0, 2]], k=8)
        assert np.allclose(d[:, 1:7], s, rtol=1e-9, atol=1e-9)
        assert np.all(d[:, 7] > s * 1.5)
        assert _min_dist_periodic(w, g.Lx, g.Lz) >= 1.0 - 1e-12
    assert np.allclose(g.pos_bottom[:, 1], -0.5) and np.allclose(g.pos_top[:, 1], g.H + 0.5)
    assert g.box == (0.0, g.Lx, -1.0, g.H + 1.0, 0.0, g.Lz)


@pytest.mark.parametrize("psi", [PI5, 0.8, PI3])
def test_realized_psi_and_box_reported(psi):
    g = build_geometry(psi, N=1000, Lx=20, Lz=10)
    assert abs(g.psi / psi - 1) < 0.01 and 2 * math.sin(g.psi) == pytest.approx(g.s)
    for name, req, real in (("Lx", 20, g.Lx), ("Lz", 10, g.Lz)):
        if abs(real / req - 1) > 1e-12:
            assert any(n.startswith(name + " realized") for n in g.notes), g.notes
    # nearest fit: one lattice period more or less in either direction is farther from the request
    s, pz = g.s, g.s * math.sqrt(3) / 2
    cost = lambda nx, nz: math.log(nx * s / 20) ** 2 + math.log(nz * pz / 10) ** 2
    for dx, dz in ((1, 0), (-1, 0), (0, 2), (0, -2)):
        if g.n_x + dx >= 1 and g.n_z + dz >= 2:
            assert cost(g.n_x, g.n_z) <= cost(g.n_x + dx, g.n_z + dz)


@pytest.mark.parametrize("psi", [PI5, PI3])
def test_disordered_walls(psi):
    g = build_geometry(psi, N=1000, wall="disordered", seed=3)
    h = build_geometry(psi, N=1000, wall="hex")
    assert g.n_glued == h.n_glued                      # same count density as the hex lattice of psi
    for w in (g.pos_bottom, g.pos_top):
        assert _min_dist_periodic(w, g.Lx, g.Lz) >= 1.0 - 1e-12
        # disordered: nearest-neighbour distances scatter (the lattice has them all equal to s)
        d, _ = cKDTree(w[:, [0, 2]], boxsize=[g.Lx, g.Lz]).query(w[:, [0, 2]], k=2)
        assert d[:, 1].std() > 0.02
        # and without the lattice's bond orientation (the hex layer has 1 / 1; at pi/5, area fraction 0.656, MC from
        # the lattice left it at about 0.7 / 0.75; an uncorrelated layer of n disks has global ~ 1/sqrt(n) = 0.07)
        glob, loc = layer_psi6(w[:, [0, 2]], g.Lx, g.Lz)
        assert glob < 0.4 and loc < 0.65, (glob, loc)
    assert layer_psi6(h.pos_bottom[:, [0, 2]], h.Lx, h.Lz) == pytest.approx((1.0, 1.0))
    assert not np.allclose(g.pos_bottom, build_geometry(psi, N=1000, wall="disordered", seed=4).pos_bottom)


def test_disordered_impossible_at_close_packing():
    with pytest.raises(ValueError, match="psi"):
        build_geometry(PSI_MIN, N=1000, wall="disordered")


# ------------------------------------------------------------------------------------------ thesis scene
def test_thesis_glued_counts():
    g5 = build_geometry(PI5, N=3132, Lx=20, Lz=10, H=18)
    assert g5.n_glued_total == 340 and (g5.n_x, g5.n_z) == (17, 10)
    g3 = build_geometry(PI3, N=3132, Lx=20, Lz=10, H=18)
    # 154 = 2 x 7 x 11 needs 7 rows (not periodic); an even-row periodic lattice has the same count density
    assert g3.n_glued_total / (2 * g3.Lx * g3.Lz) == pytest.approx(154 / (2 * 200), rel=2e-3)
    assert g3.n_glued_total != 154 and any("154" in n or "77" in n for n in g3.notes)


def test_thesis_nu_bar():
    """nu_bar = N (pi/6) / (A (H + 2 delta_c)): with the thesis's box area A = 20 x 10 this gives the thesis's
    0.45 (pi/5) and 0.44 (pi/3); the realized scene reports its own (different area) value."""
    assert nu_bar_of(3132, PI5, 18.0, 200.0) == pytest.approx(0.45, abs=2e-3)
    assert nu_bar_of(3132, PI3, 18.0, 200.0) == pytest.approx(0.44, abs=4e-3)
    for psi in (PI5, PI3):
        g = build_geometry(psi, N=3132)
        assert g.nu_bar == pytest.approx(3132 * math.pi / 6 / (g.Lx * g.Lz * (18 + 2 * g.pocket_depth)), rel=1e-12)
    assert build_geometry(PI5, N=3132).nu_bar == pytest.approx(0.45, abs=0.01)   # area 203.5 instead of 200


def test_nu_bar_round_trip():
    g = build_geometry(PI5, nu_bar=0.45)
    assert abs(g.nu_bar - 0.45) < 0.6 * (math.pi / 6) / g.accessible_volume
    assert g.N == round(0.45 * g.accessible_volume / (math.pi / 6))


# ------------------------------------------------------------------------------------------ pocket depths
def _sampled_centres(cell, Lx, Lz, n, seed):
    """Uniform random centres in the unit cell for -1/2 <= y < 1/2 and their distance to the nearest glued centre
    (glued layer at y = -1/2, periodic images): (tree of glued centres, centres, distances, generator)."""
    img = _images(cell, Lx, Lz, 3.0)
    tree = cKDTree(np.column_stack([img[:, 0], np.full(len(img), -0.5), img[:, 1]]))
    rng = np.random.default_rng(seed)
    c = np.column_stack([rng.random(n) * Lx, -0.5 + rng.random(n), rng.random(n) * Lz])
    d, _ = tree.query(c)
    return tree, c, d, rng


@pytest.mark.parametrize("psi", [PSI_MIN, PI5, PI3])
def test_centre_pocket_depth_against_monte_carlo(psi):
    """delta_c = volume of admissible centres below y = 1/2 per unit area; unbiased MC estimate."""
    cell, Lx, Lz = hex_cell(2 * math.sin(psi))
    tree, c, d, _ = _sampled_centres(cell, Lx, Lz, 400_000, seed=0)
    n = len(c)
    frac = np.mean(d >= 1.0)
    sig = math.sqrt(frac * (1 - frac) / n)
    assert abs(hex_centre_pocket_depth(psi) - frac) < 4 * sig + 1e-5
    # the deepest admissible centre sits over a hole touching three glued spheres: y = -1/2 + sqrt(1 - s^2/3)
    s = 2 * math.sin(psi)
    ymin_mc = c[d >= 1.0, 1].min()
    assert ymin_mc >= -0.5 + math.sqrt(max(0.0, 1 - s * s / 3)) - 1e-12


def test_centre_pocket_depth_converged_and_generic():
    cell, Lx, Lz = hex_cell(2 * math.sin(PI5))
    a = centre_pocket_depth(cell, Lx, Lz, 0.01)
    b = centre_pocket_depth(cell, Lx, Lz, 0.002)
    assert abs(a - b) < 1e-5
    # the full thesis wall (17 x 10 lattice in the fitted box) gives the unit-cell value
    g = build_geometry(PI5, N=1000)
    assert centre_pocket_depth(g.pos_bottom[:, [0, 2]], g.Lx, g.Lz, 0.02) == pytest.approx(b, abs=2e-4)


@pytest.mark.parametrize("psi", [PI5, PI3])
def test_material_pocket_depth(psi):
    """Material definition (union of flowing bodies below y = 0): converged in the grid, and bounded below by
    a Monte Carlo estimate from sampled admissible centres (which misses the cusp tips, so it is a lower bound;
    with the exact triple points added to the sample it agrees within 2 %)."""
    d1 = hex_pocket_depth(psi, 0.05)
    d2 = hex_pocket_depth(psi, 0.035)
    assert abs(d1 - d2) < 2e-3 * max(d2, 0.1)
    s = 2 * math.sin(psi)
    cell, Lx, Lz = hex_cell(s)
    tree, c, d, rng = _sampled_centres(cell, Lx, Lz, 200_000, seed=1)
    c = c[d >= 1.0]
    # exact triple points: hole centres (circumcentres of the lattice triangles) raised by sqrt(1 - s^2/3)
    h = -0.5 + math.sqrt(max(0.0, 1 - s * s / 3))
    holes = np.array([[0.5 * s, s * math.sqrt(3) / 2 / 3], [0.0, s * math.sqrt(3) / 2 * 2 / 3]])
    holes = np.concatenate([holes, holes + [0.5 * s, s * math.sqrt(3) / 2]]) + cell[0]
    v = np.column_stack([holes[:, 0] % Lx, np.full(len(holes), h), holes[:, 1] % Lz])
    assert np.all(tree.query(v)[0] >= 1.0 - 1e-9)
    sh = np.array([0.0, 10.0, 0.0])
    m = 25_000
    p = np.column_stack([rng.random(m) * Lx, -1 + rng.random(m), rng.random(m) * Lz])
    for extra, lo_only in ((np.zeros((0, 3)), True), (v, False)):
        cs = np.concatenate([c, extra])
        dd, _ = cKDTree(cs + sh, boxsize=[Lx, 1000, Lz]).query(p + sh)
        est = np.mean(dd <= 0.5)
        sig = math.sqrt(est * (1 - est) / m)
        assert d2 >= est - 4 * sig
        if not lo_only:
            assert abs(d2 - est) < 0.02 * d2 + 4 * sig


# ------------------------------------------------------------------------------------------ initial states
@pytest.mark.parametrize("psi,nu,init", [(PI5, 0.45, "rest"), (PI3, 0.44, "linear"), (PI5, 0.6, "rest"),
                                         (PI5, 0.2, "linear")])
def test_initial_state_without_overlaps(psi, nu, init):
    g = build_geometry(psi, nu_bar=nu, init=init, seed=1)
    p = g.pos_flow
    assert p.shape == (g.N, 3) and g.vel_flow.shape == (g.N, 3)
    assert _min_dist_periodic(p, g.Lx, g.Lz) >= 1.0 - 1e-12
    assert _min_dist_periodic(p, g.Lx, g.Lz, np.concatenate([g.pos_bottom, g.pos_top])) >= 1.0 - 1e-12
    # centres in the gap or in the wall pockets (Monte Carlo lets them in; the flat walls are at -1, H + 1)
    assert np.all((p[:, 1] >= -0.5) & (p[:, 1] <= g.H + 0.5))
    s = 2 * math.sin(psi)
    assert p[:, 1].min() >= -0.5 + math.sqrt(max(0.0, 1 - s * s / 3)) - 1e-9      # not below the deepest hole
    assert np.all((p[:, 0] >= 0) & (p[:, 0] < g.Lx) & (p[:, 2] >= 0) & (p[:, 2] < g.Lz))
    # uniform spread: 6 slabs over the gap hold the same number within 15 %
    cnt, _ = np.histogram(p[:, 1], bins=6, range=(0.5, g.H - 0.5))
    assert cnt.min() > 0.85 * cnt.mean() and cnt.max() < 1.15 * cnt.mean()
    if init == "rest":
        assert np.all(g.vel_flow == 0)
    else:
        assert np.allclose(g.vel_flow[:, 0], np.clip(p[:, 1] / g.H, 0, 1)) and np.all(g.vel_flow[:, 1:] == 0)


def test_initial_state_seeded():
    a = build_geometry(PI5, nu_bar=0.4, seed=5).pos_flow
    assert np.array_equal(a, build_geometry(PI5, nu_bar=0.4, seed=5).pos_flow)
    assert not np.array_equal(a, build_geometry(PI5, nu_bar=0.4, seed=6).pos_flow)


def test_initial_state_from_theory_profile():
    H = 18.0
    y = np.linspace(0, H, 41)
    nu = 0.15 + 0.35 * (y / H)                          # denser towards the top
    u = y / H
    T = 0.01 + 0.04 * (1 - y / H)
    g = build_geometry(PI5, nu_bar=0.35, init="theory", profile={"y": y, "nu": nu, "u": u, "T": T}, seed=2)
    p, v = g.pos_flow, g.vel_flow
    assert _min_dist_periodic(p, g.Lx, g.Lz) >= 1.0 - 1e-12
    lower = np.sum(p[:, 1] < H / 2)
    upper = g.N - lower
    expected = np.trapezoid(nu[y >= H / 2], y[y >= H / 2]) / np.trapezoid(nu[y <= H / 2], y[y <= H / 2])
    assert upper / lower == pytest.approx(expected, rel=0.1)
    # velocities: mean u(y) and variance T(y) in two bands
    for band in ((0.5, 5.0), (13.0, 17.5)):
        m = (p[:, 1] > band[0]) & (p[:, 1] < band[1])
        du = v[m, 0] - np.interp(p[m, 1], y, u)
        Tm = np.interp(p[m, 1], y, T)
        assert abs(du.mean()) < 4 * math.sqrt(Tm.mean() / m.sum())
        assert np.mean(v[m, 1] ** 2) / Tm.mean() == pytest.approx(1.0, rel=0.15)


# ------------------------------------------------------------------------------------------ bad inputs
@pytest.mark.parametrize("kw,name", [
    (dict(psi=0.4, N=100), "psi"), (dict(psi=1.2, N=100), "psi"), (dict(psi=float("nan"), N=100), "psi"),
    (dict(psi=PI5, H=-1.0, N=100), "H"), (dict(psi=PI5, Lx=0.0, N=100), "Lx"), (dict(psi=PI5, Lz=-3, N=100), "Lz"),
    (dict(psi=PI5, nu_bar=0.7), "nu_bar"), (dict(psi=PI5, nu_bar=0.0), "nu_bar"), (dict(psi=PI5, nu_bar=-0.1), "nu_bar"),
    (dict(psi=PI5, N=0), "N"), (dict(psi=PI5, N=2.5), "N"), (dict(psi=PI5, N=6000), "N"),
    (dict(psi=PI5, N=100, wall="flat"), "wall"), (dict(psi=PI5, N=100, init="hot"), "init"),
    (dict(psi=PI5, N=100, init="theory"), "profile"), (dict(psi=PI5), "nu_bar"), (dict(psi=PI5, N=10, nu_bar=0.3), "N"),
])
def test_bad_inputs_raise(kw, name):
    with pytest.raises(ValueError, match=name):
        build_geometry(**kw)


def test_psi_range_edges_accepted():
    assert build_geometry(PSI_MIN, N=100).s == pytest.approx(1.0)
    assert build_geometry(PSI_MAX, N=100).s == pytest.approx(math.sqrt(3))


def test_scene_in_lammps_starts_without_contacts_and_runs():
    """The geometry with contact.py's commands in real LAMMPS: no pair in contact at t = 0 (compute pair/local
    lists only overlapping pairs), 500 steps without lost atoms, top layer at V = 1, bottom layer still."""
    from lammps_inputs import engine
    from lammps_inputs.contact import contact_model, interaction_commands, motion_commands, property_commands

    g = build_geometry(PI5, N=3132, init="linear", seed=7)
    c = contact_model(0.7, kn=2000.0)
    pos = np.concatenate([g.pos_flow, g.pos_bottom, g.pos_top])
    typ = np.r_[np.ones(g.N, int), np.full(g.n_glued, 2), np.full(g.n_glued, 3)]
    vel = np.concatenate([g.vel_flow, np.zeros((2 * g.n_glued, 3))])
    n = len(pos)
    lmp = engine.lammps()
    try:
        for line in ["units lj", "atom_style sphere", "boundary p f p", "newton off",
                     f"region box block {g.xlo!r} {g.xhi!r} {g.ylo!r} {g.yhi!r} {g.zlo!r} {g.zhi!r} units box",
                     "create_box 3 box", "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes"]:
            lmp.command(line)
        lmp.create_atoms(n, list(range(1, n + 1)), typ.tolist(), pos.ravel().tolist(), vel.ravel().tolist())
        for line in property_commands(c) + interaction_commands(c, g.H) + motion_commands(1.0):
            lmp.command(line)
        lmp.command("compute pl all pair/local dist")
        lmp.command("compute npl all reduce sum c_pl inputs local")
        lmp.command("thermo_style custom step atoms c_npl")
        lmp.command("run 0")
        assert lmp.extract_compute("npl", 0, 0) == 0.0          # sum of contact distances: no contact at all
        lmp.command("run 500")
        assert lmp.get_natoms() == n
        x = np.array(lmp.gather_atoms("x", 1, 3)).reshape(n, 3)
        v = np.array(lmp.gather_atoms("v", 1, 3)).reshape(n, 3)
    finally:
        lmp.close()
    assert np.allclose(v[g.N + g.n_glued:, 0], 1.0) and np.allclose(v[g.N:g.N + g.n_glued], 0.0)
    assert np.allclose(x[g.N:g.N + g.n_glued], g.pos_bottom)
    assert np.all((x[:g.N, 1] > -1.0) & (x[:g.N, 1] < g.H + 1.0))
