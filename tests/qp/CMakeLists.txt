# GCC 12 reports false (maybe-)uninitialized warnings inside Eigen's AVX-512 reductions
# (the __Y of _mm512_reduce_*; GCC bug 105593).
set(PNMPC_QP_GCC_FIX "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-uninitialized>")

pnmpc_add_test(qp_random_test SOURCES qp_random_test.cpp)
pnmpc_add_test(qp_solver_test SOURCES qp_degenerate_test.cpp qp_infeasible_test.cpp
                                      qp_limits_test.cpp)
foreach(t qp_random_test qp_solver_test)
  target_compile_options(${t} PRIVATE ${PNMPC_QP_GCC_FIX})
endforeach()
pnmpc_add_test(qp_warm_test SOURCES qp_warm_test.cpp)
pnmpc_add_test(qp_alloc_test SOURCES qp_alloc_test.cpp ${PNMPC_ALLOC_COUNTER})
foreach(t qp_warm_test qp_alloc_test)
  target_compile_options(${t} PRIVATE ${PNMPC_QP_GCC_FIX})
endforeach()
