#!/bin/bash
# The status command of the local stand-in scheduler (see submit.sh): running, success or failed.
queue="${LOCAL_QUEUE:?set LOCAL_QUEUE to the queue directory}"
if [ ! -f "$queue/$1.rc" ]; then
    echo running
elif [ "$(cat "$queue/$1.rc")" = 0 ]; then
    echo success
else
    echo failed
fi
