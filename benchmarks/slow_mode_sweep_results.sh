#!/bin/bash
# benchmarks/results/slow_mode_sweep.txt and .png (issue 14, question 4): benchmarks/slow_mode_sweep.py on read-only copies of
# the Chapter 6 sweep (SWEEP: /work/sweep/results/<case> copied with run/chunks/*.npz, run.json, scene.json, theory_*_nudem.h5)
# and on the other starts (OTHER: run folder and start label).  CACHE: binned series (npz), optional.
cd "$(dirname "$0")/.."
SWEEP=${SWEEP:-/work/scratch/s4-slowmode/sweep}
CACHE=${CACHE:-/work/scratch/s4-slowmode/cache}
OTHER="
/work/scratch/protocol/runs/pi5_e0.9_linear_kn1126_nc50_T1500_s1 linear
/work/scratch/protocol/runs/pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1_to2500 theory-p
/work/scratch/protocol/runs/pi5_e0.9_theory-richman_kn1126_nc50_T1000_s1 theory-pR
/work/scratch/protocol/runs/pi5_e0.7_linear_kn713_nc50_T1200_s1 linear
/work/scratch/protocol/runs/pi5_e0.7_cont-e0.9_kn713_nc50_T1000_s1 cont-e0.9
/work/scratch/s2-protocol/runs/pi5_e0.7_theory-corrected_kn713_nc50_T1200_s1_to2500 theory-p
/work/scratch/lead/q3/pi5_e0.4_linear_fr0.05_nc50_T2000_s1 linear
/work/scratch/lead/q3/pi5_e0.3_linear_fr0.05_nc50_T2000_s1 linear
/work/scratch/lead/rest_e0.9 rest-10x5
/work/scratch/lead/rest07 rest-10x5
/work/scratch/s2-protocol/runs/pi3_e0.8_theory-corrected_fr0.05_nc50_T1000_s1_to2500 theory-p
/work/scratch/s3-physics/q3/pi3_e0.35_linear_T1000 linear
/work/scratch/s3-physics/q3/pi3_e0.2_linear_T2000 linear
/work/scratch/lead/q3pi3/pi3_e0.4_theory_T2000 theory-p
/work/scratch/lead/q3pi3/pi3_e0.3_theory_T2000 theory-p
"
OUT=benchmarks/results/slow_mode_sweep.txt
{
echo "# Issue 14 question 4: relaxation time of the slow mode against e, psi and the start (helper s4-slowmode, 2026-12-15)."
echo "# Runs: the Chapter 6 sweep (28 thesis-scene runs, N = 3184, nu_bar 0.450, box 20 x 10, corrected-theory start, k_n from the"
echo "# theory's profile; copied read-only from /work/sweep/results at 10:05 UTC, some still being extended to 7000 d/V: t_end is what"
echo "# the copy held) and the linear / continuation / rest / protocol theory starts (N = 3132 at pi/5, nu_bar 0.4427; k_n 1126 / 713"
echo "# (soft, protocol) or the theory profile's (q3 runs); pi/3 q3 runs N = 2910, nu_bar 0.44; rest starts: box 10 x 5, N = 995)."
echo "# Sections 1 and 3: the sweep and the other starts, bins 20 d/V, fits from t = 100 (one table, one summary, one end-state"
echo "# table, the figure).  Section 2: e >= 0.9 again with bins 10 d/V from t = 20 (the theory's tau_s is 60-90 d/V at e = 0.98)."
echo "# Regenerate: benchmarks/slow_mode_sweep_results.sh.  'runner X/slip': the runner's own"
echo "# relaxation_tau (lammps_inputs.steady.relaxation_bound: a log grid from the steady window 500 d/V to the history, fitted on the"
echo "# last 3/4: it bottoms out at 500 and tops out at the history length, so it measures the late tail, not the mode)."
echo
echo "## Sections 1 and 3: Chapter 6 sweep (theory starts) and the other starts, bins 20 d/V, fits from t = 100"
echo "# other runs: $(echo "$OTHER" | awk 'NF{print $1}' | paste -sd' ')"
NS=$(wc -l < <(ls -d $SWEEP/e0.*))
LAB=$(printf 'theory%.0s,' $(seq $NS))$(echo "$OTHER" | awk 'NF{print $2}' | paste -sd,)
./run python benchmarks/slow_mode_sweep.py $(ls -d $SWEEP/e0.*) $(echo "$OTHER" | awk 'NF{print $1}') --labels $LAB --cache $CACHE --plot benchmarks/results/slow_mode_sweep.png
echo
echo "## Section 2: e >= 0.9, bins 10 d/V, fits from t = 20 (tau(400) column: from t = 100)"
./run python benchmarks/slow_mode_sweep.py $(ls -d $SWEEP/e0.9*) /work/scratch/protocol/runs/pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1_to2500 --labels theory,theory,theory,theory,theory,theory,theory,theory,theory-p --bin 10 --skip 20 --late-skip 100 --cache $CACHE
} > $OUT 2> /dev/null
