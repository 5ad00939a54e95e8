#!/usr/bin/env bash
# Runs one harness for a bounded time from a copy of its committed corpus.
#   smoke.sh HARNESS CORPUS_DIR DICT SECONDS
set -euo pipefail
harness=$1 corpus=$2 dict=$3 seconds=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$corpus"/. "$work"/
args=(-max_total_time="$seconds" -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/")
[ -f "$dict" ] && args+=(-dict="$dict")
"$harness" "${args[@]}" "$work"
