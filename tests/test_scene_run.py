"""Real-LAMMPS tests of the Couette scene generator and runner (tiny scene, whole file well under 90 s).

Scene: psi = pi/3, e = 0.95, H = 8, box ~5.2 x 6, nu_bar = 0.35 (~190 flowing spheres), k_n = 1000 (k_n/sigma
~ 3e4 here; the stiffness floor is relaxed for speed, the physics is the same collisional Couette flow).
From rest the flow first forms an asymmetric state (dense, slow layer on the still wall, dilute hot layer under
the moving one, unequal wall shear stresses) that the runner does not call steady; it relaxes to the symmetric
state of the linear start after ~250 d/V at e = 0.95 (~700 d/V at e = 0.9): measured, ~8 s of LAMMPS CPU.
"""
from __future__ import annotations

import gzip
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lammps_inputs import deck, runner, scene

ROOT = Path(__file__).resolve().parents[1]

BASE = dict(e=0.95, psi=math.pi / 3, H=8.0, Lx=6.0, Lz=5.0, nu_bar=0.35, seed=3, kn=1000.0,
            t_max=600.0, t_production=20.0, steady_window=80.0, steady_tol=0.2, chunk_time=10.0,
            # the window test alone: the relaxation bound (the default) needs >= ~1500 d/V of history
            # (benchmarks/results/steady_equivalence.txt), far beyond this 600 d/V test scene; it has its own tests
            steady_relaxation="none")


