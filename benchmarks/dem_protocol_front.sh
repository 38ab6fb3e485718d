#!/bin/bash
# The stiffness ladder and the step against the hard reference (issue 15), reduced to fit 1000 CPU s: see the header.
cd "$(dirname "$0")/.."
OUT=${OUT:-/work/scratch/s3-protocol/runs}
BASE=pi5r_e0.9_theory-corrected_fr0.05_nc50_T500_s1
C=pi5r_e0.9_cont-e0.9
REF=${C}_kn200000_nc50_T120_s1
VAR="${C}_fr0.05_nc50_T120_s1=default: floor k_n 936, t_c/50;${BASE}_to1000@500=default, exact restart (no dump rewrite);${C}-of-kn2e5_fr0.05_nc50_T120_s1=default continued from the reference's state"
VAR="$VAR;${C}_fr0.05_nc30_T120_s1=t_c/30;${C}_fr0.05_nc20_T120_s1=t_c/20;${C}_fr0.05_nc15_T120_s1=t_c/15"
VAR="$VAR;${C}_kn59386_nc50_T120_s1=fr_tol 0.5 %: k_n 59386;${C}_kn14697.7_nc50_T120_s1=fr_tol 1 %: k_n 14698;${C}_kn3600.56_nc50_T120_s1=fr_tol 2 %: k_n 3601"
VAR="$VAR;${C}_kn3600.56_nc20_T120_s1=combination: k_n 3601 (fr_tol 2 %) at t_c/20;${C}_kn541.359_nc50_T120_s1=fr_tol 5 % without the floor: k_n 541;${C}_kn198.323_nc50_T120_s1=fr_tol 8 % without the floor: k_n 198"
{
cat benchmarks/results/dem_protocol_front.header
echo
echo "## restitution per step (python benchmarks/dem_protocol.py restitution)"
/work/wt/wrun python benchmarks/dem_protocol.py restitution 2>/dev/null
for RP in "${R_MAIN:-60} ${P_MAIN:-60}" "30 90"; do
  set -- $RP
  echo
  echo "## front: R = $1, P = $2 (python benchmarks/dem_protocol.py front -o OUT --base ${BASE}_to1000 --reference $REF --variants ... --settle $1 --front-production $2 --tau-from 300,750)"
  PLOT=""; [ "$1" = "${R_MAIN:-60}" ] && PLOT="--plot benchmarks/results/dem_protocol_front.png"
  /work/wt/wrun python benchmarks/dem_protocol.py front -o "$OUT" --base ${BASE}_to1000 --reference $REF --variants "$VAR" \
      --settle $1 --front-production $2 --tau-from 300,750 $PLOT 2>/dev/null
done
} > benchmarks/results/dem_protocol_front.txt
