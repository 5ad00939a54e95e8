cmake_minimum_required(VERSION 3.25)
project(qmpc VERSION 0.1.0 DESCRIPTION "Will this MPC still be right in float or fixed point?"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QMPC_BUILD_TESTS "Build the test suite" ON)
option(QMPC_BUILD_CLI "Build the qmpc command-line tool" ON)
option(QMPC_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
option(QMPC_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only)" OFF)
option(QMPC_WERROR "Treat warnings as errors" OFF)
set(QMPC_SANITIZE "" CACHE STRING "Sanitizers for tests, tools and fuzzers, e.g. address,undefined")
# Floating-point contraction (a*b+c -> fma) changes results and cost; it is pinned so that a
# result does not depend on the compiler's default (GCC: fast, clang: on).
set(QMPC_FP_CONTRACT "off" CACHE STRING "Value of -ffp-contract for qmpc code (off, on, fast)")
set_property(CACHE QMPC_FP_CONTRACT PROPERTY STRINGS off on fast)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
# The 50-digit reference calls MPFR for every operation. Linked statically, MPFR reaches its
# thread-local state directly rather than through __tls_get_addr: the controller fuzz harness
# replayed its corpus in 7.0 and 7.2 s against 10.1 and 8.4 s with the shared library (sanitizer
# build, where the sanitize preset turns this on). Off by default: the installed program and
# package link the system's shared MPFR and GMP (LGPL), as Debian expects.
option(MPFR_STATIC "Link MPFR and GMP statically (libmpfr.a, libgmp.a)" OFF)
find_package(MPFR REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# The online step in double and float from the core library rather than a program's own copy
# (core/include/qmpc/core/hildreth.hpp): for the test programs, their precompiled header and
# support library, and the fuzz harnesses (not exported).
add_library(qmpc_shared_host_step INTERFACE)
target_compile_definitions(qmpc_shared_host_step INTERFACE QMPC_SHARED_HOST_STEP)

# Build flags shared by everything built here (not exported): warnings, sanitizers.
add_library(qmpc_build_flags INTERFACE)
target_compile_options(qmpc_build_flags INTERFACE -Wall -Wextra -Wpedantic -Wconversion
                       -Wsign-conversion -Wshadow $<$<BOOL:${QMPC_WERROR}>:-Werror>)
# GCC 12.2's basic-block (SLP) vectorizer at -O2 drops the rounding of two neighbouring
# double -> float -> double conversions (x = (double)(float)a; y = (double)(float)b; stored
# side by side come out as a and b): it made a float runner report its tolerances unrounded.
# Off for qmpc code; Remedies.AKktToleranceTheTypeCannotHoldIsAWarning checks the rounding.
target_compile_options(qmpc_build_flags INTERFACE $<$<CXX_COMPILER_ID:GNU>:-fno-tree-slp-vectorize>)
if(QMPC_SANITIZE)
  target_compile_options(qmpc_build_flags INTERFACE -fsanitize=${QMPC_SANITIZE}
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(qmpc_build_flags INTERFACE -fsanitize=${QMPC_SANITIZE})
endif()
# In a fuzzer build the libraries and the harnesses carry the fuzzer's coverage instrumentation,
# so that the harnesses link the same libraries as the tools instead of compiling their sources
# again. The test programs are never fuzzed: they set QMPC_NO_FUZZ_COVERAGE and compile without
# it (at -O0 it is a fifth of their compile time). (OSS-Fuzz passes its own in CXXFLAGS and sets
# QMPC_FUZZ_INSTRUMENT empty.)
# The instrumentation leaves out the code of the libraries qmpc uses (fuzz/coverage_ignorelist.txt):
# with it in, the controller harness's corpus had 32131 features (10785 without) and the harness
# ran 29 executions per second (50 without), most of its time in the fuzzer's own bookkeeping.
set(QMPC_FUZZ_INSTRUMENT
    "-fsanitize=fuzzer-no-link -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/coverage_ignorelist.txt"
    CACHE STRING "Compile flags for coverage instrumentation in a fuzzer build")
if(QMPC_BUILD_FUZZERS AND QMPC_FUZZ_INSTRUMENT)
  separate_arguments(qmpc_fuzz_instrument UNIX_COMMAND "${QMPC_FUZZ_INSTRUMENT}")
  string(REPLACE ";" "$<SEMICOLON>" qmpc_fuzz_instrument "${qmpc_fuzz_instrument}")
  target_compile_options(qmpc_build_flags INTERFACE
                         "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:QMPC_NO_FUZZ_COVERAGE>>>:${qmpc_fuzz_instrument}>")
endif()
# Test programs and the corpus replays: most of their time goes into the libraries they test,
# which keep the build's own optimisation. Under the sanitizers (clang, RelWithDebInfo) they are
# built at -O0, which halves their compile time (731 s of compile jobs at -O1, 341 s at -O0);
# a GCC release build was no faster with them at -O0 (a fresh-clone build span of 515 s, against
# 413 s at -O1). It builds them at -Og: the release build's compile jobs took 397 s against 449 s
# at -O1, and its ctest run 62.3 s against 61.8 s. The programs whose time goes into code they
# compile themselves (the exhaustive and random fixed-point tests) get -O1 under the sanitizers
# (QMPC_HEAVY_TEST_OPTIMIZATION): at -O0 they ran four times slower under ASan. In the release
# build -Og serves them too: their compiles took 13 s less and their tests 6 s more.
set(qmpc_test_optimization_default "$<IF:$<CONFIG:Release>,-Og,-O0>")
set(qmpc_heavy_test_optimization_default "$<IF:$<CONFIG:Release>,-Og,-O1>")
set(QMPC_TEST_OPTIMIZATION "${qmpc_test_optimization_default}" CACHE STRING
    "Extra compile options of the test programs (after the build type's own)")
set(QMPC_HEAVY_TEST_OPTIMIZATION "${qmpc_heavy_test_optimization_default}" CACHE STRING
    "Extra compile options of the test programs that spend their time in their own code")
# Where both levels are the defaults' -Og (a release build), the HEAVY test programs reuse the
# tests' precompiled header as well (tests/CMakeLists.txt).
set(qmpc_heavy_tests_share_pch OFF)
if(CMAKE_BUILD_TYPE STREQUAL "Release"
   AND QMPC_TEST_OPTIMIZATION STREQUAL qmpc_test_optimization_default
   AND QMPC_HEAVY_TEST_OPTIMIZATION STREQUAL qmpc_heavy_test_optimization_default)
  set(qmpc_heavy_tests_share_pch ON)
endif()
# The certificates' checker (exact rationals through GMP: its time is in GMP) under the
# sanitizers: at -O0 its compile is cut and its tests ran no slower. Not for the libraries that
# share inline numeric code with the engine (reports, CLI, target, scenario): tried, their
# compiles halved, but the linker kept their -O0 copies of that code (MPFR wrappers, Eigen
# kernels) and the command-line tests ran twice as long. Empty in other builds.
if(QMPC_SANITIZE)
  set(qmpc_checker_default -O0)
else()
  set(qmpc_checker_default "")
endif()
set(QMPC_CHECKER_OPTIMIZATION "${qmpc_checker_default}" CACHE STRING
    "Extra compile options of the certificates' checker (its time is in GMP)")

add_subdirectory(numerics)
# One precompiled header for the libraries (cmake/library_pch.hpp): Eigen, Boost.Multiprecision
# and the JSON library cost each library source several seconds of parsing. Built with the
# libraries' flags and reused by every library compiled with them (not the checker, whose
# optimisation differs under the sanitizers); qmpc_library_pch(TARGET) in each library.
add_library(qmpc_library_pch OBJECT cmake/library_pch.cpp)
target_link_libraries(qmpc_library_pch PRIVATE qmpc::numerics nlohmann_json::nlohmann_json
                      qmpc_build_flags)
target_precompile_headers(qmpc_library_pch PRIVATE cmake/library_pch.hpp)
function(qmpc_library_pch target)
  target_precompile_headers(${target} REUSE_FROM qmpc_library_pch)
endfunction()
add_subdirectory(core)
add_subdirectory(verify)
add_subdirectory(reports)
add_subdirectory(target)
add_subdirectory(proofs)
if(QMPC_BUILD_CLI)
  add_subdirectory(cli)
endif()
if(QMPC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(QMPC_BUILD_TESTS)
  enable_testing()
endif()
if(QMPC_BUILD_FUZZERS AND NOT QMPC_BUILD_CLI)
  message(FATAL_ERROR "QMPC_BUILD_FUZZERS needs QMPC_BUILD_CLI (the scenario harness drives it)")
endif()
# The harnesses before the tests: Ninja starts ready jobs in the order of the build file, and a
# harness is one long compile each (the controller's 55 s under the sanitizers), which at the end
# of the build ran alone for 20 s.
if(QMPC_BUILD_TESTS OR QMPC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(QMPC_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# ---- install + export: find_package(qmpc) -------------------------------------------------
install(EXPORT qmpcTargets NAMESPACE qmpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qmpc)
configure_package_config_file(cmake/qmpcConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/qmpcConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qmpc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/qmpcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/qmpcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/qmpcConfigVersion.cmake cmake/FindMPFR.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qmpc)

# ---- a Debian package of the tool, headers, CMake package files and plotting library --------
# cpack -G DEB in a release build tree writes qmpc_<version>_<arch>.deb; the run-time libraries
# it needs come from dpkg-shlibdeps, the headers' dependencies are recommended.
set(CPACK_PACKAGE_NAME qmpc)
set(CPACK_PACKAGE_VENDOR "qmpc")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "qmpc developers <qmpc@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION devel)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
    "libeigen3-dev, libboost-dev, libmpfr-dev, nlohmann-json3-dev, libfmt-dev, libpugixml-dev")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
