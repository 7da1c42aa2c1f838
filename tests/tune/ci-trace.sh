#!/usr/bin/env bash
# runner tune on experiments/tune_ci.toml (real ci-scale trainings): killed
# with -9 once its first evaluation is in the trace, resumed, and its trace
# (without the machine-dependent jobs_wall_s) equal to the golden trace; run
# again, it takes every evaluation from the trace and rewrites the same file.
# Usage: ci-trace.sh RUNNER MANIFEST GOLDEN_TRACE WORK_DIR
set -euo pipefail
runner=$1 manifest=$2 golden=$3 work=$4
without_wall() {
  awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="jobs_wall_s") c=i}
    {out=""; for(i=1;i<=NF;i++) if(i!=c) out=out (out==""?"":",") $i; print out}' "$1"
}
rm -rf "$work" "$work.log"
mkdir -p "$(dirname "$work")"
setsid "$runner" tune "$manifest" --out "$work" > "$work.log" 2>&1 &
pid=$!
for _ in $(seq 1 1200); do
  if [ -f "$work/tune/trace.csv" ] && [ "$(wc -l < "$work/tune/trace.csv")" -ge 2 ]; then break; fi
  sleep 0.1
done
[ -f "$work/tune/trace.csv" ] || { echo "ci-trace: no evaluation in the trace after 120 s"; cat "$work.log"; exit 1; }
kill -9 -- "-$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
echo "ci-trace: killed with -9 after $(($(wc -l < "$work/tune/trace.csv") - 1)) evaluation(s)"
"$runner" tune "$manifest" --out "$work" > "$work.log" 2>&1 || { cat "$work.log"; exit 1; }
tail -3 "$work.log"
if ! diff <(without_wall "$work/tune/trace.csv") "$golden"; then
  echo "ci-trace: the resumed trace differs from $golden (above); after a deliberate change:"
  echo "  awk (see $0) over $work/tune/trace.csv > $golden"
  exit 1
fi
cp "$work/tune/trace.csv" "$work.first.csv"
"$runner" tune "$manifest" --out "$work" > "$work.log" 2>&1 || { cat "$work.log"; exit 1; }
grep -q "(4 from the earlier trace)" "$work.log" || { echo "ci-trace: the rerun ran evaluations again:"; cat "$work.log"; exit 1; }
cmp "$work/tune/trace.csv" "$work.first.csv"
echo "ci-trace: resumed trace equals $golden; a rerun takes all 4 evaluations from it"
