# qmpc::target: the host side of target builds: export of a controller for firmware, the cost
# measurement (cross-compile, run in QEMU with the counting plugin, compare bits, footprint),
# the cycle model and the recommendation. It needs the cross compiler and QEMU only at run time.
find_package(fmt REQUIRED)
add_library(qmpc_target STATIC export.cpp embedded.cpp measure.cpp process.cpp cycle_model.cpp
            recommend.cpp)
add_library(qmpc::target ALIAS qmpc_target)
set_target_properties(qmpc_target PROPERTIES EXPORT_NAME target)
target_include_directories(qmpc_target PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/../include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_target PUBLIC qmpc::verify PRIVATE qmpc::proofs fmt::fmt $<BUILD_INTERFACE:qmpc_build_flags>)
qmpc_library_pch(qmpc_target)
target_compile_definitions(qmpc_target PRIVATE "QMPC_VERSION=\"${PROJECT_VERSION}\""
                           "QMPC_TARGET_BUILD_DIR=\"${QMPC_TARGET_BUILD_DIR}\"")
# the embedded sources: rebuilt when one of them changes
set(qmpc_embedded
    ${PROJECT_SOURCE_DIR}/core/include/qmpc/core/controller_step.hpp
    ${PROJECT_SOURCE_DIR}/core/include/qmpc/core/hildreth_step.hpp
    ${PROJECT_SOURCE_DIR}/core/include/qmpc/core/quantity.hpp
    ${PROJECT_SOURCE_DIR}/core/include/qmpc/core/step_options.hpp
    ${PROJECT_SOURCE_DIR}/numerics/include/qmpc/numerics/scalar_traits.hpp
    ${PROJECT_SOURCE_DIR}/numerics/include/qmpc/numerics/fixed.hpp
    ${PROJECT_SOURCE_DIR}/numerics/include/qmpc/numerics/fixed_arith.hpp
    ${PROJECT_SOURCE_DIR}/target/measure/measure_main.cpp)
set_source_files_properties(embedded.cpp PROPERTIES
  COMPILE_DEFINITIONS "QMPC_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\""
  OBJECT_DEPENDS "${qmpc_embedded}")
install(TARGETS qmpc_target EXPORT qmpcTargets)
install(DIRECTORY ../include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
