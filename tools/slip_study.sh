#!/usr/bin/env bash
# Moves that slip: every scheme's exact J / J*(p) against the slip probability p, at B = 1 and 2,
# with the codebook limits of pac, SAIC and CIC (the proven bound above, the planner's best
# policy below) at one seed. Writes OUT/slip.csv (scheme,bits,slip,mean,sd,seeds),
# OUT/limits.csv (scheme,bits,slip,learned,planner,bound), OUT/table.md and OUT/slip.png.
# Usage: tools/slip_study.sh [--config launch/configs/slip.pbtxt] [--slips 0,0.05,0.1,0.15,0.2]
#                            [--seeds 10] [--threads 2] [--no-limits] [--out results/slip]
# The limits cost a planner run per scheme, width and p (about 25 s each at 8 x 8, where every
# evaluation is a Gauss-Seidel solve); --no-limits leaves them out. Progress goes to stderr.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
config=$root/launch/configs/slip.pbtxt slips=0,0.05,0.1,0.15,0.2 seeds=10 threads=2 limits=1
out=$root/results/slip
while (($#)); do
  case $1 in
    --config) config=$2; shift 2 ;;
    --slips) slips=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --no-limits) limits=0; shift ;;
    --out) out=$2; shift 2 ;;
    *)
      echo "usage: $0 [--config F] [--slips P,P,..] [--seeds N] [--threads T] [--no-limits] [--out DIR]" >&2
      exit 2
      ;;
  esac
done
lab=$root/build/tools/lab/saic-lab
[[ -x $lab ]] || "$root/tools/build.sh"
mkdir -p "$out"
start=$(date +%s)
echo "scheme,bits,slip,mean,sd,seeds" >"$out/slip.csv"
echo "scheme,bits,slip,learned,planner,bound" >"$out/limits.csv"
IFS=, read -r -a ps <<<"$slips"
for p in "${ps[@]}"; do
  echo "slip study: p = $p, sweep of $seeds seeds ($(($(date +%s) - start)) s)" >&2
  "$lab" sweep --config "$config" --slip "$p" --bits 1-2 --seeds "$seeds" --threads "$threads" \
    --quiet --out "$out/p$p" >/dev/null
  # J / J* per scheme and width: mean and sample sd over the seeds.
  awk -F, -v p="$p" 'NR > 1 { k = $1 "," $2; n[k]++; s[k] += $6; ss[k] += $6 * $6
      if (!(k in seen)) { seen[k] = 1; order[++m] = k } }
    END { for (i = 1; i <= m; i++) { k = order[i]; mu = s[k] / n[k]
      v = n[k] > 1 ? (ss[k] - n[k] * mu * mu) / (n[k] - 1) : 0; if (v < 0) v = 0
      split(k, f, ","); printf "%s,%s,%s,%.6f,%.6f,%d\n", f[1], f[2], p, mu, sqrt(v), n[k] } }' \
    "$out/p$p/sweep.csv" >>"$out/slip.csv"
  if ((limits)); then
    echo "slip study: p = $p, codebook limits at seed 1 ($(($(date +%s) - start)) s)" >&2
    t0=$(date +%s)
    "$lab" ceilings --config "$config" --slip "$p" --schemes pac,saic,cic --bits 1-2 --seed 1 \
      --restarts 0 --threads "$threads" --out "$out/p$p/limits" >/dev/null 2>&1
    awk -F, -v p="$p" 'NR > 1 { print $1 "," $2 "," p "," $4 "," $5 "," $6 }' \
      "$out/p$p/limits/ceilings.csv" >>"$out/limits.csv"
    echo "slip study: p = $p limits took $(($(date +%s) - t0)) s" >&2
  fi
done

# The table: J / J* per scheme, width and p; the limits beside pac, SAIC and CIC.
{
  echo "J / J*(p), mean +- sd over $seeds seeds (config $(basename "$config"))"
  echo
  printf '| scheme | B |'
  for p in "${ps[@]}"; do printf ' p=%s |' "$p"; done
  printf '\n|---|---|'
  for _ in "${ps[@]}"; do printf -- '---|'; done
  printf '\n'
  awk -F, -v list="$slips" '
    BEGIN { np = split(list, pl, ",") }
    NR > 1 { k = $1 "," $2; if (!(k in seen)) { seen[k] = 1; order[++m] = k }
      cell[k, $3 + 0] = sprintf("%.4f +- %.4f", $4, $5) }
    END { for (i = 1; i <= m; i++) { split(order[i], f, ",")
      printf "| %s | %s |", f[1], (f[2] == 0 ? "-" : f[2])
      for (j = 1; j <= np; j++) printf " %s |", cell[order[i], pl[j] + 0]
      printf "\n" } }' "$out/slip.csv"
  if ((limits)); then
    echo
    echo "Codebook limits at seed 1 (J / J*(p)): learned, planner (below: a policy the codebook allows), bound (above)"
    echo
    echo "| scheme | B | p | learned | planner | bound |"
    echo "|---|---|---|---|---|---|"
    awk -F, 'NR > 1 { printf "| %s | %s | %s | %.4f | %.4f | %.4f |\n", $1, $2, $3, $4, $5, $6 }' \
      "$out/limits.csv"
  fi
} >"$out/table.md"

# The figure: one panel per width, a line per scheme, pac's limits dashed. One data file per
# line (gnuplot breaks a line at every row it skips).
gp=$out/slip.gp
mkdir -p "$out/lines"
for b in 1 2; do
  for s in centralized full_information pac saic cic nocomm; do
    w=$b
    [[ $s == centralized || $s == full_information || $s == nocomm ]] && w=0
    awk -F, -v s="$s" -v w="$w" 'NR > 1 && $1 == s && $2 == w { print $3, $4, $5 }' \
      "$out/slip.csv" >"$out/lines/${s}_b$b.dat"
  done
  awk -F, -v b="$b" 'NR > 1 && $1 == "pac" && $2 == b { print $3, $5, $6 }' "$out/limits.csv" \
    >"$out/lines/pac_limits_b$b.dat"
done
{
  echo "set terminal pngcairo size 1200,480 font ',10' noenhanced"
  echo "set output '$out/slip.png'"
  echo "set multiplot layout 1,2 title 'J / J*(p) against the slip probability p ($(basename "$config"), $seeds seeds)'"
  echo "set key bottom left"
  echo "set xlabel 'p (a move slips)'"
  echo "set ylabel 'J / J*(p)'"
  echo "set yrange [0:1.05]"
  echo "set grid"
  for b in 1 2; do
    echo "set title 'B = $b'"
    plot="plot"
    for s in centralized full_information pac saic cic nocomm; do
      plot+=" '$out/lines/${s}_b$b.dat' using 1:2:3 with yerrorlines title '$s',"
    done
    if ((limits)); then
      plot+=" '$out/lines/pac_limits_b$b.dat' using 1:3 with lines dt 2 lc 'black' title 'pac bound (seed 1)',"
      plot+=" '$out/lines/pac_limits_b$b.dat' using 1:2 with lines dt 3 lc 'black' title 'pac planner (seed 1)',"
    fi
    echo "${plot%,}"
  done
  echo "unset multiplot"
} >"$gp"
gnuplot "$gp"
echo "slip study: wrote $out/slip.csv, $out/limits.csv, $out/table.md, $out/slip.png in $(($(date +%s) - start)) s" >&2
