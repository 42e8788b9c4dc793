#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for trying kanagawa's farm
# path on a real scheduler (and for tests/farm_slurm.rs).
#
# usage: farm/slurm/localhost.sh start|stop|status
#
# start: writes a slurm.conf for this host (every CPU, most of the memory) and
#        a munge key into $KANAGAWA_SLURM_DIR (default /tmp/kanagawa-slurm),
#        starts munged, slurmctld and slurmd on it and waits until the node
#        takes jobs. Nothing under /etc is touched: the daemons and every
#        Slurm command find the cluster through SLURM_CONF, which the script
#        prints as a line to eval:   eval "$(farm/slurm/localhost.sh start)"
# stop:  stops the daemons it started.
# status: prints SLURM_CONF=... and exits 0 when the node takes jobs.
#
# Needs Debian's slurm-wlm and munge (apt-get install slurm-wlm munge) and
# root: slurmd starts jobs as their user.
set -euo pipefail

DIR=${KANAGAWA_SLURM_DIR:-/tmp/kanagawa-slurm}
CONF="$DIR/slurm.conf"
SOCKET="$DIR/munge/munge.socket"
HOST=$(hostname -s)

die() { echo "farm/slurm/localhost.sh: $*" >&2; exit 1; }

node_ready() {
    SLURM_CONF="$CONF" sinfo -h -N -o '%t' 2>/dev/null | grep -Eq '^(idle|mix|alloc)'
}

write_conf() {
    local cpus mem
    cpus=$(nproc)
    mem=$(( $(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo) * 9 / 10 ))
    mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/munge"
    chmod 700 "$DIR/munge"
    cat >"$CONF" <<EOF
# Written by farm/slurm/localhost.sh: one node, this host.
ClusterName=kanagawa
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCKET
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldPort=${KANAGAWA_SLURMCTLD_PORT:-6917}
SlurmdPort=${KANAGAWA_SLURMD_PORT:-6918}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2,bf_interval=1
ReturnToService=2
MpiDefault=none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
    command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null \
        || die "Slurm is not installed (apt-get install slurm-wlm munge)"
    if [ -f "$CONF" ] && node_ready; then
        echo "export SLURM_CONF=$CONF"
        return
    fi
    [ "$(id -u)" = 0 ] || die "needs root to start the daemons (slurmd starts jobs as their user)"
    write_conf
    if [ ! -f "$DIR/munge/munge.key" ]; then
        dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
        chmod 400 "$DIR/munge/munge.key"
    fi
    if ! [ -S "$SOCKET" ] || ! munge -n -S "$SOCKET" >/dev/null 2>&1; then
        munged --force -S "$SOCKET" --key-file="$DIR/munge/munge.key" \
            --pid-file="$DIR/munge/munged.pid" --log-file="$DIR/log/munged.log" \
            --seed-file="$DIR/munge/munged.seed" \
            || die "munged did not start (see $DIR/log/munged.log)"
    fi
    SLURM_CONF="$CONF" slurmctld -i || die "slurmctld did not start (see $DIR/log/slurmctld.log)"
    SLURM_CONF="$CONF" slurmd || die "slurmd did not start (see $DIR/log/slurmd.log)"
    for _ in $(seq 1 60); do
        if node_ready; then
            echo "export SLURM_CONF=$CONF"
            return
        fi
        sleep 1
    done
    die "the node did not come up within 60 s (see $DIR/log/)"
}

stop() {
    for pid in "$DIR/slurmd.pid" "$DIR/slurmctld.pid" "$DIR/munge/munged.pid"; do
        if [ -f "$pid" ]; then
            kill "$(cat "$pid")" 2>/dev/null || true
            rm -f "$pid"
        fi
    done
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    status) echo "SLURM_CONF=$CONF"; node_ready ;;
    *) die "usage: $0 start|stop|status" ;;
esac
