# qmpc::proof_checker: the certificates' exact arithmetic, their bounds and the independent
# checker. It links no qmpc library and sees no qmpc header outside this folder: a certificate
# is re-checked from the file alone.
add_library(qmpc_proof_checker STATIC
  src/checker/exact.cpp src/checker/derive.cpp src/checker/certificate_json.cpp
  src/checker/check.cpp src/checker/posteriori.cpp)
add_library(qmpc::proof_checker ALIAS qmpc_proof_checker)
target_compile_options(qmpc_proof_checker PRIVATE ${QMPC_CHECKER_OPTIMIZATION})
set_target_properties(qmpc_proof_checker PROPERTIES EXPORT_NAME proof_checker)
target_include_directories(qmpc_proof_checker PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(qmpc_proof_checker PUBLIC nlohmann_json::nlohmann_json Boost::headers GMP::GMP
                      PRIVATE $<BUILD_INTERFACE:qmpc_build_flags>)

# qmpc::proofs: qmpc certify, which takes the step's data from the core.
add_library(qmpc_proofs STATIC src/certify.cpp)
add_library(qmpc::proofs ALIAS qmpc_proofs)
set_target_properties(qmpc_proofs PROPERTIES EXPORT_NAME proofs)
target_link_libraries(qmpc_proofs PUBLIC qmpc::proof_checker qmpc::scenario
                      PRIVATE $<BUILD_INTERFACE:qmpc_build_flags>)
qmpc_library_pch(qmpc_proofs)
install(TARGETS qmpc_proof_checker qmpc_proofs EXPORT qmpcTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
