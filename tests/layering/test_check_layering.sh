#!/usr/bin/env bash
# The layering check passes on the source tree, and fails on small trees with
# each kind of violation (so a passing run means something).
set -u
check="$(dirname "$0")/check_layering.py"
source_dir="$1"
python3 "$check" "$source_dir" || { echo "FAIL: the source tree breaks the layering"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
tree() {  # a minimal tree: geometry and fields with one header each
  rm -rf "$work/t"
  mkdir -p "$work/t/kernel/geometry/include/opd" "$work/t/kernel/geometry/internal/opd" "$work/t/kernel/fields/include/opd"
  echo '#pragma once' > "$work/t/kernel/geometry/include/opd/g.h"
  echo '#pragma once' > "$work/t/kernel/geometry/internal/opd/gi.h"
  echo '#include "opd/g.h"' > "$work/t/kernel/fields/include/opd/f.h"
}
expect_failure() {  # $1: what the tree shows
  if python3 "$check" "$work/t" > "$work/out" 2>&1; then echo "FAIL: not caught: $1"; cat "$work/out"; exit 1; fi
  echo "caught: $1: $(grep -m1 '^layering: [^0-9]' "$work/out")"
}
tree
python3 "$check" "$work/t" > /dev/null || { echo "FAIL: a correct small tree was refused"; exit 1; }
tree; echo '#include "opd/f.h"' >> "$work/t/kernel/geometry/include/opd/g.h"
expect_failure "an earlier library including a later one"
tree; echo '#include "opd/gi.h"' >> "$work/t/kernel/geometry/include/opd/g.h"
expect_failure "a contract header including an internal one"
tree; echo '#include "opd/g2.h"' >> "$work/t/kernel/geometry/include/opd/g.h"; echo '#include "opd/g.h"' > "$work/t/kernel/geometry/include/opd/g2.h"
expect_failure "an include cycle"
tree; echo '#include "opd/nowhere.h"' >> "$work/t/kernel/fields/include/opd/f.h"
expect_failure "a header no library owns"
echo "layering check: ok"
