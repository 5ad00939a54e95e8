# qmpc::core: the MPC (model, prediction, constraints, QP, Hildreth, controller, simulation),
# templated on the scalar type in headers. The online step (hildreth_step.hpp,
# controller_step.hpp) is portable: it compiles for a microcontroller. What is computed in 50
# digits for every representation (rank decisions, ZOH, the QP structure, the offline matrices,
# the exact reference solver, KKT) is compiled once here.
add_library(qmpc_core STATIC src/model.cpp src/reference.cpp)
add_library(qmpc::core ALIAS qmpc_core)
set_target_properties(qmpc_core PROPERTIES EXPORT_NAME core)
target_include_directories(qmpc_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_core PUBLIC qmpc::numerics PRIVATE $<BUILD_INTERFACE:qmpc_build_flags>)
qmpc_library_pch(qmpc_core)

# qmpc::scenario: scenario files (JSON) read into core problems.
add_library(qmpc_scenario STATIC src/scenario.cpp)
add_library(qmpc::scenario ALIAS qmpc_scenario)
set_target_properties(qmpc_scenario PROPERTIES EXPORT_NAME scenario)
target_link_libraries(qmpc_scenario PUBLIC qmpc::core PRIVATE nlohmann_json::nlohmann_json
                      $<BUILD_INTERFACE:qmpc_build_flags>)
qmpc_library_pch(qmpc_scenario)

install(TARGETS qmpc_core qmpc_scenario EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
