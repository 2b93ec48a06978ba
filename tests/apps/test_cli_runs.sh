#!/usr/bin/env bash
# The command line as a person meets it (issue 32): meaningless runs refused or
# warned about, runs continued (--resume, -n with a start), Ctrl-C at several
# points of a run, and what report.json and the output directory say.
# Usage: test_cli_runs.sh PATH/TO/opd
source "$(dirname "$0")/cli_test_lib.sh" "$1"
here=$(cd "$(dirname "$0")" && pwd)
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
# json FILE EXPR: prints the Python expression EXPR of the parsed file r.
json() { "$python" -c "import json, sys; r = json.load(open(sys.argv[1])); print($2)" "$1"; }
rows() { echo $(($(wc -l < "$1") - 1)); }
quick="--position-iterations 1 --weight-iterations 1 --threads 1 --quiet"

# --- 2. Meaningless runs: an error, or a warning that names the cause.
expect 1 'rho "0" is 0 at all of 1000 sample points' -- "$opd" mesh -n 20 --rho 0 $quick -o "$work/bad"
[ ! -e "$work/bad/report.json" ] && pass || fail "--rho 0 wrote a report"
expect 1 'names z, but the domain is 2D' -- "$opd" mesh -n 20 --f "z^2" $quick -o "$work/bad"
expect 1 'names z' -- "$opd" mesh -n 20 --f "x^2" --rho "1+z" $quick -o "$work/bad"
# z inside a longer name is not z; the same formula in 3D is fine.
expect 0 "" -- "$opd" mesh -n 20 --f "x^2+y^2" --rho "1+0*x" $quick -o "$work/ok2"
expect 0 "" -- "$opd" mesh -n 12 --f "z^2+x^2" --domain box:0,1,0,1,0,1 --position-iterations 0 --weight-iterations 0 --threads 1 --quiet -o "$work/z3"
printf 'x,y\n0.3,0.6\n0.7,0.2\n' > "$work/two.csv"
expect 1 'names z' -- "$opd" energy --sites "$work/two.csv" --f "z" --domain box:0,1,0,1
# 1/x on [-1,1]^2: the integrand is not smooth across x = 0, the error estimate is most of E.
expect 0 "warning: .*quadrature error estimate.*--quadrature" -- "$opd" mesh -n 50 --f 1/x $quick -o "$work/inv"
[ "$(json "$work/inv/report.json" 'len(r["warnings"])')" = 1 ] && pass || fail "1/x: report.json warnings"
[ "$(json "$work/inv/report.json" 'r["energy_quadrature_error"] > 0.01 * r["energy"]')" = True ] && pass || fail "1/x: the warning's premise"
# A smooth f: no warning.
expect 0 "" -- "$opd" mesh -n 20 --f x4y4 $quick -o "$work/smooth"
grep -q warning "$work/err" && fail "x4y4 warned: $(cat "$work/err")" || pass
[ "$(json "$work/smooth/report.json" 'len(r["warnings"])')" = 0 ] && pass || fail "x4y4: report.json warnings"
# opd cells: a site outside the domain is refused as opd mesh --sites refuses it.
printf 'x,y\n0.5,0.5\n1.5,0.5\n' > "$work/outside.csv"
expect 1 "outside.csv: site 2 of 2 (1.5, 0.5) lies outside the domain's bounding box" -- "$opd" cells --sites "$work/outside.csv" --domain box:0,1,0,1
expect 1 "outside.csv: start site 2 of 2 (1.5, 0.5) lies outside the domain's bounding box" -- "$opd" mesh --sites "$work/outside.csv" --f x2y2 --domain box:0,1,0,1 $quick -o "$work/bad"
# opd cells -o c.vtu: refused (it writes CSV), and no such file.
expect 1 "opd cells writes CSV" -- "$opd" cells --sites "$work/two.csv" --domain box:0,1,0,1 -o "$work/c.vtu"
[ ! -e "$work/c.vtu" ] && pass || fail "cells -o c.vtu wrote a file"
expect 0 "" -- "$opd" cells --sites "$work/two.csv" --domain box:0,1,0,1 -o "$work/c.csv"
[ "$(head -1 "$work/c.csv")" = "site,empty,measure,cx,cy,neighbors" ] && pass || fail "cells -o c.csv"

