#!/usr/bin/env bash
# Starts a Slurm cluster on localhost for the tests, without systemd: its own
# munged, slurmctld and one slurmd per node, every file under STATE_DIR.
# Installs slurm-wlm and munge from Debian's packages if they are missing.
# Prints the slurm.conf path; clients need SLURM_CONF set to it.
#   scripts/slurm-start.sh [--nodes N] STATE_DIR   (stop with scripts/slurm-stop.sh STATE_DIR)
# One node (the default) is the machine itself. With N >= 2 the nodes n1..nN
# are N slurmd on this host, each with its own name, port, spool and log
# (Debian's slurmd is built with --enable-multiple-slurmd: `slurmd -N NAME`),
# sharing the host's CPUs and memory between them and its file system, as
# compute nodes share one. scripts/slurm-node.sh kills or restarts one.
# Facts behind the recipe: ../shared/notes/slurm.md (beside the repository).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
nodes=1
if [ "${1:-}" = --nodes ]; then
  nodes=${2:?usage: slurm-start.sh [--nodes N] STATE_DIR}
  shift 2
fi
case "$nodes" in
  '' | *[!0-9]* | 0) echo "slurm-start: --nodes takes a number from 1, not '$nodes'" >&2; exit 2 ;;
esac
state=${1:?usage: slurm-start.sh [--nodes N] STATE_DIR}
mkdir -p "$state"
state=$(cd "$state" && pwd)

missing=()
for p in slurm-wlm munge; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "slurm-start: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  { $SUDO apt-get -o DPkg::Lock::Timeout=300 update -qq &&
    $SUDO apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends "${missing[@]}"; } ||
    echo "slurm-start: apt-get could not install ${missing[*]}" >&2
fi
# What the cluster runs, found or not: a failed install names the missing tool.
for tool in munged slurmctld slurmd sbatch squeue; do
  if ! command -v "$tool" >/dev/null 2>&1 && [ ! -x "/usr/sbin/$tool" ]; then
    echo "MISSING TEST TOOL: slurm ($tool not found). Install it with \`bash scripts/install-deps.sh --tests\` (Debian packages slurm-wlm and munge)." >&2
    exit 1
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "slurm-start: the daemons run as root (SlurmUser=root); run this as root" >&2
  exit 1
fi

# munged runs as munge and makes its socket under STATE_DIR; a folder on the
# way that the daemons' users cannot traverse (a home folder of mode 700)
# gives a cluster whose jobs fail later with "No credential specified".
# Checked here, before anything starts.
for user in munge slurm; do
  id "$user" >/dev/null 2>&1 || continue
  if ! setpriv --reuid="$user" --regid="$(id -g "$user")" --clear-groups test -x "$state" 2>/dev/null; then
    blocker=$state
    probe=/
    IFS=/ read -ra parts <<<"${state#/}"
    for part in "${parts[@]}"; do
      probe=${probe%/}/$part
      if ! setpriv --reuid="$user" --regid="$(id -g "$user")" --clear-groups test -x "$probe" 2>/dev/null; then
        blocker=$probe
        break
      fi
    done
    echo "slurm-start: user $user cannot traverse $blocker ($(stat -c '%A %U:%G' "$blocker")), on the way to the" \
      "state folder $state; the cluster would start but its jobs would fail (munge: No credential specified)." \
      "Use a state folder every user can traverse, e.g. under /tmp. Nothing was started." >&2
    exit 1
  fi
done

# A cluster left from an earlier start in the same folder goes first.
bash "$here/slurm-stop.sh" "$state" >/dev/null
rm -rf "$state"/{munge,ctld,spool,log}
mkdir -p "$state"/{munge,ctld,spool,log}

# munge: a private socket, so a munged the machine already runs is left alone.
key=/etc/munge/munge.key
if [ ! -s "$key" ]; then
  mungekey --create --keyfile="$key"
  chown munge:munge "$key"
  chmod 400 "$key"
