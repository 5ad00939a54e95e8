find_package(fmt REQUIRED)
find_package(pugixml REQUIRED) # the gate's JUnit XML

# qmpc::reports: what people read, rendered from the engine's results: the text of check and
# solve, and the accuracy report (its parts and their merge, report.json, report.md,
# index.html, CSV).
add_library(qmpc_reports STATIC
  src/check_text.cpp src/solve_output.cpp src/report_run.cpp src/report_content.cpp
  src/report_plots.cpp src/report_csv.cpp src/render.cpp src/report_files.cpp src/assets.cpp
  src/json_shape.cpp src/part_shape.cpp src/gate.cpp src/gate_output.cpp)
add_library(qmpc::reports ALIAS qmpc_reports)
set_target_properties(qmpc_reports PROPERTIES EXPORT_NAME reports)
target_include_directories(qmpc_reports PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_reports PUBLIC qmpc::verify qmpc::target qmpc::proofs nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt pugixml::pugixml $<BUILD_INTERFACE:qmpc_build_flags>)
qmpc_library_pch(qmpc_reports)
# The plotting library inlined into index.html: Vega and Vega-Lite from the npm registry, put in
# node_modules/ by scripts/setup (npm ci); QMPC_PLOT_LIBRARY_DIR overrides it at run time too.
set(QMPC_PLOT_LIBRARY_DIR "${PROJECT_SOURCE_DIR}/node_modules" CACHE PATH
    "node_modules directory holding vega and vega-lite")
# The style and the plot-drawing script of index.html are files (reports/assets/), compiled into
# the program by the assembler.
set(qmpc_assets ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js)
set_source_files_properties(src/assets.cpp PROPERTIES
  COMPILE_DEFINITIONS "QMPC_ASSET_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/assets\""
  OBJECT_DEPENDS "${qmpc_assets}")
# What a gate baseline records about the build that made its numbers.
string(TOUPPER "${CMAKE_BUILD_TYPE}" qmpc_build_type)
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${qmpc_build_type}}" qmpc_flags)
if(QMPC_SANITIZE)
  string(APPEND qmpc_flags " -fsanitize=${QMPC_SANITIZE}")
endif()
# (for the whole library, not per file: report_run.cpp, gate.cpp and report_files.cpp then join its
# unity sources)
target_compile_definitions(qmpc_reports PRIVATE "QMPC_VERSION=\"${PROJECT_VERSION}\""
  "QMPC_PLOT_LIBRARY_DIR=\"${QMPC_PLOT_LIBRARY_DIR}\""
  "QMPC_BUILD_FLAGS=\"${qmpc_flags}\"" "QMPC_FP_CONTRACT_MODE=\"${QMPC_FP_CONTRACT}\"")
# An installed qmpc carries the plotting library (and its licences) in share/qmpc/plot.
foreach(pkg vega vega-lite)
  if(EXISTS ${QMPC_PLOT_LIBRARY_DIR}/${pkg}/build/${pkg}.min.js)
    install(FILES ${QMPC_PLOT_LIBRARY_DIR}/${pkg}/build/${pkg}.min.js
            DESTINATION ${CMAKE_INSTALL_DATADIR}/qmpc/plot/${pkg}/build)
    install(FILES ${QMPC_PLOT_LIBRARY_DIR}/${pkg}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/qmpc/plot/${pkg}
            OPTIONAL)
  else()
    message(WARNING "${QMPC_PLOT_LIBRARY_DIR}/${pkg}: not found (run scripts/setup); an installed "
                    "qmpc will not find its plotting library")
  endif()
endforeach()
install(TARGETS qmpc_reports EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
