#!/usr/bin/env bash
# A real single-node Slurm on this machine, for the Slurm back end's tests (issue 19):
#   scripts/slurm-local.sh start    install (Debian: slurmctld slurmd slurm-client munge) if
#                                   missing, configure a node `localhost`, start munged,
#                                   slurmctld and slurmd, wait until the node is idle
#   scripts/slurm-local.sh stop     stop the three daemons
#   scripts/slurm-local.sh status   sinfo
# Runs as root without systemd. Pid files live in /run/swarf-slurm so that a stale one from
# an earlier machine state does not stop a later start.
set -euo pipefail
RUN=/run/swarf-slurm
CONF=/etc/slurm/slurm.conf

install_if_missing() {
  local need=()
  command -v slurmctld >/dev/null 2>&1 || need+=(slurmctld)
  command -v slurmd >/dev/null 2>&1 || need+=(slurmd)
  command -v sbatch >/dev/null 2>&1 || need+=(slurm-client)
  command -v munged >/dev/null 2>&1 || need+=(munge)
  if [ ${#need[@]} -gt 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
  fi
}

configure() {
  mkdir -p "$RUN" /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
  chown slurm: /var/spool/slurmctld /var/log/slurm
  chown munge: /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge: /etc/munge/munge.key
  chmod 400 /etc/munge/munge.key
  # This machine's CPUs and memory, as slurmd sees them, under the node name localhost.
  local node
  node=$(slurmd -C | head -1 | sed -e 's/^NodeName=[^ ]*/NodeName=localhost NodeAddr=127.0.0.1/' -e 's/ UpTime=.*//')
  cat > "$CONF" <<CONFEOF
# Written by swarf's scripts/slurm-local.sh: a single-node cluster for tests.
ClusterName=swarf-local
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=slurm
AuthType=auth/munge
AuthInfo=cred_expire=10
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1,sched_interval=2
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=300
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobCompType=jobcomp/filetxt
JobCompLoc=/var/log/slurm/jobcomp.log
$node State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONFEOF
}

stop() {
  for d in slurmd slurmctld; do
    if [ -s "$RUN/$d.pid" ]; then kill "$(cat "$RUN/$d.pid")" 2>/dev/null || true; fi
  done
  pkill -x slurmd 2>/dev/null || true
  pkill -x slurmctld 2>/dev/null || true
  if [ -s "$RUN/munged.pid" ]; then kill "$(cat "$RUN/munged.pid")" 2>/dev/null || true; fi
  pkill -x munged 2>/dev/null || true
  for _ in $(seq 1 50); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || pgrep -x munged >/dev/null || break
    sleep 0.1
  done
  rm -f "$RUN"/*.pid
}

start() {
  install_if_missing
  stop
  configure
  runuser -u munge -- /usr/sbin/munged --pid-file="$RUN/munged.pid" 2>/dev/null \
    || /usr/sbin/munged --force --pid-file="$RUN/munged.pid"
  slurmctld -c
  slurmd -N localhost
  for _ in $(seq 1 60); do
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1 || true)
    case "$state" in
      idle*) echo "slurm: node localhost idle ($(sinfo -h -N -o '%c CPUs, %m MB'))"; return 0 ;;
      down*|drain*) scontrol update nodename=localhost state=resume 2>/dev/null || true ;;
    esac
    sleep 0.5
  done
  echo "slurm: the node did not come up idle (state: ${state:-none}); see /var/log/slurm/" >&2
  tail -5 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
  return 1
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) sinfo ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
