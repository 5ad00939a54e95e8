# qmpc on Cortex-M targets under QEMU: the bare-metal runtime (runtime/), compiled with
# arm-none-eabi-gcc for each target of cmake/qmpc_targets.cmake, and the instruction-counting
# QEMU plugin (plugin/), compiled with the host C compiler. A subdirectory of qmpc, or a project
# of its own (cmake -S target).
#
# The build directory holds what a measurement needs: qmpc_qemu_count.so, qmpc_rt.h and, for
# each target, <target>/libqmpc_rt.a and <target>/qmpc_rt.ld.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(qmpc_target LANGUAGES C)
  include(CTest)
  option(QMPC_WERROR "Treat warnings as errors" OFF)
else()
  # Enabling C sets the directory's CMAKE_PCH_EXTENSION for the C compiler (.gch for GCC): the
  # C++ library below reuses a precompiled header that the C++ compiler named (.pch for clang).
  set(qmpc_pch_extension "${CMAKE_PCH_EXTENSION}")
  enable_language(C)
  set(CMAKE_PCH_EXTENSION "${qmpc_pch_extension}")
endif()
include(GNUInstallDirs)
include(${CMAKE_CURRENT_SOURCE_DIR}/../cmake/qmpc_targets.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/qmpc_boards.cmake)

# ---- the host side (export, measurement, recommendation), in qmpc's own build -----------------
if(NOT CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(QMPC_TARGET_BUILD_DIR ${CMAKE_CURRENT_BINARY_DIR})
  add_subdirectory(src)
endif()

# ---- the QEMU plugin --------------------------------------------------------------------------
# It calls into QEMU, which defines the qemu_plugin_* functions: linked with nothing, and built
# without the project's sanitizer flags (QEMU does not load the sanitizer runtimes).
add_library(qmpc_qemu_count MODULE plugin/qmpc_count.c)
set_target_properties(qmpc_qemu_count PROPERTIES
  PREFIX "" SUFFIX ".so" C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  C_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(qmpc_qemu_count PRIVATE -Wall -Wextra -Wpedantic -Wconversion
                       -Wsign-conversion -Wshadow $<$<BOOL:${QMPC_WERROR}>:-Werror>)
# installed as the build tree has it: lib/qmpc/target/ holds the plugin, qmpc_rt.h and the
# archives (what qmpc cost looks for next to the program)
if(TARGET qmpc_target)
  add_dependencies(qmpc_target qmpc_qemu_count)
endif()
install(TARGETS qmpc_qemu_count LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/qmpc/target)

# ---- the runtime, one archive per target --------------------------------------------------------
# Built by custom commands, not as CMake targets: the project's compiler stays the host's.
configure_file(runtime/qmpc_rt.h ${CMAKE_CURRENT_BINARY_DIR}/qmpc_rt.h COPYONLY)
install(FILES runtime/qmpc_rt.h DESTINATION ${CMAKE_INSTALL_LIBDIR}/qmpc/target)

find_program(QMPC_ARM_GCC arm-none-eabi-gcc)
if(NOT QMPC_ARM_GCC)
  message(STATUS "arm-none-eabi-gcc not found: qmpc's target runtime is not built")
  return()
endif()
get_filename_component(qmpc_arm_bin ${QMPC_ARM_GCC} DIRECTORY)
find_program(QMPC_ARM_AR arm-none-eabi-ar HINTS ${qmpc_arm_bin} REQUIRED)

set(qmpc_rt_dir ${CMAKE_CURRENT_SOURCE_DIR}/runtime)
set(qmpc_rt_sources startup semihost markers)
foreach(t IN LISTS QMPC_TARGETS)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/${t})
  file(MAKE_DIRECTORY ${dir})
  set(objects)
  foreach(src IN LISTS qmpc_rt_sources)
    add_custom_command(OUTPUT ${dir}/${src}.o
      COMMAND ${QMPC_ARM_GCC} ${QMPC_TARGET_FLAGS_${t}} ${QMPC_TARGET_C_FLAGS}
              ${QMPC_TARGET_WARNINGS} -c ${qmpc_rt_dir}/${src}.c -o ${dir}/${src}.o
      DEPENDS ${qmpc_rt_dir}/${src}.c ${qmpc_rt_dir}/qmpc_rt.h
      COMMENT "qmpc_rt for ${t}: ${src}.c" VERBATIM)
    list(APPEND objects ${dir}/${src}.o)
  endforeach()
  # rm first: ar would keep members of an older archive
  add_custom_command(OUTPUT ${dir}/libqmpc_rt.a
    COMMAND ${CMAKE_COMMAND} -E rm -f ${dir}/libqmpc_rt.a
    COMMAND ${QMPC_ARM_AR} rcs ${dir}/libqmpc_rt.a ${objects}
    DEPENDS ${objects} COMMENT "qmpc_rt for ${t}: libqmpc_rt.a" VERBATIM)
  set(script ${qmpc_rt_dir}/${QMPC_TARGET_LINKER_SCRIPT_${t}})
  add_custom_command(OUTPUT ${dir}/qmpc_rt.ld
    COMMAND ${CMAKE_COMMAND} -E copy ${script} ${dir}/qmpc_rt.ld
    DEPENDS ${script} VERBATIM)
  add_custom_target(qmpc_rt_${t} ALL DEPENDS ${dir}/libqmpc_rt.a ${dir}/qmpc_rt.ld)
  if(TARGET qmpc_target) # what qmpc cost finds in the build tree, built with the program
    add_dependencies(qmpc_target qmpc_rt_${t})
  endif()
  install(FILES ${dir}/libqmpc_rt.a ${dir}/qmpc_rt.ld
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/qmpc/target/${t})
endforeach()

# ---- tests: the demo program on each target's board, counted by the plugin ---------------------
if(BUILD_TESTING OR QMPC_BUILD_TESTS)
  # Here too, so that the tests count whether the including project enables testing before or
  # after adding this directory.
  enable_testing()
  find_program(QMPC_QEMU_SYSTEM_ARM qemu-system-arm)
  if(NOT QMPC_QEMU_SYSTEM_ARM)
    message(WARNING "qemu-system-arm not found: the target runtime and the plugin are not tested")
    return()
  endif()
  set(demo_args -DARM_GCC=${QMPC_ARM_GCC} -DQEMU=${QMPC_QEMU_SYSTEM_ARM}
      -DPLUGIN=$<TARGET_FILE:qmpc_qemu_count>)
  foreach(t IN LISTS QMPC_TARGETS)
    add_test(NAME target.runtime_demo.${t}
             COMMAND ${CMAKE_COMMAND} ${demo_args} -DTARGET=${t}
                     -DRUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/${t}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/demo/${t}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_demo.cmake)
  endforeach()
  # QEMU enforces the FPU: the Cortex-M4F build faults on the Cortex-M3 board at its first
  # floating-point instruction, and the runtime's fault handler reports it.
  add_test(NAME target.runtime_fpu_fault.cortex-m4f_on_mps2-an385
           COMMAND ${CMAKE_COMMAND} ${demo_args} -DTARGET=cortex-m4f -DMACHINE=mps2-an385
                   -DEXPECT_FAULT=HardFault
                   -DRUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/cortex-m4f
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/demo/cortex-m4f_on_mps2-an385
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_demo.cmake)
endif()
