#!/usr/bin/env bash
# scripts/slurm-start.sh with its state folder inside a folder of mode 700
# (a private home): it must exit 1 naming the folder in the way, and start
# nothing (no pid file, no daemon with that folder in its command line).
#   refuses-private-state.sh SOURCE_DIR WORK_DIR
set -uo pipefail
src=$1 work=$2
rm -rf "$work"
mkdir -p "$work/home"
chmod 700 "$work/home"
out=$(bash "$src/scripts/slurm-start.sh" --nodes 2 "$work/home/cluster" 2>&1)
rc=$?
fail=0
[ "$rc" -eq 1 ] || { echo "FAIL: exit code $rc, not 1"; fail=1; }
grep -q "user munge cannot traverse $work/home (drwx------" <<<"$out" ||
  { echo "FAIL: the message does not name $work/home"; fail=1; }
[ ! -e "$work/home/cluster/daemons.pids" ] || { echo "FAIL: daemons were recorded"; fail=1; }
if pgrep -f "^(/usr/sbin/)?(munged|slurmctld|slurmd) .*$work/home/cluster" >/dev/null; then
  echo "FAIL: daemons started: $(pgrep -af "^(/usr/sbin/)?(munged|slurmctld|slurmd) .*$work/home/cluster")"
  fail=1
fi
echo "slurm-start said: $out"
rm -rf "$work"
exit $fail
