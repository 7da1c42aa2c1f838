#!/usr/bin/env bash
# Our TD3+BC update beside RLtools's TD3 update at equal work (issue 35).
#
#   bench/peers/rltools/run.sh RLTOOLS_DIR [PERNAV_BUILD_DIR] [ROUNDS]
#
# RLTOOLS_DIR: an RLtools source tree (its include/ is used; nothing else).
# PERNAV_BUILD_DIR: a pernav build with bench/learn/learn_bench (default: build/).
# ROUNDS: alternating rounds (default 5). Each round runs, one after another,
# pinned to one core (PEER_CORE, default 1) and single-threaded:
#   1. our `learn_bench td3isa` (Eigen, fixed-order AVX2, fixed-order AVX-512;
#      each the median of its own 15 interleaved blocks of 40 updates),
#   2. RLtools with OPENBLAS_CORETYPE=Haswell (OpenBLAS's AVX2 sgemm kernels),
#   3. RLtools with OPENBLAS_CORETYPE=SkylakeX (OpenBLAS's AVX-512 kernels),
# the RLtools driver timing its "eq" (our work per update) and "lib" (RLtools's
# own TD3 step, targets per critic) updates, 15 blocks of 40 each.
# Prints the medians over rounds and the ratios. Figures are thread CPU time
# (the closer estimate of a free core on a shared machine) and wall time.
#
# The driver is compiled with g++ -O3 -march=native against RLTOOLS_DIR and
# OpenBLAS (RLtools's BLAS backend, RL_TOOLS_BACKEND_ENABLE_OPENBLAS); OpenBLAS
# is Debian's libopenblas0-pthread, taken from OPENBLAS_DIR (default
# /usr/lib/x86_64-linux-gnu/openblas-pthread; the folder holding
# libopenblas.so.0). Build output goes to PEER_OUT (default: a new temp dir).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"
[ $# -ge 1 ] || { sed -n '2,22p' "$0"; exit 2; }
rltools="$(cd "$1" && pwd)"
build="$(cd "${2:-$repo/build}" && pwd)"
rounds="${3:-5}"
openblas="${OPENBLAS_DIR:-/usr/lib/x86_64-linux-gnu/openblas-pthread}"
core="${PEER_CORE:-1}"
out="${PEER_OUT:-$(mktemp -d /tmp/pernav-peer-rltools.XXXXXX)}"
mkdir -p "$out"

ours="$build/bench/learn/learn_bench"
[ -x "$ours" ] || { echo "no $ours: build the learn_bench target first" >&2; exit 1; }
[ -f "$rltools/include/rl_tools/rl/algorithms/td3/operations_generic.h" ] ||
  { echo "$rltools: not an RLtools tree (no include/rl_tools/rl/algorithms/td3)" >&2; exit 1; }
[ -e "$openblas/libopenblas.so.0" ] ||
  { echo "no $openblas/libopenblas.so.0: install libopenblas0-pthread or set OPENBLAS_DIR" >&2; exit 1; }

echo "building $out/td3_update (g++ -O3 -march=native, RLtools $rltools, OpenBLAS $openblas)"
nice -n 19 g++ -std=c++17 -O3 -march=native -DRL_TOOLS_BACKEND_ENABLE_OPENBLAS -I"$rltools/include" \
  "$here/td3_update.cpp" -o "$out/td3_update" -L"$openblas" -l:libopenblas.so.0 -Wl,-rpath,"$openblas"

run() {  # run NAME CMD...: one measurement, pinned and single-threaded, with the load average around it
  local name="$1"; shift
  echo "$(date -u +%H:%M:%S) $name loadavg before: $(cat /proc/loadavg)" >>"$out/loadavg.log"
  OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 taskset -c "$core" "$@" >"$out/$name.txt" 2>"$out/$name.err"
  echo "$(date -u +%H:%M:%S) $name loadavg after:  $(cat /proc/loadavg)" >>"$out/loadavg.log"
}

echo "$(date -u '+%F %T') UTC, $rounds rounds on core $core, $(nproc) cores; log in $out"
: >"$out/rows.txt"
for r in $(seq 1 "$rounds"); do
  run "ours.$r" "$ours" td3isa
  for v in eigen avx2 avx512; do
    awk -v v="$v" -v r="$r" '$1 == v && $2 == "wall" { sub("/s", "", $3); sub("/s", "", $5); print "ours_" v, r, $5, $3 }' \
      "$out/ours.$r.txt" >>"$out/rows.txt"
  done
  for ct in Haswell SkylakeX; do
    run "rltools-$ct.$r" env OPENBLAS_CORETYPE=$ct "$out/td3_update" ${PEER_BLOCKS:-15 40} both
    grep -q "^openblas core" "$out/rltools-$ct.$r.txt" && sed -n 1p "$out/rltools-$ct.$r.txt" >"$out/core-$ct.txt"
    awk -v ct="$ct" -v r="$r" '$1 == "rltools" { print "rltools_" $2 "_" ct, r, $7, $5 }' \
      "$out/rltools-$ct.$r.txt" >>"$out/rows.txt"
  done
  echo "round $r done ($(date -u +%H:%M:%S), loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
done

echo
for ct in Haswell SkylakeX; do echo "$ct: $(cat "$out/core-$ct.txt" 2>/dev/null || echo '?')"; done
grep -h "MFLOP" "$out/ours.1.txt" "$out/rltools-Haswell.1.txt" || true
{ awk '$1 == "td3_bc" && $2 == "update:" { print "ours", $3 }' "$out/ours.1.txt"
  awk '$1 == "dense" && $2 == "products" { print "eq", $6; print "lib", $9 }' "$out/rltools-Haswell.1.txt"; } >"$out/flops.txt"
echo
# rows.txt: NAME ROUND CPU WALL. Medians over rounds, then ratios of medians
# and the median of the per-round ratios.
awk '
function med(a, n,   i, j, t) {
  for (i = 2; i <= n; i++) for (j = i; j > 1 && a[j-1] > a[j]; j--) { t = a[j]; a[j] = a[j-1]; a[j-1] = t }
  return n % 2 ? a[(n+1)/2] : 0.5 * (a[n/2] + a[n/2+1])
}
FNR == NR { fl[$1] = $2; next }
{ cpu[$1, $2] = $3; wall[$1, $2] = $4; if (!($1 in seen)) { seen[$1] = 1; order[++k] = $1 } if ($2 > R) R = $2 }
END {
  printf "%-26s %12s %12s   per round (cpu)\n", "updates/s, median of " R, "cpu", "wall"
  for (i = 1; i <= k; i++) {
    n = order[i]; line = ""
    for (r = 1; r <= R; r++) { c[r] = cpu[n, r]; w[r] = wall[n, r]; line = line sprintf(" %.0f", cpu[n, r]) }
    mc[n] = med(c, R); mw[n] = med(w, R)
    printf "%-26s %12.1f %12.1f  %s\n", n, mc[n], mw[n], line
  }
  print ""
  np = split("ours_avx512:rltools_eq_SkylakeX ours_avx2:rltools_eq_Haswell ours_eigen:rltools_eq_Haswell " \
             "ours_avx512:rltools_eq_Haswell ours_eigen:rltools_eq_SkylakeX ours_avx2:rltools_eq_SkylakeX " \
             "ours_avx512:rltools_lib_SkylakeX rltools_eq_SkylakeX:rltools_eq_Haswell", pairs, " ")
  printf "%-44s %10s %10s %14s\n", "ratio (equal work unless lib)", "cpu", "wall", "per-round cpu"
  for (p = 1; p <= np; p++) {
    split(pairs[p], ab, ":"); a = ab[1]; b = ab[2]
    if (!(a in mc) || !(b in mc)) continue
    for (r = 1; r <= R; r++) q[r] = cpu[a, r] / cpu[b, r]
    printf "%-44s %10.3f %10.3f %14.3f\n", a " / " b, mc[a] / mc[b], mw[a] / mw[b], med(q, R)
  }
  # RLtools as it ships does more dense work per update (targets per critic):
  # per FLOP of dense products, ours (AVX-512) against it.
  if (("ours_avx512" in mc) && ("rltools_lib_SkylakeX" in mc) && fl["ours"] > 0 && fl["lib"] > 0)
    printf "%-44s %10.3f %10.3f\n", "ours_avx512 / rltools_lib_SkylakeX per FLOP", \
      mc["ours_avx512"] * fl["ours"] / (mc["rltools_lib_SkylakeX"] * fl["lib"]), \
      mw["ours_avx512"] * fl["ours"] / (mw["rltools_lib_SkylakeX"] * fl["lib"])
  printf "\nMFLOP of dense products per update: ours %s, rltools eq %s, rltools lib %s\n", fl["ours"], fl["eq"], fl["lib"]
}' "$out/flops.txt" "$out/rows.txt"
echo
echo "load average around each measurement: $out/loadavg.log"
