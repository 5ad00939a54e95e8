# Unity builds (the presets turn them on) pay where a library's sources share heavy
# instantiations; a harness's sources share little and compile better in parallel, one
# by one (measured: the numeric tests, five sources then, as one unity source, 277 s under
# the sanitizers).
set(CMAKE_UNITY_BUILD OFF)
# Fuzz harnesses. With QMPC_BUILD_FUZZERS (clang) they link a fuzzing engine
# (QMPC_FUZZ_ENGINE, default libFuzzer; OSS-Fuzz and ClusterFuzzLite pass $LIB_FUZZING_ENGINE,
# AFL++ builds with afl-clang-fast++ and -fsanitize=fuzzer). In every build with tests (unless
# QMPC_FUZZ_REPLAY is off, as in the test command's release build) each corpus file and each
# past crash is replayed by a ctest test: by the fuzzer, in its smoke (fuzz_smoke.NAME: the
# committed inputs, then a fixed number of mutations), where one is built; by the harness
# linked with replay_main.cpp elsewhere (fuzz_replay.NAME; the test command's release build
# leaves it to the sanitizer build's fuzzers).
set(QMPC_FUZZ_ENGINE "-fsanitize=fuzzer" CACHE STRING "Link flags of the fuzzing engine")
# The ctest smoke: after the committed inputs, a fixed number of executions from a fixed seed, so
# that a build mutates the same inputs however fast the machine (a few seconds each under the
# sanitizers).
set(QMPC_FUZZ_SMOKE_RUNS "fixed=20000;controller=100;scenario=3000;certificate=400" CACHE STRING
    "Executions of each harness after its committed inputs in the ctest smoke (harness=runs;...)")
option(QMPC_FUZZ_REPLAY "Without a fuzzing engine: replay the corpora with replay_main.cpp" ON)
set(QMPC_FUZZ_SMOKE_SEED 1 CACHE STRING "libFuzzer's -seed in the ctest smoke (fixed: reproducible)")

set(harnesses fixed controller scenario certificate)
set(fixed_sources fuzz_fixed.cpp)
set(controller_sources fuzz_controller.cpp)
# the scenario harness drives the parser and whole command lines: it links the CLI library, which
# in a fuzzer build carries the coverage instrumentation (see qmpc_build_flags)
set(scenario_sources fuzz_scenario.cpp)
set(certificate_sources fuzz_certificate.cpp)

function(qmpc_harness_deps target name)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${target} PRIVATE qmpc_build_flags qmpc::reports)
  target_link_libraries(${target} PRIVATE qmpc_shared_host_step)
  # the fuzzers compile with the libraries' flags and share their precompiled header; the replay
  # programs add QMPC_TEST_OPTIMIZATION, which can differ from the header's level (clang refuses
  # a header built with __OPTIMIZE__ in a -O0 compile, and GCC warns), so they parse their own
  if(QMPC_BUILD_FUZZERS)
    qmpc_library_pch(${target})
  endif()
  if(name STREQUAL "certificate")
    target_link_libraries(${target} PRIVATE qmpc::proofs)
    target_compile_definitions(${target} PRIVATE
      QMPC_FUZZ_CERTIFY_SCENARIO="${PROJECT_SOURCE_DIR}/scenarios/quadcopter_rate.json")
  endif()
  if(name STREQUAL "scenario")
    target_link_libraries(${target} PRIVATE qmpc_cli_lib)
    target_compile_definitions(${target} PRIVATE
      QMPC_FUZZ_SCENARIO="${PROJECT_SOURCE_DIR}/scenarios/wang_example_1_2_constrained.json")
  endif()
endfunction()

foreach(name IN LISTS harnesses)
  if(name STREQUAL "scenario" AND NOT TARGET qmpc_cli_lib)
    continue() # a build without the CLI has nothing for this harness to drive
  endif()
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(QMPC_BUILD_FUZZERS)
    add_executable(fuzz_${name} ${${name}_sources})
    qmpc_harness_deps(fuzz_${name} ${name})
    target_link_options(fuzz_${name} PRIVATE ${QMPC_FUZZ_ENGINE})
    if(QMPC_BUILD_TESTS)
      # the smoke: the fuzzer replays every committed input (corpus and past crashes), then
      # mutates a copy of the corpus for a fixed number of executions
      set(runs "")
      foreach(entry IN LISTS QMPC_FUZZ_SMOKE_RUNS)
        if(entry MATCHES "^${name}=([0-9]+)$")
          set(runs ${CMAKE_MATCH_1})
        endif()
      endforeach()
      if(runs STREQUAL "")
        message(FATAL_ERROR "QMPC_FUZZ_SMOKE_RUNS has no entry ${name}=N")
      endif()
      add_test(NAME fuzz_smoke.${name}
               COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1:malloc_context_size=2
                       ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh $<TARGET_FILE:fuzz_${name}>
                       ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                       ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
                       ${CMAKE_CURRENT_SOURCE_DIR}/dictionaries/${name}.dict
                       ${runs} ${QMPC_FUZZ_SMOKE_SEED})
      set_tests_properties(fuzz_smoke.${name} PROPERTIES TIMEOUT 300 COST 100)
    endif()
  elseif(QMPC_BUILD_TESTS AND QMPC_FUZZ_REPLAY)
    # without a fuzzing engine, replay_main.cpp replays every input once
    add_executable(replay_${name} replay_main.cpp ${${name}_sources})
    qmpc_harness_deps(replay_${name} ${name})
    target_compile_options(replay_${name} PRIVATE ${QMPC_TEST_OPTIMIZATION})
    add_test(NAME fuzz_replay.${name} COMMAND replay_${name} ${inputs})
  endif()
endforeach()