# --- 3. Continuing a run.
expect 0 "" -- "$opd" mesh -n 40 --f x4y4 --domain box:0,2,0,1 --lambda 0.3 $quick -o "$work/a"
# --resume: the report's f, domain and options, its sites; the objective no higher.
expect 0 "" -- "$opd" mesh --resume "$work/a" $quick -o "$work/b"
[ "$(json "$work/b/report.json" 'r["f"], r["domain"], r["n_sites"], r["init"], r["options"]["--lambda"]')" = "x4y4 box:0,2,0,1 40 sites ['0.3']" ] \
  && pass || fail "--resume settings: $(json "$work/b/report.json" 'r["f"], r["domain"], r["n_sites"], r["options"]')"
[ "$(json "$work/b/report.json" 'r["resumed_from"]')" = "$work/a" ] && pass || fail "resumed_from"
objective() { json "$1/report.json" 'r["objective_energy"]'; }
awk "BEGIN { exit !($(objective "$work/b") <= $(objective "$work/a") * (1 + 1e-9)) }" && pass || fail "--resume raised the objective"
# Given options win over the report's.
expect 0 "" -- "$opd" mesh --resume "$work/a" --lambda 0.1 $quick -o "$work/b2"
[ "$(json "$work/b2/report.json" 'r["options"]["--lambda"]')" = "['0.1']" ] && pass || fail "--resume: a given option wins"
# Grow and shrink a start to n sites: every site of the file, no empty cell.
expect 0 "" -- "$opd" mesh --resume "$work/a" -n 70 $quick -o "$work/grow"
[ "$(rows "$work/grow/sites.csv")" = 70 ] && [ "$(json "$work/grow/report.json" 'r["n_sites"], r["n_empty"], r["start_resized"]')" = "70 0 40 -> 70" ] \
  && pass || fail "grow to 70: $(json "$work/grow/report.json" 'r["n_sites"], r["n_empty"]')"
"$python" "$here/check_mesh_files.py" "$work/grow" 2 > "$work/check" 2>&1 && pass || fail "grown mesh files: $(cat "$work/check")"
expect 0 "" -- "$opd" mesh --sites "$work/a/sites.csv" -n 1e1 --f x4y4 --domain box:0,2,0,1 $quick -o "$work/shrink"
[ "$(rows "$work/shrink/sites.csv")" = 10 ] && [ "$(json "$work/shrink/report.json" 'r["n_sites"], r["n_empty"]')" = "10 0" ] \
  && pass || fail "shrink to 10"
"$python" "$here/check_mesh_files.py" "$work/shrink" 2 > "$work/check" 2>&1 && pass || fail "shrunk mesh files: $(cat "$work/check")"
# --sites without --f: refused, unless a report.json beside the file says what it was.
cp "$work/a/sites.csv" "$work/lonely.csv"
expect 1 "without --f" -- "$opd" mesh --sites "$work/lonely.csv" $quick -o "$work/bad"
[ ! -e "$work/bad/report.json" ] && pass || fail "--sites without --f wrote a report"
expect 0 "" -- "$opd" mesh --sites "$work/a/sites.csv" $quick -o "$work/beside"
[ "$(json "$work/beside/report.json" 'r["f"], r["domain"]')" = "x4y4 box:0,2,0,1" ] && pass || fail "--sites with a report beside"
expect 1 "cannot read" -- "$opd" mesh --resume "$work/nowhere" $quick -o "$work/bad"
printf '{"x": 1}' > "$work/notreport.json"; mkdir -p "$work/notreport"; cp "$work/notreport.json" "$work/notreport/report.json"
expect 1 'has no "f"' -- "$opd" mesh --resume "$work/notreport" $quick -o "$work/bad"
# -n: any number notation of a whole number; not a fraction.
expect 2 "not a whole number" -- "$opd" mesh -n 2.5 -o "$work/bad"
expect 2 "not a whole number" -- "$opd" mesh -n 0 -o "$work/bad"

