pnmpc_add_example(pnmpc-qp SOURCES pnmpc_qp.cpp)
target_compile_options(pnmpc-qp PRIVATE "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-uninitialized>")
