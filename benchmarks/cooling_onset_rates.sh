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
cd "$(dirname "$0")/.."
RUNS=${RUNS:-/work/scratch/s5-q3onset/runs}
OUT=benchmarks/results/cooling_onset_rates
P="python benchmarks/cooling_onset.py"
{
  echo "# ./run bash benchmarks/cooling_onset_rates.sh  (RUNS=$RUNS; $(date -u +%F\ %H:%M) UTC)"
  for psi in pi5 pi3; do
    runs=$(ls -d $RUNS/${psi}r_e*/run.json | xargs -n1 dirname | sort -t_ -k2,2 -k3,3)  # made runs only
    echo "#"
    echo "# psi = $psi: --rates"
    $P --rates $runs --plot ${OUT}_${psi}.png 2>/dev/null
    echo "#"
    echo "# psi = $psi: the last windows of 2500 d/V (haff_check per window, the flow's shape)"
    $P --window 2500 $runs 2>/dev/null | awk 'NR<=2 || $0 ~ /^#/ {print; next} {k=$1; last[k]=$0; prev[k]=p[k]; p[k]=$0; if(!(k in seen)){seen[k]=1; order[++n]=k}} END {for(i=1;i<=n;i++){if(prev[order[i]]!="") print prev[order[i]]; print last[order[i]]}}'
  done
} > $OUT.txt
echo "# wrote $OUT.txt"
