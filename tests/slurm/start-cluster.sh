#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, with accounting, for the SLURM tests
# (tests/test_slurm_cluster.py) and for trying the SLURM profile by hand (docs/workflow.md, "SLURM").
#
#   tests/slurm/start-cluster.sh     # as root; then sinfo, sbatch, sacct and snakemake see the cluster
#   tests/slurm/stop-cluster.sh      # stops every daemon this script started
#
# Debian 12 (Slurm 22.05). Installs slurm-wlm, slurmdbd, munge and mariadb-server from Debian when
# they are missing (no service is started by the packages: the daemons run here, in the foreground
# of their own session, from a state directory). The configuration goes where Slurm's commands look
# for it, /etc/slurm/slurm.conf and slurmdbd.conf, as on a real cluster: inside a job, the
# jobstep executor (snakemake-executor-plugin-slurm-jobstep) drops the SLURM_* variables (SLURM_CONF
# too) before its `srun`, which must then find the configuration there. The
# script refuses to overwrite a slurm.conf it did not write; the stop script removes both files. One node (this machine, its CPUs and memory as
# `slurmd -C` reports them), one partition `debug`, proctrack/pgid and task/none (no cgroups
# needed), accounting through slurmdbd on a private MariaDB instance, and one account `bcm` for the
# user running the script. Runs as root. Ends when `sinfo` shows the node idle.
#
# Environment: BCM_SLURM_DIR (state directory, default /tmp/bcm-slurm), BCM_SLURM_PORT (first of
# four TCP ports on 127.0.0.1: slurmctld, slurmd, slurmdbd, MariaDB; default 6817).
set -euo pipefail

STATE=${BCM_SLURM_DIR:-/tmp/bcm-slurm}
PORT=${BCM_SLURM_PORT:-6817}
CTLD_PORT=$PORT SLURMD_PORT=$((PORT + 1)) DBD_PORT=$((PORT + 2)) DB_PORT=$((PORT + 3))
CLUSTER=bcm ACCOUNT=bcm PARTITION=debug
USER_NAME=$(id -un)

log() { echo "start-cluster: $*" >&2; }
die() { log "$*"; exit 1; }

[ "$(id -u)" = 0 ] || die "run as root (the daemons and the package install need it)"
if [ -e "$STATE/pids" ] && [ -s "$STATE/pids" ]; then
    die "$STATE/pids exists: a cluster from this state directory may be running (tests/slurm/stop-cluster.sh stops it)"
fi

# --- packages -------------------------------------------------------------------------------------
need=()
for pair in slurmctld:slurmctld slurmd:slurmd sinfo:slurm-client slurmdbd:slurmdbd munged:munge mariadbd:mariadb-server; do
    command -v "${pair%%:*}" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "${pair%%:*}" >/dev/null 2>&1 || need+=("${pair#*:}")
