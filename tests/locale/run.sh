#!/usr/bin/env bash
# Builds the de_DE.UTF-8 locale into a scratch folder (no root needed: LOCPATH)
# and runs the readers under it. Usage: run.sh LOCALE_NUMBERS_BINARY
set -eu
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# localedef exits 1 on warnings (e.g. about the charmap) even when it wrote the locale.
localedef -i de_DE -f UTF-8 "$work/de_DE.UTF-8" > "$work/log" 2>&1 || true
[ -e "$work/de_DE.UTF-8/LC_NUMERIC" ] || { echo "FAIL: localedef could not build de_DE.UTF-8:"; cat "$work/log"; exit 1; }
LOCPATH="$work" "$1" "$work"
