"""granpost.replicas: replica-calibrated errors recover a known run-to-run scatter (synthetic, exact)."""
import numpy as np
import pytest

from granpost.replicas import combine_replicas, replica_factor
from theory.profiles import Profile, read_profile, write_profile


def _prof(rng, n, truth, e_block, scatter, extra_scalar=0.0):
    y = np.linspace(0.45, 17.55, n)
    f = {"y": y}
    err = {}
    for k in ("nu", "u", "T", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy"):
        f[k] = truth[k] + scatter * e_block * rng.standard_normal(n)
        err[k] = np.full(n, e_block)
    return Profile(source="dem", fields=f, errors=err, scalars={"T_mean": 0.01 + extra_scalar, "T_mean_err": 1e-4},
                   attrs={"N": 100}, provenance={"seed": int(rng.integers(1000))})


def _truth(n):
    y = np.linspace(0.45, 17.55, n)
    return {"nu": 0.5 + 0.01 * np.cos(y), "u": y / 18, "T": 0.003 + 0 * y, "sigma_xx": 0.02 + 0 * y,
            "sigma_yy": 0.02 + 0 * y, "sigma_zz": 0.02 + 0 * y, "sigma_xy": 0.006 + 0 * y}


@pytest.mark.parametrize("scatter", [1.0, 3.0])
def test_factor_recovers_the_true_scatter(scatter):
    # replicas scattering `scatter` times their block errors: F must come out near `scatter`
    rng = np.random.default_rng(7)
    n, R = 400, 3
    t = _truth(n)
    ps = [_prof(rng, n, t, 1e-3, scatter) for _ in range(R)]
    comb = combine_replicas(ps)
    F = comb.attrs["replica_F"]["u"]
    assert F == pytest.approx(scatter, rel=0.08)          # dof = 800: relative sd of F ~ 2.5 %
    assert comb.attrs["replica_dof"]["u"] == n * (R - 1)
    # the calibrated error of the mean covers the truth: chi2/n of (mean - truth) ~ 1
    z = (comb.fields["u"] - t["u"]) / comb.errors["u"]
    assert np.mean(z ** 2) == pytest.approx(1.0, abs=0.2)
    # block errors alone would have been too small by `scatter` when scatter > 1
    zb = (comb.fields["u"] - t["u"]) / (1e-3 / np.sqrt(R))
    assert np.mean(zb ** 2) == pytest.approx(scatter ** 2, rel=0.2)


def test_never_shrinks_block_errors_and_roundtrips(tmp_path):
    rng = np.random.default_rng(3)
    n = 20
    ps = [_prof(rng, n, _truth(n), 1e-3, 0.2, extra_scalar=0.001 * k) for k in range(2)]
    comb = combine_replicas(ps)
    assert comb.attrs["replica_F"]["nu"] < 0.6
    np.testing.assert_allclose(comb.errors["nu"], 1e-3 / np.sqrt(2))
    # scalars: replica standard error 0.0005 beats the block error 7e-5
    assert comb.scalars["T_mean"] == pytest.approx(0.0105)
    assert comb.scalars["T_mean_err"] == pytest.approx(0.0005)
    write_profile(tmp_path / "c.h5", comb)
    back = read_profile(tmp_path / "c.h5")
    assert back.attrs["replicas"] == 2
    assert back.attrs["replica_F"]["nu"] == pytest.approx(comb.attrs["replica_F"]["nu"])


def test_refuses_non_replicas():
    rng = np.random.default_rng(1)
    a = _prof(rng, 20, _truth(20), 1e-3, 1)
    b = _prof(rng, 21, _truth(21), 1e-3, 1)
    with pytest.raises(ValueError, match="different slices"):
        combine_replicas([a, b])
    with pytest.raises(ValueError, match="at least 2"):
        combine_replicas([a])
    with pytest.raises(ValueError, match="at least 2 replicas"):
        replica_factor(np.ones((1, 3)), np.ones((1, 3)))


def test_cli_combine(tmp_path):
    from granpost.__main__ import main

    rng = np.random.default_rng(5)
    paths = []
    for k in range(2):
        p = tmp_path / f"r{k}.h5"
        write_profile(p, _prof(rng, 20, _truth(20), 1e-3, 2.0))
        paths.append(str(p))
    assert main(["combine", *paths, "-o", str(tmp_path / "c.h5")]) == 0
    assert read_profile(tmp_path / "c.h5").attrs["replicas"] == 2
    assert main(["combine", paths[0], "-o", str(tmp_path / "d.h5")]) == 2
