"""Real-LAMMPS tests of the continuation start (scene init = "state": another run's final state at a new e).

Scene (as tests/test_scene_run.py): psi = pi/3, H = 8, box ~5.2 x 6, nu_bar = 0.35 (~190 flowing spheres),
k_n = 1000, t_c/50; the source is a linear start at e = 0.9 run to t = 250 d/V (sheared, collisional, steady
after ~100 d/V), chunks of 10 d/V.  Checked here:

* a continuation at a new e (0.8) starts from the source's final state exactly: the new data.couette, read by
  LAMMPS itself, holds every atom's position (wrapped into the box) and velocity of the source's restart, the
  geometry is the source's, k_n the source's, and it runs;
* a continuation at the SAME e from chunk K follows the source's own next chunk sample by sample at first (the
  same state, forces and dashpots: only the atom order in memory differs, roundoff that chaos amplifies later),
  and continues it statistically: T_mean over its first 50 d/V agrees with the source's 50 d/V before and after
  the restart within 3 combined block errors;
* every parameter that defines the geometry is refused with a ValueError naming it, before any LAMMPS starts.

About 10 s of LAMMPS CPU in all.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lammps_inputs import engine, runner, scene
from lammps_inputs.steady import mean_err

SOURCE = dict(e=0.9, psi=math.pi / 3, H=8.0, Lx=6.0, Lz=5.0, nu_bar=0.35, seed=3, kn=1000.0, init="linear",
              t_max=250.0, t_production=5.0, steady_window=50.0, steady_check=False, chunk_time=10.0,
              production_samples=2, steady_relaxation="none")
CONT = {k: v for k, v in SOURCE.items() if k not in ("kn", "init", "t_max")}


def _series(d):
    sc = json.loads((d / "scene.json").read_text())
    st = json.loads((d / "state.json").read_text())
    return sc, runner.load_series(d, len(st["chunks"]), sc)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    d = tmp_path_factory.mktemp("source")
    scene.make_scene(SOURCE, d)
    runner.run(d, log=lambda m: None)
    return d


def _data_atoms(d):
    """Atoms of a scene's data.couette as LAMMPS reads them (id-sorted x, v, omega, type)."""
    lmp = engine.lammps()
    try:
        for c in ("units lj", "atom_style sphere", "boundary p f p", "atom_modify map array",
                  f'read_data "{d / "data.couette"}"'):
            lmp.command(c)
        o = np.argsort(np.asarray(lmp.numpy.extract_atom("id")))
        return {k: np.array(lmp.numpy.extract_atom(k))[o] for k in ("id", "type", "x", "v", "omega")}
    finally:
        lmp.close()


def test_new_e_starts_from_the_source_state_and_runs(source, tmp_path):
    st = json.loads((source / "state.json").read_text())
    k_last = max(c["k"] for c in st["chunks"])
    d = tmp_path / "cont"
    sc = scene.make_scene(dict(CONT, e=0.8, init="state", state_from=str(source), t_max=30.0, steady_window=20.0), d)
    src_sc = json.loads((source / "scene.json").read_text())
    ss = sc["state_source"]
    assert ss["chunk"] == k_last and ss["e"] == 0.9 and ss["path"] == str(source.resolve())
    assert ss["time"] == pytest.approx(sum(c["steps"] for c in st["chunks"]) * src_sc["dt"], rel=1e-12)
    assert sc["kn"] == src_sc["kn"] and sc["stiffness"]["source"].startswith("state source")
    assert sc["dt"] != src_sc["dt"]                          # t_c of the new e
    for k in ("N", "n_glued_bottom", "n_glued_top", "box", "nu_bar", "atoms"):
        assert sc[k] == src_sc[k], k
    rst = scene.read_restart_atoms(source / "restart" / f"rst.{k_last}")
    new = _data_atoms(d)
    assert np.array_equal(new["id"], rst["id"]) and np.array_equal(new["type"], rst["type"])
    L = np.array([sc["Lx"], 1.0, sc["Lz"]])
    dx = new["x"] - rst["x"]
    dx -= np.round(dx / L) * L * np.array([1, 0, 1])         # periodic images along x and z
    assert np.abs(dx).max() < 1e-12
    assert np.abs(new["v"] - rst["v"]).max() == 0.0
    top = rst["type"] == 3
    # the top glued spheres were carried by the source's wall motion (V t modulo Lx), not reset to the lattice
    src_top0 = _data_atoms(source)["x"][top]
    shift = np.mod(new["x"][top, 0] - src_top0[:, 0], sc["Lx"])
    assert np.allclose(shift, np.mod(ss["time"], sc["Lx"]), atol=1e-6)
    out = runner.run(d, log=lambda m: None)
    assert out["finished"] and out["step"] > 0


