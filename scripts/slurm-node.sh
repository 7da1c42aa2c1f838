#!/usr/bin/env bash
# One node of a test cluster of scripts/slurm-start.sh --nodes N, lost or back:
#   scripts/slurm-node.sh kill STATE_DIR NODE   the node dies as a machine would:
#       SIGKILL to its slurmd and to every process of the jobs running on it
#       (their slurmstepd and all below them), so that nothing reports their
#       end; slurmctld then finds the node silent, marks it down and ends its
#       jobs NODE_FAIL (SlurmdTimeout, about 25 s here).
#   scripts/slurm-node.sh start STATE_DIR NODE  a new slurmd for the node; it
#       rejoins as idle (ReturnToService=2).
#   scripts/slurm-node.sh freeze|thaw STATE_DIR NODE  SIGSTOP (SIGCONT) to the
#       same processes as kill: a test freezes the node, checks that the task it
#       means to lose has not ended in the meantime, then kills it (or thaws it
#       and picks another), so that a short task cannot finish between the
#       choice and the kill.
# Only processes this cluster started are touched: the slurmd by the PID the
# start script recorded, the job steps by the job ids slurmctld places on NODE.
set -euo pipefail
usage="usage: slurm-node.sh kill|freeze|thaw|start STATE_DIR NODE"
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
# PID and every descendant of it (one ps call: the freeze must be quick
# enough to land before a short task ends).
tree() {
  local all
  all=$(ps -e -o pid=,ppid=)
  local frontier=$1 found=$1 next
  while [ -n "$frontier" ]; do
    next=$(awk -v f=" $frontier " 'index(f, " " $2 " ") { print $1 }' <<<"$all" | paste -sd ' ')
    found+=${next:+ $next}
    frontier=$next
  done
  echo "$found"
}

# The node's slurmd, then every process of the jobs running on it, as
# "NAME: PIDS" lines; the slurmd first, so that once it is signalled no step
# can report its end through it.
node_processes() {
  local pid job step
  pid=$(slurmd_pid) || { echo "slurm-node: node $node has no slurmd of this cluster running" >&2; return 1; }
  echo "slurmd: $pid"
  for job in $(squeue -h -w "$node" -o %A); do
    for step in $(pgrep -f "^slurmstepd: \[$job\.") ; do
      echo "job $job: $(tree "$step")"
    done
  done
}
signal_node() {
  local listed line signalled=""
  listed=$(node_processes) || return 1
  while IFS= read -r line; do
    kill "-$1" ${line#*: } 2>/dev/null || true
    signalled+="${signalled:+; }$line"
  done <<<"$listed"
  echo "$signalled"
}

case "$action" in
  kill | freeze | thaw)
    declare -A signal=([kill]=KILL [freeze]=STOP [thaw]=CONT) verb=([kill]=killed [freeze]=froze [thaw]=thawed)
    signalled=$(signal_node "${signal[$action]}") || exit 1
    echo "slurm-node: ${verb[$action]} node $node ($signalled)"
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
