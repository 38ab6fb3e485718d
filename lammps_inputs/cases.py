"""The workflow's configuration as DEM cases: validation messages, psi parsing, the case table.

No physics here: this module turns the validated config into the list of cases and, per case, two files
(contract: docs/CONTRACTS.md):

- ``case.json``: the keys that define the scene (``SCENE_CONFIG_KEYS``: geometry, N or nu_bar, wall, init, theory_wall,
  seed, contact model), read by ``python -m lammps_inputs scene --params``. Only a change here rebuilds a
  scene (and throws its LAMMPS run away);
- ``run_control.json``: how long and by which criterion the run goes on (``RUN_CONTROL_KEYS``), read by
  ``python -m lammps_inputs run --control``; a change here resumes the run from its last checkpoint
  (``lammps_inputs.runcontrol``).

``ranks``/``threads`` are in neither file: they reach the runner as command-line flags (Snakefile resources).
Imported by the Snakefile (workflow/rules/common.smk) and by tests/test_workflow.py.
"""
from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

from theory.io import write_json_atomic, write_text

from . import runcontrol as _runcontrol

SCHEMA = Path(__file__).resolve().parents[1] / "workflow" / "schemas" / "config.schema.yaml"

#: config keys (section, key) that define a scene -> case.json (with e, psi, seed per case)
SCENE_CONFIG_KEYS = {"scene": ("H", "Lx", "Lz", "nu_bar", "N", "wall", "init", "theory_wall"),
                     "dem": ("kn", "fr_tol", "kn_over_sigma_min", "nc")}
#: config keys of section ``dem`` that control the run, not the scene -> run_control.json (defined by the runner's
#: run control, lammps_inputs.runcontrol, which refuses any other key)
RUN_CONTROL_KEYS = tuple(_runcontrol.RUN_CONTROL_KEYS)
#: config keys of section ``dem`` passed as command-line flags of the LAMMPS job (its MPI/OpenMP layout)
LAYOUT_KEYS = ("ranks", "threads")

_PSI_RE = re.compile(r"^\s*(?:([0-9]+(?:\.[0-9]*)?)\s*\*?\s*)?pi\s*(?:/\s*([0-9]+(?:\.[0-9]*)?))?\s*$")
PSI_MIN, PSI_MAX = math.pi / 6, math.pi / 3


class ConfigError(ValueError):
    """An invalid configuration value; the message names the key and the allowed range."""


def parse_psi(value, key: str = "psi") -> float:
    """psi in radians from a number or a string like 'pi/5', '2*pi/7', '3 pi/10'."""
    if isinstance(value, bool):
        raise ConfigError(f"config key {key}: {value!r} is not a number or 'M*pi/N' string")
    if isinstance(value, (int, float)):
        psi = float(value)
    elif isinstance(value, str):
        m = _PSI_RE.match(value)
        if not m:
            raise ConfigError(f"config key {key}: {value!r} is not a number or 'M*pi/N' string")
        num = float(m.group(1)) if m.group(1) else 1.0
        den = float(m.group(2)) if m.group(2) else 1.0
        if den == 0:
            raise ConfigError(f"config key {key}: {value!r} divides by zero")
        psi = num * math.pi / den
    else:
        raise ConfigError(f"config key {key}: {value!r} is not a number or 'M*pi/N' string")
    if not (PSI_MIN - 1e-12 <= psi <= PSI_MAX + 1e-12):
        raise ConfigError(
            f"config key {key}: {value!r} = {psi:.6g} rad is outside the allowed range "
            f"[pi/6, pi/3] = [{PSI_MIN:.6g}, {PSI_MAX:.6g}] rad"
        )
    return psi


def psi_label(value) -> str:
    """Short file-name-safe label of a psi entry: 'pi5' for 'pi/5', '2pi7' for '2*pi/7', else radians."""
    if isinstance(value, str):
        m = _PSI_RE.match(value)
        num = m.group(1) or ""
        den = m.group(2) or ""
        return f"{num}pi{den}".replace(".", "p")
    return f"{float(value):.4f}".replace(".", "p")


