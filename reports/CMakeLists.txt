find_package(fmt REQUIRED)

# qmpc::reports: the verification engine (check) and the reports built on it.
add_library(qmpc_reports STATIC src/check.cpp src/check_output.cpp src/report_run.cpp
                                src/report_render.cpp)
add_library(qmpc::reports ALIAS qmpc_reports)
set_target_properties(qmpc_reports PROPERTIES EXPORT_NAME reports)
target_include_directories(qmpc_reports PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_reports PUBLIC qmpc::scenario nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt $<BUILD_INTERFACE:qmpc_build_flags>)
# The plotting library inlined into index.html: Vega and Vega-Lite from the npm registry, put in
# node_modules/ by scripts/setup (npm ci); QMPC_PLOT_LIBRARY_DIR overrides it at run time too.
set(QMPC_PLOT_LIBRARY_DIR "${PROJECT_SOURCE_DIR}/node_modules" CACHE PATH
    "node_modules directory holding vega and vega-lite")
set_source_files_properties(src/report_render.cpp PROPERTIES COMPILE_DEFINITIONS
                            "QMPC_PLOT_LIBRARY_DIR=\"${QMPC_PLOT_LIBRARY_DIR}\"")
set_source_files_properties(src/report_run.cpp PROPERTIES COMPILE_DEFINITIONS
                            "QMPC_VERSION=\"${PROJECT_VERSION}\"")
find_package(Threads REQUIRED)
target_link_libraries(qmpc_reports PRIVATE Threads::Threads)
install(TARGETS qmpc_reports EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
