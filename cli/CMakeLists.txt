find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

# The commands, as a library the tests call directly.
add_library(qmpc_cli_lib STATIC solve.cpp)
target_include_directories(qmpc_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qmpc_cli_lib PUBLIC qmpc::scenario nlohmann_json::nlohmann_json fmt::fmt
                      PRIVATE qmpc_build_flags)

add_executable(qmpc main.cpp)
target_link_libraries(qmpc PRIVATE qmpc_cli_lib qmpc::reports CLI11::CLI11 qmpc_build_flags)
install(TARGETS qmpc)
