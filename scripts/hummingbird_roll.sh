#!/usr/bin/env bash
# Open-loop roll manoeuvre of the Hummingbird with and without rotor drag (docs/plant.md §2.1):
# flies problems/replays/hummingbird_roll.csv on problems/airframes/hummingbird.json and on
# hummingbird_no_drag.json (aerodynamics zeroed), then plots x, y, z and roll against time into
# docs/figures/hummingbird_roll_drag.png (gnuplot, pngcairo).
# usage: scripts/hummingbird_roll.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/build}"
out="${2:-$build/hummingbird_roll}"
for af in hummingbird hummingbird_no_drag; do
  "$build/quadtune" simulate --airframe "$src/problems/airframes/$af.json" \
    --rotor-commands "$src/problems/replays/hummingbird_roll.csv" --position 0 0 2 --out "$out/$af"
done
mkdir -p "$src/docs/figures"
gnuplot <<GP
set terminal pngcairo size 1200,900 font "sans,10" noenhanced
set output "$src/docs/figures/hummingbird_roll_drag.png"
set datafile separator ","
set key autotitle columnhead
set multiplot layout 2,2 title "Hummingbird, open-loop roll doublet (problems/replays/hummingbird_roll.csv): rotor drag k_d = 8.06428e-5 kg/rad, hub height 0.01 m, vs none (hummingbird_no_drag.json)"
set grid
set xlabel "t [s]"
drag = "$out/hummingbird/trace.csv"
nodrag = "$out/hummingbird_no_drag/trace.csv"
set ylabel "x [m]"
plot drag u 1:2 w l lw 2 t "rotor drag", nodrag u 1:2 w l lw 2 dt 2 t "no drag"
set ylabel "y [m]"
plot drag u 1:3 w l lw 2 t "rotor drag", nodrag u 1:3 w l lw 2 dt 2 t "no drag"
set ylabel "z [m]"
plot drag u 1:4 w l lw 2 t "rotor drag", nodrag u 1:4 w l lw 2 dt 2 t "no drag"
set ylabel "roll [deg]"
plot drag u 1:(\$12*180/pi) w l lw 2 t "rotor drag", nodrag u 1:(\$12*180/pi) w l lw 2 dt 2 t "no drag"
unset multiplot
GP
echo "wrote $src/docs/figures/hummingbird_roll_drag.png"
