#!/usr/bin/env bash
# The paper's pipeline over DDS, end to end, with the five real processes: phase 1 centralized
# Q-learning (200k episodes of the best preset by default), SAIC codebooks for every B of the
# rate set, phase 2 for each B, greedy execution; then the same schemes in-process
# (saic-lab sweep, one seed, the same lanes) for the comparison, a result table and figures.
#   launch/pipeline.sh [--config F] [--scheme saic] [--rate-set "1 2 3"] [--lanes 64]
#                      [--episodes K] [--seed 1] [--domain 7] [--out DIR] [--build DIR]
# Results in DIR (default results/pipeline): dds/ (the distributed run: logs, result.json,
# Q-tables and codebooks), lab/ (sweep.csv, summary.txt, fig5.png), table.txt, pipeline.png.
# The exit code is non-zero if the run failed or if a distributed objective differs from the
# in-process one for the same seed and lanes.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
config="$root/launch/configs/best.pbtxt" scheme=saic rate_set="1 2 3" lanes=64 episodes=""
seed=1 domain=7 out="$root/results/pipeline" build="${SAIC_BUILD_DIR:-$root/build}"
while (($#)); do
  case $1 in
    --config) config=$2; shift 2 ;;
    --scheme) scheme=$2; shift 2 ;;
    --rate-set) rate_set=$2; shift 2 ;;
    --lanes) lanes=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "pipeline.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
case $scheme in saic|cic|pac) ;; *) echo "pipeline.sh: --scheme saic, cic or pac" >&2; exit 2 ;; esac
rm -rf "$out/dds" "$out/lab"
mkdir -p "$out"
read -ra widths <<<"$rate_set"
top=${widths[0]}
for b in "${widths[@]}"; do ((b > top)) && top=$b; done
ep=()
[[ -n $episodes ]] && ep=(--episodes "$episodes")
t0=$(date +%s)

echo "== 1/2 the distributed system: $scheme, B in {$rate_set}, $lanes lanes, seed $seed ($(basename "$config"))"
"$root/launch/run-local.sh" --build "$build" --config "$config" --scheme "$scheme" --bits "$top" \
  --rate-set "$rate_set" --lanes "$lanes" --seed "$seed" --domain "$domain" --out "$out/dds" \
  "${ep[@]}" --progress
t1=$(date +%s)

echo "== 2/2 in-process, for comparison: saic-lab sweep, every scheme, B in {$rate_set}, seed 1..$seed"
bits=$(tr ' ' ',' <<<"$rate_set")
"$build/tools/lab/saic-lab" sweep --config "$config" --bits "$bits" --seeds "$seed" \
  --lanes "$lanes" "${ep[@]}" --out "$out/lab" --quiet >"$out/lab.log" 2>&1 ||
  { echo "pipeline.sh: saic-lab sweep failed: $(tail -n 3 "$out/lab.log")" >&2; exit 1; }
t2=$(date +%s)

# The distributed objectives per B, from the coordinator's log: "<scheme> B = b: J = x" for the
# rate set's other widths, the result line for the top one.
log="$out/dds/coordinator.log"
optimum=$(grep -oE 'J\* [0-9.]+' "$out/dds/coordinator.log" | tail -1 | cut -d' ' -f2 || true)
[[ -n $optimum ]] || optimum=$(awk -F, '$1 == "centralized" { print $5; exit }' "$out/lab/sweep.csv")
{
  printf 'objective J of the greedy policies, exact; J* = %s\n' "$optimum"
  printf '%-12s %4s  %12s %8s  %12s %8s  %s\n' scheme B "J over DDS" "J/J*" "J saic-lab" "J/J*" "same"
} >"$out/table.txt"
mismatch=0
for b in "${widths[@]}"; do
  if ((b == top)); then
    dds=$(grep -oE 'objective [0-9.]+' "$log" | tail -1 | cut -d' ' -f2)
  else
    dds=$(grep -oE "$scheme B = $b: J = [0-9.]+" "$log" | tail -1 | awk '{ print $NF }')
  fi
  # The lab's mean over seeds 1..seed; with one seed it is that run's objective.
  lab=$(awk -F, -v s="$scheme" -v b="$b" -v k="$seed" '$1 == s && $2 == b && $3 == k { print $5 }' "$out/lab/sweep.csv")
  same=$(awk -v a="$dds" -v c="$lab" 'BEGIN { d = a - c; if (d < 0) d = -d; print (a != "" && c != "" && d < 5e-7) ? "yes" : "NO" }')
  [[ $same == yes ]] || mismatch=1
  awk -v s="$scheme" -v b="$b" -v a="$dds" -v c="$lab" -v o="$optimum" -v m="$same" \
    'BEGIN { printf "%-12s %4d  %12.6f %8.4f  %12.6f %8.4f  %s\n", s, b, a, a / o, c, c / o, m }' >>"$out/table.txt"
done
{
  echo
  echo "in-process, every scheme (saic-lab sweep, seed 1..$seed, $lanes lanes):"
  sed -n '3,$p' "$out/lab/summary.txt" | cut -d'|' -f1
} >>"$out/table.txt"

# Figure: J/J* per B, the distributed run beside the in-process schemes.
dds_norm=$(awk -v s="$scheme" '$1 == s && NF == 7 { printf "%s=%s ", $2, $4 }' "$out/table.txt")
awk -F, -v s="$scheme" -v k="$seed" -v dds="$dds_norm" '
  BEGIN { n = split(dds, kv, " "); for (i = 1; i <= n; i++) { split(kv[i], p, "="); d[p[1]] = p[2] } }
  NR > 1 && $3 == k && $2 > 0 { v[$2, $1] = $6; if ($2 + 0 > nb) nb = $2 + 0 }
  END { for (b = 1; b <= nb; b++) if (b in d) printf "%d %s %s %s %s\n", b, d[b], v[b, "saic"], v[b, "cic"], v[b, "pac"] }' \
  "$out/lab/sweep.csv" >"$out/pipeline.dat"
gnuplot <<GP
set terminal pngcairo size 900,540 font "sans,11"
set output "$out/pipeline.png"
set title "$scheme over DDS (5 processes, $lanes lanes) and in-process, $(basename "$config" .pbtxt) preset"
set ylabel "J / J* (exact)"
set xlabel "bits per message B"
set yrange [0:1.1]
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set key top left
set grid ytics
plot "$out/pipeline.dat" using 2:xtic(1) title "$scheme over DDS" lc rgb "#d62728", \
     "" using 3 title "saic (lab)" lc rgb "#1f77b4", \
     "" using 4 title "cic (lab)" lc rgb "#ff7f0e", \
     "" using 5 title "pac (lab)" lc rgb "#2ca02c"
GP

echo
cat "$out/table.txt"
echo
echo "distributed run $((t1 - t0)) s, in-process sweep $((t2 - t1)) s"
echo "figures: $out/pipeline.png $out/lab/fig5.png; files: $out/dds/result.json $out/table.txt"
if ((mismatch)); then
  echo "pipeline.sh: a distributed objective differs from saic-lab's for the same seed and lanes" >&2
  exit 1
fi
