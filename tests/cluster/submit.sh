#!/bin/bash
# A local stand-in for a scheduler's submit command (snakemake-executor-plugin-cluster-generic):
# runs the job script in the background, detached, and prints its job id. The job's output
# and exit status go to $LOCAL_QUEUE/<id>.out and <id>.rc, which status.sh reads.
set -eu
queue="${LOCAL_QUEUE:?set LOCAL_QUEUE to the queue directory}"
mkdir -p "$queue"
id="job$(date +%s%N)$RANDOM"
jobscript="$1"
setsid bash -c 'bash "$1" > "$2.out" 2>&1; echo $? > "$2.rc.tmp"; mv "$2.rc.tmp" "$2.rc"' \
    _ "$jobscript" "$queue/$id" < /dev/null > /dev/null 2>&1 &
echo "$id"
