#!/usr/bin/env bash
# Replays a harness's committed corpus and past crashes, then fuzzes it for a fixed number of
# executions from a copy of that corpus.
#   smoke.sh HARNESS CORPUS_DIR REGRESSIONS_DIR DICT RUNS SEED
# Seed and count are fixed, so a failure in CI reproduces with the same build however fast the
# machine (a time bound would not): the same command mutates the same inputs in the same order. (libFuzzer counts the replayed inputs as runs, so RUNS are added
# to their number, and it ends its last batch of mutations past the count: the controller's smoke
# asks for 479 and stops at 587, at the same count on every run of one build.)
set -euo pipefail
harness=$1 corpus=$2 regressions=$3 dict=$4 runs=$5 seed=$6
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/corpus" "$work/artifacts"
cp -r "$corpus"/. "$work/corpus"/
replayed=$(find "$corpus" "$regressions" -type f | wc -l)
total=$((replayed + runs))
echo "smoke.sh: $harness: $replayed committed inputs, then $runs executions (-seed=$seed -runs=$total)"
args=(-seed="$seed" -runs="$total" -rss_limit_mb=2048 -print_final_stats=1
      -artifact_prefix="$work/artifacts/")
[ -f "$dict" ] && args+=(-dict="$dict")
"$harness" "${args[@]}" "$work/corpus" "$regressions"