# --- 4. Ctrl-C at several points: exit 130 within the limit, whole files, the best so far.
# The limit (issue 32: at most 2 s) counts from the signal; OPD_CANCEL_LIMIT
# raises it for slow builds (sanitizers). Measured on 2 cores: 0.1-0.5 s.
limit=${OPD_CANCEL_LIMIT:-2}
# read_back DIR: cells.vtu through meshio (a real client), against report.json:
# the cell count, and the sum of the cells' "error" = the energy the report
# gives for them (the reference rule's, or after a cancel the working rule's).
read_back() {
  [ -x /usr/bin/python3 ] && /usr/bin/python3 -c "import meshio" 2>/dev/null || return 0
  /usr/bin/python3 - "$1" <<'PY'
import json, sys, meshio
d = sys.argv[1]
r = json.load(open(d + "/report.json"))
m = meshio.read(d + "/cells.vtu")
cells = sum(len(b.data) for b in m.cells)
error = sum(float(v) for block in m.cell_data["error"] for v in block)
energy = r["energy"] if r["energy"] is not None else r["objective_energy"]
ok = cells == r["mesh"]["cells"] and abs(error - energy) <= 1e-9 * abs(energy)
ok &= (r["energy"] is None) == ("not_computed" in r)
if not ok:
    print("meshio: %d cells (report %d), error sum %r, energy %r" % (cells, r["mesh"]["cells"], error, energy))
sys.exit(0 if ok else 1)
PY
}
# whole NAME DIM_MEASURE: every file of the run whole (report.json parses, its
# files exist, sites.csv has n_sites rows, check_mesh_files.py, meshio), no temporary left.
whole() {
  local name="$1" measure="$2" n
  n=$(json "$work/$name/report.json" 'r["n_sites"]') || { fail "$name: report.json does not parse"; return; }
  [ "$(rows "$work/$name/sites.csv")" = "$n" ] && pass || fail "$name: sites.csv rows"
  [ "$(json "$work/$name/report.json" 'all(__import__("os").path.isfile(sys.argv[1].rsplit("/", 1)[0] + "/" + f) for f in r["files"])')" = True ] \
    && pass || fail "$name: a file report.json lists is missing"
  "$python" "$here/check_mesh_files.py" "$work/$name" "$measure" > "$work/check" 2>&1 && pass || fail "$name files: $(cat "$work/check")"
  read_back "$work/$name" > "$work/check" 2>&1 && pass || fail "$name cells.vtu through meshio: $(cat "$work/check")"
  ls "$work/$name" | grep -q tmp && fail "$name left a temporary file" || pass
}
# interrupt NAME PATTERN_IN_STDERR EXTRA_DELAY ARGS...: starts opd mesh, sends
# SIGINT once PATTERN appeared (NONE: at once) and DELAY passed; sets $took
# (seconds from the signal to the exit) and $got (exit status), or got=ended
# if the run had ended before the signal.
interrupt() {
  local name="$1" pattern="$2" delay="$3"; shift 3
  "$opd" mesh "$@" -o "$work/$name" > /dev/null 2> "$work/$name.err" &
  local pid=$!
  if [ "$pattern" != NONE ]; then
    for _ in $(seq 2400); do grep -q -- "$pattern" "$work/$name.err" 2>/dev/null && break; sleep 0.02; done
  fi
  sleep "$delay"
  local t0 t1
  t0=$(date +%s.%N)
  if ! kill -INT "$pid" 2>/dev/null; then wait "$pid"; got=ended; took=0; return; fi
  wait "$pid"; got=$?
  t1=$(date +%s.%N)
  took=$(awk "BEGIN { printf \"%.2f\", $t1 - $t0 }")
  echo "  SIGINT $name: exit $got after $took s"
  awk "BEGIN { exit !($took < $limit) }" && pass || fail "SIGINT $name: $took s to exit (limit $limit s)"
}
cancel_at() {  # NAME PATTERN_IN_STDERR EXTRA_DELAY DIM_MEASURE CHECK ARGS...: CHECK a Python expression of report.json r
  local name="$1" pattern="$2" delay="$3" measure="$4" check="$5"; shift 5
  interrupt "$name" "$pattern" "$delay" "$@"
  if [ "$got" = ended ]; then fail "SIGINT $name: the run ended before the signal"; return; fi
  [ "$got" = 130 ] && pass || fail "SIGINT $name: exit $got: $(tail -2 "$work/$name.err")"
  if [ -f "$work/$name/report.json" ]; then
    [ "$(json "$work/$name/report.json" 'r["cancelled"], r["energy"], r["not_computed"][:11]')" = "True None interrupted" ] \
      && pass || fail "SIGINT $name: not cancelled, or a reference energy after all"
    local n requested
    n=$(json "$work/$name/report.json" 'r["n_sites"]')
    requested=$(json "$work/$name/report.json" 'r["n_requested"]')
    [ "$(json "$work/$name/report.json" 'r["cancelled_at"]')" = "$n of $requested requested sites" ] && pass || fail "SIGINT $name: cancelled_at"
    whole "$name" "$measure"
    grep -q "$n of $requested requested sites" "$work/$name.err" && pass || fail "SIGINT $name: stderr says how many"
    if [ "$check" != - ]; then
      [ "$(json "$work/$name/report.json" "$check")" = True ] && pass || fail "SIGINT $name: $check: $(json "$work/$name/report.json" 'r["stages"]')"
    fi
  else
    # Only before the first batch existed: then nothing is written, and it says so.
    grep -q "nothing written" "$work/$name.err" && pass || fail "SIGINT $name: no report.json: $(tail -2 "$work/$name.err")"
  fi
}
big="-n 2000 --threads 1"
cancel_at init NONE 0.8 4 - $big                                # inside the initialization's searches
cancel_at positions "init *done" 0.3 4 - $big                   # inside a Monte-Carlo trial
cancel_at weights "positions  *done" 0.2 4 - $big               # inside a positions+weights trial
cancel_at threads2 "init *done" 0.3 4 - -n 2000 --threads 2     # the trial race on two threads
cancel_at cube "init *done" 0.2 8 - -n 600 --f fig15 --domain box:-1,1,-1,1,-1,1 --threads 1
# Inside the Lloyd iterations: of the metric initialization (its stage then has
# only the first diagram: no search began), of the baselines (fewer iterations
# than the 100 asked for; the tolerance 1e-10 is not reached).
# (30,000 sites, signalled 0.3 s after the start: on two threads of an idle
# host the metric initialization's Lloyd iterations end about 1.3 s after it,
# CVT's 100 at about 1.1 s. A signal before them is fine too (nothing written,
# or no iteration yet), one after them is not, and a busy host only stretches them.)
cancel_at metric NONE 0.3 4 'r["stages"][0]["name"] == "init" and r["stages"][0]["evaluations"] == 1 and r["init"] == "metric"' \
  -n 30000 --init metric --threads 2
