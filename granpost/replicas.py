"""Profiles of independent seed replicas of one scene combined, with errors calibrated on their scatter.

Why: granpost's block errors (``granpost.blocking``) are honest for correlations shorter than a fraction of
the averaging window, but a dense Couette core has slow collective modes (a drifting asymmetry, a creeping
plug) whose correlation time is comparable with a 200-400 d/V window.  Seed replicas of one scene then
disagree by more than their block errors (measured: chi^2/dof of u 2.3 in the thesis box, 19 in a 10 x 6 box).
Only independent runs see that variance, so the replica scatter calibrates the errors.

For a field x with replicas r = 1..R (R >= 2) on the same slices i, block errors e_ri:

    m_i  = mean_r x_ri,           e2_i = mean_r e_ri^2,
    chi2 = sum_i sum_r (x_ri - m_i)^2 / e2_i,     dof = n (R - 1)   (n = slices with finite values),
    F    = sqrt(chi2 / dof)       (the factor by which block errors underestimate run-to-run scatter),
    err_i = sqrt(e2_i / R) * max(1, F).

Pooling chi2 over the slices gives F with n (R - 1) degrees of freedom (relative error ~ 1/sqrt(2 dof)), where a
per-slice replica variance would have only R - 1.  F < 1 is not used to shrink block errors.  Scalars with an
``<name>_err`` partner get ``max(block error, replica standard error)`` (R - 1 degrees of freedom only).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from theory.profiles import Profile


def replica_factor(values: np.ndarray, errors: np.ndarray) -> tuple[float, float, int]:
    """(F, chi2, dof) of R replicas (rows) of one field over its slices (columns); see the module docstring."""
    x = np.asarray(values, dtype=float)
    e = np.asarray(errors, dtype=float)
    if x.ndim != 2 or x.shape != e.shape:
        raise ValueError(f"values and errors must be (R, n) arrays of one shape, got {x.shape} and {e.shape}")
    R = x.shape[0]
    if R < 2:
        raise ValueError(f"replica calibration needs at least 2 replicas, got {R}")
    m = x.mean(axis=0)
    e2 = np.mean(e ** 2, axis=0)
    ok = np.all(np.isfinite(x), axis=0) & np.isfinite(e2) & (e2 > 0)
    dof = int(ok.sum()) * (R - 1)
    if dof == 0:
        return float("nan"), float("nan"), 0
    chi2 = float(np.sum((x[:, ok] - m[ok]) ** 2 / e2[ok]))
    return float(np.sqrt(chi2 / dof)), chi2, dof


def combine_replicas(profiles: Sequence[Profile]) -> Profile:
    """Replica-mean DEM profile with replica-calibrated errors; attrs ``replica_F`` etc. record the calibration."""
    profiles = list(profiles)
    if len(profiles) < 2:
        raise ValueError(f"combine_replicas needs at least 2 profiles, got {len(profiles)}")
    y0 = np.asarray(profiles[0].fields["y"], dtype=float)
    for k, p in enumerate(profiles[1:], 1):
        y = np.asarray(p.fields["y"], dtype=float)
        if y.shape != y0.shape or not np.allclose(y, y0, rtol=0, atol=1e-9):
            raise ValueError(f"replica {k} has different slices than replica 0 (y differs): not replicas of one scene")
    R = len(profiles)
    fields, errors, F, chi2s, dofs = {"y": y0}, {}, {}, {}, {}
    names = [k for k in profiles[0].fields if k != "y" and all(k in p.fields for p in profiles)]
    for k in names:
        x = np.array([np.asarray(p.fields[k], dtype=float) for p in profiles])
        fields[k] = x.mean(axis=0)
        if all(k in p.errors for p in profiles):
            e = np.array([np.asarray(p.errors[k], dtype=float) for p in profiles])
            f, c2, dof = replica_factor(x, e)
            F[k], chi2s[k], dofs[k] = f, c2, dof
            infl = max(1.0, f) if np.isfinite(f) else 1.0
            errors[k] = np.sqrt(np.mean(e ** 2, axis=0) / R) * infl
    scalars = {}
    s0 = profiles[0].scalars
    for k, v in s0.items():
        if k.endswith("_err") or not all(k in p.scalars for p in profiles):
            continue
        vals = [p.scalars[k] for p in profiles]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            continue
        vals = np.array(vals, dtype=float)
        scalars[k] = float(vals.mean())
        if all(k + "_err" in p.scalars for p in profiles):
            eb = np.array([p.scalars[k + "_err"] for p in profiles], dtype=float)
            block = float(np.sqrt(np.mean(eb ** 2) / R))
            rep = float(vals.std(ddof=1) / np.sqrt(R))
            scalars[k + "_err"] = max(block, rep)
    attrs = dict(profiles[0].attrs)
    attrs.update(replicas=R, replica_F=F, replica_chi2=chi2s, replica_dof=dofs,
                 error_model="block errors x max(1, F), F from the seed-replica scatter (granpost.replicas)")
    prov = {"combined_from": [p.provenance for p in profiles]}
    return Profile(source="dem", fields=fields, errors=errors, scalars=scalars, attrs=attrs, provenance=prov)


def main(argv=None) -> int:
    """``python -m granpost combine P1.h5 P2.h5 [...] -o combined.h5``"""
    import argparse

    from theory.profiles import read_profile, write_profile

    ap = argparse.ArgumentParser(prog="python -m granpost combine", description=combine_replicas.__doc__)
    ap.add_argument("profiles", nargs="+", help="DEM profile files of seed replicas of one scene")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args(argv)
    try:
        comb = combine_replicas([read_profile(p) for p in a.profiles])
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"granpost combine: error: {exc}")
        return 2
    write_profile(a.output, comb)
    F = comb.attrs["replica_F"]
    print(f"{a.output}: {len(a.profiles)} replicas; replica factor F: "
          + ", ".join(f"{k} {F[k]:.2f}" for k in ("nu", "u", "T", "sigma_yy", "sigma_xy") if k in F))
    return 0
