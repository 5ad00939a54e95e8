find_package(fmt REQUIRED)

# qmpc::reports: the verification engine (check) and the reports built on it.
add_library(qmpc_reports STATIC src/check.cpp src/check_output.cpp)
add_library(qmpc::reports ALIAS qmpc_reports)
set_target_properties(qmpc_reports PROPERTIES EXPORT_NAME reports)
target_include_directories(qmpc_reports PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_reports PUBLIC qmpc::scenario nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt $<BUILD_INTERFACE:qmpc_build_flags>)
install(TARGETS qmpc_reports EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