for method in ovt cvt; do
  cancel_at $method NONE 0.3 4 'r["lloyd_iterations"] < 100' -n 30000 --method $method --threads 2
done
# During the analysis and the writing of a finished run (0 iterations from
# 20,000 sites): exit 130 too, every file whole, "cancelled" false (the
# optimization was not cut), the reference energy computed only if the signal
# came after it.
"$python" -c "
import random
random.seed(5)
print('x,y')
for _ in range(20000): print('%.17g,%.17g' % (random.uniform(-1, 1), random.uniform(-1, 1)))" > "$work/random20k.csv"
writing="--sites $work/random20k.csv --f aniso100 --position-iterations 0 --weight-iterations 0 --no-polish --threads 2"
interrupt writing "start *done" 0 $writing
if [ "$got" = ended ]; then
  echo "  SIGINT writing: not hit (the run ended first)"
else
  [ "$got" = 130 ] && pass || fail "SIGINT writing: exit $got: $(tail -2 "$work/writing.err")"
  if [ -f "$work/writing/report.json" ]; then
    [ "$(json "$work/writing/report.json" 'r["cancelled"]')" = False ] && pass || fail "SIGINT writing: cancelled"
    whole writing 4
  fi
fi
# A second Ctrl-C quits at once (exit 130), no temporary left, every file whole or absent.
"$opd" mesh $writing -o "$work/twice" > /dev/null 2> "$work/twice.err" &
pid=$!
for _ in $(seq 1000); do grep -q "start *done" "$work/twice.err" 2>/dev/null && break; sleep 0.02; done
kill -INT $pid 2>/dev/null; sleep 0.05; t0=$(date +%s.%N); kill -INT $pid 2>/dev/null
wait $pid; got=$?; t1=$(date +%s.%N)
took=$(awk "BEGIN { printf \"%.2f\", $t1 - $t0 }")
echo "  second SIGINT: exit $got after $took s"
[ "$got" = 130 ] && pass || fail "second SIGINT: exit $got"
awk "BEGIN { exit !($took < 0.5 * $limit) }" && pass || fail "second SIGINT: $took s to exit"
ls "$work/twice" | grep -q tmp && fail "second SIGINT left a temporary file: $(ls "$work/twice")" || pass
if [ -f "$work/twice/report.json" ]; then whole twice 4
else
  [ ! -f "$work/twice/sites.csv" ] || [ "$(rows "$work/twice/sites.csv")" = 20000 ] && pass || fail "second SIGINT: sites.csv half written"
  [ ! -f "$work/twice/cells.vtu" ] || "$python" -c "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])" "$work/twice/cells.vtu" \
    && pass || fail "second SIGINT: cells.vtu half written"
