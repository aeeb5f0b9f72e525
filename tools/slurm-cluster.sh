#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for tests/sweep_slurm.rs:
#
#   tools/slurm-cluster.sh start   # install if missing, configure, start munged, slurmctld, slurmd
#   tools/slurm-cluster.sh stop    # stop them by their pid files (never by name)
#
# Debian's munge, slurmctld, slurmd and slurm-client (installed with apt-get
# --no-install-recommends when missing; needs root). The settings are those that work in
# containers without systemd or cgroups: linuxproc process tracking,
# no task plugin, no accounting database, batch_sched_delay=0. State, spool, logs and pid
# files live under $SIEVEFLOW_SLURM_DIR (default /tmp/sieveflow-slurm), wiped on start.
set -euo pipefail

DIR="${SIEVEFLOW_SLURM_DIR:-/tmp/sieveflow-slurm}"
CONF=/etc/slurm/slurm.conf
MUNGE_PID=/run/munge/munged.pid

log() { echo "slurm-cluster: $*" >&2; }

# Is the pid in this file a live process (a zombie is not: killed daemons stay zombies
# until PID 1 reaps them)?
alive() {
  local pid
  [[ -f "$1" ]] || return 1
  pid=$(cat "$1" 2>/dev/null) || return 1
  [[ "$pid" =~ ^[0-9]+$ ]] || return 1
  local stat
  stat=$(ps -o stat= -p "$pid" 2>/dev/null) || return 1
  [[ -n "$stat" && "$stat" != Z* ]]
}

stop_one() {
  local name=$1 pidfile=$2
  if alive "$pidfile"; then
    local pid
    pid=$(cat "$pidfile")
    log "stopping $name (pid $pid)"
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do
      alive "$pidfile" || break
      sleep 0.1
    done
    if alive "$pidfile"; then
      log "$name (pid $pid) ignored SIGTERM for 10 s: SIGKILL"
      kill -KILL "$pid" 2>/dev/null || true
    fi
  fi
  rm -f "$pidfile"
}

stop() {
  stop_one slurmd "$DIR/slurmd.pid"
  stop_one slurmctld "$DIR/slurmctld.pid"
  stop_one munged "$MUNGE_PID"
}

install() {
  local missing=()
  for bin in munged slurmctld slurmd sbatch; do
    command -v "$bin" >/dev/null 2>&1 || [[ -x "/usr/sbin/$bin" ]] || missing+=("$bin")
  done
  ((${#missing[@]} == 0)) && return 0
  log "installing munge slurmctld slurmd slurm-client (missing: ${missing[*]})"
  if [[ $(id -u) != 0 ]]; then
    log "not root: cannot install the packages"
    return 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends munge slurmctld slurmd slurm-client >/dev/null \
    || { apt-get update >/dev/null && apt-get install -y --no-install-recommends munge slurmctld slurmd slurm-client >/dev/null; }
}

start_munge() {
  if [[ ! -s /etc/munge/munge.key ]]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge:munge /etc/munge /etc/munge/munge.key
  chmod 0700 /etc/munge
  chmod 0400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  log "munged does not answer (munge -n | unmunge)"
  return 1
}

write_conf() {
  local host node
  host=$(hostname)
  # slurmctld and slurmd find each other by the hostname: make it resolve to loopback.
  if ! getent hosts "$host" >/dev/null; then
    echo "127.0.0.1 $host" >>/etc/hosts \
      || { log "the hostname $host does not resolve and /etc/hosts is not writable"; return 1; }
    log "added $host to /etc/hosts"
  fi
  # The node line as slurmd sees the machine: the real CPUs and memory.
  node=$(/usr/sbin/slurmd -C | head -n 1)
  mkdir -p /etc/slurm
  cat >"$CONF" <<EOF
# Written by sieveflow's tools/slurm-cluster.sh: a single-node cluster for the tests.
ClusterName=sieveflow
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SchedulerParameters=batch_sched_delay=0
$node
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  install
  # Stop the old daemons before wiping their state (or munged fails on its socket lock
  # and the live daemons lose their pid files).
  stop
  rm -rf "$DIR"
  mkdir -p "$DIR/state" "$DIR/spool"
  start_munge
  write_conf
  /usr/sbin/slurmctld
  /usr/sbin/slurmd
  for _ in $(seq 300); do
    if [[ "$(sinfo -h -o %t 2>/dev/null | head -n 1)" == idle ]]; then
      log "up: $(sinfo -h -o '%P %D %t %c' | head -n 1) (logs in $DIR)"
      return 0
    fi
    sleep 0.1
  done
  log "the node never became idle in 30 s: $(sinfo -h 2>&1 | head -n 3); logs in $DIR"
  return 1
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  *)
    echo "usage: $0 start|stop" >&2
    exit 2
    ;;
esac
