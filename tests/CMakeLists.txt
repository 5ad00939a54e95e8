# Unity builds (the presets turn them on) pay where a library's sources share heavy
# instantiations. A test program's sources share less; what decides is the compiler. GCC
# instantiates, in every source that uses the precompiled header, the templates that the
# header's inline functions name (gtest's, RapidCheck's, the JSON library's...): about 5000
# functions, 1.9 s before the first line of the test. So with GCC each test program is one
# unity source (QMPC_TEST_UNITY): a from-scratch release build's compile jobs took 376 s
# against 404 s (before the programs below were merged). Clang does that work once, in the
# header (-fpch-instantiate-templates, which CMake passes): the sanitizer build's test sources
# took 173 s as one source a program against 177 s one by one, so there they stay apart and an
# edit recompiles one source.
set(CMAKE_UNITY_BUILD OFF)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(qmpc_test_unity_default ON)
else()
  set(qmpc_test_unity_default OFF)
endif()
option(QMPC_TEST_UNITY "Compile each test program as one source" ${qmpc_test_unity_default})
find_package(GTest REQUIRED)
find_package(rapidcheck REQUIRED)

# RapidCheck in CI: a fixed seed and a bounded case count (override with RC_PARAMS).
set(QMPC_RC_PARAMS "seed=20261213 max_success=200" CACHE STRING "RapidCheck parameters for ctest")

# The paths the tests need, in a generated header rather than -D flags: every test target then
# compiles with the same flags and they all share one precompiled header (pch.hpp).
string(CONCAT qmpc_test_paths "#pragma once\n"
       "#define QMPC_SCENARIO_DIR \"${PROJECT_SOURCE_DIR}/scenarios\"\n"
       "#define QMPC_TEST_TMP \"${CMAKE_CURRENT_BINARY_DIR}\"\n")
if(QMPC_BUILD_CLI)
  string(APPEND qmpc_test_paths "#define QMPC_CLI_PATH \"$<TARGET_FILE:qmpc>\"\n")
endif()
# Under the sanitizers a whole-program run costs five to six times what it costs in the release
# build; a test that runs the program with much work may do less there (it says how).
if(QMPC_SANITIZE)
  string(APPEND qmpc_test_paths "#define QMPC_TEST_SANITIZED 1\n")
endif()
find_program(QMPC_CHROMIUM NAMES chromium chromium-browser)
if(QMPC_CHROMIUM)
  string(APPEND qmpc_test_paths "#define QMPC_CHROMIUM \"${QMPC_CHROMIUM}\"\n")
endif()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/qmpc_test_paths.hpp CONTENT "${qmpc_test_paths}")

if(QMPC_BUILD_CLI)
  set(qmpc_test_libs qmpc_cli_lib)
else()
  set(qmpc_test_libs qmpc::reports)
