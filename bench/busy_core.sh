#!/usr/bin/env bash
# opd mesh on a busy machine (issue 32): a busy loop holds one core while
# `opd mesh` runs with its default threads and with --threads 1, alternately;
# prints each time, the medians, their ratio and the load average. The claim:
# the default is not slower than --threads 1 by more than 20%.
# With --old it also times the behaviour before the fix (waiting threads spin:
# OPD_REEXEC=1 stops the re-exec that sets OMP_WAIT_POLICY=PASSIVE; two
# threads) -- slow, 8-16x in issue 32.
# Usage: bench/busy_core.sh PATH/TO/opd [RUNS] [--old]; OPD_BENCH_ARGS replaces the run's options.
set -u
opd=$1 runs=${2:-5} old=${3:-}
args=${OPD_BENCH_ARGS:--n 1000 --quiet}
work=$(mktemp -d)
busy_pid=
cleanup() { [ -n "$busy_pid" ] && kill "$busy_pid" 2> /dev/null; rm -rf "$work"; }
trap cleanup EXIT
# OMP_WAIT_POLICY must be unset: the default is what is measured.
unset OMP_WAIT_POLICY OMP_NUM_THREADS OPD_REEXEC
bash -c 'while :; do :; done' &
busy_pid=$!
sleep 1
time_run() {  # prints seconds of one opd mesh run with the given extra arguments
  local t0 t1
  t0=$(date +%s.%N)
  env "$@" > /dev/null 2>&1 || echo "run failed: $*" >&2
  t1=$(date +%s.%N)
  awk "BEGIN { printf \"%.3f\", $t1 - $t0 }"
}
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{ a[NR] = $1 } END { print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2) }'; }
default_times="" one_times="" old_times=""
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) cores; busy loop pid $busy_pid"
for i in $(seq "$runs"); do
  d=$(time_run "$opd" mesh $args -o "$work/default")
  t=$(time_run "$opd" mesh $args --threads 1 -o "$work/one")
  line="run $i: default threads $d s ($(grep -o '"threads": [0-9]*' "$work/default/report.json")), --threads 1 $t s"
  default_times="$default_times $d" one_times="$one_times $t"
  if [ "$old" = --old ]; then
    o=$(time_run OPD_REEXEC=1 "$opd" mesh $args --threads 2 -o "$work/old")
    old_times="$old_times $o"
    line="$line, before the fix (spinning, 2 threads) $o s"
  fi
  echo "$line"
done
md=$(echo "$default_times" | median) m1=$(echo "$one_times" | median)
echo "median: default $md s, --threads 1 $m1 s, ratio default / one thread $(awk "BEGIN { printf \"%.3f\", $md / $m1 }") (claim: <= 1.2)"
if [ "$old" = --old ]; then
  mo=$(echo "$old_times" | median)
  echo "median before the fix: $mo s, ratio to --threads 1 $(awk "BEGIN { printf \"%.2f\", $mo / $m1 }")"
fi
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
cmp -s "$work/default/sites.csv" "$work/one/sites.csv" && echo "sites.csv identical for both thread counts" || echo "sites.csv DIFFER between thread counts"
