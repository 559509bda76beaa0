#!/usr/bin/env bash
# The main job: set up, build, and run the paper's Fig. 5 sweep (every scheme x B = 1..6 x 10
# seeds x 200k episodes per phase) with the paper's parameters and with the best preset.
# Results: results/<preset>/{sweep.csv,training.csv,summary.txt,fig5.png}.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh"
"$root/tools/build.sh"
out=${SAIC_RESULTS:-$root/results}
lab="$root/build/tools/lab/saic-lab"
for preset in paper best; do
  echo "== saic-lab sweep, preset $preset =="
  "$lab" sweep --config "$root/launch/configs/$preset.pbtxt" --bits 1-6 --seeds 10 \
    --out "$out/$preset"
done
echo "figures: $out/paper/fig5.png $out/best/fig5.png"
