"""granpost on a real LAMMPS Couette run made by the project's scene generator and runner.

One small scene (H = 6, 8 x 6 box, e = 0.7, psi = pi/5, soft k_n so that it runs in ~25 s), then:
momentum balance (sigma_yy, sigma_xy flat across the gap within errors and equal to the wall force per
area within two standard errors), 20 vs 40 slices, nu integrating to N, and the contact dump's sign
convention against LAMMPS's own per-atom forces.
"""
from __future__ import annotations

import gzip
import json
import math
import shutil

import numpy as np
import pytest
from project_cli import run_module

from granpost.dumpio import iter_dump, numbered_files
from granpost.profile import profile_run
from theory.profiles import read_profile

CASE = {"e": 0.7, "psi": math.pi / 5, "H": 6.0, "Lx": 8.0, "Lz": 6.0, "nu_bar": 0.4, "init": "linear", "seed": 3,
        "kn": 2000.0, "nc": 50, "t_max": 300.0, "t_production": 150.0, "steady_window": 50.0, "steady_tol": 0.3,
        "dump_every": 300, "sample_time": 0.2, "ranks": 1, "threads": 1}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("lmp")
    (d / "case.json").write_text(json.dumps(CASE))
    rd = d / "R"
    for cmd in (["scene", "--params", d / "case.json", "-o", rd], ["run", rd]):
        p = run_module("lammps_inputs", *cmd)
        assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return rd