done
export PATH=$PATH:/usr/sbin
if [ ${#need[@]} -gt 0 ]; then
    log "installing ${need[*]} from Debian"
    t0=$SECONDS
    # keep the packages' init scripts from starting their services: the daemons run from $STATE
    rc_policy_added=
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d
        rc_policy_added=1
    fi
    for attempt in 1 2 3 4 5 6; do  # another apt may hold the dpkg lock for a while
        if DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
            slurm-wlm slurm-client slurmdbd munge mariadb-server > "/tmp/bcm-slurm-apt.log" 2>&1; then
            break
        fi
        [ "$attempt" = 6 ] && { [ -n "$rc_policy_added" ] && rm -f /usr/sbin/policy-rc.d; tail -20 /tmp/bcm-slurm-apt.log >&2; die "apt-get install failed"; }
        if grep -q "Could not get lock" /tmp/bcm-slurm-apt.log; then
            sleep 10                                    # another apt runs: wait for it
        else
            apt-get update -q > /dev/null 2>&1 || true  # e.g. no package lists yet
        fi
    done
    [ -n "$rc_policy_added" ] && rm -f /usr/sbin/policy-rc.d
    log "installed in $((SECONDS - t0)) s"
fi

# --- state directory and configuration -------------------------------------------------------------
rm -rf "$STATE"
mkdir -p "$STATE"/{log,ctld,spool,db,munge}
: > "$STATE/pids"
chown munge:munge "$STATE/munge"
chmod 700 "$STATE/munge"

ETC=/etc/slurm
MARK="# Single-node test cluster written by tests/slurm/start-cluster.sh"
for f in "$ETC/slurm.conf" "$ETC/slurmdbd.conf"; do
    if [ -e "$f" ] && ! head -1 "$f" | grep -qxF "$MARK"; then
        die "$f exists and is not this script's: this machine has its own Slurm configuration"
    fi
done
mkdir -p "$ETC"
unset SLURM_CONF

node=$(slurmd -C | head -1)             # NodeName=<host> CPUs=.. Boards=.. ... RealMemory=..
host=$(hostname -s)
node=${node/NodeName=* CPUs=/NodeName=$host NodeAddr=127.0.0.1 CPUs=}
cpus=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$node")
mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node")
mem=$((mem * 95 / 100))                # leave the OS room; slurmd refuses a node smaller than configured
node=$(sed "s/RealMemory=[0-9]*/RealMemory=$mem/" <<<"$node")

cat > "$ETC/slurm.conf" <<EOF
$MARK
ClusterName=$CLUSTER
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/spool
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
# no cgroups: a process tracker and a task plugin that need none. proctrack/pgid, not linuxproc: when a
# job is killed (time limit, scancel), its batch shell dies first and the Snakemake it ran is
# reparented to init, out of linuxproc's process tree, where it then hangs on; pgid signals the
# job's whole process group, so the SIGKILL after KillWait reaches it
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=30
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=127.0.0.1
AccountingStoragePort=$DBD_PORT
# sacct shows each job's comment (the SLURM executor's rule_<rule>_wildcards_<wildcards>)
AccountingStoreFlags=job_comment
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=5,bf_interval=5
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
# a job over its time limit is signalled at once and killed 5 s later
KillWait=5
OverTimeLimit=0
MessageTimeout=20
MinJobAge=300
MpiDefault=none
$node State=UNKNOWN
PartitionName=$PARTITION Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

DB_PASS=$(od -An -N12 -tx1 /dev/urandom | tr -d ' \n')
cat > "$ETC/slurmdbd.conf" <<EOF
$MARK
AuthType=auth/munge
DbdAddr=127.0.0.1
DbdHost=$host
DbdPort=$DBD_PORT
SlurmUser=root
LogFile=$STATE/log/slurmdbd.log
PidFile=$STATE/slurmdbd.pid
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$DB_PORT
StorageUser=slurm
StoragePass=$DB_PASS
StorageLoc=slurm_acct_db
EOF
chmod 600 "$ETC/slurmdbd.conf"

# Start a daemon in the foreground of its own session, logging to $STATE/log/<name>.out, and record
# its PID (the stop script stops exactly these PIDs).
start() {
    local name=$1; shift
    setsid "$@" > "$STATE/log/$name.out" 2>&1 < /dev/null &
    echo "$name $!" >> "$STATE/pids"
}
wait_for() {  # wait_for <what> <seconds> <command...>
    local what=$1 secs=$2; shift 2
    local t=0
    until "$@" > /dev/null 2>&1; do
        t=$((t + 1))
        if [ "$t" -ge $((secs * 2)) ]; then
            log "$what: not ready after $secs s"
            tail -n 20 "$STATE"/log/*.out "$STATE"/log/*.log 2>/dev/null >&2 || true
            return 1
        fi
        sleep 0.5
    done
}
trap 'log "failed; stopping what was started"; "$(dirname "$0")/stop-cluster.sh" >&2 || true' ERR

# --- munge ------------------------------------------------------------------------------------------
if [ ! -s /etc/munge/munge.key ]; then
    log "creating the munge key"
    mkdir -p /etc/munge
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
fi
mkdir -p /run/munge && chown munge:munge /run/munge && chmod 755 /run/munge
if munge -n 2>/dev/null | unmunge > /dev/null 2>&1; then
    log "munged already runs here: using it"
else
    start munged setpriv --reuid=munge --regid=munge --init-groups \
        munged --foreground --key-file=/etc/munge/munge.key --socket=/run/munge/munge.socket.2 \
        --pid-file="$STATE/munge/munged.pid" --log-file="$STATE/munge/munged.log" --seed-file="$STATE/munge/munged.seed"
    wait_for munged 20 sh -c 'munge -n | unmunge'
fi

# --- MariaDB and slurmdbd -----------------------------------------------------------------------------
mariadb-install-db --no-defaults --datadir="$STATE/db" --user=root --skip-test-db \
    --auth-root-authentication-method=socket > "$STATE/log/mariadb-install.out" 2>&1
start mariadbd mariadbd --no-defaults --datadir="$STATE/db" --user=root --socket="$STATE/mysqld.sock" \
    --bind-address=127.0.0.1 --port="$DB_PORT" --skip-name-resolve --pid-file="$STATE/mariadbd.pid" \
    --log-error="$STATE/log/mariadb.log" --innodb-buffer-pool-size=64M --innodb-log-file-size=16M
wait_for mariadbd 60 mariadb --no-defaults -S "$STATE/mysqld.sock" -uroot -e 'select 1'
mariadb --no-defaults -S "$STATE/mysqld.sock" -uroot <<EOF
CREATE USER 'slurm'@'127.0.0.1' IDENTIFIED BY '$DB_PASS';
CREATE DATABASE slurm_acct_db;
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';
EOF
start slurmdbd slurmdbd -D
wait_for slurmdbd 60 sacctmgr -n list cluster
sacctmgr -i -Q add cluster "$CLUSTER" > /dev/null
sacctmgr -i -Q add account "$ACCOUNT" cluster="$CLUSTER" description="bcm tests" organization=bcm > /dev/null
sacctmgr -i -Q add user "$USER_NAME" account="$ACCOUNT" cluster="$CLUSTER" defaultaccount="$ACCOUNT" > /dev/null

# --- slurmctld and slurmd ---------------------------------------------------------------------------------
start slurmctld slurmctld -D -i
wait_for slurmctld 60 scontrol ping
start slurmd slurmd -D -N "$host"
wait_for "node $host idle" 90 sh -c "sinfo -h -n '$host' -o %T | grep -qx idle"
trap - ERR

log "up in $SECONDS s: $(sinfo -h -o '%P %D %c CPUs %m MB %T') (node $host; account $ACCOUNT; accounting: slurmdbd)"
log "configuration: $ETC/slurm.conf; state and logs: $STATE; stop: tests/slurm/stop-cluster.sh"
