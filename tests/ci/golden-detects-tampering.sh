#!/usr/bin/env bash
# `runner golden` fails, naming the job, on a run folder changed after the run:
# one byte of a file of the analysis artifact, or the content hash in its
# meta.json; the untouched copy passes. Works on copies: the run is left alone.
#   golden-detects-tampering.sh RUNNER MANIFEST RUN_DIR WORK_DIR
set -euo pipefail
[ $# -eq 4 ] || { echo "usage: golden-detects-tampering.sh RUNNER MANIFEST RUN_DIR WORK_DIR" >&2; exit 2; }
runner=$1 manifest=$2 run=$3 work=$4
rm -rf "$work"
mkdir -p "$work"
failures=0

# check NAME EXPECTED_EXIT TAMPER...: copies the run, tampers with the copy, runs golden.
check() {
  local name=$1 expected=$2
  shift 2
  local copy=$work/$name
  cp -a "$run" "$copy"
  local meta
  meta=$(ls "$copy"/artifacts/analysis/*/meta.json)
  "$@" "$(dirname "$meta")"
  local code=0
  "$runner" golden "$manifest" --out "$copy" >"$work/$name.out" 2>&1 || code=$?
  if [ "$code" -ne "$expected" ]; then
    echo "FAIL $name: runner golden exited $code, expected $expected:" >&2
    cat "$work/$name.out" >&2
    failures=$((failures + 1))
  elif [ "$expected" -ne 0 ] && ! grep -q '^analysis:' "$work/$name.out"; then
    echo "FAIL $name: runner golden failed without naming the job analysis:" >&2
    cat "$work/$name.out" >&2
    failures=$((failures + 1))
  else
    echo "ok   $name: exit $code"
  fi
  rm -rf "$copy"
}

untouched() { :; }
flip_a_byte() { printf 'X' | dd of="$1/rates.json" bs=1 seek=40 conv=notrunc status=none; }
forge_the_hash() {
  local old
  old=$(sed -n 's/.*"content_hash": "\([0-9a-f]*\)".*/\1/p' "$1/meta.json")
  sed -i "s/$old/$(printf '%s' "$old" | tr '0-9a-f' '1-9a-f0')/" "$1/meta.json"
}

check untouched 0 untouched
check flipped_byte 1 flip_a_byte
check forged_content_hash 1 forge_the_hash
[ "$failures" -eq 0 ] || exit 1