@pytest.fixture(scope="module")
def prof20(run_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("p") / "profiles.h5"
    p = run_module("granpost", "profile", run_dir, "-o", out, "--slices", "20", "--no-progress")
    assert p.returncode == 0, p.stderr[-3000:]
    return read_profile(out)


def _flat_chi2(y, e):
    w = 1 / e ** 2
    m = (w * y).sum() / w.sum()
    return (((y - m) / e) ** 2).sum() / (y.size - 1), m


def test_profile_file_schema(prof20, run_dir):
    scene = json.loads((run_dir / "scene.json").read_text())
    for k in ("y", "nu", "u", "T", "T_xx", "T_yy", "T_zz", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy"):
        assert prof20[k].shape == (20,)
        if k != "y":
            assert np.all(np.isfinite(prof20.errors[k])) and np.all(prof20.errors[k] > 0)
    assert prof20.attrs["n_slices"] == 20 and prof20.attrs["H"] == scene["H"]
    assert prof20.attrs["lammps_version"] == scene["lammps_version"]
    assert prof20.attrs["n_frames"] >= 100
    n_eff = prof20.attrs["n_eff_min"]
    assert 5 < min(n_eff.values()) and max(n_eff.values()) <= prof20.attrs["n_frames"]
    for k in ("sigma", "tau", "u_slip_bottom", "u_slip_top", "nu_0", "T_0", "sigma_wall_ts", "tau_wall_ts",
              "dPx_dt_lower_per_area", "dPx_dt_upper_per_area"):
        assert math.isfinite(prof20.scalars[k]) and prof20.scalars[k + "_err"] > 0


def test_momentum_balance_flat_and_equal_to_wall_force(prof20):
    s = prof20.scalars
    print("\nmomentum balance (20 slices):")
    for k in ("sigma", "sigma_wall_ts", "sigma_wall", "tau", "tau_wall_ts", "tau_wall", "tau_over_sigma",
              "tau_over_sigma_wall_ts"):
        print(f"  {k:24s} {s[k]:.6g} +- {s[k + '_err']:.3g}")
    for field, wall in (("sigma_yy", "sigma_wall_ts"), ("sigma_xy", "tau_wall_ts")):
        y, e = prof20[field], prof20.errors[field]
        chi2, m = _flat_chi2(y, e)
        print(f"  {field}: chi2/dof about the weighted mean = {chi2:.2f}; max |slice - wall|/se = "
              f"{np.max(np.abs(y - s[wall]) / np.hypot(e, s[wall + '_err'])):.2f}")
        assert chi2 < 2.5, (field, chi2, y, e)
        # every slice within 3.5 standard errors of the wall value
        z = (y - s[wall]) / np.hypot(e, s[wall + "_err"])
        assert np.all(np.abs(z) < 3.5), (field, z)
        assert m > 0
    for prof_k, wall_k in (("sigma", "sigma_wall_ts"), ("tau", "tau_wall_ts"), ("sigma", "sigma_wall"),
                           ("tau", "tau_wall")):
        d = abs(s[prof_k] - s[wall_k])
        assert d < 2 * math.hypot(s[prof_k + "_err"], s[wall_k + "_err"]), (prof_k, wall_k, s[prof_k], s[wall_k])
    # the flat walls carry (almost) nothing at psi = pi/5: the glued spheres take the load
    assert abs(s["sigma_flatwall_bottom"]) < 0.05 * s["sigma"]


def test_20_and_40_slices_agree_and_nu_integrates_to_N(prof20, run_dir):
    p40, an40 = profile_run(run_dir, n_slices=40, flux=True)
    # energetic walls (walls hotter than the core at psi = pi/5): the fluctuating energy flows into the gap
    q, eq = p40["q"], p40.errors["q"]
    assert p40["T"][0] > p40["T"][20] and p40["T"][-1] > p40["T"][20]
    assert q[1] > 3 * eq[1] and q[-2] < -3 * eq[-2], (q, eq)
    scene = json.loads((run_dir / "scene.json").read_text())
    # nu is additive: pairs of 40-slices average exactly to the 20-slices
    np.testing.assert_allclose(0.5 * (p40["nu"][0::2] + p40["nu"][1::2]), prof20["nu"], rtol=1e-10)
    for k in ("u", "T", "sigma_yy", "sigma_xy"):
        pair = 0.5 * (p40[k][0::2] + p40[k][1::2])
        z = (pair - prof20[k]) / prof20.errors[k]
        assert np.all(np.abs(z) < 3.0), (k, z)
    # nu integrates to N: material in the gap + material below y=0 / above H (independent cap formula)
    H, A = scene["H"], an40.area
    R = 0.5
    out = []
    for f in numbered_files(run_dir / "dump", "atoms.*")[::10]:
        fr = next(iter_dump(f))
        y = fr.col("y")[fr.col("type") == 1]
        h_lo = np.clip(R - y, 0, 2 * R)  # height of the cap below y = 0
        h_hi = np.clip(y + R - H, 0, 2 * R)
        out.append((math.pi * h_lo ** 2 * (3 * R - h_lo) / 3 + math.pi * h_hi ** 2 * (3 * R - h_hi) / 3).sum())
    v_out = float(np.mean(out))
    n_gap = p40["nu"].sum() * (H / 40) * A / (math.pi / 6)
    assert abs(n_gap + v_out / (math.pi / 6) - scene["N"]) < 0.01 * 1 + 3 * p40.scalars["N_in_gap_err"], \
        (n_gap, v_out, scene["N"])
    assert n_gap < scene["N"]


def test_contact_dump_sign_convention_against_lammps_forces(run_dir):
    """Per-atom forces in the atom dump = sum of contact forces (f on id1, -f on id2) away from the flat walls,
    once the dump's forces are brought back to the half-step velocities LAMMPS applied them with."""
    from granpost.fields import Atoms, hooke_contact_forces

    scene = json.loads((run_dir / "scene.json").read_text())
    H = scene["H"]
    con = scene["contact"]
    dp = dict(kn=scene["kn"], gamma_n=con["gamma_n"], dt=scene["dt"], mass={1: con["mass_flow"], 2: con["mass_glued"],
                                                            3: con["mass_glued"]})
    worst_raw = 0.0
    atoms = numbered_files(run_dir / "dump", "atoms.*")[:5]
    contacts = numbered_files(run_dir / "dump", "contacts.*")[:5]
    checked = 0
    for fa_path, fc_path in zip(atoms, contacts):
        fa, fc = next(iter_dump(fa_path)), next(iter_dump(fc_path))
        assert fa.timestep == fc.timestep
        ids = fa.col("id").astype(int)
        lut = np.full(ids.max() + 1, -1)
        lut[ids] = np.arange(ids.size)
        r1, r2 = lut[fc.col("id1").astype(int)], lut[fc.col("id2").astype(int)]
        f_raw = fc.cols(["fx", "fy", "fz"])
        l = fa.cols(["x", "y", "z"])[r1] - fa.cols(["x", "y", "z"])[r2]  # the dump's dx has 6 digits only
        for ax in (0, 2):
            Lb = fa.box[ax, 1] - fa.box[ax, 0]
            l[:, ax] -= Lb * np.round(l[:, ax] / Lb)
        np.testing.assert_allclose(l, fc.cols(["dx", "dy", "dz"]), atol=1e-5)
        f = hooke_contact_forces(Atoms.from_frame(fa), r1, r2, l, **dp)
        tot = np.zeros((ids.size, 3))
        raw = np.zeros((ids.size, 3))
        for k in range(3):
            tot[:, k] = np.bincount(r1, f[:, k], ids.size) - np.bincount(r2, f[:, k], ids.size)
            raw[:, k] = np.bincount(r1, f_raw[:, k], ids.size) - np.bincount(r2, f_raw[:, k], ids.size)
        # dx = x_id1 - x_id2 (y is not periodic)
        np.testing.assert_allclose(fa.col("y")[r1] - fa.col("y")[r2], fc.col("dy"), atol=1e-6)
        y = fa.col("y")
        sel = (fa.col("type") == 1) & (y > 0.6) & (y < H - 0.6)
        np.testing.assert_allclose(tot[sel], fa.cols(["fx", "fy", "fz"])[sel], atol=3e-6 * max(1, np.abs(f).max()))
        worst_raw = max(worst_raw, np.abs(raw[sel] - fa.cols(["fx", "fy", "fz"])[sel]).max())
        checked += sel.sum()
    assert checked > 100
    # without the correction the dump's contact forces are off by ~ gamma_n dt / 2 (0.7 %): detectable
    assert worst_raw > 1e-3 * np.abs(f).max()


def _reorder_columns(src, dst, order):
    """Rewrite a gzipped LAMMPS text dump with its columns in the order ``order`` (names): header and every
    data row permuted as text, so the values are the very same strings."""
    lines = gzip.decompress(src.read_bytes()).decode().split("\n")
    out, i = [], 0
    while i < len(lines) and lines[i]:
        head = lines[i + 8].split()
        cols = head[2:]
        perm = [cols.index(c) for c in order]
        n = int(lines[i + 3])
        out += lines[i:i + 8] + [" ".join(head[:2] + [cols[k] for k in perm])]
        out += [" ".join(row.split()[k] for k in perm) for row in lines[i + 9:i + 9 + n]]
        i += 9 + n
    dst.write_bytes(gzip.compress(("\n".join(out) + "\n").encode()))


def test_dump_columns_are_read_by_name(run_dir, tmp_path):
    """The same real dumps with their columns in another order (velocities reversed ``vz vy vx``, forces and
    positions moved, contact columns shuffled) give the very same profiles: granpost reads columns by name."""
    n_files = 40
    runs = {}
    for tag in ("as_run", "reordered"):
        d = tmp_path / tag
        (d / "dump").mkdir(parents=True)
        for f in ("scene.json", "run.json", "timeseries.csv"):
            shutil.copy(run_dir / f, d / f)
        runs[tag] = d
    atom_order = ("fz", "fy", "fx", "radius", "vz", "vy", "vx", "type", "z", "y", "x", "id")
    contact_order = ("fx", "dy", "id2", "type2", "fz", "dx", "id1", "type1", "fy", "dz")
    for kind, order in (("atoms", atom_order), ("contacts", contact_order)):
        for f in numbered_files(run_dir / "dump", f"{kind}.*")[:n_files]:
            shutil.copy(f, runs["as_run"] / "dump" / f.name)
            _reorder_columns(f, runs["reordered"] / "dump" / f.name, order)
    fr = next(iter_dump(runs["reordered"] / "dump" / numbered_files(run_dir / "dump", "atoms.*")[0].name))
    assert fr.columns == atom_order and fr.columns != next(iter_dump(numbered_files(run_dir / "dump", "atoms.*")[0])).columns
    p_run, _ = profile_run(runs["as_run"], n_slices=10)
    p_re, _ = profile_run(runs["reordered"], n_slices=10)
    assert np.max(np.abs(p_run["u"])) > 0.2          # a sheared flow (positional reading of vy vx would give u ~ 0)
    for k in p_run.fields:
        np.testing.assert_array_equal(p_re[k], p_run[k], err_msg=k)
    for k in p_run.errors:
        np.testing.assert_array_equal(p_re.errors[k], p_run.errors[k], err_msg=k)
    for k, v in p_run.scalars.items():
        assert p_re.scalars[k] == v or (v != v and p_re.scalars[k] != p_re.scalars[k]), k
