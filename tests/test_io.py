"""theory.io: the one atomic writer and JSON conversion (lammps_inputs.timeseries' reader beside it)."""
from __future__ import annotations

import json
import math
import os
import stat

import numpy as np
import pytest

from lammps_inputs.timeseries import TS_CSV, read_timeseries, write_timeseries
from theory.io import atomic_write, to_json_types, write_json_atomic, write_text


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    f = tmp_path / "a.json"
    write_text(f, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_write(f) as fh:
            fh.write("half")
            raise RuntimeError("killed mid-write")
    assert f.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    # permissions as an ordinary open gives them (not mkstemp's 0600)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~umask


def test_json_numpy_values_and_strict_nonfinite(tmp_path):
    obj = {"a": np.float64(0.1), "b": np.arange(3), 2: (np.int64(4), float("nan")), "c": np.float32(1.5)}
    f = write_json_atomic(tmp_path / "x.json", obj, nonfinite_to_null=True)
    assert json.loads(f.read_text()) == {"2": [4, None], "a": 0.1, "b": [0, 1, 2], "c": 1.5}
    assert to_json_types({"t": (1, np.inf)}) == {"t": [1, math.inf]}
    # without the strict option NaN stays NaN (the runner's run.json, read back by Python)
    g = write_json_atomic(tmp_path / "y.json", {"v": np.float64("nan")})
    assert math.isnan(json.loads(g.read_text())["v"])


def test_timeseries_round_trip_by_column_name(tmp_path):
    t = np.linspace(0.0, 2.0, 11)
    s = {k: (t * i if k != "step" else np.arange(11) * 10) for i, k in enumerate(TS_CSV, 1)}
    s["t"] = t
    write_timeseries(tmp_path / "timeseries.csv", s, t_production_start=1.0)
    back = read_timeseries(tmp_path / "timeseries.csv")
    assert list(back) == TS_CSV + ["production"]
    for k in TS_CSV:
        np.testing.assert_allclose(back[k], s[k], rtol=1e-7)
    np.testing.assert_array_equal(back["production"], (t > 1.0).astype(float))
    (tmp_path / "bad.csv").write_text("t,T_mean\n1,2\n3\n")
    with pytest.raises(ValueError, match="bad.csv: line 3 has 1 cells"):
        read_timeseries(tmp_path / "bad.csv")
