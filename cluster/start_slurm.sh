#!/usr/bin/env bash
# Start a one-node SLURM cluster on this machine (controller and compute node
# = this host, loopback only) with accounting through slurmdbd + MariaDB, so
# that `sacct` works (snakemake-executor-plugin-slurm queries job status with
# sacct by default).
#
# Idempotent: if the cluster already answers and the node is idle/mixed/
# allocated, nothing is restarted.  Fails loudly (non-zero exit, log tails) if
# a daemon does not come up.
#
#   cluster/install_slurm.sh      # once: packages
#   cluster/start_slurm.sh        # writes /etc/slurm/*.conf, starts daemons
#   cluster/stop_slurm.sh         # stops them again
#
# Environment knobs:
#   SLURM_PARTITION   partition name                     (default: debug)
#   SLURM_MEM_MARGIN  MB of memory kept back from slurm  (default: 2048)
#   SLURM_MAX_TIME    partition MaxTime                  (default: 1-00:00:00)
#   SLURM_FORCE_RESTART=1  rewrite config and restart even if it is running
set -euo pipefail

PARTITION="${SLURM_PARTITION:-debug}"
MEM_MARGIN="${SLURM_MEM_MARGIN:-2048}"
MAX_TIME="${SLURM_MAX_TIME:-1-00:00:00}"
CLUSTER_NAME="localcluster"
CONF_DIR=/etc/slurm
LOG_DIR=/var/log/slurm
STATE_DIR=/var/spool/slurmctld
SPOOL_DIR=/var/spool/slurmd
RUN_DIR=/run/slurm
DB_NAME=slurm_acct_db
DB_USER=slurm
DB_PASS=slurmdbpass        # local loopback-only database of a test cluster
HOST="$(hostname -s)"

die() {
    echo "start_slurm: ERROR: $*" >&2
    for f in "$LOG_DIR"/slurmctld.log "$LOG_DIR"/slurmd.log "$LOG_DIR"/slurmdbd.log \
             /var/log/munge/munged.log "$LOG_DIR"/mariadb.log; do
        if [ -s "$f" ]; then echo "---- tail $f" >&2; tail -n 20 "$f" >&2; fi
    done
    exit 1
}
log() { echo "start_slurm: $*"; }

[ "$(id -u)" -eq 0 ] || die "must run as root (it writes /etc/slurm and starts daemons)"
command -v slurmctld >/dev/null || die "slurmctld not found: run cluster/install_slurm.sh first"

node_state() { sinfo -h -N -n "$HOST" -o '%T' 2>/dev/null | head -n1; }

pid_alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

# Accounting must answer too: slurmdbd stays up when MariaDB dies, but sacct then fails with
# "Unable to connect to database".
if [ "${SLURM_FORCE_RESTART:-0}" != 1 ] && scontrol ping 2>/dev/null | grep -q UP \
        && pid_alive "$RUN_DIR/slurmd.pid" && pid_alive "$RUN_DIR/slurmdbd.pid" \
        && mariadb-admin --protocol=socket ping >/dev/null 2>&1 \
        && sacct -n -X -S now >/dev/null 2>&1; then
    st="$(node_state || true)"
    case "$st" in
        idle*|mixed*|allocated*|completing*)
            log "cluster already running (node $HOST: $st)"; exit 0 ;;
    esac
    log "controller up but node state is '$st': restarting"
fi

# Stop whatever half-running state there is before (re)configuring.
KEEP_DB=1 "$(dirname "$0")/stop_slurm.sh" >/dev/null 2>&1 || true

mkdir -p "$CONF_DIR" "$LOG_DIR" "$STATE_DIR" "$SPOOL_DIR" "$RUN_DIR"
chown slurm:slurm "$LOG_DIR" "$STATE_DIR" "$RUN_DIR"

# ---------------------------------------------------------------- node size
read -r CPUS SOCKETS CORES THREADS TOTAL_MEM < <(
    slurmd -C | awk '/^NodeName/ {
        for (i = 1; i <= NF; i++) { split($i, kv, "="); v[kv[1]] = kv[2] }
        print v["CPUs"], v["SocketsPerBoard"], v["CoresPerSocket"], v["ThreadsPerCore"], v["RealMemory"] }')
[ -n "${TOTAL_MEM:-}" ] || die "could not parse 'slurmd -C' output: $(slurmd -C 2>&1)"
REAL_MEM=$(( TOTAL_MEM - MEM_MARGIN ))
[ "$REAL_MEM" -gt 512 ] || REAL_MEM=$(( TOTAL_MEM * 9 / 10 ))
log "node $HOST: CPUs=$CPUS Sockets=$SOCKETS Cores=$CORES Threads=$THREADS RealMemory=$REAL_MEM (of $TOTAL_MEM MB)"

# ---------------------------------------------------------------- munge
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
chmod 0755 /run/munge
[ -s /etc/munge/munge.key ] || die "/etc/munge/munge.key missing: run cluster/install_slurm.sh"
if ! pgrep -u munge -x munged >/dev/null; then
    runuser -u munge -- /usr/sbin/munged || die "munged failed to start"
fi
for _ in $(seq 1 20); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.5; done
munge -n | unmunge >/dev/null || die "munge round trip (munge -n | unmunge) failed"
log "munged ok"

# ---------------------------------------------------------------- MariaDB
mkdir -p /run/mysqld && chown mysql:mysql /run/mysqld
if [ ! -d /var/lib/mysql/mysql ]; then
    mariadb-install-db --user=mysql --datadir=/var/lib/mysql >/dev/null || die "mariadb-install-db failed"