def test_same_e_continues_the_source(source, tmp_path):
    k = 19                                                    # end of chunk 19: t = 200 of the source's 250
    d = tmp_path / "same"
    sc = scene.make_scene(dict(CONT, e=0.9, kn=1000.0, init="state", state_from=str(source), state_chunk=k,
                               t_max=60.0), d)
    runner.run(d, log=lambda m: None)
    src_sc, S = _series(source)
    _, C = _series(d)
    t0 = sc["state_source"]["time"]
    assert t0 == pytest.approx(200.0, abs=sc["deck"]["chunk_time"])
    # sample by sample at first: the first 10 samples (2 d/V) of the continuation are the source's next ones
    i0 = int(np.searchsorted(S["t"], t0 + 1e-9))
    n = 10
    assert np.allclose(C["t"][:n] + t0, S["t"][i0:i0 + n], rtol=1e-12)
    assert np.allclose(C["T_mean"][:n], S["T_mean"][i0:i0 + n], rtol=1e-6)
    # statistically: T_mean over its first 50 d/V against the source's 50 d/V before and after t0
    m_c, e_c = mean_err(C["T_mean"][C["t"] <= 50.0], 5)
    for lo, hi in ((t0 - 50.0, t0), (t0, t0 + 50.0)):
        w = (S["t"] > lo) & (S["t"] <= hi)
        m_s, e_s = mean_err(S["T_mean"][w], 5)
        assert abs(m_c - m_s) < 3.0 * math.hypot(e_c, e_s), (lo, hi, m_c, e_c, m_s, e_s)


@pytest.mark.parametrize("key, value", [("H", 9.0), ("Lx", 8.0), ("psi", math.pi / 4), ("wall", "disordered"),
                                        ("seed", 4), ("nu_bar", 0.3)])
def test_geometry_mismatch_is_refused_before_lammps(source, tmp_path, monkeypatch, key, value):
    # not a mock of LAMMPS: a tripwire. The claim under test is that a mismatched continuation is refused before
    # anything is written or run, so starting LAMMPS at all (engine.lammps) must fail the test
    def no_lammps(*a, **k):
        raise AssertionError("LAMMPS was started for a refused continuation")

    monkeypatch.setattr(engine, "lammps", no_lammps)
    with pytest.raises(ValueError, match=f"parameter '{key}'"):
        scene.make_scene(dict(CONT, init="state", state_from=str(source), **{key: value}), tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_state_parameters_are_validated(source, tmp_path):
    with pytest.raises(ValueError, match="parameter 'state_from' = None is required with init = 'state'"):
        scene.make_scene(dict(CONT, init="state"), tmp_path / "a")
    with pytest.raises(ValueError, match="parameter 'state_from' .* only allowed with init = 'state'"):
        scene.make_scene(dict(CONT, init="linear", state_from=str(source)), tmp_path / "b")
    with pytest.raises(ValueError, match="parameter 'state_chunk' = 999: .* no completed chunk 999"):
        scene.make_scene(dict(CONT, init="state", state_from=str(source), state_chunk=999), tmp_path / "c")
    with pytest.raises(ValueError, match="parameter 'state_from' = .*no scene.json"):
        scene.make_scene(dict(CONT, init="state", state_from=str(tmp_path)), tmp_path / "d")
    with pytest.raises(ValueError, match="parameter 'init' = 'restart' is not allowed"):
        scene.make_scene(dict(CONT, init="restart"), tmp_path / "e")
    before = (source / "scene.json").read_bytes()
    with pytest.raises(ValueError, match="parameter 'state_from' = .* is the new scene's own folder"):
        scene.make_scene(dict(CONT, init="state", state_from=str(source)), source)
    assert (source / "scene.json").read_bytes() == before
