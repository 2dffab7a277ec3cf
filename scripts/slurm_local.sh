#!/usr/bin/env bash
# slurm_local.sh start|stop|status: a one-node Slurm cluster on this machine, for testing the
# workflow's Slurm profile (workflow/profiles/slurm) without a real cluster.
#
#   start   installs what is missing (Debian's slurm-wlm and munge), writes a one-node
#           slurm.conf for this machine (its CPUs and memory, accounting_storage/none, a
#           job-completion log), starts munged (unless one answers already), slurmctld and slurmd
#           directly (no systemd) and waits until the node is idle. Needs root.
#   stop    ends only the daemons that `start` started (by the PIDs it recorded).
#   status  sinfo and the recorded daemons.
#
# State, configuration and logs go to $JAMLINES_SLURM_DIR (default /var/tmp/jamlines-slurm):
# slurm.conf, jobcomp.log (one line per finished job, with its JobState), slurmctld.log,
# slurmd.log, started (the daemons this script started). Clients find the configuration through
# SLURM_CONF=$JAMLINES_SLURM_DIR/slurm.conf (`source $JAMLINES_SLURM_DIR/env`); when the system
# has no /etc/slurm/slurm.conf, `start` also links it there (and `stop` removes that link).
# Ports: JAMLINES_SLURMCTLD_PORT (6817), JAMLINES_SLURMD_PORT (6818).
# Exit status: 0 done, 1 failed, 2 usage, 3 cannot run here (not root, or the packages cannot be
# installed): a test may skip on 3.
set -euo pipefail

DIR=${JAMLINES_SLURM_DIR:-/var/tmp/jamlines-slurm}
CONF=$DIR/slurm.conf
CTLD_PORT=${JAMLINES_SLURMCTLD_PORT:-6817}
SLURMD_PORT=${JAMLINES_SLURMD_PORT:-6818}
PROG=slurm_local.sh

say() { echo "$PROG: $*" >&2; }

alive() {  # alive PID NAME: the process PID exists and is NAME
  local comm
  comm=$(cat "/proc/${1:-none}/comm" 2>/dev/null) && [[ -n ${1:-} && $comm == "$2"* ]]
}

install_missing() {  # through the project's setup script, which holds every install step
  local missing=() p
  for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [[ ${#missing[@]} -eq 0 ]] && return 0
  say "installing ${missing[*]} (scripts/setup.sh --no-build --slurm)"
  if ! bash "$(dirname "$0")/setup.sh" --no-build --slurm; then
    say "cannot install ${missing[*]}"
    return 3
  fi
}

munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

start_munge() {
  if munge_ok; then
    say "munged already answers: using it"
    return 0
  fi
  if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
    chmod 600 /etc/munge/munge.key
  fi
  install -d -o munge -g munge -m 0755 /run/munge
  install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
  runuser -u munge -- /usr/sbin/munged
  local i
  for i in $(seq 50); do
    munge_ok && break
    sleep 0.1
  done
  munge_ok || { say "munged did not start (see /var/log/munge/munged.log)"; return 1; }
  echo "munged $(cat /run/munge/munged.pid)" >>"$DIR/started"
}

write_conf() {
  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc)
  # RealMemory as slurmd measures it (MB), else from /proc/meminfo.
  mem=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -1)
  [[ -n $mem ]] || mem=$(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo)
  mkdir -p "$DIR/ctld" "$DIR/d"
  cat >"$CONF" <<EOF
# One-node Slurm for testing (scripts/slurm_local.sh): $host, $cpus CPUs, $mem MB.
ClusterName=jamlines-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$DIR/ctld
SlurmdSpoolDir=$DIR/d
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/jobcomp.log
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# Finished jobs stay visible to \`scontrol show job\` for an hour (no slurmdbd here).
MinJobAge=3600
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=60
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  echo "export SLURM_CONF=$CONF" >"$DIR/env"
  if [[ ! -e /etc/slurm/slurm.conf ]]; then
    mkdir -p /etc/slurm
    ln -s "$CONF" /etc/slurm/slurm.conf
    echo "link /etc/slurm/slurm.conf" >>"$DIR/started"
  fi
}

wait_idle() {
  local host state i
  host=$(hostname -s)
  for i in $(seq 120); do
    state=$(SLURM_CONF=$CONF sinfo -h -n "$host" -o %T 2>/dev/null | head -1 || true)
    case $state in
      idle | mixed | allocated) say "node $host is $state (SLURM_CONF=$CONF)"; return 0 ;;
      down* | drain* | fail*) SLURM_CONF=$CONF scontrol update nodename="$host" state=resume 2>/dev/null || true ;;
    esac
    sleep 0.5
  done
  say "the node did not become idle (state '${state:-none}'); see $DIR/slurmctld.log and $DIR/slurmd.log"
  return 1
}