fi
if ! mariadb-admin --protocol=socket ping >/dev/null 2>&1; then
    touch "$LOG_DIR/mariadb.log"; chown mysql:mysql "$LOG_DIR/mariadb.log"
    # loopback only: no TCP listener at all, slurmdbd uses the unix socket.
    # setsid: mariadbd does not daemonize itself; in the caller's session/process group it is
    # killed (SIGKILL, no "shutdown" line in its log) when that job is cleaned up, while the
    # self-daemonizing slurm daemons survive, and sacct then fails.
    setsid nohup /usr/sbin/mariadbd --user=mysql --skip-networking \
        --socket=/run/mysqld/mysqld.sock --pid-file=/run/mysqld/mysqld.pid \
        --log-error="$LOG_DIR/mariadb.log" \
        --innodb-buffer-pool-size=256M --innodb-lock-wait-timeout=900 \
        >/dev/null 2>&1 &
    for _ in $(seq 1 60); do mariadb-admin --protocol=socket ping >/dev/null 2>&1 && break; sleep 0.5; done
    mariadb-admin --protocol=socket ping >/dev/null 2>&1 || die "mariadbd did not come up"
fi
mariadb --protocol=socket <<SQL || die "could not create the accounting database"
CREATE DATABASE IF NOT EXISTS $DB_NAME;
CREATE USER IF NOT EXISTS '$DB_USER'@'localhost' IDENTIFIED BY '$DB_PASS';
GRANT ALL ON $DB_NAME.* TO '$DB_USER'@'localhost';
FLUSH PRIVILEGES;
SQL
log "mariadb ok"

# ---------------------------------------------------------------- configs
cat > "$CONF_DIR/slurmdbd.conf" <<EOF
# written by cluster/start_slurm.sh
AuthType=auth/munge
DbdHost=localhost
DbdAddr=127.0.0.1
SlurmUser=slurm
LogFile=$LOG_DIR/slurmdbd.log
PidFile=$RUN_DIR/slurmdbd.pid
StorageType=accounting_storage/mysql
StorageHost=localhost
StoragePort=3306
StorageUser=$DB_USER
StoragePass=$DB_PASS
StorageLoc=$DB_NAME
EOF
chown slurm:slurm "$CONF_DIR/slurmdbd.conf"
chmod 600 "$CONF_DIR/slurmdbd.conf"

cat > "$CONF_DIR/slurm.conf" <<EOF
# written by cluster/start_slurm.sh: a one-node cluster on loopback
ClusterName=$CLUSTER_NAME
SlurmctldHost=$HOST(127.0.0.1)
AuthType=auth/munge
SlurmUser=slurm
SlurmdUser=root
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$STATE_DIR
SlurmdSpoolDir=$SPOOL_DIR
SlurmctldPidFile=$RUN_DIR/slurmctld.pid
SlurmdPidFile=$RUN_DIR/slurmd.pid
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
MailProg=/bin/true
# no cgroups in this sandbox (gVisor): plain /proc based tracking
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=30
MpiDefault=none
SwitchType=switch/none
LaunchParameters=use_interactive_step
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# keep finished jobs visible to squeue/scontrol for an hour (slurm default:
# 300 s) so that the executor plugin can use squeue for job status
MinJobAge=3600
KillWait=10
InactiveLimit=0
Waittime=0
SlurmctldTimeout=60
SlurmdTimeout=60
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoragePort=6819
AccountingStoreFlags=job_comment
JobCompType=jobcomp/none
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS Sockets=$SOCKETS CoresPerSocket=$CORES ThreadsPerCore=$THREADS RealMemory=$REAL_MEM State=UNKNOWN
PartitionName=$PARTITION Nodes=$HOST Default=YES MaxTime=$MAX_TIME State=UP OverSubscribe=NO
EOF
# ---------------------------------------------------------------- slurmdbd
/usr/sbin/slurmdbd || die "slurmdbd failed to start"
for _ in $(seq 1 60); do sacctmgr -n list cluster >/dev/null 2>&1 && break; sleep 0.5; done
sacctmgr -n list cluster >/dev/null 2>&1 || die "slurmdbd does not answer (sacctmgr list cluster)"
if ! sacctmgr -n -P list cluster format=cluster | grep -qx "$CLUSTER_NAME"; then
    sacctmgr -i add cluster "$CLUSTER_NAME" >/dev/null || die "sacctmgr add cluster failed"
fi
log "slurmdbd ok"

# ---------------------------------------------------------------- slurmctld, slurmd
/usr/sbin/slurmctld -i || die "slurmctld failed to start"
for _ in $(seq 1 40); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.5; done
scontrol ping 2>/dev/null | grep -q UP || die "slurmctld does not answer (scontrol ping)"
log "slurmctld ok"

/usr/sbin/slurmd || die "slurmd failed to start"

# an account for every local user who will submit (root and the caller)
if ! sacctmgr -n -P list account format=account | grep -qx default; then
    sacctmgr -i add account default Description="local test account" Organization=local >/dev/null \
        || die "sacctmgr add account failed"
fi
for u in root ${SUDO_USER:-}; do
    if ! sacctmgr -n -P list user "$u" format=user | grep -qx "$u"; then
        sacctmgr -i add user "$u" account=default DefaultAccount=default >/dev/null \
            || die "sacctmgr add user $u failed"
    fi
done

st=""
for _ in $(seq 1 60); do
    st="$(node_state || true)"
    case "$st" in idle*|mixed*|allocated*) break ;; esac
    # a node left DOWN/DRAIN from an earlier run: resume it
    case "$st" in down*|drain*) scontrol update nodename="$HOST" state=resume 2>/dev/null || true ;; esac
    sleep 1
done
case "$st" in
    idle*|mixed*|allocated*) ;;
    *) scontrol show node "$HOST" >&2 || true; die "node $HOST did not become idle (state: '${st:-none}')" ;;
esac
log "slurmd ok, node $HOST is $st"
sinfo