def _case(**kw):
    p = dict(BASE)
    p.update(kw)
    return p


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Both initial states, made and run to steady state + production (timed)."""
    out = {}
    for init in ("rest", "linear"):
        d = tmp_path_factory.mktemp(f"run_{init}")
        scene.make_scene(_case(init=init), d)
        t0 = time.perf_counter()
        st = runner.run(d, log=lambda m: None)
        out[init] = {"dir": d, "state": st, "wall": time.perf_counter() - t0}
    return out


def test_bad_input_raises_before_any_lammps(tmp_path, monkeypatch):
    from lammps_inputs import engine

    # A tripwire, not a mock: every way of starting LAMMPS raises, which proves that invalid input is
    # rejected before any LAMMPS run starts (the requirement). Valid scenes run the real LAMMPS below.
    def no_lammps(*a, **k):
        raise AssertionError("LAMMPS was started for invalid input")

    monkeypatch.setattr(engine, "lammps", no_lammps)
    monkeypatch.setattr(engine, "version", no_lammps)
    monkeypatch.setattr(engine, "lmp_command", no_lammps)
    bad = [({"e": 1.5}, "'e'"), ({"e": 0.0}, "'e'"), ({"psi": 0.2}, "'psi'"), ({"psi": "pi/5"}, "'psi'"),
           ({"H": 1.0}, "'H'"), ({"N": 100}, "nu_bar"), ({"nu_bar": 0.7}, "'nu_bar'"),
           ({"wall": "smooth"}, "'wall'"), ({"init": "hot"}, "'init'"), ({"kn": -1.0}, "'kn'"),
           ({"nc": 5}, "'nc'"), ({"t_production": 5000.0}, "'t_production'"), ({"steady_window": 1e4}, "'steady_window'"),
           ({"fr_tol": 0.9}, "'fr_tol'"), ({"seed": 1.5}, "'seed'"), ({"threads": 0}, "'threads'"),
           ({"e": True}, "'e'"), ({"bogus": 1}, "bogus")]
    for kw, name in bad:
        out = tmp_path / f"bad{len(list(tmp_path.iterdir()))}"
        with pytest.raises(ValueError) as ei:
            scene.make_scene(_case(**kw), out)
        assert name in str(ei.value), (kw, str(ei.value))
        assert not out.exists(), f"{kw}: run directory created for invalid input"
    # the CLI reports it with exit code 2, before anything is written
    pj = tmp_path / "bad.json"
    pj.write_text(json.dumps(_case(e=2.0)))
    r = subprocess.run([sys.executable, "-m", "lammps_inputs", "scene", "--params", str(pj), "-o",
                        str(tmp_path / "cli")], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "'e'" in r.stderr and not (tmp_path / "cli").exists()


def test_scene_files(runs):
    d = runs["linear"]["dir"]
    sc = json.loads((d / "scene.json").read_text())
    for k in ("box", "N", "n_glued_bottom", "n_glued_top", "psi", "nu_bar", "nu_bar_definition", "kn", "gamma_n",
              "t_c", "dt", "seed", "lammps_version", "stiffness", "geometry", "masses"):
        assert k in sc, k
    assert sc["N"] > 100 and sc["n_glued_bottom"] == sc["n_glued_top"] > 0
    assert abs(sc["dt"] - sc["t_c"] / 50) < 1e-12
    assert "read_data data.couette" in (d / "in.couette").read_text()
    n_atoms = int((d / "data.couette").read_text().split("\n")[2].split()[0])
    assert n_atoms == sc["N"] + sc["n_glued_bottom"] + sc["n_glued_top"]


def test_both_initial_states_reach_the_same_steady_state(runs):
    T = {}
    for init, r in runs.items():
        st = r["state"]
        assert st["status"] == "steady", (init, st.get("reason"), st.get("last_criterion"))
        # CPU (not wall) time: the machine may be shared; LAMMPS child-process CPU from run.json
        assert st["cpu_seconds"] < 60.0, f"{init}: {st['cpu_seconds']:.1f} s CPU to steady state + production"
        pv = st["production_values"]
        T[init] = (pv["T_mean"], pv["T_mean_err"])
        assert pv["T_mean"] > 0
    (a, ea), (b, eb) = T["rest"], T["linear"]
    assert abs(a - b) <= 3.0 * math.hypot(ea, eb) + 0.05 * max(a, b), T


def test_wall_forces_balance(runs):
    """Over the certified steady stretch (the last steady window through the production) both walls carry the
    same shear and normal stress, resolved to better than 35 % (block errors)."""
    from lammps_inputs import steady

    for init, r in runs.items():
        ts = np.genfromtxt(r["dir"] / "timeseries.csv", delimiter=",", names=True)
        sel = ts["t"] >= r["state"]["steady_window"][0]
        for q in ("tau", "sigma"):
            (top, et), (bot, eb) = (steady.mean_err(ts[f"{q}_{w}"][sel], 8) for w in ("top", "bottom"))
            err = math.hypot(et, eb)
            assert top > 0 and bot > 0, (init, q, top, bot)     # compression and shear from the moving wall
            assert abs(top - bot) <= 3.0 * err, (init, q, top, bot, err)
            assert err < 0.35 * abs(top + bot) / 2, (init, q, "forces not resolved", top, bot, err)
        # equal and opposite forces on the two walls (per area): bottom (fx, fy) ~ -top (fx, fy)
        for c in ("fx", "fy"):
            s = ts[f"bot_{c}"][sel] + ts[f"top_{c}"][sel]
            m = np.abs(ts[f"top_{c}"][sel]).mean()
            assert abs(s.mean()) < 0.35 * m, (init, c, s.mean(), m)


def _read_frames(path, kind):
    with gzip.open(path, "rt") as fh:
        lines = fh.read().splitlines()
    step = int(lines[1])
    head = lines[8].split()
    assert head[:2] == (["ITEM:", "ATOMS"] if kind == "atoms" else ["ITEM:", "ENTRIES"])
    cols = head[2:]
    box = np.array([[float(v) for v in lines[5 + i].split()[:2]] for i in range(3)])
    data = np.array([ln.split() for ln in lines[9:]], dtype=float).reshape(-1, len(cols))
    return step, cols, box, data


def test_dumps_have_contract_columns_and_sign_convention(runs):
    d = runs["linear"]["dir"]
    st = runs["linear"]["state"]
    sc = json.loads((d / "scene.json").read_text())
    atoms = sorted(d.glob("dump/atoms.*.gz"), key=lambda p: int(p.name.split(".")[1]))
    conts = sorted(d.glob("dump/contacts.*.gz"), key=lambda p: int(p.name.split(".")[1]))
    steps_a = [int(p.name.split(".")[1]) for p in atoms]
    steps_c = [int(p.name.split(".")[1]) for p in conts]
    assert steps_a == steps_c and len(steps_a) >= 10
    p0 = st["production"]["step0"]
    assert min(steps_a) > p0 and max(steps_a) <= st["step"]       # production window only
    assert len(set(np.diff(steps_a))) == 1 and steps_a[1] - steps_a[0] == st["production"]["dump_every"] > 1
    H = sc["H"]
    n_contacts = n_loaded = 0
    for pa, pc in zip(atoms[:20], conts[:20]):
        sa, ca, box, A = _read_frames(pa, "atoms")
        sc_, cc, _, C = _read_frames(pc, "contacts")
        assert tuple(ca) == deck.ATOM_COLUMNS and tuple(cc) == deck.CONTACT_COLUMNS and sa == sc_
        assert len(A) == sc["atoms"]["n_atoms"]
        n_contacts += len(C)
        if len(C) == 0:
            continue
        ids = A[:, 0].astype(int)
        idx = np.empty(ids.max() + 1, dtype=int)
        idx[ids] = np.arange(len(ids))
        i1, i2 = idx[C[:, 0].astype(int)], idx[C[:, 1].astype(int)]
        assert np.array_equal(A[i1, 1], C[:, 2]) and np.array_equal(A[i2, 1], C[:, 3])
        assert not np.any((C[:, 2] > 1) & (C[:, 3] > 1)), "glued-glued pairs must be excluded"
        # dx = x_id1 - x_id2 (minimum image in x and z)
        L = box[:, 1] - box[:, 0]
        dx = A[i1, 2:5] - A[i2, 2:5]
        for k in (0, 2):
            dx[:, k] -= L[k] * np.round(dx[:, k] / L[k])
        assert np.allclose(dx, C[:, 4:7], atol=1e-6), "contact dx is not x_id1 - x_id2"
        assert np.all(np.linalg.norm(C[:, 4:7], axis=1) < 1.0 + 1e-9)     # touching pairs only
        # f = force on id1 from id2: the contact sums reproduce every atom's total force (atoms away from the
        # flat walls, where no wall force acts).  Not to round-off: compute pair/local re-evaluates the dashpot
        # with the end-of-step velocities, the dynamics used the half-step ones (measured: ~0.2 % apart);
        # the opposite sign convention would be off by 200 %.
        F = np.zeros((len(A), 3))
        np.add.at(F, i1, C[:, 7:10])
        np.add.at(F, i2, -C[:, 7:10])
        y = A[:, 3]
        away = (y > -0.5 + 1e-3) & (y < H + 0.5 - 1e-3)
        scale = np.abs(A[:, 9:12]).max()
        G = np.zeros(len(A))                   # sum of the contact-force magnitudes on each atom
        fn = np.linalg.norm(C[:, 7:10], axis=1)
        np.add.at(G, i1, fn)
        np.add.at(G, i2, fn)
        f_at = A[away, 9:12]
        err = np.linalg.norm(F[away] - f_at, axis=1)
        assert np.all(err <= 0.03 * G[away] + 1e-6 * scale), "contact force is not the force on id1"
        loaded = np.linalg.norm(f_at, axis=1) > 0.1 * scale
        n_loaded += int(loaded.sum())
        assert np.all(err[loaded] <= 0.05 * np.linalg.norm(f_at[loaded], axis=1))
        # frictionless: the contact force is along the branch vector (it may be slightly attractive at the end
        # of a contact: linear dashpot without limit_damping, which would change the restitution)
        cross = np.linalg.norm(np.cross(C[:, 7:10], C[:, 4:7]), axis=1)
        assert np.all(cross <= 1e-6 * np.linalg.norm(C[:, 7:10], axis=1) + 1e-9)
    assert n_contacts >= 50 and n_loaded >= 20, (n_contacts, n_loaded)


def test_kill_and_resume_gives_the_same_result(runs, tmp_path):
    ref = runs["linear"]["dir"]
    d = tmp_path / "killed"
    scene.make_scene(_case(init="linear"), d)
    assert (d / "data.couette").read_bytes() == (ref / "data.couette").read_bytes()
    cmd = [sys.executable, "-m", "lammps_inputs", "run", str(d)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        t0 = time.time()
        while time.time() - t0 < 60:          # kill it in the middle of a chunk after a few checkpoints
            if (d / "restart" / "rst.3").exists() and (d / "chunks" / "log.5.lammps").exists():
                break
            time.sleep(0.05)
        assert proc.poll() is None, "run finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    st_mid = json.loads((d / "run.json").read_text())
    assert st_mid["status"] == "running" and not st_mid["finished"]
    st = runner.run(d, log=lambda m: None)
    ref_st = runs["linear"]["state"]
    assert st["status"] == ref_st["status"] and st["step"] == ref_st["step"]
    assert st["production"]["step0"] == ref_st["production"]["step0"]
    assert (d / "timeseries.csv").read_bytes() == (ref / "timeseries.csv").read_bytes()
    assert st["production_values"] == ref_st["production_values"]
    # a rerun of a finished run does nothing
    before = (d / "run.json").stat().st_mtime_ns
    msgs = []
    runner.run(d, log=msgs.append)
    assert (d / "run.json").stat().st_mtime_ns == before and "nothing to do" in msgs[-1]


@pytest.mark.lammps
def test_series_cache_reads_each_chunk_file_once(runs):
    """The runner keeps the chunks it has read (load_series cache: each chunk's quantities, and the joined series):
    the same series as a fresh read, each file read once, a rewritten file read again. (The kill-and-resume test above checks the cached run's
    timeseries.csv byte for byte against a resumed one.)"""
    d = runs["linear"]["dir"]
    sc = json.loads((d / "scene.json").read_text())
    n = len(runs["linear"]["state"]["chunks"])
    cache = {}
    files = lambda: sum(isinstance(k, tuple) for k in cache)  # noqa: E731  (the joined series is under "series")
    a = runner.load_series(d, n, sc, cache=cache)
    assert files() == n
    b = runner.load_series(d, n, sc)
    for k, v in b.items():
        if isinstance(v, np.ndarray):
            np.testing.assert_array_equal(a[k], v)
    runner.load_series(d, n, sc, cache=cache)
    assert files() == n
    f = d / "chunks" / "data.0.npz"
    os.utime(f, ns=(f.stat().st_atime_ns, f.stat().st_mtime_ns + 1000))
    runner.load_series(d, n, sc, cache=cache)
    assert files() == n + 1


def test_lammps_failure_raises_with_log_path(tmp_path):
    d = tmp_path / "broken"
    scene.make_scene(_case(init="linear", t_max=20.0, t_production=5.0, steady_window=5.0), d)
    text = (d / "in.couette").read_text().replace("fix             integrate flow nve/sphere",
                                                   "fix             integrate flow no_such_style")
    (d / "in.couette").write_text(text)
    with pytest.raises(runner.LammpsError) as ei:
        runner.run(d, log=lambda m: None)
    assert "log.0.lammps" in str(ei.value) and (d / "chunks" / "log.0.lammps").exists()


def _synthetic(n=3100, ns=10, seed=0, tau_top=1.0, T_drift=0.0, asym=0.0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.1
    T = 0.01 * (1 + T_drift * t / t[-1]) * (1 + 0.02 * rng.standard_normal(n))
    tb = 0.003 * (1 + 0.3 * rng.standard_normal(n))
    tt = 0.003 * tau_top * (1 + 0.3 * rng.standard_normal(n))
    sb = 0.01 * (1 + 0.3 * rng.standard_normal(n))
    st = 0.01 * (1 + 0.3 * rng.standard_normal(n))
    y = np.linspace(0.0, 1.0, ns)
    nu_prof = 0.4 + asym * (y - 0.5)
    counts = rng.poisson(np.tile(nu_prof * 100, (n, 1))).astype(float)
    ux = np.tile(y, (n, 1)) + 0.02 * rng.standard_normal((n, ns))
    return t, T, tb, tt, sb, st, counts, ux


def test_steady_criterion_on_synthetic_series():
    """Windows of 150 d/V against a production of 30 (W/P = 5): a stationary series passes; a T drift of 30 % over
    the series (2.9 production errors per production) fails the drift test; imbalance and asymmetry their criteria."""
    from lammps_inputs import steady

    kw = dict(H=9.0, slice_y=np.arange(10.0), slice_volume=100 * math.pi / 6 / 0.4, window=150.0, production=30.0,
              tol=0.1, relaxation=None)      # 310 d/V of history: too short for the relaxation bound (tested below)
    ok = steady.evaluate(*_synthetic(), **kw)
    assert ok["steady"], ok["failing"]
    assert ok["values"]["drift_windows"][0][1] < ok["values"]["drift_windows"][1][0]      # non-overlapping
    imb = steady.evaluate(*_synthetic(tau_top=1.3), **kw)
    assert not imb["steady"] and "tau_balance" in imb["failing"]
    drift = steady.evaluate(*_synthetic(T_drift=0.3), **kw)
    assert not drift["steady"] and "drift" in drift["failing"] and drift["values"]["drift"]["T_mean"][-1] > 1
    assert max(max(r) for k, r in drift["values"]["drift"].items() if k != "T_mean") < 1
    asy = steady.evaluate(*_synthetic(asym=0.2), **kw)
    assert not asy["steady"] and "symmetry" in asy["failing"]
    # the Haff-cooling detector: tests/test_haff.py (synthetic series and real LAMMPS runs at e = 0.2)


def test_compaction_fails_the_drift_test():
    """A linear compaction of the central half (1e-4 per d/V) under noise is recovered within its error and fails
    the drift test; the same series without it passes; a series shorter than the two windows is not steady."""
    from lammps_inputs import steady

    def series(rate, seed):
        rng = np.random.default_rng(seed)
        t = np.arange(0, 250, 0.5)
        ns = 20
        frac = 0.5 + rate * t
        C = np.empty((len(t), ns))
        C[:, 5:15] = frac[:, None] * 2000 / 10
        C[:, :5] = (1 - frac)[:, None] * 2000 / 10
        C[:, 15:] = (1 - frac)[:, None] * 2000 / 10
        C += rng.normal(0, 2.0, C.shape)
        U = np.tile(np.linspace(0.05, 0.95, ns), (len(t), 1)) + 0.01 * rng.standard_normal(C.shape)
        T = 0.002 + 1e-5 * rng.standard_normal(len(t))
        tau = 0.01 + 1e-4 * rng.standard_normal(len(t))
        return steady.evaluate(t, T, tau, tau, 2 * tau, 2 * tau, C, U, H=18.0, slice_y=np.linspace(0.45, 17.55, ns),
                               slice_volume=0.9 * 200, window=100.0, production=25.0, relaxation=None)

    ev = series(1e-4, 4)
    v = ev["values"]
    assert v["compaction_window"] == pytest.approx(199.5)
    assert abs(v["compaction_rate"] - 1e-4) < 3 * v["compaction_rate_err"]
    assert v["compaction_z"] > 5 and min(v["drift"]["core_fraction"]) > 1 and "drift" in ev["failing"]
    ev0 = series(0.0, 5)
    assert max(ev0["values"]["drift"]["core_fraction"]) < 1
    short = steady.evaluate(np.arange(0, 150, 0.5), *(np.full(300, 0.002),) * 5, np.ones((300, 20)),
                            np.ones((300, 20)) * 0.5, H=18.0, slice_y=np.linspace(0.45, 17.55, 20),
                            slice_volume=180.0, window=100.0, production=25.0)
    assert not short["steady"] and "drift" in short["failing"]


def test_drift_equivalence_pass_rates_on_ar1_series():
    """The equivalence test on AR(1) noise of known drift (benchmarks/steady_equivalence.py): at W = 4 P a
    stationary column passes 2 windows in >= 85 % of trials (theory 0.96); a drift biasing the production by 2
    of its errors passes in <= 3 % (theory 1e-4); at W = 2 P the stationary pass rate falls (theory 0.35)."""
    from benchmarks.steady_equivalence import pass_rate

    kw = dict(trials=60, tau=2.0, production=50.0, cols=1)
    assert pass_rate(4.0, 0.0, **kw) >= 0.85
    assert pass_rate(4.0, 2.0, **kw) <= 0.03
    assert pass_rate(2.0, 0.0, **kw) <= 0.6



def test_relaxation_bound_sees_a_slow_approach_the_windows_miss():
    """q = A0 exp(-t/600) + AR(1) noise (tau_int 2 d/V), A0 = 10 production errors (P = 50): at t_end = 700 the
    remaining bias of a production is 3.0 err_P; the two-window test (W = 250) sees per-window drifts below 1 err_P
    and passes, the relaxation bound fails it (2.0-4.6 over 8 seeds); the bound passes the noise alone; at t_end =
    3000 (bias 0.07 err_P) it is lower than at 700 (but still above 1 in 4 of 8 seeds: the slower modes the fit
    cannot exclude, benchmarks/results/steady_equivalence.txt); the point variant is never stricter."""
    from benchmarks.steady_equivalence import ar1
    from lammps_inputs import steady

    rng = np.random.default_rng(11)
    t = np.arange(1, 3001) * 1.0
    noise = ar1(rng, len(t), 1.0, 2.0, 1)[:, 0]
    errP = math.sqrt(2 * 2.0 / 50.0)
    q = noise + 10 * errP * np.exp(-t / 600.0)
    m = t <= 700
    assert steady.drift_equivalence(t[m], {"q": q[m]}, window=250.0, production=50.0)["ok"]
    early = steady.relaxation_bound(t[m], q[m], production=50.0, tau_min=250.0)
    assert early["ratio"] > 2 and early["err_P"] == pytest.approx(errP, rel=0.3)
    late = steady.relaxation_bound(t, q, production=50.0, tau_min=250.0)
    flat = steady.relaxation_bound(t, noise, production=50.0, tau_min=250.0)
    assert late["ratio"] < early["ratio"] / 2 and flat["ratio"] <= 1
    assert all(r["ratio_point"] <= r["ratio"] for r in (early, late, flat))
    assert steady.relaxation_bound(t[:200], q[:200], production=50.0, tau_min=250.0)["ratio"] == float("inf")
    with pytest.raises(ValueError, match="relaxation"):
        steady.evaluate(*_synthetic(), H=9.0, slice_y=np.arange(10.0), slice_volume=100.0, window=150.0,
                        production=30.0, relaxation="strict")


def test_slice_temperature_has_no_shear_variance():
    """Spheres in a slice of width 1 with v_x = u + b (y - c) + thermal noise: the runner's slice T recovers the
    thermal T; the plain <v^2> - <v>^2 adds b^2 var_y (1/12 for a uniform slice)."""
    rng = np.random.default_rng(1)
    T0, b, n, frames = 1e-3, 0.2, 150, 400
    y = rng.uniform(0, 1, (frames, n))
    v = np.sqrt(T0) * rng.standard_normal((frames, n, 3))
    v[..., 0] += 0.5 + b * (y - 0.5)
    sl = {"count": np.full((frames, 1), float(n)), "y": y.mean(1)[:, None], "yy": (y * y).mean(1)[:, None],
          "v2": (v * v).sum(-1).mean(1)[:, None]}
    for i, a in enumerate("xyz"):
        sl["v" + a] = v[..., i].mean(1)[:, None]
        sl["yv" + a] = (y * v[..., i]).mean(1)[:, None]
    T = runner.slice_temperature(sl)
    naive = (sl["v2"] - sl["vx"] ** 2 - sl["vy"] ** 2 - sl["vz"] ** 2) / 3
    assert T.mean() == pytest.approx(T0, rel=0.01)
    assert naive.mean() - T0 == pytest.approx(b * b / 12 / 3, rel=0.1)


def test_stiffness_check_flags_the_measured_profile():
    prof = {"y": np.arange(3.0), "nu": np.array([0.3, 0.6, 0.3]), "T": np.array([1e-3, 1e-4, 1e-3])}
    pv = {"sigma_bottom": 0.01, "sigma_top": 0.012}
    ok = runner.stiffness_check(prof, pv, None, 2e5, 0.01, 1e5)
    assert ok["ok"] and ok["max_1_minus_fr_y"] == 1.0 and ok["min_kn_over_sigma"] == pytest.approx(2e5 / 0.012)
    soft = runner.stiffness_check(prof, pv, None, 500.0, 0.01, 1e5)
    assert not soft["ok"] and len(soft["flags"]) == 2 and soft["max_1_minus_fr"] > 0.01


def test_steady_relaxation_is_a_criterion_key_and_old_runs_kept_the_window_test(tmp_path):
    """A finished steady run recorded before ``steady_relaxation`` existed (no key in its control) tested without
    the relaxation bound: a run control asking for 'none' changes nothing; 'upper' re-evaluates it (the transient
    is reopened); an unknown value is refused naming the key."""
    from lammps_inputs import runcontrol

    old = {"t_max": 1200.0, "t_production": 50.0, "steady_window": 250.0, "steady_tol": 0.1, "dump_every": None}

    def finished():
        (tmp_path / "dump").mkdir(exist_ok=True)
        (tmp_path / "dump" / "atoms.100.gz").write_text("x")
        for f in ("timeseries.csv", "production_profile.csv"):
            (tmp_path / f).write_text("x")
        return {"finished": True, "status": "steady", "status_transient": "steady", "phase": "production", "step": 1000,
                "production": {"step0": 100}, "control": dict(old)}

    logs = []
    st = runcontrol.reconcile(finished(), dict(old, steady_relaxation="none"), tmp_path, 1.0, log=logs.append)
    assert st["finished"] and not logs, logs
    st = runcontrol.reconcile(finished(), dict(old, steady_relaxation="upper"), tmp_path, 1.0, log=logs.append)
    assert not st["finished"] and st["phase"] == "transient" and any("reopened" in m for m in logs), logs
    with pytest.raises(ValueError, match="steady_relaxation"):
        runcontrol.validate_control(dict(old, steady_relaxation="strict"))
