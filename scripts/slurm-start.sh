#!/usr/bin/env bash
# Starts a single-node Slurm cluster on localhost for the tests, without
# systemd: its own munged, slurmctld and slurmd, every file under STATE_DIR.
# Installs slurm-wlm and munge from Debian's packages if they are missing.
# Prints the slurm.conf path; clients need SLURM_CONF set to it.
#   scripts/slurm-start.sh STATE_DIR      (stop with scripts/slurm-stop.sh STATE_DIR)
# Facts behind the recipe: ../shared/notes/slurm.md (beside the repository).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
state=${1:?usage: slurm-start.sh STATE_DIR}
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

# Two free TCP ports for slurmctld and slurmd (another cluster may hold 6817).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
port=${PERNAV_SLURM_PORT:-6817}
while ! { port_free "$port" && port_free $((port + 1)); }; do
  port=$((port + 2))
  [ "$port" -lt 7817 ] || { echo "slurm-start: no free port pair from 6817" >&2; exit 1; }
done

host=$(hostname -s)
hw=$(slurmd -C | head -n 1)
field() { sed -n "s/.*[[:space:]]$1=\([0-9]*\).*/\1/p" <<<"$hw"; }
cpus=$(field CPUs)
sockets=$(field SocketsPerBoard)
cores=$(field CoresPerSocket)
threads=$(field ThreadsPerCore)
memory=$(( $(field RealMemory) * 9 / 10 ))  # 100 % makes the node INVAL

conf=$state/slurm.conf
cat >"$conf" <<EOF
# Written by scripts/slurm-start.sh: a one-node test cluster.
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
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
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
JobCompType=jobcomp/none
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus Sockets=$sockets CoresPerSocket=$cores ThreadsPerCore=$threads RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$conf

# Each daemon in the foreground under setsid, so $! is its PID; the stop
# script signals exactly these.
pids=$state/daemons.pids
: >"$pids"
start() {
  local name=$1
  shift
  setsid "$@" </dev/null >"$state/log/$name.out" 2>&1 &
  echo "$name $!" >>"$pids"
}
start munged setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged -F --socket="$socket" \
  --pid-file="$state/munge/munged.pid" --log-file="$state/munge/munged.log" \
  --seed-file="$state/munge/munged.seed"
for _ in $(seq 100); do [ -S "$socket" ] && break; sleep 0.1; done
munge --socket="$socket" -n | unmunge --socket="$socket" >/dev/null

start slurmctld slurmctld -D -f "$conf"
start slurmd slurmd -D -f "$conf"

for _ in $(seq 300); do
  if [ "$(sinfo -h -N -o %t 2>/dev/null)" = idle ]; then
    echo "slurm-start: node $host idle (ports $port, $((port + 1))); export SLURM_CONF=$conf"
    exit 0
  fi
  sleep 0.1
done
echo "slurm-start: the node did not become idle in 30 s; logs in $state/log" >&2
sinfo -N >&2 || true
exit 1
