#!/usr/bin/env bash
# Runs the opd binary on small inputs and checks its outputs and error paths.
# Usage: test_cli.sh PATH/TO/opd
set -u
opd="$1"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0 passes=0
pass() { passes=$((passes + 1)); }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect CODE PATTERN -- command...: exit code and a pattern in stderr.
expect() {
  local code="$1" pattern="$2"; shift 3
  "$@" > "$work/out" 2> "$work/err"
  local got=$?
  if [ "$got" != "$code" ]; then fail "$* exited $got, expected $code: $(head -3 "$work/err")"; return; fi
  if [ -n "$pattern" ] && ! grep -q -- "$pattern" "$work/err"; then
    fail "$*: stderr lacks '$pattern': $(head -3 "$work/err")"; return
  fi
  pass
}

# A 3x3 lattice in the unit square: every cell is a 1/9 square.
printf 'x,y\n' > "$work/grid.csv"
for i in 0 1 2; do for j in 0 1 2; do
  awk "BEGIN { printf \"%.17g,%.17g\\n\", ($i + 0.5) / 3, ($j + 0.5) / 3 }" >> "$work/grid.csv"
done; done
expect 0 "cells: 9, empty: 0" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,0,1 -o "$work/cells.csv"
[ "$(head -1 "$work/cells.csv")" = "site,empty,measure,cx,cy,neighbors" ] && pass || fail "cells header"
[ "$(wc -l < "$work/cells.csv")" = 10 ] && pass || fail "one row per site"
awk -F, 'NR > 1 { s += $3; if ($3 < 1/9 - 1e-12 || $3 > 1/9 + 1e-12) bad = 1 }
  END { exit !(s > 1 - 1e-12 && s < 1 + 1e-12 && !bad) }' "$work/cells.csv" && pass || fail "cell areas"
# The centre cell (site 4) touches exactly sites 1, 3, 5, 7 along edges (corners have zero length).
[ "$(awk -F, '$1 == 4 { print $6 }' "$work/cells.csv")" = "1;3;5;7" ] && pass || fail "neighbours of the centre: $(awk -F, '$1 == 4' "$work/cells.csv")"
ls "$work" | grep -q tmp && fail "temporary file left behind" || pass

# 3D with weights: two sites split the cube at x = 0.5 + (w0 - w1) / (2 * 0.5) = 0.6.
printf 'x,y,z,w\n0.25,0.5,0.5,0.05\n0.75,0.5,0.5,-0.05\n' > "$work/two.csv"
expect 0 "cells: 2" -- "$opd" cells --sites "$work/two.csv" --domain box:0,1,0,1,0,1 -o "$work/two_cells.csv"
awk -F, 'NR == 2 { exit !($3 > 0.6 - 1e-12 && $3 < 0.6 + 1e-12 && $7 == "1") }' "$work/two_cells.csv" && pass || fail "weighted split: $(cat "$work/two_cells.csv")"
expect 0 "cells: 2" -- "$opd" cells --sites "$work/two.csv" --domain ball:0.5,0.5,0.5,0.5,1
expect 0 "" -- "$opd" cells --sites "$work/grid.csv" --domain disk:0.5,0.5,0.5,32 --threads 2

# Usage errors: exit 2.
expect 2 "" -- "$opd"
expect 2 "domain" -- "$opd" cells --sites "$work/grid.csv"
expect 2 "" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,0,1 --bogus
expect 2 "" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,0,1 --threads -3
expect 0 "" -- "$opd" --help
expect 0 "" -- "$opd" --version

# Runtime errors: exit 1 with a message naming the problem.
expect 1 "unknown kind" -- "$opd" cells --sites "$work/grid.csv" --domain sphere:0,0,1
expect 1 "not a finite number" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,zero,1
expect 1 "axis 1" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,1,0
expect 1 "radius" -- "$opd" cells --sites "$work/grid.csv" --domain disk:0,0,-1
expect 1 "2D but domain" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,0,1,0,1
expect 1 "cannot read sites file" -- "$opd" cells --sites "$work/missing.csv" --domain box:0,1,0,1
printf 'x,y\n0.1,0.2\n0.3,oops\n' > "$work/bad.csv"
expect 1 "bad.csv:3: column y" -- "$opd" cells --sites "$work/bad.csv" --domain box:0,1,0,1
printf 'x,y\n0.1,0.2\n0.3\n' > "$work/short.csv"
expect 1 "short.csv:3: expected 2 values" -- "$opd" cells --sites "$work/short.csv" --domain box:0,1,0,1
printf 'a,b\n' > "$work/header.csv"
expect 1 "header.csv:1: header" -- "$opd" cells --sites "$work/header.csv" --domain box:0,1,0,1
printf 'x,y\n' > "$work/empty.csv"
expect 1 "no sites" -- "$opd" cells --sites "$work/empty.csv" --domain box:0,1,0,1
printf 'x,y\nnan,0.5\n' > "$work/nan.csv"
expect 1 "not a finite number" -- "$opd" cells --sites "$work/nan.csv" --domain box:0,1,0,1
expect 1 "cannot write" -- "$opd" cells --sites "$work/grid.csv" --domain box:0,1,0,1 -o "$work/no/such/dir/out.csv"

