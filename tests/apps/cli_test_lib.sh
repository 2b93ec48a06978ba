# What the CLI test scripts share; sourced with the opd binary as $1.
# Sets $opd (absolute), $work (a scratch directory removed on exit), the
# counters with pass / fail, and expect; `finish` prints the counts and
# returns their verdict.
set -u
opd="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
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

finish() {
  echo "$passes passed, $failures failed"
  [ "$failures" = 0 ]
}
