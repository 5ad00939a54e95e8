# qmpc::verify: the verification engine that solve, check, report and the gate share. The part
# that depends on the scalar is the runner of each representation (one translation unit per
# type); the judging (exact optimum, KKT, violations, divergence, verdicts) is compiled once.
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
add_library(qmpc_verify STATIC
  src/check.cpp src/check_json.cpp src/solve.cpp src/verdict.cpp src/parallel.cpp src/work.cpp
  src/runners.cpp src/runner_float.cpp src/runner_narrow.cpp src/runner_qformat.cpp
  src/runner_reference.cpp src/remedies.cpp)
add_library(qmpc::verify ALIAS qmpc_verify)
# (unity sources of the default size: as one source for the whole library, a rebuild after touching
# verdict.cpp took 33.7 s, against 27.9 s)
set_target_properties(qmpc_verify PROPERTIES EXPORT_NAME verify)
target_include_directories(qmpc_verify PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_verify PUBLIC qmpc::scenario nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt Threads::Threads $<BUILD_INTERFACE:qmpc_build_flags>)
qmpc_library_pch(qmpc_verify)
install(TARGETS qmpc_verify EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