fi
# A cancelled run continues to the n it asked for.
if [ -f "$work/init/report.json" ]; then
  expect 0 "" -- "$opd" mesh --resume "$work/init" --lbfgs-iterations 20 --position-iterations 0 --weight-iterations 0 --no-polish --threads 1 --quiet -o "$work/continued"
  [ "$(json "$work/continued/report.json" 'r["n_sites"], r["cancelled"]')" = "2000 False" ] && pass || fail "resume of a cancelled run"
fi

# --- 1. Waiting threads sleep: without OMP_WAIT_POLICY opd runs itself again with
# PASSIVE (read back from the running process's environment); a user's value stays.
environ_of() {  # VALUE_OR_UNSET: prints OMP_WAIT_POLICY as the running opd sees it
  if [ "$1" = unset ]; then env -u OMP_WAIT_POLICY "$opd" mesh -n 3000 --threads 1 --quiet -o "$work/env" 2> /dev/null & else
    OMP_WAIT_POLICY="$1" "$opd" mesh -n 3000 --threads 1 --quiet -o "$work/env" 2> /dev/null & fi
  local pid=$! seen=""
  for _ in $(seq 100); do
    seen=$(tr '\0' '\n' < /proc/$pid/environ 2>/dev/null | grep '^OMP_WAIT_POLICY=' || true)
    [ -n "$seen" ] && [ "$(readlink /proc/$pid/exe 2>/dev/null)" = "$opd" ] && [ "$1" != unset -o "$seen" = OMP_WAIT_POLICY=PASSIVE ] && break
    sleep 0.05
  done
  kill -KILL "$pid" 2> /dev/null; wait "$pid" 2> /dev/null
  echo "$seen"
}
if [ -r /proc/self/environ ]; then
  [ "$(environ_of unset)" = OMP_WAIT_POLICY=PASSIVE ] && pass || fail "OMP_WAIT_POLICY unset: the run does not see PASSIVE"
  [ "$(environ_of ACTIVE)" = OMP_WAIT_POLICY=ACTIVE ] && pass || fail "a user's OMP_WAIT_POLICY=ACTIVE was replaced"
fi

# --- 6. report.json and the output directory.
expect 0 "" -- "$opd" mesh -n 30 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/t"
[ "$(json "$work/t/report.json" 'r["threads"] >= 1')" = True ] && pass || fail "threads: $(json "$work/t/report.json" 'r["threads"]')"
expect 0 "" -- "$opd" mesh -n 30 --position-iterations 1 --weight-iterations 1 --threads 2 --quiet -o "$work/t2"
[ "$(json "$work/t2/report.json" 'r["threads"]')" = 2 ] && pass || fail "--threads 2 reported"
# The Lloyd stage of a baseline: its own time (most of the run) and its diagrams.
for method in cvt ovt; do
  expect 0 "" -- "$opd" mesh -n 200 --method $method --f x2y2 --threads 1 --quiet -o "$work/$method"
  [ "$(json "$work/$method/report.json" 'r["stages"][0]["seconds"] > 0.3 * r["total_seconds"] and r["stages"][0]["evaluations"] > r["lloyd_iterations"]')" = True ] \
    && pass || fail "$method lloyd stage: $(json "$work/$method/report.json" 'r["stages"], r["total_seconds"], r["lloyd_iterations"]')"
