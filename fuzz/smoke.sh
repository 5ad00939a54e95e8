#!/usr/bin/env bash
# Replays a harness's committed corpus and past crashes, then fuzzes it for a fixed number of
# executions from a copy of that corpus.
#   smoke.sh HARNESS CORPUS_DIR REGRESSIONS_DIR DICT RUNS SEED
# Seed and count are fixed and the corpus is never reloaded during the run (-reload=0), so the
# same build mutates the same inputs in the same order however fast the machine (a time bound,
# or libFuzzer's once-a-second reload of the corpus directory, would not). libFuzzer counts the
# replayed inputs as runs (and an empty input first), so RUNS is what is left after the replay.
# On failure the copy of the corpus and libFuzzer's artifacts (the crashing input) are kept and
# their directory is printed.
set -euo pipefail
harness=$1 corpus=$2 regressions=$3 dict=$4 runs=$5 seed=$6
work=$(mktemp -d)
trap 'status=$?; if [ "$status" -eq 0 ]; then rm -rf "$work"; else
  echo "smoke.sh: the corpus copy and the artifacts are kept in $work" >&2; fi' EXIT
mkdir "$work/corpus" "$work/artifacts"
cp -r "$corpus"/. "$work/corpus"/
dirs=("$work/corpus")
[ -d "$regressions" ] && dirs+=("$regressions")
replayed=$(find "$corpus" "${dirs[@]:1}" -type f | wc -l)
args=(-seed="$seed" -runs="$((replayed + runs))" -reload=0 -rss_limit_mb=2048
      -print_final_stats=1 -artifact_prefix="$work/artifacts/")
[ -f "$dict" ] && args+=(-dict="$dict")
echo "smoke.sh: $replayed committed inputs, then $runs executions:"
echo "  $harness ${args[*]} ${dirs[*]}"
"$harness" "${args[@]}" "${dirs[@]}"
