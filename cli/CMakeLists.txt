find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

# The commands, as a library that main(), the tests and the fuzz harness call.
add_library(qmpc_cli_lib STATIC app.cpp output.cpp report_cmd.cpp gate_cmd.cpp target_cmd.cpp
            certify_cmd.cpp)
target_include_directories(qmpc_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qmpc_cli_lib PUBLIC qmpc::scenario qmpc::reports qmpc::target qmpc::proofs nlohmann_json::nlohmann_json
                      fmt::fmt CLI11::CLI11 PRIVATE qmpc_build_flags)
qmpc_library_pch(qmpc_cli_lib)

add_executable(qmpc main.cpp)
target_link_libraries(qmpc PRIVATE qmpc_cli_lib qmpc_build_flags)
install(TARGETS qmpc)