def format_validation_error(err, schema: dict | None = None) -> str:
    """One-line message of a jsonschema ValidationError: key path, offending value, allowed range."""
    path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err.absolute_path).lstrip(".")
    desc = err.schema.get("description") if isinstance(err.schema, dict) else None
    if schema is not None:  # the deepest description on the schema path states the allowed range
        cur = schema
        for p in err.absolute_schema_path:
            try:
                cur = cur[p]
            except (KeyError, IndexError, TypeError):
                break
            if isinstance(cur, dict) and "description" in cur:
                desc = cur["description"]
    msg = f"invalid config value at '{path or '(top level)'}': {err.message}"
    if desc:
        msg += f" -- allowed: {' '.join(str(desc).split())}"
    return msg


def validate_config(config: dict, validate=None) -> dict:
    """Validate ``config`` in place (filling defaults from the schema) and check cross-key rules.

    ``validate`` is ``snakemake.utils.validate`` inside the Snakefile; tests may pass None to use
    the same schema through jsonschema directly (same default-filling semantics).
    Raises ConfigError with a message naming the key and the allowed range.
    """
    import yaml

    schema = yaml.safe_load(SCHEMA.read_text())
    try:
        if validate is None:
            _validate_with_defaults(config, schema)
        else:
            validate(config, str(SCHEMA))
    except Exception as exc:  # snakemake wraps the jsonschema error in a WorkflowError
        verr = _find_validation_error(exc)
        if verr is None:
            raise
        raise ConfigError(format_validation_error(verr, schema)) from None
    _cross_checks(config)
    return config


def _find_validation_error(exc):
    """The jsonschema ValidationError behind ``exc`` (snakemake re-raises it inside a WorkflowError)."""
    import jsonschema

    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, jsonschema.exceptions.ValidationError):
            return exc
        for a in getattr(exc, "args", ()):
            if isinstance(a, jsonschema.exceptions.ValidationError):
                return a
        exc = exc.__cause__ or exc.__context__
    return None


def _validate_with_defaults(config: dict, schema: dict) -> None:
    from jsonschema import Draft202012Validator, validators

    validate_properties = Draft202012Validator.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        for prop, sub in properties.items():
            if "default" in sub and isinstance(instance, dict):
                instance.setdefault(prop, json.loads(json.dumps(sub["default"])))
        yield from validate_properties(validator, properties, instance, schema)

    V = validators.extend(Draft202012Validator, {"properties": set_defaults})
    V(schema).validate(config)


def _cross_checks(config: dict) -> None:
    for i, p in enumerate(config["psi"]):
        parse_psi(p, key=f"psi[{i}]")
    labels = [psi_label(p) for p in config["psi"]]
    if len(set(labels)) != len(labels) or len({round(parse_psi(p), 9) for p in config["psi"]}) != len(labels):
        raise ConfigError(f"config key psi: duplicate bumpiness values {config['psi']!r}")
    sc = config["scene"]
    if isinstance(sc["nu_bar"], dict):
        _check_nu_bar_map(sc["nu_bar"], config["psi"])
    if (sc["nu_bar"] is None) == (sc["N"] is None):
        raise ConfigError(
            "config keys scene.nu_bar / scene.N: give exactly one of them and set the other to null "
            f"(got nu_bar={sc['nu_bar']!r}, N={sc['N']!r})"
        )
    dem = config["dem"]
    if not dem["t_production"] < dem["t_max"]:
        raise ConfigError(
            f"config key dem.t_production: {dem['t_production']!r} must be smaller than dem.t_max = {dem['t_max']!r}"
        )
    if not dem["steady_window"] <= dem["t_max"] - dem["t_production"]:
        raise ConfigError(
            f"config key dem.steady_window: {dem['steady_window']!r} must fit in dem.t_max - dem.t_production = "
            f"{dem['t_max'] - dem['t_production']!r} (the transient)"
        )


