#!/bin/bash
# The stiffness ladder and the step against the hard reference (issue 15), reduced to fit the CPU: see the header.
# Runs: python benchmarks/dem_protocol.py run CASE (one LAMMPS process at a time, nice 10); the case lists are the
# names below (scene_e_init_stiffness_nc_T_seed, dem_protocol.py's docstring).  Fronts are saved as JSON in $OUT and
# combined into one table and the figure.
cd "$(dirname "$0")/.."
OUT=${OUT:-/work/scratch/s4-protocol/runs}
# run inside the project venv: ./run bash benchmarks/dem_protocol_front.sh
F="python benchmarks/dem_protocol.py front -o $OUT"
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
python benchmarks/dem_protocol.py restitution 2>/dev/null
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
seed_fronts() {  # $1 title, $2 group (also the JSON name), $3 base, $4 continuation prefix, $5 tau-from, $6 t-steady,
                 # $7 "rungs": add the fr_tol 2 % / 1 % rungs; both seeds, each against its own k_n = 2e5 reference
  for s in 1 2; do
    echo
    echo "## $1, seed $s, front: R = 60, P = 190 (front --base $3 --reference ${4}_kn200000_nc50_T250_s$s --tau-from $5 --t-steady $6)"
    V="$(steps $4 250 $s)"
    [ "$7" = rungs ] && V="$V;${4}_fr0.02_nc50_T250_s$s=fr_tol 2 %;${4}_fr0.01_nc50_T250_s$s=fr_tol 1 %"
    $F --base $3 --reference ${4}_kn200000_nc50_T250_s$s --variants "$V" --settle 60 --front-production 190 \
       --tau-from $5 --t-steady $6 --group "$2/s$s" --save $OUT/front_${2// /_}_s$s.json 2>/dev/null
  done
}
seed_fronts "pi5r e = 0.7" "pi5r e0.7" pi5r_e0.7_theory-corrected_fr0.05_nc50_T500_s1_to1000 pi5r_e0.7_cont-e0.7 300,1000 1675 rungs
seed_fronts "pi5r e = 0.8" "pi5r e0.8" ${E8}_to1000 $C8 300,1000 3000
seed_fronts "pi3r e = 0.8" "pi3r e0.8" $P3 $C3 500,1000 2025 rungs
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
python benchmarks/dem_protocol.py combined $OUT/front_pi5r_e0.9.json $OUT/front_pi5r_e0.9_250.json $OUT/front_pi5r_e0.9_s2.json \
   $OUT/front_pi5r_e0.7_s1.json $OUT/front_pi5r_e0.7_s2.json $OUT/front_pi5r_e0.8_s1.json \
   $OUT/front_pi5r_e0.8_s2.json $OUT/front_pi3r_e0.8_s1.json $OUT/front_pi3r_e0.8_s2.json \
   --plot benchmarks/results/dem_protocol_front.png 2>/dev/null
} > benchmarks/results/dem_protocol_front.txt
