# Builds tests/demo.c for one target with the runtime of the build tree, runs it in QEMU with the
# counting plugin and checks what the runtime and the plugin promise:
#   cmake -DARM_GCC=... -DQEMU=... -DPLUGIN=.../qmpc_qemu_count.so -DTARGET=cortex-m3
#         -DRUNTIME_DIR=<build>/target/cortex-m3 -DWORK_DIR=<scratch dir> -P run_demo.cmake
# The demo runs twice: exit status 0, "ok" printed, the same JSON bytes both times, interval 0
# exactly the count derived by hand in demo.c, interval 1 showing how the target multiplies.
#
# With -DEXPECT_FAULT=<exception> (and -DMACHINE=<another board>) the demo must instead stop in
# the runtime's fault handler with that exception: its message, and exit status 128 + number.
cmake_minimum_required(VERSION 3.25)

foreach(v ARM_GCC QEMU PLUGIN TARGET RUNTIME_DIR WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_demo.cmake needs -D${v}=...")
  endif()
endforeach()
set(here ${CMAKE_CURRENT_LIST_DIR})
include(${here}/../../cmake/qmpc_targets.cmake)
include(${here}/../qmpc_boards.cmake)
if(NOT DEFINED MACHINE)
  set(MACHINE ${QMPC_TARGET_QEMU_MACHINE_${TARGET}})
endif()

# 3 + 2 * 1000 instructions: see the comment at the top of demo.c.
set(expected_interval0 2003)
# What interval 1 must name on each target: libgcc's double multiplication where the FPU has no
# double precision, the FPU's instructions where it has. libgcc defines __aeabi_dmul and
# __muldf3 at one address, and QEMU reports either name, depending on the symbol table's layout.
set(dmul_names __aeabi_dmul __muldf3)
set(expected_functions_cortex-m0plus dmul)
set(expected_functions_cortex-m3 dmul)
set(expected_functions_cortex-m4f dmul)
set(expected_mnemonics_cortex-m4f vmul.f32)
set(expected_mnemonics_cortex-m7 vmul.f32 vmul.f64)
# Exception numbers of the faults EXPECT_FAULT can name.
set(exception_number_HardFault 3)

function(fail what)
  message(FATAL_ERROR "${TARGET} on ${MACHINE}: ${what}")
endfunction()

function(build_demo elf)
  execute_process(
    COMMAND ${ARM_GCC} ${QMPC_TARGET_FLAGS_${TARGET}} ${QMPC_TARGET_C_FLAGS}
            ${QMPC_TARGET_WARNINGS} -I${here}/../runtime ${here}/demo.c ${RUNTIME_DIR}/libqmpc_rt.a
            -T ${RUNTIME_DIR}/qmpc_rt.ld ${QMPC_TARGET_LINK_FLAGS} -o ${elf}
    RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE output)
  if(NOT status EQUAL 0)
    fail("demo.c does not build:\n${output}")
  endif()
endfunction()

# Runs the demo; sets <prefix>_status and <prefix>_stdout in the caller.
function(run_demo elf prefix)
  execute_process(
    COMMAND ${QEMU} -M ${MACHINE} -nographic -monitor none -serial none -semihosting -kernel ${elf}
            ${ARGN}
    RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
  if(err)
    message(STATUS "QEMU's standard error:\n${err}")
  endif()
  set(${prefix}_status "${status}" PARENT_SCOPE)
  set(${prefix}_stdout "${out}" PARENT_SCOPE)
endfunction()

function(check_fault elf)
  run_demo(${elf} run)
  math(EXPR expected_status "128 + ${exception_number_${EXPECT_FAULT}}")
  if(NOT run_status EQUAL expected_status)
    fail("exit status '${run_status}', expected ${expected_status} (${EXPECT_FAULT})")
  endif()
  if(NOT run_stdout MATCHES "qmpc_rt: unexpected ${EXPECT_FAULT} \\(exception [0-9]+\\) at pc=0x")
    fail("no fault message for ${EXPECT_FAULT} in:\n${run_stdout}")
  endif()
  message(STATUS "${TARGET} on ${MACHINE}: ${run_stdout}")
endfunction()

# Fails unless interval 1 of the JSON text has one of the names in its member (functions,
# mnemonics).
function(expect_in_interval1 json member names)
  foreach(name IN LISTS names)
    string(JSON count ERROR_VARIABLE missing GET "${json}" intervals 1 ${member} ${name})
    if(NOT missing)
      message(STATUS "interval 1: ${member} ${name} ${count}")
      return()
    endif()
  endforeach()
  fail("interval 1 has none of ${names} in its ${member}:\n${json}")
endfunction()

function(check_counts json)
  string(JSON intervals LENGTH "${json}" intervals)
  if(NOT intervals EQUAL 2)
    fail("${intervals} intervals, expected 2:\n${json}")
  endif()
  string(JSON interval0 GET "${json}" intervals 0 instructions)
  string(JSON interval1 GET "${json}" intervals 1 instructions)
  string(JSON total GET "${json}" total_instructions)
  message(STATUS "interval 0: ${interval0} instructions, interval 1: ${interval1}, run: ${total}")
  if(NOT interval0 EQUAL expected_interval0)
    fail("interval 0 counts ${interval0} instructions, expected ${expected_interval0}")
  endif()
  foreach(kind IN LISTS expected_functions_${TARGET})
    expect_in_interval1("${json}" functions "${${kind}_names}")
  endforeach()
  foreach(mnemonic IN LISTS expected_mnemonics_${TARGET})
    expect_in_interval1("${json}" mnemonics ${mnemonic})
  endforeach()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
build_demo(${WORK_DIR}/demo.elf)
if(DEFINED EXPECT_FAULT)
  check_fault(${WORK_DIR}/demo.elf)
  return()
endif()
foreach(run 1 2)
  run_demo(${WORK_DIR}/demo.elf run${run} -plugin ${PLUGIN},out=${WORK_DIR}/counts${run}.json)
  if(NOT run${run}_status EQUAL 0)
    fail("run ${run}: exit status '${run${run}_status}', output:\n${run${run}_stdout}")
  endif()
  if(NOT run${run}_stdout MATCHES "(^|\n)ok\n")
    fail("run ${run}: no \"ok\" in the output:\n${run${run}_stdout}")
  endif()
endforeach()
file(READ ${WORK_DIR}/counts1.json json1)
file(READ ${WORK_DIR}/counts2.json json2)
if(NOT json1 STREQUAL json2)
  fail("the two runs wrote different counts (${WORK_DIR}/counts1.json, counts2.json)")
endif()
check_counts("${json1}")