# opd energy: one site in the unit square, f = x^2: E = 1/180 (best fit 1/3 + (x - 1/2)).
printf 'x,y\n0.3,0.6\n' > "$work/one.csv"
expect 0 "" -- "$opd" energy --sites "$work/one.csv" --f "x^2" --domain box:0,1,0,1 --gradient "$work/grad.csv"
awk -F': ' '/"energy"/ { gsub(",", "", $2); e = $2 } /"n_cells"/ { c = $2 } /"gradient_norm"/ { g = $2 }
  END { d = e - 1/180; exit !(d < 1e-15 && d > -1e-15 && c + 0 == 1 && g + 0 == 0) }' "$work/out" \
  && pass || fail "energy JSON: $(cat "$work/out")"
[ "$(head -1 "$work/grad.csv")" = "site,gx,gy,gw" ] && [ "$(wc -l < "$work/grad.csv")" = 2 ] && pass || fail "gradient CSV"
expect 0 "" -- "$opd" energy --sites "$work/two.csv" --f fig15 --rho "1 + x^2" --domain box:0,1,0,1,0,1 --gradient "$work/grad3.csv"
[ "$(head -1 "$work/grad3.csv")" = "site,gx,gy,gz,gw" ] && pass || fail "3D gradient CSV header"
expect 1 "position 4" -- "$opd" energy --sites "$work/one.csv" --f "x^2+*y" --domain box:0,1,0,1
expect 1 "f = .*nan.* at (" -- "$opd" energy --sites "$work/one.csv" --f "log(x-0.5)" --domain box:0,1,0,1
expect 1 "negative" -- "$opd" energy --sites "$work/one.csv" --f "x^2" --rho "x-0.5" --domain box:0,1,0,1
expect 1 "unknown" -- "$opd" energy --sites "$work/one.csv" --f "builtin:nosuch" --domain box:0,1,0,1
expect 2 "" -- "$opd" energy --sites "$work/one.csv" --domain box:0,1,0,1
expect 2 "" -- "$opd" energy --sites "$work/one.csv" --f x --domain box:0,1,0,1 --quadrature 0

# opd mesh: files of the contract, energy equal to a fresh evaluation of the written sites.
expect 0 "" -- "$opd" mesh -n 40 --f aniso100 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/mesh"
[ "$(head -1 "$work/mesh/sites.csv")" = "x,y,w" ] && [ "$(wc -l < "$work/mesh/sites.csv")" = 41 ] && pass || fail "mesh sites.csv"
for key in dim n_sites n_empty energy f rho domain seed method stages total_seconds threads version; do
  grep -q "\"$key\"" "$work/mesh/report.json" && pass || fail "report.json lacks $key"
done
reported=$(awk -F': ' '/^  "energy"/ { gsub(",", "", $2); print $2 }' "$work/mesh/report.json")
"$opd" energy --sites "$work/mesh/sites.csv" --f aniso100 --domain box:-1,1,-1,1 > "$work/e.json"
fresh=$(awk -F': ' '/"energy"/ { gsub(",", "", $2); print $2 }' "$work/e.json")
[ "$reported" = "$fresh" ] && pass || fail "reported energy $reported != fresh $fresh"
ls "$work/mesh" | grep -q tmp && fail "temporary file left in the mesh directory" || pass
expect 0 "" -- "$opd" mesh -n 30 --method cvt --quiet -o "$work/cvt"
expect 0 "" -- "$opd" mesh -n 30 --method ovt --f fig14 --quiet -o "$work/ovt"
expect 0 "" -- "$opd" mesh -n 20 --domain box:0,1,0,1,0,1 --f fig15 --position-iterations 1 --weight-iterations 0 --quiet -o "$work/mesh3"
[ "$(head -1 "$work/mesh3/sites.csv")" = "x,y,z,w" ] && pass || fail "3D sites header"
expect 2 "" -- "$opd" mesh -n 0 -o "$work/bad"
expect 2 "" -- "$opd" mesh -n 10 --method magic -o "$work/bad"
expect 2 "" -- "$opd" mesh -n ten -o "$work/bad"
expect 1 "not convex" -- "$opd" mesh -n 10 --method ovt --f cubic2 --quiet -o "$work/bad"
expect 1 "position" -- "$opd" mesh -n 10 --f "x^^2" --quiet -o "$work/bad"
printf 'x' > "$work/file"
expect 1 "not a directory" -- "$opd" mesh -n 10 --quiet -o "$work/file"
expect 1 "cannot create" -- "$opd" mesh -n 10 --quiet -o "$work/no/such/dir"

echo "$passes passed, $failures failed"
[ "$failures" = 0 ]
