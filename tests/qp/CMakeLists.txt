# GCC 12 reports false (maybe-)uninitialized warnings inside Eigen's AVX-512 reductions
# (the __Y of _mm512_reduce_*; GCC bug 105593).
set(PNMPC_QP_GCC_FIX "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-uninitialized>")

pnmpc_add_test(qp_random_test SOURCES qp_random_test.cpp)
pnmpc_add_test(qp_solver_test SOURCES qp_degenerate_test.cpp qp_infeasible_test.cpp
                                      qp_limits_test.cpp qp_kernels_test.cpp)
foreach(t qp_random_test qp_solver_test)
  target_compile_options(${t} PRIVATE ${PNMPC_QP_GCC_FIX})
endforeach()
pnmpc_add_test(qp_warm_test SOURCES qp_warm_test.cpp)
# Regression inputs written by the solver itself (writeQp), kept beside the tests.
target_compile_definitions(qp_warm_test PRIVATE PNMPC_QP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
pnmpc_add_test(qp_alloc_test OWN_QP SOURCES qp_alloc_test.cpp ${PNMPC_ALLOC_COUNTER})
foreach(t qp_warm_test qp_alloc_test)
  target_compile_options(${t} PRIVATE ${PNMPC_QP_GCC_FIX})
endforeach()
pnmpc_add_test(qp_maros_test SOURCES qp_maros_test.cpp)
target_compile_options(qp_maros_test PRIVATE ${PNMPC_QP_GCC_FIX})

# Ipopt is a test-only reference (Debian coinor-libipopt-dev).
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
endif()
if(IPOPT_FOUND)
  pnmpc_add_test(qp_ipopt_test SOURCES qp_ipopt_test.cpp LIBS PkgConfig::IPOPT)
  target_compile_options(qp_ipopt_test PRIVATE ${PNMPC_QP_GCC_FIX})
else()
  message(STATUS "pnmpc: Ipopt not found, qp_ipopt_test disabled")
endif()

pnmpc_add_test(qp_io_test SOURCES qp_io_test.cpp)
target_compile_options(qp_io_test PRIVATE ${PNMPC_QP_GCC_FIX})

# The command-line tool: a good file gives a status line, an unparsable one a non-zero exit.
if(TARGET pnmpc-qp)
  add_test(NAME qp_cli_solves_a_file
           COMMAND pnmpc-qp ${PNMPC_SHARED_DIR}/qp/HS21.qp)
  set_tests_properties(qp_cli_solves_a_file PROPERTIES PASS_REGULAR_EXPRESSION "HS21 +Optimal")
  if(NOT EXISTS ${PNMPC_SHARED_DIR}/qp/HS21.qp)
    set_tests_properties(qp_cli_solves_a_file PROPERTIES DISABLED TRUE)
  endif()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad.qp "2 1\n1 0\n0 oops\n")
  add_test(NAME qp_cli_rejects_an_unparsable_file
           COMMAND pnmpc-qp ${CMAKE_CURRENT_BINARY_DIR}/bad.qp)
  set_tests_properties(qp_cli_rejects_an_unparsable_file PROPERTIES WILL_FAIL TRUE)
endif()
