#!/usr/bin/env bash
# Stops the daemons scripts/slurm-start.sh started in STATE_DIR, by the PIDs it
# recorded, and no other process; the state folder stays for its logs.
#   scripts/slurm-stop.sh STATE_DIR
set -euo pipefail
state=${1:?usage: slurm-stop.sh STATE_DIR}
pids=$state/daemons.pids
[ -f "$pids" ] || exit 0

# Alive and still the program we started (a PID can be reused); a zombie
# (an orphan the container's init does not reap) counts as dead.
ours() {
  local name=$1 pid=$2 stat
  stat=$(cat "/proc/$pid/stat" 2>/dev/null) || return 1
  case "${stat##*) }" in Z* | X*) return 1 ;; esac
  tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "$name"
}

# Jobs still on the cluster go first, so no slurmstepd outlives its slurmd.
ctld=$(awk '$1 == "slurmctld" { print $2; exit }' "$pids")
if [ -n "$ctld" ] && ours slurmctld "$ctld"; then
  export SLURM_CONF=$state/slurm.conf
  scancel --me 2>/dev/null || true
  for _ in $(seq 100); do [ -z "$(squeue -h --me 2>/dev/null)" ] && break; sleep 0.1; done
fi

# Every node's slurmd first, munged last: the slurm daemons talk to munge
# while they stop. A line of a slurmd that scripts/slurm-node.sh killed (or
# restarted under a new PID) names a dead process and is passed over.
stop() {
  local name=$1 pid=$2
  ours "$name" "$pid" || return 0
  kill -TERM "$pid"
  for _ in $(seq 100); do ours "$name" "$pid" || break; sleep 0.1; done
  if ours "$name" "$pid"; then
    echo "slurm-stop: $name ($pid) ignored SIGTERM for 10 s; SIGKILL" >&2
    kill -KILL "$pid"
  fi
  echo "slurm-stop: stopped $name ($pid)"
}
for name in slurmd slurmctld munged; do
  while read -r n pid _; do
    [ "$n" = "$name" ] && stop "$name" "$pid"
  done <"$pids"
done
rm -f "$pids"
