#!/usr/bin/env bash
# The main job: set up, build, and run the paper's Fig. 5 sweep (every scheme x B = 1..6 x 10
# seeds x 200k episodes per phase) with the paper's parameters and with the best preset, then
# one experiment over DDS with the five real processes.
# Results: results/<preset>/{sweep.csv,training.csv,summary.txt,fig5.png}, results/dds/.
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
# The same learned agents as real processes over Cyclone DDS (loopback): our scheme at 1 bit,
# the best preset, 64 lanes; the result equals `saic-lab train` with the same seed and lanes.
echo "== the distributed system: pac, B = 1, best preset, 64 lanes, over DDS =="
"$root/launch/run-local.sh" --config "$root/launch/configs/best.pbtxt" --scheme pac --bits 1 \
  --seed 1 --lanes 64 --domain 7 --out "$out/dds"
echo "figures: $out/paper/fig5.png $out/best/fig5.png; DDS run: $out/dds/result.json"
