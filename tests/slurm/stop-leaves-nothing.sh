#!/usr/bin/env bash
# scripts/slurm-stop.sh STATE_DIR, then a check that nothing the cluster
# started is left: no live munged, slurmctld or slurmd whose command line
# names the state folder, and no slurmstepd of this cluster's jobs (it has
# its slurmd's environment, with SLURM_CONF in the state folder).
#   stop-leaves-nothing.sh SOURCE_DIR STATE_DIR
set -uo pipefail
src=$1 state=$2
bash "$src/scripts/slurm-stop.sh" "$state" || exit 1
live() {
  local pid stat
  for pid in $(pgrep -f "$1"); do
    stat=$(cat "/proc/$pid/stat" 2>/dev/null) || continue
    case "${stat##*) }" in Z* | X*) continue ;; esac  # an unreaped zombie is no process
    echo "$pid"
  done
}
left=$(live "^(/usr/sbin/)?(munged|slurmctld|slurmd) .*$state/" | paste -sd ' ')
steps=""
for pid in $(live "^slurmstepd"); do
  tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qx "SLURM_CONF=$state/slurm.conf" && steps+=" $pid"
done
if [ -n "$left$steps" ]; then
  echo "FAIL: left running: ${left:+daemons $left}${steps:+ steps$steps}"
  ps -o pid,stat,args -p $left $steps 2>/dev/null
  exit 1
fi
echo "slurm-stop left no process of $state"