done
# Reusing a directory: a 3D run's pictures go when a 2D run follows; a file of the user's stays.
expect 0 "" -- "$opd" mesh -n 12 --f fig15 --domain box:0,1,0,1,0,1 --position-iterations 0 --weight-iterations 0 --threads 1 --quiet -o "$work/reuse"
[ -f "$work/reuse/cutaway.svg" ] && pass || fail "3D run: cutaway.svg"
echo "mine" > "$work/reuse/notes.txt"; echo "mine" > "$work/reuse/cells.csv"
expect 0 "" -- "$opd" mesh -n 20 $quick -o "$work/reuse"
[ ! -e "$work/reuse/cutaway.svg" ] && [ ! -e "$work/reuse/exterior.svg" ] && [ -f "$work/reuse/mesh.svg" ] && pass || fail "stale 3D pictures: $(ls "$work/reuse")"
[ "$(cat "$work/reuse/notes.txt")" = mine ] && [ "$(cat "$work/reuse/cells.csv")" = mine ] && pass || fail "a file opd does not own was touched"
[ "$(ls "$work/reuse" | sort | tr '\n' ' ')" = "$(json "$work/reuse/report.json" '" ".join(sorted(r["files"] + ["notes.txt", "cells.csv"]))') " ] \
  && pass || fail "directory = report files + the user's: $(ls "$work/reuse")"
# mesh.svg of many cells: no dark edges (each cell stroked in its own colour); of few: dark edges.
expect 0 "" -- "$opd" mesh -n 10000 --batches 1 --lbfgs-iterations 2 --position-iterations 0 --weight-iterations 0 --no-polish --quiet -o "$work/dense"
"$python" - "$work/dense/mesh.svg" "$work/t/mesh.svg" <<'PY' && pass || fail "mesh.svg edges by density"
import sys, xml.etree.ElementTree as ET
ns = "{http://www.w3.org/2000/svg}"
def dark_edges(path):
    for g in ET.parse(path).getroot().iter(ns + "g"):
        if g.find(ns + "polygon") is not None:
            return g.get("stroke") == "#1a1a1a", [p.get("stroke") == p.get("fill") for p in g.iter(ns + "polygon")]
dense, own = dark_edges(sys.argv[1])
sparse, _ = dark_edges(sys.argv[2])
sys.exit(0 if (not dense and all(own) and sparse) else 1)
PY

# --- 5. Help: groups, plain lines, no CLI11 decorations; opd fields.
expect 0 "" -- "$opd" mesh --help
for group in Problem: Sites: Schedule: Output: Performance:; do
  grep -q "^$group" "$work/out" && pass || fail "mesh --help lacks the group $group"
done
grep -E -q "INT|FLOAT|TEXT|Excludes|\{false\}|=1000|:>=" "$work/out" && fail "CLI11 artifacts in --help: $(grep -E "INT|FLOAT|TEXT|Excludes|\{false\}|=1000|:>=" "$work/out" | head -3)" || pass
grep -q "^  -n N .*default 1000" "$work/out" && pass || fail "-n's line: $(grep -- ' -n ' "$work/out")"
expect 0 "" -- "$opd" fields
# Every built-in the header documents, with its formula (typed here from builtin_fields.h).
while read -r name formula; do
  awk -v name="$name" -v formula="$formula" '$1 == name && $2 == formula { found = 1 } END { exit !found }' "$work/out" \
    && pass || fail "opd fields: $name $formula"
done <<'TABLE'
x2y2 x^2+y^2
aniso100 100*x^2+y^2
sincos sin(pi*(x+0.5))*cos(pi*y)
radial3 sqrt(x^2+y^2+z^2)
paper_density 1/((x^2+y^2)^2+0.001)
TABLE

finish