fi
chown munge:munge "$state/munge"
chmod 0755 "$state/munge"
socket=$state/munge/munge.socket
if [ ${#socket} -gt 100 ]; then  # a Unix socket path has at most 107 bytes
  echo "slurm-start: $socket is too long for a socket; use a shorter STATE_DIR" >&2
  exit 1
fi

# Free TCP ports for slurmctld and the slurmd (another cluster may hold 6817):
# slurmctld's, SlurmdPort, and with N >= 2 one more per node.
ports=$((nodes == 1 ? 2 : nodes + 2))
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ports_free() {
  local p
  for ((p = $1; p < $1 + ports; ++p)); do port_free "$p" || return 1; done
}
port=${PERNAV_SLURM_PORT:-6817}
while ! ports_free "$port"; do
  port=$((port + ports))
  [ "$port" -lt 7817 ] || { echo "slurm-start: no $ports free ports from 6817" >&2; exit 1; }
done

host=$(hostname -s)
hw=$(slurmd -C | head -n 1)
field() { sed -n "s/.*[[:space:]]$1=\([0-9]*\).*/\1/p" <<<"$hw"; }
cpus=$(field CPUs)
sockets=$(field SocketsPerBoard)
cores=$(field CoresPerSocket)
threads=$(field ThreadsPerCore)
memory=$(( $(field RealMemory) * 9 / 10 ))  # 100 % makes the node INVAL

if [ "$nodes" -eq 1 ]; then
  names=$host
  node_lines="NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus Sockets=$sockets CoresPerSocket=$cores ThreadsPerCore=$threads RealMemory=$memory State=UNKNOWN"
  per_node=""
  timeout=300  # Slurm's default
else
  # The host's CPUs and memory split between the nodes, so that the nodes
  # together run no more tasks at once than the machine has cores.
  node_cpus=$((cpus / nodes > 0 ? cpus / nodes : 1))
  node_memory=$((memory / nodes))
  names="" node_lines=""
  for ((i = 1; i <= nodes; ++i)); do
    names+=${names:+,}n$i
    node_lines+="NodeName=n$i NodeHostname=$host NodeAddr=127.0.0.1 Port=$((port + 1 + i)) CPUs=$node_cpus RealMemory=$node_memory State=UNKNOWN"$'\n'
    mkdir -p "$state/spool/n$i"
  done
  node_lines=${node_lines%$'\n'}
  per_node=-%n  # %n: each slurmd its own files
  # A node whose slurmd stops answering is down after this many seconds, and
  # its jobs end NODE_FAIL: short, so the node-loss test sees it in about
  # 25 s. A node that comes back rejoins by itself (ReturnToService=2).
  timeout=6
fi

conf=$state/slurm.conf
cat >"$conf" <<EOF
# Written by scripts/slurm-start.sh: a test cluster of $nodes node(s) on this host.
ClusterName=pernav-test
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool${per_node:+/%n}
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd$per_node.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd$per_node.log
SlurmdTimeout=$timeout
MailProg=/bin/true
ReturnToService=2
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# Job completion records, for sacct -c (node per task): accounting storage needs slurmdbd.
JobCompType=jobcomp/filetxt
JobCompLoc=$state/jobcomp.log
MpiDefault=none
$node_lines
PartitionName=debug Nodes=$names Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$conf

# Each daemon in the foreground under setsid, so $! is its PID; the stop
# script signals exactly these. A slurmd's line also names its node.
pids=$state/daemons.pids
: >"$pids"
start() {
  local name=$1 node=$2
  shift 2
  setsid "$@" </dev/null >"$state/log/$name${node:+-$node}.out" 2>&1 &
  echo "$name $!${node:+ $node}" >>"$pids"
}
start munged "" setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged -F --socket="$socket" \
  --pid-file="$state/munge/munged.pid" --log-file="$state/munge/munged.log" \
  --seed-file="$state/munge/munged.seed"
for _ in $(seq 100); do [ -S "$socket" ] && break; sleep 0.1; done
munge --socket="$socket" -n | unmunge --socket="$socket" >/dev/null

start slurmctld "" slurmctld -D -f "$conf"
if [ "$nodes" -eq 1 ]; then
  start slurmd "" slurmd -D -f "$conf"
else
  for ((i = 1; i <= nodes; ++i)); do start slurmd "n$i" slurmd -D -N "n$i" -f "$conf"; done
fi

for _ in $(seq 300); do
  idle=$(sinfo -h -N -o '%N %t' 2>/dev/null | awk '$2 == "idle" { print $1 }' | sort -u | paste -sd ' ')
  if [ -n "$idle" ] && [ "$(wc -w <<<"$idle")" -eq "$nodes" ]; then
    echo "slurm-start: $nodes node(s) idle ($idle; ports $port-$((port + ports - 1))); export SLURM_CONF=$conf"
    exit 0
  fi
  sleep 0.1
done
echo "slurm-start: the nodes did not all become idle in 30 s; logs in $state/log" >&2
sinfo -N >&2 || true
exit 1