start() {
  if [[ $(id -u) -ne 0 ]]; then
    say "needs root (it installs packages and starts the daemons)"
    return 3
  fi
  install_missing || return $?
  mkdir -p "$DIR"
  if [[ -f $DIR/started ]]; then
    local pid
    pid=$(awk '$1 == "slurmctld" {print $2}' "$DIR/started" | tail -1)
    if alive "$pid" slurmctld; then
      say "already started (slurmctld $pid): use '$PROG stop' first"
      wait_idle
      return $?
    fi
    stop_daemons quiet
  fi
  : >"$DIR/started"
  start_munge
  write_conf
  rm -f "$DIR/slurmctld.pid" "$DIR/slurmd.pid"
  slurmctld -f "$CONF" -c -i  # daemonizes; a clean state
  local i
  for i in $(seq 50); do [[ -s $DIR/slurmctld.pid ]] && break; sleep 0.1; done
  [[ -s $DIR/slurmctld.pid ]] || { say "slurmctld did not start: see $DIR/slurmctld.log"; tail -5 "$DIR/slurmctld.log" >&2 || true; return 1; }
  echo "slurmctld $(cat "$DIR/slurmctld.pid")" >>"$DIR/started"
  slurmd -f "$CONF"
  for i in $(seq 50); do [[ -s $DIR/slurmd.pid ]] && break; sleep 0.1; done
  [[ -s $DIR/slurmd.pid ]] || { say "slurmd did not start: see $DIR/slurmd.log"; tail -5 "$DIR/slurmd.log" >&2 || true; return 1; }
  echo "slurmd $(cat "$DIR/slurmd.pid")" >>"$DIR/started"
  wait_idle
}

stop_daemons() {  # stop_daemons [quiet]: the recorded daemons, newest first
  [[ -f $DIR/started ]] || { [[ ${1:-} == quiet ]] || say "nothing recorded as started in $DIR"; return 0; }
  local name pid i
  while read -r name pid; do
    if [[ $name == link ]]; then
      [[ -L $pid && $(readlink "$pid") == "$CONF" ]] && rm -f "$pid"
      continue
    fi
    if alive "$pid" "$name"; then
      kill -TERM "$pid" 2>/dev/null || true
      for i in $(seq 100); do alive "$pid" "$name" || break; sleep 0.1; done
      if alive "$pid" "$name"; then
        kill -KILL "$pid" 2>/dev/null || true
      fi
      [[ ${1:-} == quiet ]] || say "stopped $name ($pid)"
    fi
  done < <(tac "$DIR/started")
  rm -f "$DIR/started"
}

case ${1:-} in
  start) start ;;
  stop) stop_daemons ;;
  status)
    [[ -f $DIR/started ]] && cat "$DIR/started" || say "nothing started"
    SLURM_CONF=$CONF sinfo 2>/dev/null || true
    ;;
  *) echo "usage: $PROG start|stop|status" >&2; exit 2 ;;
esac
