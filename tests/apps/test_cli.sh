#!/usr/bin/env bash
# Runs the opd binary on small inputs and checks its outputs and error paths.
# Usage: test_cli.sh PATH/TO/opd
source "$(dirname "$0")/cli_test_lib.sh" "$1"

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
expect 1 "f = -*\(nan\|inf\) at (" -- "$opd" energy --sites "$work/one.csv" --f "log(x-0.5)" --domain box:0,1,0,1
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
fresh=$(awk -F': ' '/"reference_energy"/ { gsub(",", "", $2); print $2 }' "$work/e.json")
[ "$reported" = "$fresh" ] && pass || fail "reported energy $reported != fresh $fresh"
ls "$work/mesh" | grep -q tmp && fail "temporary file left in the mesh directory" || pass
# --sites: that result as the start; n is the file's, and the energy no higher.
expect 0 "" -- "$opd" mesh --sites "$work/mesh/sites.csv" --f aniso100 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/again"
grep -q '"init": "sites"' "$work/again/report.json" && [ "$(wc -l < "$work/again/sites.csv")" = 41 ] && pass || fail "--sites start"
objective=$(awk -F': ' '/^  "objective_energy"/ { gsub(",", "", $2); print $2 }' "$work/mesh/report.json")
again=$(awk -F': ' '/^  "objective_energy"/ { gsub(",", "", $2); print $2 }' "$work/again/report.json")
awk "BEGIN { exit !($again <= $objective * (1 + 1e-9)) }" && pass || fail "--sites raised the objective: $objective -> $again"
grep -q '"f_evaluation": "built-in"' "$work/mesh/report.json" && pass || fail "f_evaluation of a built-in"
expect 0 "" -- "$opd" mesh -n 20 --f "x^2+y^2" --rho "x>0?2:1" --position-iterations 1 --weight-iterations 0 --quiet -o "$work/formulas"
grep -q '"f_evaluation": "program"' "$work/formulas/report.json" && grep -q '"rho_evaluation": "muparser"' "$work/formulas/report.json" && pass || fail "f_evaluation / rho_evaluation of formulas"
expect 2 "excludes" -- "$opd" mesh --sites "$work/mesh/sites.csv" --init random -o "$work/bad"
expect 1 "sites.csv: start site 1 of 40 (.*) lies outside the domain's bounding box" -- "$opd" mesh --sites "$work/mesh/sites.csv" --domain box:5,6,5,6 --quiet -o "$work/bad"
expect 1 "opd method only" -- "$opd" mesh --sites "$work/mesh/sites.csv" --method cvt --quiet -o "$work/bad"
expect 0 "" -- "$opd" mesh -n 30 --method cvt --quiet -o "$work/cvt"
expect 0 "" -- "$opd" mesh -n 30 --method ovt --f fig14 --quiet -o "$work/ovt"
expect 0 "" -- "$opd" mesh -n 20 --domain box:0,1,0,1,0,1 --f fig15 --position-iterations 1 --weight-iterations 0 --quiet -o "$work/mesh3"
[ "$(head -1 "$work/mesh3/sites.csv")" = "x,y,z,w" ] && pass || fail "3D sites header"
# Insertion along the metric's long axis, in 3D (cubic3: the metric varies); no empty cell left.
expect 0 "" -- "$opd" mesh -n 40 --domain box:-1,1,-1,1,-1,1 --f cubic3 --split metric --batches 4 --batch-lbfgs-iterations 10 --lbfgs-iterations 20 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/mesh3m"
grep -q '"n_empty": 0' "$work/mesh3m/report.json" && pass || fail "--split metric left empty cells"
expect 2 "" -- "$opd" mesh -n 10 --split diagonal -o "$work/bad"
expect 2 "" -- "$opd" mesh -n 0 -o "$work/bad"
expect 2 "" -- "$opd" mesh -n 10 --method magic -o "$work/bad"
expect 2 "" -- "$opd" mesh -n ten -o "$work/bad"
expect 1 "not convex" -- "$opd" mesh -n 10 --method ovt --f cubic2 --quiet -o "$work/bad"
expect 1 "position" -- "$opd" mesh -n 10 --f "x^^2" --quiet -o "$work/bad"
printf 'x' > "$work/file"
expect 1 "not a directory" -- "$opd" mesh -n 10 --quiet -o "$work/file"
expect 1 "cannot create" -- "$opd" mesh -n 10 --quiet -o "$work/no/such/dir"


