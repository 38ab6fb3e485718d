#!/bin/bash
cd "$(dirname "$0")/.."

PAIRS="pi5_e0.9_theory-richman_kn1126_nc50_T1000_s1:800:1000=pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1:800:1000;pi5_e0.9_theory-richman_kn1126_nc50_T1000_s1:800:1000=pi5_e0.9_linear_kn1126_nc50_T1500_s1:1300:1500;pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1:800:1000=pi5_e0.9_linear_kn1126_nc50_T1500_s1:1300:1500;pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1:800:1000=pi5_e0.9_linear_kn1126_nc50_T1500_s1:800:1000;pi5_e0.7_cont-e0.9_kn713_nc50_T1000_s1:800:1000=pi5_e0.7_linear_kn713_nc50_T1200_s1:1000:1200;pi5_e0.7_cont-e0.9_kn713_nc50_T1000_s1:800:1000=pi5_e0.7_theory-corrected_kn713_nc50_T1200_s1:1000:1200;pi5_e0.7_linear_kn713_nc50_T1200_s1:1000:1200=pi5_e0.7_theory-corrected_kn713_nc50_T1200_s1:1000:1200"
{
echo "# python benchmarks/dem_protocol.py run CASE ... (cases below, one LAMMPS process at a time, nice 10) and"
echo "# python benchmarks/dem_protocol.py table --reference pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1 --equal-window 400,590 --pairs ..."
echo "# 2026-12-15, the 2-core machine shared by six helpers (CPU s given; wall times carry the load). Thesis scene N = 3132,"
echo "# box 20 x 10 (19.98 x 10.18), H = 18; pi5 = psi pi/5, pi3 = pi/3; k_n fixed at the k_n/sigma floor of the init axis."
./run python benchmarks/dem_protocol.py table --reference pi5_e0.9_theory-corrected_kn1126_nc50_T1000_s1 --equal-window 400,590 --plot benchmarks/results/dem_protocol_cpu_vs_error.png --pairs "$PAIRS" --trace 2>/dev/null

} > benchmarks/results/dem_protocol.txt
