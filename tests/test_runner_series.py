"""The runner's incremental series and timeseries.csv against a full recomputation, on a real tiny run.

Scene: the tests' small Couette scene (psi = pi/3, e = 0.95, H = 8, box ~5.2 x 6, nu_bar = 0.35, k_n = 1000;
tests/test_scene_run.py), linear start, with the method-of-planes stress added to the deck (so that every kind of
sample the series joins is there: ts, slices, virial, mop), a fixed 20 d/V transient and 10 d/V of production in
chunks of 5 d/V (6 chunks, ~1 s of LAMMPS CPU).  The runner is stopped after its second chunk (an exception out of the third
LAMMPS call, after the second chunk's state was saved) and resumed by a new Runner on the same folder.  After every chunk the
series the runner used is compared with ``tests/series_reference.py`` (the pre-incremental ``load_series``:
every chunk's raw samples concatenated, de-duplicated and derived again) and the file with a full rewrite.
"""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from lammps_inputs import deck, runner, scene
from lammps_inputs import timeseries as _ts

from series_reference import load_series_reference

PARAMS = dict(e=0.95, psi=math.pi / 3, H=8.0, Lx=6.0, Lz=5.0, nu_bar=0.35, seed=3, kn=1000.0, init="linear",
              t_max=30.0, t_production=10.0, steady_window=10.0, steady_tol=0.2, chunk_time=5.0,
              steady_check=False, steady_relaxation="none", dump_every=10 ** 6)


def _same(ref: dict, s: dict, where: str):
    assert list(s) == list(ref), where
    for k, v in ref.items():
        assert s[k].dtype == v.dtype and s[k].shape == v.shape, (where, k)
        assert np.array_equal(s[k], v), (where, k)


class _Stop(Exception):
    pass