endif()
# qmpc_test_pch_target(NAME OPTIONS...): the test programs' precompiled header, compiled with
# the test programs' flags and OPTIONS (their optimisation level).
function(qmpc_test_pch_target name)
  add_library(${name} OBJECT pch.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  target_link_libraries(${name} PRIVATE qmpc_build_flags GTest::gtest GTest::gmock rapidcheck
                        rapidcheck_gtest ${qmpc_test_libs})
  target_compile_options(${name} PRIVATE ${ARGN})
  target_link_libraries(${name} PRIVATE qmpc_shared_host_step)
  target_precompile_headers(${name} PRIVATE pch.hpp)
  set_target_properties(${name} PROPERTIES QMPC_NO_FUZZ_COVERAGE ON)
endfunction()
qmpc_test_pch_target(qmpc_test_pch ${QMPC_TEST_OPTIMIZATION})
# The HEAVY programs' own copy where their level differs (under the sanitizers, -O1): parsing
# the header's contents cost each of their sources about 4.5 s.
if(NOT qmpc_heavy_tests_share_pch)
  qmpc_test_pch_target(qmpc_heavy_test_pch ${QMPC_HEAVY_TEST_OPTIMIZATION})
endif()

# What many tests use (problems, generators), compiled once.
add_library(qmpc_test_support STATIC support/problems.cpp support/generators.cpp)
target_include_directories(qmpc_test_support PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(qmpc_test_support PRIVATE qmpc_build_flags GTest::gtest GTest::gmock rapidcheck
                      rapidcheck_gtest ${qmpc_test_libs})
target_compile_options(qmpc_test_support PRIVATE ${QMPC_TEST_OPTIMIZATION})
target_link_libraries(qmpc_test_support PRIVATE qmpc_shared_host_step)
target_precompile_headers(qmpc_test_support REUSE_FROM qmpc_test_pch)
if(QMPC_TEST_UNITY)
  set_target_properties(qmpc_test_support PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endif()
set_target_properties(qmpc_test_support PROPERTIES QMPC_NO_FUZZ_COVERAGE ON)

# qmpc_test(NAME [COST N] [SHARDS N] [HEAVY] SOURCES...): ctest runs the program in SHARDS
# processes (googletest's own sharding: the i-th test goes to shard i mod N), not one process per
# test: under the sanitizers a process start costs 0.1 to 0.16 s, about 70 s over the 566 tests
# (their sum was 345 s; the sharded run's test step took 134 s where it had taken 173 s). A failing shard prints the failing tests
# (--gtest_brief); `NAME --gtest_filter=...` runs one test. COST orders a fresh run (ctest starts
# costly tests first, so that the long ones do not end a parallel run alone). HEAVY: the program
# spends its time in code it compiles itself, so it is optimised (QMPC_HEAVY_TEST_OPTIMIZATION);
# where that level differs from the shared precompiled header's (QMPC_TEST_OPTIMIZATION: under the
# sanitizers, -O1 against -O0) it parses its own headers, and in a release build, where both
# defaults are -Og, it reuses the header too (qmpc_heavy_tests_share_pch, CMakeLists.txt).
function(qmpc_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "HEAVY" "COST;SHARDS" "")
  if(NOT arg_COST)
    set(arg_COST 0)
  endif()
  if(NOT arg_SHARDS)
    set(arg_SHARDS 1)
  endif()
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  set_target_properties(${name} PROPERTIES QMPC_NO_FUZZ_COVERAGE ON) # never fuzzed
  if(QMPC_TEST_UNITY)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  target_link_libraries(${name} PRIVATE qmpc_build_flags GTest::gtest_main GTest::gmock
                        rapidcheck rapidcheck_gtest qmpc_test_support ${qmpc_test_libs})
  target_link_libraries(${name} PRIVATE qmpc_shared_host_step)
  if(arg_HEAVY)
    target_compile_options(${name} PRIVATE ${QMPC_HEAVY_TEST_OPTIMIZATION})
    if(qmpc_heavy_tests_share_pch)
      target_precompile_headers(${name} REUSE_FROM qmpc_test_pch)
    else()
      target_precompile_headers(${name} REUSE_FROM qmpc_heavy_test_pch)
    endif()
  else()
    target_compile_options(${name} PRIVATE ${QMPC_TEST_OPTIMIZATION})
    target_precompile_headers(${name} REUSE_FROM qmpc_test_pch)
  endif()
  math(EXPR last "${arg_SHARDS} - 1")
  foreach(i RANGE ${last})
    set(test ${name})
    if(arg_SHARDS GREATER 1)
      set(test ${name}.${i})
    endif()
    add_test(NAME ${test} COMMAND ${name} --gtest_brief=1)
    set_tests_properties(${test} PROPERTIES
      ENVIRONMENT "RC_PARAMS=${QMPC_RC_PARAMS};GTEST_TOTAL_SHARDS=${arg_SHARDS};GTEST_SHARD_INDEX=${i}"
      COST ${arg_COST} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
endfunction()

# The fixed-point arithmetic against its exact references, operand by operand (exhaustive over
# 16-bit formats): its time is in the arithmetic it compiles itself, so HEAVY. The traits and the
# properties, which run in under a second, stay at the tests' level (under the sanitizers, -O0:
# at -O1 their two sources took 25 s to compile).
qmpc_test(fixed_arithmetic_tests COST 90 SHARDS 6 HEAVY fixed_exhaustive_test.cpp
          fixed_random_test.cpp qvalue_twin_test.cpp products_sign_test.cpp)
qmpc_test(numerics_tests scalar_traits_test.cpp fixed_properties_test.cpp)

# find_package(qmpc) from an installed tree, proven by a separate consumer project.
add_test(NAME install.find_package_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DCXX=${CMAKE_CXX_COMPILER}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)

# A program per area, not per source: with GCC each program is one unity source, and each saves
# the 1.9 s that every source pays for the precompiled header (see the top of this file).
# The model, the step in every representation, the scenarios and the archetype scalar:
qmpc_test(core_tests core_test.cpp hildreth_typed_test.cpp scenario_test.cpp archetype_test.cpp)
qmpc_test(no_malloc_tests no_malloc_test.cpp) # its own program: it replaces operator new
qmpc_test(verification_tests COST 30 SHARDS 2 verification_test.cpp verification_properties_test.cpp remedies_test.cpp)
qmpc_test(twin_loop_tests COST 20 SHARDS 2 twin_loop_test.cpp dual_update_test.cpp support/typed_runner.cpp)

if(QMPC_BUILD_CLI)
  # the command line: its commands, the catalogue of bad inputs, the output module, processes
  qmpc_test(cli_tests COST 100 SHARDS 3 cli_test.cpp bad_input_test.cpp output_test.cpp
            process_test.cpp)
  add_dependencies(cli_tests qmpc)
  qmpc_test(report_tests COST 45 SHARDS 2 report_test.cpp)
  qmpc_test(gate_tests COST 40 SHARDS 2 gate_test.cpp)
  qmpc_test(target_tests target_test.cpp)
  qmpc_test(proofs_tests COST 95 SHARDS 4 proofs_test.cpp)
  add_test(NAME proofs.checker_links_nothing_else
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIBRARY=$<TARGET_FILE:qmpc_proof_checker>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/proofs/check_independent.cmake)
  # the negative control: the certifier, which takes its data from the core, must be refused
  add_test(NAME proofs.checker_links_nothing_else_negative_control
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIBRARY=$<TARGET_FILE:qmpc_proofs>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/proofs/check_independent.cmake)
  set_tests_properties(proofs.checker_links_nothing_else_negative_control PROPERTIES WILL_FAIL ON)

  # The project's own gate: the built-in scenarios against the committed baseline. After a
  # change that is meant to move a number: qmpc gate ... --update-baseline, and review the diff.
  file(GLOB qmpc_builtin_scenarios ${PROJECT_SOURCE_DIR}/scenarios/*.json)
  add_test(NAME gate.builtin_scenarios
           COMMAND qmpc gate ${qmpc_builtin_scenarios}
                   --baseline ${PROJECT_SOURCE_DIR}/baselines/builtin.json
                   --config ${PROJECT_SOURCE_DIR}/baselines/gate.json
                   --junit ${CMAKE_CURRENT_BINARY_DIR}/artefacts/gate.xml
                   --markdown ${CMAKE_CURRENT_BINARY_DIR}/artefacts/gate.md)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/artefacts)

  # The Debian package, unpacked into a scratch root and used from there (not in a sanitizer
  # build: its program is not one to ship).
  if(NOT QMPC_SANITIZE)
    add_test(NAME package.deb_installs_and_runs
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package
                     -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/quadcopter_rate.json
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run.cmake)
    set_tests_properties(package.deb_installs_and_runs PROPERTIES COST 50)
  endif()

  # index.html in headless Chromium (Debian's chromium, installed by scripts/setup). ON: required;
  # AUTO: when chromium is found; OFF: not built. The sanitizer build leaves it out (it tests the
  # page, not the arithmetic).
  set(QMPC_BROWSER_TEST "AUTO" CACHE STRING "Test the HTML report in headless Chromium")
  set_property(CACHE QMPC_BROWSER_TEST PROPERTY STRINGS AUTO ON OFF)
  if(NOT QMPC_BROWSER_TEST STREQUAL "OFF" AND NOT QMPC_SANITIZE)
    if(QMPC_CHROMIUM)
      qmpc_test(report_browser_tests COST 60 report_browser_test.cpp)
    elseif(QMPC_BROWSER_TEST STREQUAL "ON")
      message(FATAL_ERROR "QMPC_BROWSER_TEST=ON but chromium was not found (run scripts/setup)")
    else()
      message(WARNING "chromium not found: the browser test of the HTML report is not built")
    endif()
  endif()
endif()

# ---- the online step as a target runs it ------------------------------------------------------
# Its object for the host holds no thread-local symbol and calls nothing but memset/memcpy/memmove
# (no allocation, exception, I/O, event counter or trace); the same step with the verifier's
# trace is the negative control that the check must refuse. Built without the sanitizer flags,
# which instrument every object.
add_library(qmpc_step_object OBJECT target/step_instances.cpp)
target_link_libraries(qmpc_step_object PRIVATE qmpc::core)
add_library(qmpc_traced_step_object OBJECT target/traced_step_instance.cpp)
target_link_libraries(qmpc_traced_step_object PRIVATE qmpc::verify)
add_test(NAME step.no_verifier_symbols
         COMMAND ${CMAKE_COMMAND} "-DOBJECTS=$<TARGET_OBJECTS:qmpc_step_object>"
                 -DNM=${CMAKE_NM} -DREADELF=${CMAKE_READELF}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_symbols.cmake)
add_test(NAME step.no_verifier_symbols_negative_control
         COMMAND ${CMAKE_COMMAND} "-DOBJECTS=$<TARGET_OBJECTS:qmpc_traced_step_object>"
                 -DNM=${CMAKE_NM} -DREADELF=${CMAKE_READELF}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_symbols.cmake)
set_tests_properties(step.no_verifier_symbols_negative_control PROPERTIES
                     PASS_REGULAR_EXPRESSION "holds a thread-local symbol|calls [a-z_:]*qmpc")

# The step compiled for each microcontroller with Debian's cross compiler (scripts/setup installs
# it). ON: required; AUTO: when arm-none-eabi-g++ is found; OFF: not built.
set(QMPC_TARGET_TESTS "AUTO" CACHE STRING "Compile the online step for the Cortex-M targets")
set_property(CACHE QMPC_TARGET_TESTS PROPERTY STRINGS AUTO ON OFF)
if(NOT QMPC_TARGET_TESTS STREQUAL "OFF")
  find_program(QMPC_ARM_GXX arm-none-eabi-g++)
  if(QMPC_ARM_GXX)
    include(qmpc_targets)
    set(step_includes -I${PROJECT_SOURCE_DIR}/numerics/include -I${PROJECT_SOURCE_DIR}/core/include)
    foreach(t IN LISTS QMPC_TARGETS)
      add_test(NAME target.step_compiles.${t}
               COMMAND ${QMPC_ARM_GXX} ${QMPC_TARGET_FLAGS_${t}} ${QMPC_TARGET_BASE_FLAGS}
                       ${QMPC_TARGET_WARNINGS} ${step_includes} -c
                       ${CMAKE_CURRENT_SOURCE_DIR}/target/step_instances.cpp
                       -o ${CMAKE_CURRENT_BINARY_DIR}/step-${t}.o)
    endforeach()
    # the step measured in QEMU, bit for bit against the host
    find_program(QMPC_QEMU_SYSTEM_ARM qemu-system-arm)
    if(QMPC_BUILD_CLI AND QMPC_QEMU_SYSTEM_ARM)
      qmpc_test(target_cost_tests COST 80 SHARDS 3 target_cost_test.cpp)
    elseif(QMPC_TARGET_TESTS STREQUAL "ON")
      message(FATAL_ERROR "QMPC_TARGET_TESTS=ON but qemu-system-arm was not found (run scripts/setup)")
    endif()
    # what the step includes: its own headers and the standard library's, nothing else
    add_test(NAME target.step_includes_only_portable_headers
             COMMAND ${CMAKE_COMMAND} -DCXX=${QMPC_ARM_GXX} "-DFLAGS=${QMPC_TARGET_BASE_FLAGS}"
                     "-DINCLUDES=${step_includes}"
                     -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/target/step_instances.cpp
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_includes.cmake)
  elseif(QMPC_TARGET_TESTS STREQUAL "ON")
    message(FATAL_ERROR "QMPC_TARGET_TESTS=ON but arm-none-eabi-g++ was not found (run scripts/setup)")
  else()
    message(WARNING "arm-none-eabi-g++ not found: the target builds of the step are not tested")
  endif()
endif()

# ---- genericity (the archetype scalar's test is one of core_tests) -----------------------------

# Each compile-fail case must fail to compile with its readable message (PASS_REGULAR_EXPRESSION:
# the exit code is ignored, the message must be there) and compile without QMPC_COMPILE_FAIL
# (the control, so that the failure is the one meant).
set(compile_flags -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR}/numerics/include
    -I${PROJECT_SOURCE_DIR}/core/include)
foreach(case_and_message
        "mixed_formats|operands of two different Q formats do not mix implicitly"
        "no_traits|the controller runs on a type with a qmpc::scalar_traits<T> specialisation"
        "missing_trait|scalar_traits<T> lacks a member the .scalar. concept requires")
  string(REPLACE "|" ";" parts "${case_and_message}")
  list(GET parts 0 name)
  list(GET parts 1 message)
  add_test(NAME compile_fail.${name}
           COMMAND ${CMAKE_CXX_COMPILER} ${compile_flags} -DQMPC_COMPILE_FAIL
                   ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/${name}.cpp)
  set_tests_properties(compile_fail.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${message}")
  add_test(NAME compile_fail.${name}_control
           COMMAND ${CMAKE_CXX_COMPILER} ${compile_flags}
                   ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/${name}.cpp)
endforeach()
