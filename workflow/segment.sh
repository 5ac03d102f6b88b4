#!/usr/bin/env bash
# One segment of a long run: `snakemake -c2 ARGS...` from this tree, logged for the provenance.
#
#   export SNAKEMAKE_OUTPUT_CACHE=$HOME/.cache/bcm/snakemake    # outside the work tree: it outlives it
#   workflow/segment.sh levers fig4 fig5 fig6 fig8 fig9          # stop it any time; run it again to resume
#
# Appends one line per segment to $BCM_SEGMENTS (default: segments.tsv beside the cache directory):
# the tree's commit (with "+dirty" when it has uncommitted changes), start and end (UTC), wall
# time (s), Snakemake's exit code, the jobs it finished, and the arguments. Snakemake's own log
# is kept beside it (segment_<start>.log). results/PROVENANCE.md lists these lines.
#
# Stopped by SIGTERM, SIGINT or SIGHUP, it passes the signal on to Snakemake (which stops its
# jobs and keeps what has finished), waits for it (SIGKILL to it and its jobs after BCM_STOP_GRACE
# seconds, 60 by default) and still writes its line, with the signal named after the arguments.
set -u
: "${SNAKEMAKE_OUTPUT_CACHE:?set SNAKEMAKE_OUTPUT_CACHE to the cache directory of the run (outside the work tree)}"
cd "$(dirname "$0")/.."
mkdir -p "$SNAKEMAKE_OUTPUT_CACHE"
segments=${BCM_SEGMENTS:-$(dirname "$SNAKEMAKE_OUTPUT_CACHE")/segments.tsv}
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
[ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ] && commit="$commit+dirty"
start=$(date -u +%FT%TZ)
log=$(dirname "$segments")/segment_$(date -u +%Y%m%dT%H%M%S).log
t0=$SECONDS
stopped_by=""
# its own process group (job control on), so that a Snakemake killed after the grace period
# takes its running jobs with it instead of leaving them to finish as orphans
set -m
snakemake -c2 "$@" >"$log" 2>&1 </dev/null &
pid=$!
set +m
stop() {
  stopped_by=$1
  kill -TERM "$pid" 2>/dev/null
}
trap 'stop SIGTERM' TERM
trap 'stop SIGINT' INT
trap 'stop SIGHUP' HUP
wait "$pid"
rc=$?
if [ -n "$stopped_by" ]; then
  # the trap ended `wait` early: give Snakemake its grace period, then its exit code
  grace=$((SECONDS + ${BCM_STOP_GRACE:-60}))
  while kill -0 "$pid" 2>/dev/null && [ "$SECONDS" -lt "$grace" ]; do sleep 1; done
  kill -0 "$pid" 2>/dev/null && kill -KILL -- -"$pid" 2>/dev/null
  wait "$pid"
  rc=$?
fi
trap - TERM INT HUP
done_jobs=$(grep -c "^Finished jobid" "$log")
[ -s "$segments" ] || printf 'commit\tstart\tend\twall_s\trc\tjobs_finished\targs\n' >"$segments"
printf '%s\t%s\t%s\t%d\t%d\t%d\t%s\n' "$commit" "$start" "$(date -u +%FT%TZ)" $((SECONDS - t0)) "$rc" \
  "$done_jobs" "$*${stopped_by:+ (stopped by $stopped_by)}" >>"$segments"
tail -n 3 "$log"
exit "$rc"