# --- Mesh files read back: own readers (Python standard library) and the real clients.
here=$(cd "$(dirname "$0")" && pwd)
python=python3
# The Debian clients (python3-meshio, python3-vtk9) live in the system interpreter.
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
check_files() {  # DIR DOMAIN_MEASURE DIM [BOUNDARY_MEASURE [TAG_MEASURES_JSON]]
  if "$python" "$here/check_mesh_files.py" "$1" "$2" ${4:+"$4"} ${5:+"$5"} > "$work/check" 2>&1; then pass; else fail "mesh files of $1: $(cat "$work/check")"; fi
  grep -q '"ok": true' "$1/report.json" && pass || fail "report.json of $1: the mesh fails its checks"
  local cells
  cells=$(sed -n 's/.*: \([0-9]*\) cells, total measure.*/\1/p' "$work/check")
  if "$python" "$here/check_vtu_clients.py" "$1/cells.vtu" "$3" "$cells" "$2" > "$work/clients" 2>&1; then pass; else fail "clients on $1: $(cat "$work/clients")"; fi
  grep -E "^(SKIP|NOTE)" "$work/clients" | sed "s|^|  $1: |"
}
quick="--position-iterations 1 --weight-iterations 1 --threads 1"
expect 0 "" -- "$opd" mesh -n 60 --f aniso100 $quick --svg-sites -o "$work/m2" --quiet
check_files "$work/m2" 4 2 8 '{"0": 2, "1": 2, "2": 2, "3": 2}'
grep -q "<circle" "$work/m2/mesh.svg" && pass || fail "--svg-sites draws the sites"
# A regular 32-gon of radius 1: area 16 sin(pi/16).
expect 0 "" -- "$opd" mesh -n 40 --f sincos --domain disk:0,0,1,32 $quick -o "$work/disk" --quiet
check_files "$work/disk" "$(awk 'BEGIN { printf "%.17g", 16 * sin(atan2(0, -1) / 16) }')" 2 "$(awk 'BEGIN { printf "%.17g", 64 * sin(atan2(0, -1) / 32) }')"
expect 0 "" -- "$opd" mesh -n 40 --f fig15 --domain box:0,2,-1,1,0,0.5 --position-iterations 1 --weight-iterations 0 --threads 1 -o "$work/m3" --quiet
check_files "$work/m3" 2 3 12 '{"0": 1, "1": 1, "2": 1, "3": 1, "4": 4, "5": 4}'
# Non-convex domains: cells of several convex parts. Areas from the files' own comments:
# the L-shape is [-1,1]^2 less a quadrant (3); the square less its two holes (0.92); the
# L-block is [0,2]x[0,1]^2 plus [1,2]x[1,2]x[0,1] (3).
data="$here/../data"
expect 0 "" -- "$opd" mesh -n 40 --f cubic2 --domain "polygon:$data/l_shape.polygon" $quick -o "$work/lshape" --quiet
check_files "$work/lshape" 3 2 8 '{"0": 8}'
expect 0 "" -- "$opd" mesh -n 40 --f x2y2 --domain "polygon:$data/square_two_holes.polygon" $quick -o "$work/holes" --quiet
check_files "$work/holes" 0.92 2 "$(awk 'BEGIN { printf "%.17g", 5.2 + 2 * sqrt(0.05) }')" "{\"0\": 4, \"1\": $(awk 'BEGIN { printf "%.17g", 0.2 + 2 * sqrt(0.05) }'), \"2\": 1}"
expect 0 "" -- "$opd" mesh -n 30 --f fig15 --domain "mesh:$data/lblock.mesh" --batches 4 --position-iterations 1 --weight-iterations 0 --no-polish --threads 1 -o "$work/lblock" --quiet
check_files "$work/lblock" 3 3 14
# Short-edge clean-up (2D): the cleaned mesh passes the same read-back checks;
# report.json says what changed; 3D and a bad fraction are refused.
expect 0 "" -- "$opd" mesh -n 80 --f aniso100 --domain "polygon:$data/l_shape.polygon" $quick --min-edge 0.1 -o "$work/clean" --quiet
check_files "$work/clean" 3 2 8 '{"0": 8}'
grep -q '"cleanup"' "$work/clean/report.json" && grep -q '"collapsed"' "$work/clean/report.json" && pass || fail "--min-edge: no cleanup in report.json"
expect 1 "2D meshes only" -- "$opd" mesh -n 20 --domain box:0,1,0,1,0,1 --f fig15 --position-iterations 1 --weight-iterations 0 --min-edge 0.1 --quiet -o "$work/bad"
expect 2 "" -- "$opd" mesh -n 20 --min-edge 0 --quiet -o "$work/bad"
# The mesh files do not depend on the thread count; --cell-soup adds the per-cell files.
expect 0 "" -- "$opd" mesh -n 50 --f cubic2 --domain "polygon:$data/square_two_holes.polygon" --position-iterations 1 --weight-iterations 1 --threads 1 -o "$work/t1" --quiet
expect 0 "" -- "$opd" mesh -n 50 --f cubic2 --domain "polygon:$data/square_two_holes.polygon" --position-iterations 1 --weight-iterations 1 --threads 2 --cell-soup -o "$work/t2" --quiet
for name in cells.vtu boundary.vtu fit.vtu mesh.txt mesh.off mesh.obj; do
  cmp -s "$work/t1/$name" "$work/t2/$name" && pass || fail "$name differs between 1 and 2 threads"
