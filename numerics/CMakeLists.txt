# qmpc::numerics: scalar types (fixed point, reference), their traits and Eigen integration.
add_library(qmpc_numerics INTERFACE)
add_library(qmpc::numerics ALIAS qmpc_numerics)
set_target_properties(qmpc_numerics PROPERTIES EXPORT_NAME numerics)
target_include_directories(qmpc_numerics INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(qmpc_numerics INTERFACE cxx_std_20)
target_compile_options(qmpc_numerics INTERFACE
  $<$<OR:$<CXX_COMPILER_ID:GNU>,$<CXX_COMPILER_ID:Clang>>:-ffp-contract=${QMPC_FP_CONTRACT}>)
target_link_libraries(qmpc_numerics INTERFACE Eigen3::Eigen Boost::headers MPFR::MPFR)
install(TARGETS qmpc_numerics EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
