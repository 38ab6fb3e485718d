#!/bin/bash
# benchmarks/results/slow_mode_wall.txt and .png (issue 14, question 4: the wall layer's part in the slow mode):
# benchmarks/slow_mode_wall.py on the runs of benchmarks/slow_mode_shape_results.sh (thesis_extra, pi/5, e = 0.65-0.9,
# seeds 1, 2; read only), window from t0 = 200 d/V; then the pi/3 check: every pi/3 run folder on disk (listed with
# its e, start and length) and benchmarks/slow_mode_shape.py on the sheared ones (read only).
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-/work/sweep/code/results/thesis_extra}
PI3=${PI3:-/work/scratch/s5-q3onset/runs}
PY=${PY:-./run python}
CASES=$(for e in 0.650 0.750 0.850 0.900; do for s in 1 2; do echo "$RUNS/e${e}_psipi5_s$s"; done; done)
{
  echo "# Issue 14 question 4: the wall layer in the slow symmetric mode, DEM against the theory's eigenvector"
  echo "# (helper s7-q4wall, $(date -u +%F)). Runs: $RUNS/e0.{650,750,850,900}_psipi5_s{1,2} (as slow_mode_shape.txt)."
  echo "# Made by benchmarks/slow_mode_wall_results.sh."
  echo
  echo "######## pi/5, window t >= 200 d/V"
  $PY benchmarks/slow_mode_wall.py $CASES --t0 200 --plot benchmarks/results/slow_mode_wall.png
  echo
  echo "######## pi/3: which runs exist (every run folder with a scene.json at psi = pi/3 under $PI3 and $RUNS;"
  echo "# the Chapter 6 sweep's pi/3 runs, e = 0.2-0.98, 4500-6500 d/V, used by slow_mode_sweep.txt, are no longer on disk:"
  echo "# /work/sweep/results and /work/scratch/s4-slowmode/sweep are gone)"
  for d in $(ls -d $PI3/*/ $RUNS/*/ 2>/dev/null); do
    $PY - "$d" <<'PYEOF'
import json, sys, math
from pathlib import Path
d = Path(sys.argv[1])
run = d / "run" if (d / "run" / "scene.json").exists() else d
if not (run / "scene.json").exists():
    sys.exit()
sc = json.loads((run / "scene.json").read_text())
if abs(sc["psi"] - math.pi / 3) > 1e-3:
    sys.exit()
n = 0
while (run / "chunks" / f"data.{n}.npz").exists():
    n += 1
import numpy as np
t_end = float(np.load(run / "chunks" / f"data.{n - 1}.npz")["sl_step"][-1]) * sc["dt"] if n else 0.0
print(f"# {d.name:28s} e {sc['e']:.2f} init {sc['init'] if isinstance(sc['init'], str) else sc['init'].get('kind', sc['init'])} "
      f"N {sc['N']} box {sc['Lx']:.1f} x {sc['Lz']:.1f} t_end {t_end:.0f} d/V")
PYEOF
  done
  echo
  echo "# The theory starts (e = 0.2-0.4, 1e4-2e4 d/V) are slipping plugs without a steady end (question 3), not the sheared"
  echo "# state of this mode; the 'state' starts are the lead's running question-3 queue.  The linear starts (reduced scene"
  echo "# 10.4 x 6, N = 970) sit in the coupled sheared state within ~100 d/V and then drift for their whole 2000 d/V:"
  echo
  echo "######## pi/3 check: slow_mode_shape.py on the pi/3 linear starts e = 0.2-0.5 (2000 d/V, the only sheared pi/3 runs on disk)"
  $PY benchmarks/slow_mode_shape.py $(for e in 0.2 0.25 0.3 0.4 0.45 0.5; do echo $PI3/pi3r_e${e}_linear_nc50; done) --t0 200
  echo
  echo "# pi/3 verdict (read off the tables above): no run has a transient long enough for the wall analysis. X, the mode's"
  echo "# mass observable, is resolved in none (still rising over the window: [change] +0.014 to +0.035); the other observables"
  echo "# resolve in some runs only, with times (229-744 d/V) that disagree with each other and with the patterns' (796-2251,"
  echo "# 0.5-1.4 x the 1650-d/V window), so the reference (the last 1000 d/V) is no end state.  And the theory's base state"
  echo "# is not the DEM's: the corrected wall does not converge at e <= 0.25 and its mode slips at 0.3-0.5 (du_w 1.00;"
  echo "# Richman 0.27-0.30) where the DEM's sheared state is coupled (du_w 0.01-0.14): overlaps 0.27-0.46 (corrected),"
  echo "# 0.02-0.55 (Richman) compare different states.  No pi/3 wall table is made."
} > benchmarks/results/slow_mode_wall.txt 2> >(grep -v -e Warning -e curve_fit -e "np.exp" -e "lambda tt" >&2)
