#!/usr/bin/env bash
# Runs one harness for a bounded time from a copy of its committed corpus.
#   smoke.sh HARNESS CORPUS_DIR DICT SECONDS SEED
# The seed is fixed so that a failure in CI can be reproduced: the same command with the same
# seed mutates the same way (how far it gets in SECONDS depends on the machine's speed).
set -euo pipefail
harness=$1 corpus=$2 dict=$3 seconds=$4 seed=$5
echo "smoke.sh: $harness -seed=$seed for $seconds s"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$corpus"/. "$work"/
args=(-seed="$seed" -max_total_time="$seconds" -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/")
[ -f "$dict" ] && args+=(-dict="$dict")
"$harness" "${args[@]}" "$work"
