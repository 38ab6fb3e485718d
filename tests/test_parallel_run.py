"""The runner with MPI ranks and OpenMP threads: the tiny scene run 1x1, 2x1 (ranks x threads) and 1x2.

Each run must (a) really use its ranks/threads (LAMMPS log of every chunk: processor grid, OpenMP threads,
the /omp pair style; every chunk after the first resumed from a restart written by the same layout),
(b) reproduce the serial trajectory while round-off has not yet grown -- this fails at once if a force across
a subdomain or thread boundary is lost or counted twice, (c) give the same production means (T_mean, wall
stresses) within errors, and (d) with 2 ranks, dump every atom and every contact exactly once (the contacts
are the touching pairs of the atom dump).

Measured (this scene, LAMMPS 2025.7.22 wheel): the time series, printed to 8 digits, stay identical to the
serial ones up to t ~ 90 d/V with 2 ranks and t ~ 47 d/V with 2 threads, then diverge as chaotic trajectories
do. So in this short protocol (c) is a real statistical comparison for 2 threads only; with 2 ranks the
production window is still on the serial trajectory. (Longer runs to steady state, 60 d/V production each:
T_mean 0.02611 +- 0.0003 (1x1), 0.02647 +- 0.0004 (2x1), 0.02581 +- 0.0009 (1x2).)

Protocol: linear start (T_mean within ~10 % of its steady value ~0.026 by t ~ 40), fixed-length transient of
40 d/V (steady_check false), production 40 d/V; chunks of 15 d/V, so every run goes through several restarts.
"""
from __future__ import annotations

import gzip
import json
import math
import os
import re
import shutil

import numpy as np
import pytest

from lammps_inputs import runner, scene, steady

PARAMS = dict(e=0.95, psi=math.pi / 3, H=8.0, Lx=6.0, Lz=5.0, nu_bar=0.35, seed=3, kn=1000.0, init="linear",
              t_max=80.0, t_production=40.0, steady_window=30.0, steady_tol=0.2, chunk_time=15.0,
              steady_check=False, dump_every=4000)
LAYOUTS = ((1, 1), (2, 1), (1, 2))          # (ranks, threads)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("par_scene")
    scene.make_scene(PARAMS, base)
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        # OpenMP threads wait passively at barriers (results unchanged). Measured on a 2-core machine whose cores
        # were busy with other jobs: with the default spin-waiting, 2 threads ran 6-25x slower than 1 (a spinning
        # thread holds the core its partner needs); passive waiting, 2-4x slower. Left to the user if set.
        if "OMP_WAIT_POLICY" not in os.environ:
            mp.setenv("OMP_WAIT_POLICY", "passive")
        for r, t in LAYOUTS:
            d = tmp_path_factory.mktemp(f"par_{r}x{t}")
            for f in ("scene.json", "in.couette", "data.couette"):
                shutil.copy(base / f, d / f)
            out[(r, t)] = {"dir": d, "state": runner.run(d, ranks=r, threads=t, log=lambda m: None)}
    return out


def test_runs_use_their_ranks_and_threads(runs):
    n_chunks = len(runs[(1, 1)]["state"]["chunks"])
    assert n_chunks >= 5                                   # several chunks, each from the previous restart
    for (r, t), run in runs.items():
        st = run["state"]
        assert st["finished"] and st["step"] == runs[(1, 1)]["state"]["step"], (r, t, st.get("reason"))
        assert len(st["chunks"]) == n_chunks
        logs = sorted(run["dir"].glob("chunks/log.*.lammps"))
        assert len(logs) == n_chunks
        for log in logs:
            text = log.read_text()
            grid = re.findall(r"^\s*(\d+) by (\d+) by (\d+) MPI processor grid", text, re.M)
            assert grid and all(math.prod(map(int, g)) == r for g in grid), (r, t, log, grid)
            assert f"using {t} OpenMP thread(s) per MPI task" in text, (r, t, log)
            assert re.search(rf"% CPU use with {r} MPI tasks x {t} OpenMP threads", text), (r, t, log)
            assert ("pair gran/hooke/omp" in text) == (t > 1), (r, t, log)
            if int(log.name.split(".")[1]) > 0:     # resumed from the restart this layout wrote
                assert "read_restart restart/rst." in text and "different # of processors" not in text, log


