#!/usr/bin/env bash
# Builds and runs tests/consumer twice: with opd vendored by add_subdirectory,
# and with find_package(opd) against a fresh `cmake --install` of BUILD_DIR.
# Usage: run.sh OPD_SOURCE_DIR OPD_BUILD_DIR
set -eu
source_dir="$1" build_dir="$2"
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
jobs=$(nproc)

echo "== add_subdirectory"
# -O0 without debug information, as unity files (-36% CPU, measured): this compiles opd's
# libraries again, and only the build is under test.
cmake -S "$here" -B "$work/vendored" -DOPD_SOURCE_DIR="$source_dir" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-O0 \
  -DCMAKE_UNITY_BUILD=ON > "$work/log" 2>&1 \
  || { cat "$work/log"; exit 1; }
cmake --build "$work/vendored" -j "$jobs" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
"$work/vendored/consumer"
# Vendored, opd builds only its libraries: no command line, tests or benches.
if [ -e "$work/vendored/opd/apps/opd" ] || [ -e "$work/vendored/opd/tests/opd_tests" ]; then
  echo "FAIL: add_subdirectory built opd's apps or tests"; exit 1
fi

echo "== find_package(opd) after cmake --install"
cmake --install "$build_dir" --prefix "$work/prefix" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
# Only the contract headers (each library's include/opd) are installed, no internal one.
installed=$(cd "$work/prefix/include/opd" && ls | sort)
contracts=$(cd "$source_dir" && ls kernel/*/include/opd optimizer/include/opd mesh/include/opd 2>/dev/null | grep '\.h$' | sort)
if [ "$installed" != "$contracts" ]; then
  echo "FAIL: installed headers differ from the contract headers:"; diff <(echo "$contracts") <(echo "$installed"); exit 1
fi
for h in grid.h box_index.h simd.h thread_count.h power_cell_2d.h power_cell_3d.h cell_quadrature.h; do
  [ ! -e "$work/prefix/include/opd/$h" ] || { echo "FAIL: internal header $h installed"; exit 1; }
done
echo "installed: $(echo "$installed" | wc -l) contract headers"
cmake -S "$here" -B "$work/installed" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/log" 2>&1 \
  || { cat "$work/log"; exit 1; }
grep -q "opd_DIR:PATH=$work/prefix" "$work/installed/CMakeCache.txt" || { echo "FAIL: found another opd"; exit 1; }
cmake --build "$work/installed" -j "$jobs" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
"$work/installed/consumer"
echo "consumer: both ways ok"
