#!/usr/bin/env bash
# A single-node Slurm cluster on localhost for the scale-out tests (docs/scale-out.md), from
# Debian's slurm-wlm and munge, entirely inside DIR: its own munge key, munged socket, slurm.conf,
# state, spool, logs and pid files. Nothing of the machine's own Slurm or munge is used or touched.
#   slurm-cluster.sh start DIR   start it (prints why and exits non-zero when it cannot)
#   slurm-cluster.sh stop DIR    stop the daemons by their pid files (never by name)
# Then point the Slurm commands at it: export SLURM_CONF=DIR/slurm.conf
set -euo pipefail
cmd=${1:?usage: slurm-cluster.sh start|stop DIR}
dir=${2:?usage: slurm-cluster.sh start|stop DIR}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

fail() { echo "slurm-cluster: cannot start a localhost Slurm cluster: $*" >&2; exit 1; }

stop() {
    for p in slurmd slurmctld munged; do
        if [[ -f "$dir/$p.pid" ]]; then
            pid=$(cat "$dir/$p.pid")
            kill "$pid" 2>/dev/null || true
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -9 "$pid" 2>/dev/null || true
            rm -f "$dir/$p.pid"
        fi
    done
}

if [[ "$cmd" == stop ]]; then stop; exit 0; fi
[[ "$cmd" == start ]] || fail "unknown command $cmd (start or stop)"

for tool in munged slurmctld slurmd sbatch sinfo; do
    command -v "$tool" > /dev/null || fail "$tool is not installed (scripts/setup.sh installs slurm-wlm and munge)"
done
[[ $(id -u) == 0 ]] || fail "slurmd must run as root here (SlurmUser=root; the tests run as root in CI)"

# munge: a private key and socket.
if [[ ! -f "$dir/munge.key" ]]; then
    dd if=/dev/urandom of="$dir/munge.key" bs=1024 count=1 status=none
fi
chmod 0400 "$dir/munge.key"
mkdir -p "$dir/munge" && chmod 0700 "$dir/munge"
munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge.key" \
    --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/seed" \
    || fail "munged did not start (see $dir/munged.log)"
for _ in $(seq 50); do [[ -S "$dir/munge/munge.socket" ]] && break; sleep 0.1; done
munge -n -S "$dir/munge/munge.socket" | unmunge -S "$dir/munge/munge.socket" > /dev/null \
    || fail "munge -n | unmunge failed on the private socket"

# Ports: two free ones from the kernel.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 8 / 10 ))
mkdir -p "$dir/state" "$dir/spool"
cat > "$dir/slurm.conf" <<CONF
ClusterName=occnl-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmUser=root
SlurmdUser=root
ReturnToService=2
MinJobAge=600
KillWait=5
SchedulerParameters=sched_interval=1,sched_min_interval=100000
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
slurmctld -f "$dir/slurm.conf" || fail "slurmctld did not start (see $dir/slurmctld.log)"
slurmd -f "$dir/slurm.conf" || fail "slurmd did not start (see $dir/slurmd.log)"
for _ in $(seq 100); do
    state=$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)
    [[ "$state" == idle ]] && { echo "slurm-cluster: $host idle, SLURM_CONF=$dir/slurm.conf"; exit 0; }
    sleep 0.2
done
fail "the node is '${state:-not listed}' after 20 s, not idle (see $dir/slurmctld.log, $dir/slurmd.log)"
