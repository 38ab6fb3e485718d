"""granpost on synthetic dumps in the real LAMMPS text format: exactness, no shear bias, errors, bad input."""
from __future__ import annotations

import gzip
import math

import numpy as np
import pytest
from scipy.integrate import quad

from granpost.blocking import StreamingBlocker, reblock
from granpost.dumpio import DumpFormatError, iter_dump, numbered_files
from granpost.fields import CouetteProfile, CouetteTrajectory
from granpost.kernels import segment_weights, slab_weights
from granpost.profile import profile_run
from synthetic_runs import atoms_array, no_contacts, write_run


def _analyse(run_dir, H, n_slices, kernel="sphere"):
    tr = CouetteTrajectory(numbered_files(run_dir / "dump", "atoms.*"), numbered_files(run_dir / "dump", "contacts.*"))
    return CouetteProfile(tr, H=H, n_slices=n_slices, kernel=kernel).run().results


def _cap_fraction_numeric(yc, R, a, b):
    """Fraction of a sphere (centre yc, radius R) inside a < y < b, by quadrature of its cross-sections."""
    lo, hi = max(a, yc - R), min(b, yc + R)
    if hi <= lo:
        return 0.0
    return quad(lambda y: math.pi * (R * R - (y - yc) ** 2), lo, hi)[0] / (4 / 3 * math.pi * R ** 3)


def test_nu_exact_sphere_slab_volumes(tmp_path):
    H, Lx, Lz, n = 6.0, 4.0, 3.0, 12  # slices of 0.5 < diameter: spheres straddle up to 3 slices
    rng = np.random.default_rng(1)
    y = np.concatenate([[0.0, 0.2, 0.5, 0.77, 3.0, 3.25, H - 0.1, H + 0.3, -0.4], rng.uniform(-0.5, H + 0.5, 40)])
    R = np.where(np.arange(y.size) % 3 == 0, 0.5, 0.35)
    a = atoms_array(y, radius=R, Lx=Lx, Lz=Lz, rng=rng)
    write_run(tmp_path, [(0, a, no_contacts())], H, Lx, Lz)
    r = _analyse(tmp_path, H, n)
    edges = np.linspace(0, H, n + 1)
    exact = np.array([sum(_cap_fraction_numeric(yc, Rc, edges[k], edges[k + 1]) * 4 / 3 * math.pi * Rc ** 3
                          for yc, Rc in zip(y, R)) for k in range(n)]) / (Lx * Lz * H / n)
    np.testing.assert_allclose(r["fields"]["nu"], exact, rtol=1e-10, atol=1e-13)
    # nu integrates to the material inside [0, H]; with everything inside, to N exactly
    inside = np.array([_cap_fraction_numeric(yc, Rc, 0, H) for yc, Rc in zip(y, R)])
    vol = 4 / 3 * math.pi * R ** 3
    assert abs(r["fields"]["nu"].sum() * H / n * Lx * Lz - (inside * vol).sum()) < 1e-10
    assert abs(r["scalars"]["volume_outside_gap_fraction"] - (1 - (inside * vol).sum() / vol.sum())) < 1e-12
    # centre counting would be wrong here (sanity: the test can fail)
    centre = np.histogram(y, bins=edges, weights=vol)[0] / (Lx * Lz * H / n)
    assert np.max(np.abs(centre - exact)) > 0.05


def test_kernel_weights_partition_and_quadrature():
    edges = np.linspace(0, 3, 7)
    y = np.array([0.1, 0.74, 1.5, 2.9])
    R = np.array([0.5, 0.3, 0.5, 0.5])
    W = slab_weights(edges, y, R)
    for i in range(y.size):
        for k in range(6):
            assert abs(W[k, i] - _cap_fraction_numeric(y[i], R[i], edges[k], edges[k + 1])) < 1e-12
    # segment weights: sphere kernel = average over the segment of the cap fraction (quadrature)
    y1, y2 = np.array([0.3, 1.2, 2.0, 1.0]), np.array([1.1, 0.45, 2.0 + 1e-9, 1.0 - 0.95])
    L = segment_weights(edges, y1, y2, 0.5)
    for c in range(y1.size):
        for k in range(6):
            num = quad(lambda s: _cap_fraction_numeric(y1[c] + s * (y2[c] - y1[c]), 0.5, edges[k], edges[k + 1]),
                       0, 1, limit=200, points=np.linspace(0, 1, 21)[1:-1])[0]
            assert abs(L[k, c] - num) < 1e-8, (c, k, L[k, c], num)
    Lp = segment_weights(edges, y1, y2, 0.5, "point")
    for c in range(y1.size):
        lo, hi = sorted((y1[c], y2[c]))
        for k in range(6):
            frac = max(0.0, min(hi, edges[k + 1]) - max(lo, edges[k])) / (hi - lo)
            assert abs(Lp[k, c] - frac) < 1e-6


