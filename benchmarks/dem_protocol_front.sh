#!/bin/bash
# The stiffness ladder and the step against the hard reference (issue 15), reduced to fit the CPU: see the header.
# Runs: python benchmarks/dem_protocol.py run CASE (one LAMMPS process at a time, nice 10); the case lists are the
# names below (scene_e_init_stiffness_nc_T_seed, dem_protocol.py's docstring).  Fronts are saved as JSON in $OUT and
# combined into one table and the figure.
cd "$(dirname "$0")/.."
OUT=${OUT:-/work/scratch/s4-protocol/runs}
F="/work/wt/wrun python benchmarks/dem_protocol.py front -o $OUT"
# --- pi5r, e = 0.9 (third session): 120 d/V continuations of t = 500 of a default run
BASE=pi5r_e0.9_theory-corrected_fr0.05_nc50_T500_s1
C=pi5r_e0.9_cont-e0.9
REF=${C}_kn200000_nc50_T120_s1
VAR="${C}_fr0.05_nc50_T120_s1=default: floor k_n 936, t_c/50;${BASE}_to1000@500=default, exact restart (no dump rewrite);${C}-of-kn2e5_fr0.05_nc50_T120_s1=default continued from the reference's state"
VAR="$VAR;${C}_fr0.05_nc30_T120_s1=t_c/30;${C}_fr0.05_nc20_T120_s1=t_c/20;${C}_fr0.05_nc15_T120_s1=t_c/15"
VAR="$VAR;${C}_kn59386_nc50_T120_s1=fr_tol 0.5 %: k_n 59386;${C}_kn14697.7_nc50_T120_s1=fr_tol 1 %: k_n 14698;${C}_kn3600.56_nc50_T120_s1=fr_tol 2 %: k_n 3601"
VAR="$VAR;${C}_kn3600.56_nc20_T120_s1=combination: k_n 3601 (fr_tol 2 %) at t_c/20;${C}_kn541.359_nc50_T120_s1=fr_tol 5 % without the floor: k_n 541;${C}_kn198.323_nc50_T120_s1=fr_tol 8 % without the floor: k_n 198"
# --- pi5r, e = 0.8 and pi3r, e = 0.8 (fourth session): 250 d/V continuations, two seeds (independent base states)
E8=pi5r_e0.8_theory-corrected_fr0.05_nc50_T500_s1
C8=pi5r_e0.8_cont-e0.8
P3=pi3r_e0.8_theory-corrected_fr0.05_nc50_T1000_s1
C3=pi3r_e0.8_cont-e0.8
steps() {  # $1 = continuation prefix, $2 = length, $3 = seed: the default and the step rungs
  echo "${1}_fr0.05_nc50_T${2}_s$3=default: floor k_n, t_c/50;${1}_fr0.05_nc30_T${2}_s$3=t_c/30;${1}_fr0.05_nc20_T${2}_s$3=t_c/20;${1}_fr0.05_nc15_T${2}_s$3=t_c/15"
}
{
cat benchmarks/results/dem_protocol_front.header
echo
echo "## restitution per step (python benchmarks/dem_protocol.py restitution)"
/work/wt/wrun python benchmarks/dem_protocol.py restitution 2>/dev/null
for RP in "60 60" "30 90"; do
  set -- $RP
  echo
  echo "## pi5r e = 0.9, front: R = $1, P = $2 (front --base ${BASE}_to1000 --reference $REF --settle $1 --front-production $2 --tau-from 300,750)"
  SAVE=""; [ "$1" = 60 ] && SAVE="--save $OUT/front_pi5r_e0.9.json"
  $F --base ${BASE}_to1000 --reference $REF --variants "$VAR" --settle $1 --front-production $2 --tau-from 300,750 \
     --group "pi5r e0.9" $SAVE 2>/dev/null
done
for RP in "60 190" "130 120"; do
  set -- $RP
  echo
  echo "## pi5r e = 0.9, reference, default and t_c/20 extended to 250 d/V (fourth session), front: R = $1, P = $2"
  SAVE=""; [ "$1" = 60 ] && SAVE="--save $OUT/front_pi5r_e0.9_250.json"
  $F --base ${BASE}_to1000 --reference ${REF}_to250 --variants "${C}_fr0.05_nc50_T120_s1_to250=default: floor k_n, t_c/50;${C}_fr0.05_nc20_T120_s1_to250=t_c/20" \
     --settle $1 --front-production $2 --tau-from 300,750 --group "pi5r e0.9 (250 d/V)/s1" $SAVE 2>/dev/null
done
C9=pi5r_e0.9_cont-e0.9
echo
echo "## pi5r e = 0.9, seed 2 (fourth session: its own base, 250 d/V), front: R = 60, P = 190 (front --base ${BASE}_to1000 --reference ${C9}_kn200000_nc50_T250_s2 --tau-from 300,750)"
$F --base ${BASE}_to1000 --reference ${C9}_kn200000_nc50_T250_s2 --variants "$(steps $C9 250 2)" --settle 60 --front-production 190 \
   --tau-from 300,750 --group "pi5r e0.9 (250 d/V)/s2" --save $OUT/front_pi5r_e0.9_s2.json 2>/dev/null
E7=pi5r_e0.7_theory-corrected_fr0.05_nc50_T500_s1
C7=pi5r_e0.7_cont-e0.7
for s in 1 2; do
  echo
  echo "## pi5r e = 0.7, seed $s, front: R = 60, P = 190 (front --base ${E7}_to1000 --reference ${C7}_kn200000_nc50_T250_s$s --tau-from 300,1000 --t-steady 1675)"
  V="$(steps $C7 250 $s);${C7}_fr0.02_nc50_T250_s$s=fr_tol 2 %;${C7}_fr0.01_nc50_T250_s$s=fr_tol 1 %"
  $F --base ${E7}_to1000 --reference ${C7}_kn200000_nc50_T250_s$s --variants "$V" --settle 60 \
     --front-production 190 --tau-from 300,1000 --t-steady 1675 --group "pi5r e0.7/s$s" --save $OUT/front_pi5r_e0.7_s$s.json 2>/dev/null
done
for s in 1 2; do
  echo
  echo "## pi5r e = 0.8, seed $s, front: R = 60, P = 190 (front --base ${E8}_to1000 --reference ${C8}_kn200000_nc50_T250_s$s --tau-from 300,1000 --t-steady 3000)"
  $F --base ${E8}_to1000 --reference ${C8}_kn200000_nc50_T250_s$s --variants "$(steps $C8 250 $s)" --settle 60 \
     --front-production 190 --tau-from 300,1000 --t-steady 3000 --group "pi5r e0.8/s$s" --save $OUT/front_pi5r_e0.8_s$s.json 2>/dev/null
done
for s in 1 2; do
  echo
  echo "## pi3r e = 0.8, seed $s, front: R = 60, P = 190 (front --base $P3 --reference ${C3}_kn200000_nc50_T250_s$s --tau-from 500,1000 --t-steady 2025)"
  V="$(steps $C3 250 $s);${C3}_fr0.02_nc50_T250_s$s=fr_tol 2 %;${C3}_fr0.01_nc50_T250_s$s=fr_tol 1 %"
  $F --base $P3 --reference ${C3}_kn200000_nc50_T250_s$s --variants "$V" --settle 60 --front-production 190 \
     --tau-from 500,1000 --t-steady 2025 --group "pi3r e0.8/s$s" --save $OUT/front_pi3r_e0.8_s$s.json 2>/dev/null
done
FB=pi5_e0.8_theory-corrected_fr0.05_nc50_T120_s1_to400
CF=pi5_e0.8_cont-e0.8-full
echo
echo "## the full box (scene pi5: 20 x 10, N = 3132; the default workflow's scene has N = 3184 at nu_bar 0.45), e = 0.8: t_c/20"
echo "## against the default t_c/50 (NO hard reference: the step's own effect), both continued 250 d/V from t = 400 of a"
echo "## corrected-theory start at the floor k_n and t_c/50 (front --base $FB --reference ${CF}_fr0.05_nc50_T250_s1 --tau-from 150,400)"
$F --base $FB --reference ${CF}_fr0.05_nc50_T250_s1 --reference-label "default: floor k_n, t_c/50 (full box)" \
   --variants "${CF}_fr0.05_nc50_T250_s1=default;${CF}_fr0.05_nc20_T250_s1=t_c/20 (full box)" --settle 60 --front-production 190 \
   --tau-from 150,400 --t-steady 3000 2>/dev/null
echo
echo "## combined (python benchmarks/dem_protocol.py combined OUT/front_*.json --plot benchmarks/results/dem_protocol_front.png)"
/work/wt/wrun python benchmarks/dem_protocol.py combined $OUT/front_pi5r_e0.9.json $OUT/front_pi5r_e0.9_250.json $OUT/front_pi5r_e0.9_s2.json \
   $OUT/front_pi5r_e0.7_s1.json $OUT/front_pi5r_e0.7_s2.json $OUT/front_pi5r_e0.8_s1.json \
   $OUT/front_pi5r_e0.8_s2.json $OUT/front_pi3r_e0.8_s1.json $OUT/front_pi3r_e0.8_s2.json \
   --plot benchmarks/results/dem_protocol_front.png 2>/dev/null
} > benchmarks/results/dem_protocol_front.txt
