# A separate project that uses an installed qmpc through find_package, as a user would.
cmake_minimum_required(VERSION 3.25)
project(qmpc_consumer LANGUAGES CXX)
find_package(qmpc REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE qmpc::numerics)