def _check_nu_bar_map(mapping: dict, psis: list) -> None:
    """scene.nu_bar given per psi: every key a psi string/number, every configured psi covered."""
    have = {}
    for k in mapping:
        try:
            have[round(parse_psi(_psi_key(k), key=f"scene.nu_bar[{k!r}]"), 9)] = k
        except ConfigError as exc:
            raise ConfigError(f"{exc} (the keys of scene.nu_bar are psi values like \"pi/5\")") from None
    missing = [p for p in psis if round(parse_psi(p), 9) not in have]
    if missing:
        raise ConfigError(f"config key scene.nu_bar: no entry for psi {missing!r}; given per psi for "
                          f"{sorted(map(str, mapping))!r} (give a number for all psi, or one entry per psi)")


def _psi_key(k):
    """A key of the nu_bar mapping as parse_psi reads it (YAML keys may be strings of numbers)."""
    try:
        return float(k)
    except (TypeError, ValueError):
        return k


def nu_bar_for(config: dict, psi_entry):
    """scene.nu_bar of the case at bumpiness ``psi_entry``: the number, the mapping's entry, or None."""
    nb = config["scene"]["nu_bar"]
    if isinstance(nb, dict):
        want = round(parse_psi(psi_entry), 9)
        for k, v in nb.items():
            if round(parse_psi(_psi_key(k)), 9) == want:
                return float(v)
        raise ConfigError(f"config key scene.nu_bar: no entry for psi {psi_entry!r}")
    return nb


def case_name(e: float, psi_entry, seed: int) -> str:
    return f"e{float(e):.3f}_psi{psi_label(psi_entry)}_s{int(seed)}"


def cases(config: dict) -> dict[str, dict]:
    """Ordered mapping case name -> scene parameters (case.json, read by the scene generator): the scene-defining
    keys only, so that a run-control or coarse-graining key never rebuilds a scene."""
    out: dict[str, dict] = {}
    for e, p, seed in itertools.product(config["e"], config["psi"], config["scene"]["seeds"]):
        name = case_name(e, p, seed)
        params = {k: config[sec][k] for sec, keys in SCENE_CONFIG_KEYS.items() for k in keys}
        params.update(e=float(e), psi=parse_psi(p), psi_label=str(p), seed=int(seed), case=name,
                      nu_bar=nu_bar_for(config, p))
        out[name] = params
    return out


def run_control(config: dict) -> dict:
    """The run-control keys of every case (run_control.json): run length, production, steady criterion, dumps."""
    return {k: config["dem"][k] for k in RUN_CONTROL_KEYS}


def dissipation_prefactor(value) -> float:
    """The (6.19) prefactor as a number ('sqrt(pi/2)' and 'sqrt(2/pi)' are accepted as strings)."""
    if isinstance(value, str):
        return {"sqrt(pi/2)": math.sqrt(math.pi / 2), "sqrt(2/pi)": math.sqrt(2 / math.pi)}[value]
    return float(value)


def write_json_if_changed(params: dict, path) -> bool:
    """Write ``params`` as JSON to ``path`` unless it already holds the same content (mtime kept then).
    Returns whether it wrote."""
    path = Path(path)
    text = json.dumps(params, indent=2, sort_keys=True) + "\n"
    if path.exists() and path.read_text() == text:
        return False
    write_text(path, text)
    return True


def write_case_json(params: dict, path) -> None:
    write_json_atomic(path, params, sort_keys=True)


def fit_layout(ranks: int, threads: int, granted: int) -> tuple[int, int]:
    """(ranks, threads) of a LAMMPS job fitted to the ``granted`` cores: snakemake lowers a job's ``threads``
    to ``--cores``, and a job must then not start more processes x threads than it was given (an oversubscribed
    2-core machine runs OpenMP/MPI LAMMPS several times slower, docs/CONTRACTS.md).  Ranks are kept before
    threads (MPI scales better than OpenMP for this pair style); never below 1 x 1."""
    ranks, threads, granted = int(ranks), int(threads), max(1, int(granted))
    r = max(1, min(ranks, granted))
    t = max(1, min(threads, granted // r))
    return r, t
