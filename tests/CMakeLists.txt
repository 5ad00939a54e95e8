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
