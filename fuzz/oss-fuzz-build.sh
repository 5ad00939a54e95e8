#!/bin/bash -eu
# Builds the harnesses the way OSS-Fuzz and ClusterFuzzLite expect: $CXX, $CXXFLAGS and
# $LIB_FUZZING_ENGINE come from the infrastructure (libFuzzer, AFL++ or honggfuzz, with the
# sanitizer it chose); harnesses, seed corpora and dictionaries go to $OUT.
src=${SRC:-$(cd "$(dirname "$0")/.." && pwd)}/qmpc
[ -d "$src" ] || src=$(cd "$(dirname "$0")/.." && pwd)
build=${WORK:-/tmp}/qmpc-fuzz-build
cmake -S "$src" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER="$CXX" -DCMAKE_CXX_FLAGS="$CXXFLAGS" \
  -DQMPC_BUILD_FUZZERS=ON -DQMPC_FUZZ_ENGINE="$LIB_FUZZING_ENGINE" -DQMPC_FUZZ_INSTRUMENT= \
  -DQMPC_BUILD_TESTS=OFF -DQMPC_BUILD_CLI=ON -DQMPC_BUILD_BENCHMARKS=OFF
cmake --build "$build" --target fuzz_fixed fuzz_controller fuzz_scenario
for name in fixed controller scenario; do
  cp "$build/fuzz/fuzz_$name" "$OUT/"
  (cd "$src/fuzz/corpus/$name" && zip -q -r "$OUT/fuzz_${name}_seed_corpus.zip" .)
  [ -f "$src/fuzz/dictionaries/$name.dict" ] && cp "$src/fuzz/dictionaries/$name.dict" "$OUT/fuzz_$name.dict"
done
