#!/usr/bin/env bash
# A/B comparison of two sets of `opd mesh` options over presets and seeds.
#
#   bench/compare_options.sh [-o OPD] [-s "SEEDS"] -a "A OPTIONS" -b "B OPTIONS" PRESET...
#
# Each (preset, seed) runs once with A and once with B, side by side, one
# thread each (results do not depend on the thread count; the two runs share
# the machine's load, so their time ratio means something on a busy host).
# Prints per run the final energy, the energy evaluations summed over the
# stages and the seconds, then per preset: mean energy ratio B / A, median
# evaluation and time ratios. Judge a change of the Monte-Carlo rules over 6+
# seeds: single runs scatter by several percent (Fig. 7 bimodally).
set -euo pipefail

opd=build/apps/opd
seeds="1 2 3 4 5 6"
a="" b=""
while getopts "o:s:a:b:" flag; do
  case "$flag" in
    o) opd=$OPTARG ;;
    s) seeds=$OPTARG ;;
    a) a=$OPTARG ;;
    b) b=$OPTARG ;;
    *) echo "usage: $0 [-o OPD] [-s SEEDS] -a A_OPTIONS -b B_OPTIONS PRESET..." >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -lt 1 ]; then echo "usage: $0 [-o OPD] [-s SEEDS] -a A_OPTIONS -b B_OPTIONS PRESET..." >&2; exit 2; fi
if [ ! -x "$opd" ]; then echo "$0: no opd binary at $opd (build first, or -o PATH)" >&2; exit 2; fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# energy evaluations seconds, from a report.json
summary() {
  awk '/^  "energy":/ { gsub(/,/, "", $2); e = $2 }
       /"evaluations":/ { gsub(/,/, "", $2); n += $2 }
       /^  "total_seconds":/ { gsub(/,/, "", $2); t = $2 }
       END { printf "%s %d %s\n", e, n, t }' "$1"
}

# With two CPUs or more and taskset, A and B run pinned to CPUs 0 and 1, swapped from one
# seed to the next: a slower CPU (a busy neighbour on the host) then slows both alike
# instead of one side (seen: B 1.3x slower than A for the same evaluations, unpinned).
pin=""
if command -v taskset > /dev/null && [ "$(nproc)" -ge 2 ]; then pin=yes; fi

run() {  # label preset seed options cpu -> $work/label-preset-seed.txt
  local out="$work/$1-$2-$3"
  local launch=()
  if [ -n "$pin" ]; then launch=(taskset -c "$5"); fi
  # shellcheck disable=SC2086  # the options are words
  OMP_WAIT_POLICY=PASSIVE "${launch[@]}" "$opd" mesh --preset "$2" --seed "$3" --threads 1 --quiet $4 -o "$out" 2> "$out.err" \
    || { echo "$1 $2 seed $3 failed: $(head -1 "$out.err")" >&2; return 1; }
  summary "$out/report.json" > "$out.txt"
}

echo "A: ${a:-(defaults)}"
echo "B: ${b:-(defaults)}"
printf '%-8s %5s  %-12s %7s %7s  %-12s %7s %7s\n' preset seed "E(A)" "evals" "s" "E(B)" "evals" "s"
for preset in "$@"; do
  for seed in $seeds; do
    cpu_a=$((seed % 2)); cpu_b=$((1 - cpu_a))
    run A "$preset" "$seed" "$a" "$cpu_a" & pa=$!
    run B "$preset" "$seed" "$b" "$cpu_b" & pb=$!
    wait $pa
    wait $pb
    read -r ea na ta < "$work/A-$preset-$seed.txt"
    read -r eb nb tb < "$work/B-$preset-$seed.txt"
    printf '%-8s %5s  %-12.6g %7d %7.2f  %-12.6g %7d %7.2f\n' "$preset" "$seed" "$ea" "$na" "$ta" "$eb" "$nb" "$tb"
    echo "$preset $ea $na $ta $eb $nb $tb" >> "$work/all"
  done
done
echo
echo "preset    runs  mean E(B)/E(A)  median evals(B)/evals(A)  median s(B)/s(A)"
awk '{ k = $1; r[k] += $5 / $2; c[k]++; n[k, c[k]] = $6 / $3; t[k, c[k]] = $7 / $4 }
     function median(arr, key, m,   i, j, v, x) {
       for (i = 1; i <= m; i++) v[i] = arr[key, i]
       for (i = 2; i <= m; i++) { x = v[i]; for (j = i - 1; j >= 1 && v[j] > x; j--) v[j + 1] = v[j]; v[j + 1] = x }
       return m % 2 ? v[(m + 1) / 2] : (v[m / 2] + v[m / 2 + 1]) / 2
     }
     END { for (k in c) printf "%-8s %5d  %14.4f  %24.3f  %16.3f\n", k, c[k], r[k] / c[k], median(n, k, c[k]), median(t, k, c[k]) }' \
  "$work/all" | sort
