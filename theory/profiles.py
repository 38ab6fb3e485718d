"""The project's one HDF5 profile schema, written by ``theory`` (solutions) and ``granpost`` (DEM).

Layout of a profile file (all quantities dimensionless: lengths in d, densities in rho_p,
velocities in V, so times in d/V, stresses in rho_p V^2, temperature in V^2)::

    /                 attrs: schema="granular-profile", schema_version, source ("theory"|"dem"),
                             complete=True (set last), provenance (JSON string), any other attrs
    /y, /nu, /u, ...  1-D datasets over slices/mesh points, attr "units" and "description"
    /<name>_err       standard error of <name> (DEM fields); attr "n_eff" may hold effective samples
    /scalars          group; attrs hold scalar results (sigma, tau, slip, ... and <name>_err)
    /extra/<group>    free-form datasets (e.g. time series), same conventions

Files are written atomically: to a temporary file in the same folder, flushed, then renamed, so
an interrupted run never leaves a file that looks complete.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from theory.io import atomic_path, jsonable

SCHEMA = "granular-profile"
SCHEMA_VERSION = 1

#: Units and meaning of the standard fields (dimensionless, see module docstring).
FIELD_UNITS: dict[str, tuple[str, str]] = {
    "y": ("d", "height above the bottom wall plane y=0 (top of the bottom glued spheres)"),
    "nu": ("1", "solid volume fraction"),
    "u": ("V", "mean x-velocity"),
    "T": ("V^2", "granular temperature (trace/3 of velocity fluctuation tensor)"),
    "T_xx": ("V^2", "xx part of the velocity fluctuation tensor"),
    "T_yy": ("V^2", "yy part of the velocity fluctuation tensor"),
    "T_zz": ("V^2", "zz part of the velocity fluctuation tensor"),
    "q": ("rho_p V^3", "y-component of the fluctuating energy flux"),
    "sigma_xx": ("rho_p V^2", "normal stress xx (compression positive)"),
    "sigma_yy": ("rho_p V^2", "normal stress yy (compression positive)"),
    "sigma_zz": ("rho_p V^2", "normal stress zz (compression positive)"),
    "sigma_xy": ("rho_p V^2", "shear stress xy (positive when the top wall drags the flow in +x)"),
    "du_dy": ("V/d", "mean shear rate"),
}

REQUIRED_DEM = ("y", "nu", "u", "T", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy")
REQUIRED_THEORY = ("y", "nu", "u", "T")


@dataclass
class Profile:
    """Profile data: 1-D ``fields`` on a common ``y``, their ``errors``, ``scalars``, ``attrs``."""

    source: str  # "theory" or "dem"
    fields: dict[str, np.ndarray]
    errors: dict[str, np.ndarray] = field(default_factory=dict)
    scalars: dict[str, float] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def validate(self) -> None:
        if self.source not in ("theory", "dem"):
            raise ValueError(f"Profile.source must be 'theory' or 'dem', got {self.source!r}")
        need = REQUIRED_DEM if self.source == "dem" else REQUIRED_THEORY
        missing = [k for k in need if k not in self.fields]
        if missing:
            raise ValueError(f"{self.source} profile misses fields {missing}")
        n = len(self.fields["y"])
        for k, v in list(self.fields.items()) + [(k + "_err", v) for k, v in self.errors.items()]:
            if np.shape(v) != (n,):
                raise ValueError(f"field {k!r} has shape {np.shape(v)}, expected ({n},) like y")
        if self.source == "dem":
            lack = [k for k in REQUIRED_DEM if k != "y" and k not in self.errors]
            if lack:
                raise ValueError(f"DEM profile needs standard errors for {lack}")


#: kept as an alias of :func:`theory.io.jsonable` until granpost imports the public name
_jsonable = jsonable


def _set_attr(obj, key: str, value: Any) -> None:
    if value is None:
        value = "None"
    if isinstance(value, (dict, list, tuple)) and not (
        isinstance(value, (list, tuple)) and all(isinstance(v, (int, float, np.number)) for v in value)
    ):
        value = json.dumps(value, default=jsonable)
    obj.attrs[key] = value


def write_profile(path: str | os.PathLike, profile: Profile) -> Path:
    """Write ``profile`` to ``path`` atomically (temp file + rename); returns the path."""
    import h5py

    profile.validate()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, fsync=True) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["schema"] = SCHEMA
        f.attrs["schema_version"] = SCHEMA_VERSION
        f.attrs["source"] = profile.source
        f.attrs["provenance"] = json.dumps(profile.provenance, default=jsonable)
        for k, v in profile.attrs.items():
            _set_attr(f, k, v)
        for name, arr in profile.fields.items():
            ds = f.create_dataset(name, data=np.asarray(arr, dtype=float))
            units, desc = FIELD_UNITS.get(name, ("", ""))
            ds.attrs["units"], ds.attrs["description"] = units, desc
        for name, arr in profile.errors.items():
            ds = f.create_dataset(name + "_err", data=np.asarray(arr, dtype=float))
            ds.attrs["units"] = FIELD_UNITS.get(name, ("", ""))[0]
            ds.attrs["description"] = f"standard error of {name}"
        g = f.create_group("scalars")
        for k, v in profile.scalars.items():
            _set_attr(g, k, v)
        for gname, datasets in profile.extra.items():
            eg = f.require_group(f"extra/{gname}")
            for k, v in datasets.items():
                eg.create_dataset(k, data=np.asarray(v))
        f.attrs["complete"] = True
        f.flush()
    return path


def _read_attr(v: Any) -> Any:
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, str) and v[:1] in "[{":
        try:
            return json.loads(v)
        except ValueError:
            return v
    if isinstance(v, np.generic):
        return v.item()
    return v


def read_profile(path: str | os.PathLike) -> Profile:
    """Read a profile file; raises ValueError if it is not a complete profile of this schema."""
    import h5py

    path = Path(path)
    with h5py.File(path, "r") as f:
        if f.attrs.get("schema") != SCHEMA:
            raise ValueError(f"{path}: not a {SCHEMA} file (schema attr {f.attrs.get('schema')!r})")
        if not f.attrs.get("complete", False):
            raise ValueError(f"{path}: incomplete profile file (interrupted write)")
        skip = {"schema", "schema_version", "source", "provenance", "complete"}
        attrs = {k: _read_attr(v) for k, v in f.attrs.items() if k not in skip}
        fields, errors = {}, {}
        for name, obj in f.items():
            if not isinstance(obj, h5py.Dataset):
                continue
            if name.endswith("_err"):
                errors[name[:-4]] = obj[()]
            else:
                fields[name] = obj[()]
        scalars = {k: _read_attr(v) for k, v in f["scalars"].attrs.items()} if "scalars" in f else {}
        extra = {}
        if "extra" in f:
            for gname, g in f["extra"].items():
                extra[gname] = {k: d[()] for k, d in g.items()}
        return Profile(
            source=str(_read_attr(f.attrs["source"])),
            fields=fields,
            errors=errors,
            scalars=scalars,
            attrs=attrs,
            provenance=json.loads(f.attrs.get("provenance", "{}")),
            extra=extra,
        )
