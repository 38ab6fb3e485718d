#!/bin/bash
# benchmarks/results/cooling_onset_rates.txt and .png (issue 14, question 3, session 6): the Haff-rate persistence
# (benchmarks/cooling_onset.py --rates: d(T_mean^-1/2)/dt over [t/2, t] against [t/4, t/2]) of the reduced-box runs at
# pi/5 and pi/3 from both starts, plus their late windows of 2500 d/V.
#
# The runs (RUNS; resumable: rerun the same command, or raise --T / `python -m lammps_inputs run DIR --t-max T` to
# continue a finished one). CASE5 / CASE3: the case.json of configs/thesis_linear.yaml's reduced scenes
#   ./run snakemake --cores 1 --configfile configs/thesis_linear.yaml \
#       results/thesis_linear/e0.500_psipi5_s1/case.json results/thesis_linear/e0.200_psipi3_s1/case.json
# (seed 2: a copy with "seed": 2), then per e and start, e.g.
#   ./run python benchmarks/cooling_onset.py --run $RUNS/pi5r_e0.3_theory_nc50 --case CASE5 --e 0.3 --T 10000 --init theory
#   ./run python benchmarks/cooling_onset.py --run $RUNS/pi5r_e0.3_linear_nc50 --case CASE5 --e 0.3 --T 50000
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-/work/scratch/s5-q3onset/runs}
OUT=benchmarks/results/cooling_onset_rates
P="python benchmarks/cooling_onset.py"
{
  echo "# ./run bash benchmarks/cooling_onset_rates.sh  (RUNS=$RUNS; $(date -u +%F\ %H:%M) UTC)"
  for psi in pi5 pi3; do
    runs=$(for f in "$RUNS"/${psi}r_e*/run.json; do dirname "$f"; done | awk -F/ '{print $NF" "$0}' | sort -t_ -k2,2 -k3,3 | cut -d" " -f2)  # made runs, by e then start
    echo "#"
    echo "# psi = $psi: --rates"
    $P --rates $runs --plot ${OUT}_${psi}.png
    echo "#"
    echo "# psi = $psi: windows of 2500 d/V (haff_check per window, the flow's shape)"
    $P --window 2500 $runs
  done
} > $OUT.txt
echo "# wrote $OUT.txt"
