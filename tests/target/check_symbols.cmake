cmake_minimum_required(VERSION 3.25)
# Fails unless the object files OBJECTS (a ;-list) define the online step with nothing of the
# verifier in it: no thread-local symbol, and no call out of the object but to memset, memcpy or
# memmove (no allocation, no exception, no I/O, no event counter, no trace).
#   cmake -DOBJECTS=a.o -DNM=nm -DREADELF=readelf -P check_symbols.cmake
set(allowed memset memcpy memmove)
foreach(object IN LISTS OBJECTS)
  execute_process(COMMAND ${READELF} -sW ${object} OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${READELF} failed on ${object}")
  endif()
  if(symbols MATCHES "[ \t]TLS[ \t]")
    message(FATAL_ERROR "${object}: holds a thread-local symbol:\n${symbols}")
  endif()
  execute_process(COMMAND ${NM} -C --undefined-only ${object} OUTPUT_VARIABLE undefined
                  RESULT_VARIABLE rc)
  string(REGEX REPLACE "[ \t]+U[ \t]+" "" undefined "${undefined}")
  string(REPLACE "\n" ";" undefined "${undefined}")
  foreach(symbol IN LISTS undefined)
    if(symbol AND NOT symbol IN_LIST allowed)
      message(FATAL_ERROR "${object}: calls ${symbol}, which the online step must not")
    endif()
  endforeach()
  execute_process(COMMAND ${NM} -C --defined-only ${object} OUTPUT_VARIABLE defined)
  if(NOT defined MATCHES "controller_step")
    message(FATAL_ERROR "${object}: does not define the controller step")
  endif()
endforeach()
message(STATUS "the step's objects hold no thread-local symbol and call only ${allowed}")
