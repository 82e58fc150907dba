# GCC 12 reports false (maybe-)uninitialized warnings inside Eigen's AVX-512 reductions
# (the __Y of _mm512_reduce_*; GCC bug 105593).
set(PNMPC_QP_GCC_FIX "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-uninitialized>")

pnmpc_add_test(qp_random_test SOURCES qp_random_test.cpp)
target_compile_options(qp_random_test PRIVATE ${PNMPC_QP_GCC_FIX})
