#!/bin/bash
# A one-node Slurm "cluster" on this machine, to try the array path of `smap bench` without
# a real cluster (Debian 12, as root): installs slurm-wlm (and munge), writes a minimal
# /etc/slurm/slurm.conf with this host as its only node, and starts munged, slurmctld and
# slurmd. Not needed to build or test smap; docs/BENCH.md says what it was checked with.
#   bench/slurm/local-cluster.sh start    install if needed, configure, start the daemons
#   bench/slurm/local-cluster.sh stop     stop the daemons this script started
set -euo pipefail

action=${1:-}
case "$action" in
  start|stop) ;;
  *) sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac
[ "$(id -u)" -eq 0 ] || { echo "local-cluster.sh: run as root" >&2; exit 2; }

stop_pidfile() {
  local f=$1
  [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null && echo "stopped $(basename "$f" .pid)"
  rm -f "$f"
}

if [ "$action" = stop ]; then
  stop_pidfile /run/slurmd.pid
  stop_pidfile /run/slurmctld.pid
  stop_pidfile /run/munge/munged.pid
  exit 0
fi

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm
fi
host=$(hostname -s)
cpus=$(nproc)
memory_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 8 / 10 ))

# munge: the package creates /etc/munge/munge.key; munged refuses to run as root.
install -d -o munge -g munge -m 0755 /run/munge
install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge
[ -f /run/munge/munged.pid ] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null ||
  runuser -u munge -- /usr/sbin/munged
munge -n | unmunge > /dev/null

mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat > /etc/slurm/slurm.conf <<CONF
# Written by smap's bench/slurm/local-cluster.sh: one node, this host.
ClusterName=smaplocal
SlurmctldHost=${host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
NodeName=${host} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${memory_mb} State=UNKNOWN
PartitionName=debug Nodes=${host} Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld
sleep 2
slurmd
sleep 2
sinfo