@pytest.mark.parametrize("kernel", ["sphere", "point"])
def test_single_contact_spread_integrates_to_f_outer_l(tmp_path, kernel):
    H, Lx, Lz, n = 5.0, 3.0, 2.0, 10
    # two spheres at rest, overlapping along a tilted branch vector that crosses several slices
    x1 = np.array([1.0, 2.3, 1.0])
    l = np.array([0.3, 0.9, -0.2])
    l *= 0.98 / np.linalg.norm(l)
    x2 = x1 - l
    fmag = 2.5
    f = fmag * l / np.linalg.norm(l)  # repulsive force on 1 from 2
    a = atoms_array(np.array([x1[1], x2[1]]), x=np.array([x1[0], x2[0]]), z=np.array([x1[2], x2[2]]),
                    f=np.array([f, -f]), Lx=Lx, Lz=Lz)
    c = np.array([[1, 2, 1, 1, *l, *f]] * (2 if kernel == "point" else 1))  # listed twice: counted once
    write_run(tmp_path, [(0, a, c)], H, Lx, Lz)
    r = _analyse(tmp_path, H, n, kernel)
    assert r["duplicate_contacts_dropped"] == (1 if kernel == "point" else 0)
    Vs = Lx * Lz * H / n
    F = r["fields"]
    tot = {k: F[k].sum() * Vs for k in ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy")}
    assert abs(tot["sigma_yy"] - f[1] * l[1]) < 1e-10  # dump text keeps 12 digits
    assert abs(tot["sigma_xx"] - f[0] * l[0]) < 1e-10
    assert abs(tot["sigma_zz"] - f[2] * l[2]) < 1e-10
    assert abs(tot["sigma_xy"] + f[0] * l[1]) < 1e-10  # reported sigma_xy = -P_xy
    assert tot["sigma_yy"] > 0  # repulsion = compression positive
    touched = np.nonzero(np.abs(F["sigma_yy"]) > 1e-14)[0]
    assert touched.size >= 2  # really spread over several slices
    if kernel == "point":  # exactly the fraction of the segment in each slice
        edges = np.linspace(0, H, n + 1)
        lo, hi = x2[1], x1[1]
        frac = np.clip(np.minimum(hi, edges[1:]) - np.maximum(lo, edges[:-1]), 0, None) / (hi - lo)
        np.testing.assert_allclose(F["sigma_yy"] * Vs, f[1] * l[1] * frac, atol=1e-10)


def test_linear_shear_maxwellian_no_bias(tmp_path):
    H, Lx, Lz, n = 8.0, 10.0, 10.0, 8
    gamma = 1.0
    Tii = np.array([0.02, 0.01, 0.015])
    rng = np.random.default_rng(7)
    frames = []
    for ts in range(48):
        N = 2500
        y = rng.uniform(0.5, H - 0.5, N)
        v = rng.normal(size=(N, 3)) * np.sqrt(Tii)
        v[:, 0] += gamma * y
        frames.append((ts * 100, atoms_array(y, v=v, Lx=Lx, Lz=Lz, rng=rng), no_contacts()))
    write_run(tmp_path, frames, H, Lx, Lz, per_file=False)
    r = _analyse(tmp_path, H, n)
    F, E = r["fields"], r["errors"]
    inner = slice(1, n - 1)
    # u at the slice centres (density uniform there): the mass-weighted mean equals gamma * y
    zu = (F["u"][inner] - gamma * F["y"][inner]) / E["u"][inner]
    assert np.all(np.abs(zu) < 4.5), zu
    for k, T0 in zip(("T_xx", "T_yy", "T_zz"), Tii):
        z = (F[k] - T0) / E[k]
        assert np.all(np.abs(z) < 4.5), (k, F[k], E[k])
        assert np.mean(z ** 2) < 4.0  # errors not wildly underestimated
        assert np.all(E[k] < 0.05 * T0)  # and not uselessly large
    np.testing.assert_allclose(F["du_dy"][inner], gamma, atol=5 * E["du_dy"][inner].max())
    # the naive slice temperature is biased by (gamma * spread)^2 -- well outside the error bars
    S = r["mean_sums"][: n * 27].reshape(n, 27)
    naive_xx = S[:, 10] / S[:, 1] - (S[:, 4] / S[:, 1]) ** 2
    assert np.all((naive_xx - Tii[0])[inner] > 20 * E["T_xx"][inner])
    np.testing.assert_allclose(naive_xx[inner] - Tii[0], gamma ** 2 * (H / n) ** 2 / 12 + gamma ** 2 * 0.25 / 5,
                               rtol=0.15)  # slab spread + sphere-kernel spread (R^2/5)


def test_reblocking_ar1_error_matches_theory():
    rng = np.random.default_rng(3)
    n, phi = 2 ** 15, 0.9
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0]
    for i in range(1, n):
        x[i] = phi * x[i - 1] + math.sqrt(1 - phi ** 2) * e[i]
    r = reblock(x)
    se_true = math.sqrt((1 + phi) / (1 - phi) / n)  # unit variance AR(1)
    assert r.converged
    assert 0.75 < r.err / se_true < 1.3, (r.err, se_true)
    assert 0.6 < r.n_eff / (n * (1 - phi) / (1 + phi)) < 1.6
    # ratio estimator: mean(a)/mean(b) with correlated a, b -> compare with the delta method
    b = 2.0 + 0.3 * x
    a = 1.0 + 0.5 * np.roll(x, 1) + 0.2 * rng.normal(size=n)
    sb = StreamingBlocker(lambda m: np.array([m[0] / m[1]]))
    for ai, bi in zip(a, b):
        sb.push(np.array([ai, bi]))
    res = sb.result()
    lin = (a - a.mean() / b.mean() * b) / b.mean()  # linearised ratio
    se_lin = reblock(lin).err
    assert abs(res.value[0] - a.mean() / b.mean()) < 1e-12
    assert 0.8 < res.err[0] / se_lin < 1.25


