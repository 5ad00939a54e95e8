cmake_minimum_required(VERSION 3.25)
# Fails unless SOURCE, compiled with CXX, includes no header of the project but the portable
# ones of the online step (the standard library's own headers are fine).
#   cmake -DCXX=arm-none-eabi-g++ -DFLAGS=... -DINCLUDES=... -DSOURCE=... -P check_includes.cmake
set(portable qmpc/core/controller_step.hpp qmpc/core/hildreth_step.hpp qmpc/core/quantity.hpp qmpc/core/step_options.hpp
    qmpc/numerics/scalar_traits.hpp qmpc/numerics/fixed.hpp qmpc/numerics/fixed_arith.hpp)
execute_process(COMMAND ${CXX} ${FLAGS} ${INCLUDES} -M ${SOURCE} OUTPUT_VARIABLE deps
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${CXX} -M failed")
endif()
string(REGEX MATCHALL "[^ \\\t\n]+\\.(hpp|h)" headers "${deps}")
foreach(h IN LISTS headers)
  string(REGEX MATCH "qmpc/[a-z]+/[a-z_]+\\.hpp$" own "${h}")
  if(own AND NOT own IN_LIST portable)
    message(FATAL_ERROR "the online step includes ${own}, which is not one of its portable headers")
  endif()
  foreach(host mpfr gmp boost Eigen iostream)
    if(h MATCHES "/${host}")
      message(FATAL_ERROR "the online step includes ${h} (host-only)")
    endif()
  endforeach()
endforeach()
message(STATUS "the online step includes only its portable headers and the standard library")