@pytest.fixture(scope="module")
def series_run(tmp_path_factory):
    """The run, stopped after chunk 1 and resumed; per write of timeseries.csv: (chunks, how it was written,
    whether the file equals a full rewrite, whether the series equals the full recomputation)."""
    d = tmp_path_factory.mktemp("series_run")
    sc = scene.make_scene(PARAMS, d)
    dk = sc["deck"]
    txt = (d / "in.couette").read_text()
    anchor = "# ---- per-atom pair virial summed per slice"
    assert anchor in txt
    mop = deck.stress_profile_lines(dk["slice_lo"], (dk["slice_hi"] - dk["slice_lo"]) / dk["n_slices"],
                                    dk["sample_every"], dk["sample_every"])
    (d / "in.couette").write_text(txt.replace(anchor, mop + "\n" + anchor, 1))
    sc = json.loads((d / "scene.json").read_text())
    writes, real_write = [], _ts.write_timeseries
    mp = pytest.MonkeyPatch()

    def spy(path, s, t0, state=None):
        path = Path(path)
        before = path.stat().st_ino if path.exists() else None
        real_write(path, s, t0, state=state)
        how = "append" if before == path.stat().st_ino else "rewrite"
        full = path.with_name("full.csv")
        real_write(full, s, t0)
        n = len(list((d / "chunks").glob("data.*.npz")))
        writes.append({"chunks": n, "how": how, "state": state is not None, "t0": t0,
                       "file_ok": path.read_bytes() == full.read_bytes(),
                       "series_ok": _series_equal(load_series_reference(d, n, sc), s), "rows": len(s["t"])})

    calls = {"n": 0}
    real_chunk = runner.Runner._run_chunk

    def stop_at_3(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise _Stop()
        return real_chunk(self, *a, **k)

    mp.setattr(runner, "write_timeseries", spy)
    mp.setattr(runner.Runner, "_run_chunk", stop_at_3)
    try:
        with pytest.raises(_Stop):
            runner.Runner(d, log=lambda m: None).run()
        n_first = len(writes)
        st = runner.Runner(d, log=lambda m: None).run()
    finally:
        mp.undo()
    return {"dir": d, "scene": sc, "writes": writes, "n_first": n_first, "state": st}


def _series_equal(ref: dict, s: dict) -> bool:
    try:
        _same(ref, s, "")
    except AssertionError:
        return False
    return True


def test_series_and_appended_timeseries_equal_full_recomputation(series_run):
    w, n1 = series_run["writes"], series_run["n_first"]
    st = series_run["state"]
    assert st["finished"] and len(st["chunks"]) == 6, st.get("status")
    assert [x["chunks"] for x in w] == [1, 2, 3, 4, 5, 6, 6]
    assert all(x["series_ok"] for x in w), [(x["chunks"], x["series_ok"]) for x in w]
    assert all(x["file_ok"] for x in w), [(x["chunks"], x["file_ok"]) for x in w]
    how = [x["how"] for x in w]
    # first runner: a rewrite, then appends; resumed runner: a rewrite first; the first production chunk (a
    # production start now): a rewrite; _finish: a rewrite without state
    t0 = st["production"]["t0"]
    i_prod = next(i for i, x in enumerate(w) if x["t0"] is not None)
    assert n1 == 2 and i_prod == 4 and t0 == st["transient_end"] and abs(t0 - 20.0) < 0.5
    expect = ["rewrite", "append", "rewrite", "append", "rewrite", "append", "rewrite"]
    assert how == expect, how
    assert [x["state"] for x in w] == [True] * 6 + [False]
    # the production flags of the final file: the rows after t0
    cols = _ts.read_timeseries(series_run["dir"] / "timeseries.csv")
    assert np.array_equal(cols["production"] == 1, cols["step"] > st["production"]["step0"]) and cols["production"].sum() > 10


def test_series_has_every_source_and_equals_reference_without_cache(series_run, tmp_path):
    d, sc, n = series_run["dir"], series_run["scene"], len(series_run["state"]["chunks"])
    s = runner.load_series(d, n, sc)
    assert {"mop_y", "mop_sigma_yy", "vir_sigma_yy"} <= set(s)
    _same(load_series_reference(d, n, sc), s, "no cache")
    assert s["t"].flags.writeable                      # without a cache: the caller's own arrays
    c = tmp_path / "copy"                              # a chunk not parsed yet: read from LAMMPS's files
    shutil.copytree(d / "chunks", c / "chunks")
    (c / "chunks" / "data.3.npz").unlink()
    s = runner.load_series(c, n, sc, cache={})
    assert (c / "chunks" / "data.3.npz").exists()
    _same(load_series_reference(d, n, sc), s, "chunk 3 parsed")


def test_series_cache_rebuilds_on_rewritten_or_out_of_order_chunks(series_run, tmp_path):
    """A chunk file rewritten, a chunk repeating earlier steps (dropped: the first chunk holding a step keeps
    it), a chunk with steps between earlier ones (rebuild), a chunk without the virial samples (they vanish from
    the series): each equal to the full recomputation."""
    src, sc = series_run["dir"], series_run["scene"]
    d = tmp_path / "copy"
    shutil.copytree(src / "chunks", d / "chunks", ignore=shutil.ignore_patterns("*.txt", "*.lammps"))
    cache = {}
    for m in range(1, 4):
        _same(load_series_reference(d, m, sc), runner.load_series(d, m, sc, cache=cache), f"n = {m}")
    grown = cache["series"]
    f = d / "chunks" / "data.1.npz"                      # rewritten earlier chunk: rebuilt, not appended
    raw = dict(np.load(f))
    raw["ts"] = raw["ts"] * 1.5
    np.savez(f, **raw)
    s = runner.load_series(d, 4, sc, cache=cache)
    assert cache["series"] is not grown
    _same(load_series_reference(d, 4, sc), s, "rewritten chunk 1")
    c2 = dict(np.load(d / "chunks" / "data.2.npz"))
    np.savez(d / "chunks" / "data.4.npz", **c2)           # chunk 4 repeats chunk 2's steps: nothing new
    grown = cache["series"]
    s = runner.load_series(d, 5, sc, cache=cache)
    assert cache["series"] is grown and len(s["t"]) == len(load_series_reference(d, 4, sc)["t"])
    _same(load_series_reference(d, 5, sc), s, "repeated steps")
    half = int(sc["deck"]["sample_every"]) // 2          # chunk 5: chunk 2's samples half a sample later
    assert half > 0
    shifted = {k: (v + half if k.endswith("_step") else v) for k, v in c2.items()}
    np.savez(d / "chunks" / "data.5.npz", **shifted)
    s = runner.load_series(d, 6, sc, cache=cache)
    assert cache["series"] is not grown
    _same(load_series_reference(d, 6, sc), s, "steps between earlier ones")
    c5 = dict(np.load(src / "chunks" / "data.5.npz"))   # chunk 6: the run's chunk 5 without the virial samples
    np.savez(d / "chunks" / "data.6.npz", **{k: v for k, v in c5.items() if not k.startswith("vir_")})
    grown = cache["series"]
    s = runner.load_series(d, 7, sc, cache=cache)
    assert cache["series"] is grown and "vir_sigma_yy" not in s and "mop_y" in s
    _same(load_series_reference(d, 7, sc), s, "chunk without virial")
    assert not s["t"].flags.writeable                   # with a cache: read-only views of the series kept
