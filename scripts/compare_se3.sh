#!/usr/bin/env bash
# The position-mode comparison of issue 8 (docs/comparison.md §2):
# on the circle (problems/crazyflie2_circle.json) and the figure-eight (problems/x500_figure_eight.json),
# the position RMS error after the first 2 s of
#   the tuned NN-TSMC (results/<problem>/gains.json),
#   the SE(3) controller with textbook gains (problems/gainsets/<airframe>_se3.json),
#   the SE(3) controller tuned with the same budget (results/<problem>_se3/gains.json, from
#   problems/<problem>_se3.json: the same training scenarios, cost and optimizer stages),
# each on the nominal plant and under the problem's own scenario. Prints a Markdown table.
#   scripts/compare_se3.sh [--tune]    --tune re-tunes both NN-TSMC and SE(3) first (about 2 minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
cmake --build "$BUILD" -j2 --target quadtune compare_se3 > /dev/null
declare -A AIRFRAME=([crazyflie2_circle]=crazyflie2 [x500_figure_eight]=x500)
PROBLEMS=(crazyflie2_circle x500_figure_eight)
if [[ "${1:-}" == "--tune" ]]; then
  for p in "${PROBLEMS[@]}"; do
    "$BUILD/quadtune" tune --problem "problems/$p.json" --force --quiet
    "$BUILD/quadtune" tune --problem "problems/${p}_se3.json" --force --quiet
  done
fi
echo "| problem | controller | position RMS after 2 s, nominal plant [m] | position RMS after 2 s, problem's scenario [m] |"
echo "|---|---|---|---|"
for p in "${PROBLEMS[@]}"; do
  "$BUILD/compare_se3" "problems/$p.json" \
    "NN-TSMC, tuned=results/$p/gains.json" \
    "SE(3), textbook gains=problems/gainsets/${AIRFRAME[$p]}_se3.json" \
    "SE(3), tuned (same budget)=results/${p}_se3/gains.json"
done
