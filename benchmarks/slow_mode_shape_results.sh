#!/bin/bash
# benchmarks/results/slow_mode_shape.txt and .png (issue 14, question 4: the slow mode's shape): benchmarks/slow_mode_shape.py
# on the Chapter 6 sweep's extra cases (configs/thesis_extra.yaml: pi/5, e = 0.65, 0.75, 0.85, 0.9, seeds 1, 2, thesis
# scene N = 3184, corrected-theory start; read only), window from t0 = 200 d/V and, as a check, from 400 d/V.
cd "$(dirname "$0")/.."
RUNS=${RUNS:-/work/sweep/code/results/thesis_extra}
PY=${PY:-./run python}
CASES=$(for e in 0.650 0.750 0.850 0.900; do for s in 1 2; do echo "$RUNS/e${e}_psipi5_s$s"; done; done)
{
  echo "# Issue 14 question 4: DEM shape of the slow symmetric mode against the theory's slowest symmetric eigenvector"
  echo "# (helper s6-modeshape; rerun by s7-q4wall after the fix of the theory dX wall-slice weights, $(date -u +%F)). Runs: $RUNS/e0.{650,750,850,900}_psipi5_s{1,2} (Chapter 6 sweep's"
  echo "# extra cases, finished, 2850-6850 d/V). Made by benchmarks/slow_mode_shape_results.sh."
  echo
  echo "######## window t >= 200 d/V (the result)"
  $PY benchmarks/slow_mode_shape.py $CASES --t0 200 --plot benchmarks/results/slow_mode_shape.png
  echo
  echo "######## check: window t >= 400 d/V"
  $PY benchmarks/slow_mode_shape.py $CASES --t0 400
} > benchmarks/results/slow_mode_shape.txt 2> >(grep -v Warning >&2)