done
[ -f "$work/t2/cells_soup.vtu" ] && [ -f "$work/t2/cells.obj" ] && [ -f "$work/t2/cells.off" ] && [ ! -f "$work/t1/cells.obj" ] && pass || fail "--cell-soup files"
# A Gmsh plate with a hole and physical curves (tests/data/make_plate_hole.py:
# areas and lengths there): boundary tags are the groups.
expect 0 "" -- "$opd" mesh -n 60 --f x2y2 --domain "mesh:$data/plate_hole.msh" $quick -o "$work/plate" --quiet
check_files "$work/plate" 3.5009453585329395 2 10.5087657663603835 '{"1": 2, "2": 2, "3": 4, "4": 2.5087657663603835}'
# The tetrahedral bracket: its volume and boundary area from the .msh itself.
bracket="$here/../../data/bracket.msh"
bracket_measures=$("$python" -c '
import sys
lines = open(sys.argv[1]).read().split("\n")
i = lines.index("$Nodes"); nb = int(lines[i + 1].split()[0]); k = i + 2; p = {}
for _ in range(nb):
    d, t, par, n = map(int, lines[k].split()); tags = [int(lines[k + 1 + j]) for j in range(n)]
    for j in range(n): p[tags[j]] = [float(v) for v in lines[k + 1 + n + j].split()]
    k += 1 + 2 * n
i = lines.index("$Elements"); nb = int(lines[i + 1].split()[0]); k = i + 2; tets = []
for _ in range(nb):
    d, t, ty, n = map(int, lines[k].split())
    if ty == 4: tets += [[int(v) for v in lines[k + 1 + j].split()[1:]] for j in range(n)]
    k += 1 + n
def sub(a, b): return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
def cross(a, b): return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
vol, faces = 0.0, {}
for t in tets:
    a, b, c, d = (p[v] for v in t)
    vol += abs(sum(x * y for x, y in zip(sub(b, a), cross(sub(c, a), sub(d, a))))) / 6
    for f in ((t[1], t[2], t[3]), (t[0], t[2], t[3]), (t[0], t[1], t[3]), (t[0], t[1], t[2])):
        key = tuple(sorted(f)); faces[key] = faces.get(key, 0) + 1
area = sum(0.5 * sum(v * v for v in cross(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]))) ** 0.5 for f, n in faces.items() if n == 1)
print("%.17g %.17g" % (vol, area))' "$bracket")
expect 0 "" -- "$opd" mesh -n 60 --f fig15 --domain "mesh:$bracket" --batches 4 --position-iterations 1 --weight-iterations 0 --no-polish --threads 1 -o "$work/bracket" --quiet
check_files "$work/bracket" ${bracket_measures% *} 3 ${bracket_measures#* }
expect 0 "" -- "$opd" mesh -n 30 --method ovt --f aniso100 --threads 1 -o "$work/ovt2" --quiet
check_files "$work/ovt2" 4 2

# --- Progress: one line per stage when stderr is not a terminal, nothing with --quiet.
expect 0 "positions+weights *done" -- "$opd" mesh -n 30 $quick -o "$work/progress"
[ "$(grep -c "done:" "$work/err")" = 4 ] && pass || fail "one line per stage (init, positions, positions+weights, polish): $(cat "$work/err")"
grep -q "mesh.svg" "$work/out" && pass || fail "mesh says where it wrote what: $(cat "$work/out")"
expect 0 "" -- "$opd" mesh -n 30 $quick -o "$work/progress" --quiet
[ ! -s "$work/err" ] && [ ! -s "$work/out" ] && pass || fail "--quiet prints nothing: $(cat "$work/err")"
if command -v script > /dev/null; then
  # On a terminal: a live line, rewritten in place with carriage returns, with a time estimate.
  script -qec "'$opd' mesh -n 40 $quick -o '$work/live'" /dev/null > "$work/tty" 2>&1
  grep -q $'\r' "$work/tty" && grep -q "left" "$work/tty" && pass || fail "live progress on a terminal: $(tr '\r' '\n' < "$work/tty" | head -5)"
else
  echo "  skipped the terminal progress check: no 'script' command (bsdutils)"
fi

# --- Ctrl-C and SIGTERM: the best result so far, whole files, cancelled: true, exit 128 + signal.
for sig in INT TERM; do
  "$opd" mesh -n 3000 --threads 1 -o "$work/cancel$sig" > /dev/null 2> "$work/cancel.err" &
  pid=$!
  for _ in $(seq 50); do grep -q "iteration\|done:" "$work/cancel.err" 2>/dev/null && break; sleep 0.1; done
  sleep 0.5
  kill -"$sig" "$pid"
  wait "$pid"; got=$?
  want=$([ $sig = INT ] && echo 130 || echo 143)
  [ "$got" = "$want" ] && pass || fail "SIG$sig: exit $got, expected $want: $(tail -2 "$work/cancel.err")"
  grep -q '"cancelled": true' "$work/cancel$sig/report.json" 2>/dev/null && pass || fail "SIG$sig: report.json says cancelled"
  n_written=$(awk -F': ' '/"n_sites"/ { gsub(",", "", $2); print $2 }' "$work/cancel$sig/report.json")
  check_files "$work/cancel$sig" 4 2
  ls "$work/cancel$sig" | grep -q tmp && fail "SIG$sig left a temporary file" || pass
  [ -n "$n_written" ] && [ "$n_written" -le 3000 ] && pass || fail "SIG$sig: n_sites $n_written"
done

# --- opd metrics. On the 3x3 lattice with f = x^2 + y^2 (built-in: exact Hessian 2I), each
# square of side h = 1/3 has shape ratio sqrt(2 (2 h^2)) / (h^2 * 2)^(1/2) = sqrt(2),
# modified area (det 2I)^(1/4) h^2 = sqrt(2) h^2 and Hessian variation 0.
expect 0 "" -- "$opd" metrics --sites "$work/grid.csv" --f x2y2 --domain box:0,1,0,1
cp "$work/out" "$work/metrics.json"
"$python" - "$work/metrics.json" <<'PY' && pass || fail "metrics JSON: $(cat "$work/metrics.json")"
import json, math, sys
m = json.load(open(sys.argv[1]))
h = 1 / 3
ok = m["n_cells"] == 9 and m["n_empty"] == 0
for key, value in (("shape_ratio", math.sqrt(2)), ("modified_area", math.sqrt(2) * h * h), ("hessian_variation", 0)):
    s = m[key]
    ok &= s["count"] == 9 and sum(s["histogram"]) == 9
    ok &= abs(s["min"] - value) < 1e-9 and abs(s["max"] - value) < 1e-9
# Per square of side h, f - P* for x^2 is (x-c)^2 - h^2/12: integral h^2 * h^4/180; two axes, nine cells.
energy = 9 * 2 * h ** 6 / 180
ok &= abs(m["energy"] - energy) < 1e-15 and abs(m["l2_error"] ** 2 - energy) < 1e-14
sys.exit(0 if ok else 1)
PY
expect 0 "" -- "$opd" metrics --sites "$work/m3/sites.csv" --f fig15 --domain box:0,2,-1,1,0,0.5 --bins 7 -o "$work/m3.json"
grep -q '"histogram_bins": 7' "$work/m3.json" && pass || fail "metrics -o"
expect 1 "bad.csv:3: column y" -- "$opd" metrics --sites "$work/bad.csv" --f x --domain box:0,1,0,1
expect 1 "cannot read sites file" -- "$opd" metrics --sites "$work/missing.csv" --f x --domain box:0,1,0,1
expect 1 "position" -- "$opd" metrics --sites "$work/grid.csv" --f "sin(x" --domain box:0,1,0,1
expect 2 "usage: opd metrics" -- "$opd" metrics --sites "$work/grid.csv" --domain box:0,1,0,1
expect 1 "cannot write" -- "$opd" metrics --sites "$work/grid.csv" --f x --domain box:0,1,0,1 -o "$work/no/such/m.json"

# --- Presets: each of the paper's figures (captions and Table 1, typed here from the paper).
expect 0 "" -- "$opd" presets
while read -r name f rho domain n; do
  awk -v name="$name" -v f="$f" -v rho="$rho" -v domain="$domain" -v n="$n" \
    '$1 == name && $2 == f && $3 == rho && $4 == domain && $5 == n { found = 1 } END { exit !found }' "$work/out" \
    && pass || fail "preset $name: $(grep "^$name " "$work/out")"
done <<'TABLE'
fig1a x2y2 1 box:-1,1,-1,1 50
fig1b x4y4 1 box:-1,1,-1,1 200
fig1c xy 1 box:-1,1,-1,1 800
fig7 quartic_shift 1 box:-10,10,-10,10 2000
fig8 sincos 1 disk:0,0,1 500
fig9a cubic2 1 box:-1,1,-1,1 800
fig9b cubic2 paper_density box:-1,1,-1,1 800
fig13 aniso100 1 box:-1,1,-1,1 1000
fig14 fig14 1 box:-1,1,-1,1 2000
fig10 radial3 1 ball:0,0,0,1 500
fig12a cubic3 1 box:-1,1,-1,1,-1,1 1000
fig12b cubic3 paper_density3 box:-1,1,-1,1,-1,1 1000
fig15 fig15 1 box:-1,1,-1,1,-1,1 1000
TABLE
# Every 2D preset makes its picture (few sites here: the real counts take minutes).
for preset in $(awk 'NR > 1 && ($4 ~ /^disk/ || ($4 ~ /^box/ && split($4, a, ",") == 4)) { print $1 }' "$work/out"); do
  (cd "$work" && "$opd" mesh --preset "$preset" -n 24 --batches 4 --position-iterations 1 --weight-iterations 0 --threads 1 --quiet) \
    && [ -s "$work/opd-$preset/mesh.svg" ] && grep -q "\"preset\": \"$preset\"" "$work/opd-$preset/report.json" \
    && pass || fail "preset $preset"
done
# Explicit options override the preset; 3D presets run too (on short schedules: 3D runs
# dominated this script's time).
expect 0 "" -- "$opd" mesh --preset fig10 -n 16 --batches 4 --position-iterations 0 --weight-iterations 0 --no-polish --threads 1 -o "$work/fig10" --quiet
grep -q '"domain": "ball:0,0,0,1"' "$work/fig10/report.json" && grep -q '"n_sites": 16' "$work/fig10/report.json" \
  && grep -q '"f": "radial3"' "$work/fig10/report.json" && [ -s "$work/fig10/cutaway.svg" ] && [ -s "$work/fig10/exterior.svg" ] \
  && pass || fail "preset fig10 with -n 16"
expect 2 "usage: opd mesh" -- "$opd" mesh --preset fig99 -o "$work/bad"
# Fig. 11 meshes the shipped bracket (data/bracket.msh), found from the build tree. With 30
# sites every cell is clipped by much of the tetrahedral mesh, so one batch, 5 iterations.
expect 0 "" -- "$opd" mesh --preset fig11c -n 30 --batches 1 --lbfgs-iterations 5 --position-iterations 0 --weight-iterations 0 --no-polish --threads 1 -o "$work/fig11" --quiet
grep -q '"domain": "mesh:.*/bracket.msh"' "$work/fig11/report.json" && grep -q '"n_empty": 0' "$work/fig11/report.json" \
  && pass || fail "preset fig11c on the bracket: $(grep domain "$work/fig11/report.json")"

# --- Errors: usage errors exit 2 with one line and the command's usage; runtime errors exit 1.
expect 2 "usage: opd mesh" -- "$opd" mesh --no-such-option
[ "$(grep -c "^opd mesh:" "$work/err")" = 1 ] && pass || fail "one-line message: $(cat "$work/err")"
expect 2 '"ten" is not a number' -- "$opd" mesh -n ten -o "$work/bad"
grep -q "usage: opd mesh" "$work/err" && pass || fail "bad number: usage of opd mesh"
expect 2 "0 is not a whole number >= 1" -- "$opd" mesh -n 0 -o "$work/bad"
grep -q "usage: opd mesh" "$work/err" && pass || fail "n < 1: usage of opd mesh"
expect 2 "usage: opd mesh" -- "$opd" mesh --quadrature x -o "$work/bad"
expect 2 "mcm-rejection-shrink: 0 is not in (0, 1]" -- "$opd" mesh --mcm-rejection-shrink 0 -o "$work/bad"
expect 2 'mcm-rejection-shrink: "nan" is not a number' -- "$opd" mesh --mcm-rejection-shrink nan -o "$work/bad"
expect 2 "lbfgs-max-move: 0 is not > 0" -- "$opd" mesh --lbfgs-max-move 0 -o "$work/bad"
expect 2 "solver: abc not in {auto,projected,lbfgsb}" -- "$opd" mesh --solver abc -o "$work/bad"
expect 2 "usage: opd cells" -- "$opd" cells --domain box:0,1,0,1
expect 2 'unknown command "frobnicate"' -- "$opd" frobnicate
expect 1 "position 4" -- "$opd" mesh -n 10 --f "x^2+*y" --quiet -o "$work/bad"
expect 1 "nan" -- "$opd" mesh -n 10 --f "sqrt(x)" --quiet -o "$work/bad"
expect 1 "cannot create" -- "$opd" mesh -n 10 --quiet -o /proc/opd-cannot-write-here
expect 0 "" -- "$opd" --version
grep -q "^opd [0-9]*\.[0-9]*\.[0-9]*$" "$work/out" && pass || fail "--version: $(cat "$work/out")"
expect 0 "" -- "$opd" mesh --help
grep -q "\-\-preset" "$work/out" && pass || fail "mesh --help lists --preset"

# The mean metric frame: 10:1 for 100x^2+y^2 (H = diag(200, 2)), none with --no-frame.
expect 0 "" -- "$opd" mesh --f aniso100 -n 40 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/framed"
grep -q '"frame_stretch": 9.99999' "$work/framed/report.json" && pass || fail "frame_stretch of aniso100"
expect 0 "" -- "$opd" mesh --f aniso100 -n 40 --position-iterations 1 --weight-iterations 1 --no-frame --quiet -o "$work/unframed"
grep -q '"frame_stretch": 1.0' "$work/unframed/report.json" && pass || fail "--no-frame"

# --- Fields from data: an image (PGM written here) and nodal data on a Gmsh mesh.
# The image, 64 x 32, a ramp in x: the default domain is its aspect, box:0,2,0,1.
awk 'BEGIN { print "P2"; print "64 32"; print "255"; for (j = 0; j < 32; j++) for (i = 0; i < 64; i++) print int(255 * (i + 0.5) / 64 + 0.5) }' > "$work/ramp.pgm"
expect 0 "" -- "$opd" mesh --f "image:$work/ramp.pgm" -n 20 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/image"
grep -q '"domain": "box:0,2,0,1"' "$work/image/report.json" && pass || fail "image: default domain of its aspect"
grep -q '"f_evaluation": "image"' "$work/image/report.json" && pass || fail "image: f_evaluation"
# A ramp is affine: the fit is the image up to 8-bit rounding (PSNR above 45 dB).
/usr/bin/python3 -c "
import json, sys
r = json.load(open(sys.argv[1]))
assert r['image']['width'] == 64 and r['image']['height'] == 32, r['image']
assert r['image']['psnr_db'] > 45, r['image']
assert 'fitted.png' in r['files'] and 'side_by_side.png' in r['files']
" "$work/image/report.json" && pass || fail "image: report $(grep -A4 '"image"' "$work/image/report.json")"
head -c 8 "$work/image/fitted.png" | od -An -c | grep -q "P   N   G" && pass || fail "image: fitted.png is a PNG"

head -c 20 "$work/ramp.pgm" > "$work/short.pgm"
expect 1 "short.pgm: truncated file" -- "$opd" mesh --f "image:$work/short.pgm" -n 5 --quiet -o "$work/bad"
expect 1 "an image is a 2D field" -- "$opd" mesh --f "image:$work/ramp.pgm" -n 5 --domain box:0,1,0,1,0,1 --quiet -o "$work/bad"
# Nodal data on a 10 x 10 grid of triangles, u = x^2 + y; data_fit.vtu read back by meshio.
/usr/bin/python3 -c "
import sys
n = 10
out = ['\$MeshFormat', '4.1 0 8', '\$EndMeshFormat', '\$Nodes', '1 %d 1 %d' % ((n+1)**2, (n+1)**2), '2 1 0 %d' % ((n+1)**2)]
out += [str(k + 1) for k in range((n+1)**2)]
out += ['%r %r 0' % (i / n, j / n) for j in range(n+1) for i in range(n+1)]
out += ['\$EndNodes', '\$Elements', '1 %d 1 %d' % (2*n*n, 2*n*n), '2 1 2 %d' % (2*n*n)]
t = lambda i, j: j * (n + 1) + i + 1
e = 1
for j in range(n):
    for i in range(n):
        out.append('%d %d %d %d' % (e, t(i, j), t(i+1, j), t(i+1, j+1))); e += 1
        out.append('%d %d %d %d' % (e, t(i, j), t(i+1, j+1), t(i, j+1))); e += 1
out += ['\$EndElements', '\$NodeData', '1', '\"u\"', '1', '0.0', '3', '0', '1', str((n+1)**2)]
out += ['%d %r' % (t(i, j), (i/n)**2 + j/n) for j in range(n+1) for i in range(n+1)]
out += ['\$EndNodeData']
open(sys.argv[1], 'w').write('\n'.join(out) + '\n')
" "$work/u.msh"
expect 0 "" -- "$opd" mesh --f "field:$work/u.msh:u" --domain box:0,1,0,1 -n 12 --position-iterations 1 --weight-iterations 1 --quiet -o "$work/data"
/usr/bin/python3 -c "
import sys, meshio, numpy as np
m = meshio.read(sys.argv[1])
d, fit = m.point_data['data'], m.point_data['fit']
x, y = m.points[:, 0], m.points[:, 1]
assert np.allclose(d, x**2 + y), 'data'
# 12 affine pieces of x^2 + y on the unit square: within 0.1 of the data everywhere.
assert np.abs(fit - d).max() < 0.1, np.abs(fit - d).max()
assert np.allclose(m.point_data['fit_error'], fit - d)
" "$work/data/data_fit.vtu" && pass || fail "data_fit.vtu: $(ls "$work/data")"
expect 1 'no $NodeData named "v" (the file has: "u")' -- "$opd" mesh --f "field:$work/u.msh:v" --domain box:0,1,0,1 -n 5 --quiet -o "$work/bad"
expect 1 "f = nan at (" -- "$opd" mesh --f "field:$work/u.msh:u" --domain box:0,2,0,1 -n 5 --quiet -o "$work/bad"

finish
