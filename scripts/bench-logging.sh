#!/usr/bin/env bash
# The Rerun logging-overhead runs of docs/demo.md ("What a recording costs"), in one sitting:
# each line is one `ask-to-act bench logging` command, with the commit, load and time it ran at.
# Run it on an otherwise idle machine: `bash scripts/bench-logging.sh | tee logging.txt`.
set -u
cd "$(dirname "$0")/.."
ASK=${ASK_TO_ACT:-ask-to-act}
run() {
  echo "### ask-to-act bench logging $*  (commit $(git rev-parse --short HEAD 2>/dev/null)," \
       "load $(cut -d' ' -f1 /proc/loadavg 2>/dev/null), $(date -u +%H:%M:%S))"
  "$ASK" bench logging "$@" 2>&1
  echo
}
run
run --no-log-process
run --size 160x120 --quality shipped
run --size 640x480 --quality shipped
run --size 640x480 --quality shipped --no-log-process
run
