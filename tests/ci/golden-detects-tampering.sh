#!/usr/bin/env bash
# `runner golden` fails, naming the job, on a run folder changed after the run:
# one byte of a file of the analysis artifact, or the content hash in its
# meta.json; the untouched copy passes. Works on copies: the run is left alone.
# And it fails on the untouched run against a golden file that differs from it
# (one artifact's hash changed, one left out, one added), naming each job.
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
# golden_differs NAME EXPECTED_LINE EDIT: the run against an edited copy of the
# golden file, which must fail with EXPECTED_LINE in its output.
golden_differs() {
  local name=$1 expected=$2 edit=$3
  local file=$work/$name.golden.json
  sed "$edit" "${manifest%.toml}.golden.json" >"$file"
  if cmp -s "$file" "${manifest%.toml}.golden.json"; then
    echo "FAIL $name: the edit '$edit' changed nothing" >&2
    failures=$((failures + 1))
    return
  fi
  local code=0
  "$runner" golden "$manifest" --out "$run" --golden "$file" >"$work/$name.out" 2>&1 || code=$?
  if [ "$code" -ne 1 ] || ! grep -qxF "$expected" "$work/$name.out"; then
    echo "FAIL $name: runner golden exited $code, expected 1 and the line '$expected':" >&2
    cat "$work/$name.out" >&2
    failures=$((failures + 1))
  else
    echo "ok   $name: exit $code, $expected"
  fi
}

# The hash a golden file holds for a job, and that hash with its first digit changed.
hash_of() { sed -n "s/^  \"$1\": \"\([0-9a-f]*\)\".*/\1/p" "${manifest%.toml}.golden.json"; }
old=$(hash_of 'eval\/VAE-HA\/seed0')
new=$(printf '%s' "$old" | sed 's/^0/z/; s/^[1-9a-f]/0/; s/^z/1/')
golden_differs changed_golden_hash "eval/VAE-HA/seed0: content $old, golden $new" "s/$old/$new/"
golden_differs golden_lacks_a_job "analysis: not in $work/golden_lacks_a_job.golden.json" '/^  "analysis": /d'
golden_differs golden_has_an_extra_job \
  "eval/VAE-XX/seed0: in $work/golden_has_an_extra_job.golden.json but not planned by the manifest" \
  "s/^  \"eval\\/VAE-HA\\/seed0\": /  \"eval\\/VAE-XX\\/seed0\": \"$old\",\\n&/"
[ "$failures" -eq 0 ] || exit 1
