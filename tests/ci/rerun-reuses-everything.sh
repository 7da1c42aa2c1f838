#!/usr/bin/env bash
# A second `runner run` of a finished run reuses every job: it exits 0 and
# reports "0 jobs ran, N reused, 0 failed", N the number of artifacts in the
# manifest's golden file (counted here, not by the runner).
#   rerun-reuses-everything.sh RUNNER MANIFEST RUN_DIR
set -euo pipefail
[ $# -eq 3 ] || { echo "usage: rerun-reuses-everything.sh RUNNER MANIFEST RUN_DIR" >&2; exit 2; }
runner=$1 manifest=$2 run=$3
golden=${manifest%.toml}.golden.json
jobs=$(grep -c '^  "[^"]*": "[0-9a-f]\{64\}"' "$golden")
[ "$jobs" -gt 0 ] || { echo "no artifact hash in $golden" >&2; exit 1; }
code=0
out=$("$runner" run "$manifest" --out "$run" --plain 2>&1) || code=$?
printf '%s\n' "$out"
[ "$code" -eq 0 ] || { echo "FAIL: the rerun exited $code" >&2; exit 1; }
grep -q "^0 jobs ran, $jobs reused, 0 failed, 0 skipped in " <<<"$out" ||
  { echo "FAIL: the rerun did not report 0 jobs ran, $jobs reused, 0 failed, 0 skipped" >&2; exit 1; }
echo "ok: all $jobs jobs reused"
