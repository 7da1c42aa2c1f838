#!/usr/bin/env bash
# One node of a test cluster of scripts/slurm-start.sh --nodes N, lost or back:
#   scripts/slurm-node.sh kill STATE_DIR NODE   the node dies as a machine would:
#       SIGKILL to its slurmd and to every process of the jobs running on it
#       (their slurmstepd and all below them), so that nothing reports their
#       end; slurmctld then finds the node silent, marks it down and ends its
#       jobs NODE_FAIL (SlurmdTimeout, about 25 s here).
#   scripts/slurm-node.sh start STATE_DIR NODE  a new slurmd for the node; it
#       rejoins as idle (ReturnToService=2).
# Only processes this cluster started are touched: the slurmd by the PID the
# start script recorded, the job steps by the job ids slurmctld places on NODE.
set -euo pipefail
usage="usage: slurm-node.sh kill|start STATE_DIR NODE"
action=${1:?$usage}
state=${2:?$usage}
node=${3:?$usage}
state=$(cd "$state" && pwd)
pids=$state/daemons.pids
export SLURM_CONF=$state/slurm.conf
[ -f "$pids" ] || { echo "slurm-node: no cluster in $state" >&2; exit 1; }
grep -q "^NodeName=$node " "$SLURM_CONF" || { echo "slurm-node: $SLURM_CONF has no node $node" >&2; exit 1; }

alive() {
  local stat
  stat=$(cat "/proc/$1/stat" 2>/dev/null) || return 1
  case "${stat##*) }" in Z* | X*) return 1 ;; esac
}
slurmd_pid() {
  local pid
  pid=$(awk -v n="$node" '$1 == "slurmd" && $3 == n { p = $2 } END { print p }' "$pids")
  [ -n "$pid" ] && alive "$pid" && tr '\0' ' ' <"/proc/$pid/cmdline" | grep -q "slurmd .*-N $node " && echo "$pid"
}
# PID and every descendant of it, from /proc (ps would do, but is not everywhere).
tree() {
  local all
  all=$(for s in /proc/[0-9]*/stat; do
    stat=$(cat "$s" 2>/dev/null) || continue
    pid=${s#/proc/}
    rest=${stat##*) }
    set -- $rest
    echo "${pid%/stat} $2"
  done)
  local frontier=$1 found=$1 next
  while [ -n "$frontier" ]; do
    next=$(awk -v f=" $frontier " 'index(f, " " $2 " ") { print $1 }' <<<"$all" | paste -sd ' ')
    found+=${next:+ $next}
    frontier=$next
  done
  echo "$found"
}

case "$action" in
  kill)
    pid=$(slurmd_pid) || { echo "slurm-node: node $node has no slurmd of this cluster running" >&2; exit 1; }
    jobs=$(squeue -h -w "$node" -o %A | paste -sd ' ')
    # The slurmd first: once it is gone no step can report its end through it.
    kill -KILL "$pid"
    killed="slurmd $pid"
    for job in $jobs; do
      for step in $(pgrep -f "^slurmstepd: \[$job\.") ; do
        victims=$(tree "$step")
        kill -KILL $victims 2>/dev/null || true
        killed+="; job $job: $victims"
      done
    done
    echo "slurm-node: killed node $node ($killed)"
    ;;
  start)
    if pid=$(slurmd_pid); then echo "slurm-node: node $node already runs slurmd $pid" >&2; exit 1; fi
    setsid slurmd -D -N "$node" -f "$SLURM_CONF" </dev/null >>"$state/log/slurmd-$node.out" 2>&1 &
    echo "slurmd $! $node" >>"$pids"
    for _ in $(seq 600); do
      if [ "$(sinfo -h -N -n "$node" -o %t 2>/dev/null)" = idle ]; then
        echo "slurm-node: node $node idle again (slurmd $!)"
        exit 0
      fi
      sleep 0.1
    done
    echo "slurm-node: node $node not idle 60 s after its slurmd started: $(sinfo -h -N -n "$node" -o '%t %E')" >&2
    exit 1
    ;;
  *) echo "$usage" >&2; exit 2 ;;
esac