def _valid_run(tmp_path, nframes=3):
    H, Lx, Lz = 4.0, 4.0, 4.0
    rng = np.random.default_rng(0)
    frames = [(100 * k, atoms_array(rng.uniform(0.5, 3.5, 30), v=rng.normal(size=(30, 3)), Lx=Lx, Lz=Lz, rng=rng),
               no_contacts()) for k in range(nframes)]
    return write_run(tmp_path, frames, H, Lx, Lz)


def test_truncated_gzip_names_file_and_frame(tmp_path):
    from granpost.__main__ import main

    rd = _valid_run(tmp_path / "run", nframes=1)
    # one file with 3 frames, cut inside the third
    H, Lx, Lz = 4.0, 4.0, 4.0
    rng = np.random.default_rng(1)
    frames = [(100 * k, atoms_array(rng.uniform(0.5, 3.5, 200), Lx=Lx, Lz=Lz, rng=rng), no_contacts()) for k in range(3)]
    write_run(rd, frames, H, Lx, Lz, per_file=False)
    for p in numbered_files(rd / "dump", "atoms.*"):
        if p.name != "atoms.0.gz":
            p.unlink()
    for p in numbered_files(rd / "dump", "contacts.*"):
        if p.name != "contacts.0.gz":
            p.unlink()
    path = rd / "dump" / "atoms.0.gz"
    raw = gzip.decompress(path.read_bytes())
    cut = raw[: int(len(raw) * 0.85)]
    path.write_bytes(gzip.compress(cut)[:-20])  # truncated stream (no gzip trailer)
    with pytest.raises(DumpFormatError) as ei:
        list(iter_dump(path))
    assert "atoms.0.gz" in str(ei.value) and "frame 2" in str(ei.value)
    out = tmp_path / "p.h5"
    assert main(["profile", str(rd), "-o", str(out), "--slices", "4", "--no-progress"]) == 2
    assert not out.exists() and not list(tmp_path.glob(".p.h5*"))
    # complete gzip stream but the last frame is short of rows
    path.write_bytes(gzip.compress(cut))
    with pytest.raises(DumpFormatError, match=r"atoms\.0\.gz: frame 2 \(timestep 200\).*truncated"):
        list(iter_dump(path))


def test_corrupt_value_and_missing_columns(tmp_path):
    rd = _valid_run(tmp_path / "a", nframes=2)
    p = numbered_files(rd / "dump", "atoms.*")[1]
    txt = gzip.decompress(p.read_bytes()).decode().splitlines()
    txt[12] = txt[12].replace(txt[12].split()[3], "0.5x3")
    p.write_bytes(gzip.compress(("\n".join(txt) + "\n").encode()))
    with pytest.raises(DumpFormatError, match=r"atoms\.100\.gz: frame 0 \(timestep 100\)"):
        profile_run(rd, n_slices=4)
    # a dump without velocities and forces: the error lists what is missing
    H, Lx, Lz = 4.0, 4.0, 4.0
    a = atoms_array(np.array([1.0, 2.0]), Lx=Lx, Lz=Lz)
    rd2 = write_run(tmp_path / "b", [(0, a, no_contacts())], H, Lx, Lz,
                    atom_columns=("id", "type", "x", "y", "z", "radius"))
    with pytest.raises(DumpFormatError) as ei:
        profile_run(rd2, n_slices=4)
    msg = str(ei.value)
    assert "missing columns" in msg and "'vx'" in msg and "'fz'" in msg and "atoms.0.gz" in msg