def _ts(d):
    return np.genfromtxt(d / "timeseries.csv", delimiter=",", names=True)


def test_parallel_runs_reproduce_the_serial_trajectory_at_early_times(runs):
    a = _ts(runs[(1, 1)]["dir"])
    early = a["t"] <= 20.0
    assert early.sum() >= 50 and a["T_mean"][early].max() > 0
    for key in ((2, 1), (1, 2)):
        b = _ts(runs[key]["dir"])
        assert np.array_equal(a["t"], b["t"])
        for c in ("T_mean", "tau_bottom", "tau_top", "sigma_bottom", "sigma_top"):
            scale = np.abs(a[c][early]).max()
            dev = np.abs(a[c][early] - b[c][early]).max() / scale
            assert dev < 1e-6, (key, c, dev)


def _mean_err(run, q):
    """Production mean of ``q`` and its error from the integrated autocorrelation time (tau_int of T_mean is
    3-9 d/V here, so the runner's 8 blocks of a short window are too short and underestimate the error)."""
    ts = _ts(run["dir"])
    x = ts[q][ts["production"] == 1]
    dt = float(ts["t"][1] - ts["t"][0])
    tau = steady.autocorr_time(x, dt)
    err = x.std(ddof=1) * math.sqrt(max(2.0 * tau, dt) / (len(x) * dt))
    return float(x.mean()), max(err, run["state"]["production_values"][q + "_err"])


def test_production_means_agree_within_errors(runs):
    for key in ((2, 1), (1, 2)):
        for q in ("T_mean", "tau_bottom", "tau_top", "sigma_bottom", "sigma_top"):
            (a, ea), (b, eb) = _mean_err(runs[(1, 1)], q), _mean_err(runs[key], q)
            err = math.hypot(ea, eb)
            assert abs(b - a) <= 3.0 * err, (key, q, a, b, err)
            if q == "T_mean":
                assert err < 0.05 * a          # resolved: the comparison means something


def _frame(path):
    with gzip.open(path, "rt") as fh:
        lines = fh.read().splitlines()
    cols = lines[8].split()[2:]
    box = np.array([[float(v) for v in lines[5 + i].split()[:2]] for i in range(3)])
    return box, np.array([ln.split() for ln in lines[9:]], dtype=float).reshape(-1, len(cols))


def test_two_rank_dumps_hold_every_atom_and_every_contact_once(runs):
    run = runs[(2, 1)]
    n_atoms = json.loads((run["dir"] / "scene.json").read_text())["atoms"]["n_atoms"]
    atoms = sorted(run["dir"].glob("dump/atoms.*.gz"))
    assert len(atoms) >= 5
    n_contacts = 0
    for pa in atoms:
        box, A = _frame(pa)
        _, C = _frame(pa.parent / pa.name.replace("atoms", "contacts"))
        assert len(A) == n_atoms and np.array_equal(A[:, 0], np.arange(1, n_atoms + 1))
        # touching pairs from the positions (minimum image in x, z; glued-glued pairs are excluded)
        L = box[:, 1] - box[:, 0]
        dx = A[:, None, 2:5] - A[None, :, 2:5]
        for k in (0, 2):
            dx[..., k] -= L[k] * np.round(dx[..., k] / L[k])
        dist = np.linalg.norm(dx, axis=-1)
        flow = A[:, 1] == 1
        i, j = np.nonzero(np.triu(dist < 1.0 - 1e-7, 1) & (flow[:, None] | flow[None, :]))
        touching = {(int(a) + 1, int(b) + 1) for a, b in zip(i, j)}
        pairs = [tuple(sorted(p)) for p in C[:, :2].astype(int).tolist()]
        assert len(pairs) == len(set(pairs)), f"{pa.name}: a contact dumped twice"
        near = {p for p in pairs if abs(dist[p[0] - 1, p[1] - 1] - 1.0) <= 1e-7}   # touching to print precision
        assert touching <= set(pairs) and set(pairs) - touching <= near, pa.name
        n_contacts += len(pairs)
    assert n_contacts >= 30
