find_package(benchmark REQUIRED)
add_executable(bench_scalars bench_scalars.cpp)
target_link_libraries(bench_scalars PRIVATE qmpc_build_flags qmpc::numerics benchmark::benchmark)
qmpc_library_pch(bench_scalars)
add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE qmpc_build_flags qmpc::target benchmark::benchmark)
qmpc_library_pch(bench_step)
target_compile_definitions(bench_step PRIVATE QMPC_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
# Loops aligned to 32 bytes (GCC), so that a change elsewhere in the step does not move the
# sweep's inner loop across an instruction-fetch boundary: with the default alignment, a change to
# the polish alone (inlined into the same function) made the f32 seed loop take 255-263 us a
# pass against 191-202 us before it; with 32-byte loop alignment the same code took 189-198 us.
target_compile_options(bench_step PRIVATE $<$<CXX_COMPILER_ID:GNU>:-falign-loops=32>)
