#!/usr/bin/env bash
# Stop the single-node cluster of tests/slurm/start-cluster.sh: cancel its jobs, then stop each
# daemon it started, by the PID it recorded (SIGTERM, SIGKILL after 20 s), newest first, and check
# that none of them and no process of a job is left. Exits non-zero if one was.
set -uo pipefail

STATE=${BCM_SLURM_DIR:-/tmp/bcm-slurm}
PIDS=$STATE/pids
log() { echo "stop-cluster: $*" >&2; }

if [ ! -e "$PIDS" ]; then
    log "nothing to stop ($PIDS does not exist)"
    exit 0
fi
export PATH=$PATH:/usr/sbin
unset SLURM_CONF
MARK="# Single-node test cluster written by tests/slurm/start-cluster.sh"

alive() { [ -e "/proc/$1" ] && ! grep -q '^State:.*Z' "/proc/$1/status" 2>/dev/null; }

# what the node's jobs left running: slurmstepd processes working in this cluster's spool directory,
# and any process of a job of this cluster (SLURM_JOB_ID and SLURM_CLUSTER_NAME=bcm in its environment)
steps() {
    local p env
    for p in /proc/[0-9]*; do
        if [ "$(cat "$p/comm" 2>/dev/null)" = slurmstepd ]; then
            [[ "$(readlink "$p/cwd" 2>/dev/null)" == "$STATE/spool"* ]] && echo "${p#/proc/}"
            continue
        fi
        env=$( { tr '\0' '\n' < "$p/environ"; } 2>/dev/null) || continue
        grep -qx "SLURM_CLUSTER_NAME=bcm" <<<"$env" && grep -q "^SLURM_JOB_ID=" <<<"$env" && echo "${p#/proc/}"
    done
    return 0
}

# jobs first, while slurmctld and slurmd still run, so their steps end cleanly
if grep -q '^slurmctld ' "$PIDS" && scontrol ping > /dev/null 2>&1; then
    jobs=$(squeue -h -o %i 2>/dev/null | tr '\n' ' ')
    if [ -n "${jobs// /}" ]; then
        log "cancelling jobs $jobs"
        # shellcheck disable=SC2086
        scancel $jobs 2>/dev/null || true
        for _ in $(seq 60); do
            [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.5
        done
    fi
fi

status=0
tac "$PIDS" | while read -r name pid; do
    [ -n "$pid" ] || continue
    if ! alive "$pid"; then
        log "$name ($pid) is not running"
        continue
    fi
    # the PID must still be the daemon recorded (not a reused PID)
    if ! tr '\0' ' ' < "/proc/$pid/cmdline" | grep -q "$name"; then
        log "$name ($pid): that PID is now another process; left alone"
        continue
    fi
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 40); do alive "$pid" || break; sleep 0.5; done
    if alive "$pid"; then
        log "$name ($pid) ignored SIGTERM for 20 s: SIGKILL"
        kill -KILL "$pid" 2>/dev/null
        sleep 0.5
    fi
    alive "$pid" && { log "$name ($pid) still runs"; exit 1; }
    log "stopped $name ($pid)"
done || status=1
if [ "$status" = 0 ]; then  # every daemon stopped: the cluster is gone
    mv "$PIDS" "$PIDS.stopped"
    for f in /etc/slurm/slurm.conf /etc/slurm/slurmdbd.conf; do
        [ -e "$f" ] && head -1 "$f" | grep -qxF "$MARK" && rm -f "$f"
    done
fi

left=$(steps)
if [ -n "$left" ]; then
    log "processes of jobs left running: $left; killing them (a job's processes escaped its end)"
    status=1
    # shellcheck disable=SC2086
    kill -KILL $left 2>/dev/null
    sleep 0.5
    left=$(steps)
    [ -n "$left" ] && { log "processes of jobs still running: $left"; status=1; }
fi
exit $status
