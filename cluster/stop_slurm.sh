#!/usr/bin/env bash
# Stop the one-node cluster started by cluster/start_slurm.sh: slurmd,
# slurmctld, slurmdbd, then MariaDB and munged.  Each daemon is stopped by the
# pid in its own pid file (no pkill by name).  Safe to run when nothing runs.
#   KEEP_DB=1 cluster/stop_slurm.sh   leaves MariaDB and munged running
set -uo pipefail

RUN_DIR=/run/slurm

stop_pidfile() {   # name pidfile
    local name="$1" pidfile="$2" pid
    [ -s "$pidfile" ] || return 0
    pid="$(cat "$pidfile")"
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
        kill "$pid"
        for _ in $(seq 1 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.25; done
        if kill -0 "$pid" 2>/dev/null; then
            echo "stop_slurm: $name ($pid) still running, sending SIGKILL"
            kill -9 "$pid" 2>/dev/null
        fi
        echo "stop_slurm: stopped $name ($pid)"
    fi
    rm -f "$pidfile"
}

stop_pidfile slurmd    "$RUN_DIR/slurmd.pid"
stop_pidfile slurmctld "$RUN_DIR/slurmctld.pid"
stop_pidfile slurmdbd  "$RUN_DIR/slurmdbd.pid"
if [ "${KEEP_DB:-0}" != 1 ]; then
    stop_pidfile mariadbd /run/mysqld/mysqld.pid
    stop_pidfile munged   /run/munge/munged.pid
fi
exit 0
