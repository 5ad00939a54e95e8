find_package(GTest REQUIRED)
find_package(rapidcheck REQUIRED)
include(GoogleTest)

# RapidCheck in CI: a fixed seed and a bounded case count (override with RC_PARAMS).
set(QMPC_RC_PARAMS "seed=20261213 max_success=200" CACHE STRING "RapidCheck parameters for ctest")

function(qmpc_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE qmpc_build_flags GTest::gtest_main GTest::gmock
                        rapidcheck rapidcheck_gtest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "RC_PARAMS=${QMPC_RC_PARAMS}")
endfunction()

qmpc_test(numerics_tests fixed_exhaustive_test.cpp fixed_random_test.cpp scalar_traits_test.cpp
          fixed_properties_test.cpp)
target_link_libraries(numerics_tests PRIVATE qmpc::numerics)

# find_package(qmpc) from an installed tree, proven by a separate consumer project.
add_test(NAME install.find_package_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DCXX=${CMAKE_CXX_COMPILER}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)

qmpc_test(core_tests core_test.cpp)
target_link_libraries(core_tests PRIVATE qmpc::core)

qmpc_test(hildreth_tests hildreth_typed_test.cpp)
target_link_libraries(hildreth_tests PRIVATE qmpc::core)
qmpc_test(no_malloc_tests no_malloc_test.cpp) # its own program: it redefines eigen_assert
target_link_libraries(no_malloc_tests PRIVATE qmpc::core)

qmpc_test(scenario_tests scenario_test.cpp)
target_link_libraries(scenario_tests PRIVATE qmpc::scenario)
target_compile_definitions(scenario_tests PRIVATE QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

if(QMPC_BUILD_CLI)
  qmpc_test(cli_tests cli_test.cpp)
  target_link_libraries(cli_tests PRIVATE qmpc_cli_lib)
  target_compile_definitions(cli_tests PRIVATE QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
                             QMPC_CLI_PATH="$<TARGET_FILE:qmpc>"
                             QMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
  add_dependencies(cli_tests qmpc)
endif()

qmpc_test(verification_tests verification_test.cpp verification_properties_test.cpp)
target_link_libraries(verification_tests PRIVATE qmpc::reports)
target_compile_definitions(verification_tests PRIVATE
                           QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

if(QMPC_BUILD_CLI)
  qmpc_test(bad_input_tests bad_input_test.cpp)
  target_link_libraries(bad_input_tests PRIVATE qmpc_cli_lib)
  target_compile_definitions(bad_input_tests PRIVATE
                             QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
                             QMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
endif()

if(QMPC_BUILD_CLI)
  qmpc_test(report_tests report_test.cpp)
  target_link_libraries(report_tests PRIVATE qmpc_cli_lib)
  target_compile_definitions(report_tests PRIVATE
                             QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
                             QMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")

  # index.html in headless Chromium (Debian's chromium, installed by scripts/setup). ON: required;
  # AUTO: when chromium is found; OFF: not built. The sanitizer build leaves it out (it tests the
  # page, not the arithmetic).
  set(QMPC_BROWSER_TEST "AUTO" CACHE STRING "Test the HTML report in headless Chromium")
  set_property(CACHE QMPC_BROWSER_TEST PROPERTY STRINGS AUTO ON OFF)
  if(NOT QMPC_BROWSER_TEST STREQUAL "OFF" AND NOT QMPC_SANITIZE)
    find_program(QMPC_CHROMIUM NAMES chromium chromium-browser)
    if(QMPC_CHROMIUM)
      qmpc_test(report_browser_tests report_browser_test.cpp)
      target_link_libraries(report_browser_tests PRIVATE qmpc_cli_lib)
      target_compile_definitions(report_browser_tests PRIVATE
                                 QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
                                 QMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                 QMPC_CHROMIUM="${QMPC_CHROMIUM}")
    elseif(QMPC_BROWSER_TEST STREQUAL "ON")
      message(FATAL_ERROR "QMPC_BROWSER_TEST=ON but chromium was not found (run scripts/setup)")
    else()
      message(WARNING "chromium not found: the browser test of the HTML report is not built")
    endif()
  endif()
endif()