def test_contact_sign_convention_checked(tmp_path):
    H, Lx, Lz = 4.0, 4.0, 4.0
    a = atoms_array(np.array([2.4, 1.5]), x=np.array([1.0, 1.0]), z=np.array([1.0, 1.0]), Lx=Lx, Lz=Lz)
    c = np.array([[1, 2, 1, 1, 0.0, -0.9, 0.0, 0.0, -1.0, 0.0]])  # dx = x2 - x1: violates the contract
    rd = write_run(tmp_path, [(0, a, c)], H, Lx, Lz)
    with pytest.raises(DumpFormatError, match="x_id1 - x_id2"):
        profile_run(rd, n_slices=4)


def test_reader_matches_mdanalysis(tmp_path):
    import MDAnalysis as mda

    rd = _valid_run(tmp_path, nframes=3)
    files = numbered_files(rd / "dump", "atoms.*")
    u = mda.Universe(str(files[1]), format="LAMMPSDUMP", lammps_coordinate_convention="unscaled")
    fr = next(iter_dump(files[1]))
    order = np.argsort(fr.col("id"))
    # MDAnalysis shifts positions by the box lower corner (LAMMPS_NOTES.md)
    np.testing.assert_allclose(u.atoms.positions[:, 1] + fr.box[1, 0], fr.col("y")[order], atol=2e-6)
    np.testing.assert_allclose(u.atoms.velocities, fr.cols(["vx", "vy", "vz"])[order], atol=2e-6)


def test_haff_fit_recovers_exponent_and_rejects_steady():
    from granpost.profile import haff_fit

    rng = np.random.default_rng(5)
    t = np.linspace(0, 400, 800)
    T = 0.01 * (1 + t / 7.0) ** -2 * np.exp(0.03 * rng.normal(size=t.size))
    r = haff_fit(t, T)
    assert abs(r["haff_exponent"] - 2) < 0.1 and abs(r["haff_loglog_slope"] + 2) < 0.15
    steady = 0.01 * np.exp(0.03 * rng.normal(size=t.size))
    rs = haff_fit(t, steady)
    assert abs(rs["haff_loglog_slope"]) < 0.1 and not (abs(rs["haff_exponent"] - 2) < 0.5)


def test_cli_profile_and_compare_slot(tmp_path):
    from granpost.__main__ import main
    from theory.profiles import read_profile

    rd = _valid_run(tmp_path / "r", nframes=20)
    out = tmp_path / "p.h5"
    assert main(["profile", str(rd), "-o", str(out), "--slices", "4", "--no-progress"]) == 0
    p = read_profile(out)
    assert p.source == "dem" and p["nu"].shape == (4,) and "sigma_xy" in p.errors
    assert p.attrs["n_slices"] == 4 and p.attrs["kernel"] == "sphere"
    np.testing.assert_allclose(p.extra["slices"]["y_edges"], np.linspace(0, 4, 5))
    with pytest.raises(SystemExit) as ei:  # dispatched to granpost.compare.main
        main(["compare", "--help"])
    assert ei.value.code == 0


def test_hooke_recompute_rejects_scene_that_does_not_match_the_dump(tmp_path):
    H, Lx, Lz = 4.0, 4.0, 4.0
    y = np.array([2.45, 1.5])
    a = atoms_array(y, x=np.array([1.0, 1.0]), z=np.array([1.0, 1.0]), Lx=Lx, Lz=Lz)
    # overlap 0.05 with k_n = 2000 -> 100; the dump claims 10 (a run with another stiffness)
    a[0, 9:12], a[1, 9:12] = [0, 10.0, 0], [0, -10.0, 0]
    c = np.array([[1, 2, 1, 1, 0.0, 0.95, 0.0, 0.0, 10.0, 0.0]])
    contact = {"kn": 2000.0, "gamma_n": 5.0, "mass_flow": math.pi / 6, "mass_glued": 1.27}
    rd = write_run(tmp_path, [(0, a, c)], H, Lx, Lz, scene_extra={"contact": contact})
    with pytest.raises(DumpFormatError, match="do not match the run"):
        profile_run(rd, n_slices=4)
    # with the dump's own stiffness (k_n = 200, no dashpot) the recomputed force is the dumped one
    rd = write_run(tmp_path, [(0, a, c)], H, Lx, Lz, scene_extra={"contact": {**contact, "kn": 200.0, "gamma_n": 0.0}})
    p, an = profile_run(rd, n_slices=4)
    assert abs(p["sigma_yy"].sum() * (Lx * Lz * H / 4) - 10.0 * 0.95) < 1e-9
