#!/usr/bin/env bash
# The main job: set up, build, and run the paper's pipeline over DDS with the five real
# processes (launch/pipeline.sh): centralized Q-learning, SAIC codebooks for B = 1, 2, 3,
# decentralized learning for each B and greedy execution, 200k episodes per phase, best preset,
# 64 lanes; then every scheme in-process for comparison. It shows its progress and ends with
# the result table and figures: results/pipeline/{table.txt,pipeline.png,lab/fig5.png,dds/}.
# Extra arguments go to launch/pipeline.sh (e.g. --scheme pac, --rate-set "1 2").
# The paper's whole Fig. 5 (every scheme x B = 1..6 x 10 seeds): see the README (saic-lab sweep).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh"
"$root/tools/build.sh"
out=${SAIC_RESULTS:-$root/results}
"$root/launch/pipeline.sh" --build "${SAIC_BUILD_DIR:-$root/build}" --out "$out/pipeline" "$@"
