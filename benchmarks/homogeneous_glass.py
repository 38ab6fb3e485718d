"""Glass-like spheres at fixed pressure (mu = 0.5, e = 0.6) against the theory at the same inertial number.

For each finished run folder of ``benchmarks.homogeneous_sweep --set glass``: the DEM's I, nu and tau/sigma_yy
(granpost.homogeneous), and on the theory's dense branch (nu above the maximum of I(nu)) the nu and tau/sigma at
that I, twice: our theory (sigma d/K of the run, Jenkins-Zhang e_eff with e_t = 1) and the thesis's Fig. 5.15 line
(theory.materials.glass, sigma d/K = 1e-8, e = 0.6 as given). The baseline is the theory line itself.

    python -m benchmarks.homogeneous_glass RUN_DIR...
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def dense_branch_at(material, sigma_dK: float, I0: float) -> tuple[float, float]:
    """(nu, tau/sigma) of Eq. 5.15 at inertial number I0 on the dense branch (nu above the maximum of I)."""
    from theory.simple_shear import mu_I

    nu = np.linspace(0.02, material.nu_s * (1 - 1e-5), 6000)
    th = mu_I(nu, sigma_dK, material)
    I = np.where(np.isfinite(th["I"]), th["I"], -1.0)
    k = int(np.argmax(I))
    ok = slice(k, None)
    Id, nd, rd = I[ok], nu[ok], th["ratio"][ok]
    good = Id > 0
    o = np.argsort(Id[good])
    return float(np.interp(I0, Id[good][o], nd[good][o])), float(np.interp(I0, Id[good][o], rd[good][o]))


def main(argv=None) -> int:
    from granpost.homogeneous import measure_point, summary_row
    from lammps_inputs.homogeneous import _material, effective_e
    from theory.materials import glass

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="finished run folders of benchmarks.homogeneous_sweep --set glass")
    dirs = [str(d) for d in ap.parse_args(argv).runs]
    for d in dirs:
        r = summary_row(measure_point(d))
        ours = _material(effective_e(r["e"], r["mu"]), r["mu"])
        n1, r1 = dense_branch_at(ours, r["sigma_dK"], r["I"])
        n2, r2 = dense_branch_at(glass, 1e-8, r["I"])
        print(f"{d.rstrip('/').split('/')[-1]}: I {r['I']:.3f} nu {r['nu']:.4f} +- {r['nu_err']:.4f} tau/sigma "
              f"{r['tau_over_sigma_yy']:.4f} f_r {r['f_r']:.3f} Z {r['Z']:.2f} q6 {r['q6']:.3f} {r['status']} "
              f"cpu {r['cpu_seconds']:.0f} | ours (sigma d/K {r['sigma_dK']:.3g}, e_eff {effective_e(r['e'], r['mu']):.3f}):"
              f" nu {n1:.4f} tau/sigma {r1:.4f} | Fig. 5.15 line: nu {n2:.4f} tau/sigma {r2:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
