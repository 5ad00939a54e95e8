find_package(benchmark REQUIRED)
add_executable(bench_scalars bench_scalars.cpp)
target_link_libraries(bench_scalars PRIVATE qmpc_build_flags qmpc::numerics benchmark::benchmark)
